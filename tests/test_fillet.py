"""The filleted solid: validity, volumes, continuity, the law on the blend, front ends, STEP."""

from __future__ import annotations

import math

import cadquery as cq
import numpy as np
import pytest
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepTools import BRepTools
from OCP.GeomAbs import GeomAbs_SurfaceType
from OCP.gp import gp_Pnt

from conftest import tetrahedron

import cq_vrfillet as vr
from cq_vrfillet import laws, topology
from cq_vrfillet.check import blend_faces, continuity, law_residuals
from cq_vrfillet.topology import CornerError, volume

GAP, ANGLE, LAW = 1e-7, 1e-6, 1e-7


def box_edge():
    return cq.Workplane().box(10, 6, 4).edges(">Z and >X")


def top_ring():
    return cq.Workplane().circle(3).extrude(5).edges(">Z")


def l_block_inner_edge():
    block = cq.Workplane("XZ").polyline([(0, 0), (8, 0), (8, 2), (2, 2), (2, 6), (0, 6)]).close().extrude(-5)
    return block.edges(cq.selectors.NearestToPointSelector((2, 2.5, 2)))


def cylinder_on_plate_ring():
    plate = cq.Workplane().box(40, 40, 4).translate((0, 0, -2)).rotate((0, 0, 0), (0, 1, 0), 30)
    part = plate.union(cq.Workplane().circle(3).extrude(20).translate((0, 0, -10)))
    return part.edges("%ELLIPSE").edges(cq.selectors.NearestToPointSelector((0, 0, 0)))


def two_cylinder_rings():
    part = (cq.Workplane("XY").circle(3).extrude(10, both=True)
            .union(cq.Workplane("YZ").circle(2).extrude(10, both=True)))
    return part.edges("%BSPLINE")


def _assert_good_blend(result: cq.Shape, law, convex: bool, before: float) -> None:
    assert result.isValid()
    after = volume(result.wrapped)
    assert (after < before) if convex else (after > before)
    report = continuity(result)
    assert report.edges, "the blend's boundaries are tangent edges and must be checked"
    assert report.worst_gap <= GAP, report.to_dict()["worst"]
    assert report.worst_angle <= ANGLE, report.to_dict()["worst"]
    residuals = law_residuals(result, law)
    assert residuals, "the blend face is found on the result"
    assert max(r.law for r in residuals) <= LAW
    assert max(r.skew for r in residuals) <= 1e-6


def _occt_blend_distance(ours: cq.Shape, theirs: cq.Shape) -> float:
    """Largest distance from points of our blend faces to OCCT's fillet faces."""
    occ_faces = [f for f in theirs.Faces()
                 if BRepAdaptor_Surface(f.wrapped).GetType() not in (GeomAbs_SurfaceType.GeomAbs_Plane,)]
    worst = 0.0
    for index in blend_faces(ours):
        face = ours.Faces()[index]
        u0, u1, v0, v1 = BRepTools.UVBounds_s(face.wrapped)
        surface = BRepAdaptor_Surface(face.wrapped)
        for u in np.linspace(u0, u1, 5):
            for v in np.linspace(v0, v1, 9):
                vertex = BRepBuilderAPI_MakeVertex(surface.Value(u, v)).Vertex()
                worst = max(worst, min(BRepExtrema_DistShapeShape(vertex, f.wrapped).Value() for f in occ_faces))
    return worst


@pytest.mark.parametrize("make, convex", [(box_edge, True), (top_ring, True), (l_block_inner_edge, False)],
                         ids=["box-edge", "cylinder-top-ring", "concave-L-edge"])
def test_constant_law_matches_occt_fillet(make, convex):
    law = laws.constant(1.0)
    before = volume(make().findSolid().wrapped)
    ours = make().vrfillet(law).val()
    _assert_good_blend(ours, law, convex, before)
    theirs = make().fillet(1.0).val()
    assert volume(ours.wrapped) == pytest.approx(volume(theirs.wrapped), rel=1e-6)
    assert _occt_blend_distance(ours, theirs) <= 1e-5


@pytest.mark.parametrize("kind", ["spherical", "circular"])
@pytest.mark.parametrize("law", [laws.arc_length(1.0), laws.chord(1.5), laws.power(1.0, 2.0, r_max=3.0)],
                         ids=["arc-length", "chord", "power2-rmax"])
def test_variable_laws_on_a_box_edge(law, kind):
    before = volume(box_edge().findSolid().wrapped)
    result = box_edge().vrfillet(law, kind=kind).val()
    _assert_good_blend(result, law, True, before)
    # a 90° edge has θ = π/2 everywhere: the removed section is (1 − π/4) r² over the length 6
    r = float(law(math.pi / 2))
    assert volume(result.wrapped) == pytest.approx(before - (1 - math.pi / 4) * r * r * 6.0, rel=1e-8)


@pytest.mark.parametrize("law", [laws.power(1.0, -1.0), laws.constant(1.0), laws.arc_length(1.0),
                                 laws.range_distance(1.0), laws.power(1.0, 1.4), laws.power(1.0, 2.0)],
                         ids=["c*theta", "constant", "c/theta", "c/tan", "c/theta^1.4", "c/theta^2"])
def test_cylinder_on_inclined_plate_ring_blend(law):
    before = volume(cylinder_on_plate_ring().findSolid().wrapped)
    result = cylinder_on_plate_ring().vrfillet(law).val()
    _assert_good_blend(result, law, False, before)
    assert len(blend_faces(result)) == 1


def test_constant_ring_on_inclined_plate_is_the_rolling_ball_envelope():
    """Every point of a constant-radius blend is at distance r from the ball's spine.
    (OCCT's own fillet of this edge strays from it by ~3e-3, so it is no reference here.)"""
    from cq_vrfillet.edges import edge_surfaces

    selection = cylinder_on_plate_ring()
    edge = selection.val()
    setup = edge_surfaces(selection.findSolid(), edge)
    spine = vr.march_spine(setup.P, setup.Q, laws.constant(1.0), edge, max_turn=math.radians(0.25))
    result = cylinder_on_plate_ring().vrfillet(laws.constant(1.0)).val()
    face = result.Faces()[blend_faces(result)[0]]
    u0, u1, v0, v1 = BRepTools.UVBounds_s(face.wrapped)
    surface = BRepAdaptor_Surface(face.wrapped)
    from scipy.interpolate import make_interp_spline
    from scipy.optimize import minimize_scalar

    closed = np.vstack([spine.points, spine.points[:1]])
    arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))]
    curve = make_interp_spline(arc, closed, k=3, bc_type="periodic")
    worst = 0.0
    for u in np.linspace(u0, u1, 7):
        for v in np.linspace(v0, v1, 40):
            p = np.array(surface.Value(u, v).Coord())
            k = int(np.argmin(np.linalg.norm(spine.points - p, axis=1)))
            lo, hi = arc[max(k - 1, 0)], arc[min(k + 1, len(arc) - 1)]
            best = minimize_scalar(lambda x: float(np.linalg.norm(curve(x) - p)), bounds=(lo, hi),
                                   method="bounded", options={"xatol": 1e-12}).fun
            worst = max(worst, abs(best - 1.0))
    assert worst < 1e-6


@pytest.mark.parametrize("law", [laws.constant(0.5), laws.arc_length(1.0, r_max=8.0)], ids=["constant", "arc-eps"])
def test_two_cylinders_rings_are_tangent_chains(law):
    selection = two_cylinder_rings()
    assert len(selection.vals()) == 6  # two rings, split at the cylinders' seams into 4 and 2 edges
    before = volume(selection.findSolid().wrapped)
    result = two_cylinder_rings().vrfillet(law).val()
    _assert_good_blend(result, law, False, before)
    assert len(blend_faces(result)) == 2


def test_input_shape_and_workplane_are_unchanged():
    selection = box_edge()
    solid = selection.findSolid()
    snapshot = (volume(solid.wrapped), len(solid.Faces()), len(solid.Edges()), BRepTools.Write_s  and
                _brep_text(solid))
    stack = list(selection.objects)
    selection.vrfillet(laws.arc_length(1.0))
    assert (volume(solid.wrapped), len(solid.Faces()), len(solid.Edges()), _brep_text(solid)) == snapshot
    assert selection.objects == stack


