"""Rings between coaxial surfaces of revolution: exact curves instead of a fit.

A cylinder's top ring, a boss's foot on a plate, a cone's rim and a sphere on a
cylinder are invariant under rotation about one axis: their spines are circles and
their blends tori.  ``vr_fillet`` sweeps those blends along the closed-form curves of
:func:`cq_vrfillet.revolved.ring_curves`; the tests check that the result is the one the
general path (march, fit, sweep) gives, that it meets OCCT's constant fillet (an exact
torus), and that pairs which are not coaxial are left to the fit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import cadquery as cq
import cq_vrfillet as vr
from cq_vrfillet import fillet as fillet_module
from cq_vrfillet import laws
from cq_vrfillet.check import blend_faces, continuity, law_residuals
from cq_vrfillet.edges import edge_surfaces
from cq_vrfillet.revolved import RingCurves, common_axis, ring_curves, ring_spine
from cq_vrfillet.topology import volume
from conftest import recording_shares
from test_fillet import ANGLE, GAP, cylinder_on_plate_ring, top_ring


def boss_foot_ring():
    """A cylinder standing on a plate: the concave ring at its foot."""
    part = cq.Workplane().box(20, 20, 4).union(cq.Workplane().workplane(offset=2).circle(3).extrude(6))
    return part.edges(cq.selectors.NearestToPointSelector((3, 0, 2)))


def cone_rim():
    """A cone frustum's top rim: a cone against the plane perpendicular to its axis."""
    return cq.Workplane().add(cq.Solid.makeCone(5, 3, 6)).edges(cq.selectors.NearestToPointSelector((3, 0, 6)))


def sphere_on_cylinder():
    """A ball sunk into a cylinder's top on its axis: the concave sphere-plane ring."""
    part = cq.Workplane().circle(5).extrude(4).union(cq.Workplane().sphere(3).translate((0, 0, 5)))
    ring = [e for e in part.edges("%CIRCLE").vals() if e.IsClosed() and abs(e.radius() - math.sqrt(8.0)) < 1e-6]
    return part.newObject(ring)


RINGS = {"top ring": (top_ring, True), "boss foot": (boss_foot_ring, False), "cone rim": (cone_rim, True),
         "sphere on cylinder": (sphere_on_cylinder, False)}


def _fit_only(monkeypatch):
    """The general path: the spine marched, the curves fitted."""
    monkeypatch.setattr(fillet_module, "ring_curves", lambda *args: None)
    monkeypatch.setattr(fillet_module, "ring_spine", lambda *args, **kwargs: None)


@pytest.mark.parametrize("name", list(RINGS))
@pytest.mark.parametrize("law", [laws.constant(0.8), laws.chord(1.2)], ids=["constant", "chord"])
def test_ring_uses_exact_curves_and_equals_the_fitted_ring(name, law, monkeypatch):
    """The ring's blend is swept along the exact curves (no fit); it is a valid solid whose
    blend meets its faces tangentially with r = law(θ), and its volume equals the general
    path's (march, fit, sweep) to 1e-9 relative."""
    make, convex = RINGS[name]
    selection = make()
    solid = selection.findSolid()
    before = volume(solid.wrapped)
    records = []
    ours = cq.Shape.cast(vr.vr_fillet(solid, selection.vals(), law, records=records))
    assert isinstance(records[0].fit, RingCurves) and records[0].spine.method == "ring"
    assert ours.isValid() and len(blend_faces(ours)) == 1
    assert (volume(ours.wrapped) < before) if convex else (volume(ours.wrapped) > before)
    report = continuity(ours)
    assert report.worst_gap <= GAP and report.worst_angle <= ANGLE
    assert max(r.law for r in law_residuals(ours, law)) <= 1e-9
    _fit_only(monkeypatch)
    fitted_records = []
    fitted = cq.Shape.cast(vr.vr_fillet(solid, selection.vals(), law, records=fitted_records))
    assert not isinstance(fitted_records[0].fit, RingCurves) and fitted_records[0].spine.method == "march"
    assert volume(ours.wrapped) == pytest.approx(volume(fitted.wrapped), rel=1e-9)


def test_rings_march_with_the_ring_turn_and_the_callers_turn_wins():
    """A closed chain between coaxial surfaces marches with RING_TURN and no step cap:
    each sample still on the spine (equal distances r to both faces), fewer samples than
    at MARCH_TURN; a max_turn the caller passes is the one used."""
    selection = top_ring()
    solid = selection.findSolid()
    counts = {}
    for label, options in (("ring", {}), ("caller", {"max_turn": fillet_module.MARCH_TURN})):
        records = []
        vr.vr_fillet(solid, selection.vals(), laws.constant(0.8), records=records, **options)
        spine = records[0].spine
        setup = edge_surfaces(solid.wrapped, selection.val().wrapped)
        for k in range(len(spine)):
            for surface, foot in ((setup.P, spine.foot_p[k]), (setup.Q, spine.foot_q[k])):
                assert abs(np.linalg.norm(spine.points[k] - surface.value(foot)) - spine.radius[k]) < 1e-9
        turns = np.degrees(np.arccos(np.clip(np.sum(spine.tangents[1:] * spine.tangents[:-1], axis=1), -1, 1)))
        counts[label] = (len(spine), float(turns.max()))
    assert counts["ring"][0] < counts["caller"][0]
    assert counts["caller"][1] <= math.degrees(fillet_module.MARCH_TURN) + 1e-9
    assert counts["ring"][1] <= math.degrees(fillet_module.RING_TURN) + 1e-9


@pytest.mark.parametrize("name", ["top ring", "boss foot"])
def test_ring_matches_occt_torus(name):
    """With a constant law the ring is OCCT's torus fillet: volume to 1e-9 relative, also by
    the plain Gauss rule behind CadQuery's ``Volume()``, and the same face count."""
    make, _ = RINGS[name]
    selection = make()
    ours = cq.Shape.cast(vr.vr_fillet(selection.findSolid(), selection.vals(), laws.constant(1.0)))
    theirs = make().fillet(1.0).val()
    assert len(ours.Faces()) == len(theirs.Faces())
    assert volume(ours.wrapped) == pytest.approx(volume(theirs.wrapped), rel=1e-9)
    assert ours.Volume() == pytest.approx(theirs.Volume(), rel=1e-8)


def test_curves_lie_on_their_surfaces_and_circle_the_axis():
    """The exact curves: contact circles on P and Q, centres at distance r from both, all
    on one circle about the common axis."""
    selection = top_ring()
    setup = edge_surfaces(selection.findSolid().wrapped, selection.val().wrapped)
    spine = vr.march_spine(setup.P, setup.Q, laws.arc_length(1.0), selection.val().wrapped)
    curves = ring_curves(setup.P, setup.Q, spine, 1e-9)
    assert curves is not None
    beta = np.linspace(0.0, 1.0, 101)
    centres = curves.centre(beta)
    to_p = centres - setup.P.value(curves.linkage_p(beta))
    to_q = centres - setup.Q.value(curves.linkage_q(beta))
    r = laws.arc_length(1.0)(math.pi / 2.0)
    assert np.abs(np.linalg.norm(to_p, axis=1) - r).max() < 1e-12
    assert np.abs(np.linalg.norm(to_q, axis=1) - r).max() < 1e-12
    assert np.abs(np.hypot(centres[:, 0], centres[:, 1]) - (3.0 - r)).max() < 1e-12
    assert np.ptp(centres[:, 2]) < 1e-12
    # β runs the way the marched spine does
    assert float((curves.centre([0.01])[0] - centres[0]) @ (spine.points[1] - spine.points[0])) > 0.0


