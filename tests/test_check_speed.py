"""The shortcuts in the per-insertion checks against the computations they stand in for,
on real parts.

A cylinder's volume share, ∫ (x − x0)·n dA / 3, comes from Green's theorem over its
pcurves (``volumes._curved_share``) instead of OCCT's adaptive rule where a pcurve is a
long B-spline (a hole's wall cut by a blend's linkage curve of 510 spans).  Taken on
every cylinder (``many=0``): on the cylinders of 11752.stp, on those the insertions of
the benchmark parts integrate, and on cylinders bounded by oblique lines, circles and
B-splines, turned either way and about points off their axes, it must be OCCT's value
at a tight tolerance (eps 1e-12) to 1e-11, and the B-spline cuts it leaves out as lying
at one height must not change it.
"""

from __future__ import annotations

from pathlib import Path

import cadquery as cq
import math

import numpy as np
import pytest
from OCP.BRep import BRep_Tool
from OCP.BRepGProp import BRepGProp_Domain, BRepGProp_Face, BRepGProp_Vinert
from OCP.BRepTools import BRepTools
from OCP.Geom import Geom_CylindricalSurface
from OCP.TopAbs import TopAbs_FACE, TopAbs_VERTEX
from OCP.TopoDS import TopoDS
from OCP.gp import gp_Pnt
from test_fillet import cylinder_on_plate_ring, top_ring

from cq_vrfillet import check, laws, topology, volumes
from cq_vrfillet.fillet import vr_fillet

PART = Path("/work/shared/parts/11752.stp")
NEAR = np.array([1.5, -2.25, 0.75])


def occt_share(face, near, eps=1e-12) -> float:
    """OCCT's adaptive rule for ∫ (x − x0)·n dA / 3 over one face, at a tight tolerance."""
    return BRepGProp_Vinert(BRepGProp_Face(face), BRepGProp_Domain(face), gp_Pnt(*near.tolist()), eps).Mass()


def cylinders_of(faces):
    return [f for f in faces if isinstance(BRep_Tool.Surface_s(f), Geom_CylindricalSurface)]


def _shares_taken(make, radius: float):
    """The faces (and reference points) whose shares an insertion into ``make()`` takes,
    on the General Fuse path (``IN_PLACE`` off: the strips' shares; in place, a ring
    takes the whole faces' shares before and after, the same cylinders cut the same way)."""
    seen = []
    original = topology.faces_volume

    def record(faces, near, eps=1e-9, closure=1e-12):
        seen.extend((f, np.asarray(near, dtype=float)) for f in faces)
        return original(faces, near, eps, closure)

    wp = make()
    topology.faces_volume = record
    topology.IN_PLACE = False
    try:
        vr_fillet(wp.findSolid().wrapped, [e.wrapped for e in wp.vals()], laws.constant(radius))
    finally:
        topology.faces_volume = original
        topology.IN_PLACE = True
    return seen


def _bspline_cut_integrated(face) -> bool:
    """Whether the cylinder's share integrates a pcurve by the refined rule (a B-spline not
    left out as lying at one height: these cylinders' lines run along u or v)."""
    calls = []
    original = volumes._refined

    def spy(*args, **kwargs):
        calls.append(args)
        return original(*args, **kwargs)

    volumes._refined = spy
    try:
        volumes._curved_share(face, NEAR, many=0)
    finally:
        volumes._refined = original
    return bool(calls)


@pytest.mark.parametrize("make", [cylinder_on_plate_ring, top_ring])
def test_cylinder_shares_of_an_insertion_are_occts_rule(make):
    """The hole's wall the 30° plate's ring cuts (pcurves of 510 spans, integrated by the
    rule; the one cylinder taken by default) and the ring's top cylinder (cut at one
    height by a pcurve of 65 poles: closed form, left to OCCT by default)."""
    cylinders = [(f, near) for f, near in _shares_taken(make, 1.0) if cylinders_of([f])]
    assert cylinders
    integrated = 0
    for face, near in cylinders:
        integrated += _bspline_cut_integrated(face)
        assert (volumes._curved_share(face, near) is None) == (make is top_ring)
        for turned in (face, TopoDS.Face_s(face.Reversed())):
            for x0 in (near, near + np.array([3.0, -2.0, 5.0])):
                share = volumes._curved_share(turned, x0, many=0)
                assert share is not None  # the closed form, not the fallback
                assert share == pytest.approx(occt_share(turned, x0), rel=1e-11)
    assert integrated == (1 if make is cylinder_on_plate_ring else 0)


