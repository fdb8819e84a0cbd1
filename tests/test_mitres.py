"""Blends meeting in mitres at corners of three faces (mitres.py): a box's top loop, two
adjacent top edges, prisms with convex and reflex corners, a pocket's floor, corners
whose two radii differ (the mitre set back); against OCCT's fillet of the same edges and
what the fillets remove, and the corners that still need a patch."""

from __future__ import annotations

import math

import cadquery as cq
import numpy as np
import pytest
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
from OCP.BRepClass import BRepClass_FaceClassifier
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet
from OCP.BRepTools import BRepTools
from OCP.GeomAbs import GeomAbs_SurfaceType
from OCP.TopAbs import TopAbs_IN
from OCP.gp import gp_Pnt2d
from conftest import ball_residual, recorded_returns, tetrahedron
from fuzz_cases import crossing_blends

import cq_vrfillet as vr
from cq_vrfillet import laws
from cq_vrfillet.check import blend_faces, continuity
from cq_vrfillet.errors import CornerError
from cq_vrfillet.topology import volume

RIGHT = math.pi / 2


def _box():
    return cq.Workplane().box(10, 8, 4)


def _pentagon():
    return cq.Workplane().polygon(5, 10).extrude(3)


def _l_prism():  # one reflex corner
    return cq.Workplane().polyline([(0, 0), (8, 0), (8, 3), (4, 3), (4, 7), (0, 7)]).close().extrude(3)


def _pocket():
    return cq.Workplane().box(12, 10, 4).faces(">Z").workplane().rect(6, 5).cutBlind(-2)


def _wedge():  # its top face meets its two slanted sides at other angles than its ends
    return cq.Workplane("XZ").polyline([(0, 0), (8, 0), (6, 3), (1, 3)]).close().extrude(-5)


def _inside_distance(ours: cq.Shape, theirs: cq.Shape) -> float:
    """The largest distance from points inside our blend faces (a 9 × 17 grid over each
    face's parameter box, those the face's boundary holds: a mitred blend's box runs past
    its mitres) to OCCT's fillet faces."""
    plane = GeomAbs_SurfaceType.GeomAbs_Plane
    fillets = cq.Compound.makeCompound([f for f in theirs.Faces() if BRepAdaptor_Surface(f.wrapped).GetType() != plane])
    worst, inside = 0.0, 0
    for index in blend_faces(ours):
        face = ours.Faces()[index].wrapped
        u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
        surface = BRepAdaptor_Surface(face)
        for u in np.linspace(u0, u1, 9)[1:-1]:
            for v in np.linspace(v0, v1, 17)[1:-1]:
                if BRepClass_FaceClassifier(face, gp_Pnt2d(u, v), 1e-9).State() != TopAbs_IN:
                    continue
                inside += 1
                vertex = BRepBuilderAPI_MakeVertex(surface.Value(u, v)).Vertex()
                worst = max(worst, BRepExtrema_DistShapeShape(vertex, fillets.wrapped).Value())
    assert inside > 0
    return worst


def _assert_like_occt(ours: cq.Shape, theirs: cq.Shape, law, blends: int) -> None:
    assert ours.isValid() and len(blend_faces(ours)) == blends
    assert len(ours.Faces()) == len(theirs.Faces())
    assert volume(ours.wrapped) == pytest.approx(volume(theirs.wrapped), rel=1e-8)
    report = continuity(ours)
    assert report.ok and report.edges  # the blends' contact edges tangent, within 1e-7 and 1e-6 rad
    assert [r.law_name for r in report.law_residuals] == [law.name] * blends
    assert _inside_distance(ours, theirs) <= 1e-6


@pytest.mark.parametrize("law", [laws.constant(1.0), laws.chord(1.5), laws.arc_length(1.0, r_max=6.0)],
                         ids=["constant", "chord", "arc-eps"])
@pytest.mark.parametrize("selector", [">Z", "<Z"])
def test_a_boxs_top_and_bottom_loops_end_in_mitres(selector, law):
    """A box's four top (or bottom) edges: each blend ends at the mitres it shares with its
    two neighbours, as OCCT's fillet of the same edges does (its mitres are ellipses): the
    same faces, the volume to 1e-8, our blends on OCCT's to 1e-6, the contact edges
    tangent and the law kept.  Every edge is at 90°, so each θ law is OCCT's radius
    law(π/2)."""
    ours = _box().edges(selector).vrfillet(law).val()
    theirs = _box().edges(selector).fillet(float(law(RIGHT))).val()
    _assert_like_occt(ours, theirs, law, 4)
    for index in blend_faces(ours):  # two contact edges and two mitres, as OCCT's cylinders
        assert len(ours.Faces()[index].Edges()) == 4


@pytest.mark.parametrize("law", [laws.constant(1.0), laws.chord(1.5)], ids=["constant", "chord"])
def test_two_adjacent_top_edges_meet_in_a_mitre_and_end_on_their_end_faces(law):
    """Two top edges of a box meeting at a corner: one mitre there, and each blend's other
    end cut by its end face as a single edge's is."""
    pick = lambda: _box().edges(">Z").edges(">X or >Y")  # noqa: E731
    assert len(pick().vals()) == 2
    _assert_like_occt(pick().vrfillet(law).val(), pick().fillet(float(law(RIGHT))).val(), law, 2)


@pytest.mark.parametrize("make, selector, blends", [
    (_pentagon, ">Z", 5), (_l_prism, ">Z", 6), (_l_prism, "<Z", 6), (_pocket, ">Z[1]", 4),
], ids=["pentagon", "L-prism-top", "L-prism-bottom", "pocket-floor"])
def test_prism_loops_with_convex_reflex_and_concave_corners(make, selector, blends):
    """The top loop of a pentagonal prism (corners of 108°), both loops of an L-shaped
    prism (a reflex corner of 270° among five of 90°), and the floor of a pocket (concave
    edges, the blends adding material): like OCCT's fillet of the same loops."""
    law = laws.constant(0.6)
    ours = make().faces(selector).edges().vrfillet(law).val()
    theirs = make().faces(selector).edges().fillet(0.6).val()
    _assert_like_occt(ours, theirs, law, blends)
    if make is _pocket:
        assert volume(ours.wrapped) > volume(make().findSolid().wrapped)  # material added


def _spandrel(solid: cq.Shape, edge: cq.Edge, radius: float, extend: float = 5.0):
    """What a fillet of radius r removes along a straight convex edge between two planes,
    run ``extend`` past both its ends: the kite of the edge's point, the two contact points
    and the ball's centre in the plane normal to the edge, extruded along it, less the
    ball's cylinder.  OCCT's booleans of planes and an exact cylinder: a way to the
    volume that shares nothing with the blends'."""
    a, b = np.array(edge.startPoint().toTuple()), np.array(edge.endPoint().toTuple())
    d = (b - a) / np.linalg.norm(b - a)
    middle = cq.Vector(*((a + b) / 2))
    n1, n2 = (np.array(f.normalAt(middle).toTuple()) for f in solid.Faces() if any(e.isSame(edge) for e in f.Edges()))
    inwards = -(n1 + n2) / np.linalg.norm(n1 + n2)
    start = a - extend * d
    centre = start + radius / math.cos(0.5 * math.acos(float(np.clip(n1 @ n2, -1.0, 1.0)))) * inwards
    corners = [start, centre + radius * n1, centre, centre + radius * n2]
    kite = cq.Wire.makePolygon([cq.Vector(*c) for c in corners], close=True)
    length = float(np.linalg.norm(b - a)) + 2.0 * extend
    prism = cq.Solid.extrudeLinear(kite, [], cq.Vector(*(d * length)))
    ball = cq.Solid.makeCylinder(radius, length + 2.0, cq.Vector(*(centre - d)), cq.Vector(*d))
    return prism.cut(ball)


def _spandrels_removed(part: cq.Workplane, edges, radii) -> float:
    """The volume the fillets of ``edges`` remove together, as the part's common with the
    union of their :func:`_spandrel` pieces (at a corner they overlap)."""
    solid = part.findSolid()
    pieces = [_spandrel(solid, edge, r) for edge, r in zip(edges, radii)]
    union = pieces[0].fuse(*pieces[1:]) if len(pieces) > 1 else pieces[0]
    return volume(solid.intersect(union).wrapped, 1e-13)


def _dihedral_theta(part: cq.Workplane, edge: cq.Edge) -> float:
    """θ of a straight edge between two planes: the angle between their normals."""
    middle = edge.Center()
    n1, n2 = (np.array(f.normalAt(middle).toTuple()) for f in part.findSolid().Faces()
              if any(e.isSame(edge) for e in f.Edges()))
    return math.acos(float(np.clip(n1 @ n2, -1.0, 1.0)))


def _pentagon_corner(w: cq.Workplane) -> cq.Workplane:
    """A pentagonal prism's vertical edge at (5, 0) and the bottom edge beside it that
    runs to +y: 108° and 90°."""
    return w.edges(cq.selectors.BoxSelector((4.0, -0.1, 0.1), (5.1, 0.1, 2.9))).add(
        w.edges(cq.selectors.BoxSelector((3.0, 0.1, -0.1), (5.1, 5.0, 0.1))))