def _brep_text(shape: cq.Shape) -> str:
    import tempfile

    with tempfile.NamedTemporaryFile(suffix=".brep") as handle:
        BRepTools.Write_s(shape.wrapped, handle.name)
        return open(handle.name).read()


def test_step_round_trip_keeps_validity_faces_and_volume(tmp_path):
    result = cylinder_on_plate_ring().vrfillet(laws.arc_length(1.0))
    path = tmp_path / "ring.step"
    cq.exporters.export(result, str(path))
    back = cq.importers.importStep(str(path)).val()
    assert back.isValid()
    assert len(back.Faces()) == len(result.val().Faces())
    assert volume(back.wrapped) == pytest.approx(volume(result.val().wrapped), rel=1e-6)
    assert continuity(back).worst_gap <= GAP


def test_invoke_form_and_build123d_front_ends():
    import build123d as bd

    law = laws.arc_length(1.0)
    via_method = box_edge().vrfillet(law).val()
    via_invoke = box_edge().invoke(vr.vrfillet_op(law)).val()
    assert volume(via_invoke.wrapped) == pytest.approx(volume(via_method.wrapped), rel=1e-12)

    from cq_vrfillet.build123d import vr_fillet as bd_vr_fillet

    with bd.BuildPart() as builder:
        bd.Box(10, 6, 4)
        edge = builder.edges().filter_by(bd.Axis.Y).sort_by(bd.Axis.Z)[-1]
        bd_vr_fillet(edge, law)
    assert builder.part.is_valid
    # (build123d's .volume uses OCCT's plain Gauss rule, ~1e-6 off on NURBS faces: integrate adaptively)
    assert volume(builder.part.wrapped) == pytest.approx(volume(via_method.wrapped), rel=1e-9)

    box = bd.Box(10, 6, 4)
    algebra = bd_vr_fillet(box.edges().filter_by(bd.Axis.Y).sort_by(bd.Axis.Z)[-1], law)
    assert algebra.is_valid
    assert volume(algebra.wrapped) == pytest.approx(volume(builder.part.wrapped), rel=1e-9)


def test_errors_name_what_is_wrong():
    with pytest.raises(vr.SelectionError, match="no edges selected"):
        cq.Workplane().box(2, 2, 2).vrfillet(laws.constant(0.2))
    with pytest.raises(CornerError, match="have radii 0.707107, 0.590749, 0.538973 there; one sphere cannot"):
        tetrahedron().edges().vrfillet(laws.chord(1.0))  # three angles at a corner
    with pytest.raises(vr.SelectionError, match="kind"):
        box_edge().vrfillet(laws.constant(0.5), kind="elliptic")
    assert issubclass(CornerError, vr.VRFilletError)


@pytest.fixture(scope="module")
def part_11752():
    """The real machined part of shared/parts (1018 faces, an outer shell and two voids)."""
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "shared" / "parts" / "11752.stp"
    if not path.exists():
        pytest.skip(f"{path} not found")
    return cq.importers.importStep(str(path)).findSolid()


def _blend_edge_indices(shape: cq.Shape) -> list:
    """Edges bounding our blend faces (the part's own tangent edges are not ours to judge)."""
    blend = [shape.Faces()[i] for i in blend_faces(shape)]
    return [i for i, e in enumerate(shape.Edges()) if any(any(e.isSame(x) for x in f.Edges()) for f in blend)]


@pytest.mark.parametrize("index, convex", [(6, False), (325, True)], ids=["concave-ring", "convex-ring"])
def test_real_step_part_edge(part_11752, index, convex):
    """Fillet a sharp plane/cylinder edge of a part written by another CAD system."""
    edge = part_11752.Edges()[index]
    law = laws.chord(0.3)
    before = volume(part_11752.wrapped)
    result = cq.Shape.cast(vr.vr_fillet(part_11752, [edge], law))
    assert result.isValid()
    assert (volume(result.wrapped) < before) if convex else (volume(result.wrapped) > before)
    report = continuity(result, edges=_blend_edge_indices(result))
    assert report.edges and report.worst_gap <= GAP and report.worst_angle <= ANGLE
    assert max(r.law for r in law_residuals(result, law)) <= LAW
    assert len(part_11752.Faces()) == 1018  # the input is untouched


def test_one_edge_of_a_tangent_loop_fillets_the_whole_loop():
    """The selection is completed along its tangent chain, as OCCT's fillet does: one top edge
    of a rounded box gives the whole top loop."""
    rounded = cq.Workplane().box(20, 20, 5).edges("|Z").fillet(3)
    result = rounded.faces(">Z").edges("%LINE").edges(">X").vrfillet(laws.constant(0.5)).val()
    assert result.isValid() and len(blend_faces(result)) == 8


def test_edges_apart_on_one_tangent_loop_make_one_blend():
    """Two arcs of a rounded box's bottom loop, apart in the selection, are one tangent
    chain: the loop's one blend fillets both (OCCT's fillet makes one contour of them
    too), the solid that one of them alone gives: the same faces and volume to 1e-12,
    and OCCT's volume to 1e-6."""
    rounded = cq.Workplane().box(10.5, 9.2, 5.7).edges("|Z").fillet(2.35)
    arcs = rounded.faces("<Z").edges("%CIRCLE").edges(">Y")
    assert len(arcs.vals()) == 2
    both = arcs.vrfillet(laws.constant(1.0)).val()
    one = arcs.edges(">X").vrfillet(laws.constant(1.0)).val()
    assert both.isValid() and len(blend_faces(both)) == len(blend_faces(one)) == 8
    assert len(both.Faces()) == len(one.Faces())
    assert volume(both.wrapped) == pytest.approx(volume(one.wrapped), rel=1e-12)
    assert volume(both.wrapped) == pytest.approx(volume(arcs.fillet(1.0).val().wrapped), rel=1e-6)


def half_rounded_top_chain():
    """A box with one vertical edge rounded: its top edges at +Y and +X continue each other
    over the arc along the top face while the side face changes (plane, cylinder, plane),
    and the chain ends at two sharp corners, where the -X and -Y faces trim it."""
    return cq.Workplane().box(20, 14, 6).edges("|Z and >X and >Y").fillet(3.0).edges(">Z and >Y")


def boss_foot_chain():
    """A boss with its two front vertical edges rounded, standing on a plate flush with the
    plate's back face: the concave foot runs side, arc, front, arc, side and ends at the
    back face."""
    plate = cq.Workplane().box(30, 20, 4)
    boss = cq.Workplane().box(10, 8, 6).translate((0, 6, 5)).edges("|Z and <Y").fillet(2.0)
    return plate.union(boss).edges(cq.selectors.BoxSelector((-6, 1, 1.9), (6, 11, 2.1)))


@pytest.mark.parametrize("law", [laws.constant(1.0), laws.arc_length(1.2), laws.chord(1.5)],
                         ids=["constant", "arc-length", "chord"])
@pytest.mark.parametrize("make, convex, segments", [(half_rounded_top_chain, True, 3), (boss_foot_chain, False, 5)],
                         ids=["convex-top", "concave-foot"])
def test_open_tangent_chain_across_faces(make, convex, segments, law, tmp_path):
    """An open chain whose other face changes from edge to edge: one blend per edge, meeting
    tangentially at the joins, the end segments trimmed by the end faces (convex) or capped
    on them (concave); with a constant law the same solid as OCCT's fillet of the chain."""
    selection = make()
    assert len(selection.vals()) == (1 if convex else segments)  # the convex selection is completed
    before = volume(selection.findSolid().wrapped)
    result = selection.vrfillet(law).val()
    _assert_good_blend(result, law, convex, before)
    assert len(blend_faces(result)) == segments
    if law.name.startswith("constant"):
        theirs = make().fillet(1.0).val()
        assert len(result.Faces()) == len(theirs.Faces())
        assert volume(result.wrapped) == pytest.approx(volume(theirs.wrapped), rel=1e-6)
        assert _occt_blend_distance(result, theirs) <= 1e-5
    path = tmp_path / "chain.step"
    cq.exporters.export(cq.Workplane().add(result), str(path))
    back = cq.importers.importStep(str(path)).val()
    assert back.isValid() and volume(back.wrapped) == pytest.approx(volume(result.wrapped), rel=1e-9)


