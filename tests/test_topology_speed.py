"""The insertion's fast paths (topology.py, cuts.py) against the reference paths they replace, on the
test parts and on the real part 11752.stp: the same faces, the same volume to round-off,
valid solids, and continuity no worse.

- A blend ending on a plane that holds one of its cross sections is cut by that
  iso-line of the blend (``_cross_section_on_plane``), where the reference interpolates
  the crossing (``_plane_cut_edges``' degree-7 curve).
- A straight linkage curve run at constant speed goes to the split as a line
  (``_straight_linkage``), with its parameter's map from the blend's β for the blend's
  pcurves, where the reference splits by the cubic B-spline.
"""

from __future__ import annotations

from pathlib import Path

import cadquery as cq
import numpy as np
import pytest
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.TopAbs import TopAbs_FACE
from OCP.TopLoc import TopLoc_Location
from test_fillet import boss_foot_chain, box_edge, l_block_inner_edge, rib_toe, top_ring
from test_insertion_speedups import _plane_ends, slanted_end_edge

from cq_vrfillet import cuts, laws, topology
from cq_vrfillet.check import continuity
from cq_vrfillet.edges import edge_surfaces
from cq_vrfillet.fillet import vr_fillet
from cq_vrfillet.topology import faces_volume, subshapes, volume


@pytest.fixture(autouse=True)
def _general_fuse(monkeypatch):
    """These are the General Fuse path's own shortcuts: the in-place insertion
    (``topology.IN_PLACE``, compared with that path in ``test_in_place.py``) is off."""
    monkeypatch.setattr(topology, "IN_PLACE", False)


PART = Path("/work/shared/parts/11752.stp")

SECTION_CASES = [(box_edge, laws.constant(1.0)), (l_block_inner_edge, laws.constant(1.0)),
                 (rib_toe, laws.chord(1.5)), (boss_foot_chain, laws.constant(1.0))]
SECTION_IDS = ["box", "l-block", "rib-chord", "boss-foot"]


def _without_sections(monkeypatch):
    """The reference path: every plane cut interpolated."""
    monkeypatch.setattr(cuts, "_cross_section_on_plane", lambda *args, **kwargs: None)


def _without_lines(monkeypatch):
    """The reference path: the linkage curves split as the blend's B-splines."""
    monkeypatch.setattr(topology, "_straight_linkage", lambda *args, **kwargs: None)