@pytest.mark.parametrize("make, pick, law, edges", [
    (_wedge, lambda w: w.faces(">Z").edges(), laws.constant(0.6), 4),
    (_wedge, lambda w: w.faces(">Z").edges(), laws.chord(1.0), 4),
    (_pentagon, _pentagon_corner, laws.arc_length(1.0), 2),
], ids=["wedge-top-constant", "wedge-top-chord", "pentagon-corner-arc-length"])
def test_corners_whose_contact_curves_part_set_the_mitre_back(make, pick, law, edges, monkeypatch):
    """A wedge's top loop, where the top face meets the slanted sides and the ends at
    different angles, so the two balls' contacts reach each corner's third edge at
    different heights (0.101 apart with r = 0.6), and a θ law at a pentagonal prism's
    corner of 108° and 90°, whose two radii differ: the mitre runs across the blend
    that reaches the third edge nearer the corner, to its far contact curve, and the
    other blend ends there and along its cut by that curve's face (mitres.Setback).

    Measured against what the fillets remove, by OCCT's booleans of each edge's kite
    less its exact cylinder (:func:`_spandrels_removed`, nothing of ours), each volume
    by OCCT's adaptive rule at 1e-13 (at its default 1e-9 the rule itself is off by up to
    4e-7 of a blend whose arc is wide): the volume to 2e-8 of the change (1.5e-10, 2.2e-9
    and 8.8e-9 measured, the last from the prism's oblique end cut; OCCT's fillet of the
    same radii 1.4e-8, 1.4e-8 and 4.2e-7 off it).  Against OCCT's fillet with each edge's own
    radius, law(θ): the same faces, each blend with as many edges (a long blend has its
    cut beside its mitre: five edges, or six between two such corners), and our blends
    on OCCT's cylinders to 1e-6; the contact edges tangent and the law kept.  Put in
    place (each setback a join whose long blend ends in two edges, its cut going into
    the short blend's far face), and within 1e-10 of the change of the General Fuse
    path's solid (1e-12 measured)."""
    from cq_vrfillet import in_place, topology

    picked = pick(make())
    assert len(picked.vals()) == edges
    thetas = [_dihedral_theta(picked, edge) for edge in picked.vals()]
    taken = recorded_returns(monkeypatch, in_place, "insert_in_place")
    ours = picked.vrfillet(law).val()
    assert taken and all(made is not None for made in taken)
    monkeypatch.setattr(topology, "IN_PLACE", False)
    fused = pick(make()).vrfillet(law).val()
    occt = BRepFilletAPI_MakeFillet(picked.findSolid().wrapped)
    for edge, theta in zip(picked.vals(), thetas):
        occt.Add(float(law(theta)), edge.wrapped)
    occt.Build()
    theirs = cq.Shape.cast(occt.Shape())
    assert ours.isValid() and len(blend_faces(ours)) == edges
    assert len(ours.Faces()) == len(theirs.Faces())
    ours_edges = sorted(len(ours.Faces()[k].Edges()) for k in blend_faces(ours))
    theirs_edges = sorted(len(f.Edges()) for f in theirs.Faces() if f.geomType() != "PLANE")
    assert ours_edges == theirs_edges and ours_edges[-1] > 4  # a long blend: its cut beside its mitre
    before = volume(picked.findSolid().wrapped, 1e-13)
    removed = _spandrels_removed(picked, picked.vals(), [float(law(t)) for t in thetas])
    change = volume(ours.wrapped, 1e-13) - before
    assert abs(change + removed) <= 2e-8 * removed
    assert fused.isValid() and abs(volume(fused.wrapped, 1e-13) - before - change) <= 1e-10 * removed
    report = continuity(ours)
    assert report.ok and report.edges
    assert [r.law_name for r in report.law_residuals] == [law.name] * edges
    assert max(r.law for r in report.law_residuals) <= 1e-7
    assert _inside_distance(ours, theirs) <= 1e-6


def test_a_chain_across_faces_may_end_in_setback_mitres(monkeypatch):
    """A wedge whose two front slanted edges are rounded (elliptic arcs on its top face):
    the top loop is one chain across faces (line, arc, slanted line at each side, the
    front line between) that meets the back edge at two corners where the top face
    meets a slanted side and the back at different angles: two setback mitres, put in
    place with the chain's joins.  Valid, tangent and the law kept, one blend an edge
    (six; OCCT's fillet makes seven faces of them, three B-splines along the arcs); the
    volume within 0.2 % of OCCT's, whose blends along elliptic arcs are its own
    approximations (2.5e-3 from ours, as on one arc alone, with no corner)."""
    from cq_vrfillet import in_place

    wedge = cq.Workplane("XZ").polyline([(0, 0), (16, 0), (12, 6), (2, 6)]).close().extrude(-10)
    rounded = wedge.edges(cq.selectors.BoxSelector((-1, -0.1, 0.1), (17, 0.1, 5.9))).fillet(1.5)
    taken = recorded_returns(monkeypatch, in_place, "insert_in_place")
    law = laws.constant(0.6)
    ours = rounded.faces(">Z").edges().vrfillet(law).val()
    assert taken and all(made is not None for made in taken)
    assert ours.isValid() and len(blend_faces(ours)) == 6
    report = continuity(ours)
    assert report.ok and [r.law_name for r in report.law_residuals] == [law.name] * 6
    theirs = rounded.faces(">Z").edges().fillet(0.6).val()
    before = volume(rounded.findSolid().wrapped)
    assert volume(ours.wrapped) - before == pytest.approx(volume(theirs.wrapped) - before, rel=2e-3)


@pytest.mark.parametrize("law", [laws.constant(0.6), laws.chord(1.0)], ids=["constant", "chord"])
def test_a_mitre_beside_an_end_whose_face_needs_a_cap(law, monkeypatch):
    """An L-shaped prism's top edges along x = 8 and along the inner side y = 3: they
    meet in a mitre at (8, 3), and the inner one ends at the reflex corner (4, 3), whose
    end face (the inner side x = 4) does not cover the blend's corner, so that face grows
    over it (a cap).  Put in place with the mitre (before, CornerError); like OCCT's
    fillet of the same edges: the same faces, the volume to 1e-8 (2e-10 and 4e-10 of the
    change measured), our blends on OCCT's cylinders to 1e-6, tangent, the law kept."""
    from cq_vrfillet import in_place

    def pick():
        part = _l_prism()
        return part.edges(cq.selectors.BoxSelector((7.9, 0.1, 2.9), (8.1, 2.9, 3.1))).add(
            part.edges(cq.selectors.BoxSelector((4.1, 2.9, 2.9), (7.9, 3.1, 3.1))))

    assert len(pick().vals()) == 2
    taken = recorded_returns(monkeypatch, in_place, "insert_in_place")
    ours = pick().vrfillet(law).val()
    assert taken and all(made is not None for made in taken)
    _assert_like_occt(ours, pick().fillet(float(law(RIGHT))).val(), law, 2)


def test_a_mitre_at_a_nearly_flush_corner_is_refused_before_the_sweep():
    """Two top edges meeting at a corner of 175.4° (the side faces nearly flush): their
    blends cross at 3.2° in the middle of the mitre and at 4.6° at its end, a crease
    that the continuity check (tangent below 5° at an edge's middle) would hold to 1e-6
    rad and refuse after the whole sweep.  CornerError names the vertex and the angle
    first; the part is untouched."""
    part = cq.Workplane().polyline([(0, 0), (10, 0), (10, 5), (5, 5.2), (0, 5)]).close().extrude(3)
    picked = part.edges(cq.selectors.BoxSelector((0.5, 4.5, 2.9), (9.5, 5.5, 3.1)))
    assert len(picked.vals()) == 2
    before = volume(part.findSolid().wrapped)
    with pytest.raises(CornerError, match=r"vertex at \[5\.0, 5\.2, 3\.0\] cross at only 3\.2\d°.*nearly flush"):
        picked.vrfillet(laws.constant(0.5))
    assert volume(part.findSolid().wrapped) == before


@pytest.mark.parametrize("law", [laws.constant(1.0), laws.chord(1.5), laws.arc_length(1.0, r_max=6.0)],
                         ids=["constant", "chord", "arc-eps"])
def test_a_boxs_twelve_edges_end_on_spheres_at_its_corners(law):
    """Every edge of a box: at each corner the three blends end on the ball that touches
    the three faces, and a piece of that sphere closes the corner, as OCCT's fillet of the
    twelve edges does (eight sphere faces): the same faces, the volume to 1e-8, our
    blends on OCCT's to 1e-6, tangent (the spheres' boundaries too) and the law kept."""
    ours = _box().edges().vrfillet(law).val()
    theirs = _box().edges().fillet(float(law(RIGHT))).val()
    _assert_like_occt(ours, theirs, law, 12)
    spheres = [f for f in ours.Faces() if f.geomType() == "SPHERE"]
    assert len(spheres) == 8 and all(len(f.Edges()) == 3 for f in spheres)
    assert crossing_blends(ours) is None  # two blends of a corner touch at one vertex only