@pytest.mark.parametrize("name", list(RINGS))
def test_turned_sections_are_the_sections_from_the_surfaces(name):
    """A ring's cross sections are its first one turned (``RingCurves.sections``); each
    agrees with the section found from the surfaces at that β (feet projected onto P and
    Q, normals, the tangent planes' corner): points to 1e-12 of the part's size, weights
    and normals to 1e-12."""
    from cq_vrfillet.blend import cross_sections
    from cq_vrfillet.revolved import _AtZero

    make, _ = RINGS[name]
    selection = make()
    setup = edge_surfaces(selection.findSolid().wrapped, selection.val().wrapped)
    spine = ring_spine(setup.P, setup.Q, laws.chord(1.2), selection.val().wrapped, 1e-9,
                       max_turn=fillet_module.RING_TURN)
    curves = ring_curves(setup.P, setup.Q, spine, 1e-9)
    beta = np.r_[np.linspace(0.0, 1.0, 37), 0.123456789]
    turned = cross_sections(setup.P, setup.Q, curves, beta)
    found = cross_sections(setup.P, setup.Q, _AtZero(curves), beta)
    for field in ("p0", "p1", "p2", "centre"):
        assert np.abs(getattr(turned, field) - getattr(found, field)).max() < 1e-12 * 10.0
    for field in ("weight", "normal_p", "normal_q"):
        assert np.abs(getattr(turned, field) - getattr(found, field)).max() < 1e-12
    assert np.array_equal(turned.beta, beta)


@pytest.mark.parametrize("name", list(RINGS))
def test_ring_linkage_edges_are_its_contact_circles(name, tmp_path):
    """In the solid, a ring's two linkage edges are its contact circles (``Geom_Circle``,
    the radii of ``RingCurves.contact_arcs``), with exact pcurves on the base faces
    (a circle on a plane, a parallel's line on a surface of revolution): through them
    each base face meets the edge's curve to 1e-12 of the part's size at 64 parameters;
    through its pcurve the blend meets it within the edge's tolerance and 1e-8 (the
    blend's boundary rows interpolate the circles between cross sections).  Through a
    STEP file they stay circles (the same radii), of a valid solid with the same volume
    (1e-9)."""
    from OCP.BRep import BRep_Tool
    from OCP.Geom import Geom_Circle
    from OCP.Geom2d import Geom2d_Circle, Geom2d_Line
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopoDS import TopoDS

    from cq_vrfillet.adjacency import adjacency
    from cq_vrfillet.brep import subshapes

    make, _ = RINGS[name]
    selection = make()
    records = []
    result = vr.vr_fillet(selection.findSolid(), selection.vals(), laws.chord(1.2), records=records)
    radii = sorted(c[3] for c in records[0].fit.contact_arcs(1e-9))
    table = adjacency(result)
    blend = TopoDS.Face_s(table.faces.FindKey(blend_faces(result)[0] + 1))
    circles = []
    for edge in map(TopoDS.Edge_s, subshapes(blend, TopAbs_EDGE)):
        if BRep_Tool.IsClosed_s(edge, blend):
            continue  # the blend's seam
        curve = BRep_Tool.Curve_s(edge, 0.0, 1.0)
        assert isinstance(curve, Geom_Circle)
        circles.append(curve.Radius())
        _meets_its_faces(edge, blend, table)
        for face in table.faces_of_edge(edge):
            if not face.IsSame(blend):
                assert isinstance(BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0), (Geom2d_Circle, Geom2d_Line))
    # each contact circle, whole or in arcs (cut where it crosses a base face's seam)
    assert all(min(abs(r - c) for c in radii) <= 1e-12 * r for r in circles)
    assert all(min(abs(r - c) for r in circles) <= 1e-12 * c for c in radii)
    # a STEP file keeps them circles: read back, a valid solid of the same volume whose
    # circles include the contact circles' radii
    _step_keeps_circles(result, tmp_path / "ring.step")


