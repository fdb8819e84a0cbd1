"""A ball round a cylinder or a cone: exact curves where the offsets meet, no fit.

Its centre runs where the cylinder of radius R ± r (or the cone moved by r) meets the
other surface moved by r: a plane (an ellipse), another cylinder or a sphere
(:mod:`cq_vrfillet.cylindrical`); against a plane r may follow a law of θ, whose θ is
the angle about the axis's alone.  Closed spines and open arcs are not marched
(:mod:`cq_vrfillet.cylindrical_spines`).
The tests hold the curves to those offsets written from the parts' own dimensions (and
the plates' ellipses to their closed-form semi-axes), the march's samples and ends to
the curves, the feet to the ball's radius and the faces' normals, a law of θ to its
values and to the envelope of the balls, the blend's points to the ball, the result to
the general path (march, fit, sweep), and leave a law of θ against a cylinder or a
sphere to the fit; and a chain whose radius rate jumps at a join is refused.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import cadquery as cq
import cq_vrfillet as vr
from cq_vrfillet import fillet as fillet_module
from cq_vrfillet import laws
from cq_vrfillet.check import blend_faces, continuity, law_residuals
from cq_vrfillet.cylindrical import CylinderCurves, cylinder_curves
from cq_vrfillet.cylindrical_spines import cylinder_arc_spine
from cq_vrfillet.edges import edge_point_and_tangent, edge_surfaces
from cq_vrfillet.march import march_spine
from cq_vrfillet.topology import volume
from test_fillet import ANGLE, GAP, cylinder_on_plate_ring, two_cylinder_rings


def _plate(tilt: float):
    return cq.Workplane().box(40, 40, 4).translate((0, 0, -2)).rotate((0, 0, 0), (0, 1, 0), tilt)


def hole_through_plate():
    """A hole of radius 2.5 drilled upright through a plate sloping at 40°: its top rim
    (convex) is an ellipse."""
    part = _plate(40.0).cut(cq.Workplane().circle(2.5).extrude(40).translate((0, 0, -20)))
    top = max(part.edges("%ELLIPSE").vals(), key=lambda e: e.Center().z)
    return part.newObject([top])


def half_boss_on_plate():
    """Half a cylinder (radius 3, its flat side through the axis) standing on a plate
    sloping at 30°: the elliptic arc at its foot is an open chain, its ends on the flat."""
    half = cq.Workplane().circle(3).extrude(20).translate((0, 0, -10)).intersect(
        cq.Workplane().box(10, 10, 40).translate((5, 0, 0)))
    part = _plate(30.0).union(half)
    arcs = [e for e in part.edges("%ELLIPSE").vals() if abs(e.Center().z) < 3.0 and e.Center().x > 0.0]
    return part.newObject(arcs)


def one_cylinder_ring():
    """Two cylinders, R3 about z and R2 about x, fused: one of the two loops where they meet."""
    loops = two_cylinder_rings()
    return loops.newObject([max(loops.vals(), key=lambda e: e.Center().x)])


def ball_on_post():
    """A sphere of radius 4 about (1, 0, 0) fused to a post of radius 2 about z: the
    upper loop where they meet, z = √(11 + 2x) on the post."""
    part = cq.Workplane().circle(2).extrude(20).translate((0, 0, -10)).union(
        cq.Workplane().sphere(4).translate((1, 0, 0)))
    loops = [e for e in part.edges().vals() if e.IsClosed() and 2.0 < e.Center().z < 5.0]
    assert len(loops) == 1
    return part.newObject(loops)


def cone_on_plate():
    """A cone frustum (radius 4 at z = −10, 2 at z = 10) standing through a plate
    sloping at 30°: the concave loop at its foot."""
    part = _plate(30.0).union(cq.Workplane().add(cq.Solid.makeCone(4, 2, 20, pnt=cq.Vector(0, 0, -10))))
    loops = [e for e in part.edges().vals() if e.IsClosed() and abs(e.Center().z) < 3.0 and e.geomType() != "CIRCLE"]
    assert len(loops) == 1
    return part.newObject(loops)


def half_cone_on_plate():
    """Half the cone frustum of :func:`cone_on_plate` (its flat side through the axis)
    standing on the plate sloping at 30°: the conic arc at its foot is an open chain."""
    half = cq.Workplane().add(cq.Solid.makeCone(4, 2, 20, pnt=cq.Vector(0, 0, -10))).intersect(
        cq.Workplane().box(10, 10, 40).translate((5, 0, 0)))
    part = _plate(30.0).union(half)
    arcs = [e for e in part.edges().vals() if abs(e.Center().z) < 3.0 and e.Center().x > 0.5
            and e.geomType() != "LINE"]
    assert len(arcs) == 1
    return part.newObject(arcs)


def _cone_offset(r_point: float, slope: float):
    """The cone ρ = r_point − slope · z about z: a point's distance from its generator line."""
    def miss(x, r):
        rho = np.hypot(x[:, 0], x[:, 1])
        return np.abs(rho + slope * x[:, 2] - r_point) / math.hypot(1.0, slope) - r
    return miss


