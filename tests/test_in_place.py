"""Chains put in with the faces around them rebuilt in place (``cq_vrfillet.in_place``):
closed chains, and open ones with one end face at each end, whether it covers its
corner (a box's side) or grows over it (an L-block's side at its concave edge); chains
across faces too (a rounded box's top loop), whose blends share cross sections.

Each case is filleted twice, in place and by the General Fuse (``topology.IN_PLACE``
off), and the two solids compared: both pass the full ``BRepCheck_Analyzer``, have the
same numbers of faces, edges and vertices, the same volume (to 1e-9 of the change), and
the in-place insertion's own volume change (the shares of the faces before and after)
is the difference of the two whole volumes.  Every blend edge is within the continuity
limits, and a STEP round trip keeps the solid.  A spy confirms the in-place path was
taken.  Where the strips of two rims could meet, it declines and the General Fuse
names the overlap.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import cadquery as cq
import cq_vrfillet as vr
from cq_vrfillet import fillet as fillet_module
from cq_vrfillet import in_place, laws, topology
from cq_vrfillet.check import blend_faces, continuity
from cq_vrfillet.topology import subshapes, volume
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_VERTEX
from test_fillet import (GAP, ANGLE, box_edge, cylinder_on_plate_ring, l_block_inner_edge, rib_toe, top_ring,
                         two_cylinder_rings)
from conftest import recorded_returns
from test_insertion_speedups import slanted_end_edge
from test_revolved import boss_foot_ring, cone_rim, sphere_on_cylinder


def _circles(wp, z):
    solid = wp.findSolid()
    return solid, [e for e in solid.Edges() if e.geomType() == "CIRCLE" and abs(e.Center().z - z) < 1e-6]


def _selection(make):
    def made():
        wp = make()
        return wp.findSolid(), wp.vals()
    return made


def _bezier(index: int):
    """Edge ``index`` of the Fig. 11 solid (two bicubic Bézier patches in a box)."""
    def made():
        import sys
        from pathlib import Path

        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
        import fig11_bezier

        solid = fig11_bezier.build_part().val()
        return solid, [solid.Edges()[index]]
    return made


def _bracket():
    """The bracket example's eight edges (convex and concave, open and closed chains; an
    end face of one chain is a base face of another)."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
    import bracket

    part = bracket.bracket()
    return part.val(), [part.edges(bracket.Near(p)).val() for p in bracket.EDGES.values()]


def _fuzz(case):
    """A fuzz case's part and its picked edges (tests/fuzz_cases.py)."""
    def make():
        import fuzz_cases as fc

        solid = fc.build_part(case)
        return solid, fc.select_edges(case, solid)
    return make