def _meets_its_faces(edge, blend, table) -> None:
    """Through its pcurves each face meets the edge's curve at 64 parameters: a base face
    to 1e-12 of the part's size, the blend within the edge's tolerance and 1e-8 (its
    boundary rows interpolate the circle between cross sections)."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d, BRepAdaptor_Surface

    adaptor = BRepAdaptor_Curve(edge)
    ts = np.linspace(adaptor.FirstParameter(), adaptor.LastParameter(), 64)
    for face in table.faces_of_edge(edge):
        pcurve = BRepAdaptor_Curve2d(edge, face)
        on = BRepAdaptor_Surface(face, False)
        gap = max(adaptor.Value(float(t)).Distance(on.Value(*pcurve.Value(float(t)).Coord())) for t in ts)
        assert gap <= (min(1e-8, BRep_Tool.Tolerance_s(edge)) if face.IsSame(blend) else 1e-12 * 10.0)


def _step_keeps_circles(result, path) -> None:
    """Written to STEP and read back: a valid solid of the same volume (1e-9), with the
    same circles among its edges (radii to 1e-9)."""
    shape = cq.Shape.cast(result)
    cq.exporters.export(cq.Workplane().add(shape), str(path))
    back = cq.importers.importStep(str(path)).val()
    assert back.isValid() and volume(back.wrapped) == pytest.approx(volume(result), rel=1e-9)
    read = sorted(e.radius() for e in back.Edges() if e.geomType() == "CIRCLE")
    written = sorted(e.radius() for e in shape.Edges() if e.geomType() == "CIRCLE")
    assert len(read) == len(written) and np.allclose(read, written, rtol=1e-9, atol=0.0)


def test_pairs_that_are_not_coaxial_are_fitted():
    """A cylinder on a plate inclined by 30° has no common axis; two crossing cylinders
    neither: both go to the fit."""
    selection = cylinder_on_plate_ring()
    setup = edge_surfaces(selection.findSolid().wrapped, selection.val().wrapped)
    assert common_axis(setup.P, setup.Q, 1e-9) is None
    records = []
    vr.vr_fillet(selection.findSolid(), selection.vals(), laws.constant(1.0), records=records)
    assert not isinstance(records[0].fit, RingCurves)
    cylinders = cq.Workplane().circle(3).extrude(10, both=True).union(
        cq.Workplane("YZ").circle(2).extrude(10, both=True))
    for face_a, face_b in [(cylinders.faces("%CYLINDER").vals()[0], cylinders.faces("%CYLINDER").vals()[-1])]:
        from cq_vrfillet.surfaces import from_face

        assert common_axis(from_face(face_a), from_face(face_b), 1e-9) is None


@pytest.mark.parametrize("name", list(RINGS))
@pytest.mark.parametrize("law", [laws.constant(0.8), laws.chord(1.2)], ids=["constant", "chord"])
def test_ring_spine_is_the_marched_spine(name, law, check_spine):
    """The spine turned about the axis from one refined point: every sample satisfies the
    spine conditions to 1e-9, there are ⌈2π / RING_TURN⌉ of them, and it is the circle the
    march traces (every marched sample on it to 1e-9, the same r and θ, the same way
    round)."""
    make, _ = RINGS[name]
    selection = make()
    solid, edge = selection.findSolid().wrapped, selection.val().wrapped
    setup = edge_surfaces(solid, edge)
    turn = fillet_module.RING_TURN
    spine = ring_spine(setup.P, setup.Q, law, edge, 1e-7, max_turn=turn)
    assert spine is not None and spine.closed and spine.method == "ring"
    assert len(spine) == math.ceil(2.0 * math.pi / turn - 1e-9)
    check_spine(setup.P, setup.Q, law, spine)
    marched = vr.march_spine(setup.P, setup.Q, law, edge, max_turn=turn, max_step=math.inf)
    assert marched.closed
    origin, axis = common_axis(setup.P, setup.Q, 1e-7)

    def height_and_distance(points):
        offset = points - origin
        height = offset @ axis
        return height, np.linalg.norm(offset - height[:, None] * axis, axis=1)

    h_ring, d_ring = height_and_distance(spine.points)
    h_march, d_march = height_and_distance(marched.points)
    assert np.ptp(h_ring) < 1e-12 and np.ptp(d_ring) < 1e-12
    assert np.abs(h_march - h_ring[0]).max() < 1e-9 and np.abs(d_march - d_ring[0]).max() < 1e-9
    assert np.abs(marched.radius - spine.radius[0]).max() < 1e-9
    assert np.abs(marched.theta - spine.theta[0]).max() < 1e-9
    assert float(spine.tangents[0] @ marched.tangents[0]) > 0.99


def test_ring_spine_declines_where_a_foot_falls_into_a_hole():
    """A blind hole in the cylinder's top face where the ball's foot passes: the turned
    feet leave the face, so ring_spine declines, and the march finds the hole's edge
    too (its spine does not close)."""
    part = cq.Workplane().circle(3).extrude(5).faces(">Z").workplane().center(2.0, 0.0).hole(0.4, 1.0)
    edge = part.edges(cq.selectors.NearestToPointSelector((3, 0, 5))).val().wrapped
    solid = part.findSolid().wrapped
    setup = edge_surfaces(solid, edge)
    law = laws.constant(1.0)
    assert common_axis(setup.P, setup.Q, 1e-7) is not None
    assert ring_spine(setup.P, setup.Q, law, edge, 1e-7, max_turn=fillet_module.RING_TURN) is None
    marched = vr.march_spine(setup.P, setup.Q, law, edge, max_turn=fillet_module.RING_TURN, max_step=math.inf)
    assert not marched.closed


def test_ring_spine_declines_a_ball_wider_than_a_convex_rim():
    """A ball of radius 1 on the top rim of a cylinder of radius 0.6: the refined point
    lies across the axis, touching the far wall (the spine equations hold there too).
    ring_spine declines, and vr_fillet refuses the ball that cuts through the post
    (``test_ball_sides.py``) instead of making that blend."""
    selection = cq.Workplane().circle(0.6).extrude(3).edges(">Z")
    solid, edge = selection.findSolid().wrapped, selection.val().wrapped
    setup = edge_surfaces(solid, edge)
    law = laws.constant(1.0)
    assert common_axis(setup.P, setup.Q, 1e-7) is not None
    assert ring_spine(setup.P, setup.Q, law, edge, 1e-7, max_turn=fillet_module.RING_TURN) is None
    with pytest.raises(vr.BallFitError, match="radius of curvature towards the ball is 0.6"):
        vr.vr_fillet(solid, [edge], law)


def test_ring_spine_declines_faces_that_meet_tangentially():
    """Two faces of one cylinder meeting at a circle (a part unioned without cleaning):
    both feet sit on the edge (θ = 0), there is no ring to roll; ring_spine declines."""
    part = (cq.Workplane().circle(3).extrude(5).faces(">Z").workplane()
            .circle(3).extrude(5, combine=True, clean=False))
    ring = [e for e in part.edges("%CIRCLE").vals() if abs(e.Center().z - 5.0) < 1e-9]
    assert ring, "the part keeps the circle between its two cylinder faces"
    solid = part.findSolid().wrapped
    setup = edge_surfaces(solid, ring[0].wrapped)
    assert common_axis(setup.P, setup.Q, 1e-7) is not None
    assert ring_spine(setup.P, setup.Q, laws.constant(0.5), ring[0].wrapped, 1e-7,
                      max_turn=fillet_module.RING_TURN) is None


def test_circle_clear_on_a_plate_with_holes():
    """``FaceTrim.circle_clear`` on the top of a plate with holes of radius 1 at x = 0
    and x = 3, and a hole of radius 0.02 at (0, 1.6): a circle of radius 1.3 about the
    first hole meets no edge; one of radius 1.6 passes through the small hole, between
    144 samples (2.5° apart: 0.07 along the circle, wider than the small hole), and meets
    it; one of radius 2.5 meets the second hole."""
    import cadquery as cq

    from cq_vrfillet.surfaces.occt import from_face

    plate = (cq.Workplane().box(12, 8, 2).faces(">Z").workplane()
             .pushPoints([(0, 0), (3, 0)]).hole(2.0).faces(">Z").workplane().center(0, 1.6).hole(0.04))
    top = from_face(plate.faces(">Z").val())
    centre = tuple(top.project_points(np.array([[0.0, 0.0, 1.0]]), np.zeros((1, 2)))[0])
    trim = top.trim
    assert trim.circle_clear(centre, 1.3, 1e-9) is True
    assert trim.circle_clear(centre, 1.6, 1e-9) is False
    assert trim.circle_clear(centre, 2.5, 1e-9) is False
    angles = np.linspace(0.0, 2.0 * np.pi, 144, endpoint=False) + np.pi / 144  # 1.25° either side of it
    samples = np.c_[centre[0] + 1.6 * np.cos(angles), centre[1] + 1.6 * np.sin(angles)]
    assert all(top.contains(p) for p in samples)  # the samples alone miss the small hole


def test_circle_exit_on_a_plate_with_holes():
    """``FaceTrim.circle_exit`` on the same plate: the circle of radius 2.5 about the first
    hole, from the angle where it points along +x, leaves the face where it enters the
    second hole (radius 1 about (3, 0)): at the angle whose point is 1 from that centre,
    either way round, to 1e-12; the circle of radius 1.3 never leaves (inf); the one of
    radius 1.6 leaves at the small hole (radius 0.02 about a point of it), turning a
    quarter turn towards it less the angle of the hole's rim."""
    from cq_vrfillet.surfaces.occt import from_face

    plate = (cq.Workplane().box(12, 8, 2).faces(">Z").workplane()
             .pushPoints([(0, 0), (3, 0)]).hole(2.0).faces(">Z").workplane().center(0, 1.6).hole(0.04))
    top = from_face(plate.faces(">Z").val())
    centre = top.project_points(np.array([[0.0, 0.0, 1.0]]), np.zeros((1, 2)))[0]
    other = top.project_points(np.array([[3.0, 0.0, 1.0]]), np.zeros((1, 2)))[0]
    small = top.project_points(np.array([[0.0, 1.6, 1.0]]), np.zeros((1, 2)))[0]
    trim = top.trim
    to_other = math.atan2(*(other - centre)[::-1])
    # the second hole's rim seen from the first hole's centre at radius 2.5: cos φ from the triangle
    half = math.acos((2.5 ** 2 + 3.0 ** 2 - 1.0) / (2.0 * 2.5 * 3.0))
    for sense in (1.0, -1.0):
        turned = trim.circle_exit(tuple(centre), 2.5, to_other + math.pi, sense, 1e-9)
        assert turned == pytest.approx(math.pi - half, abs=1e-12)
    assert trim.circle_exit(tuple(centre), 1.3, 0.0, 1.0, 1e-9) == math.inf
    to_small = math.atan2(*(small - centre)[::-1])
    half_small = 2.0 * math.asin(0.02 / (2.0 * 1.6))  # the small hole's rim, its centre on the circle
    turned = trim.circle_exit(tuple(centre), 1.6, to_small - 0.5 * math.pi, 1.0, 1e-9)
    assert turned == pytest.approx(0.5 * math.pi - half_small, abs=1e-12)