def _plane_offset(tilt: float):
    """The plate's top face through the origin, normal (sin tilt, 0, cos tilt)."""
    normal = np.array([math.sin(math.radians(tilt)), 0.0, math.cos(math.radians(tilt))])
    return lambda x, r: np.abs(x @ normal) - r


def _axis_offset(origin, axis, radius: float):
    origin, axis = np.asarray(origin, dtype=float), np.asarray(axis, dtype=float)

    def miss(x, r):
        d = x - origin
        return np.linalg.norm(d - np.outer(d @ axis, axis), axis=1) - (radius + r)
    return miss


def _sphere_offset(centre, radius: float):
    return lambda x, r: np.linalg.norm(x - np.asarray(centre, dtype=float), axis=1) - (radius + r)


Z_AXIS = _axis_offset((0, 0, 0), (0, 0, 1), 3.0)
#: name: (selection, convex, ball radius, closed, the offsets the centre lies on (each
#: x, r -> its miss), a plate's tilt and its cylinder's radius (the ellipse) or None)
PARTS = {
    "boss on a 30° plate": (cylinder_on_plate_ring, False, 1.0, True, (_plane_offset(30.0), Z_AXIS), (30.0, 3.0)),
    "hole through a 40° plate": (hole_through_plate, True, 0.6, True,
                                 (_plane_offset(40.0), _axis_offset((0, 0, 0), (0, 0, 1), 2.5)), (40.0, 2.5)),
    "half boss on a 30° plate": (half_boss_on_plate, False, 0.8, False, (_plane_offset(30.0), Z_AXIS), (30.0, 3.0)),
    "two cylinders R3 ∪ R2": (one_cylinder_ring, False, 0.5, True,
                              (Z_AXIS, _axis_offset((0, 0, 0), (1, 0, 0), 2.0)), None),
    "ball on a post": (ball_on_post, False, 0.7, True,
                       (_axis_offset((0, 0, 0), (0, 0, 1), 2.0), _sphere_offset((1, 0, 0), 4.0)), None),
    "cone on a 30° plate": (cone_on_plate, False, 0.8, True, (_plane_offset(30.0), _cone_offset(3.0, 0.1)), None),
    "half cone on a 30° plate": (half_cone_on_plate, False, 0.8, False,
                                 (_plane_offset(30.0), _cone_offset(3.0, 0.1)), None),
}


def _filleted(name: str, law, **kwargs):
    make, convex, *_ = PARTS[name]
    selection = make()
    records = []
    result = cq.Shape.cast(vr.vr_fillet(selection.findSolid(), selection.vals(), law, records=records, **kwargs))
    return selection, result, records


def _fit_only(monkeypatch):
    """The general path: the spine marched, the curves fitted."""
    monkeypatch.setattr(fillet_module, "cylinder_curves", lambda *args: None)
    monkeypatch.setattr(fillet_module, "cylinder_spine", lambda *args, **kwargs: None)
    monkeypatch.setattr(fillet_module, "cylinder_arc_spine", lambda *args, **kwargs: None)


