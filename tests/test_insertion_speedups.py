"""The B-rep insertion's shortcuts against the general OCCT operations they stand in for.

A blend ending on a plane is cut by a curve computed directly (``_plane_cut_edges``)
instead of by ``GeomInt_IntSS``: it must be the same curve, with the same ends, and
an edge tolerance that bounds its true distance to both surfaces.
"""

from __future__ import annotations

import cadquery as cq
import numpy as np
import pytest
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
from OCP.Geom import Geom_Plane
from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve
from OCP.GeomInt import GeomInt_IntSS
from OCP.TopLoc import TopLoc_Location
from OCP.gp import gp_Ax3, gp_Dir, gp_Pnt, gp_Vec
from test_fillet import (boss_foot_chain, box_edge, cylinder_on_plate_ring, l_block_inner_edge, rib_toe, top_ring,
                         two_cylinder_rings)

from cq_vrfillet import assembly, cuts, laws, topology
from cq_vrfillet.fillet import vr_fillet


@pytest.fixture(autouse=True)
def _general_fuse(monkeypatch):
    """These are the General Fuse path's own shortcuts: the in-place insertion
    (``topology.IN_PLACE``, compared with that path in ``test_in_place.py``) is off."""
    monkeypatch.setattr(topology, "IN_PLACE", False)


def slanted_end_edge():
    """A prism's top edge whose far end face is a plane at 18° to the edge's normal plane:
    the cut curve is not an iso-line of the blend."""
    prism = cq.Workplane("XY").polyline([(0, 0), (10, 0), (8, 6), (0, 6)]).close().extrude(4)
    return prism.edges(cq.selectors.NearestToPointSelector((5, 0, 4)))


def _calls_to(name, make, law):
    """The arguments of every call ``vr_fillet`` makes to ``topology.<name>`` on a part."""
    calls = []
    original = getattr(topology, name)

    def record(*args):
        calls.append(args)
        return original(*args)

    setattr(topology, name, record)
    try:
        wp = make()
        vr_fillet(wp.findSolid().wrapped, [e.wrapped for e in wp.vals()], law)
    finally:
        setattr(topology, name, original)
    return calls


def _plane_ends(make, law):
    """The (blend, end plane) pairs an insertion cuts, recorded during ``vr_fillet``."""
    ends = [(blend, BRep_Tool.Surface_s(end_face)) for blend, end_face, _ in _calls_to("_cut_edges", make, law)]
    return [(blend, plane) for blend, plane in ends if isinstance(plane, Geom_Plane)]


CASES = [(box_edge, laws.constant(1.0)), (l_block_inner_edge, laws.constant(1.0)), (rib_toe, laws.chord(1.5)),
         (boss_foot_chain, laws.constant(1.0)), (slanted_end_edge, laws.constant(1.0)),
         (slanted_end_edge, laws.arc_length(1.0))]


@pytest.mark.parametrize("make, law", CASES, ids=["box", "l-block", "rib-chord", "boss-foot", "slanted",
                                                  "slanted-arc-length"])
def test_plane_cut_is_the_intersection_curve(make, law):
    ends = _plane_ends(make, law)
    assert len(ends) == 2
    for blend, plane in ends:
        edges = cuts._plane_cut_edges(blend, plane)
        assert edges is not None and len(edges) == 1
        edge = edges[0]
        ours = BRepAdaptor_Curve(edge)
        t0, t1 = ours.FirstParameter(), ours.LastParameter()
        intersection = GeomInt_IntSS(blend.surface, plane, 1e-7, True, True, True)
        assert intersection.IsDone() and intersection.NbLines() == 1
        theirs = intersection.Line(1)
        # the same curve: every point of ours lies on OCCT's (which is itself within ~1.3e-7)
        gaps = [GeomAPI_ProjectPointOnCurve(ours.Value(float(t)), theirs).LowerDistance()
                for t in np.linspace(t0, t1, 101)]
        assert max(gaps) < 1e-7
        # the same ends, in either order
        a, b = (np.array(ours.Value(t).Coord()) for t in (t0, t1))
        c, d = (np.array(theirs.Value(t).Coord()) for t in (theirs.FirstParameter(), theirs.LastParameter()))
        assert min(max(np.linalg.norm(a - c), np.linalg.norm(b - d)),
                   max(np.linalg.norm(a - d), np.linalg.norm(b - c))) < 1e-9
        # the pcurve on the blend runs from α = 0 to α = 1 in the edge's parameter
        pcurve = BRep_Tool.CurveOnSurface_s(edge, blend.surface, TopLoc_Location(), 0.0, 0.0)
        assert pcurve is not None
        assert pcurve.Value(t0).X() == pytest.approx(0.0, abs=1e-12)
        assert pcurve.Value(t1).X() == pytest.approx(1.0, abs=1e-12)
        # the tolerance bounds the true deviation, densely sampled (10x the build's checks)
        tolerance = BRep_Tool.Tolerance_s(edge)
        assert tolerance <= 1e-7
        on_blend, on_plane = 0.0, 0.0
        for t in np.linspace(t0, t1, 1001):
            point = ours.Value(float(t))
            uv = pcurve.Value(float(t))
            on_blend = max(on_blend, point.Distance(blend.surface.Value(uv.X(), uv.Y())))
            on_plane = max(on_plane, plane.Pln().Distance(point))
        assert on_blend < tolerance and on_plane < 1e-12


