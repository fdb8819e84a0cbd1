"""The guarantees of issue 6: the input is never changed, results scale with the part,
STEP round trips keep them, and no law makes the work unbounded."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import cadquery as cq
import pytest

from conftest import tetrahedron

import cq_vrfillet as vr
from cq_vrfillet import laws
from cq_vrfillet.check import blend_faces
from cq_vrfillet.topology import volume

sys.path.insert(0, str(Path(__file__).resolve().parent))

import fuzz_cases as fc  # noqa: E402

BUDGET = 60.0  # seconds: past this a call counts as a hang

def _state(selection: cq.Workplane):
    """Everything a caller could observe of a selection: its solid and its stack."""
    solid = selection.findSolid()
    return (fc.snapshot(solid), [id(o) for o in selection.objects],
            [fc.snapshot(o) if isinstance(o, cq.Shape) else repr(o) for o in selection.objects])


def box_edge():
    return cq.Workplane().box(10, 6, 4).edges(">Z and >X")


def box_top_loop():
    return cq.Workplane().box(4, 4, 4).edges(">Z")


def prism_corners():  # a pentagonal prism's corners, where a chord law's radii are two: the top and bottom rolled
    return cq.Workplane().polygon(5, 10).extrude(3).edges()


def tetrahedron_corners():  # where a chord law's three radii differ: a corner patch
    return tetrahedron().edges()


def ring_on_inclined_plate():
    plate = cq.Workplane().box(30, 30, 4).translate((0, 0, -2)).rotate((0, 0, 0), (0, 1, 0), 25)
    part = plate.union(cq.Workplane().circle(3).extrude(20).translate((0, 0, -10)))
    return part.edges("%ELLIPSE").edges(cq.selectors.NearestToPointSelector((0, 0, 0)))


CALLS = [
    pytest.param(box_edge, laws.arc_length(1.0), None, id="box-edge-valid"),
    pytest.param(box_edge, laws.constant(50.0), vr.VRFilletError, id="box-edge-ball-too-big"),
    pytest.param(box_top_loop, laws.constant(0.5), None, id="box-top-loop-mitred"),
    pytest.param(tetrahedron_corners, laws.chord(1.0), vr.VRFilletError, id="tetrahedron-corner-refused"),
    pytest.param(prism_corners, laws.chord(1.0), None, id="prism-corners-rolled"),
    pytest.param(box_edge, laws.chord(1.0), vr.SelectionError, id="box-edge-bad-kind"),
    pytest.param(ring_on_inclined_plate, laws.chord(1.5), None, id="ring-valid"),
    pytest.param(ring_on_inclined_plate, laws.constant(40.0), vr.VRFilletError, id="ring-ball-too-big"),
]


@pytest.mark.parametrize("make, law, raises", CALLS)
def test_input_and_stack_unchanged(make, law, raises):
    selection = make()
    before = _state(selection)
    kind = "elliptic" if raises is vr.SelectionError else "spherical"
    if raises is None:
        selection.vrfillet(law, kind=kind)
    else:
        with pytest.raises(raises):
            selection.vrfillet(law, kind=kind)
    assert _state(selection) == before


def test_a_ball_too_big_for_the_faces_raises():
    with pytest.raises(vr.BallFitError):
        box_edge().vrfillet(laws.constant(50.0))


def test_core_call_leaves_its_arguments_unchanged():
    solid = cq.Workplane().box(10, 6, 4).val()
    edge = solid.Edges()[0]
    before, edge_before = fc.snapshot(solid), fc.brep_hash(edge.wrapped)
    vr.vr_fillet(solid, [edge], laws.arc_length(1.0))
    with pytest.raises(vr.SelectionError):
        vr.vr_fillet(solid, [edge], laws.arc_length(1.0), kind="elliptic")
    with pytest.raises(vr.VRFilletError):  # every edge, with a ball too big for the box
        vr.vr_fillet(solid, solid.Edges(), laws.constant(50.0))
    assert fc.snapshot(solid) == before and fc.brep_hash(edge.wrapped) == edge_before


# Parts on which OCCT's Boolean tools, left to update their arguments in place, changed
# the caller's solid (found by the fuzz run once vr_fillet stopped deep-copying the
# part): the edges and vertices where the split meets the faces it keeps have their
# tolerances raised; the section that finds a cap's side does the same.
IN_PLACE_CASES = [
    pytest.param({"family": "convex_polygon", "dims": {"gaps": [1.0, 1.0, 1.0], "height": 2.0, "rx": 3.0, "ry": 3.0},
                  "focus": False, "picks": [0], "law": {"name": "constant", "r0": 1.0, "c": 1.0},
                  "kind": "spherical", "scale": 1.0}, None, id="prism-edge"),
    pytest.param({"family": "cone_plate", "dims": {"plate": 20.0, "thickness": 2.0, "incline": 0.0, "radius": 1.5,
                                                   "height": 6.0, "top_ratio": 0.2},
                  "focus": False, "picks": [0], "law": {"name": "constant", "r0": 1.0, "c": 1.0},
                  "kind": "spherical", "scale": 1.0}, None, id="cone-on-plate"),
    pytest.param({"family": "star_polygon", "dims": {"gaps": [2.255, 1.0204, 2.9567, 1.4594, 2.4364, 1.6455, 2.1364,
                                                              2.6421],
                                                     "radii": [4.7602, 3.1578, 5.854, 7.0452, 5.804, 6.0029, 7.4996,
                                                               3.6701], "height": 3.6985},
                  "focus": True, "picks": [71], "law": {"name": "area", "r0": 1.0, "c": 0.214602, "r_max": 2.8266},
                  "kind": "circular", "scale": 1.0}, vr.TopologyError, id="star-cap-side-section"),
]


@pytest.mark.parametrize("case, raises", IN_PLACE_CASES)
def test_occt_tools_do_not_update_the_callers_solid_in_place(case, raises):
    """The BRep text of the caller's solid (every tolerance, curve and pcurve) is the same
    after the call, whether it returns a solid or raises."""
    solid = fc.build_part(case)
    edges = fc.select_edges(case, solid)
    law = fc.make_law(case["law"], case["scale"])
    before = fc.brep_hash(solid.wrapped)
    if raises is None:
        result = vr.vr_fillet(solid, edges, law, kind=case["kind"])
        assert fc.judge_result(result, law) is None
    else:
        with pytest.raises(raises):
            vr.vr_fillet(solid, edges, law, kind=case["kind"])
    assert fc.brep_hash(solid.wrapped) == before


def test_the_shapefix_fallback_does_not_change_the_callers_solid(monkeypatch):
    """When an insertion's local check fails, ShapeFix mends the result; it updates edges
    and vertices in place, and the untouched faces are the caller's, so it works on a
    copy.  Forced here on a ring on an inclined plate (without the copy, its input
    changed): the result is valid and the caller's BRep text the same."""
    from cq_vrfillet import assembly, topology

    for module in (topology, assembly):  # the in-place and stitched paths', the sewn path's
        monkeypatch.setattr(module, "valid_where_changed",
                            lambda shape, before, shells_known=False, edges_kept=False, new_faces=None: False)
    case = {"family": "cylinder_plate", "dims": {"plate": 20.0, "thickness": 3.6181, "incline": 38.3834,
                                                 "radius": 1.5, "height": 6.0},
            "focus": False, "picks": [83, 83, 83], "law": {"name": "constant", "r0": 1.0, "c": 1.0},
            "kind": "spherical", "scale": 1.0}
    solid = fc.build_part(case)
    law = fc.make_law(case["law"], 1.0)
    before = fc.brep_hash(solid.wrapped)
    result = vr.vr_fillet(solid, fc.select_edges(case, solid), law)
    assert fc.judge_result(result, law) is None
    assert fc.brep_hash(solid.wrapped) == before