def _curve_parameters(curves: CylinderCurves, points: np.ndarray) -> np.ndarray:
    """β of points of the curve, from their angle about the cylinder's axis (within
    [0, 1) round a closed curve; an arc's points past its ends outside [0, 1])."""
    frame = curves.surface_around.frame
    local = points - frame.origin
    turned = curves.turn * (np.arctan2(local @ frame.y_dir, local @ frame.x_dir) - curves.start)
    turned = np.mod(turned + math.pi, 2.0 * math.pi) - math.pi
    if curves.closed:
        turned = np.mod(turned, 2.0 * math.pi)
    return turned / curves.span


def _touching(pairs, centres, radii):
    """Assert that each (surface, feet) pair's points lie ``radii`` from ``centres``
    within 1e-11, along the surface's normal within 1e-9 rad; the unit vectors from the
    feet to the centres, one array a pair."""
    directions = []
    for surface, uv in pairs:
        to_centre = centres - surface.value(uv)
        reach = np.linalg.norm(to_centre, axis=1)
        assert float(np.abs(reach - radii).max()) <= 1e-11
        sines = np.linalg.norm(np.cross(to_centre / reach[:, None], surface.normal(uv)), axis=1)
        assert float(sines.max()) <= 1e-9
        directions.append(to_centre / reach[:, None])
    return directions


@pytest.mark.parametrize("name", list(PARTS))
def test_the_curves_are_where_the_offsets_meet(name):
    """At 400 points the centre lies on both offsets (within 1e-11), a plate's on the
    ellipse of semi-axes R + r and (R + r) / cos(tilt); a closed spine is the curve's (no
    march), and each sample of the march, run on its own, is the curves' centre at its
    own angle within 1e-9; the ball touches both faces at its feet (|S − foot| = r
    within 1e-11, S − foot along the face's normal within 1e-9 rad), and its foot's
    angle on the cylinder is linear in β."""
    _, convex, r, closed, offsets, plate = PARTS[name]
    selection, result, records = _filleted(name, laws.constant(r))
    (record,) = records
    curves = record.fit
    assert isinstance(curves, CylinderCurves) and curves.closed == closed
    assert record.spine.method == "cylinder"  # a closed one's or an arc's: not marched
    beta = np.linspace(0.0, 1.0, 400, endpoint=not closed)
    centres = curves.centre(beta)
    for miss in offsets:
        assert float(np.abs(miss(centres, r)).max()) <= 1e-11
    if plate is not None:  # the ellipse about the axis's crossing of the centres' plane
        tilt, R = plate
        normal = np.array([math.sin(math.radians(tilt)), 0.0, math.cos(math.radians(tilt))])
        middle = (centres[0] @ normal) / normal[2] * np.array([0.0, 0.0, 1.0])
        minor = np.cross([0.0, 0.0, 1.0], normal)
        minor /= np.linalg.norm(minor)
        major = np.cross(minor, normal)
        b = R + r  # the ball at a boss's foot lies outside the cylinder, at a hole's rim in the material
        a = b / math.cos(math.radians(tilt))
        local = centres - middle
        assert curves.b == pytest.approx(b, abs=1e-9)
        assert float(np.abs((local @ major / a) ** 2 + (local @ minor / b) ** 2 - 1.0).max()) <= 1e-11
    setup = edge_surfaces(selection.findSolid().wrapped, selection.vals()[0].wrapped)
    marched = march_spine(setup.P, setup.Q, laws.constant(r), selection.vals()[0].wrapped,
                          max_turn=fillet_module.MARCH_TURN, margin=r)
    at = _curve_parameters(curves, marched.points)
    inside = (at >= 0.0) & (at <= 1.0)  # an arc's march runs on past its ends by the margin
    assert int(inside.sum()) >= 10
    assert float(np.linalg.norm(curves.centre(at[inside]) - marched.points[inside], axis=1).max()) <= 1e-9
    _touching(((curves.P, curves.linkage_p(beta)), (curves.Q, curves.linkage_q(beta))), centres, r)
    angles = (curves.linkage_p(beta) if curves.on_p else curves.linkage_q(beta))[:, 0]
    assert float(np.ptp(np.diff(angles))) <= 1e-12