def boss_corner():
    """A boss's convex vertical edge: at its foot the end face is the plate's top, which
    does not reach under the boss, so the corner the blend opens there needs a cap."""
    solid = (cq.Workplane().box(30, 30, 5, centered=(True, True, False))
             .union(cq.Workplane().workplane(offset=5).rect(4, 6).extrude(3)))
    return solid.edges("|Z").edges(cq.selectors.NearestToPointSelector((2, 3, 6.5)))


def pocket_corner():
    """A pocket's concave vertical edge: at its foot the end face is the pocket's floor,
    which covers the corner the added material sits on, so that corner of the floor goes."""
    block = cq.Workplane().box(30, 30, 10).faces(">Z").workplane().rect(10, 8).cutBlind(-4)
    return block.edges("|Z").edges(cq.selectors.NearestToPointSelector((5, 4, 3)))


@pytest.mark.parametrize("law", [laws.constant(1.0), laws.chord(1.0)], ids=["constant", "chord"])
@pytest.mark.parametrize("make, convex", [(boss_corner, True), (pocket_corner, False)], ids=["boss", "pocket"])
def test_end_face_that_does_not_cover_the_corner_or_covers_it(make, convex, law):
    """Whether the end face is capped or cut follows from whether it covers the corner
    between the vertex and the blend's cut curve, not from the edge's convexity."""
    before = volume(make().findSolid().wrapped)
    result = make().vrfillet(law).val()
    _assert_good_blend(result, law, convex, before)
    if law.name.startswith("constant"):
        theirs = make().fillet(1.0).val()
        assert len(result.Faces()) == len(theirs.Faces())
        assert volume(result.wrapped) == pytest.approx(volume(theirs.wrapped), rel=1e-6)
        assert _occt_blend_distance(result, theirs) <= 1e-5


def rib_toe():
    """A triangular rib standing on a wider plate: the concave edge at the rib's toe ends on the
    rib's side faces, which do not reach along the plate as far as the blend does."""
    plate = cq.Workplane().box(40, 30, 5).translate((0, 0, 2.5))
    rib = cq.Workplane("XZ").polyline([(-5, 5), (15, 5), (-5, 20)]).close().extrude(3).translate((0, 1.5, 0))
    return plate.union(rib).edges(cq.selectors.NearestToPointSelector((15, 0, 5)))


@pytest.mark.parametrize("law", [laws.constant(1.0), laws.chord(1.5)], ids=["constant", "chord"])
def test_concave_edge_whose_end_faces_stop_short(law):
    before = volume(rib_toe().findSolid().wrapped)
    result = rib_toe().vrfillet(law).val()
    _assert_good_blend(result, law, False, before)
    if law.name.startswith("constant"):
        theirs = rib_toe().fillet(1.0).val()
        assert volume(result.wrapped) == pytest.approx(volume(theirs.wrapped), rel=1e-6)


def rounded_box_top_loop():
    return cq.Workplane().box(20, 20, 5).edges("|Z").fillet(3).faces(">Z").edges()


@pytest.mark.parametrize("law", [laws.constant(0.5), laws.arc_length(1.0, r_max=3.0)], ids=["constant", "arc-eps"])
def test_closed_tangent_chain_across_faces(law):
    """A rounded box's top loop: lines and arcs continuing each other along the top face while
    the side face changes (plane, cylinder, plane, ...): one blend face per edge, meeting
    tangentially where the side faces meet."""
    before = volume(rounded_box_top_loop().findSolid().wrapped)
    result = rounded_box_top_loop().vrfillet(law).val()
    _assert_good_blend(result, law, True, before)
    assert len(blend_faces(result)) == 8
    if law.name.startswith("constant"):
        theirs = rounded_box_top_loop().fillet(0.5).val()
        assert volume(result.wrapped) == pytest.approx(volume(theirs.wrapped), rel=1e-6)
        assert _occt_blend_distance(result, theirs) <= 1e-5


@pytest.mark.parametrize("law", [laws.constant(1.0), laws.chord(1.5)], ids=["constant", "chord"])
def test_chains_filleted_at_once_equal_chains_filleted_in_turn(law, caplog):
    """Several chains of one call go into the solid by one split and one sew; the result
    is the solid that filleting them one call at a time gives (volume, faces, blends)."""
    import logging

    def part():
        return cq.Workplane().box(20, 14, 6).faces(">Z").workplane().rect(8, 6).cutBlind(-3)

    solid = part().val()
    # of the vertical edges, the box's 4 convex corners (the pocket's 4 are concave)
    convex = [e for e in solid.Edges() if e.geomType() == "LINE" and abs(e.tangentAt(0.5).z) > 0.99
              and abs(e.Center().x) > 5]
    assert len(convex) == 4
    before = volume(solid.wrapped)
    with caplog.at_level(logging.DEBUG, logger="cq_vrfillet"):
        together = cq.Shape.cast(vr.vr_fillet(solid, convex, law))
    assert "inserting them in turn" not in caplog.text
    assert together.isValid() and volume(together.wrapped) < before
    one_by_one = solid
    for edge in convex:
        mine = min(one_by_one.Edges(), key=lambda e: (e.Center() - edge.Center()).Length)
        one_by_one = cq.Shape.cast(vr.vr_fillet(one_by_one, [mine], law))
    assert len(together.Faces()) == len(one_by_one.Faces())
    assert len(blend_faces(together)) == len(blend_faces(one_by_one)) == 4
    assert volume(together.wrapped) == pytest.approx(volume(one_by_one.wrapped), rel=1e-9)
    report = continuity(together)
    assert report.worst_gap <= GAP and report.worst_angle <= ANGLE


@pytest.mark.parametrize("radius, overlap", [(1.135, True), (0.9, False)])
def test_fillets_wider_together_than_the_face_between_them_are_refused(radius, overlap):
    """The top and bottom edges of a box's front face, 2 high: fillets of 1.135 each
    would overlap on it by 0.27, and the call raises OverlapError (a BallFitError)
    naming both edges, where it once returned a valid-looking solid with blends through
    each other; fillets of 0.9 leave 0.2 between their contact lines, and the result's
    blend faces are apart (measured)."""
    from fuzz_cases import crossing_blends

    box = cq.Workplane().box(10, 6, 2)
    pair = box.edges("|X").edges("<Y").vals()
    assert len(pair) == 2
    solid = box.val()
    if overlap:
        with pytest.raises(vr.OverlapError) as raised:
            vr.vr_fillet(solid, pair, laws.constant(radius))
        assert isinstance(raised.value, vr.BallFitError)
        indices = [solid.Edges().index(e) for e in pair]
        assert all(f"edge {i} " in str(raised.value) for i in indices)
        return
    result = cq.Shape.cast(vr.vr_fillet(solid, pair, laws.constant(radius)))
    assert result.isValid() and len(blend_faces(result)) == 2
    assert crossing_blends(result) is None
    assert volume(result.wrapped) == pytest.approx(volume(solid.wrapped) - 2 * 10 * radius ** 2 * (1 - math.pi / 4),
                                                   rel=1e-7)


@pytest.mark.parametrize("radius, overlap", [(1.2, True), (0.9, False)])
def test_a_convex_and_a_concave_fillet_wider_than_the_riser_between_them(radius, overlap):
    """A step 2 high: its top edge convex, its foot concave, so the two go in as two
    groups and the joint test does not see them together. At r = 1.2 the second one
    finds the riser the first left too narrow and raises BallFitError naming its edge;
    at 0.9 the result is valid and its blend faces are apart (measured)."""
    from fuzz_cases import crossing_blends

    part = cq.Workplane().box(10, 10, 2).translate((0, 0, 1)).union(
        cq.Workplane().box(10, 5, 2).translate((0, 2.5, 3)))
    solid = part.val()
    top = part.edges(cq.selectors.NearestToPointSelector((0, 0, 4))).val()
    foot = part.edges(cq.selectors.NearestToPointSelector((0, 0, 2))).val()
    if overlap:
        with pytest.raises(vr.BallFitError, match=f"edge {solid.Edges().index(foot)} "):
            vr.vr_fillet(solid, [top, foot], laws.constant(radius))
        return
    result = cq.Shape.cast(vr.vr_fillet(solid, [top, foot], laws.constant(radius)))
    assert result.isValid() and len(blend_faces(result)) == 2
    assert crossing_blends(result) is None
    assert volume(result.wrapped) == pytest.approx(volume(solid.wrapped), rel=1e-9)  # one removes what one adds


