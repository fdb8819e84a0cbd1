"""The insertion's per-part shortcuts against the OCCT operations they stand in for.

The faces' bounding boxes are kept from one insertion to the next (the untouched faces
come through as themselves): a kept box must be the box OCCT computes afresh, for each
placement of a face, and the faces an insertion reaches must be those every pair of
face and tool piece gives.

A planar face's volume share is computed in closed form (its plane's distance times
its area, the area by Green's theorem over its pcurves) instead of by OCCT's adaptive
rule: on faces with holes, arcs, ellipses and B-spline edges, turned either way, it
must be OCCT's value to 1e-12, and a face whose pcurves do not close must be left to
OCCT's rule.
"""

from __future__ import annotations

import math
from pathlib import Path

import cadquery as cq
import numpy as np
import pytest
from OCP.Bnd import Bnd_Box
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepAdaptor import BRepAdaptor_Curve2d
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
from OCP.BRepGProp import BRepGProp, BRepGProp_Domain, BRepGProp_Face, BRepGProp_Vinert
from OCP.BRepLib import BRepLib
from OCP.GC import GC_MakeCircle
from OCP.GCE2d import GCE2d_MakeSegment
from OCP.Geom import Geom_Plane
from OCP.Geom2d import Geom2d_Circle
from OCP.Geom2dAPI import Geom2dAPI_Interpolate
from OCP.Geom2dConvert import Geom2dConvert
from OCP.GProp import GProp_GProps
from OCP.GeomConvert import GeomConvert
from OCP.TColgp import TColgp_HArray1OfPnt2d
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_WIRE
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS
from OCP.TopLoc import TopLoc_Location
from OCP.gp import gp_Ax1, gp_Ax2, gp_Ax2d, gp_Ax3, gp_Circ2d, gp_Dir, gp_Dir2d, gp_Pnt, gp_Pnt2d, gp_Trsf
from test_fillet import box_edge, cylinder_on_plate_ring, top_ring, two_cylinder_rings

from cq_vrfillet import adjacency, laws, topology, volumes
from cq_vrfillet.fillet import vr_fillet

PART = Path("/work/shared/parts/11752.stp")
NEAR = np.array([1.5, -2.25, 0.75])  # a reference point off every plane below


def fresh_boxes(faces) -> np.ndarray:
    rows = []
    for face in faces:
        box = Bnd_Box()
        BRepBndLib.Add_s(face, box, False)
        rows.append(box.Get())
    return np.array(rows).reshape(-1, 6)


def hole_and_boss():
    """A plate with a hole and a boss: their rims are a convex chain and a concave one,
    which vr_fillet puts in by two insertions, the second into the first's result."""
    plate = cq.Workplane().box(30, 20, 4).faces(">Z").workplane().center(-7, 0).hole(5)
    part = plate.union(cq.Workplane().center(7, 0).circle(3).extrude(6).translate((0, 0, 2)))
    return part.val().wrapped, [e.wrapped for e in part.edges("%CIRCLE").vals() if abs(e.Center().z - 2) < 1e-6]


def two_blocks_with_holes():
    """Two blocks on a base, a hole down through each: the holes' rims are filleted by one
    insertion whose reached faces include the two blocks' coplanar tops, each far from the
    other rim."""
    base = cq.Workplane().box(40, 12, 4)
    part = base.union(cq.Workplane().pushPoints([(-12, 0), (12, 0)]).box(12, 10, 6).translate((0, 0, 5)))
    part = part.faces(">Z").workplane().pushPoints([(-12, 0), (12, 0)]).hole(4)
    return part.val().wrapped, [e.wrapped for e in part.edges("%CIRCLE").vals() if abs(e.Center().z - 8) < 1e-6]


def occt_share(face, near, eps=1e-9) -> float:
    """OCCT's adaptive rule for ∫ (x − x0)·n dA / 3 over one face (what faces_volume used)."""
    return BRepGProp_Vinert(BRepGProp_Face(face), BRepGProp_Domain(face), gp_Pnt(*near.tolist()), eps).Mass()


def surface_area(face, eps=1e-13) -> float:
    """OCCT's adaptive rule for a face's area."""
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(face, props, eps)
    return float(props.Mass())


def planes_of(shape):
    return [f for f in topology.subshapes(shape, TopAbs_FACE) if isinstance(BRep_Tool.Surface_s(f), Geom_Plane)]