def test_the_two_cylinders_curve_goes_round_the_thinner_one():
    """Two cylinders whose axes cross at right angles: the curve is parametrised by the
    angle about the thinner one (x² + y² = 3.5², y² + z² = 2.5², x = √(3.5² − 2.5² sin² t)),
    and the closed form's points at the curves' angles are the curves' centres to 1e-11."""
    _, result, records = _filleted("two cylinders R3 ∪ R2", laws.constant(0.5))
    curves = records[0].fit
    assert abs(float(curves.surface_around.frame.z_dir @ np.array([1.0, 0.0, 0.0]))) == pytest.approx(1.0)
    beta = np.linspace(0.0, 1.0, 300, endpoint=False)
    centres = curves.centre(beta)
    frame = curves.surface_around.frame
    local = centres - frame.origin
    t = np.arctan2(local @ frame.y_dir, local @ frame.x_dir)
    sideways = np.array([frame.x_dir, frame.y_dir]).T @ np.array([np.cos(t), np.sin(t)])  # (3, n)
    across = 2.5 * sideways.T
    along = np.sign(centres[:, 0:1]) * np.sqrt(3.5 ** 2 - across[:, 1:2] ** 2) * np.array([[1.0, 0.0, 0.0]])
    assert float(np.linalg.norm(across + along - centres, axis=1).max()) <= 1e-11


@pytest.mark.parametrize("name", list(PARTS))
def test_the_blend_is_the_rolling_ball_and_equals_the_fitted_one(name, monkeypatch):
    """The result is valid, one blend face, moves the volume the right way, meets its
    faces within the continuity limits and keeps the law to 1e-8; every point of the
    blend on a 9 × 801 grid lies r from the ball's centre at its β within the tolerance
    (1e-7); and the general path's result (march, fit, sweep) has the same volume within
    the blend's area times twice the tolerance (each surface within it of the true one)."""
    _, convex, r, *_ = PARTS[name]
    law = laws.constant(r)
    selection, ours, records = _filleted(name, law)
    solid = selection.findSolid()
    (record,) = records
    assert isinstance(record.fit, CylinderCurves)
    before = volume(solid.wrapped)
    assert ours.isValid() and len(blend_faces(ours)) == 1
    assert (volume(ours.wrapped) < before) if convex else (volume(ours.wrapped) > before)
    report = continuity(ours)
    assert report.edges and report.worst_gap <= GAP and report.worst_angle <= ANGLE
    assert max(res.law for res in law_residuals(ours, law)) <= 1e-8  # measured 2e-10 to 3.3e-9
    beta = np.linspace(0.0, 1.0, 801)
    points = record.blend.evaluate(np.linspace(0.0, 1.0, 9), beta)
    miss = np.abs(np.linalg.norm(points - record.fit.centre(beta)[None], axis=2) - r)
    assert float(miss.max()) <= 1e-7
    _fit_only(monkeypatch)
    fitted_records = []
    fitted = cq.Shape.cast(vr.vr_fillet(solid, selection.vals(), law, records=fitted_records))
    assert not isinstance(fitted_records[0].fit, CylinderCurves) and fitted_records[0].spine.method == "march"
    area = sum(ours.Faces()[i].Area() for i in blend_faces(ours))
    assert abs(volume(ours.wrapped) - volume(fitted.wrapped)) <= area * 2e-7


def _arc_edges():
    """(name, part, edge, radius) of arcs round a cylinder or a cone against a plane: the
    half boss's and the half cone's feet, and two of the rounded post's corners on the
    30° plate."""
    half, cone = half_boss_on_plate(), half_cone_on_plate()
    post = rounded_post_on_plate()
    solid = post.findSolid().wrapped
    arcs = [e for e in post.vals() if e.geomType() != "LINE"][:2]
    return [("half boss", half.findSolid().wrapped, half.vals()[0].wrapped, 0.8),
            ("half cone", cone.findSolid().wrapped, cone.vals()[0].wrapped, 0.8)] + \
        [(f"rounded post corner {k}", solid, e.wrapped, 0.6) for k, e in enumerate(arcs)]