def test_convex_and_concave_chains_go_in_as_two_groups(caplog):
    """A box's four convex vertical edges and its pocket's four concave ones in one call:
    two joint insertions (the convex group, then the concave one), giving the solid that
    filleting the eight edges one call at a time gives."""
    import logging

    solid = cq.Workplane().box(20, 14, 6).faces(">Z").workplane().rect(8, 6).cutBlind(-3).val()
    vertical = [e for e in solid.Edges() if e.geomType() == "LINE" and abs(e.tangentAt(0.5).z) > 0.99]
    assert len(vertical) == 8
    law = laws.chord(1.5)
    records = []
    with caplog.at_level(logging.DEBUG, logger="cq_vrfillet"):
        together = cq.Shape.cast(vr.vr_fillet(solid, vertical, law, records=records))
    assert "inserting them in turn" not in caplog.text
    assert caplog.text.count("4 chains inserted together") == 2
    assert [r.edge_index for r in records] == [solid.Edges().index(e) for e in vertical]  # the caller's order
    assert sum(r.convex for r in records) == 4
    one_by_one = solid
    for edge in vertical:
        mine = min(one_by_one.Edges(), key=lambda e: (e.Center() - edge.Center()).Length)
        one_by_one = cq.Shape.cast(vr.vr_fillet(one_by_one, [mine], law))
    assert together.isValid()
    assert len(together.Faces()) == len(one_by_one.Faces())
    assert len(blend_faces(together)) == len(blend_faces(one_by_one)) == 8
    assert volume(together.wrapped) == pytest.approx(volume(one_by_one.wrapped), rel=1e-9)
    report = continuity(together)
    assert report.worst_gap <= GAP and report.worst_angle <= ANGLE


@pytest.mark.parametrize("part", ["box edge", "rib toe", "boss corner"])
def test_blend_trimmed_by_its_cut_curves_equals_the_split_blend(part, monkeypatch):
    """An open blend is trimmed by its cut curves' pcurves into a face; splitting it by
    the end faces instead (the fallback) gives the same solid: valid, the same faces,
    the same volume to 1e-9 and both within the continuity limits.  (The General Fuse
    path: the in-place insertion, ``IN_PLACE``, is off.)"""
    monkeypatch.setattr(topology, "IN_PLACE", False)
    selection = {"box edge": box_edge, "rib toe": rib_toe, "boss corner": boss_corner}[part]()
    solid, edges = selection.findSolid(), selection.vals()
    law = laws.chord(1.5)
    monkeypatch.setattr(topology, "_stitched_solid", lambda *args: None)  # the blend is sewn in
    calls = []
    trim = topology._trimmed_blend
    monkeypatch.setattr(topology, "_trimmed_blend", lambda *args: calls.append(trim(*args)) or calls[-1])
    trimmed = cq.Shape.cast(vr.vr_fillet(solid, edges, law))
    assert calls and all(face is not None for face in calls)  # the direct trim was taken
    monkeypatch.setattr(topology, "_trimmed_blend", lambda *args: None)
    split = cq.Shape.cast(vr.vr_fillet(solid, edges, law))
    assert trimmed.isValid() and split.isValid()
    assert len(trimmed.Faces()) == len(split.Faces())
    assert volume(trimmed.wrapped) == pytest.approx(volume(split.wrapped), rel=1e-9)
    for result in (trimmed, split):
        report = continuity(result)
        assert report.worst_gap <= GAP and report.worst_angle <= ANGLE


@pytest.mark.parametrize("part", ["box edge", "top ring", "two rims", "plate ring", "opposite edges", "L edge",
                                  "boss corner"])
def test_blend_bounded_by_the_split_edges_equals_the_sewn_blend(part, monkeypatch):
    """A blend face is bounded by the very edges the split left on its base and end
    faces, an end face that does not cover its corner takes the blend's cut curve in
    place of its two edges at the vertex (the face it and a cap make), and the solid is
    put together without sewing (the split's pieces kept as the General Fuse turned
    them, also where no face is left untouched).  That solid equals the sewn one, capped
    and unified: both valid, the same faces, each blend sharing its boundary edges with its
    neighbours (no free edge), the same volume to 1e-9 and both within the continuity
    limits.  Closed chains are put in by the General Fuse here (``IN_PLACE`` off): the
    in-place insertion is compared with it in ``test_in_place.py``."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.TopAbs import TopAbs_EDGE

    monkeypatch.setattr(topology, "IN_PLACE", False)
    selection = {"box edge": box_edge, "top ring": top_ring,
                 "two rims": lambda: cq.Workplane().box(30, 12, 4).faces(">Z").workplane()
                 .pushPoints([(-7, 0), (7, 0)]).hole(3.0).faces(">Z").edges("%CIRCLE"),
                 "plate ring": cylinder_on_plate_ring,
                 # the two blends reach all six faces: no face is left untouched to turn others by
                 "opposite edges": lambda: cq.Workplane().box(10, 6, 4).edges(">Z and >X or <Z and <X"),
                 # ends whose faces do not cover the corner: each end face grows over it
                 "L edge": l_block_inner_edge, "boss corner": boss_corner}[part]()
    solid, edges = selection.findSolid(), selection.vals()
    law = laws.chord(1.0)
    made = []
    stitch = topology._stitched_solid
    monkeypatch.setattr(topology, "_stitched_solid", lambda *args: made.append(stitch(*args)) or made[-1])
    stitched = cq.Shape.cast(vr.vr_fillet(solid, edges, law))
    assert made and all(m is not None for m in made)  # no insertion was sewn
    monkeypatch.setattr(topology, "_stitched_solid", lambda *args: None)
    sewn = cq.Shape.cast(vr.vr_fillet(solid, edges, law))
    assert BRepCheck_Analyzer(stitched.wrapped).IsValid() and sewn.isValid()
    assert len(stitched.Faces()) == len(sewn.Faces())
    assert volume(stitched.wrapped) == pytest.approx(volume(sewn.wrapped), rel=1e-9)
    for result in (stitched, sewn):
        report = continuity(result)
        assert report.worst_gap <= GAP and report.worst_angle <= ANGLE
    for _, faces in made:  # each blend's every edge (but its seam) is between it and one other face
        for face in faces:
            for edge in topology.subshapes(face, TopAbs_EDGE):
                if BRep_Tool.IsClosed_s(edge, face):
                    continue
                neighbours = topology.adjacency(stitched.wrapped).faces_of_edge(edge)
                assert len(neighbours) == 2 and any(f.IsSame(face) for f in neighbours)


@pytest.mark.parametrize("sewn", [False, True], ids=["stitched", "sewn"])
def test_the_check_sees_the_sharpened_pcurves(sewn, monkeypatch):
    """The insertion's validity check runs after the blend's pcurves on its base faces are
    sharpened: a sharpening that left an edge flagged as not same-parameter is caught
    (the result is repaired or refused, never returned invalid), by either way of
    putting the solid together.  (The final continuity check measures distances: it
    would not see this.)"""
    from OCP.BRep import BRep_Builder
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.TopAbs import TopAbs_EDGE

    from cq_vrfillet import topology

    sharpen = topology.sharpen_pcurves
    spoilt = []

    def spoiling(solid, blend_face, *args, **kwargs):
        sharpen(solid, blend_face, *args, **kwargs)
        edge = topology.subshapes(blend_face, TopAbs_EDGE)[1]  # a linkage edge, on a base face too
        BRep_Builder().SameParameter(edge, False)
        spoilt.append(edge)

    monkeypatch.setattr(topology, "sharpen_pcurves", spoiling)
    if sewn:
        monkeypatch.setattr(topology, "_stitched_solid", lambda *args: None)
    selection = box_edge()
    try:
        result = vr.vr_fillet(selection.findSolid(), selection.vals(), laws.chord(1.0))
    except vr.TopologyError:
        result = None
    assert spoilt
    assert result is None or BRepCheck_Analyzer(result).IsValid()


@pytest.mark.parametrize("part", ["box edge", "top ring", "rib toe", "boss corner", "pocket corner", "L edge"])
def test_volume_change_from_the_changed_faces_equals_the_whole_volumes(part, monkeypatch):
    """Each insertion measures its volume change on the faces it changed, the reached faces
    integrated before the split; that equals the difference of the two whole volumes
    (to 1e-7 of the change), and has the sign the edge's convexity says."""
    from cq_vrfillet import fillet as fillet_module

    selection = {"box edge": box_edge, "top ring": top_ring, "rib toe": rib_toe, "boss corner": boss_corner,
                 "pocket corner": pocket_corner, "L edge": l_block_inner_edge}[part]()
    measured = []
    insert = fillet_module.insert_blend_chain

    def spy(shape, *args, **kwargs):
        solid, change = insert(shape, *args, **kwargs)
        measured.append((change, volume(solid) - volume(shape)))
        return solid, change

    monkeypatch.setattr(fillet_module, "insert_blend_chain", spy)
    vr.vr_fillet(selection.findSolid(), selection.vals(), laws.chord(1.5))
    assert measured
    for local, whole in measured:
        assert local == pytest.approx(whole, rel=1e-7)