def plate_with_holes(curved: bool = True):
    """A 20 × 12 × 3 plate with a round hole of radius 1.5 and a slot 5 × 1.6 (lines and
    half circles) through it and a notch of radius 1.3 centred on its top side (an arc
    whose ends are not at multiples of π/2 from its axis); when ``curved`` also an
    elliptical hole, a tilted elliptical notch and a spline-bounded pocket: planar faces
    with holes bounded by every kind of pcurve the closed form takes."""
    plate = cq.Workplane().rect(20, 12).center(-6, 2).circle(1.5)
    plate = (plate.center(6, 0).ellipse(2.5, 1.2) if curved else plate).extrude(3)
    plate = plate.faces(">Z").workplane().center(5.5, -1).slot2D(5, 1.6, 30).cutThruAll()
    plate = plate.cut(cq.Workplane().center(-4, 6).transformed(rotate=(0, 0, 17)).circle(1.3).extrude(3))
    if curved:
        plate = plate.cut(cq.Workplane().center(10, 3).ellipse(2.0, 1.1, rotation_angle=20).extrude(3))
        spline = cq.Workplane().center(-3, -3.5).spline([(0, 0), (2, 1), (3, -0.5), (1, -1.5)], periodic=True)
        plate = plate.cut(spline.close().extrude(3).translate((0, 0, 1.5)))
    return plate


def seam_crossing_face(rational: bool):
    """A plane face bounded by a chord and an arc of a periodic B-spline pcurve (a circle
    converted, rational; or a periodic cubic through five points) whose range runs across
    the end of the spline's period, from 0.55 to 1.3 periods."""
    plane = Geom_Plane(gp_Ax3(gp_Pnt(3.0, -1.0, 2.0), gp_Dir(0.3, -0.4, 0.866)))
    if rational:
        circle = gp_Circ2d(gp_Ax2d(gp_Pnt2d(1.0, 0.5), gp_Dir2d(0.6, 0.8)), 2.5)
        curve = Geom2dConvert.CurveToBSplineCurve_s(Geom2d_Circle(circle))
    else:
        points = TColgp_HArray1OfPnt2d(1, 5)
        for i, (u, v) in enumerate([(0, 0), (3, 1), (4, 3), (1, 4), (-1, 2)], 1):
            points.SetValue(i, gp_Pnt2d(u, v))
        interpolate = Geom2dAPI_Interpolate(points, True, 1e-9)
        interpolate.Perform()
        curve = interpolate.Curve()
    first, period = curve.FirstParameter(), curve.LastParameter() - curve.FirstParameter()
    a, b = first + 0.55 * period, first + 1.3 * period
    arc = BRepBuilderAPI_MakeEdge(curve, plane, a, b).Edge()
    chord = BRepBuilderAPI_MakeEdge(GCE2d_MakeSegment(curve.Value(b), curve.Value(a)).Value(), plane,
                                    TopExp.LastVertex_s(arc), TopExp.FirstVertex_s(arc)).Edge()
    for edge in (arc, chord):
        BRepLib.BuildCurves3d_s(edge)
    return BRepBuilderAPI_MakeFace(plane, BRepBuilderAPI_MakeWire(arc, chord).Wire(), True).Face()


def rational_disc(left_handed: bool = False):
    """A disc on a plane tilted out of the axes whose one edge is a rational B-spline (a
    circle converted), so the rational rule is used; ``left_handed``: the plane's frame is
    (its Y direction reversed: the parameters' normal is then against the frame's)."""
    axis = gp_Ax2(gp_Pnt(3.0, -1.0, 2.0), gp_Dir(0.3, -0.4, 0.866))
    frame = gp_Ax3(axis)
    if left_handed:
        frame.YReverse()
    circle = GeomConvert.CurveToBSplineCurve_s(GC_MakeCircle(axis, 2.5).Value())
    wire = BRepBuilderAPI_MakeWire(BRepBuilderAPI_MakeEdge(circle).Edge()).Wire()
    return BRepBuilderAPI_MakeFace(Geom_Plane(frame), wire, True).Face()


def _stored_pcurve(edge, face):
    """The pcurve the edge stores for the face's surface (not one OCCT would project on the
    fly for a plane), or None."""
    location = TopLoc_Location()
    surface = BRep_Tool.Surface_s(face, location)
    location = location.Predivided(edge.Location())
    for representation in edge.TShape().Curves():
        if representation.IsCurveOnSurface(surface, location):
            return representation.PCurve()
    return None