CASES = {
    "top ring": (_selection(top_ring), laws.constant(1.0)),
    "boss foot": (_selection(boss_foot_ring), laws.chord(1.2)),
    "cone rim": (_selection(cone_rim), laws.arc_length(1.0)),
    "sphere on cylinder": (_selection(sphere_on_cylinder), laws.constant(0.8)),
    "post top": (lambda: _circles(cq.Workplane().box(10, 10, 2).faces(">Z").workplane().circle(2).extrude(3), 4.0),
                 laws.constant(1.5)),
    "hole rim": (lambda: _circles(cq.Workplane().box(10, 10, 6).faces(">Z").workplane().hole(4), 3.0),
                 laws.constant(1.0)),
    "four hole rims": (lambda: _circles(cq.Workplane().box(20, 20, 6).faces(">Z").workplane()
                                        .rarray(8, 8, 2, 2).hole(3), 3.0), laws.circular_area(0.5)),
    "rims of one hole": (lambda: (lambda s: (s, [e for e in s.Edges() if e.geomType() == "CIRCLE"]))(
        cq.Workplane().box(10, 10, 6).faces(">Z").workplane().hole(4).findSolid()), laws.constant(0.7)),
    "plate ring": (_selection(cylinder_on_plate_ring), laws.constant(1.0)),
    "two cylinders": (_selection(two_cylinder_rings), laws.constant(0.5)),
    # open chains whose end faces cover their corners
    "box edge": (_selection(box_edge), laws.constant(1.0)),
    "box edge, arc length": (_selection(box_edge), laws.arc_length(1.0)),
    "box's four vertical edges": (_selection(lambda: cq.Workplane().box(10, 8, 5).edges("|Z")), laws.chord(1.2)),
    "slanted end face": (_selection(slanted_end_edge), laws.constant(1.0)),
    "cylinder's straight edge": (_selection(lambda: cq.Workplane().box(12, 8, 6).faces(">Z").workplane()
                                             .center(6, 0).circle(3).cutThruAll().edges("|Z")), laws.constant(0.5)),
    # open chains whose end faces do not cover their corners: each grows over its corner
    "concave L edge": (_selection(l_block_inner_edge), laws.constant(1.0)),
    "concave L edge, chord": (_selection(l_block_inner_edge), laws.chord(1.5)),
    "boss's vertical edges": (_selection(lambda: cq.Workplane().box(20, 20, 2).faces(">Z").workplane()
                                         .rect(6, 4).extrude(3).edges("|Z").edges(">Z")), laws.constant(1.0)),
    "pocket's vertical edges": (_selection(lambda: cq.Workplane().box(20, 20, 6).faces(">Z").workplane()
                                           .rect(8, 6).cutBlind(-3).edges("|Z").edges(">Z")), laws.arc_length(1.0)),
    "rib toe (a cap's side across the plate)": (_selection(rib_toe), laws.constant(1.0)),
    "rib toe, chord": (_selection(rib_toe), laws.chord(1.5)),
    "Bézier B1 ∩ B2": (_bezier(15), laws.constant(3.0)),
    "Bézier wall against the top": (_bezier(12), laws.chord(1.5)),
    # chains across faces: one blend an edge, the blends joined at cross sections
    "rounded box's top loop": (_selection(lambda: cq.Workplane().box(10, 8, 4).edges("|Z").fillet(1.5).edges(">Z")),
                               laws.constant(0.8)),
    "rounded box's bottom loop, chord": (_selection(lambda: cq.Workplane().box(10, 8, 4).edges("|Z").fillet(1.5)
                                                    .edges("<Z")), laws.chord(1.0)),
    "three edges of a rounded box's top": (_selection(lambda: (lambda wp: wp.newObject(wp.vals()[:3]))(
        cq.Workplane().box(10, 8, 4).edges("|Z").fillet(1.5).edges(">Z"))), laws.arc_length(1.0)),
    "rounded pocket's floor": (_selection(lambda: cq.Workplane().box(20, 16, 6).faces(">Z").workplane().rect(10, 8)
                                          .cutBlind(-3).edges("|Z").edges(cq.selectors.BoxSelector((-6, -5, -1),
                                                                                                   (6, 5, 4)))
                                          .fillet(1.5).faces(cq.selectors.NearestToPointSelector((0, 0, 0)))
                                          .edges()), laws.constant(0.6)),
    "bracket's eight edges": (_bracket, laws.constant(2.0 ** 0.5)),
    # blends meeting in mitres (mitres.py), each joined to the next by its traced mitre
    "box's top loop in mitres": (_selection(lambda: cq.Workplane().box(10, 8, 4).edges(">Z")), laws.constant(1.0)),
    "box's bottom loop in mitres, chord": (_selection(lambda: cq.Workplane().box(10, 8, 4).edges("<Z")),
                                           laws.chord(1.5)),
    "L prism's top in mitres (a reflex corner)": (_selection(lambda: cq.Workplane().polyline(
        [(0, 0), (8, 0), (8, 3), (4, 3), (4, 7), (0, 7)]).close().extrude(3).faces(">Z").edges()), laws.constant(0.6)),
    "pocket's floor in mitres (concave)": (_selection(lambda: cq.Workplane().box(12, 10, 4).faces(">Z").workplane()
                                                      .rect(6, 5).cutBlind(-2).faces(">Z[1]").edges()),
                                           laws.constant(0.6)),
    "box's twelve edges on eight spheres": (_selection(lambda: cq.Workplane().box(10, 8, 4).edges()),
                                            laws.constant(1.0)),
    "two top edges in one mitre, two open ends": (_selection(lambda: (lambda wp: wp.newObject(
        [e for e in wp.vals() if e.Center().x > 4.9 or e.Center().y > 3.9]))(cq.Workplane().box(10, 8, 4).edges(">Z"))),
        laws.constant(1.0)),
    # open chains whose two ends one end face cuts: each end its own cut curve
    "post's edge under an inclined plate": (_fuzz(
        {"family": "cylinder_plate", "dims": {"plate": 21.4217, "thickness": 5.7803, "incline": 22.1516,
                                              "radius": 6.0, "height": 6.0}, "focus": False, "picks": [53]}),
        laws.constant(1.0)),
    "two cylinders' open intersection": (_fuzz(
        {"family": "two_cylinders", "dims": {"r1": 5.5577, "r2": 3.1373, "angle": 35.0, "offset": 0.0,
                                             "length": 14.2776}, "focus": False, "picks": [5793]}),
        laws.constant(1.0)),
    # closed intersections whose fits take more than 512 spans (pcurves from the fit all
    # the same); round the thin cylinder the linkage's point nearest a seam's vertex lies
    # far round from where it crosses the seam (found among the curves' extrema)
    "two cylinders round a thin one": (_fuzz(
        {"family": "two_cylinders", "dims": {"r1": 2.0, "r2": 0.7824, "angle": 35.0, "offset": 0.0,
                                             "length": 17.1508}, "focus": False, "picks": [6614]}),
        laws.constant(1.0)),
    "two skew cylinders apart": (_fuzz(
        {"family": "two_cylinders", "dims": {"r1": 5.0313, "r2": 3.4258, "angle": 81.2866, "offset": 1.3504,
                                             "length": 23.2375}, "focus": False, "picks": [10000]}),
        laws.constant(1.0)),
    "slot's floor": (_selection(lambda: cq.Workplane().box(20, 10, 5).faces(">Z").workplane().slot2D(10, 4)
                                .cutBlind(-3).faces(cq.selectors.NearestToPointSelector((0, 0, -0.5))).edges()),
                     laws.constant(0.5)),
}