@pytest.mark.parametrize("make", [cylinder_on_plate_ring, top_ring])
def test_a_cut_at_one_height_left_out_does_not_change_the_share(make):
    """A B-spline cut whose poles' heights differ by rounding is left out of ∮ F dv; with
    nothing left out (closure 0) the rule integrates it, to the same share."""
    for face, near in _shares_taken(make, 1.0):
        if cylinders_of([face]):
            fast = volumes._curved_share(face, near, many=0)
            full = volumes._curved_share(face, near, closure=0.0, many=0)
            if full is not None:  # closure 0 also refuses a gap of rounding
                assert fast == pytest.approx(full, rel=1e-13, abs=1e-13)


def test_cylinder_shares_of_the_real_part_are_occts_rule():
    """Every cylinder of 11752.stp (holes, bosses, rounds): the closed form agrees with
    OCCT's rule to 1e-11 where it is taken, on 42 of the 72; the other 30 have pcurves
    that miss each other at a vertex by 3e-9 to 5e-3 (more than 1e-12 of their size)
    and are left to OCCT's rule."""
    if not PART.exists():
        pytest.skip(f"{PART} not present")
    part = cq.importers.importStep(str(PART)).val().wrapped
    cylinders = cylinders_of(topology.subshapes(part, TopAbs_FACE))
    assert len(cylinders) >= 50
    taken = 0
    for face in cylinders:
        share = volumes._curved_share(face, NEAR, many=0)
        if share is not None:
            taken += 1
            assert share == pytest.approx(occt_share(face, NEAR), rel=1e-11, abs=1e-9)
    assert taken >= 40


# -- the continuity check's evaluations ------------------------------------------------------
def _reference_point_and_normal(evaluator, u: float, v: float):
    """The point and oriented unit normal as gp_Vec computes them (what the check used)."""
    from OCP.gp import gp_Pnt, gp_Vec

    p, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
    evaluator.surface.D1(u, v, p, du, dv)
    n = du.Crossed(dv)
    size = n.Magnitude()
    if size <= check._SINGULAR_NORMAL * du.Magnitude() * dv.Magnitude() or size == 0.0:
        return p.Coord(), None
    s = evaluator.sign / size
    return p.Coord(), (n.X() * s, n.Y() * s, n.Z() * s)


def _filleted(make, radius: float):
    wp = make()
    return vr_fillet(wp.findSolid().wrapped, [e.wrapped for e in wp.vals()], laws.constant(radius))


@pytest.mark.parametrize("shape", ["ring", "plate", "part"])
def test_the_continuity_checks_normals_are_gp_vecs(shape):
    """On every face of a filleted ring, a filleted cylinder on a 30° plate (blends,
    planes, cylinders) and 11752.stp, turned either way, on a grid over each face's
    parameter box, its edges taken in: the same points as OCCT's, and normals within
    1e-15 of gp_Vec's cross product and magnitude (the same operations in Python floats)."""
    from OCP.BRepTools import BRepTools

    if shape == "part":
        if not PART.exists():
            pytest.skip(f"{PART} not present")
        solid = cq.importers.importStep(str(PART)).val().wrapped
    else:
        result = _filleted(top_ring if shape == "ring" else cylinder_on_plate_ring, 1.0)
        solid = getattr(result, "wrapped", result)
    faces = topology.subshapes(solid, TopAbs_FACE)
    worst = 0.0
    for face in faces[:300]:
        for turned in (face, TopoDS.Face_s(face.Reversed())):
            evaluator = check._FaceEvaluator(turned)
            u0, u1, v0, v1 = BRepTools.UVBounds_s(turned)
            for u in np.linspace(u0, u1, 7):
                for v in np.linspace(v0, v1, 7):
                    (p, n), (p_ref, n_ref) = evaluator.point_and_normal(u, v), \
                        _reference_point_and_normal(evaluator, float(u), float(v))
                    assert p == p_ref
                    assert (n is None) == (n_ref is None)
                    if n is not None:
                        worst = max(worst, float(np.abs(np.subtract(n, n_ref)).max()))
    assert worst <= 1e-15