def test_period_line_clear_on_a_post_with_a_small_cross_hole():
    """``FaceTrim.period_line_clear`` on the wall of a post of radius 3 and height 6 with
    a cross hole of radius 0.03 at height 4: a parallel at height 2 meets no edge (the
    wall's seam is crossed, not met), and its middle is on the wall; one at height 4
    meets the small hole, which the 72 samples of a ring's feet (0.26 apart round the
    wall) all miss; one at height 7, above the wall, meets nothing and lies off it; a
    parallel of a half-round wall leaves its box (False)."""
    from cq_vrfillet.revolved import _on_face_all_round
    from cq_vrfillet.surfaces.occt import from_face

    post = (cq.Workplane().circle(3).extrude(6)
            .cut(cq.Workplane("YZ").workplane(offset=-5).center(0.0, 4.0).circle(0.03).extrude(10)))
    wall = from_face(post.faces("%CYLINDER").val())
    trim = wall.trim
    assert wall.periods[0] is not None and wall.periods[1] is None  # u round the axis, v along it
    period = wall.periods[0]
    v = {z: float(wall.project_points(np.array([[3.0, 0.0, z]]), np.zeros((1, 2)))[0, 1]) for z in (2.0, 4.0, 7.0)}
    assert trim.period_line_clear(1, v[2.0], period, 1e-9) is True
    assert trim.period_line_clear(1, v[4.0], period, 1e-9) is False
    assert trim.period_line_clear(1, v[7.0], period, 1e-9) is True
    u0, u1, _, _ = trim.box
    angles = u0 + (u1 - u0) * (np.arange(72) + 0.5) / 72  # 5° apart, 2.5° off the hole's ±x
    samples = np.c_[angles, np.full(72, v[4.0])]
    assert all(wall.contains(p) for p in samples)  # the samples alone miss the small hole
    # the ring's check: clear and on the wall at height 2; the small hole at 4; off the wall at 7
    origin, axis = np.zeros(3), np.array([0.0, 0.0, 1.0])
    for z, expected in ((2.0, True), (4.0, False), (7.0, False)):
        uv = np.c_[angles, np.full(72, v[z])]
        assert _on_face_all_round(wall, uv, origin, axis, np.array([3.0, 0.0, z]), 1e-7) is expected
    half = from_face(cq.Workplane().circle(3).extrude(6).cut(cq.Workplane().center(0.0, -5.0).rect(10, 10)
                                                                    .extrude(6)).faces("%CYLINDER").val())
    assert half.trim.period_line_clear(1, v[2.0], period, 1e-9) is False


def test_a_face_of_many_wires_is_classified_by_the_wires_near_the_point():
    """A plate's top with 12 holes, once its boundary is known (after ``circle_clear``):
    ``contains`` classifies by the wires whose boxes hold the point, without building
    the whole face's classifier while at most four sets of wires are asked for, and
    agrees with that classifier at 2000 points across the face and at 48 points on,
    just inside and just outside the edges of three holes; points by a fourth and fifth
    hole go past the four sets, and the whole classifier answers from then on."""
    from cq_vrfillet.surfaces.occt import FaceTrim, from_face

    centres = [(x, y) for x in (-4.5, -1.5, 1.5, 4.5) for y in (-2.0, 0.0, 2.0)]
    plate = cq.Workplane().box(12, 8, 2).faces(">Z").workplane().pushPoints(centres).hole(0.8)
    top = from_face(plate.faces(">Z").val())
    near, whole = top.trim, FaceTrim(top.trim._face)
    centre = tuple(top.project_points(np.array([[-4.5, -2.0, 1.0]]), np.zeros((1, 2)))[0])
    assert near.circle_clear(centre, 0.6, 1e-9) is True  # the boundary is read
    assert len(near._boundary.wires) == 13
    u0, u1, v0, v1 = near.box
    rng = np.random.default_rng(3)
    across = [(u0 + (u1 - u0) * a, v0 + (v1 - v0) * b) for a, b in rng.random((2000, 2))]
    hole_boxes = [top.project_points(np.array([[x, y, 1.0]]), np.zeros((1, 2)))[0] for x, y in centres]
    # away from the holes' boxes: one set of wires, the outer one's
    across = [p for p in across if all(max(abs(p[0] - c[0]), abs(p[1] - c[1])) > 0.41 for c in hole_boxes)]

    def round_hole(k):
        cu, cv = hole_boxes[k]
        return [(cu + f * 0.4 * np.cos(a), cv + f * 0.4 * np.sin(a))
                for a in np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False) for f in (0.999, 1.0, 1.001)]

    points = across + round_hole(0) + round_hole(5) + round_hole(11)
    answers = [near.contains(u, v) for u, v in points]
    assert near._built is None and len(near._near) == 4  # the whole face's classifier never built
    assert answers == [whole.contains(u, v) for u, v in points]
    assert 0 < sum(answers) < len(answers)
    beyond = round_hole(3) + round_hole(7)
    assert [near.contains(u, v) for u, v in beyond] == [whole.contains(u, v) for u, v in beyond]
    assert near._built is not None


def _shares_taken(monkeypatch, make, law):
    """The result, and each blend face whose share went through ``turned_share``
    (:func:`conftest.recording_shares`)."""
    taken = recording_shares(monkeypatch, "turned_share")
    selection = make()
    result = vr.vr_fillet(selection.findSolid().wrapped, [e.wrapped for e in selection.vals()], law)
    return result, taken


@pytest.mark.parametrize("name", list(RINGS))
@pytest.mark.parametrize("law", [laws.constant(0.8), laws.chord(1.2)], ids=["constant", "chord"])
def test_a_ring_blends_share_from_one_span_is_occts(monkeypatch, name, law):
    """A ring's blend is its first span turned m times about the axis, so its volume
    share is m times that span's, moved from the axis to any point by its axial vector
    area (``volumes.turned_share``).  Against OCCT's adaptive rule at eps 1e-13 about the
    insertion's point and two far ones: within 1e-10 of the share (OCCT's own rule at
    the insertion's 1e-8 is off by up to 1e-8 there)."""
    make, _ = RINGS[name]
    _, taken = _shares_taken(monkeypatch, make, law)
    assert taken
    for face, share, occt, ours, _, _ in taken:
        assert share is not None and share == ours[0]
        for reference, value in zip(occt, ours):
            assert value is not None
            assert abs(value - reference) <= 1e-10 * max(1.0, abs(reference)), (name, value, reference)