def _selected(make):
    wp = make()
    return wp.findSolid().wrapped, [e.wrapped for e in wp.vals()]


@pytest.mark.parametrize("make", [two_blocks_with_holes, hole_and_boss, lambda: _selected(box_edge)],
                         ids=["coplanar tops", "hole and boss", "box edge"])
def test_planar_pcurves_given_where_the_edge_comes(make, monkeypatch):
    """Every linkage edge gets its exact pcurve (the same poles as ``_planar_pcurve``
    gives) on each plane it lies on and whose face's box meets its own; a coplanar face
    whose box lies farther from it than a tenth of its size gets none (the other block's
    top).  The rims' linkages are kept B-splines here (a ring's are its contact circles,
    ``BlendFace.circles``, whose pcurves are made otherwise)."""
    from cq_vrfillet.revolved import RingCurves

    monkeypatch.setattr(RingCurves, "contact_arcs", lambda self, tol: (None, None))
    pairs = {"near": 0, "far": 0}
    original = topology._give_planar_pcurves

    def check(faces, tools):
        original(faces, tools)
        boxes = fresh_boxes(faces)
        for tool in tools:
            edge = TopoDS.Edge_s(tool)
            exact = [topology._planar_pcurve(edge, face, whole=True) for face in faces]
            edge_box = fresh_boxes([edge])
            margin = 0.1 * np.linalg.norm(edge_box[0, 3:] - edge_box[0, :3])
            near = adjacency.boxes_meet(boxes, edge_box)
            not_far = adjacency.boxes_meet(boxes, edge_box + margin * np.array([-1, -1, -1, 1, 1, 1]))
            for face, pcurve, meets, close in zip(faces, exact, near, not_far):
                if pcurve is None:
                    continue
                stored = _stored_pcurve(edge, face)
                given = stored is not None and stored.NbPoles() == pcurve.NbPoles() and all(
                    stored.Pole(i).IsEqual(pcurve.Pole(i), 0.0) for i in range(1, pcurve.NbPoles() + 1))
                if meets:
                    pairs["near"] += 1
                    assert given
                    curve, plane = BRep_Tool.Curve_s(edge, 0.0, 1.0), BRep_Tool.Surface_s(face)
                    for t in np.linspace(curve.FirstParameter(), curve.LastParameter(), 7):
                        uv = stored.Value(float(t))
                        assert plane.Value(uv.X(), uv.Y()).Distance(curve.Value(float(t))) < 1e-9
                elif not close:
                    pairs["far"] += 1
                    assert not given

    monkeypatch.setattr(topology, "_give_planar_pcurves", check)
    solid, edges = make()
    vr_fillet(solid, edges, laws.constant(0.8))
    assert pairs["near"] >= 1
    if make is two_blocks_with_holes:
        assert pairs["far"] == 2  # each rim's linkage on the other block's top


def test_planar_share_is_occts_rule_on_faces_with_holes():
    plate = plate_with_holes().val().wrapped
    faces = planes_of(plate)
    holed = [f for f in faces if len(topology.subshapes(f, TopAbs_WIRE)) > 1]
    assert len(holed) >= 2  # the plate's top and bottom, four holes each
    kinds = set()
    for face in faces + [TopoDS.Face_s(f.Reversed()) for f in faces]:
        share = volumes._planar_share(face, NEAR)
        assert share is not None  # the closed form, not the fallback
        assert share == pytest.approx(occt_share(face, NEAR), rel=1e-12, abs=1e-12)
    for face in holed:
        kinds |= {str(BRepAdaptor_Curve2d(TopoDS.Edge_s(e), face).GetType()).rsplit("_", 1)[-1]
                  for e in topology.subshapes(face, TopAbs_EDGE)}
    assert {"Line", "Circle", "Ellipse", "BSplineCurve"} <= kinds


def test_a_closed_solids_faces_volume_is_its_volume():
    """The planes' shares, each about the one point, and the cylinders' by OCCT's rule add
    up to the plate's volume (OCCT's rule at eps 1e-9 is good to 1e-12 on cylinders, not
    on the elliptical wall or the pocket's B-spline wall, hence the plate without them)."""
    plate = plate_with_holes(curved=False).val().wrapped
    exact = 3.0 * (20.0 * 12.0 - np.pi * 1.5 ** 2 - ((5.0 - 1.6) * 1.6 + np.pi * 0.8 ** 2) - np.pi * 1.3 ** 2 / 2)
    assert topology.faces_volume(topology.subshapes(plate, TopAbs_FACE), NEAR) == pytest.approx(exact, rel=1e-12)