def _blend_boundary_lines(solid):
    """How many of the solid's blend faces' edges lie on lines, and the worst distance
    between each such edge and its blend through its pcurve (dense samples)."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve2d, BRepAdaptor_Surface
    from OCP.Geom import Geom_BSplineSurface, Geom_Line

    count, worst = 0, 0.0
    for face in subshapes(solid, TopAbs_FACE):
        if not isinstance(BRep_Tool.Surface_s(face), Geom_BSplineSurface):
            continue
        surface = BRepAdaptor_Surface(face, False)
        for edge in subshapes(face, topology.TopAbs_EDGE):
            if not isinstance(BRep_Tool.Curve_s(edge, 0.0, 1.0), Geom_Line):
                continue
            count += 1
            curve, pcurve = BRepAdaptor_Curve(edge), BRepAdaptor_Curve2d(edge, face)
            for t in np.linspace(curve.FirstParameter(), curve.LastParameter(), 201):
                uv = pcurve.Value(float(t))
                worst = max(worst, curve.Value(float(t)).Distance(surface.Value(uv.X(), uv.Y())))
    return count, worst


def _compare(fast, reference) -> None:
    """The two results of one call: valid, the same number of faces, the same volume, and
    continuity no worse (to round-off)."""
    assert BRepCheck_Analyzer(fast, True, True).IsValid()
    assert BRepCheck_Analyzer(reference, True, True).IsValid()
    assert len(subshapes(fast, TopAbs_FACE)) == len(subshapes(reference, TopAbs_FACE))
    v_fast, v_ref = volume(fast), volume(reference)
    assert v_fast == pytest.approx(v_ref, rel=1e-9, abs=0.0)
    fast_report, ref_report = continuity(fast), continuity(reference)
    assert fast_report.worst_gap <= ref_report.worst_gap + 1e-12
    assert fast_report.worst_angle <= ref_report.worst_angle + 1e-12


@pytest.mark.parametrize("make, law", SECTION_CASES, ids=SECTION_IDS)
def test_cross_section_cut_is_the_interpolated_cut(make, law, monkeypatch):
    """Where the plane holds a cross section the cut is that iso-line: within the
    interpolated curve's own error of it (its target 5e-8), exactly on the blend through
    its pcurve and on the plane to round-off, from α = 0 to α = 1 in the same parameter."""
    ends = _plane_ends(make, law)
    assert len(ends) == 2
    for blend, plane in ends:
        (fast,) = cuts._plane_cut_edges(blend, plane)
        with monkeypatch.context() as patched:
            _without_sections(patched)
            (reference,) = cuts._plane_cut_edges(blend, plane)
        fast_curve, ref_curve = BRep_Tool.Curve_s(fast, 0.0, 1.0), BRep_Tool.Curve_s(reference, 0.0, 1.0)
        assert (fast_curve.Degree(), fast_curve.NbPoles()) == (2, 3)  # the rational quadratic arc
        assert ref_curve.NbPoles() > 3
        assert BRep_Tool.Range_s(fast) == BRep_Tool.Range_s(reference) == (0.0, 1.0)
        ts = np.linspace(0.0, 1.0, 1001)
        gaps = [fast_curve.Value(float(t)).Distance(ref_curve.Value(float(t))) for t in ts]
        assert max(gaps) < 5e-8  # the same curve in the same parameter, to the reference's error
        pcurve = BRep_Tool.CurveOnSurface_s(fast, blend.surface, TopLoc_Location(), 0.0, 0.0)
        on_blend = max(fast_curve.Value(float(t)).Distance(blend.surface.Value(pcurve.Value(float(t)).X(),
                                                                               pcurve.Value(float(t)).Y()))
                       for t in ts)
        on_plane = max(plane.Pln().Distance(fast_curve.Value(float(t))) for t in ts)
        assert on_blend < 1e-12 and on_plane < 1e-12
        assert BRep_Tool.Tolerance_s(fast) == BRep_Tool.Tolerance_s(reference) == 1e-7


def test_a_slanted_end_plane_holds_no_cross_section():
    """An end plane at 18° to the edge's normal plane crosses the blend obliquely: the
    iso-line test refuses it, and the curve is interpolated."""
    ends = _plane_ends(slanted_end_edge, laws.constant(1.0))
    curves = [BRep_Tool.Curve_s(cuts._plane_cut_edges(blend, plane)[0], 0.0, 1.0) for blend, plane in ends]
    assert sorted(c.NbPoles() for c in curves)[1] > 3
    slanted = [(blend, plane) for (blend, plane), c in zip(ends, curves) if c.NbPoles() > 3]
    blend, plane = slanted[0]
    frame = plane.Position()
    origin, normal = np.array(frame.Location().Coord()), np.array(frame.Direction().Coord())
    v0, v1 = blend.surface.VKnot(1), blend.surface.VKnot(blend.surface.NbVKnots())
    assert all(cuts._cross_section_on_plane(blend.surface, float(b), origin, normal) is None
               for b in np.linspace(v0, v1, 41))


@pytest.mark.parametrize("make, law", SECTION_CASES, ids=SECTION_IDS)
def test_cross_section_cuts_give_the_reference_solid(make, law, monkeypatch):
    wp = make()
    solid, edges = wp.findSolid().wrapped, [e.wrapped for e in wp.vals()]
    fast = vr_fillet(solid, edges, law)
    _without_sections(monkeypatch)
    reference = vr_fillet(solid, edges, law)
    _compare(fast, reference)


# (make, law, the fewest blend boundary edges on lines in the result)
LINE_CASES = [(box_edge, laws.constant(1.0), 2), (l_block_inner_edge, laws.constant(1.0), 2),
              (box_edge, laws.arc_length(1.0), 2), (rib_toe, laws.chord(1.5), 0)]


@pytest.mark.parametrize("make, law, least", LINE_CASES, ids=["box", "l-block", "box-arc-length", "rib-chord"])
def test_straight_linkages_split_as_lines_give_the_reference_solid(make, law, least, monkeypatch):
    """The linkage curves of a straight edge between planes are lines: the blend face is
    bounded by the split's pieces of them, whose pcurves on it (β an affine map of the
    line's parameter) stay on its boundary rows to round-off; the solid is the
    reference's.

    The rib's toe goes through the sewn assembly (a cap's side crosses a base face), where
    the sewing keeps one of two coincident edges, the split's line or the trimmed blend's
    own B-spline boundary: on an Intel Xeon both were lines, on an AMD EPYC one is (the
    choice follows round-off).  There any line kept must still lie on the blend."""
    wp = make()
    solid, edges = wp.findSolid().wrapped, [e.wrapped for e in wp.vals()]
    fast = vr_fillet(solid, edges, law)
    with monkeypatch.context() as patched:
        _without_lines(patched)
        reference = vr_fillet(solid, edges, law)
    lines, worst = _blend_boundary_lines(fast)
    assert lines >= least and worst < 1e-12
    assert _blend_boundary_lines(reference)[0] == 0
    _compare(fast, reference)


def test_a_straight_linkage_line_is_the_blend_row():
    """The line and its map t = scale β + shift give the blend's boundary row α = 0 and
    α = 1 to round-off over the edge's range; a curved linkage (a ring's) is refused."""
    wp = box_edge()
    blends = []
    original = topology.insert_blend_chain

    def recorded(shape, chain, made, *args, **kwargs):
        blends.extend(made)
        return original(shape, chain, made, *args, **kwargs)

    import cq_vrfillet.fillet as fillet

    fillet.insert_blend_chain = recorded
    try:
        vr_fillet(wp.findSolid().wrapped, [e.wrapped for e in wp.vals()], laws.arc_length(1.0))
        ring = top_ring()
        vr_fillet(ring.findSolid().wrapped, [e.wrapped for e in ring.vals()], laws.constant(1.0))
    finally:
        fillet.insert_blend_chain = original
    box_blend, ring_blend = blends
    for alpha, linkage in ((0.0, box_blend.linkage_p), (1.0, box_blend.linkage_q)):
        line, scale, shift = topology._straight_linkage(linkage)
        b0, b1 = BRep_Tool.Range_s(linkage)
        assert BRep_Tool.Range_s(line) == pytest.approx((scale * b0 + shift, scale * b1 + shift), abs=1e-15)
        curve = BRep_Tool.Curve_s(line, 0.0, 1.0)
        gaps = [curve.Value(scale * float(b) + shift).Distance(box_blend.surface.Value(alpha, float(b)))
                for b in np.linspace(b0, b1, 201)]
        assert max(gaps) < 1e-12
    assert topology._straight_linkage(ring_blend.linkage_p) is None
    assert topology._straight_linkage(ring_blend.linkage_q) is None


@pytest.fixture(scope="module")
def part():
    if not PART.exists():
        pytest.skip(f"{PART} not present")
    return cq.importers.importStep(str(PART)).val()


def test_cross_sections_and_lines_on_the_real_part(part, monkeypatch):
    """11752.stp's first two straight plane/plane edges (5 long or more) that end on one
    plane each (11.1 long, concave): both cuts are iso-lines, the linkages lines, and
    the solid is the reference's (both fast paths off)."""
    import cq_vrfillet as vr

    taken = []
    original = cuts._cross_section_on_plane

    def recorded(*args, **kwargs):
        made = original(*args, **kwargs)
        taken.append(made is not None)
        return made

    compared = 0
    for edge in part.Edges():
        if compared == 2:
            break
        if edge.geomType() != "LINE" or edge.Length() < 5.0:
            continue
        setup = edge_surfaces(part.wrapped, edge.wrapped)
        if {type(setup.P).__name__, type(setup.Q).__name__} != {"Plane"}:
            continue
        taken.clear()
        with monkeypatch.context() as patched:
            patched.setattr(cuts, "_cross_section_on_plane", recorded)
            try:
                fast = vr_fillet(part.wrapped, [edge.wrapped], laws.chord(1.0))
            except vr.CornerError:
                continue  # ends where more faces meet
        assert taken == [True, True]
        # a cap's side runs across a base face here: the blend is sewn in, and sewing
        # keeps one of the two edges along a linkage, the split's line or the blend's row
        # (which, follows round-off: one line on an Intel Xeon, none on an AMD EPYC); a
        # line kept must lie on the blend
        lines, worst = _blend_boundary_lines(fast)
        assert worst < 1e-12  # measured 2.3e-13 and 3.4e-13 where lines were kept
        with monkeypatch.context() as patched:
            _without_sections(patched)
            _without_lines(patched)
            reference = vr_fillet(part.wrapped, [edge.wrapped], laws.chord(1.0))
        assert BRepCheck_Analyzer(fast, True, True).IsValid()
        assert len(subshapes(fast, TopAbs_FACE)) == len(subshapes(reference, TopAbs_FACE))
        # the volume about a point near the change: far faces cancel (the whole adaptive
        # volume of this 4.6e6 mm³ part is good to ~1e-2 mm³ only); summed over 1018
        # faces it is good to a few 1e-9 mm³ (the changed faces' sum and the whole sum
        # differ by 1.9e-9 on one result), where the two changes differ by 1.4e-9
        near = np.array(BRepAdaptor_Curve(edge.wrapped).Value(0.0).Coord())
        before = faces_volume(subshapes(part.wrapped, TopAbs_FACE), near)
        change = faces_volume(subshapes(fast, TopAbs_FACE), near) - before
        reference_change = faces_volume(subshapes(reference, TopAbs_FACE), near) - before
        assert change == pytest.approx(reference_change, rel=0.0, abs=1e-8)  # of 1.19 mm³
        compared += 1
    assert compared == 2