# -- the region the local check looks at ----------------------------------------------------
def _reference_region(shape, before):
    """changed_region as it was computed: each face of ``shape`` by ``subshapes``, the new
    ones with the faces at each of their vertices (an ancestor map of the whole shape)."""
    from OCP.TopAbs import TopAbs_VERTEX
    from OCP.TopExp import TopExp
    from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_IndexedMapOfShape

    before_faces = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(before, TopAbs_FACE, before_faces)
    at_vertex = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndUniqueAncestors_s(shape, TopAbs_VERTEX, TopAbs_FACE, at_vertex)
    region = TopTools_IndexedMapOfShape()
    for face in topology.subshapes(shape, TopAbs_FACE):
        if before_faces.Contains(face):
            continue
        region.Add(face)
        for vertex in topology.subshapes(face, TopAbs_VERTEX):
            for neighbour in at_vertex.FindFromKey(vertex):
                region.Add(neighbour)
    return [region.FindKey(i) for i in range(1, region.Extent() + 1)]


@pytest.mark.parametrize("make", ["box", "bracket", "part"])
def test_the_changed_region_is_the_reference_one(make, monkeypatch):
    """The faces each insertion's local check looks at (a box edge; the bracket's eight
    edges, two insertions; a hole rim of 11752.stp, whose 1018 faces the region is picked
    from): the same faces, in the same order, as the per-face exploration gives, and the
    check's verdict is the whole analyzer's."""
    import sys

    from OCP.BRepCheck import BRepCheck_Analyzer
    from test_adjacency import _recording_checks

    from cq_vrfillet.region_check import _changed_region, changed_region

    calls = _recording_checks(monkeypatch)
    if make == "box":
        from test_fillet import box_edge
        wp = box_edge()
        solid, edges, radius = wp.findSolid().wrapped, [e.wrapped for e in wp.vals()], 1.0
    elif make == "bracket":
        sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "examples"))
        import bracket
        part = bracket.bracket()
        solid, radius = part.val().wrapped, 2.0 ** 0.5
        edges = [part.edges(bracket.Near(p)).val().wrapped for p in bracket.EDGES.values()]
    else:
        if not PART.exists():
            pytest.skip(f"{PART} not present")
        from test_real_part import _rims
        part = cq.importers.importStep(str(PART)).val()
        solid, edges, radius = part.wrapped, [e.wrapped for e in _rims(part, 1)], 0.3
    vr_fillet(solid, edges, laws.constant(radius))
    assert calls
    for shape, before, answer in calls:
        region = changed_region(shape, before)
        reference = _reference_region(shape, before)
        assert len(region) == len(reference) and all(a.IsEqual(b) for a, b in zip(region, reference))
        border = _changed_region(shape, _face_map(before))[1]
        new_vertices = {hash(v) for f in reference if not _face_map(before).Contains(f)
                        for v in topology.subshapes(f, TopAbs_VERTEX)}
        assert border.Extent() == len(new_vertices)
        assert answer == BRepCheck_Analyzer(shape).IsValid()


def _face_map(shape):
    from OCP.TopExp import TopExp
    from OCP.TopTools import TopTools_IndexedMapOfShape

    faces = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, faces)
    return faces