@pytest.mark.parametrize("left_handed", [False, True])
def test_planar_share_of_a_rational_edge(left_handed):
    disc = rational_disc(left_handed)
    assert BRep_Tool.Surface_s(disc).Position().Direct() != left_handed
    for face in (disc, TopoDS.Face_s(disc.Reversed())):
        share = volumes._planar_share(face, NEAR)
        assert share is not None
        assert share == pytest.approx(occt_share(face, NEAR), rel=1e-12)


@pytest.mark.parametrize("rational", [False, True])
def test_planar_share_across_a_periodic_pcurves_seam(rational):
    """OCCT's rule is itself off by 1.4e-12 on the cubic one (Gauss–Legendre of 20 × 12
    nodes on each knot span, with OCCT's own evaluations, agrees with the closed form to
    2e-15), hence 1e-11 here."""
    face = seam_crossing_face(rational)
    arc = TopoDS.Edge_s(topology.subshapes(face, TopAbs_EDGE)[0])
    assert BRep_Tool.CurveOnSurface_s(arc, face, 0.0, 1.0).IsPeriodic()
    for turned in (face, TopoDS.Face_s(face.Reversed())):
        share = volumes._planar_share(turned, NEAR)
        assert share is not None
        assert share == pytest.approx(occt_share(turned, NEAR), rel=1e-11)


@pytest.mark.parametrize("make", [box_edge, top_ring])
def test_planar_shares_of_an_insertion(make, monkeypatch):
    """The planar faces whose shares an insertion takes (the strips it drops: a box's side
    with its linkage curve, a ring's annulus bounded by a periodic B-spline)."""
    seen = []
    original = topology.faces_volume

    def record(faces, near, eps=1e-9, closure=1e-12):
        seen.extend((f, np.asarray(near, dtype=float)) for f in faces)
        return original(faces, near, eps, closure)

    monkeypatch.setattr(topology, "faces_volume", record)
    wp = make()
    vr_fillet(wp.findSolid().wrapped, [e.wrapped for e in wp.vals()], laws.constant(1.0))
    planar = [(f, near) for f, near in seen if isinstance(BRep_Tool.Surface_s(f), Geom_Plane)]
    assert planar
    for face, near in planar:
        far = near + np.array([3.0, -2.0, 5.0])  # off the plane, so the share is not 0
        for x0 in (near, far):
            share = volumes._planar_share(face, x0)
            assert share is not None
            assert share == pytest.approx(occt_share(face, x0), rel=1e-12, abs=1e-13)


def test_planar_share_bridges_fine_gaps_and_leaves_wide_ones_to_occt():
    """11752.stp has planes whose pcurves miss each other at a vertex: by 4.7e-9 and
    5.2e-9 on sixteen copies of two faces (mirrored and turned), by 2.7e-4 to 5e-4 mm on
    four others (edge tolerance 1e-7).  Green's theorem closes the fine gaps with
    segments (``volumes._bridges``; the rest of the loop changes by the order of g²):
    the copies' areas agree with each other to 1e-12 of them, where OCCT's rule splits
    them in two by 1e-9 of them (its result moves with the copy's orientation).  The
    wide gaps fall back to OCCT's rule; every plane without a gap agrees with it to 1e-12."""
    if not PART.exists():
        pytest.skip(f"{PART} not present")
    part = cq.importers.importStep(str(PART)).val().wrapped
    left, bridged = 0, []
    for face in planes_of(part):
        share = volumes._planar_share(face, NEAR)
        reference = occt_share(face, NEAR)
        if share is None:
            left += 1
            assert topology.faces_volume([face], NEAR) == reference
            continue
        _, ends = volumes._boundary(face)
        gap = max(math.dist(a, b) for a, b in volumes._bridges(ends))
        if gap <= 1e-11:
            assert share == pytest.approx(reference, rel=1e-12)
        else:
            assert share == pytest.approx(reference, rel=1e-9)
            bridged.append((abs(volumes._signed_area(face)), surface_area(face)))
    assert 4 <= left <= 10  # the wide gaps only
    assert len(bridged) == 16
    ours, theirs = np.array(bridged).T
    for copies in (ours < ours.mean(), ours > ours.mean()):  # the two faces, 8 copies each
        assert int(copies.sum()) == 8
        assert float(np.ptp(ours[copies])) <= 1e-12 * float(ours[copies].mean())
        assert float(np.ptp(theirs[copies])) > 1e-9 * float(theirs[copies].mean())