def test_cut_edges_use_the_plane_cut_on_plane_ends():
    """_cut_edges hands back the direct curve for a plane (its pcurve ends at α = 0, 1
    exactly; GeomInt_IntSS's are within its tolerance only)."""
    blend, plane = _plane_ends(box_edge, laws.constant(1.0))[0]
    face = BRepBuilderAPI_MakeFace(plane, -100.0, 100.0, -100.0, 100.0, 1e-7).Face()
    edges = cuts._cut_edges(blend, face, face)
    assert len(edges) == 1
    pcurve = BRep_Tool.CurveOnSurface_s(edges[0], blend.surface, TopLoc_Location(), 0.0, 0.0)
    first, last = BRep_Tool.Range_s(edges[0])
    assert (pcurve.Value(first).X(), pcurve.Value(last).X()) == (0.0, 1.0)


def test_a_plane_that_does_not_cross_the_strip_once_falls_back():
    """A plane along the blend (through its middle, containing the edge's direction) meets
    it along β, not across: not one graph β(α), so the direct cut refuses and GeomInt_IntSS
    answers; a plane beside the blend crosses nothing."""
    blend, _ = _plane_ends(box_edge, laws.constant(1.0))[0]
    surface = blend.surface
    middle, across, along = gp_Pnt(), gp_Vec(), gp_Vec()
    surface.D1(0.5, 0.5, middle, across, along)
    lengthwise = Geom_Plane(gp_Ax3(middle, gp_Dir(across.Crossed(along).Crossed(along))))  # holds n and ∂S/∂β
    assert cuts._plane_crossings(surface, lengthwise) is None
    assert cuts._plane_cut_edges(blend, lengthwise) is None
    face = BRepBuilderAPI_MakeFace(lengthwise, -100.0, 100.0, -100.0, 100.0, 1e-7).Face()
    assert cuts._cut_edges(blend, face, face)  # GeomInt_IntSS's curve along the blend
    beside = Geom_Plane(gp_Ax3(gp_Pnt(0.0, 0.0, 100.0), gp_Dir(0.0, 0.0, 1.0)))
    assert cuts._plane_crossings(surface, beside) is None


def _trimmed_blend_inputs(make, law):
    """The (blend, inside point) pairs an insertion trims when it sews its blends in (not
    bounding them by the split's edges), recorded during ``vr_fillet``."""
    stitched = topology._stitched_solid
    topology._stitched_solid = lambda *args: None
    try:
        calls = _calls_to("_trimmed_blend", make, law)
    finally:
        topology._stitched_solid = stitched
    return [(blend, np.asarray(inside_point, dtype=float)) for blend, _, inside_point in calls]


@pytest.mark.parametrize("make, law", CASES[:5], ids=["box", "l-block", "rib-chord", "boss-foot", "slanted"])
def test_inside_point_parameters_are_the_projection(make, law):
    """The inside point's (α, β) by local Newton steps are GeomAPI_ProjectPointOnSurf's;
    a point off the surface gets None (the caller then projects globally)."""
    from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf

    inputs = _trimmed_blend_inputs(make, law)
    assert inputs
    for blend, inside in inputs:
        ours = topology._blend_parameters(blend.surface, inside)
        projector = GeomAPI_ProjectPointOnSurf(gp_Pnt(*inside.tolist()), blend.surface)
        assert ours is not None and projector.LowerDistance() < 1e-9
        assert np.allclose(ours, projector.LowerDistanceParameters(), rtol=0.0, atol=1e-12)
        point, across, along = gp_Pnt(), gp_Vec(), gp_Vec()
        blend.surface.D1(*ours, point, across, along)
        normal = np.cross(across.Coord(), along.Coord())
        off = inside + 1e-3 * normal / np.linalg.norm(normal)
        assert topology._blend_parameters(blend.surface, off) is None