@pytest.mark.parametrize("make, pick, blends", [
    (_box, lambda w: w.edges(">Z or |Z"), 8),
    (_box, lambda w: w.edges(">Z").edges(">X or >Y").add(w.edges("|Z").edges(">X and >Y")), 3),
    (_pentagon, lambda w: w.edges(), 15),
    (_wedge, lambda w: w.edges(), 12),
], ids=["box-top-and-sides", "box-one-corner", "pentagon-all", "wedge-all"])
def test_corners_of_three_planes_with_one_radius_end_on_a_sphere(make, pick, blends):
    """Sphere corners beside mitres and open ends (a box's top loop with its vertical
    edges), alone (the three edges of one corner), and at corners whose edges are not at
    right angles (a pentagonal prism's, a wedge's: a constant radius is one radius there):
    like OCCT's fillet of the same edges."""
    law = laws.constant(0.6)
    ours = pick(make()).vrfillet(law).val()
    _assert_like_occt(ours, pick(make()).fillet(0.6).val(), law, blends)
    assert crossing_blends(ours) is None


def _d_shaft():
    return cq.Workplane().circle(6).extrude(6).cut(cq.Workplane().center(5, 0).rect(4, 14).extrude(6))


@pytest.mark.parametrize("make, blends", [(_d_shaft, 6), (lambda: _d_boss(), 20)], ids=["d-shaft", "d-boss-on-plate"])
def test_corners_of_curved_faces_with_one_radius_end_on_a_sphere(make, blends):
    """Every edge of a D-shaped shaft, and of a D-shaped boss on a plate, with a
    constant law: at the corners where the flat, the round and an end face meet (a
    cylinder and two planes), the ball touching all three is found by Newton from the
    faces' tangent planes at the vertex, and a piece of its sphere closes the corner, as
    OCCT's fillet's spheres do; at the boss's foot the concave chain rolls round the flat's
    vertical blends.  The same faces and spheres as OCCT's, the volume to 1e-8, blends
    within 1e-6 of OCCT's (1.9e-9 measured), tangent."""
    part = make()
    ours = part.edges().vrfillet(CONSTANT).val()
    theirs = part.edges().fillet(0.5).val()
    _assert_like_occt(ours, theirs, CONSTANT, blends)
    spheres = [f for f in ours.Faces() if f.geomType() == "SPHERE"]
    assert len(spheres) == len([f for f in theirs.Faces() if f.geomType() == "SPHERE"]) > 0


def test_corners_that_one_sphere_cannot_close_are_refused_by_name():
    """A chord law on a tetrahedron's edges (the corner of x, y, z ≥ 0 cut by an oblique
    plane): at its far vertices the three edges meet their faces at three different
    angles, so no ball touches the three faces and no two edges share a radius to roll
    the third round; CornerError gives the three radii at the named vertex.  The part is
    untouched."""
    corner = tetrahedron()
    before = volume(corner.findSolid().wrapped)
    with pytest.raises(CornerError, match=r"vertex at \[0\.0, 8\.0, 0\.0\] have radii 0\.707107, 0\.590749, 0\.538973"):
        corner.edges().vrfillet(laws.chord(1.0))
    assert volume(corner.findSolid().wrapped) == before


def test_corners_of_two_radii_roll_the_others_round_the_odd_edge():
    """A chord law on every edge of a pentagonal prism: at each corner the vertical edge
    (108°) has radius 0.851 and the top or bottom edges (90°) 0.707, so no sphere closes
    it; the vertical edges are filleted first and the top and bottom loops then roll
    round their blends (each a chain across faces: a line, the arc on the vertical
    blend, a line, ...), as OCCT's fillet of the fifteen edges with those radii makes
    them (its tori round the vertical cylinders).  The same 32 faces, our blends on
    OCCT's to 1e-6 (3.7e-10 measured), tangent, the law kept on every blend face, and
    the volume within the blends' area times the tolerance of OCCT's (6.9e-8 mm³
    measured, 1e-8 of the change, against 68 mm² × 1e-7).
    With c θ (r = 0.628 on the vertical edges, 0.785 on the others) the top balls would
    be wider than the vertical blends curve: BallFitError, naming the corner, its two
    radii and that the vertical edges went first; the part untouched."""
    law = laws.chord(1.0)
    prism = _pentagon()
    records: list = []
    ours = cq.Shape.cast(vr.vr_fillet(prism.findSolid(), prism.edges().vals(), law, records=records))
    occt = BRepFilletAPI_MakeFillet(prism.findSolid().wrapped)
    for edge in prism.edges().vals():
        occt.Add(float(law(_dihedral_theta(prism, edge))), edge.wrapped)
    occt.Build()
    theirs = cq.Shape.cast(occt.Shape())
    assert ours.isValid() and len(ours.Faces()) == len(theirs.Faces()) == 32
    assert sorted({f.geomType() for f in theirs.Faces()}) == ["CYLINDER", "PLANE", "TORUS"]
    blends = blend_faces(ours)
    assert len(blends) == 25 and len(records) == 25  # 5 vertical, and 10 lines and 10 arcs in the two loops
    report = continuity(ours)
    assert report.ok and [r.law_name for r in report.law_residuals] == [law.name] * 25
    area = sum(ours.Faces()[k].Area() for k in blends)
    assert abs(volume(ours.wrapped) - volume(theirs.wrapped)) <= area * 1e-7
    assert _inside_distance(ours, theirs) <= 1e-6
    before = volume(prism.findSolid().wrapped)
    with pytest.raises(vr.BallFitError, match=r"at the corner at \[5\.0, 0\.0, 0\.0\] .*radius is 0\.628319 and its "
                                              r"two neighbours' 0\.785398.*went first.*ball of radius 0\.785398 is "
                                              r"wider"):
        prism.edges().vrfillet(laws.power(0.5, -1.0))
    assert volume(prism.findSolid().wrapped) == before


def _boss():  # a rectangular boss on a plate: convex vertical and top edges, a concave foot
    return cq.Workplane().box(20, 20, 4).faces(">Z").workplane().rect(8, 6).extrude(5)


def _step():  # an L-shaped block: one concave edge, ending at its two end faces
    return cq.Workplane("XZ").polyline([(0, 0), (20, 0), (20, 5), (8, 5), (8, 12), (0, 12)]).close().extrude(-10)


def _boss_on_step():  # a block on an L-block's step against its riser
    return _step().union(cq.Workplane().box(4, 4, 3, centered=False).translate((8, 3, 5)))


def _flush_boss():  # a block on a plate, flush with the plate's back face
    return cq.Workplane().box(20, 20, 4).union(
        cq.Workplane().box(6, 4, 5, centered=(True, False, False)).translate((0, 6, 2)))


def _d_boss():  # a round boss with a flat on a plate: its corners are a cylinder's, a plane's and the plate's
    return cq.Workplane().box(30, 30, 4).union(cq.Workplane().workplane(offset=2).circle(6).extrude(6).cut(
        cq.Workplane().workplane(offset=2).center(5, 0).rect(4, 14).extrude(6)))


def _boss_edges(w: cq.Workplane, z0: float = 1.9, z1: float = 7.1) -> cq.Workplane:
    return w.edges(cq.selectors.BoxSelector((-4.1, -3.1, z0), (4.1, 3.1, z1)))


CONSTANT, CHORD = laws.constant(0.5), laws.chord(0.8)


@pytest.mark.parametrize("make, pick, blends, spheres, law", [
    (_boss, _boss_edges, 16, 4, CONSTANT),
    (_boss, lambda w: _boss_edges(w, z1=6.9), 12, 0, CONSTANT),
    (_boss, lambda w: w.edges(), 28, 12, CHORD),
    (_step, lambda w: w.edges(), 20, 10, CONSTANT),
    (_l_prism, lambda w: w.edges(), 20, 10, CHORD),
    (_pocket, lambda w: w.edges(), 28, 12, CONSTANT),
    (_pocket, lambda w: w.edges(cq.selectors.BoxSelector((-3.1, -2.6, -0.1), (3.1, 2.6, 1.9))), 8, 4, CHORD),
    (_boss_on_step, lambda w: w.edges(), 36, 14, CONSTANT),
    (_d_boss, lambda w: w.edges(cq.selectors.BoxSelector((-7, -7, 1.9), (7, 7, 7.9))), 6, 0, CONSTANT),
], ids=["boss", "boss-sides-and-foot", "boss-every-edge", "step-every-edge", "l-prism-every-edge",
        "pocket-every-edge", "pocket-sides-and-floor", "boss-on-step-every-edge", "d-boss-sides-and-foot"])