def test_shares_of_the_faces_round_a_rounded_posts_foot():
    """The foot of a rounded post on a 30° plate, filleted (a chain across faces): the
    blends' linkage pcurves meet the next edges' within 1e-10 to 5e-9, and each plane's
    and cylinder's share is closed-form across those gaps, within 1e-9 of OCCT's rule
    at eps 1e-13 (which does not close them); and the faces square to y, in mirrored
    pairs, have the same areas to 1e-12 of them (OCCT's rule gives the post's two above
    the plate areas 2.2e-10 of them apart)."""
    from test_cylindrical import rounded_post_on_plate

    selection = rounded_post_on_plate()
    result = vr_fillet(selection.findSolid().wrapped, [e.wrapped for e in selection.vals()], laws.constant(0.6))
    faces = topology.subshapes(result, TopAbs_FACE)
    gaps, sides = [], []
    for face in faces:
        surface = BRep_Tool.Surface_s(face)
        if isinstance(surface, Geom_Plane):
            share = volumes._planar_share(face, NEAR)
        elif surface.__class__.__name__ == "Geom_CylindricalSurface":
            share = volumes._curved_share(face, NEAR, many=0)
        else:
            continue
        assert share is not None
        assert share == pytest.approx(occt_share(face, NEAR, 1e-13), rel=1e-9, abs=1e-10)
        _, ends = volumes._boundary(face)
        gaps.append(max(math.dist(a, b) for a, b in volumes._bridges(ends)))
        if isinstance(surface, Geom_Plane) and abs(abs(surface.Position().Direction().Y()) - 1.0) < 1e-12:
            sides.append(abs(volumes._signed_area(face)))  # the faces square to y, in mirrored pairs
    assert max(gaps) > 1e-9
    sides.sort()  # the plate's two, and the post's below and above it, two each
    assert len(sides) == 6
    for first, second in zip(sides[::2], sides[1::2]):
        assert first == pytest.approx(second, rel=1e-12)


def test_a_trimmed_cylinders_share_is_its_cylinders():
    """A boolean leaves the half boss's round side as a rectangular trim of a cylinder:
    the same parameters, so its share is the cylinder's, closed-form, within 1e-11 of
    OCCT's rule at eps 1e-13 (before, OCCT's rule took it, 7 ms)."""
    from OCP.Geom import Geom_RectangularTrimmedSurface
    from test_cylindrical import half_boss_on_plate

    solid = half_boss_on_plate().findSolid().wrapped
    trimmed = [f for f in topology.subshapes(solid, TopAbs_FACE)
               if isinstance(BRep_Tool.Surface_s(f), Geom_RectangularTrimmedSurface)]
    assert trimmed
    for face in trimmed:
        for turned in (face, TopoDS.Face_s(face.Reversed())):
            share = volumes._curved_share(turned, NEAR, many=0)
            assert share is not None
            assert share == pytest.approx(occt_share(turned, NEAR, 1e-13), rel=1e-11)


def test_kept_face_boxes_are_fresh_ones(monkeypatch):
    """Each insertion's faces: the boxes it uses are OCCT's boxes of them now, and the second
    insertion finds the faces the first left untouched kept (the General Fuse path:
    ``IN_PLACE`` off, as the in-place insertion of these rings takes no boxes)."""
    monkeypatch.setattr(topology, "IN_PLACE", False)
    kept_before = []
    original = topology._reached

    def check(shape, tools, tol):
        faces = topology.subshapes(shape, TopAbs_FACE)
        kept_before.append(sum(hash(f) in adjacency._boxes for f in faces))
        reached = original(shape, tools, tol)
        assert np.array_equal(adjacency.face_boxes(faces), fresh_boxes(faces))
        return reached

    monkeypatch.setattr(topology, "_reached", check)
    solid, rims = hole_and_boss()
    vr_fillet(solid, rims, laws.constant(0.8))
    assert len(kept_before) == 2 and kept_before[0] == 0 and kept_before[1] >= 4
    assert not adjacency._boxes  # let go when the call ends