def _distinct_one_by_one(knots):
    """The reference: the knots walked one by one, each compared with its run's first."""
    values, mults = [float(knots[0])], [1]
    for k in knots[1:]:
        if abs(float(k) - values[-1]) <= 1e-15 * max(1.0, abs(values[-1])):
            mults[-1] += 1
        else:
            values.append(float(k))
            mults.append(1)
    return np.array(values), np.array(mults)


def test_distinct_knots_are_the_one_by_one_walk():
    """occt_geometry._distinct (runs found at once) gives the one-by-one walk's knots and
    multiplicities exactly, on clamped, repeated, near-repeated and creeping knots."""
    from cq_vrfillet.occt_geometry import _distinct

    rng = np.random.default_rng(7)
    cases = [np.r_[[0.0] * 4, np.sort(rng.random(50)), [1.0] * 4],
             np.r_[[0.0] * 4, [0.5, 0.5, 0.5 + 1e-16, 0.7], [1.0] * 4],
             np.r_[[-3.0] * 3, np.repeat(np.linspace(-2.0, 5.0, 9), 2), [6.0] * 3],
             np.r_[[0.0] * 4, np.cumsum(np.full(10, 4e-16)), [1.0] * 4],  # creeps: walked one by one
             np.r_[[0.0] * 4, np.linspace(0.0, 1.0, 1030)[1:-1], [1.0] * 4]]
    cases += [np.sort(rng.choice(np.r_[rng.random(8) * 10.0, 1e-16 * rng.integers(0, 5, 4)], 20)) for _ in range(100)]
    for knots in cases:
        (values, mults), (ref_values, ref_mults) = _distinct(knots), _distinct_one_by_one(knots)
        assert np.array_equal(values, ref_values) and np.array_equal(mults, ref_mults)