def _in_place_calls(monkeypatch) -> list:
    """What each in-place insertion returns (None where it declines), recorded."""
    return recorded_returns(monkeypatch, in_place, "insert_in_place")


def _many_spans(shape, most: int = 512) -> bool:
    """Whether a blend face of the shape has more than ``most`` spans along."""
    from OCP.BRep import BRep_Tool

    from cq_vrfillet.check import is_blend_face

    return any(is_blend_face(face) and BRep_Tool.Surface_s(face).NbVKnots() - 1 > most
               for face in subshapes(shape, TopAbs_FACE))


def _counts(shape):
    return [len(subshapes(shape, kind)) for kind in (TopAbs_FACE, TopAbs_EDGE, TopAbs_VERTEX)]


@pytest.mark.parametrize("name", sorted(CASES))
def test_in_place_equals_the_general_fuse(name, monkeypatch, tmp_path):
    make, law = CASES[name]
    solid, edges = make()
    before = volume(solid.wrapped)
    taken = _in_place_calls(monkeypatch)
    fast = vr.vr_fillet(solid, edges, law)
    assert taken and all(made is not None for made in taken), "the in-place path must be taken"
    with monkeypatch.context() as patched:
        patched.setattr(topology, "IN_PLACE", False)
        reference = vr.vr_fillet(solid, edges, law)
    assert BRepCheck_Analyzer(fast, True, True).IsValid()
    assert BRepCheck_Analyzer(reference, True, True).IsValid()
    assert _counts(fast) == _counts(reference)
    # OCCT's adaptive rule errs by about 1e-6 of the change on a blend of a few thousand
    # spans along (2039 round a thin cylinder: a tensor Gauss rule of 16 nodes a span each
    # way settles where its 8 do not), in the solids' volumes and in the blend's share
    rel = 1e-5 if _many_spans(fast) else 1e-8
    after, expected = volume(fast), volume(reference)
    assert abs(after - expected) <= rel / 10.0 * abs(expected - before) + 1e-12 * abs(before)
    change = sum(made[1] for made in taken)
    assert change == pytest.approx(after - before, rel=rel, abs=1e-9 * abs(before))
    shape = cq.Shape.cast(fast)
    assert len(blend_faces(shape)) == len(blend_faces(cq.Shape.cast(reference)))
    report = continuity(shape)
    assert report.edges and report.worst_gap <= GAP and report.worst_angle <= ANGLE
    path = tmp_path / "part.step"
    cq.exporters.export(cq.Workplane().add(shape), str(path))
    back = cq.importers.importStep(str(path)).val()
    assert back.isValid() and len(back.Faces()) == len(shape.Faces())
    assert volume(back.wrapped) == pytest.approx(after, rel=1e-9 if rel < 1e-6 else 1e-5)  # (the rule's error, as above)
    assert volume(solid.wrapped) == before