def test_face_boxes_are_kept_by_placement():
    """A moved copy of a solid has the same TShapes in another location: its faces get
    their own boxes, and each face turned the other way the same box."""
    solid = plate_with_holes(curved=False).val().wrapped
    move = gp_Trsf()
    move.SetRotation(gp_Ax1(gp_Pnt(1, 2, 3), gp_Dir(0.2, 0.9, 0.4)), 0.7)
    moved = solid.Moved(TopLoc_Location(move))
    adjacency.forget()
    try:
        for shape in (solid, moved, solid):
            faces = topology.subshapes(shape, TopAbs_FACE)
            assert np.array_equal(adjacency.face_boxes(faces), fresh_boxes(faces))
            turned = [TopoDS.Face_s(f.Reversed()) for f in faces]
            assert np.array_equal(adjacency.face_boxes(turned), fresh_boxes(faces))
    finally:
        adjacency.forget()


def test_face_boxes_are_trusted_until_forget():
    """The cache trusts a face not to change in place: a tolerance raised in place is seen
    only after :func:`adjacency.forget` (which vr_fillet calls as it starts and ends)."""
    solid = cq.Workplane().box(2, 3, 4).val().wrapped
    face = topology.subshapes(solid, TopAbs_FACE)[0]
    adjacency.forget()
    try:
        before = adjacency.face_boxes([face])
        for edge in topology.subshapes(face, TopAbs_EDGE):
            BRep_Builder().UpdateEdge(TopoDS.Edge_s(edge), 0.25)
        assert np.array_equal(adjacency.face_boxes([face]), before)
        adjacency.forget()
        assert np.array_equal(adjacency.face_boxes([face]), fresh_boxes([face]))
        assert not np.array_equal(fresh_boxes([face]), before)
    finally:
        adjacency.forget()


def _runs_of_pieces(rng, lengths, step=0.5, half=0.3):
    """Pieces in runs as ``_tool_boxes`` lays them (consecutive along a tool), each run
    straight along a random axis; and for each run a small box beside its last piece
    only, past the run's end."""
    pieces, beside = [], []
    for length in lengths:
        axis = np.eye(3)[rng.integers(3)] * rng.choice([-1.0, 1.0])
        centres = rng.uniform(-10, 10, 3) + step * np.arange(length)[:, None] * axis
        pieces += [np.r_[c - half, c + half] for c in centres]
        tip = centres[-1] + 0.25 * axis
        beside.append(np.r_[tip - 0.05, tip + 0.05])
    return np.array(pieces), np.array(beside)


def test_reached_faces_are_those_of_every_pair():
    """``adjacency.boxes_meet`` (each run of a tool's pieces tried first as one box) against the (faces
    × pieces) comparison: on random boxes about runs of pieces (the last run shorter than
    the rest, a box beside each run's last piece alone; few enough boxes to be compared at
    once) and on the real part's faces and rim tools."""
    rng = np.random.default_rng(5)
    pieces, beside = _runs_of_pieces(rng, [24] * 5 + [10])
    low = rng.uniform(-12, 12, (2000, 3))
    boxes = np.r_[np.c_[low, low + rng.uniform(0.05, 1.0, (2000, 3))], beside]
    cases = [(boxes, pieces), (boxes[-60:], pieces)]  # the runs, and every pair at once
    if PART.exists():
        part = cq.importers.importStep(str(PART)).val()
        from test_real_part import _rims

        tools = []
        for rim in _rims(part, 4):
            tools += [rim.wrapped, topology._edge_midpoint(rim.wrapped)]
        cases.append((fresh_boxes(topology.subshapes(part.wrapped, TopAbs_FACE)), topology._tool_boxes(tools, 1e-6)))
    assert adjacency.boxes_meet(beside, pieces).all()
    for faces, tools in cases:
        every_pair = (np.all(faces[:, None, :3] <= tools[None, :, 3:], axis=2)
                      & np.all(tools[None, :, :3] <= faces[:, None, 3:], axis=2)).any(axis=1)
        assert 0 < every_pair.sum() < len(faces)
        assert np.array_equal(adjacency.boxes_meet(faces, tools), every_pair)