# Open chains whose two ends one end face cuts: a post through an inclined plate, which
# pokes out below it, filleted where it meets the plate's underside; the edge ends at both
# sides on the post's own end plane (fuzz cases that raised "the end cap's side across a
# base face could not be found": both cut curves were taken for each corner).
BOTH_ENDS_ON_ONE_FACE = [
    {"family": "cylinder_plate", "dims": {"plate": 21.4217, "thickness": 5.7803, "incline": 22.1516, "radius": 6.0,
                                          "height": 6.0},
     "focus": False, "picks": [53], "law": {"name": "constant", "r0": 1.0, "c": 1.0}, "kind": "spherical",
     "scale": 1.0},
    {"family": "cone_plate", "dims": {"plate": 36.2501, "thickness": 6.0, "incline": 20.8018, "radius": 4.5467,
                                      "height": 6.0, "top_ratio": 0.2},
     "focus": True, "picks": [141], "law": {"name": "constant", "r0": 1.0, "c": 1.0}, "kind": "spherical",
     "scale": 1.0},
    # sewn, not stitched: the sewing updates what it joins in place, so it works on copies
    {"family": "two_cylinders", "dims": {"r1": 2.6708, "r2": 1.689, "angle": 35.8543, "offset": 0.0, "length": 10.0},
     "focus": True, "picks": [13], "law": {"name": "chord", "r0": 0.0969, "c": 0.137037}, "kind": "spherical",
     "scale": 1.0},
]