def test_a_linkages_boxes_from_its_poles_hold_its_pieces_as_occts_do(monkeypatch):
    """The tools' boxes of an insertion from the linkage curves' own poles
    (``topology._pole_boxes``; OCCT's ``BndLib_Add3dCurve`` took 9 of a tube's 70 ms):
    each of the 24 pieces of each linkage of a tube's four rims lies in its box (1001
    points of each piece), each holds OCCT's box of its piece and is wider by less than
    a quarter of the piece's chord, and the result is the one OCCT's boxes give."""
    from OCP.BndLib import BndLib_Add3dCurve
    from OCP.Bnd import Bnd_Box
    from OCP.TopoDS import TopoDS
    checked = []
    original = topology._tool_boxes

    def check_then_box(tools, tol, pieces=24):  # while the call knows its curves' arrays
        for tool in tools:
            if tool.ShapeType() != topology.TopAbs_EDGE:
                continue
            edge = TopoDS.Edge_s(tool)
            boxes = topology._pole_boxes(edge, pieces)
            if boxes is None:
                continue
            curve = BRepAdaptor_Curve(edge)
            ends = np.linspace(curve.FirstParameter(), curve.LastParameter(), pieces + 1)
            for k, box in enumerate(boxes):
                points = np.array([curve.Value(t).Coord() for t in np.linspace(ends[k], ends[k + 1], 1001)])
                assert (points >= box[:3] - 1e-12).all() and (points <= box[3:] + 1e-12).all()
                occt = Bnd_Box()
                BndLib_Add3dCurve.Add_s(curve, float(ends[k]), float(ends[k + 1]), 0.0, occt)
                theirs = np.array(occt.Get())
                chord = float(np.linalg.norm(points[-1] - points[0]))
                assert (box[:3] <= theirs[:3] + 1e-7).all() and (box[3:] >= theirs[3:] - 1e-7).all()
                assert np.abs(theirs - box).max() < 0.25 * chord  # the hull of the piece's poles, a little wider
            checked.append(edge)
        return original(tools, tol, pieces)

    monkeypatch.setattr(topology, "_tool_boxes", check_then_box)
    tube = cq.Workplane().circle(10).circle(7).extrude(20)
    ours = tube.edges().vrfillet(laws.constant(0.5)).val()
    assert len(checked) == 8
    monkeypatch.setattr(topology, "_pole_boxes", lambda edge, pieces: None)
    reference = tube.edges().vrfillet(laws.constant(0.5)).val()
    assert abs(topology.volume(ours.wrapped) - topology.volume(reference.wrapped)) < 1e-12 * topology.volume(
        reference.wrapped)
    assert len(ours.Faces()) == len(reference.Faces()) and ours.isValid()