@pytest.mark.parametrize("make", ["polynomial", "rational", "clamped_rational"])
def test_few_pole_splines_sweep_as_the_scipy_path_does(make, monkeypatch):
    """A B-spline pcurve of few poles is integrated with OCCT's own evaluations
    (``_few_pole_spans``); the scipy path, forced on the same curve and range, gives the
    same ∫ (p − c) × p' dt: a cubic of 6 poles, a rational quadratic (a converted circle
    arc, not periodic) and a rational cubic with unequal weights, over part of each."""
    from OCP.Geom2d import Geom2d_BSplineCurve, Geom2d_TrimmedCurve
    from OCP.TColgp import TColgp_Array1OfPnt2d
    from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal

    if make == "rational":
        arc = Geom2d_TrimmedCurve(Geom2d_Circle(gp_Circ2d(gp_Ax2d(gp_Pnt2d(1.0, 0.5), gp_Dir2d(0.6, 0.8)), 2.5)),
                                  0.3, 2.9)
        curve = Geom2dConvert.CurveToBSplineCurve_s(arc)
    else:
        points = [(0, 0), (1, 2), (3, 2.5), (4, 0.5), (6, 1), (7, 3)]
        poles = TColgp_Array1OfPnt2d(1, len(points))
        for i, (u, v) in enumerate(points, 1):
            poles.SetValue(i, gp_Pnt2d(u, v))
        knots, mults = TColStd_Array1OfReal(1, 4), TColStd_Array1OfInteger(1, 4)
        for i, (k, m) in enumerate([(0.0, 4), (0.3, 1), (0.7, 1), (1.0, 4)], 1):
            knots.SetValue(i, k)
            mults.SetValue(i, m)
        if make == "polynomial":
            curve = Geom2d_BSplineCurve(poles, knots, mults, 3)
        else:
            weights = TColStd_Array1OfReal(1, len(points))
            for i, w in enumerate([1.0, 0.7, 1.3, 0.9, 1.1, 1.0], 1):
                weights.SetValue(i, w)
            curve = Geom2d_BSplineCurve(poles, weights, knots, mults, 3)
    assert not curve.IsPeriodic() and curve.NbPoles() <= volumes._FEW_POLES
    first, last = curve.FirstParameter(), curve.LastParameter()
    t0, t1 = first + 0.1 * (last - first), first + 0.85 * (last - first)
    centre = np.array([0.4, -0.3])
    few = volumes._bspline_swept(curve, t0, t1, centre)
    monkeypatch.setattr(volumes, "_FEW_POLES", 0)
    many = volumes._bspline_swept(curve, t0, t1, centre)
    assert few is not None and many is not None
    assert few == pytest.approx(many, rel=1e-13)


@pytest.mark.parametrize("reverse", [False, True], ids=["counter-clockwise", "clockwise"])
def test_a_circular_arcs_swept_area_in_closed_form_is_the_gauss_rules(reverse, monkeypatch):
    """A cross section's pcurve on an end plane is one rational quadratic span of a circle:
    volumes._arc_swept's closed form, (o − c) × Δp + R² Δφ, equals _bspline_swept's Gauss
    rule doubled until it settles, to 1e-13, over the whole span and over a part of it,
    either way round; an ellipse's arc and a polynomial span are left to the rule."""
    from OCP.Geom2d import Geom2d_Ellipse, Geom2d_TrimmedCurve
    from OCP.gp import gp_Elips2d

    circle = Geom2d_Circle(gp_Circ2d(gp_Ax2d(gp_Pnt2d(1.0, 0.5), gp_Dir2d(0.6, 0.8)), 2.5))
    if reverse:
        circle.Reverse()
    for start, end in ((0.3, 1.8), (1.0, 3.5)):  # 86° and 143° spans
        curve = Geom2dConvert.CurveToBSplineCurve_s(Geom2d_TrimmedCurve(circle, start, end))
        assert curve.NbPoles() == 3 and curve.Degree() == 2 and curve.IsRational()
        first, last = curve.FirstParameter(), curve.LastParameter()
        centre = np.array([0.4, -0.3])
        for t0, t1 in ((first, last), (first + 0.2 * (last - first), first + 0.7 * (last - first))):
            closed = volumes._arc_swept(curve, t0, t1, centre)
            rule = volumes._bspline_swept(curve, t0, t1, centre)
            assert closed is not None and closed == pytest.approx(rule, rel=1e-13)
    ellipse = Geom2d_Ellipse(gp_Elips2d(gp_Ax2d(gp_Pnt2d(0.0, 0.0), gp_Dir2d(1.0, 0.0)), 3.0, 2.0))
    curve = Geom2dConvert.CurveToBSplineCurve_s(Geom2d_TrimmedCurve(ellipse, 0.2, 1.5))
    assert volumes._arc_swept(curve, curve.FirstParameter(), curve.LastParameter(), np.zeros(2)) is None
    segment = GCE2d_MakeSegment(gp_Pnt2d(0.0, 0.0), gp_Pnt2d(1.0, 2.0)).Value()
    line = Geom2dConvert.CurveToBSplineCurve_s(segment)
    assert volumes._arc_swept(line, line.FirstParameter(), line.LastParameter(), np.zeros(2)) is None