@pytest.mark.parametrize("make, law", [CASES[0], CASES[2], (cylinder_on_plate_ring, laws.chord(1.5))],
                         ids=["box", "rib-chord", "ring-on-plate"])
def test_blend_boundaries_have_sharp_pcurves_on_the_base_faces(make, law):
    """After sharpen_pcurves (which probes the splitter's pcurves through OCCT's own
    surface evaluation) every boundary edge's pcurve on each base face it bounds runs
    within 1e-9 of the feet of the edge's curve on that face, densely sampled, and the
    curve itself within the blend's tolerance of the face (a boundary row of the blend
    on a curved face is an interpolation that leaves it by up to 2e-9 here, no pcurve
    can mend that).  The sharpening holds its target of 1e-9 at its 65 probes; densely
    sampled a pcurve may miss by a little more between them (1.3e-9 on the ring on the
    plate, a fitted pcurve kept), so the dense limit is 2e-9.  On the ring on the plate
    the splitter's pcurves are 1.3e-8 off, so a probe that missed them would fail this."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve2d, BRepAdaptor_Surface
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

    from cq_vrfillet.adjacency import adjacency
    from cq_vrfillet.check import is_blend_face
    from cq_vrfillet.surfaces.occt import from_face

    wp = make()
    result = vr_fillet(wp.findSolid().wrapped, [e.wrapped for e in wp.vals()], law)
    blends = [f for f in topology.subshapes(result, TopAbs_FACE) if is_blend_face(f)]
    assert blends
    table = adjacency(result)
    worst = off_face = 0.0
    checked = 0
    for blend in blends:
        for edge in topology.subshapes(blend, TopAbs_EDGE):
            for face in table.faces_of_edge(edge):
                if any(face.IsSame(b) for b in blends):
                    continue
                curve, pcurve = BRepAdaptor_Curve(edge), BRepAdaptor_Curve2d(edge, face)
                surface = BRepAdaptor_Surface(face, False)
                ts = np.linspace(curve.FirstParameter(), curve.LastParameter(), 201)
                on_curve = np.array([curve.Value(float(t)).Coord() for t in ts])
                given = np.array([pcurve.Value(float(t)).Coord() for t in ts])
                feet = from_face(face).project_points(on_curve, given, extend=True)
                for uv, foot, point in zip(given, feet, on_curve):
                    at = np.array(surface.Value(*uv).Coord())
                    exact = np.array(surface.Value(*foot).Coord())
                    worst = max(worst, float(np.linalg.norm(at - exact)))
                    off_face = max(off_face, float(np.linalg.norm(point - exact)))
                checked += 1
    assert checked >= 3 and worst < 2e-9
    assert off_face < 1e-7


def test_a_pcurve_that_hits_the_feet_is_kept_though_the_curve_leaves_the_face(monkeypatch):
    """A ring's contact circle on its cylinder, kept the blend's boundary row (the
    circle itself, ``BlendFace.circles``, is turned off here): the row leaves the
    cylinder by a few 1e-9 (an interpolation), and the pcurve the fit gave (8 spans) hits
    the row's feet to 1e-9.  The sharpening keeps it: measured against the row itself it
    would miss by the row's own distance, and be redone with 65 to 513 points in vain."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve2d, BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_SurfaceType
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

    from cq_vrfillet.adjacency import adjacency
    from cq_vrfillet.check import is_blend_face
    from cq_vrfillet.surfaces.occt import from_face

    from cq_vrfillet.revolved import RingCurves

    monkeypatch.setattr(RingCurves, "contact_arcs", lambda self, tol: (None, None))
    wp = top_ring()
    result = vr_fillet(wp.findSolid().wrapped, [e.wrapped for e in wp.vals()], laws.constant(1.0))
    (blend,) = [f for f in topology.subshapes(result, TopAbs_FACE) if is_blend_face(f)]
    table = adjacency(result)
    seen = 0
    for edge in topology.subshapes(blend, TopAbs_EDGE):
        for face in table.faces_of_edge(edge):
            surface = BRepAdaptor_Surface(face, False)
            if face.IsSame(blend) or surface.GetType() != GeomAbs_SurfaceType.GeomAbs_Cylinder:
                continue
            curve, pcurve = BRepAdaptor_Curve(edge), BRepAdaptor_Curve2d(edge, face)
            assert pcurve.NbKnots() <= 9  # the fit's 8 spans, not a re-projection
            ts = np.linspace(curve.FirstParameter(), curve.LastParameter(), 1001)
            on_curve = np.array([curve.Value(float(t)).Coord() for t in ts])
            given = np.array([pcurve.Value(float(t)).Coord() for t in ts])
            base = from_face(face)
            feet = base.value(base.project_points(on_curve, given, extend=True))
            assert np.linalg.norm(base.value(given) - feet, axis=1).max() < 1e-9
            off = np.linalg.norm(on_curve - feet, axis=1).max()
            assert 1e-9 < off < BRep_Tool.Tolerance_s(edge)  # the row leaves the face; the edge covers it
            seen += 1
    assert seen >= 1