def test_corners_of_convex_and_concave_edges_roll_the_pair_round_the_odd_one(make, pick, blends, spheres, law):
    """Corners where one convex edge meets two concave ones (a boss's vertical edge at
    its foot) or one concave two convex (an L-block's inner edge at its end face, an
    L-prism's reflex edge at its top): the odd edge, with the edges of its kind joined
    to it, is filleted first, and the pair then rolls round its blend as one chain
    across faces (a boss's foot: line, arc, line ...), as OCCT's fillet of the same
    edges makes them: the same faces, the volume to 1e-8, our blends on OCCT's to 1e-6,
    tangent, the law kept on every blend.  Where three edges of one kind meet, a sphere
    closes the corner, inside the solid at a convex corner and outside at a concave one
    (a pocket's floor), as OCCT's do.  A D-shaped boss's flat's two vertical edges meet
    its foot where a cylinder, a plane and the plate meet: its foot (an arc and a line)
    rolls round them alike.  A block on an L-block's step against its riser
    goes in three calls: the block's convex sides and top (its foot's corners ask), then
    the concave edges (the step's inner edge at its end faces asks, and the block's foot
    and its edges against the riser are joined to it), then the rest.  Where the law is
    not constant every edge meets its faces at 90°, so OCCT's fillet gets the law's
    radius there."""
    part = make()
    ours = pick(part).vrfillet(law).val()
    theirs = pick(part).fillet(float(law(RIGHT))).val()
    _assert_like_occt(ours, theirs, law, blends)
    assert len([f for f in ours.Faces() if f.geomType() == "SPHERE"]) == spheres


def test_a_drafted_bosss_corners_roll_round_tilted_blends_closer_to_the_ball_than_occts():
    """A boss with 10° of draft, its twelve edges with a constant law: the sides lean, so
    at the foot the concave chain rolls round tilted cylinders (its arcs there are
    ellipses, its ball's curves in closed form), and the faces are OCCT's 31.  OCCT's
    fillet is the looser one here: its boundaries gap by 7.3e-6 and turn by 1.4e-4 rad,
    ours by 5.7e-11 and 5.5e-8; the two agree to that, blends within 1e-5 of each other
    (7.8e-6 measured) and volumes within 2e-5 of the change (9.6e-6).  With a chord law
    the leaning corners' radii differ (0.574 on the vertical edges, 0.622 on the top
    ones), the top loop's ball would be wider than the vertical blends curve, and the
    BallFitError says both orders that led there, the part untouched."""
    part = cq.Workplane().box(20, 20, 4).faces(">Z").workplane().rect(8, 6).extrude(5, taper=10)
    ours = _boss_edges(part).vrfillet(CONSTANT).val()
    theirs = _boss_edges(part).fillet(0.5).val()
    assert ours.isValid() and len(ours.Faces()) == len(theirs.Faces()) == 31
    report = continuity(ours)
    assert report.ok and report.worst_gap <= 1e-9 and report.worst_angle <= 1e-6
    assert continuity(theirs).worst_gap > 1e-6  # OCCT's own blends stray
    change = volume(ours.wrapped) - volume(part.findSolid().wrapped)
    assert abs(volume(ours.wrapped) - volume(theirs.wrapped)) <= 2e-5 * abs(change)
    assert _inside_distance(ours, theirs) <= 1e-5
    before = volume(part.findSolid().wrapped)
    with pytest.raises(vr.BallFitError, match=r"at the corner at \[-4\.0, -3\.0, 2\.0\] .*convex edge \d+ meets concave "
                                              r"edges .*went first.*; of those: at the corner at .*radius is 0\.574412 "
                                              r"and its two neighbours' 0\.62229.*is wider"):
        _boss_edges(part).vrfillet(CHORD)
    assert volume(part.findSolid().wrapped) == before


def test_a_keyways_corners_roll_its_rims_round_its_ends_on_the_ball_where_occts_stray():
    """Every edge of a shaft with a closed keyway (a pocket in its side): at each of the
    keyway's four top corners its concave end edge goes first and the two convex rims
    there (a line on a side wall, an arc of the end wall) roll round its blend, whose
    ends are cut by the shaft's cylinder (the cut had no pcurve there, and the in-place
    insertion declined it: a CornerError before).  The result has OCCT's 30 faces and
    4 spheres and meets its faces within 2e-9 and 2e-7 rad.  On the rolled corner
    blends, between the shaft (radius 6) and the end blend (radius 0.4 about a line
    along y), every ball centre lies 5.6 from the shaft's axis and 0.8 from the end
    blend's to 1e-8 (4.6e-10 measured); OCCT's corner blends there are 1.5e-3 off that
    (its boundaries gap by 8.7e-6 and turn by 1.9e-4 rad), so the volumes agree only to
    5e-4 of the change (2.0e-4)."""
    shaft = cq.Workplane().circle(6).extrude(30).cut(cq.Workplane().box(3, 4, 12).translate((0, 5.5, 20)))
    r = 0.4
    ours = shaft.edges().vrfillet(laws.constant(r)).val()
    theirs = shaft.edges().fillet(r).val()
    assert ours.isValid() and len(ours.Faces()) == len(theirs.Faces()) == 30
    assert len([f for f in ours.Faces() if f.geomType() == "SPHERE"]) == 4
    report = continuity(ours)
    assert report.ok and report.worst_gap <= 1e-8 and report.worst_angle <= 1e-6

    def offsets(centre):  # from the shaft's axis (z) and from the end blend's axis nearest the centre
        end_x, end_z = math.copysign(1.5 - r, centre[0]), (26.0 - r) if centre[2] > 20.0 else (14.0 + r)
        return (math.hypot(centre[0], centre[1]) - (6.0 - r), math.hypot(centre[0] - end_x, centre[2] - end_z) - 2 * r)

    def at_corners(shape):  # the blends within 0.3 of the keyway's top corners
        corners = [(sx * 1.5, math.sqrt(36.0 - 2.25), z) for sx in (-1.0, 1.0) for z in (14.0, 26.0)]
        return [f for f in shape.Faces() if f.geomType() != "PLANE" and f.geomType() != "SPHERE"
                and min(np.linalg.norm(np.array(f.Center().toTuple()) - c) for c in corners) < 0.3]

    rolled = at_corners(ours)
    assert len(rolled) == 4 and all(ball_residual(face, r, offsets) <= 1e-8 for face in rolled)
    assert len(at_corners(theirs)) == 4 and all(ball_residual(face, r, offsets) > 1e-4 for face in at_corners(theirs))
    change = volume(ours.wrapped) - volume(shaft.findSolid().wrapped)
    assert abs(volume(ours.wrapped) - volume(theirs.wrapped)) <= 5e-4 * abs(change)


def test_a_gussets_foot_rolls_round_its_rounded_tips_on_the_ball_where_occts_strays():
    """Every edge of an angle with a triangular gusset: at each of the gusset's tips its
    convex side edge goes first, and its foot (concave: a line along the angle's face,
    then a short arc round the side's blend, then a line along the hypotenuse's foot)
    rolls round it as one chain.  The arc is so short that its far end lies nearly as
    close to the join as its near one; its ends are told by the way its edge runs, from
    that join to the next (``in_place.plan._joins``: a CornerError before).  The result
    has OCCT's 56 faces and 12 spheres and meets its faces within 2e-9 and 2.1e-7 rad.
    On the four arcs' blends every ball centre lies 0.5 off the angle's face and 1.0
    from the tip blend's axis to 1e-8 (1.2e-10 measured); OCCT's corner blends there are
    2.8e-2 off that, so the volumes agree only to 2e-3 of the change (1.2e-3)."""
    part = cq.Workplane("XZ").polyline([(0, 0), (20, 0), (20, 3), (3, 3), (3, 20), (0, 20)]).close().extrude(10).union(
        cq.Workplane("XZ").polyline([(3, 3), (12, 3), (3, 12)]).close().extrude(2).translate((0, -4, 0)))
    r, root2 = 0.5, math.sqrt(2.0)
    ours = part.edges().vrfillet(laws.constant(r)).val()
    theirs = part.edges().fillet(r).val()
    assert ours.isValid() and len(ours.Faces()) == len(theirs.Faces()) == 56
    assert len([f for f in ours.Faces() if f.geomType() == "SPHERE"]) == 12
    report = continuity(ours)
    assert report.ok and report.worst_gap <= 1e-8 and report.worst_angle <= 1e-6

    def offsets(centre):  # off the angle's face at the nearer tip, and from the gusset's side blend's axis
        x, y, z = centre
        side = -4.0 - r if y > -5.0 else -6.0 + r  # the side blend's axis: y there, and x + z = 15 - r √2
        return ((z if z < x else x) - 3.0 - r, math.hypot(y - side, (x + z - 15.0 + r * root2) / root2) - 2 * r)

    def at_tips(shape):
        tips = [np.array(tip, dtype=float) for tip in ((12, -4, 3), (12, -6, 3), (3, -4, 12), (3, -6, 12))]
        return [f for f in shape.Faces() if f.geomType() not in ("PLANE", "SPHERE")
                and min(np.linalg.norm(np.array(f.Center().toTuple()) - tip) for tip in tips) < 1.0]

    assert len(at_tips(ours)) == 4 and all(ball_residual(face, r, offsets) <= 1e-8 for face in at_tips(ours))
    assert len(at_tips(theirs)) == 4 and all(ball_residual(face, r, offsets) > 1e-3 for face in at_tips(theirs))
    change = volume(ours.wrapped) - volume(part.findSolid().wrapped)
    assert abs(volume(ours.wrapped) - volume(theirs.wrapped)) <= 2e-3 * abs(change)