def _filleted(make, law):
    workplane = make()
    return vr_fillet(workplane.findSolid().wrapped, [e.wrapped for e in workplane.vals()], law)


@pytest.mark.parametrize("make", [box_edge, top_ring, cylinder_on_plate_ring, two_cylinder_rings],
                         ids=["box edge", "ring", "30° plate", "two cylinders"])
def test_vector_areas_of_a_closed_solid_sum_to_nothing(make):
    """``volumes.vector_area`` (½ ∮ x × dx along each face's wires: lines, circles and
    B-spline linkages, rows and cut curves) over every face of a filleted solid: a closed
    surface's ∫ n dA vanishes, to 1e-12 of the faces' summed magnitudes; and a plane's is
    its area along its normal (OCCT's adaptive area at eps 1e-12, to 1e-10)."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    solid = _filleted(make, laws.constant(0.5))
    faces = [TopoDS.Face_s(f) for f in topology.subshapes(solid, TopAbs_FACE)]
    areas = [volumes.vector_area(face) for face in faces]
    assert all(a is not None for a in areas)
    assert np.linalg.norm(np.sum(areas, axis=0)) <= 1e-12 * sum(np.linalg.norm(a) for a in areas)
    for face, area in zip(faces, areas):
        surface = BRep_Tool.Surface_s(face)
        if isinstance(surface, Geom_Plane):
            props = GProp_GProps()
            BRepGProp.SurfaceProperties_s(face, props, 1e-12)
            normal = np.array(surface.Position().Direction().Coord())
            if face.Orientation().name == "TopAbs_REVERSED":
                normal = -normal
            assert np.linalg.norm(area - props.Mass() * normal) <= 1e-10 * max(1.0, props.Mass())


@pytest.fixture(scope="module")
def part_11752():
    path = Path("/work/shared/parts/11752.stp")
    if not path.exists():
        pytest.skip(f"{path} not present")
    return cq.importers.importStep(str(path)).val()


def test_a_far_blends_share_moved_by_its_vector_area_is_its_share(part_11752):
    """Ten hole rims of 11752.stp, inserted together, take their shares about the first
    rim's point, up to a metre from the others: each blend far from it (``volumes.FAR``
    times its size) has its share taken about its own point and moved by its vector
    area.  That agrees with OCCT's adaptive rule about the far point (at eps 1e-12, ten
    times as costly there) to 1e-8 of the share, and the two ways agree exactly where a
    blend is near (the same rule)."""
    from test_real_part import _rims

    calls = []
    shares_about = volumes.shares_about

    def recorded(faces, points, near, eps=1e-9):
        calls.append((list(faces), [np.array(p) for p in points], np.array(near)))
        return shares_about(faces, points, near, eps)

    with pytest.MonkeyPatch.context() as patched:
        patched.setattr(topology, "shares_about", recorded)
        vr_fillet(part_11752, _rims(part_11752, 10), laws.constant(0.3))
    assert sum(len(faces) for faces, _, _ in calls) == 10  # in two insertions, each about its first rim
    far = 0
    for face, point, near in ((f, p, x0) for faces, points, x0 in calls for f, p in zip(faces, points)):
        box = adjacency.face_boxes([face])[0]
        moved = shares_about([face], [point], near, topology.SHARE_EPS)
        reference = volumes.faces_volume([face], near, 1e-12)
        if np.linalg.norm(point - near) > volumes.FAR * np.linalg.norm(box[3:] - box[:3]):
            far += 1
            assert abs(moved - reference) <= 1e-8 * abs(reference)
        else:
            assert moved == volumes.faces_volume([face], near, topology.SHARE_EPS)
    assert far >= 5