def test_tools_on_planes_get_exact_pcurves_before_the_split():
    """The linkage and cut curves of a box edge lie on the four planes they split; each
    gets its pcurve there from its own poles, within 1e-12 of its 3-D curve."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve2d, BRepAdaptor_Surface

    recorded = []
    original = topology._splitter

    def stored_on(edge, face) -> bool:  # BRep_Tool.CurveOnSurface would project onto any plane
        location = TopLoc_Location()
        surface = BRep_Tool.Surface_s(face, location)
        return any(rep.IsCurveOnSurface(surface, location.Predivided(edge.Location()))
                   for rep in edge.TShape().Curves())

    def record(shape, tools, fuzzy):
        faces = topology.subshapes(shape, topology.TopAbs_FACE)
        recorded.extend((tool, face) for tool in tools for face in faces if stored_on(tool, face))
        return original(shape, tools, fuzzy)

    topology._splitter = record
    try:
        wp = box_edge()
        vr_fillet(wp.findSolid().wrapped, [e.wrapped for e in wp.vals()], laws.constant(1.0))
    finally:
        topology._splitter = original
    assert len(recorded) == 4  # two linkage curves and two cut curves, each on its plane
    for edge, face in recorded:
        curve, pcurve = BRepAdaptor_Curve(edge), BRepAdaptor_Curve2d(edge, face)
        surface = BRepAdaptor_Surface(face, False)
        gaps = [curve.Value(float(t)).Distance(surface.Value(pcurve.Value(float(t)).X(), pcurve.Value(float(t)).Y()))
                for t in np.linspace(curve.FirstParameter(), curve.LastParameter(), 101)]
        assert max(gaps) < 1e-12


@pytest.mark.parametrize("radius", [0.5, 0.9, 1.5])
def test_rib_toe_whose_linkage_runs_on_past_the_end_faces(radius, monkeypatch):
    """A concave toe whose end faces stop short: the linkage curve on the plate runs on past
    them and stays in the plate as internal edges touching the cap's side.  With the
    splitter's own projected pcurves the plate's wires were judged intersecting at these
    radii, so the local check failed and ShapeFix had to repair the result (before it
    worked on a copy, the call raised TopologyError); with exact planar pcurves the
    insertion passes its own check, and the volume is the material the blend adds."""
    from OCP.BRepCheck import BRepCheck_Analyzer

    checks = []
    original = topology.valid_where_changed

    def recorded(shape, before, shells_known=False, edges_kept=False, new_faces=None):
        checks.append(original(shape, before, shells_known, edges_kept, new_faces))
        return checks[-1]

    monkeypatch.setattr(topology, "valid_where_changed", recorded)
    monkeypatch.setattr(assembly, "valid_where_changed", recorded)
    before = topology.volume(rib_toe().findSolid().wrapped)
    wp = rib_toe()
    result = vr_fillet(wp.findSolid().wrapped, [e.wrapped for e in wp.vals()], laws.constant(radius))
    assert checks == [True]
    assert BRepCheck_Analyzer(result).IsValid()
    # a concave fillet adds matter: less than the r x r square section along the 3-wide toe
    added = topology.volume(result) - before
    assert 0.0 < added < 3.0 * radius ** 2 * 3.0


def test_conic_points_in_closed_form_equal_occts_points():
    """The sharpening's probes of lines, circles and B-splines of few poles (3-D edges and
    their 2-D pcurves, a ring's result and a box edge's: its cut arcs) in closed form or
    by scipy equal OCCT's point by point to 1e-13 of the part's size."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d
    from OCP.GeomAbs import GeomAbs_CurveType
    from OCP.TopAbs import TopAbs_EDGE

    from cq_vrfillet.adjacency import adjacency
    from cq_vrfillet.pcurves import _conic_points, _each

    kinds = {GeomAbs_CurveType.GeomAbs_Line: 0, GeomAbs_CurveType.GeomAbs_Circle: 0,
             GeomAbs_CurveType.GeomAbs_BSplineCurve: 0}
    for wp, radius in ((top_ring(), 1.0), (box_edge(), 1.0)):
        result = vr_fillet(wp.findSolid().wrapped, [e.wrapped for e in wp.vals()], laws.constant(radius))
        table = adjacency(result)
        for edge in topology.subshapes(result, TopAbs_EDGE):
            adaptors = [BRepAdaptor_Curve(edge)] + [BRepAdaptor_Curve2d(edge, f) for f in table.faces_of_edge(edge)]
            for adaptor in adaptors:
                if adaptor.GetType() not in kinds or (adaptor.GetType() == GeomAbs_CurveType.GeomAbs_BSplineCurve
                                                      and adaptor.NbPoles() > 16):
                    continue
                kinds[adaptor.GetType()] += 1
                ts = np.linspace(adaptor.FirstParameter(), adaptor.LastParameter(), 23)
                assert np.abs(_conic_points(adaptor, ts) - _each(adaptor, ts)).max() <= 1e-13 * 20.0
    assert all(count >= 4 for count in kinds.values())