@pytest.mark.parametrize("law_name", ["constant", "chord"])
def test_an_arc_round_a_cylinder_is_not_marched(law_name):
    """An open arc's spine is the curve through the refined start, between where a foot
    leaves its face (``cylindrical_spines.cylinder_arc_spine``): every sample satisfies the spine's
    equations (|S − foot| = r within 1e-11, S − foot along the normals within 1e-9 rad,
    r = law(θ) to 1e-12), the samples turn at most the march's 10° about the axis, the
    feet stay on their faces between the ends and leave them past each, where the
    march, run on its own, finds its ends within 1e-9, and the spine runs on past each
    end by the margin (the centre's arc length; the samples' chords, of up to 10°, fall
    short of it by at most 1.3e-3 of it)."""
    for name, solid, edge, r in _arc_edges():
        law = laws.constant(r) if law_name == "constant" else laws.chord(1.0)
        setup = edge_surfaces(solid, edge)
        ours = cylinder_arc_spine(setup.P, setup.Q, law, edge, max_turn=fillet_module.MARCH_TURN, margin=r)
        assert ours is not None and ours.method == "cylinder" and not ours.closed, name
        _touching(((setup.P, ours.foot_p), (setup.Q, ours.foot_q)), ours.points, ours.radius)
        assert float(np.abs(law(ours.theta) - ours.radius).max()) <= 1e-12, name
        around = setup.P if isinstance(setup.P, (vr.surfaces.Cylinder, vr.surfaces.Cone)) else setup.Q
        local = ours.points - around.frame.origin
        angles = np.unwrap(np.arctan2(local @ around.frame.y_dir, local @ around.frame.x_dir))
        assert float(np.abs(np.diff(angles)).max()) <= fillet_module.MARCH_TURN * (1.0 + 1e-9), name
        marched = march_spine(setup.P, setup.Q, law, edge, max_turn=fillet_module.MARCH_TURN, margin=r)
        for spine in (ours, marched):
            on = np.array([setup.P.contains(p) and setup.Q.contains(q) for p, q in zip(spine.foot_p, spine.foot_q)])
            first, last = int(np.argmax(on)), len(on) - 1 - int(np.argmax(on[::-1]))
            assert on[first:last + 1].all() and 0 < first and last < len(on) - 1, name
            if spine is ours:
                ends = ours.points[[first, last]]
                steps = np.linalg.norm(np.diff(ours.points, axis=0), axis=1)
                for beyond in (steps[:first].sum(), steps[last:].sum()):  # chords of up to 10°: short by ≤ 1.3e-3
                    assert beyond == pytest.approx(r, rel=3e-3) and beyond <= r, name
            else:
                assert float(np.linalg.norm(spine.points[[first, last]] - ends, axis=1).max()) <= 1e-9, name


#: the parts whose other surface is a plane: θ round the cylinder or cone is the angle's alone
AGAINST_A_PLANE = ["boss on a 30° plate", "hole through a 40° plate", "half boss on a 30° plate",
                   "cone on a 30° plate", "half cone on a 30° plate"]


def _theta_law_case(name: str, law, kind: str = "spherical"):
    """The part filleted with a law of θ and kind, its record, and the curves' samples:
    β at 801 points, the ball's centres and radii, the feet on P and Q."""
    selection, result, records = _filleted(name, law, kind=kind)
    (record,) = records
    curves = record.fit
    assert isinstance(curves, CylinderCurves) and curves.law is law
    beta = np.linspace(0.0, 1.0, 801)
    return selection, result, record, beta, curves.ball_centre(beta), curves.radius(beta)