def test_blends_past_the_continuity_limits_are_not_returned(monkeypatch):
    """vr_fillet's last check: a blend whose surface rows are held only to a loose
    tolerance passes the limits that tolerance allows, and fails the default ones
    (measured gap and angle above them)."""
    from cq_vrfillet import fillet
    from cq_vrfillet.fillet import _check_blend_continuity

    selection = cylinder_on_plate_ring()
    part = selection.findSolid()
    # a loose tol alone no longer gives such a blend: the rows keep the default tolerance
    fitted = cq.Shape.cast(vr.vr_fillet(part, selection.vals(), laws.arc_length(1.0), tol=1e-4))
    assert continuity(fitted).worst_gap <= GAP and continuity(fitted).worst_angle <= ANGLE
    monkeypatch.setattr(fillet, "default_tolerance", lambda solid: 1e-4)  # rows to 1e-4 as well
    loose = cq.Shape.cast(vr.vr_fillet(part, selection.vals(), laws.arc_length(1.0), tol=1e-4))
    report = continuity(loose)
    assert report.worst_gap > GAP or report.worst_angle > ANGLE  # a real defect at the default limits
    _check_blend_continuity(loose.wrapped, 1e-4, part.wrapped)  # within what tol = 1e-4 allows
    with pytest.raises(vr.TopologyError, match="beyond the continuity limits") as info:
        _check_blend_continuity(loose.wrapped, 1e-7, part.wrapped)
    # the message names the worst edges by their index in the result, as continuity() does
    import re

    named = [int(k) for k in re.findall(r"at edge (\d+)", str(info.value))]
    assert named == [report.worst_gap_edge, report.worst_angle_edge]