def _recorded_known_curves(monkeypatch) -> list:
    """(curve, arrays) of every B-spline curve whose arrays ``occt_geometry`` keeps, as
    each is kept."""
    from cq_vrfillet import occt_geometry

    kept = []
    remember = occt_geometry.remember_arrays

    def recorded(curve, *args, **kwargs):
        remember(curve, *args, **kwargs)
        kept.append((curve, occt_geometry.known_arrays(curve)))

    monkeypatch.setattr(occt_geometry, "remember_arrays", recorded)
    return kept


@pytest.mark.parametrize("make", [box_edge, top_ring, cylinder_on_plate_ring, l_block_inner_edge, two_cylinder_rings],
                         ids=["box edge", "ring", "30° plate", "L edge", "two cylinders"])
def test_the_arrays_kept_of_the_curves_made_are_what_occt_holds(make, monkeypatch):
    """The numpy arrays kept for the B-spline curves the package makes (linkages, their
    pcurves on planes and surfaces, cut curves; periodic, rational or not) are the knots,
    poles and weights that reading each curve back from OCCT gives: the same poles and
    weights, the knots within 2 ulp (OCCT extends a periodic curve's knots by its period
    itself).  And ``vr_fillet`` lets go of them when it returns."""
    from cq_vrfillet import occt_geometry

    kept = _recorded_known_curves(monkeypatch)
    workplane = make()
    vr_fillet(workplane.findSolid().wrapped, [e.wrapped for e in workplane.vals()], laws.constant(0.5))
    assert kept, "no curve's arrays were kept"
    assert not occt_geometry._known
    for curve, (knots, poles, weights, degree, periodic) in kept:
        occt = occt_geometry.read_curve_arrays(curve)
        assert (degree, periodic) == occt[3:]
        assert knots.shape == occt[0].shape and np.abs(knots - occt[0]).max() <= 4.5e-16 * max(1.0, np.abs(knots).max())
        assert np.array_equal(poles, occt[1])
        assert (weights is None) == (occt[2] is None)
        assert weights is None or np.array_equal(weights, occt[2])