@pytest.mark.parametrize("name", AGAINST_A_PLANE)
def test_a_law_of_theta_against_a_plane_has_exact_curves(name):
    """Against a plane, the angle θ between the directions from the feet to the centre is
    the angle between the plane's normal and the cylinder's (or cone's) at the same angle
    about the axis, so a chord law's radius r(t) = law(θ(t)) is known at each angle and
    the curves are exact as for one radius.  At 801 points the centre lies on the plane
    and on the cylinder or cone, each moved by r (within 1e-11), r changes (by more than
    0.3), |S − foot| = r within 1e-11, S − foot is along each face's normal within 1e-9
    rad, and r = law(θ) with θ the angle between those two vectors, to 1e-12; a closed
    spine is the curves' (no march), and each sample of the march, run on its own, lies
    on the curves at its own angle, with its radius, within 1e-9."""
    _, convex, r0, closed, offsets, _ = PARTS[name]
    law = laws.chord(1.0)
    selection, result, record, beta, centres, radii = _theta_law_case(name, law)
    curves = record.fit
    assert record.spine.method == "cylinder"  # a closed one's or an arc's: not marched
    assert float(np.ptp(radii)) > 0.3
    for miss in offsets:
        assert float(np.abs(miss(centres, radii)).max()) <= 1e-11
    to_feet = _touching(((curves.P, curves.linkage_p(beta)), (curves.Q, curves.linkage_q(beta))), centres, radii)
    theta = np.arccos(np.clip(np.einsum("ij,ij->i", *to_feet), -1.0, 1.0))
    assert float(np.abs(law(theta) - radii).max()) <= 1e-12
    setup = edge_surfaces(selection.findSolid().wrapped, selection.vals()[0].wrapped)
    marched = march_spine(setup.P, setup.Q, law, selection.vals()[0].wrapped,
                          max_turn=fillet_module.MARCH_TURN, margin=r0)
    at = _curve_parameters(curves, marched.points)
    inside = (at >= 0.0) & (at <= 1.0)
    assert int(inside.sum()) >= 10
    assert float(np.linalg.norm(curves.ball_centre(at[inside]) - marched.points[inside], axis=1).max()) <= 1e-9
    assert float(np.abs(curves.radius(at[inside]) - marched.radius[inside]).max()) <= 1e-9


@pytest.mark.parametrize("name", AGAINST_A_PLANE)
def test_a_spherical_blend_of_a_law_of_theta_lies_on_the_rolling_balls_envelope(name, monkeypatch):
    """A spherical blend's cross sections are the circles where the ball touches the
    envelope of the balls: normal to the spine, about O = S + ((M − S)·T̂) T̂.  Measured at
    801 points with S' and r' by central differences of step 1e-5 in β (not the curves'
    own five-point rule in the angle): both feet satisfy the envelope's condition
    (X − S)·S' + r r' = 0 within 1e-8 of |S'|, the blend's rows lie in the planes normal
    to the spine through O within 1e-7, and r' ≠ 0 moved O off S by more than 0.01
    (constant radii keep O = S); the result is valid, one blend face,
    meets its faces within the continuity limits, keeps the law to 1e-8 (measured on the
    faces), and has the general path's volume (march, fit, sweep) within the blend's area
    times twice the tolerance."""
    law = laws.chord(1.0)
    selection, ours, record, _, _, _ = _theta_law_case(name, law)
    curves = record.fit
    beta, h = np.linspace(0.0, 1.0, 801), 1e-5
    centres, radii = curves.ball_centre(beta), curves.radius(beta)
    slope = (curves.ball_centre(beta + h) - curves.ball_centre(beta - h)) / (2.0 * h)
    rate = (curves.radius(beta + h) - curves.radius(beta - h)) / (2.0 * h)
    for uv, surface in ((curves.linkage_p(beta), curves.P), (curves.linkage_q(beta), curves.Q)):
        envelope = np.einsum("ij,ij->i", surface.value(uv) - centres, slope) + radii * rate
        assert float(np.abs(envelope / np.linalg.norm(slope, axis=1)).max()) <= 1e-8
    unit = slope / np.linalg.norm(slope, axis=1, keepdims=True)
    middle = curves.centre(beta)
    assert float(np.linalg.norm(middle - centres, axis=1).max()) > 0.01
    rows = record.blend.evaluate(np.linspace(0.0, 1.0, 9), beta)
    off_plane = np.einsum("aij,ij->ai", rows - middle[None], unit)
    assert float(np.abs(off_plane[:, 1:-1]).max()) <= 1e-7
    solid = selection.findSolid()
    assert ours.isValid() and len(blend_faces(ours)) == 1
    report = continuity(ours)
    assert report.edges and report.worst_gap <= GAP and report.worst_angle <= ANGLE
    assert max(res.law for res in law_residuals(ours, law)) <= 1e-8
    _fit_only(monkeypatch)
    fitted_records = []
    fitted = cq.Shape.cast(vr.vr_fillet(solid, selection.vals(), law, records=fitted_records))
    assert not isinstance(fitted_records[0].fit, CylinderCurves)
    area = sum(ours.Faces()[i].Area() for i in blend_faces(ours))
    assert abs(volume(ours.wrapped) - volume(fitted.wrapped)) <= area * 2e-7