@pytest.mark.parametrize("case", BOTH_ENDS_ON_ONE_FACE, ids=["cylinder post", "cone post", "two cylinders (sewn)"])
def test_a_chain_whose_two_ends_one_face_cuts(case):
    """Each corner takes its own cut curve and cap side; the result passes the fuzz's
    judge (valid, tangent, the law held, the balls on one side, the STEP round trip) and
    the caller's solid is as it was.  With a constant law, OCCT's fillet of the same edge
    has as many faces and adds the same volume: to 1e-7 of the change on the cylinder
    post, within the 30° plate's 5e-6 of the part (docs/blending.md §5) on the cone, whose
    blend OCCT approximates to 2e-3."""
    from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet

    solid = fc.build_part(case)
    edges = fc.select_edges(case, solid)
    law = fc.make_law(case["law"], 1.0)
    before = fc.brep_hash(solid.wrapped)
    result = vr.vr_fillet(solid, edges, law)
    assert fc.judge_result(result, law) is None
    assert fc.brep_hash(solid.wrapped) == before
    if case["law"]["name"] != "constant":
        return
    maker = BRepFilletAPI_MakeFillet(solid.wrapped)
    for edge in edges:
        maker.Add(case["law"]["c"], edge.wrapped)
    maker.Build()
    assert maker.IsDone()
    theirs = maker.Shape()
    assert len(cq.Shape.cast(result).Faces()) == len(cq.Shape.cast(theirs).Faces())
    whole = volume(solid.wrapped)
    ours_change, their_change = volume(result) - whole, volume(theirs) - whole
    bound = 1e-7 * abs(their_change) if case["family"] == "cylinder_plate" else 5e-6 * whole
    assert abs(ours_change - their_change) < bound


# -- scale invariance ------------------------------------------------------------------------
SCALE_CASES = [
    pytest.param({"family": "box", "dims": {"lx": 10, "ly": 6, "lz": 4}, "focus": False, "picks": [0],
                  "law": {"name": "arc_length", "c": 1.5, "r0": 0.955}, "kind": "spherical"}, id="box-arc-length"),
    pytest.param({"family": "wedge", "dims": {"width": 12, "height": 5, "depth": 6, "a1": 60, "a2": 110},
                  "focus": False, "picks": [2], "law": {"name": "power", "c": 1.2, "p": 1.4, "r0": 0.6},
                  "kind": "circular"}, id="wedge-power"),
    pytest.param({"family": "cylinder_plate", "dims": {"plate": 30, "thickness": 4, "incline": 25, "radius": 3,
                                                       "height": 10},
                  "focus": True, "picks": [0], "law": {"name": "area", "c": 0.4, "r0": 1.0, "r_max": 3.0},
                  "kind": "spherical"}, id="ring-area-rmax"),
]


def _fillet_at(case, scale):
    case = {**case, "scale": scale}
    solid = fc.build_part(case)
    return cq.Shape.cast(vr.vr_fillet(solid, fc.select_edges(case, solid), fc.make_law(case["law"], scale),
                                      kind=case["kind"]))