def test_the_turned_share_declines_what_is_not_a_whole_ring_blend(monkeypatch):
    """Not a ring (the cylinder on the 30° plate: closed, its poles not turned copies),
    not our surface (a copy of a ring's, whose arrays no one keeps), not the whole
    surface (a face on half of a ring's), poles turned but one moved by 1e-9 of the
    part, or weights that change along a row: None, and OCCT's rule takes the share."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace

    from cq_vrfillet import volumes
    from cq_vrfillet.occt_geometry import known_surface_arrays

    _, plate = _shares_taken(monkeypatch, cylinder_on_plate_ring, laws.constant(1.0))
    assert plate and all(share is None for _, share, _, _, _, _ in plate)

    declined = []
    original = volumes.turned_share

    def spy(face, near, *args, **kwargs):
        share = original(face, near, *args, **kwargs)
        surface = BRep_Tool.Surface_s(face)
        arrays = known_surface_arrays(surface) if share is not None else None
        if arrays is not None:
            copy = BRepBuilderAPI_MakeFace(surface.Copy(), 1e-7).Face()
            half = BRepBuilderAPI_MakeFace(surface, 0.0, 1.0, 0.0, 0.5, 1e-7).Face()
            poles, weights = (np.array(a) for a in arrays)
            assert volumes.turned_axis(poles, weights) is not None
            moved = poles.copy()
            moved[1, 7, 0] += 1e-9 * np.ptp(poles.reshape(-1, 3), axis=0).max()
            uneven = weights.copy()
            uneven[1, 3] *= 1.0 + 1e-9
            declined.append((original(copy, near), original(half, near), volumes.turned_axis(moved, weights),
                             volumes.turned_axis(poles, uneven)))
        return share

    monkeypatch.setattr(volumes, "turned_share", spy)
    selection = top_ring()
    vr.vr_fillet(selection.findSolid().wrapped, [e.wrapped for e in selection.vals()], laws.constant(1.0))
    assert declined and all(value is None for row in declined for value in row)


# -- partial rings: an open spine along an arc between coaxial surfaces -------------------------
def d_shaft_arc():
    """A D-shaft's top arc alone (a cylinder of radius 5, 8 high, with a flat at x = 3):
    convex, between the top plane and the cylinder, ending on the flat at both ends."""
    part = cq.Workplane().circle(5).extrude(8).cut(cq.Workplane().center(4, 0).rect(2, 12).extrude(8))
    return part.edges(">Z").edges("%CIRCLE")


def half_boss_foot():
    """A cylinder of radius 3 whose axis lies in a plate's side face x = 10, through the
    plate: its foot on the plate's top is a half circle, concave, ending on the side
    face's two pieces either side of the cylinder (one plane)."""
    part = cq.Workplane().box(20, 20, 4).union(cq.Workplane().center(10, 0).circle(3).extrude(8).translate((0, 0, -2)))
    return part.edges(cq.selectors.NearestToPointSelector((7, 0, 2)))


def _d_arc_removed(r: float) -> float:
    """The volume a fillet of radius r removes from the D-shaft's top arc, in closed form
    up to one quadrature: the cross section's spandrel (ρ from 5 − r to 5) turned through
    the angles where x = ρ cos φ ≤ 3, ∫ h(ρ) ρ (2π − 2 arccos(3/ρ)) dρ, with
    ρ = 5 − r + r sin t, h = r − r cos t."""
    from scipy.integrate import quad

    def integrand(t):
        rho = 5.0 - r + r * math.sin(t)
        return (r - r * math.cos(t)) * rho * (2.0 * math.pi - 2.0 * math.acos(3.0 / rho)) * r * math.cos(t)

    return quad(integrand, 0.0, math.pi / 2.0, epsabs=0.0, epsrel=1e-13, limit=200)[0]


def _half_foot_added(r: float) -> float:
    """The volume a fillet of radius r adds at the half boss's foot, by Pappus: the
    spandrel r²(1 − π/4), whose centroid lies r (10 − 3π)/(12 − 3π) from the corner,
    turned through π about the cylinder's axis (radius 3)."""
    return math.pi * r * r * (1.0 - math.pi / 4.0) * (3.0 + r * (10.0 - 3.0 * math.pi) / (12.0 - 3.0 * math.pi))


PARTIAL = {"D-shaft arc": (d_shaft_arc, lambda r: -_d_arc_removed(r), (0.0, 0.0), 5.0, 8.0, True),
           "half boss foot": (half_boss_foot, _half_foot_added, (10.0, 0.0), 3.0, 2.0, False)}