def test_a_circular_blend_of_a_law_of_theta_is_the_balls_great_circles(monkeypatch):
    """kind="circular": each cross section is the ball's great circle through its feet,
    about S: the blend's points on a 9 × 801 grid lie r(β) from S(β) within 1e-7, and the
    volume is the general path's (fitted, circular) within the blend's area times twice
    the tolerance, and differs from the spherical blend's by more than that."""
    law = laws.arc_length(1.0)
    name = "boss on a 30° plate"
    selection, ours, record, beta, centres, radii = _theta_law_case(name, law, kind="circular")
    assert float(np.abs(record.fit.centre(beta) - centres).max()) == 0.0
    points = record.blend.evaluate(np.linspace(0.0, 1.0, 9), beta)
    assert float(np.abs(np.linalg.norm(points - centres[None], axis=2) - radii[None]).max()) <= 1e-7
    assert ours.isValid()
    area = sum(ours.Faces()[i].Area() for i in blend_faces(ours))
    _, spherical, _ = _filleted(name, law)
    assert abs(volume(ours.wrapped) - volume(spherical.wrapped)) > area * 2e-7
    _fit_only(monkeypatch)
    fitted = cq.Shape.cast(vr.vr_fillet(selection.findSolid(), selection.vals(), law, kind="circular"))
    assert abs(volume(ours.wrapped) - volume(fitted.wrapped)) <= area * 2e-7


@pytest.mark.parametrize("name", ["two cylinders R3 ∪ R2", "ball on a post"])
def test_a_law_of_theta_against_a_cylinder_or_a_sphere_is_left_to_the_fit(name):
    """Against another cylinder or a sphere the other normal turns with the centre's place
    on it, so θ is no function of the angle alone: a chord law's spine is marched and
    fitted, and the result is valid."""
    selection, result, records = _filleted(name, laws.chord(1.0))
    assert not isinstance(records[0].fit, CylinderCurves) and records[0].spine.method == "march"
    assert float(np.ptp(records[0].spine.radius)) > 0.05
    assert result.isValid() and volume(result.wrapped) > volume(selection.findSolid().wrapped)


def rounded_post_on_plate(tilt: float = 30.0):
    """A post 8 × 6 with its vertical edges rounded (radius 1.5) standing through a plate
    sloping at ``tilt``: its foot is one chain across faces, four elliptic arcs round the
    corners' cylinders and four lines."""
    post = cq.Workplane().rect(8, 6).extrude(20).translate((0, 0, -10)).edges("|Z").fillet(1.5)
    part = _plate(tilt).union(post)
    normal = cq.Vector(math.sin(math.radians(tilt)), 0.0, math.cos(math.radians(tilt)))
    top = next(f for f in part.faces().vals() if f.geomType() == "PLANE"
               and abs(f.normalAt().dot(normal) - 1.0) < 1e-9 and abs(f.Center().dot(normal)) < 1e-6)
    return part.newObject([e for wire in top.innerWires() for e in wire.Edges()])