def _patch_on_cylinder(pcurves):
    """A face on a cylinder of radius 2.5 (axis through (1, -2, 0.5) along (0.3, 0.4, 0.866),
    a frame turned off the world's), bounded by the given closed loop of 2-D curves in its
    (u, v) plane, each with its range."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
    from OCP.BRepLib import BRepLib
    from OCP.Geom import Geom_CylindricalSurface
    from OCP.gp import gp_Ax3, gp_Dir

    surface = Geom_CylindricalSurface(gp_Ax3(gp_Pnt(1.0, -2.0, 0.5), gp_Dir(0.3, 0.4, 0.866)), 2.5)
    wire = BRepBuilderAPI_MakeWire()
    for curve, t0, t1 in pcurves:
        wire.Add(BRepBuilderAPI_MakeEdge(curve, surface, t0, t1).Edge())
    face = BRepBuilderAPI_MakeFace(surface, wire.Wire(), True).Face()
    BRepLib.BuildCurves3d_s(face)
    return face


def _segment(a, b):
    from OCP.GCE2d import GCE2d_MakeSegment
    from OCP.gp import gp_Pnt2d

    segment = GCE2d_MakeSegment(gp_Pnt2d(*a), gp_Pnt2d(*b)).Value()
    return segment, segment.FirstParameter(), segment.LastParameter()


@pytest.mark.parametrize("loop", ["parallelogram", "disc", "spline"])
def test_cylinder_shares_along_oblique_pcurves_are_occts_rule(loop):
    """Cylinder faces bounded by pcurves that run across both u and v: a parallelogram
    of oblique lines (a strip wound round like a helix), a disc (a circle in (u, v)), and
    a periodic B-spline loop; turned either way, about points on and off the axis."""
    from OCP.Geom2d import Geom2d_Circle
    from OCP.Geom2dAPI import Geom2dAPI_Interpolate
    from OCP.TColgp import TColgp_HArray1OfPnt2d
    from OCP.gp import gp_Ax2d, gp_Dir2d, gp_Pnt2d

    if loop == "parallelogram":
        corners = [(0.3, -1.0), (4.1, 0.2), (4.1, 2.9), (0.3, 1.7)]
        face = _patch_on_cylinder([_segment(corners[k], corners[(k + 1) % 4]) for k in range(4)])
    elif loop == "disc":
        circle = Geom2d_Circle(gp_Ax2d(gp_Pnt2d(2.0, 1.0), gp_Dir2d(0.6, 0.8)), 0.9)
        face = _patch_on_cylinder([(circle, 0.0, 2.0 * np.pi)])
    else:
        points = TColgp_HArray1OfPnt2d(1, 5)
        for k, (u, v) in enumerate([(1.0, 0.0), (2.5, 0.7), (3.2, 2.0), (1.8, 2.6), (0.7, 1.3)]):
            points.SetValue(k + 1, gp_Pnt2d(u, v))
        interpolate = Geom2dAPI_Interpolate(points, True, 1e-9)
        interpolate.Perform()
        spline = interpolate.Curve()
        face = _patch_on_cylinder([(spline, spline.FirstParameter(), spline.LastParameter())])
    for turned in (face, TopoDS.Face_s(face.Reversed())):
        for x0 in (np.array([1.0, -2.0, 0.5]), NEAR, np.array([-4.0, 6.0, 9.0])):
            share = volumes._curved_share(turned, x0, many=0)
            assert share is not None
            assert share == pytest.approx(occt_share(turned, x0), rel=1e-11)
    assert abs(volumes._curved_share(face, NEAR, many=0)) > 0.1


@pytest.mark.parametrize("make", [lambda: cq.Workplane().box(10, 8, 4),
                                  lambda: cq.Workplane().polygon(5, 10).extrude(3)], ids=["box", "pentagon"])
def test_sphere_shares_are_occts_rule(make):
    """A sphere's share by Green's theorem over its pcurves (``volumes._sphere_share``):
    the corners' spheres of a box's and a pentagonal prism's twelve and fifteen edges
    filleted (three degree-7 pcurves each), turned either way and about two points,
    against OCCT's adaptive rule at eps 1e-13, to 1e-11 of the face's area."""
    part = make().edges().vrfillet(laws.constant(0.6))
    spheres = [f.wrapped for f in part.faces().vals() if f.geomType() == "SPHERE"]
    assert spheres
    for face in spheres:
        for turned in (face, TopoDS.Face_s(face.Reversed())):
            for x0 in (NEAR, NEAR + np.array([3.0, -2.0, 5.0])):
                ours = volumes._sphere_share(turned, x0)
                theirs = BRepGProp_Vinert(BRepGProp_Face(turned), BRepGProp_Domain(turned), gp_Pnt(*x0.tolist()),
                                          1e-13).Mass()
                assert ours is not None and ours == pytest.approx(theirs, abs=1e-11 * cq.Face(face).Area())


@pytest.mark.parametrize("make, selector", [(lambda: cq.Workplane().box(10, 8, 4), ">Z"),
                                            (lambda: cq.Workplane().polygon(5, 10).extrude(3), "<Z"),
                                            (lambda: cq.Workplane().box(12, 10, 4).faces(">Z").workplane()
                                             .rect(6, 5).cutBlind(-2), ">Z[1]")],
                         ids=["box-top", "pentagon-bottom", "pocket-floor"])
def test_straight_shares_of_mitred_blends_are_occts_rule(make, selector, monkeypatch):
    """A straight blend trimmed by its mitres (not square): its share by Green's theorem
    over its pcurves (``volumes._straight_green``, through ``straight_share``), taken on
    every blend face an insertion integrates, turned either way and about its point,
    against OCCT's adaptive rule at eps 1e-13, to 1e-11 of the share."""
    original, checked = topology._share, []

    def spy(faces, near, points=None, closure=1e-12):
        for face in faces:
            if volumes._our_blend(face) is None or volumes._on_rectangle(face, BRepTools.UVBounds_s(face), 1e-12):
                continue
            for turned in (face, TopoDS.Face_s(face.Reversed())):
                ours = volumes.straight_share(turned, near)
                theirs = BRepGProp_Vinert(BRepGProp_Face(turned), BRepGProp_Domain(turned), gp_Pnt(*near.tolist()),
                                          1e-13).Mass()
                assert ours is not None and ours == pytest.approx(theirs, rel=1e-11, abs=1e-12)
                checked.append(face)
        return original(faces, near, points, closure)

    monkeypatch.setattr(topology, "_share", spy)
    make().faces(selector).edges().vrfillet(laws.chord(1.2))
    assert len(checked) >= 8