@pytest.mark.parametrize("name", list(PARTIAL))
@pytest.mark.parametrize("law", [laws.constant(0.8), laws.chord(1.2)], ids=["constant", "chord"])
def test_partial_ring_is_swept_along_its_exact_arc(name, law, monkeypatch):
    """An arc edge between coaxial surfaces: its spine is an arc of the ring's circle, so
    the blend is swept along the exact curves over the angle the spine turns
    (``RingCurves.span``), not fitted.  The blend's points (41 × 401 of its domain) lie
    on the torus r from the spine's circle within 1e-8 (its rows are held to tol / 3 ·
    r = 2.7e-8 at the default tolerance, half of it between sections); the solid is valid, meets its
    faces within the continuity limits, r = law(θ); its volume change misses the closed
    form's by no more than the blend's area times that distance, and the fitted path's
    (march, 7-D fit, sweep) by less than 1e-7 of it."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepTools import BRepTools

    make, exact, (cx, cy), rim, height, convex = PARTIAL[name]
    selection = make()
    solid = selection.findSolid()
    records = []
    ours = cq.Shape.cast(vr.vr_fillet(solid, selection.vals(), law, records=records))
    fit = records[0].fit
    assert isinstance(fit, RingCurves) and not fit.closed and 0.5 * math.pi < fit.span < 2.0 * math.pi
    r = float(records[0].spine.radius[0])
    assert ours.isValid() and len(blend_faces(ours)) == 1
    report = continuity(ours)
    assert report.worst_gap <= GAP and report.worst_angle <= ANGLE
    assert max(res.law for res in law_residuals(ours, law)) <= 1e-9
    # the blend is the torus about the spine's circle (radius rim ∓ r, height ∓ r)
    centre_rho, centre_z = (rim - r, height - r) if convex else (rim + r, height + r)
    face = ours.Faces()[blend_faces(ours)[0]].wrapped
    u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
    surface = BRep_Tool.Surface_s(face)
    points = np.array([surface.Value(float(u), float(v)).Coord()
                       for u in np.linspace(u0, u1, 41) for v in np.linspace(v0, v1, 401)])
    rho = np.hypot(points[:, 0] - cx, points[:, 1] - cy)
    deviation = float(np.abs(np.hypot(rho - centre_rho, points[:, 2] - centre_z) - r).max())
    assert deviation < 1e-8
    # the volume misses the closed form by no more than the blend's area times its
    # largest distance from the torus (half again for the grid's samples)
    change = volume(ours.wrapped, eps=1e-13) - volume(solid.wrapped, eps=1e-13)
    error = abs(change - exact(r))
    assert error <= 1.5 * cq.Face(face).Area() * deviation
    _fit_only(monkeypatch)
    fitted_records = []
    fitted = vr.vr_fillet(solid, selection.vals(), law, records=fitted_records)
    assert not isinstance(fitted_records[0].fit, RingCurves)
    fitted_change = volume(fitted, eps=1e-13) - volume(solid.wrapped, eps=1e-13)
    assert fitted_change == pytest.approx(change, rel=1e-7)


def test_partial_ring_curves_run_from_the_first_sample_to_the_last():
    """The curves of an open spine along an arc: β = 0 and β = 1 are its first and last
    samples (centre and feet to 1e-12), each sample lies on them at the β of its angle,
    the span is the angle between the ends about the axis, and the contact arcs' points
    at t = span · β are the linkages'.  A spine that turns back,
    or one sample of it, has no such curves."""
    from dataclasses import replace

    from cq_vrfillet.revolved import _swept_angle

    selection = d_shaft_arc()
    setup = edge_surfaces(selection.findSolid().wrapped, selection.val().wrapped)
    spine = vr.march_spine(setup.P, setup.Q, laws.constant(0.8), selection.val().wrapped)
    assert not spine.closed
    curves = ring_curves(setup.P, setup.Q, spine, 1e-9)
    assert curves is not None and not curves.closed
    angles = np.unwrap(np.arctan2(spine.points[:, 1], spine.points[:, 0]))
    assert curves.span == pytest.approx(abs(angles[-1] - angles[0]), abs=1e-12)
    beta = np.abs(angles - angles[0]) / curves.span
    assert np.abs(curves.centre(beta) - spine.points).max() < 1e-12 * 10.0
    assert np.abs(setup.P.value(curves.linkage_p(beta)) - setup.P.value(spine.foot_p)).max() < 1e-12 * 10.0
    assert np.abs(setup.Q.value(curves.linkage_q(beta)) - setup.Q.value(spine.foot_q)).max() < 1e-12 * 10.0
    # the contact arcs: the circle's point at t = span · β is the linkage's at β (1e-12)
    from cq_vrfillet.pcurves import circle_curve

    for arc, surface, linkage in zip(curves.contact_arcs(1e-9), (setup.P, setup.Q), (curves.linkage_p, curves.linkage_q)):
        circle = circle_curve(arc)
        on_circle = np.array([circle.Value(float(curves.span * b)).Coord() for b in beta])
        assert np.abs(on_circle - surface.value(linkage(beta))).max() < 1e-12 * 10.0
    order = np.r_[0, 2, 1, np.arange(3, len(spine))]
    turned_back = replace(spine, points=spine.points[order], foot_p=spine.foot_p[order],
                          foot_q=spine.foot_q[order], tangents=spine.tangents[order],
                          radius=spine.radius[order], theta=spine.theta[order])
    assert ring_curves(setup.P, setup.Q, turned_back, 1e-9) is None
    radial = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    assert _swept_angle(radial, np.array([0.0, 0.0, 1.0]), 1.0) == pytest.approx(math.pi, abs=1e-15)
    assert _swept_angle(radial, np.array([0.0, 0.0, 1.0]), -1.0) is None


def test_an_arc_ending_twice_on_one_plane_is_cut_there_directly():
    """The half boss's blend crosses the plate's side plane at both its ends: the direct
    cut finds both crossings (``cuts._plane_cut_edges``), each a curve on the plane and
    on the blend, and each end keeps its own, though the side face is two faces either
    side of the cylinder (``topology._one_surface``).  No edge of the result is wider
    than 2e-7 (GeomInt_IntSS's curves there had 5e-6)."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve

    from cq_vrfillet import cuts
    from cq_vrfillet import topology as T

    selection = half_boss_foot()
    solid = selection.findSolid()
    seen = []
    original = T._cut_edges

    def spy(blend, end_face, shape):
        made = original(blend, end_face, shape)
        plane = BRep_Tool.Surface_s(end_face)
        seen.append((blend, plane, cuts._plane_cut_edges(blend, plane), made))
        return made

    with pytest.MonkeyPatch.context() as patched:
        patched.setattr(T, "_cut_edges", spy)
        ends = []
        original_end = T.open_end
        patched.setattr(T, "open_end", lambda *args, **kwargs: ends.append(original_end(*args, **kwargs)) or ends[-1])
        result = vr.vr_fillet(solid, selection.vals(), laws.constant(0.8))
    assert len(seen) == 2 and len(ends) == 2
    for blend, plane, direct, made in seen:
        assert direct is not None and len(direct) == 2 and len(made) == 2
        for edge in direct:
            curve = BRepAdaptor_Curve(edge)
            pcurve = BRep_Tool.CurveOnSurface_s(edge, blend.surface, cq.occ_impl.shapes.TopLoc_Location(), 0.0, 0.0)
            for t in np.linspace(curve.FirstParameter(), curve.LastParameter(), 51):
                point = curve.Value(float(t))
                assert plane.Pln().Distance(point) < 1e-12 * 10.0
                uv = pcurve.Value(float(t))
                assert point.Distance(blend.surface.Value(uv.X(), uv.Y())) <= BRep_Tool.Tolerance_s(edge)
    assert all(len(end.cut) == 1 for end in ends)
    assert ends[0].cut[0] is not ends[1].cut[0]
    assert max(BRep_Tool.Tolerance_s(e.wrapped) for e in cq.Shape.cast(result).Edges()) <= 2e-7


def slot_arc():
    """A slot's semicircular end at its top: an arc between the top plane and the end's
    half cylinder, the segment of a chain across faces (its feet leave the half cylinder
    where it meets the slot's sides)."""
    part = cq.Workplane().slot2D(10, 4).extrude(3)
    return part.edges(">Z").edges("%CIRCLE")


def rounded_corner_arc():
    """A quarter arc at the top of a rounded rectangle's corner."""
    part = cq.Workplane().rect(10, 6).extrude(3).edges("|Z").fillet(1.0)
    return part.edges(">Z").edges("%CIRCLE")


@pytest.mark.parametrize("make", [slot_arc, rounded_corner_arc, d_shaft_arc, half_boss_foot],
                         ids=["slot", "rounded-corner", "d-shaft", "half-boss"])
@pytest.mark.parametrize("law", [laws.constant(0.5), laws.chord(1.0)], ids=["constant", "chord"])
def test_arc_spine_is_the_marched_spine(make, law, check_spine):
    """A partial ring's open spine turned from one refined point (``arc_spine``): every
    sample satisfies the spine conditions to 1e-9, consecutive samples turn by at most
    max_turn, its ends are the march's (the same faces left, the end points within 1e-8)
    and with a margin it runs that far past each end along the circle; the march's
    samples all lie on its circle (1e-9), with its r and θ.  The ends are where a foot
    leaves its face: along a cylinder's parallel (the slot's, the rounded corner's), or
    along a circle of the top plane where it meets the D-shaft's flat or the plate's
    side (``FaceTrim.circle_exit``), that foot there on the edge's line to 1e-12."""
    from cq_vrfillet.revolved import arc_spine

    selection = make()
    solid, edge = selection.findSolid().wrapped, selection.val().wrapped
    setup = edge_surfaces(solid, edge)
    for margin in (0.0, 0.4):
        spine = arc_spine(setup.P, setup.Q, law, edge, margin=margin)
        assert spine is not None and not spine.closed and spine.method == "ring"
        check_spine(setup.P, setup.Q, law, spine)
        cosines = np.clip(np.sum(spine.tangents[1:] * spine.tangents[:-1], axis=1), -1.0, 1.0)
        assert np.arccos(cosines).max() <= math.radians(4.0) + 1e-12
        marched = vr.march_spine(setup.P, setup.Q, law, edge, margin=margin)
        assert spine.end_reasons == marched.end_reasons
        origin, axis = common_axis(setup.P, setup.Q, 1e-9)
        offset = marched.points - origin
        height = offset @ axis
        distance = np.linalg.norm(offset - height[:, None] * axis, axis=1)
        start = spine.points[0] - origin
        assert np.abs(height - start @ axis).max() < 1e-9
        assert np.abs(distance - np.linalg.norm(start - (start @ axis) * axis)).max() < 1e-9
        assert np.abs(marched.radius - spine.radius[0]).max() < 1e-9
        if margin == 0.0:
            for k in (0, -1):
                assert np.linalg.norm(spine.points[k] - marched.points[k]) < 1e-8
                surface, feet, face = ((setup.P, spine.foot_p, setup.face_p) if spine.end_reasons[k] == "boundary of P"
                                       else (setup.Q, spine.foot_q, setup.face_q))
                foot = cq.Vertex.makeVertex(*surface.value(feet[k]).tolist())
                assert min(foot.distance(e) for e in cq.Face(face).Edges()) < 1e-12 * 10.0
        else:  # a margin along the circle past each end of the spine without one
            bare = arc_spine(setup.P, setup.Q, law, edge)
            rho = float(np.linalg.norm(start - (start @ axis) * axis))
            for k in (0, -1):
                chord = float(np.linalg.norm(spine.points[k] - bare.points[k]))
                assert chord == pytest.approx(2.0 * rho * math.sin(margin / (2.0 * rho)), rel=1e-9)


def test_arc_spine_declines_what_it_cannot_trace():
    """A whole ring (no foot leaves its face) and a pair that is not coaxial (the
    cylinder on the 30° plate): None, and the ring's or the march's path decides."""
    from cq_vrfillet.revolved import arc_spine

    for make in (top_ring, cylinder_on_plate_ring):
        selection = make()
        setup = edge_surfaces(selection.findSolid().wrapped, selection.val().wrapped)
        assert arc_spine(setup.P, setup.Q, laws.constant(0.8), selection.val().wrapped) is None



PARTIAL_LOOPS = {"slot": lambda: cq.Workplane().slot2D(10, 4).extrude(3).edges(">Z"),
                 "rounded rectangle": lambda: cq.Workplane().rect(10, 6).extrude(3).edges("|Z").fillet(1.0).edges(">Z"),
                 "rounded box, mitres": lambda: cq.Workplane().box(10, 8, 4).edges("|Z and >X").fillet(1.5).edges(">Z")}


@pytest.mark.parametrize("name", list(PARTIAL_LOOPS))
@pytest.mark.parametrize("law", [laws.constant(0.5), laws.chord(1.0)], ids=["constant", "chord"])
def test_a_partial_rings_share_from_one_span_is_occts(monkeypatch, name, law):
    """A partial ring's blend in a chain across faces is its whole surface, each of whose
    uniform spans is the one before it turned (``RingCurves.turned_rows``), so its share
    is n times an inner span's, moved by its vector area (``volumes.arc_turned_share``).
    On each arc's blend: about the insertion's point, OCCT's adaptive rule at eps 1e-13
    within 1e-10 of the share; about two far ones, that share moved by the vector area
    the surface's iso-lines bound over its domain (``volumes.vector_area``), within 1e-10.  (OCCT's rule about the far
    points moves by 1e-8 from eps 1e-11 to 1e-13: its vector area is 1e-10 off the
    edges', ours 1e-12.)"""
    from OCP.BRep import BRep_Tool
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
    from OCP.BRepGProp import BRepGProp_Domain, BRepGProp_Face, BRepGProp_Vinert
    from OCP.gp import gp_Pnt

    from cq_vrfillet import volumes

    original = volumes.arc_turned_share
    near, far = np.array([1.0, 2.0, 3.0]), [np.array([40.0, -70.0, 30.0]), np.array([900.0, 300.0, -500.0])]
    checked = []

    def spy(face, point, *args, **kwargs):  # while the surface's arrays are known
        share = original(face, point, *args, **kwargs)
        if share is not None:
            reference = BRepGProp_Vinert(BRepGProp_Face(face), BRepGProp_Domain(face), gp_Pnt(*near.tolist()),
                                         1e-13).Mass()
            at_near = original(face, near)
            assert abs(at_near - reference) <= 1e-10 * max(1.0, abs(reference)), (name, at_near, reference)
            # the vector area its surface bounds over [0, 1] × [0, 1] (its iso-lines: the
            # face's own edges are the contact arcs, within 1e-9 of its rows)
            whole = BRepBuilderAPI_MakeFace(BRep_Tool.Surface_s(face), 1e-7).Face()
            whole.Orientation(face.Orientation())
            area = volumes.vector_area(whole)
            for x in far:
                moved = reference + float((near - x) @ area) / 3.0
                value = original(face, x)
                assert abs(value - moved) <= 1e-10 * max(1.0, abs(moved)), (name, value, moved)
            checked.append(face)
        return share

    monkeypatch.setattr(volumes, "arc_turned_share", spy)
    selection = PARTIAL_LOOPS[name]()
    vr.vr_fillet(selection.findSolid().wrapped, [e.wrapped for e in selection.vals()], law)
    assert len(checked) == len(selection.edges("%CIRCLE").vals())


def test_the_arc_turned_share_declines_what_is_not_a_whole_turned_arc(monkeypatch):
    """A drafted box's arcs (fitted, their spans not turned copies) and a D-shaft arc's
    blend (trimmed at its ends by cuts, not its whole surface): None, OCCT's rule takes
    them.  A partial ring's surface as made gives OCCT's share on a face of the whole
    surface, and None once one pole of an end span (which the check of the inner poles
    does not see) is moved by 1e-9 of the part."""
    from dataclasses import replace

    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
    from OCP.BRepGProp import BRepGProp_Domain, BRepGProp_Face, BRepGProp_Vinert
    from OCP.gp import gp_Pnt

    from cq_vrfillet import volumes
    from cq_vrfillet.occt_geometry import blend_geom_surface
    from test_check_speed import _tapered_rounded_box

    from cq_vrfillet.check import is_blend_face

    original, taken = volumes.arc_turned_share, []
    monkeypatch.setattr(volumes, "arc_turned_share", lambda face, point, *args, **kwargs: taken.append(
        (is_blend_face(face), original(face, point, *args, **kwargs))) or taken[-1][1])
    drafted = _tapered_rounded_box().edges(">Z")
    vr.vr_fillet(drafted.findSolid().wrapped, [e.wrapped for e in drafted.vals()], laws.constant(0.8))
    d_arc = d_shaft_arc()
    vr.vr_fillet(d_arc.findSolid().wrapped, [e.wrapped for e in d_arc.vals()], laws.constant(0.8))
    assert sum(blend for blend, _ in taken) >= 5 and all(share is None for _, share in taken)
    monkeypatch.setattr(volumes, "arc_turned_share", original)

    records = []
    loop = PARTIAL_LOOPS["slot"]()
    vr.vr_fillet(loop.findSolid().wrapped, [e.wrapped for e in loop.vals()], laws.constant(0.5), records=records)
    blend = next(r.blend for r in records if isinstance(r.fit, RingCurves))
    near = np.array([1.0, 2.0, 3.0])
    for moved in (False, True):
        poles = np.array(blend.poles)
        if moved:
            poles[1, 1] += 1e-9 * float(np.ptp(poles.reshape(-1, 3), axis=0).max())
        face = BRepBuilderAPI_MakeFace(blend_geom_surface(replace(blend, poles=poles)), 1e-7).Face()
        share = volumes.arc_turned_share(face, near)
        if moved:
            assert share is None
        else:
            occt = BRepGProp_Vinert(BRepGProp_Face(face), BRepGProp_Domain(face), gp_Pnt(*near.tolist()), 1e-13).Mass()
            assert share is not None and abs(share - occt) <= 1e-10 * max(1.0, abs(occt))


@pytest.mark.parametrize("name, radius", [("rounded rectangle", 0.95), ("rounded box, mitres", 1.1), ("slot", 1.5)])
def test_a_ball_nearly_as_wide_as_the_arcs_joins_in_place(monkeypatch, name, radius):
    """Balls of 0.95 of a rounded rectangle's corner radius, 0.73 of a rounded box's and
    0.75 of a slot's end: the arc's blend is short, and at each join its P linkage's far
    end lies nearly as close to the join's vertex as its near end.  The join's side is
    told by the end sections' planes, in one of which the vertex lies
    (``in_place.plan._end_distances``); before, the linkages' ends were compared and
    the insertion fell back to the General Fuse (the rounded box's chain ending in
    mitres raised a CornerError).  In place, valid, tangent, with OCCT's faces and its
    volume to 1e-8 of the change."""
    from conftest import recorded_returns
    from cq_vrfillet import in_place

    taken = recorded_returns(monkeypatch, in_place, "insert_in_place")
    selection = PARTIAL_LOOPS[name]()
    before = volume(selection.findSolid().wrapped, 1e-13)
    ours = cq.Shape.cast(vr.vr_fillet(selection.findSolid().wrapped, [e.wrapped for e in selection.vals()],
                                      laws.constant(radius)))
    assert taken and all(made is not None for made in taken)
    assert ours.isValid() and continuity(ours).ok
    theirs = selection.fillet(radius).val()
    assert len(ours.Faces()) == len(theirs.Faces())
    change = volume(theirs.wrapped, 1e-13) - before
    assert abs(volume(ours.wrapped, 1e-13) - before - change) <= 1e-8 * abs(change)


@pytest.mark.parametrize("name", ["slot", "rounded rectangle", "D-shaft arc"])
def test_partial_ring_linkage_edges_are_arcs_of_its_contact_circles(name, tmp_path):
    """A partial ring's linkage edges, put in place, are arcs of its contact circles
    (``Geom_Circle``, t = span · β: ``in_place.pieces._cut_open_linkage``), as a whole
    ring's are: through their pcurves the base faces meet them to 1e-12 of the part's
    size at 64 parameters, the blend within the edge's tolerance and 1e-8.  A STEP file
    keeps them circles, of a valid solid with the same volume (1e-9)."""
    from OCP.BRep import BRep_Tool
    from OCP.Geom import Geom_Circle
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopoDS import TopoDS

    from cq_vrfillet.adjacency import adjacency
    from cq_vrfillet.brep import subshapes

    selection = d_shaft_arc() if name == "D-shaft arc" else PARTIAL_LOOPS[name]()
    records = []
    result = vr.vr_fillet(selection.findSolid().wrapped, [e.wrapped for e in selection.vals()], laws.constant(0.5),
                          records=records)
    rings = [(k, r.fit) for k, r in enumerate(records) if isinstance(r.fit, RingCurves)]
    assert rings and all(not fit.closed for _, fit in rings)
    radii = sorted(c[3] for _, fit in rings for c in fit.contact_arcs(1e-9))
    table = adjacency(result)
    arcs = []
    for index in blend_faces(result):
        blend = TopoDS.Face_s(table.faces.FindKey(index + 1))
        for edge in map(TopoDS.Edge_s, subshapes(blend, TopAbs_EDGE)):
            curve = BRep_Tool.Curve_s(edge, 0.0, 1.0)
            if not isinstance(curve, Geom_Circle):
                continue
            arcs.append(curve.Radius())
            _meets_its_faces(edge, blend, table)
    assert len(arcs) == 2 * len(rings)
    assert all(min(abs(r - c) for c in radii) <= 1e-12 * r for r in arcs)
    _step_keeps_circles(result, tmp_path / "partial.step")


def test_a_capped_arc_goes_in_place_and_leaves_no_edge_inside_a_face(monkeypatch):
    """The half boss's foot, capped at both ends on the plate's side plane: the caps'
    sides run up the cylinder from the plate's top to the blend, and get their pcurves
    there (``in_place`` gives them as it gives the linkages theirs).  Before, they had
    none, the rebuilt cylinder's wire could not be walked (BRepCheck_UnorientableShape),
    and the General Fuse took over, leaving the Q linkage's overhang past each cap
    inside the cylinder face (two edges that face alone bounded, which a STEP file
    dropped).  Now in place and valid; every edge bounds two faces (the cylinder's seam
    bounds it alone); the STEP file reads back the same edges, of the same volume."""
    import collections

    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopoDS import TopoDS

    from conftest import recorded_returns
    from cq_vrfillet import in_place
    from cq_vrfillet.adjacency import adjacency
    from cq_vrfillet.brep import subshapes

    taken = recorded_returns(monkeypatch, in_place, "insert_in_place")
    selection = half_boss_foot()
    result = vr.vr_fillet(selection.findSolid().wrapped, [e.wrapped for e in selection.vals()], laws.constant(0.8))
    assert taken and all(made is not None for made in taken)
    assert cq.Shape.cast(result).isValid()
    table = adjacency(result)
    for edge in map(TopoDS.Edge_s, subshapes(result, TopAbs_EDGE)):
        around = table.faces_of_edge(edge)
        assert len(around) == 2 or (len(around) == 1 and BRep_Tool.IsClosed_s(edge, around[0]))
    import tempfile
    from pathlib import Path

    path = Path(tempfile.mkdtemp()) / "boss.step"
    _step_keeps_circles(result, path)
    back = cq.importers.importStep(str(path)).val()
    kinds = collections.Counter(e.geomType() for e in cq.Shape.cast(result).Edges())
    assert collections.Counter(e.geomType() for e in back.Edges()) == kinds