def test_a_rounded_posts_foot_on_a_sloping_plate_joins_its_arcs_round_the_corners(monkeypatch):
    """The foot of a rounded post on a 30° plate, a chain across faces: its four arcs
    round the corners' cylinders take the exact curves, its four lines the straight fit.
    The result is valid and meets its faces within the continuity limits, the arcs'
    blends lie r from their balls' centres within 1e-7, and the volume is the general
    path's within the blends' area times twice the tolerance."""
    law = laws.constant(0.6)
    selection = rounded_post_on_plate()
    solid = selection.findSolid()
    records = []
    ours = cq.Shape.cast(vr.vr_fillet(solid, selection.vals(), law, records=records))
    arcs = [r for r in records if isinstance(r.fit, CylinderCurves)]
    assert len(arcs) == 4 and len(records) == 8
    assert ours.isValid() and len(blend_faces(ours)) == 8
    report = continuity(ours)
    assert report.worst_gap <= GAP and report.worst_angle <= ANGLE
    beta = np.linspace(0.0, 1.0, 401)
    for record in arcs:
        points = record.blend.evaluate(np.linspace(0.0, 1.0, 9), beta)
        assert float(np.abs(np.linalg.norm(points - record.fit.centre(beta)[None], axis=2) - 0.6).max()) <= 1e-7
    _fit_only(monkeypatch)
    fitted = cq.Shape.cast(vr.vr_fillet(solid, selection.vals(), law))
    area = sum(ours.Faces()[i].Area() for i in blend_faces(ours))
    assert abs(volume(ours.wrapped) - volume(fitted.wrapped)) <= area * 2e-7


def test_a_theta_law_round_a_rounded_posts_foot_on_a_sloping_plate_is_refused():
    """On the sloping plate the angle between a corner's cylinder and the plate starts to
    change right at each join with a side, where along the side it stays put: a law of
    that angle changes the radius at a slope that jumps there, so the rolling ball's
    blend has a crease at each join.  It is refused before the sweep, for either kind,
    with a TopologyError that names the join and the two rates dr/ds, taken from the
    spines' tangents in R^9: the side's 0 (within 1e-12), and the arc's, which is the
    rate on the arc's exact curves at that end (by a difference of 1e-6 in β) to the
    message's four digits; and the part is as it was."""
    law = laws.chord(0.8)
    selection = rounded_post_on_plate()
    solid = selection.findSolid()
    before = volume(solid.wrapped)
    for kind in ("spherical", "circular"):
        with pytest.raises(vr.TopologyError, match=r"crease") as caught:
            vr.vr_fillet(solid, selection.vals(), law, kind=kind)
        message = str(caught.value)
        rates = sorted((float(x) for x in re.findall(r"dr/ds is (\S+) arriving and (\S+) leaving", message)[0]),
                       key=abs)
        assert abs(rates[0]) <= 1e-12 and abs(rates[1]) > 0.01
    named = np.array([float(x) for x in re.findall(r"midpoint at \[([^]]*)\] meets", message)[0].split(",")])
    arc = min((e for e in selection.vals() if e.geomType() != "LINE"),
              key=lambda e: float(np.linalg.norm(edge_point_and_tangent(e.wrapped)[0] - named)))
    assert float(np.linalg.norm(edge_point_and_tangent(arc.wrapped)[0] - named)) <= 1e-5
    setup = edge_surfaces(solid.wrapped, arc.wrapped)
    spine = march_spine(setup.P, setup.Q, law, arc.wrapped, max_turn=fillet_module.MARCH_TURN)
    curves = cylinder_curves(setup.P, setup.Q, spine, 1e-9, law)
    assert isinstance(curves, CylinderCurves)
    ends = []
    for beta, inward in ((0.0, 1e-6), (1.0, -1e-6)):
        centres, radii = curves.ball_centre([beta, beta + inward]), curves.radius([beta, beta + inward])
        ends.append(abs(float(radii[0] - radii[1])) / float(np.linalg.norm(centres[0] - centres[1])))
    assert min(abs(rate - abs(rates[1])) for rate in ends) <= 2e-4 * abs(rates[1])  # four digits
    assert volume(solid.wrapped) == before