@pytest.fixture(scope="module")
def real_part():
    from test_real_part import PART

    if not PART.exists():
        pytest.skip(f"{PART} not present")
    return cq.importers.importStep(str(PART)).val()


@pytest.mark.parametrize("count", [1, 3])
def test_real_part_rims_in_place(real_part, count, monkeypatch):
    """11752.stp's hole rims: its cylinders are ``Geom_RectangularTrimmedSurface``, whose
    period only their adaptor reports (the pieces' pcurves are moved by it; the first
    version left one wire open in UV and fell back).  In place, the same solid as the
    General Fuse's: valid, the same counts, the volume change to 1e-9 of itself."""
    from test_real_part import _rims, _volume_change, pappus_change

    rims = _rims(real_part, count)
    taken = _in_place_calls(monkeypatch)
    records = []
    fast = vr.vr_fillet(real_part, rims, laws.constant(0.3), records=records)
    assert taken and all(made is not None for made in taken)
    reported = []
    original_insert = fillet_module.insert_blend_chain

    def insert(*args, **kwargs):
        made = original_insert(*args, **kwargs)
        reported.append(made[1])
        return made

    with monkeypatch.context() as patched:
        patched.setattr(topology, "IN_PLACE", False)
        patched.setattr(fillet_module, "insert_blend_chain", insert)
        reference = vr.vr_fillet(real_part, rims, laws.constant(0.3))
    assert BRepCheck_Analyzer(fast).IsValid() and _counts(fast) == _counts(reference)
    # the change the insertion reports (blends less strips) is the General Fuse path's
    # (its strips are the split's pieces) to 1e-9 (measured 5e-11), and Pappus's to 1e-6
    # (measured 1e-8 for one rim, 9e-7 for three with a boss's foot among them); the two
    # solids' face-by-face volumes about one rim agree to their own rounding (the 1018
    # faces summed about one point: 4e-6 of the change for three rims)
    change_in_place = sum(made[1] for made in taken)
    assert change_in_place == pytest.approx(sum(reported), rel=1e-9)
    assert change_in_place == pytest.approx(pappus_change(rims, records, 0.3), rel=1e-6)
    near = np.array(rims[0].Center().toTuple())
    change, expected = _volume_change(real_part.wrapped, fast, near), _volume_change(real_part.wrapped, reference, near)
    assert change == pytest.approx(expected, rel=2e-5)
    report = continuity(cq.Shape.cast(fast), edges=None)
    assert report.worst_gap <= 5e-3  # the part's own tangent edges (4.2e-3 before any fillet)