@pytest.mark.parametrize("make", [box_edge, top_ring, l_block_inner_edge], ids=["box edge", "ring", "L edge"])
def test_the_poles_kept_of_the_blend_surfaces_made_are_what_occt_holds(make, monkeypatch):
    """The poles and weights kept for each blend surface (``occt_geometry.surface_poles``,
    which the plane cut reads) are what reading the surface back from OCCT pole by pole
    gives, exactly; a surface the package did not make (a copy) is read; and
    ``vr_fillet`` lets go of them when it returns."""
    from cq_vrfillet import occt_geometry

    made = []
    original = occt_geometry.blend_geom_surface

    def recorded(blend):
        surface = original(blend)
        made.append((surface, occt_geometry.surface_poles(surface)))
        return surface

    from cq_vrfillet import fillet as fillet_module

    monkeypatch.setattr(occt_geometry, "blend_geom_surface", recorded)
    monkeypatch.setattr(fillet_module, "blend_geom_surface", recorded)
    workplane = make()
    vr_fillet(workplane.findSolid().wrapped, [e.wrapped for e in workplane.vals()], laws.constant(0.5))
    assert made, "no blend surface was made"
    assert not occt_geometry._known_surfaces
    for surface, (poles, weights) in made:
        nu, nv = surface.NbUPoles(), surface.NbVPoles()
        read = np.array([[surface.Pole(i, j).Coord() for j in range(1, nv + 1)] for i in range(1, nu + 1)])
        read_weights = np.array([[surface.Weight(i, j) for j in range(1, nv + 1)] for i in range(1, nu + 1)])
        assert np.array_equal(poles, read) and np.array_equal(weights, read_weights)
        copy_poles, copy_weights = occt_geometry.surface_poles(surface.Copy())
        assert np.array_equal(copy_poles, read) and np.array_equal(copy_weights, read_weights)


def test_a_planar_caps_side_is_the_planes_section(monkeypatch):
    """At the rib's toe the cap's sides run across the plate along the rib's side planes:
    the line where the two planes meet (``topology._planes_side``) gives the same side
    edges as OCCT's section of the two faces, to 1e-12, and the same solid's volume."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve

    made = []
    sides = topology._missing_cap_sides

    def recorded(*args, **kwargs):
        made.append(sides(*args, **kwargs))
        return made[-1]

    monkeypatch.setattr(topology, "_missing_cap_sides", recorded)
    wp = rib_toe()
    fast = vr_fillet(wp.findSolid().wrapped, [e.wrapped for e in wp.vals()], laws.constant(1.0))
    with monkeypatch.context() as patched:
        patched.setattr(topology, "_planes_side", lambda *args: None)
        wp = rib_toe()
        reference = vr_fillet(wp.findSolid().wrapped, [e.wrapped for e in wp.vals()], laws.constant(1.0))
    (ours, theirs) = made[0] + made[1], made[2] + made[3]
    assert len(ours) == len(theirs) == 2

    def ends(edge):
        curve = BRepAdaptor_Curve(edge)
        return sorted([curve.Value(curve.FirstParameter()).Coord(), curve.Value(curve.LastParameter()).Coord()])

    for a, b in zip(ours, theirs):
        assert BRepAdaptor_Curve(a).GetType().name == "GeomAbs_Line"
        assert np.abs(np.array(ends(a)) - np.array(ends(b))).max() < 1e-12
    assert topology.volume(fast) == pytest.approx(topology.volume(reference), rel=1e-12)


def test_segment_clear_on_a_plate_with_a_hole():
    """``FaceTrim.segment_clear`` on the top of a plate with a hole of radius 1 at the
    origin: a segment across the hole meets its circle; one from a corner of the outer
    square straight in meets nothing past its end; one along a side meets that side;
    one continuing a side outward from its corner only touches it there."""
    from cq_vrfillet.surfaces.occt import from_face

    plate = cq.Workplane().box(10, 10, 2).faces(">Z").workplane().hole(2.0)
    top = from_face(plate.faces(">Z").val())
    to_uv = lambda x, y: tuple(top.project_points(np.array([[x, y, 1.0]]), np.zeros((1, 2)))[0])  # noqa: E731
    trim = top.trim
    assert trim.segment_clear(to_uv(-3, 0), to_uv(3, 0), 1e-9) is False  # across the hole
    assert trim.segment_clear(to_uv(-5, -5), to_uv(-3, -3), 1e-9) is True  # in from a corner
    assert trim.segment_clear(to_uv(-5, -5), to_uv(-5, 2), 1e-9) is False  # along a side
    assert trim.segment_clear(to_uv(-5, -5), to_uv(-5, -7), 1e-9) is True  # the side's line, off the face
    assert trim.segment_clear(to_uv(-2, 0.5), to_uv(2, 0.5), 1e-9) is False  # a chord of the hole