def _pcurves_given_to_the_split(monkeypatch, surface_type, linkages_only: bool = False) -> list:
    """A list that fills, as ``vr_fillet`` runs, with (pcurve, gap, tolerance) for every
    tool edge (or only the linkage edges, the first two) that reaches the General Fuse
    with a pcurve on a face of ``surface_type``: the gap is the largest distance from the
    edge's curve to the face through the pcurve, measured through OCCT at 401 parameters."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopoDS import TopoDS

    from cq_vrfillet import topology

    seen = []
    split = topology._splitter

    def spy(shape, tools, fuzzy):
        for face in topology.subshapes(shape, TopAbs_FACE):
            face = TopoDS.Face_s(face)
            surface = BRepAdaptor_Surface(face, False)
            if surface.GetType() != surface_type:
                continue
            for tool in tools[:2] if linkages_only else tools:
                edge = TopoDS.Edge_s(tool)
                pcurve = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0)
                if pcurve is None:
                    continue
                curve, on_face = BRepAdaptor_Curve(edge), BRepAdaptor_Curve2d(edge, face)
                ts = np.linspace(curve.FirstParameter(), curve.LastParameter(), 401)
                gap = max(curve.Value(float(t)).Distance(surface.Value(*on_face.Value(float(t)).Coord()))
                          for t in ts)
                seen.append((pcurve, gap, BRep_Tool.Tolerance_s(edge)))
        return split(shape, tools, fuzzy)

    monkeypatch.setattr(topology, "_splitter", spy)
    return seen


@pytest.mark.parametrize("make, most_spans", [(top_ring, 0), (two_cylinder_rings, None)], ids=["ring", "two-cylinders"])
def test_pcurves_given_before_the_split_lie_on_their_curved_faces(monkeypatch, make, most_spans):
    """Before the General Fuse, the linkage curves get their pcurves on the cylinders
    they lie on (the splitter's own cost it a particle-swarm search each): cubics through
    the feet of the blend's boundary rows on the rows' own knots (``most_spans`` None: no
    more spans than the blend has along, some 870 for two cylinders); a ring's contact
    circle is that circle (``most_spans`` 0), its pcurve the parallel's line, exact to
    rounding.  Measured through OCCT at 401 parameters against each edge's 3-D curve,
    each stays within 5e-8 and within the edge's tolerance; the result is the same valid
    solid (Pappus's volume for the ring).  The General Fuse path (``IN_PLACE`` off; the
    in-place insertion cuts the same pcurves into pieces)."""
    from OCP.Geom2d import Geom2d_Line

    monkeypatch.setattr(topology, "IN_PLACE", False)
    seen = _pcurves_given_to_the_split(monkeypatch, GeomAbs_SurfaceType.GeomAbs_Cylinder)
    selection = make()
    part = selection.findSolid()
    result = vr.vr_fillet(part, selection.vals(), laws.constant(1.0 if make is top_ring else 0.5))
    assert seen
    if most_spans is None:  # the blends' spans along
        from OCP.BRep import BRep_Tool
        from OCP.TopAbs import TopAbs_FACE

        from cq_vrfillet.check import is_blend_face

        most_spans = max(BRep_Tool.Surface_s(f).NbVKnots() - 1 for f in topology.subshapes(result, TopAbs_FACE)
                         if is_blend_face(f))
    for pcurve, gap, tolerance in seen:
        if most_spans == 0:
            assert isinstance(pcurve, Geom2d_Line) and gap <= 1e-12 and gap <= tolerance
        else:
            assert pcurve.NbKnots() - 1 <= most_spans and gap <= 5e-8 and gap <= tolerance
    assert cq.Shape.cast(result).isValid()
    if make is top_ring:  # Pappus: a square less a quarter disc, its centroid r³/6A inside R − r
        r, R = 1.0, 3.0
        area = r * r * (1 - math.pi / 4)
        removed = 2 * math.pi * ((R - r) * area + r ** 3 / 6)
        assert volume(result) - volume(part.wrapped) == pytest.approx(-removed, rel=1e-7)


def test_linkage_edges_reach_the_split_with_their_fitted_pcurves_on_bezier_faces(monkeypatch):
    """On Bézier faces (no closed-form projection) the linkage curves reach the General
    Fuse with the fitted l_P, l_Q as their pcurves, so that it projects nothing itself:
    measured through OCCT at 401 parameters, each edge lies within its tolerance (and
    5e-8) of its face through its pcurve.  The result is valid within the limits.  (The
    General Fuse path: the in-place insertion, ``IN_PLACE``, is off.)"""
    import sys
    from pathlib import Path

    from cq_vrfillet import topology

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
    import fig11_bezier

    monkeypatch.setattr(topology, "IN_PLACE", False)
    seen = _pcurves_given_to_the_split(monkeypatch, GeomAbs_SurfaceType.GeomAbs_BezierSurface, linkages_only=True)
    part = fig11_bezier.build_part().val()
    result = cq.Shape.cast(vr.vr_fillet(part, [part.Edges()[15]], laws.constant(3.0)))  # B1 ∩ B2
    assert len(seen) == 2  # each linkage edge, on its own Bézier face
    for _, gap, tolerance in seen:
        assert gap <= 5e-8 and gap <= tolerance
    assert result.isValid()
    report = continuity(result)
    assert report.worst_gap <= GAP and report.worst_angle <= ANGLE


def test_linkage_curves_go_to_the_split_without_their_overhangs(monkeypatch):
    """The spine runs past a box edge's ends, so the linkage curves overhang the end
    faces; between two covered ends they go to the General Fuse cut back to the cut
    curves: each tool linkage edge ends where a cut curve ends (to 1e-7), and the
    result removes exactly the prism r²(1 − π/4)·6.  (The General Fuse path: the
    in-place insertion, ``IN_PLACE``, is off.)"""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.TopoDS import TopoDS

    monkeypatch.setattr(topology, "IN_PLACE", False)
    given = []
    split = topology._splitter

    def spy(shape, tools, fuzzy):
        given.append(list(tools))
        return split(shape, tools, fuzzy)

    monkeypatch.setattr(topology, "_splitter", spy)
    selection = box_edge()
    part = selection.findSolid()
    result = vr.vr_fillet(part, selection.vals(), laws.constant(1.0))

    def ends(edge):
        curve = BRepAdaptor_Curve(TopoDS.Edge_s(edge))
        return [np.array(curve.Value(t).Coord()) for t in (curve.FirstParameter(), curve.LastParameter())]

    (tools,) = given
    linkages, cuts = tools[:2], tools[2:]
    assert len(cuts) == 2
    cut_ends = [p for cut in cuts for p in ends(cut)]
    for linkage in linkages:
        for p in ends(linkage):
            assert min(np.linalg.norm(p - q) for q in cut_ends) < 1e-7
    assert volume(result) == pytest.approx(volume(part.wrapped) - (1 - math.pi / 4) * 6.0, rel=1e-8)


@pytest.mark.parametrize("make, checks", [(box_edge, 1), (rib_toe, 2)], ids=["no-caps", "caps-unified"])
def test_the_shells_are_checked_once_per_solid_made(monkeypatch, make, checks):
    """BRepCheck_Shell on a 1018-face part costs 6 ms, so each solid an insertion makes
    is checked once: the region's solid as it is joined, and again only when the caps'
    faces have been merged into a new one.  The result is valid either way.  (The
    General Fuse path: the in-place insertion, ``IN_PLACE``, is off.)"""
    from cq_vrfillet import assembly, region_check, topology

    monkeypatch.setattr(topology, "IN_PLACE", False)
    calls = []
    shells_closed = region_check.shells_closed

    def spy(shape):
        calls.append(shape)
        return shells_closed(shape)

    monkeypatch.setattr(assembly, "shells_closed", spy)
    monkeypatch.setattr(region_check, "shells_closed", spy)
    selection = make()
    result = vr.vr_fillet(selection.findSolid(), selection.vals(), laws.constant(1.0))
    assert len(calls) == checks
    assert cq.Shape.cast(result).isValid() and shells_closed(result)


def test_a_smooth_edge_is_refused_by_name():
    """A rounded box's seam between a flat side and a round: the faces meet tangentially
    there (θ = 0 at the midpoint), so there is no sharp edge to round.  The call raises a
    SelectionError naming the edge and the normals' angle (before: the march's SVD of a
    Jacobian with a law's infinite dr/dθ raised numpy's LinAlgError), and the part stays
    as it was."""
    part = cq.Workplane().box(10, 8, 4).edges("|Z").fillet(1.5)
    solid = part.val()
    before = volume(solid.wrapped)
    seam = next(e for e in solid.Edges() if e.geomType() == "LINE" and abs(e.tangentAt(0.5).z) > 0.99)
    for law in (laws.constant(0.5), laws.area(0.2, r_max=0.9)):
        with pytest.raises(vr.SelectionError, match="smooth") as info:
            vr.vr_fillet(solid, [seam], law)
        assert "rad apart" in str(info.value) and "edge" in str(info.value)
    assert volume(solid.wrapped) == before and solid.isValid()


def test_smooth_edges_and_seams_among_others_are_left_out_as_occts_fillet_leaves_them(caplog):
    """``edges()`` of a part with rounds and cylinders selects edges with nothing to
    round: a rounded box's lines between a side and a round (smooth), a cylinder's seam.
    OCCT's fillet makes no contour of them; neither do we.  The rounded box's top loop
    with its four smooth lines is the top loop's fillet alone, the log names each edge
    left out, and the selection of smooth edges alone stays a SelectionError (above)."""
    part = cq.Workplane().box(10, 8, 4).edges("|Z").fillet(1.5)
    solid = part.val()
    loop = part.edges(">Z").vals()
    smooth = [e for e in solid.Edges() if e.geomType() == "LINE" and abs(e.tangentAt(0.5).z) > 0.99]
    with caplog.at_level("INFO", logger="cq_vrfillet"):
        both = vr.vr_fillet(solid, loop + smooth, laws.constant(0.5))
    alone = vr.vr_fillet(solid, loop, laws.constant(0.5))
    assert cq.Shape.cast(both).isValid()
    assert abs(volume(both) - volume(alone)) <= 1e-12 * volume(alone)
    left_out = [r.getMessage() for r in caplog.records if "leaves out" in r.getMessage()]
    assert len(left_out) == len(smooth) and all("smooth" in m and "rad apart" in m for m in left_out)
    with pytest.raises(vr.SelectionError, match=r"no selected edge has anything to round: edge \d+ .*smooth.*; edge"):
        vr.vr_fillet(solid, smooth, laws.constant(0.5))


def test_every_edge_of_a_tube_is_occts_fillet_of_its_four_rims():
    """A tube's ``edges()``: four rims and the seams of its two cylinders.  The seams are
    left out; the four rims go in together, each blend's strip checked against the
    others' linkage curves, which for coaxial rims lie inside each other's boxes (the
    bounds of :mod:`cq_vrfillet.apart` keep OCCT's exact distance for the pairs they
    cannot tell apart).  Volume and faces as OCCT's fillet of the same edges."""
    from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet
    tube = cq.Workplane().circle(10).circle(7).extrude(20)
    ours = tube.edges().vrfillet(laws.constant(0.5)).val()
    occt = BRepFilletAPI_MakeFillet(tube.val().wrapped)
    for edge in tube.edges().vals():
        occt.Add(0.5, edge.wrapped)
    theirs = cq.Shape.cast(occt.Shape())
    assert ours.isValid() and theirs.isValid()
    assert len(ours.Faces()) == len(theirs.Faces()) == 8
    change = volume(tube.val().wrapped) - volume(theirs.wrapped)
    assert abs(volume(ours.wrapped) - volume(theirs.wrapped)) <= 1e-7 * change
    assert continuity(ours.wrapped).ok


def test_a_lofts_top_loop_on_bspline_walls_is_occts_fillet():
    """The top loop of a loft from a square to a rectangle: four mitres between a plane
    and four B-spline walls.  The split left the mitres' edges without pcurves on the
    walls (OCCT makes a plane's on the fly, no other's), and reading one killed the
    process; each now gets one projected (``pcurves._ensured_pcurve``), and the result is
    valid, tangent, and OCCT's fillet's volume."""
    from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet
    loft = cq.Workplane().rect(10, 10).workplane(offset=8).rect(6, 4).loft()
    top = loft.faces(">Z").edges()
    ours = top.vrfillet(laws.constant(0.5)).val()
    occt = BRepFilletAPI_MakeFillet(loft.val().wrapped)
    for edge in top.vals():
        occt.Add(0.5, edge.wrapped)
    theirs = cq.Shape.cast(occt.Shape())
    assert ours.isValid() and theirs.isValid() and len(ours.Faces()) == len(theirs.Faces())
    change = volume(loft.val().wrapped) - volume(theirs.wrapped)
    assert abs(volume(ours.wrapped) - volume(theirs.wrapped)) <= 1e-6 * change
    assert continuity(ours.wrapped).ok