def test_strips_that_could_meet_go_to_the_general_fuse(monkeypatch):
    """Two holes 4.4 apart with fillets 1.5 wide: their strips' boxes meet on the plate,
    the in-place insertion declines, and the General Fuse raises the OverlapError."""
    solid, rims = _circles(cq.Workplane().box(20, 10, 6).faces(">Z").workplane()
                           .pushPoints([(-2.2, 0), (2.2, 0)]).hole(2.0), 3.0)
    taken = _in_place_calls(monkeypatch)
    with pytest.raises(vr.OverlapError):
        vr.vr_fillet(solid, rims, laws.constant(1.5))
    assert taken and taken[0] is None


def test_a_strip_over_another_hole_is_not_made_in_place(monkeypatch):
    """A small hole inside the strip a big hole's fillet removes from the plate: rebuilt in
    place, the plate would keep that hole inside the new rim; the solid so made is not
    valid where it changed, so the General Fuse decides (as it does with IN_PLACE off)."""
    plate = cq.Workplane().box(30, 30, 6).faces(">Z").workplane().hole(8)
    plate = plate.faces(">Z").workplane(centerOption="CenterOfBoundBox").center(4.6, 0).hole(0.4, 2)
    solid, rims = _circles(plate, 3.0)
    rims = [e for e in rims if abs(e.radius() - 4.0) < 1e-6]
    assert len(rims) == 1
    outcomes = []
    for flag in (True, False):
        monkeypatch.setattr(topology, "IN_PLACE", flag)
        try:
            result = vr.vr_fillet(solid, rims, laws.constant(1.5))
            outcomes.append(("valid", BRepCheck_Analyzer(result).IsValid(), _counts(result)))
        except vr.VRFilletError as exc:
            outcomes.append((type(exc).__name__,))
    assert outcomes[0] == outcomes[1]


def test_pieces_meet_at_the_seam_and_the_crossings():
    """The ring's contact curve on the cylinder is cut where the cylinder's seam crosses it
    and at the blend's seam: two pieces sharing their two vertices; on the top plane one
    piece... whose edges each of the three faces shares."""
    solid, edges = _selection(top_ring)()
    result = vr.vr_fillet(solid, edges, laws.constant(1.0))
    shape = cq.Shape.cast(result)
    (index,) = blend_faces(shape)
    blend = shape.Faces()[index]
    others = [f for i, f in enumerate(shape.Faces()) if i != index]
    shared = {f.geomType(): sum(any(e.isSame(x) for x in blend.Edges()) for e in f.Edges()) for f in others}
    assert shared["PLANE"] >= 1 and shared["CYLINDER"] == 2
    lengths = [e.Length() for e in blend.Edges()]
    # the two contact circles (radii 2 and 3) and the seam, a quarter circle of radius 1
    assert sum(lengths) == pytest.approx(2 * math.pi * 2 + 2 * math.pi * 3 + math.pi / 2, rel=1e-6)