def test_convex_and_concave_corners_that_ask_for_an_order_round_a_loop_are_refused_by_name():
    """Every edge of a block on a plate, flush with the plate's back face: at the
    block's front foot corners its convex vertical edges would go first, and at its back
    ones (on the back face) the concave foot between two convex edges, which are joined
    to the vertical ones by the block's top: no order closes both.  CornerError names
    both corners, before any blend is made; the part is untouched."""
    part = _flush_boss()
    before = volume(part.findSolid().wrapped)
    with pytest.raises(CornerError, match=r"at the corner at \[-?3\.0, 10\.0, 2\.0\] the concave edge between two "
                                          r"convex ones .* at the corner at \[-?3\.0, 6\.0, 2\.0\] the convex edge"):
        part.edges().vrfillet(laws.constant(0.5))
    assert volume(part.findSolid().wrapped) == before


def test_every_edge_of_a_rounded_boss_leaves_out_its_smooth_seams_as_occts_fillet_does():
    """Every edge of a rounded-rectangle boss on a plate, its rounds' seams too (where a
    side meets a round, tangentially): the seams have nothing to round and are left out,
    as OCCT's fillet leaves them out of its contours, so no corner is judged at their
    ends, and the top loop and the foot go in as chains across faces.  The result has
    OCCT's faces and volume (before: a SelectionError naming the first seam)."""
    part = cq.Workplane().box(30, 30, 4).union(cq.Workplane().workplane(offset=2).rect(10, 6).extrude(4)
                                                .edges("|Z").fillet(1.5))
    picked = part.edges(cq.selectors.BoxSelector((-6, -4, 1.9), (6, 4, 6.1)))
    seams = [e for e in picked.vals() if e.geomType() == "LINE" and abs(e.tangentAt(0.5).z) > 0.99]
    assert len(seams) == 8
    ours = picked.vrfillet(CONSTANT).val()
    occt = BRepFilletAPI_MakeFillet(part.findSolid().wrapped)
    for edge in picked.vals():
        occt.Add(0.5, edge.wrapped)
    theirs = cq.Shape.cast(occt.Shape())
    _assert_like_occt(ours, theirs, CONSTANT, len(picked.vals()) - len(seams))


def test_convex_and_concave_corners_of_two_selected_edges_are_refused_by_name():
    """A boss's vertical edge and one edge of its foot, the foot's other edge there not
    selected: no patch of ours closes that corner (OCCT's fillet makes one of its own
    there); CornerError names both edges, and the part is untouched."""
    part = _boss()
    before = volume(part.findSolid().wrapped)
    picked = part.edges(cq.selectors.BoxSelector((3.9, 2.9, 2.1), (4.1, 3.1, 8.9))).add(
        part.edges(cq.selectors.BoxSelector((-4.1, 2.9, 1.9), (4.1, 3.1, 2.1))))
    with pytest.raises(CornerError, match=r"edge \d+ \(midpoint \[4\.0, 3\.0, 4\.5\]\) and edge \d+ .*convex and "
                                          r"concave blends meeting in a mitre"):
        picked.vrfillet(laws.constant(0.5))
    assert volume(part.findSolid().wrapped) == before


def test_a_mitred_loop_survives_a_step_round_trip(tmp_path):
    ours = _box().edges(">Z").vrfillet(laws.chord(1.5)).val()
    path = tmp_path / "mitred.step"
    assert vr.export_step(ours, path) == 4
    back = vr.import_step(path)
    assert back.isValid() and len(back.Faces()) == len(ours.Faces())
    assert volume(back.wrapped) == pytest.approx(volume(ours.wrapped), rel=1e-12)
    assert continuity(back).ok


def test_blends_of_a_face_narrower_than_both_overlap_beside_their_mitres():
    """A plate 2 thick: the vertical edge at a corner and the top and bottom edges of the
    face beside it, which meet it in two mitres.  With r = 1 the top and bottom blends
    meet on that face, each reaching into the strip the other removes: OverlapError,
    naming the two (not a blend whose ball touches the other blend, as the fuzz found);
    with r = 0.9 the three fillet into a valid, tangent solid."""
    def pick():
        plate = cq.Workplane().box(30, 30, 2)
        return plate.findSolid(), (plate.edges("<X").edges(">Z or <Z").vals()
                                   + plate.edges("|Z").edges("<X and <Y").vals())

    solid, edges = pick()
    assert len(edges) == 3
    with pytest.raises(vr.OverlapError, match=r"edge \d+ .* and edge \d+ .*would overlap"):
        vr.vr_fillet(solid, edges, laws.constant(1.0))
    result = cq.Shape.cast(vr.vr_fillet(solid, edges, laws.constant(0.9)))
    assert result.isValid() and len(blend_faces(result)) == 3 and continuity(result).ok
    assert all(side.worst < 1.0 - 1e-6 for side in vr.check.ball_sides(result))


@pytest.mark.parametrize("make, selector", [(_box, ">Z"), (_pocket, ">Z[1]"), (_box, None), (_pentagon, None)],
                         ids=["box-top", "pocket-floor", "box-all", "pentagon-all"])
def test_the_mitred_insertions_volume_change_is_the_solids(make, selector, monkeypatch):
    """The change the insertion reports (the blends' and the corners' spheres' shares
    less the strips', each about a point near the change) against the difference of
    the two solids' volumes integrated whole (eps 1e-13: at 1e-9 a box's is 1.4e-8 off):
    the same to 5e-9 of the change (a mitred blend's share comes from OCCT's adaptive
    rule at ``topology.SHARE_EPS``, 1e-8 of the share about its own point; a box's top
    measures 1.3e-9), its sign the blends'."""
    from cq_vrfillet import fillet as fillet_module

    seen = recorded_returns(monkeypatch, fillet_module, "insert_mitred_blends")
    part = make()
    before = volume(part.findSolid().wrapped, 1e-13)
    edges = part.faces(selector).edges() if selector else part.edges()
    result = edges.vrfillet(laws.constant(0.6)).val()
    ((solid, change),) = seen
    whole = volume(result.wrapped, 1e-13) - before
    assert change == pytest.approx(whole, rel=5e-9)
    assert (change < 0) == (make is not _pocket)


@pytest.mark.parametrize("law", [laws.constant(1.0), laws.chord(1.5)], ids=["constant", "chord"])
@pytest.mark.parametrize("make, selector", [(_box, ">Z"), (_pentagon, ">Z"), (_pocket, ">Z[1]")],
                         ids=["box-top", "pentagon-top", "pocket-floor"])
def test_the_traced_mitre_lies_on_both_blends_and_is_occts_crossing(make, selector, law, monkeypatch):
    """Each mitre traced by Newton (mitres._traced_mitre): at 65 points of the edge its
    curve and both blend surfaces along its pcurves agree within the edge's tolerance
    (at most 1e-7), the curve lies within 1e-7 of OCCT's own crossing of the two surfaces
    (GeomInt_IntSS), it starts where both surfaces touch (their normals within 1e-6 rad)
    and ends on an edge of the part."""
    from OCP.BRep import BRep_Tool
    from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve
    from OCP.GeomInt import GeomInt_IntSS
    from OCP.GeomLProp import GeomLProp_SLProps
    from OCP.TopLoc import TopLoc_Location

    from cq_vrfillet import mitres

    original, seen = mitres._traced_mitre, []

    def spy(first, second, *args, **kwargs):
        made = original(first, second, *args, **kwargs)
        seen.append((first, second, made))
        return made

    monkeypatch.setattr(mitres, "_traced_mitre", spy)
    part = make()
    part.faces(selector).edges().vrfillet(law)
    corners = {"box-top": 4, "pentagon-top": 5, "pocket-floor": 4}
    assert len(seen) == corners[{_box: "box-top", _pentagon: "pentagon-top", _pocket: "pocket-floor"}[make]]
    part_edges = [e.wrapped for e in part.edges().vals()]
    for first, second, made in seen:
        assert made is not None
        edge, end = made.edge, made.end
        tolerance = BRep_Tool.Tolerance_s(edge)
        assert tolerance <= 1e-7
        curve, t0, t1 = BRep_Tool.Curve_s(edge, 0.0, 0.0), *BRep_Tool.Range_s(edge)
        crossing = GeomInt_IntSS(first, second, 1e-7, True, False, False)
        lines = [crossing.Line(i) for i in range(1, crossing.NbLines() + 1)]
        assert lines
        for t in np.linspace(t0, t1, 65):
            point = curve.Value(float(t))
            for surface in (first, second):
                uv = BRep_Tool.CurveOnSurface_s(edge, surface, TopLoc_Location(), 0.0, 0.0).Value(float(t))
                assert point.Distance(surface.Value(uv.X(), uv.Y())) <= tolerance
            nearest = min(GeomAPI_ProjectPointOnCurve(point, line).LowerDistance() for line in lines
                          if GeomAPI_ProjectPointOnCurve(point, line).NbPoints())
            assert nearest <= 1e-7
        normals = []
        for surface in (first, second):
            uv = BRep_Tool.CurveOnSurface_s(edge, surface, TopLoc_Location(), 0.0, 0.0).Value(t0)
            normals.append(np.array(GeomLProp_SLProps(surface, uv.X(), uv.Y(), 1, 1e-9).Normal().Coord()))
        assert np.linalg.norm(np.cross(*normals)) <= 1e-6
        assert np.allclose(end, curve.Value(t1).Coord(), atol=1e-12)
        assert min(BRepExtrema_DistShapeShape(BRepBuilderAPI_MakeVertex(curve.Value(t1)).Vertex(), e).Value()
                   for e in part_edges) <= 1e-9