def test_a_lofts_bottom_loop_mitres_its_bspline_walls_on_the_ball_where_occts_strays():
    """The bottom loop of a loft from a square to a circle: five edges (one side in two,
    across the walls' seam, a chain across faces) and four mitres between the plane and
    the B-spline walls.  Two of the walls' far linkages meet on the corner edge only to
    1.9e-8, and the traced mitre's end was held to 1e-9 there, so those mitres were not
    traced and the chain across faces could not go in place (a CornerError); the end is
    now held to the crossing's own limit, the edge's tolerance covering it
    (``mitres._traced_mitre``).  The result has OCCT's faces and meets its faces within
    1e-9 and 1e-7 rad; every ball centre of our blends lies 1 off the bottom and 1 from
    its wall to 5e-8 (1.2e-8 measured: the spines' fit on the walls), OCCT's 9e-4 to
    1.1e-3 off (its boundaries gap by 1.2e-5), so the volumes agree to 1e-3 of the
    change (4.2e-4)."""
    from conftest import ball_residual, nearest_faces, point_distance
    loft = cq.Workplane().rect(10, 10).workplane(offset=8).circle(4).loft()
    walls = [f for f in loft.val().Faces() if f.geomType() != "PLANE"]
    r = 1.0
    ours = loft.faces("<Z").edges().vrfillet(laws.constant(r)).val()
    theirs = loft.faces("<Z").edges().fillet(r).val()
    assert ours.isValid() and len(ours.Faces()) == len(theirs.Faces()) == 12
    report = continuity(ours.wrapped)
    assert report.ok and report.worst_gap <= 1e-9 and report.worst_angle <= 1e-7

    def residual(face) -> float:  # off the bottom and off its own wall (the one nearest the blend)
        wall = nearest_faces(walls, face.Center().toTuple(), 1)[0]
        return ball_residual(face, r, lambda centre: (centre[2] - r, point_distance(wall, centre) - r))

    ours_blends = [ours.Faces()[i] for i in blend_faces(ours)]
    theirs_blends = [f for f in theirs.Faces() if f.geomType() != "PLANE" and f.Center().z < 1.5]
    assert len(ours_blends) == len(theirs_blends) == 5
    assert all(residual(face) <= 5e-8 for face in ours_blends)
    assert all(residual(face) > 1e-4 for face in theirs_blends)
    change = volume(ours.wrapped) - volume(loft.val().wrapped)
    assert abs(volume(ours.wrapped) - volume(theirs.wrapped)) <= 1e-3 * abs(change)


def test_a_chain_across_faces_whose_walls_meet_at_an_angle_at_the_balls_is_refused_by_name():
    """The top loop of a loft from a square to a circle: five arcs between the top plane
    and five B-spline walls, which meet tangentially at the circle but at an angle below
    it, where the balls touch them.  Each segment's spine ends where its foot crosses
    onto the next wall, and the two segments' balls at a join lie apart (0.05 here), so
    no blend closes the gap.  A CornerError names the join and the gap (before: the
    insertion sewed a shell with 16 free edges); the part is untouched."""
    loft = cq.Workplane().rect(10, 10).workplane(offset=8).circle(4).loft()
    before = volume(loft.val().wrapped)
    with pytest.raises(CornerError, match=r"at the join at \[.*\] the balls of the two segments lie (\d\.\d+|\d\.\d+e-0[1-4]) apart"):
        loft.faces(">Z").edges().vrfillet(laws.constant(0.8))
    assert volume(loft.val().wrapped) == before


def test_an_edge_without_a_pcurve_on_a_curved_face_is_a_topology_error_not_a_crash():
    """OCCT's adaptor of a pcurve an edge does not have on a curved face reads freed
    memory; ``brep.pcurve_adaptor`` names the edge instead."""
    from cq_vrfillet.brep import pcurve_adaptor
    edge = cq.Workplane().box(2, 2, 2).edges().vals()[0].wrapped
    side = cq.Workplane().circle(3).extrude(5).faces("%CYLINDER").val().wrapped
    with pytest.raises(vr.TopologyError, match=r"the edge through \[.*\] has no pcurve on a face it bounds"):
        pcurve_adaptor(edge, side)


def test_a_spine_that_runs_away_as_its_ball_grows_ends_within_its_faces_budget():
    """Two cylinders at 59° with an area law (a fuzz case, tests/regressions): along the
    chain θ falls towards 0.2 rad and the ball grows from 1.5 to over 11 without the
    spine closing or a foot leaving its face.  The march's budget in vr_fillet follows
    the faces' size (``fillet._sample_budget``), so the call ends in seconds, not after a
    minute at 20 000 samples, with a BudgetExceededError that says how the ball grew."""
    import json
    import fuzz_cases as fc
    from cq_vrfillet.fillet import BASE_SAMPLES, SAMPLES_PER_RADIUS
    case = json.loads((fc.REGRESSIONS / "two_cylinders-ced655d4e3.json").read_text())["case"]
    solid = fc.build_part(case)
    with pytest.raises(vr.BudgetExceededError, match=r"the ball's radius went from 1\.53\d* to \d\d\.\d+") as info:
        vr.vr_fillet(solid, fc.select_edges(case, solid), fc.make_law(case["law"], case["scale"]))
    samples = len(info.value.partial)  # the budget of faces 15 across, for a ball of 1.5 at the start
    assert BASE_SAMPLES < samples < BASE_SAMPLES + SAMPLES_PER_RADIUS * 2.0 * math.pi * 15.0 / 1.5 < 20000


def test_a_ball_wider_than_a_cone_top_is_refused_by_name():
    """A ring fillet of radius 1 on the top rim of a cone whose top has radius 0.3: at the
    rim the cone's side curves around the axis with radius 0.3 / cos α, so a ball of
    radius 1 touching it there cuts through it, and no point of a spine refines (the
    march circles about the axis).  The call raises a BallFitError naming the cone face
    and its radius of curvature (before: a RefinementError that its refinement did not
    converge), and the part stays as it was; a ball that fits (radius 0.2) is made."""
    cone = cq.Solid.makeCone(1.5, 0.3, 6.0)
    rim = next(e for e in cone.Edges() if e.geomType() == "CIRCLE" and e.Center().z > 5.9)
    before = volume(cone.wrapped)
    curvature = 0.3 / math.cos(math.atan(1.2 / 6.0))  # the side's radius of curvature at the rim
    with pytest.raises(vr.BallFitError, match="does not fit") as info:
        vr.vr_fillet(cone, [rim], laws.constant(1.0))
    message = str(info.value)
    assert "Cone" in message and "edge" in message
    stated = float(message.split("radius of curvature towards the ball is ")[1].split(")")[0])
    assert stated == pytest.approx(curvature, rel=1e-5)
    assert volume(cone.wrapped) == before and cone.isValid()
    made = vr.vr_fillet(cone, [rim], laws.constant(0.2))
    assert cq.Shape.cast(made).isValid() and volume(made) < before


def test_an_end_face_narrower_than_the_blend_is_named_with_where_it_is_overrun():
    """A wedge's slanted edge ends at a top face 0.5 wide: with radius 1 the top face's
    plane cuts the blend beyond the top and the edge's two faces, where the blend would
    run on into the far slanted face.  The TopologyError says so before anything is
    inserted: it names the top (by index) and the point where its plane cuts the blend,
    which lies on that plane, as far from the three faces as it says (both measured
    here); it asks for a smaller law, and radius 0.2 is made."""
    import re

    from cq_vrfillet.adjacency import adjacency

    w, depth, slope = 8.9601, 8.9601, math.radians(25.0)
    h = 0.5 * (w - 0.5) * math.tan(slope)  # both sides at 25°, the top 0.5 wide
    x1, x2 = h / math.tan(slope), w - h / math.tan(slope)
    wedge = cq.Workplane("XZ").polyline([(0, 0), (w, 0), (x2, h), (x1, h)]).close().extrude(-depth).val()
    edge = next(e for e in wedge.Edges() if e.geomType() == "LINE" and abs(e.Center().y - depth) < 1e-9
                and 0.1 < e.Center().z < h - 0.1 and e.Center().x > w / 2)
    before = volume(wedge.wrapped)
    with pytest.raises(vr.TopologyError, match="narrower than the blend") as info:
        vr.vr_fillet(wedge, [edge], laws.constant(1.0))
    message = str(info.value)
    top = wedge.Faces()[int(re.search(r"\(face (\d+)\) is narrower", message).group(1))]
    assert top.normalAt().z == pytest.approx(1.0) and top.Center().z == pytest.approx(h)
    gap = float(re.search(r"cuts the blend ([0-9.e+-]+) beyond it", message).group(1))
    point = [float(x) for x in re.search(r"edge's faces, at \[([^\]]+)\]", message).group(1).split(",")]
    assert point[2] == pytest.approx(h, abs=1e-6)
    vertex = BRepBuilderAPI_MakeVertex(gp_Pnt(*point)).Vertex()
    faces = [top.wrapped] + list(adjacency(wedge.wrapped).faces_of_edge(edge.wrapped))
    measured = min(BRepExtrema_DistShapeShape(vertex, face).Value() for face in faces)
    assert measured == pytest.approx(gap, rel=3e-3) and gap > 0.1  # three digits stated
    assert "smaller law" in message
    assert volume(wedge.wrapped) == before and wedge.isValid()
    made = vr.vr_fillet(wedge, [edge], laws.constant(0.2))
    assert cq.Shape.cast(made).isValid() and volume(made) < before