def _blend_points(shape: cq.Shape, n: int = 5):
    """Points of the blend faces on an n × n grid of their parameters."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepTools import BRepTools

    points = []
    faces = shape.Faces()
    for index in blend_faces(shape):
        topo = faces[index].wrapped
        u0, u1, v0, v1 = BRepTools.UVBounds_s(topo)
        surface = BRep_Tool.Surface_s(topo)
        for a in range(n):
            for b in range(n):
                u = u0 + (u1 - u0) * (a + 0.5) / n
                v = v0 + (v1 - v0) * (b + 0.5) / n
                points.append(surface.Value(u, v).Coord())
    return points


@pytest.mark.parametrize("case", SCALE_CASES)
@pytest.mark.parametrize("scale", [0.001, 1000.0])
def test_same_result_at_every_scale(case, scale):
    """The part at 0.001x and 1000x gives the unit result scaled: validity, topology,
    volume, continuity, and the blend faces themselves (the scaled blend's points,
    brought back to unit size, lie on the unit blend to 1e-6 of the part's size)."""
    from cq_vrfillet.check import continuity
    from cq_vrfillet.topology import distance, point_vertex

    unit = _fillet_at(case, 1.0)
    assert unit.isValid()
    v1, blends = volume(unit.wrapped), len(blend_faces(unit))
    assert blends >= 1
    scaled = _fillet_at(case, scale)
    assert scaled.isValid()
    assert len(blend_faces(scaled)) == blends
    assert len(scaled.Faces()) == len(unit.Faces())
    assert volume(scaled.wrapped) / scale ** 3 == pytest.approx(v1, rel=1e-6)
    report = continuity(scaled)
    assert report.worst_gap <= 1e-6 * 30.0 * scale
    assert report.worst_angle <= 1e-5
    # measured at unit size: OCCT's extrema lose points on faces a few 1e-3 across
    targets = [unit.Faces()[index].wrapped for index in blend_faces(unit)]
    for point in _blend_points(scaled):
        there = point_vertex([x / scale for x in point])
        assert min(distance(face, there) for face in targets) <= 1e-6 * 30.0


# -- STEP round trip -------------------------------------------------------------------------
@pytest.mark.parametrize("case", SCALE_CASES + [
    pytest.param({"family": "star_polygon", "dims": {"gaps": [1, 1.5, 1, 2, 1.2], "radii": [6, 3, 7, 4, 6.5],
                                                     "height": 5},
                  "focus": False, "picks": [1], "law": {"name": "chord", "c": 1.2, "r0": 0.85},
                  "kind": "spherical"}, id="star-chord"),
])
def test_step_round_trip_keeps_validity_and_volume(case, tmp_path):
    result = _fillet_at(case, 1.0)
    path = tmp_path / "result.step"
    cq.exporters.export(cq.Workplane().add(result), str(path))
    back = cq.importers.importStep(str(path)).findSolid()
    assert back.isValid()
    assert len(back.Faces()) == len(result.Faces())
    assert volume(back.wrapped) == pytest.approx(volume(result.wrapped), rel=1e-6)


# -- bounded work ----------------------------------------------------------------------------
def _near_flat_edge():
    """A block whose bottom bends by 1.1° at x = 10: θ ≈ 0.02 rad along that edge."""
    profile = [(0, 0), (10, 0), (20, 0.2), (20, 5), (0, 5)]
    part = cq.Workplane("XZ").polyline(profile).close().extrude(-6)
    return part.edges(cq.selectors.NearestToPointSelector((10, 3, 0)))


BOUNDED = [
    pytest.param(box_edge, laws.constant(1e4), id="huge-constant"),
    pytest.param(box_edge, laws.arc_length(1e4), id="huge-arc-length"),
    pytest.param(box_edge, laws.constant(1e-5), id="tiny-constant"),
    pytest.param(box_edge, laws.chord(1e-5), id="tiny-chord"),
    pytest.param(_near_flat_edge, laws.arc_length(0.5), id="theta-to-0-arc-length"),
    pytest.param(_near_flat_edge, laws.power(0.05, 2.5), id="theta-to-0-power"),
    pytest.param(_near_flat_edge, laws.range_distance(0.05), id="theta-to-0-range"),
    pytest.param(_near_flat_edge, laws.constant(0.5), id="theta-to-0-constant"),
]


@pytest.mark.parametrize("make, law", BOUNDED)
def test_bounded_work_ends_in_a_named_error_or_a_valid_solid(make, law):
    selection = make()
    start = time.perf_counter()
    try:
        result = selection.vrfillet(law).val()
    except vr.VRFilletError as exc:
        assert str(exc), "a named error says what went wrong"
        result = None
    seconds = time.perf_counter() - start
    assert seconds < BUDGET, f"{seconds:.1f} s"
    if result is not None:
        assert fc.judge_result(result.wrapped, law) is None


def test_every_error_is_a_vrfillet_error_importable_from_the_package():
    """The error tree of issue 6: each kind a subclass of VRFilletError, all importable
    from cq_vrfillet itself, as a user writing ``except`` clauses needs them."""
    kinds = ["LawError", "SurfaceError", "ProjectionError", "SelectionError", "SpineError", "BallFitError",
             "OverlapError", "RefinementError", "StepTooSmallError", "ThetaSingularityError", "BudgetExceededError", "FitError",
             "BlendError", "TopologyError", "CornerError"]
    for name in kinds:
        kind = getattr(vr, name)
        assert issubclass(kind, vr.VRFilletError) and kind is not vr.VRFilletError, name
        assert name in vr.__all__
    from cq_vrfillet import blend, topology

    assert topology.TopologyError is vr.TopologyError and topology.CornerError is vr.CornerError
    assert issubclass(vr.OverlapError, vr.BallFitError)  # an overlap is a ball that does not fit
    assert blend.BlendError is vr.BlendError