@pytest.mark.parametrize("make", [_box, _pentagon], ids=["box", "pentagon"])
def test_a_corners_sphere_is_the_spherical_triangle_of_the_three_faces_normals(make, monkeypatch):
    """Each corner's sphere piece made directly (mitres._sphere_patch): its area is the
    ball's radius squared times the solid angle of the triangle of the three faces'
    outward normals (where the ball touches them; Van Oosterom and Strackee's formula)
    to 1e-9, its three arcs meet it along their pcurves on the sphere within their
    tolerance (at most 1e-7), and the arcs share their vertices."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    from OCP.TopExp import TopExp

    from cq_vrfillet import mitres

    original, seen = mitres._sphere_patch, []

    def spy(sections, sphere, centre, radius, *args, **kwargs):
        made = original(sections, sphere, centre, radius, *args, **kwargs)
        seen.append((sphere, centre, radius, made))
        return made

    monkeypatch.setattr(mitres, "_sphere_patch", spy)
    part = make()
    faces = part.faces().vals()
    part.edges().vrfillet(laws.constant(0.6))
    assert len(seen) == (8 if make is _box else 10)
    for sphere, centre, radius, made in seen:
        assert made is not None
        arcs, patch, _ = made
        # the three faces the ball touches: those whose planes lie r from its centre
        normals = [np.array(f.normalAt().toTuple()) for f in faces
                   if abs(np.dot(np.array(f.normalAt().toTuple()), np.array(f.Center().toTuple()) - centre) - radius)
                   < 1e-9]
        assert len(normals) == 3
        a, b, c = normals
        solid_angle = 2.0 * math.atan2(abs(np.dot(a, np.cross(b, c))), 1.0 + a @ b + b @ c + c @ a)
        properties = GProp_GProps()
        BRepGProp.SurfaceProperties_s(patch, properties)
        assert properties.Mass() == pytest.approx(radius ** 2 * solid_angle, rel=1e-9)
        vertices = [v for arc in arcs for v in (TopExp.FirstVertex_s(arc), TopExp.LastVertex_s(arc))]
        assert all(sum(1 for w in vertices if v.IsSame(w)) == 2 for v in vertices)
        for arc in arcs:
            tolerance = BRep_Tool.Tolerance_s(arc)
            assert tolerance <= 1e-7
            curve, pcurve = BRep_Tool.Curve_s(arc, 0.0, 0.0), BRep_Tool.CurveOnSurface_s(arc, patch, 0.0, 0.0)
            for t in np.linspace(0.0, 1.0, 33):
                uv = pcurve.Value(float(t))
                assert curve.Value(float(t)).Distance(sphere.Value(uv.X(), uv.Y())) <= tolerance


def _box_top_loop_exact(r: float) -> float:
    """The volume of the 10 × 8 × 4 box with its top loop rounded to radius r, mitred: the
    four edges' prisms of section (1 − π/4) r² over the loop's 36, less their overlaps
    at the four corners, ∫₀ʳ (r − √(r² − t²))² dt = r³ (5/3 − π/2) each."""
    return 320.0 - ((1.0 - math.pi / 4.0) * r * r * 36.0 - 4.0 * r ** 3 * (5.0 / 3.0 - math.pi / 2.0))


def _rounded_box_exact(r: float) -> float:
    """The volume of the 10 × 8 × 4 box with all its edges rounded to radius r: the box
    shrunk by r on every side, swept by the ball (Steiner's formula)."""
    a, b, c = 10.0 - 2.0 * r, 8.0 - 2.0 * r, 4.0 - 2.0 * r
    return a * b * c + 2.0 * r * (a * b + b * c + c * a) + math.pi * r * r * (a + b + c) + 4.0 / 3.0 * math.pi * r ** 3


@pytest.mark.parametrize("make, selector, law, exact", [
    (_box, ">Z", laws.constant(1.0), _box_top_loop_exact(1.0)),
    (_box, ">Z", laws.chord(1.5), _box_top_loop_exact(1.5 / math.sqrt(2.0))),
    (_pentagon, ">Z", laws.constant(1.0), None), (_pentagon, "<Z", laws.chord(1.5), None),
    (_l_prism, ">Z", laws.constant(0.6), None)],
    ids=["box-top", "box-top-chord", "pentagon-top", "pentagon-bottom-chord", "l-prism-top"])
def test_mitred_loops_go_in_place_and_meet_occts_volume(make, selector, law, exact, monkeypatch):
    _assert_in_place_like_occt(make, selector, law, monkeypatch, exact)


@pytest.mark.parametrize("make, law, exact", [(_box, laws.constant(1.0), _rounded_box_exact(1.0)),
                                              (_box, laws.chord(1.5), _rounded_box_exact(1.5 / math.sqrt(2.0))),
                                              (_pentagon, laws.constant(0.8), None)],
                         ids=["box", "box-chord", "pentagon"])
def test_corners_on_spheres_go_in_place_and_meet_occts_volume(make, law, exact, monkeypatch):
    """All edges of a box and of a pentagonal prism, their corners on spheres: put in
    place (in_place, each corner a join of three blends whose edges are the sphere's
    arcs), valid, and of OCCT's fillet's volume (as below)."""
    _assert_in_place_like_occt(make, None, law, monkeypatch, exact)


def _assert_in_place_like_occt(make, selector, law, monkeypatch, exact=None) -> None:
    """Blends meeting in mitres or on spheres are put in with their faces rebuilt in place
    (in_place, the mitres and corners as joins): the in-place path is taken, the solid
    is valid, and its volume is OCCT's fillet's of the same radius (every law gives one
    radius on a prism's right angles) to 2e-9 of the change, each as the sum of its
    faces' shares at eps 1e-13; where the exact volume is known (a box's), ours is that
    to 1e-10 of the change.  (OCCT's box top loop is 1.1e-9 of the change off its exact
    volume, ours 6e-11; the General Fuse path's pieces of a pentagon's oblique sides
    tile their faces only to about 1e-8, and its volume is 4.6e-8 off OCCT's there.)"""
    from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet
    from OCP.BRepGProp import BRepGProp_Domain, BRepGProp_Face, BRepGProp_Vinert
    from OCP.gp import gp_Pnt

    from cq_vrfillet import in_place
    from cq_vrfillet.topology import subshapes
    from OCP.TopAbs import TopAbs_FACE

    def faces_sum(shape) -> float:
        return sum(BRepGProp_Vinert(BRepGProp_Face(f), BRepGProp_Domain(f), gp_Pnt(0.0, 0.0, 1.0), 1e-13).Mass()
                   for f in subshapes(shape, TopAbs_FACE))

    taken = recorded_returns(monkeypatch, in_place, "insert_in_place")
    part = make()
    selected = part.faces(selector).edges() if selector else part.edges()
    solid, edges = part.findSolid().wrapped, [e.wrapped for e in selected.vals()]
    ours = vr.vr_fillet(solid, edges, law)
    assert taken and all(made is not None for made in taken)
    assert cq.Shape.cast(ours).isValid()
    radius = float(law(RIGHT))
    fillet = BRepFilletAPI_MakeFillet(solid)
    for edge in edges:
        fillet.Add(radius, edge)
    theirs = fillet.Shape()
    before, after = faces_sum(solid), faces_sum(ours)
    assert abs(after - faces_sum(theirs)) <= 2e-9 * abs(faces_sum(theirs) - before)
    if exact is not None:
        assert abs(after - exact) <= 1e-10 * abs(exact - before)


def _d_shaft():  # a shaft with a flat: its top loop an arc and a line meeting at two sharp corners
    return cq.Workplane().circle(5).extrude(8).cut(cq.Workplane().center(4, 0).rect(2, 12).extrude(8))


@pytest.mark.parametrize("law", [laws.constant(0.8), laws.chord(1.0)], ids=["constant", "chord"])
def test_a_d_shafts_top_loop_of_two_edges_meets_in_two_mitres(law, monkeypatch):
    """A flat on a round shaft: the top loop is an arc and a line that share both their
    vertices, so the two blends meet in two mitres (before, the second vertex was taken
    for an open end and the sewn shell came out open).  Put in place, valid, tangent,
    with OCCT's face count; for the constant law, OCCT's volume to 1e-8 of the change."""
    from cq_vrfillet import in_place

    taken = recorded_returns(monkeypatch, in_place, "insert_in_place")
    part = _d_shaft()
    before = volume(part.findSolid().wrapped, 1e-12)
    ours = part.edges(">Z").vrfillet(law).val()
    assert taken and all(made is not None for made in taken)
    assert ours.isValid() and len(blend_faces(ours)) == 2 and continuity(ours).ok
    theirs = part.edges(">Z").fillet(float(law(RIGHT))).val()
    assert len(ours.Faces()) == len(theirs.Faces())
    if law.name.startswith("constant"):
        change = volume(theirs.wrapped, 1e-12) - before
        assert abs(volume(ours.wrapped, 1e-12) - before - change) <= 1e-8 * abs(change)


@pytest.mark.parametrize("rounded", ["|Z and >X", "|Z and (>X or >Y)"], ids=["two-rounded", "three-rounded"])
@pytest.mark.parametrize("law", [laws.constant(0.8), laws.chord(1.0)], ids=["constant", "chord"])
def test_chains_across_faces_end_in_mitres(rounded, law, monkeypatch):
    """A box with two (or three) of its vertical edges rounded: its top loop is a chain
    across faces (line, arc, line, …, one blend an edge, joined at cross sections) whose
    ends meet the loop's other edges (or each other) in mitres at the sharp corners.
    Before, a CornerError; now in place, valid, tangent, every law kept, with OCCT's
    face count and (constant law) OCCT's volume to 1e-8 of the change.  Each arc's blend
    is swept along the exact curves of its quarter of a ring (``RingCurves``, turning
    π/2 to 1e-8), turned from one point (``arc_spine``), not marched and fitted."""
    from cq_vrfillet import in_place
    from cq_vrfillet.revolved import RingCurves

    taken = recorded_returns(monkeypatch, in_place, "insert_in_place")
    part = cq.Workplane().box(10, 8, 4).edges(rounded).fillet(1.5)
    before = volume(part.findSolid().wrapped, 1e-12)
    ours = part.edges(">Z").vrfillet(law).val()
    assert taken and all(made is not None for made in taken)
    edges = len(part.edges(">Z").vals())
    report = continuity(ours)
    assert ours.isValid() and len(blend_faces(ours)) == edges and report.ok
    assert [r.law_name for r in report.law_residuals] == [law.name] * edges
    theirs = part.edges(">Z").fillet(float(law(RIGHT))).val()
    assert len(ours.Faces()) == len(theirs.Faces())
    if law.name.startswith("constant"):
        change = volume(theirs.wrapped, 1e-12) - before
        assert abs(volume(ours.wrapped, 1e-12) - before - change) <= 1e-8 * abs(change)
    records = []
    vr.vr_fillet(part.findSolid(), part.edges(">Z").vals(), law, records=records)
    arcs = [record.fit for record in records if isinstance(record.fit, RingCurves)]
    assert len(arcs) == len(part.edges(">Z").edges("%CIRCLE").vals())
    assert all(not arc.closed and abs(arc.span - 0.5 * math.pi) <= 1e-8 for arc in arcs)
    assert all(record.spine.method == "ring" for record in records if isinstance(record.fit, RingCurves))


def test_a_seam_beside_a_rim_is_left_out_and_a_seam_alone_is_named():
    """A cylinder's seam line selected with its top rim: the seam bounds one face (the
    cylinder, on both sides), so it is left out before the two edges' shared vertex
    could be judged a corner (it was a CornerError: a cone's seam and rim, 32 of the
    fuzz's calls), and the result is the rim's fillet alone.  Selected alone, the seam is
    a SelectionError naming it, as OCCT's fillet has no contour there; the part is
    untouched."""
    part = cq.Workplane().circle(3).extrude(5)
    before = volume(part.findSolid().wrapped)
    seam = [e for e in part.edges().vals() if e.geomType() == "LINE"]
    rim = part.edges(">Z").vals()
    both = vr.vr_fillet(part.val(), seam + rim, laws.constant(0.5))
    alone = vr.vr_fillet(part.val(), rim, laws.constant(0.5))
    assert cq.Shape.cast(both).isValid()
    assert abs(volume(both) - volume(alone)) <= 1e-12 * before and volume(both) < before
    with pytest.raises(vr.SelectionError, match=r"edge \d+ \(midpoint \[3\.0, 0\.0, 2\.5\]\): .*bounds 1 face\(s\)"):
        vr.vr_fillet(part.val(), seam, laws.constant(0.5))
    assert volume(part.findSolid().wrapped) == before


@pytest.mark.parametrize("scale", [0.001, 1000.0], ids=["small", "large"])
def test_mitres_at_a_thousandth_and_a_thousand_times_the_size(scale, monkeypatch):
    """The same corners scaled: a box's mitred top loop is its exact volume to 1e-9 of
    the change at 0.001× and at 1000× (OCCT's fillet is 3e-6 off at 0.001×), and a
    D-shaft's two mitres are traced and go in place at both sizes (at 1000× the trace's
    absolute target once failed it, and the General Fuse path left an open shell)."""
    from cq_vrfillet import in_place, mitres

    traced = recorded_returns(monkeypatch, mitres, "_traced_mitre")
    taken = recorded_returns(monkeypatch, in_place, "insert_in_place")
    box = cq.Workplane().box(10 * scale, 8 * scale, 4 * scale)
    r = 0.8 * scale
    exact = -((1.0 - math.pi / 4.0) * r * r * 36.0 * scale - 4.0 * r ** 3 * (5.0 / 3.0 - math.pi / 2.0))
    before = volume(box.findSolid().wrapped, 1e-13)
    ours = box.edges(">Z").vrfillet(laws.constant(r)).val()
    assert ours.isValid()
    assert abs(volume(ours.wrapped, 1e-13) - before - exact) <= 1e-9 * abs(exact)
    shaft = cq.Workplane().circle(5 * scale).extrude(8 * scale).cut(
        cq.Workplane().center(4 * scale, 0).rect(2 * scale, 12 * scale).extrude(8 * scale))
    result = shaft.edges(">Z").vrfillet(laws.constant(r)).val()
    assert result.isValid() and len(result.Faces()) == len(shaft.edges(">Z").fillet(r).val().Faces())
    assert len(traced) == 6 and all(made is not None for made in traced)
    assert len(taken) == 2 and all(made is not None for made in taken)


def test_a_box_less_a_sphere_at_its_corner_rounds_every_edge_and_the_pole_corner():
    """A box less a sphere centred on one of its corners, every edge: the box's vertical
    edge there ends at the sphere's pole, a vertex of that edge, two rims and the
    sphere's degenerate edge.  The degenerate edge is left out of the corner's edges
    (``mitres._edges_at``, the chain end's tangent test) and out of the rebuilt sphere's
    loop (``in_place.plan._through_poles``), so the corner is a sphere like the other
    two; the rims' contact circles on the sphere are not its parallels, and get fitted
    pcurves (``pcurves._fitted_circle_pcurve``: OCCT's projection missed by 1.1e-7,
    past the continuity check's 1e-7).  A CornerError before.  Valid, tangent, every
    blend on the ball to 1e-8 (1.9e-9 measured: the blends' rows), each corner sphere's
    centre r from three faces to the continuity limit (the box's corners 3e-14, the rims'
    4.3e-8: the sphere is fitted to the three blends' sections there); OCCT's volume to
    2e-6 of the change (5.0e-7: its boundaries gap by 9.8e-6)."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface as Adaptor
    from conftest import nearest_faces, on_the_ball, point_distance

    part = cq.Workplane().box(10, 10, 10).cut(cq.Workplane().sphere(6).translate((5, 5, 5)))
    base, r = part.val().Faces(), 0.5

    ours = part.edges().vrfillet(laws.constant(r)).val()
    assert ours.isValid()
    report = continuity(ours)
    assert report.ok and report.worst_gap <= 1e-7 and report.worst_angle <= 1e-6
    blends = [ours.Faces()[i] for i in blend_faces(ours)]
    assert len(blends) == 15
    assert all(on_the_ball(face, base, r) <= 1e-8 for face in blends)
    spheres = [Adaptor(f.wrapped).Sphere() for f in ours.Faces() if f.geomType() == "SPHERE"
               and abs(Adaptor(f.wrapped).Sphere().Radius() - r) < 1e-9]
    assert len(spheres) == 10  # the seven box corners left and three where the rims meet its edges
    for sphere in spheres:
        centre = sphere.Location().Coord()
        assert all(abs(point_distance(face, centre) - r) <= 1e-7 for face in nearest_faces(base, centre, 3))
    theirs = part.edges().fillet(r).val()
    change = volume(ours.wrapped) - volume(part.val().wrapped)
    assert abs(volume(ours.wrapped) - volume(theirs.wrapped)) <= 2e-6 * abs(change)


def test_a_rims_contact_circle_on_a_sphere_gets_a_pcurve_within_1e_9():
    """A circle on a sphere about another axis than the sphere's (a rim's contact circle
    on the sphere the rim is cut by) is not a parallel: ``circle_pcurve`` fits it over
    the span asked for, the sphere along it within 1e-9 of the circle's radius of it at
    1001 points (1.2e-9 measured);
    OCCT's projection (``GeomProjLib.Curve2d``) misses by over 1e-7 at any tolerance
    asked.  Without a span, and on a face the circle does not lie on, None."""
    from OCP.GeomProjLib import GeomProjLib
    from cq_vrfillet.pcurves import circle_curve, circle_pcurve

    ball = cq.Workplane().sphere(6).translate((5, 5, 5)).val().Faces()[0]
    d = 0.46
    circle = (np.array([5.0, 5.0 - d, 5.0]), np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]),
              math.sqrt(36.0 - d * d))
    span = (2.2, 3.9)
    pcurve = circle_pcurve(ball.wrapped, circle, span=span)
    assert pcurve is not None
    surface = BRepAdaptor_Surface(ball.wrapped)
    curve = circle_curve(circle)
    ts = np.linspace(*span, 1001)
    misses = [surface.Value(*pcurve.Value(float(t)).Coord()).Distance(curve.Value(float(t))) for t in ts]
    assert max(misses) <= 1e-9 * circle[3]
    from OCP.BRep import BRep_Tool
    theirs = GeomProjLib.Curve2d_s(curve, span[0], span[1], BRep_Tool.Surface_s(ball.wrapped), 1e-11)
    misses = [surface.Value(*theirs.Value(float(t)).Coord()).Distance(curve.Value(float(t))) for t in ts]
    assert max(misses) > 1e-8
    assert circle_pcurve(ball.wrapped, circle) is None
    plate = cq.Workplane().box(20, 20, 1).faces(">Z").val()
    assert circle_pcurve(plate.wrapped, circle, span=span) is None


@pytest.mark.parametrize("name", ["box", "hexagonal prism"])
def test_a_chamfered_top_then_every_edge_ends_four_blends_on_one_sphere(name, monkeypatch):
    """A box's (or a hexagonal prism's) top edges chamfered, then every edge filleted:
    where a side edge meets the chamfered loop four faces meet (two sides, two
    chamfers) and four edges, and the chamfers being alike, one ball touches all four.
    The four blends end on its sphere as three do at a corner of three faces
    (``mitres._sphere_corner``, ``_sphere_patch``: a spherical quadrilateral).  Before,
    a CornerError.  The result has OCCT's faces (42, 62), every blend on the ball to
    1e-9 (1e-14 measured), every sphere's centre r from its three or four faces to 1e-9
    (1e-13), and the General Fuse's insertion makes the in-place one's volume to 1e-7 of
    the change (2.6e-10 on the box, 6.7e-8 on the prism, whose plain every edge differs
    by 3.5e-8 the two ways).  OCCT closes the four-face corners with patches of its own, not
    spheres: the volumes agree to 5e-4 of the change (1.6e-4 and 1.5e-5)."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface as Adaptor
    from conftest import on_the_ball, point_distance
    from cq_vrfillet import topology

    part = (cq.Workplane().box(20, 14, 8) if name == "box" else cq.Workplane().polygon(6, 20).extrude(10))
    part = part.faces(">Z").chamfer(1.5)
    base, r = part.val().Faces(), 0.4
    corners = {"box": 4, "hexagonal prism": 6}[name]

    ours = part.edges().vrfillet(laws.constant(r)).val()
    theirs = part.edges().fillet(r).val()
    assert ours.isValid() and len(ours.Faces()) == len(theirs.Faces())
    assert continuity(ours).ok
    assert all(on_the_ball(ours.Faces()[index], base, r) <= 1e-9 for index in blend_faces(ours))
    spheres = [Adaptor(f.wrapped).Sphere() for f in ours.Faces() if f.geomType() == "SPHERE"]
    assert len(spheres) == 3 * corners  # the bottom's corners, the top's and the four-face ones
    four = 0
    for sphere in spheres:
        centre = sphere.Location().Coord()
        distances = sorted(point_distance(face, centre) - r for face in base)
        touching = sum(abs(d) <= 1e-9 for d in distances)
        assert touching in (3, 4) and sphere.Radius() == pytest.approx(r, abs=1e-12)
        four += touching == 4
    assert four == corners
    change = volume(ours.wrapped, 1e-13) - volume(part.val().wrapped, 1e-13)
    monkeypatch.setattr(topology, "IN_PLACE", False)
    fused = part.edges().vrfillet(laws.constant(r)).val()
    assert fused.isValid() and len(fused.Faces()) == len(ours.Faces())
    assert abs(volume(fused.wrapped, 1e-13) - volume(ours.wrapped, 1e-13)) <= 1e-7 * abs(change)
    assert abs(volume(ours.wrapped) - volume(theirs.wrapped)) <= 5e-4 * abs(change)