def test_an_end_face_that_covers_the_corner_but_not_the_blends_side_is_named():
    """A prism's bottom edge ends at a side 0.3 wide, beyond which the bottom face goes on
    round a concave corner.  With radius 1 the side's plane cuts the blend from its top
    (on the side) to the bottom at y = 1, past the side's far end at y = 0.3 but on the
    bottom face: the side covers the corner the fillet removes (the cut arc's middle is
    on it), yet the blend's edge on the bottom would run on past it.  The General Fuse
    then left the bottom unsplit and ended in "the sewn shell is open"; the TopologyError
    now names the side, the point (10, 1, 0) and its distance 0.7 from the side, both as
    the geometry gives them, and radius 0.25, which the side holds, is made."""
    import re

    part = cq.Workplane("XY").polyline([(0, 0), (10, 0), (10, 0.3), (12, 0.3), (12, 5), (0, 5)]).close() \
        .extrude(3).val()
    edge = next(e for e in part.Edges()
                if abs(e.Center().y) < 1e-9 and abs(e.Center().z) < 1e-9 and abs(e.Center().x - 5.0) < 1e-9)
    before = volume(part.wrapped)
    with pytest.raises(vr.TopologyError, match="narrower than the blend") as info:
        vr.vr_fillet(part, [edge], laws.constant(1.0))
    message = str(info.value)
    side = part.Faces()[int(re.search(r"\(face (\d+)\) is narrower", message).group(1))]
    assert side.normalAt().x == pytest.approx(1.0) and side.Center().x == pytest.approx(10.0)
    gap = float(re.search(r"cuts the blend ([0-9.e+-]+) beyond it", message).group(1))
    point = [float(x) for x in re.search(r"runs on, at \[([^\]]+)\]", message).group(1).split(",")]
    assert point == pytest.approx([10.0, 1.0, 0.0], abs=1e-6)
    assert gap == pytest.approx(1.0 - 0.3, rel=1e-3)
    assert "smaller law" in message and "sewn shell" not in message
    assert volume(part.wrapped) == before and part.isValid()
    made = vr.vr_fillet(part, [edge], laws.constant(0.25))
    assert cq.Shape.cast(made).isValid() and volume(made) < before


def test_an_end_face_along_the_blend_is_refused_by_name_and_its_advice_works():
    """A prism's top edge whose end face turns only 3° from the edge's side face: that
    face's plane cuts the blend along about r / tan 3° = 19 r instead of across it, past
    the blend's reach.  The TopologyError says so before anything is inserted: it names
    the end face and the angle (both measured here from the faces), and the length in
    radii.  Its advice holds: a smaller law with a larger margin (radius 0.2, margin 5:
    a cut of 3.8 on an end face 5 long) makes a valid, tangent fillet."""
    import re

    turn = math.radians(3.0)
    prism = (cq.Workplane().polyline([(0, 0), (10, 0), (10 + 5 * math.cos(turn), 5 * math.sin(turn)), (12, 8), (0, 8)])
             .close().extrude(4).val())
    edge = next(e for e in prism.Edges() if abs(e.Center().x - 5) < 1e-9 and abs(e.Center().y) < 1e-9
                and abs(e.Center().z - 4) < 1e-9)
    before = volume(prism.wrapped)
    with pytest.raises(vr.TopologyError, match="does not cut the blend from side to side") as info:
        vr.vr_fillet(prism, [edge], laws.constant(1.0))
    message = str(info.value)
    end, side = (prism.Faces()[int(i)] for i in re.search(r"\(face (\d+)\) does not cut.*meets face (\d+) at",
                                                           message).groups())
    measured = math.degrees(math.acos(abs(end.normalAt().dot(side.normalAt()))))
    assert measured == pytest.approx(3.0, abs=1e-9)
    assert float(re.search(r"meets face \d+ at ([0-9.]+)°", message).group(1)) == pytest.approx(measured, abs=0.05)
    assert float(re.search(r"runs about ([0-9.]+) times the radius", message).group(1)) == pytest.approx(
        1.0 / math.tan(turn), rel=3e-3)
    assert end.Center().x > 10.0 and side.Center().y == pytest.approx(0.0, abs=1e-9)
    assert volume(prism.wrapped) == before and prism.isValid()
    made = cq.Shape.cast(vr.vr_fillet(prism, [edge], laws.constant(0.2), margin=5.0))
    assert made.isValid() and volume(made.wrapped) < before
    ours = [e for e in continuity(made).edges if "bspline" in e.surface_types]  # not the prism's own 3° edge
    assert ours and max(e.max_gap for e in ours) <= 1e-7 and max(e.max_angle for e in ours) <= 1e-6


@pytest.mark.parametrize("name", ["box", "box, chamfers 2 by 1", "hexagonal prism"])
def test_side_edges_below_a_chamfered_top_end_on_both_chamfers(name):
    """A part's top edges chamfered, then its side edges filleted (a common order): each
    side edge ends at a vertex of four faces, its two sides and the two chamfers above
    them, each chamfer meeting one side along an edge there.  The blend is cut by each
    chamfer's plane from its side's contact curve to where the two cuts cross, on the
    edge between the chamfers (``topology._two_face_end``), and both corners go (a
    CornerError before).  Valid, OCCT's faces, the blends on the ball (its centre r from
    both sides), the volume removed OCCT's fillet's to 1e-6 of it and, on the box, the
    exact one to 3e-8 (the corners' squares less the ball's cylinders, cut by the part,
    by OCCT's booleans: 1.4e-8 and 1.2e-8 measured, OCCT's fillet 1.6e-7 and 3.8e-7
    off), each volume integrated face by face in closed
    forms where the faces have them (``volumes.faces_volume``: OCCT's adaptive rule on
    the whole solid strays by up to 6e-6 of the change here, on every corner but one)."""
    from conftest import on_the_ball
    from OCP.TopAbs import TopAbs_FACE
    from cq_vrfillet.volumes import faces_volume

    r = 0.4
    if name == "hexagonal prism":
        part = cq.Workplane().polygon(6, 20).extrude(10).faces(">Z").chamfer(1.5)
    else:
        part = cq.Workplane().box(20, 14, 8).edges(">Z")
        part = part.chamfer(2, 1) if "2 by 1" in name else part.chamfer(1.5)
    sides = part.edges("|Z")
    ours = sides.vrfillet(laws.constant(r)).val()
    theirs = sides.fillet(r).val()
    assert ours.isValid() and len(ours.Faces()) == len(theirs.Faces())
    report = continuity(ours.wrapped)
    assert report.ok and report.worst_gap <= 1e-9 and report.worst_angle <= 1e-9
    base = part.val().Faces()
    assert all(on_the_ball(ours.Faces()[index], base, r) <= 1e-9 for index in blend_faces(ours))
    origin = np.zeros(3)

    def removed(solid) -> float:
        return (faces_volume(topology.subshapes(solid.wrapped, TopAbs_FACE), origin)
                - faces_volume(topology.subshapes(part.val().wrapped, TopAbs_FACE), origin))

    change = removed(ours)
    assert abs(change - removed(theirs)) <= 1e-6 * abs(change)
    if name != "hexagonal prism":  # the box's corners: squares r across less the ball's cylinders
        regions = None
        for sx in (-1.0, 1.0):
            for sy in (-1.0, 1.0):
                square = cq.Solid.makeBox(r, r, 30).translate(cq.Vector(10.0 - r if sx > 0 else -10.0,
                                                                       7.0 - r if sy > 0 else -7.0, -15.0))
                ball = cq.Solid.makeCylinder(r, 30, cq.Vector(sx * (10.0 - r), sy * (7.0 - r), -15.0))
                region = square.cut(ball)
                regions = region if regions is None else regions.fuse(region)
        exact = -volume(part.val().intersect(regions).wrapped, 1e-13)
        assert abs(change - exact) <= 3e-8 * abs(exact)