def test_coaxial_rims_apart_go_in_place_as_the_general_fuse_makes_them(monkeypatch):
    """A tube's four rims and a flange's: two rims on one annulus have boxes that hold
    each other, but about their axis their bands (radius 9.5 to 10 and 7 to 7.5 on the
    tube's top) lie apart (``plan._rings_apart``), so they go in place, where they went
    to the General Fuse: the same faces and volume to round-off, valid, tangent."""
    for part, radius in ((cq.Workplane().circle(10).circle(7).extrude(20), 0.5),
                         (cq.Workplane().circle(20).extrude(4).faces(">Z").workplane().circle(8).extrude(15)
                          .faces(">Z").workplane().hole(8), 1.0)):
        taken = _in_place_calls(monkeypatch)
        ours = vr.vr_fillet(part.val(), part.edges().vals(), laws.constant(radius))
        assert taken and all(t is not None for t in taken)
        monkeypatch.setattr(topology, "IN_PLACE", False)
        fused = vr.vr_fillet(part.val(), part.edges().vals(), laws.constant(radius))
        monkeypatch.setattr(topology, "IN_PLACE", True)
        assert BRepCheck_Analyzer(ours).IsValid() and continuity(ours).ok
        assert len(subshapes(ours, TopAbs_FACE)) == len(subshapes(fused, TopAbs_FACE))
        assert abs(volume(ours) - volume(fused)) <= 1e-10 * volume(fused)


def test_coaxial_rims_too_close_go_to_the_general_fuse_which_names_the_overlap(monkeypatch):
    """A tube's wall 0.8 thick with rims of radius 0.5: each rim's fillet fits, but the
    two bands on its top (9.5 to 10 and 9.2 to 9.7 about the axis) overlap, so the
    in-place insertion declines and the General Fuse raises the OverlapError, as before."""
    tube = cq.Workplane().circle(10).circle(9.2).extrude(20)
    taken = _in_place_calls(monkeypatch)
    with pytest.raises(vr.OverlapError):
        vr.vr_fillet(tube.val(), tube.faces(">Z").edges().vals(), laws.constant(0.5))
    assert taken and all(t is None for t in taken)


def test_a_slanted_holes_rims_beside_its_groove_go_in_place_on_the_ball(monkeypatch):
    """A block with a hole slanted at 30° through it whose axis lies in the top face, so
    the hole cuts a groove in the top, every edge: the hole's rims run across two side
    faces each (chains across faces ending in mitres and spheres), and on the hole's
    cylinder the rim on one side face and the groove's edge on the top have boxes that
    meet, though their strips lie 1.75 apart.  Their strips' outlines on the cylinder
    tell them apart (``plan._outlines_apart``; before, the in-place insertion declined
    and the chain across faces could not go in: a CornerError).  In place, valid,
    tangent; every blend's balls touch the two base faces nearest it to 1e-9 (4.5e-11
    measured) and every sphere corner's centre lies r from three.  OCCT's fillet of the
    same edges opens its boundaries by 1.4e-3 (its corners are not the ball's), so the
    volumes agree only to 1e-3 of the change (5.8e-4)."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from conftest import nearest_faces, on_the_ball, point_distance

    part = cq.Workplane().box(20, 20, 10).cut(cq.Workplane("YZ").circle(4).extrude(30, both=True)
                                              .rotate((0, 0, 0), (0, 0, 1), 30).translate((0, 0, 5)))
    base, r = part.val().Faces(), 0.5

    taken = _in_place_calls(monkeypatch)
    ours = part.edges().vrfillet(laws.constant(r)).val()
    assert taken and all(made is not None for made in taken)
    assert ours.isValid() and continuity(ours).ok
    assert all(on_the_ball(ours.Faces()[index], base, r) <= 1e-9 for index in blend_faces(ours))
    spheres = [BRepAdaptor_Surface(f.wrapped).Sphere() for f in ours.Faces() if f.geomType() == "SPHERE"]
    assert len(spheres) == 12
    for sphere in spheres:
        centre = sphere.Location().Coord()
        assert sphere.Radius() == pytest.approx(r, abs=1e-12)
        assert all(abs(point_distance(face, centre) - r) <= 1e-9 for face in nearest_faces(base, centre, 3))
    theirs = part.edges().fillet(r).val()
    assert continuity(theirs).worst_gap > 1e-4  # OCCT's own blends open
    change = volume(ours.wrapped) - volume(part.val().wrapped)
    assert abs(volume(ours.wrapped) - volume(theirs.wrapped)) <= 1e-3 * abs(change)