def test_a_pyramids_apex_ends_four_blends_on_a_sphere_where_one_ball_touches_its_faces():
    """A square pyramid's every edge: its apex is a corner of four faces whose ball
    exists, and the four blends end on its sphere, OCCT's 18 faces.  A rectangular
    pyramid's faces slope two ways, no ball touches all four at the apex, and the
    CornerError says so, naming the vertex; the part is untouched."""
    square = cq.Workplane().add(cq.Solid.makeWedge(10, 6, 10, 5, 5, 5, 5))
    ours = square.edges().vrfillet(laws.constant(0.3)).val()
    assert ours.isValid() and continuity(ours).ok
    assert len(ours.Faces()) == len(square.edges().fillet(0.3).val().Faces()) == 18
    oblong = cq.Workplane().add(cq.Solid.makeWedge(10, 6, 8, 5, 4, 5, 4))
    before = volume(oblong.val().wrapped)
    with pytest.raises(CornerError, match=r"no ball of radius 0\.3 touches the 4 faces at the vertex at "
                                          r"\[5\.0, 6\.0, 4\.0\]"):
        oblong.edges().vrfillet(laws.constant(0.3))
    assert volume(oblong.val().wrapped) == before


def test_a_spoke_meets_a_hub_in_a_mitre_whose_caps_lie_on_the_rim_and_a_spoke():
    """A spoked wheel's top: one arc of its hub between two spokes and the spokes' two
    top edges beside it.  Each spoke edge meets the hub arc in a mitre (their third edge,
    the spoke's foot on the hub, not selected) and ends at the rim's inner cylinder,
    which does not cover the blend's corner there: a cap on the cylinder fills it, and
    its side across the cylinder had no pcurve there, so the rebuilt cylinder face was
    not valid and the call a CornerError.  The side now gets a projected one
    (``in_place.pieces._projected_pcurve``).  Valid, OCCT's 38 faces, tangent, the hub
    arc's blend on the ball (4.7 from the axis, 0.3 below the top) to 1e-9 (8e-12
    measured), the volume removed OCCT's to 1e-5 of it (1.6e-6: the cut across the
    rim's cylinder lies on it only to its intersection's 2e-6)."""
    from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet
    from OCP.TopAbs import TopAbs_FACE
    from conftest import ball_residual, on_the_ball
    from cq_vrfillet.topology import subshapes
    from cq_vrfillet.volumes import faces_volume
    from everyday_parts import spoked_wheel

    wheel = spoked_wheel()
    r = 0.3
    top = wheel.faces(">Z").edges().vals()
    hub = [e for e in top if e.geomType() == "CIRCLE" and abs(e.radius() - 5.0) < 1e-9]
    arc = min(hub, key=lambda e: np.linalg.norm(np.array(e.positionAt(0.5).toTuple()) - (-1.9134, -4.6194, 4.0)))
    ends = [np.array(p.toTuple()) for p in (arc.startPoint(), arc.endPoint())]
    spokes = [e for e in top if e.geomType() == "LINE" and
              min(np.linalg.norm(np.array(p.toTuple()) - q) for p in (e.startPoint(), e.endPoint()) for q in ends) < 1e-9]
    assert len(spokes) == 2
    picked = [arc] + spokes
    ours = cq.Shape.cast(vr.vr_fillet(wheel.val().wrapped, [e.wrapped for e in picked], laws.constant(r)))
    occt = BRepFilletAPI_MakeFillet(wheel.val().wrapped)
    for edge in picked:
        occt.Add(r, edge.wrapped)
    theirs = cq.Shape.cast(occt.Shape())
    assert ours.isValid() and len(ours.Faces()) == len(theirs.Faces()) == 38
    assert continuity(ours).ok
    base = wheel.val().Faces()
    blends = [ours.Faces()[i] for i in blend_faces(ours)]
    round_hub = [f for f in blends if abs(math.hypot(*f.Center().toTuple()[:2]) - 4.85) < 0.2]
    assert len(round_hub) == 1
    assert ball_residual(round_hub[0], r, lambda c: (c[2] - (4.0 - r), math.hypot(c[0], c[1]) - (5.0 - r))) <= 1e-9
    assert all(on_the_ball(face, base, r) <= 1e-9 for face in blends if face is not round_hub[0])
    origin = np.zeros(3)

    def removed(shape) -> float:
        return (faces_volume(subshapes(shape.wrapped, TopAbs_FACE), origin)
                - faces_volume(subshapes(wheel.val().wrapped, TopAbs_FACE), origin))

    assert abs(removed(ours) - removed(theirs)) <= 1e-5 * abs(removed(theirs))