def _tapered_rounded_box():
    """A box drafted by 8° with its four slanted side edges rounded: the top loop's arcs
    lie on the rounds' cylinders, whose axes are slanted (not coaxial with the top): fitted."""
    drafted = cq.Workplane().rect(10, 8).extrude(4, taper=8)
    return drafted.edges(cq.selectors.BoxSelector((-6, -5, 0.5), (6, 5, 3.5))).fillet(1.5)


@pytest.mark.parametrize("make, fitted", [
    (lambda: cq.Workplane().box(10, 8, 4).edges("|Z").fillet(1.5), False),
    (lambda: cq.Workplane().box(10, 8, 4).edges("|Z and >X").fillet(1.5), False),
    (_tapered_rounded_box, True)], ids=["closed-loop", "ending-in-mitres", "tapered"])
def test_strips_across_joins_take_their_planar_share_in_closed_form(make, fitted, monkeypatch):
    """A chain across faces (a rounded box's top loop, closed or ending in mitres; a
    drafted one's): its top face's strip is bounded by the blends' linkage pieces, which
    end at the joins within the fit's error of one cross section, about 7e-10 where the
    arcs' blends are fitted (the drafted box's).  The loop is closed across those gaps
    (``volumes._bridges``), so its planar share is closed-form there (not OCCT's rule,
    5 ms), and agrees with OCCT's rule at eps 1e-13 to 1e-9 of it.  Where the arcs are
    partial rings (exact curves, ``RingCurves``) the pieces close to 1e-12."""
    original, gaps = topology._share, []

    def spy(faces, near, points=None, closure=1e-12):
        for face in faces:
            if BRep_Tool.Surface_s(face).__class__.__name__ != "Geom_Plane":
                continue
            ours = volumes._planar_share(face, near, closure)
            theirs = BRepGProp_Vinert(BRepGProp_Face(face), BRepGProp_Domain(face), gp_Pnt(*near.tolist()),
                                      1e-13).Mass()
            assert ours is not None and ours == pytest.approx(theirs, rel=1e-9, abs=1e-10)
            _, ends = volumes._boundary(face)
            gaps.append(max(math.dist(a, b) for a, b in volumes._bridges(ends)))
        return original(faces, near, points, closure)

    monkeypatch.setattr(topology, "_share", spy)
    make().edges(">Z").vrfillet(laws.constant(0.8))
    assert gaps and (max(gaps) > 1e-11) == fitted
