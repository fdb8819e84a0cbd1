"""A ball must touch each face from one side: r·κ < 1 at every foot.

``ball_curvature_ratio`` is checked against the Hessian of the squared distance taken
by finite differences of the surface points alone (an independent route to the same
number: 1 − r·κ_max is the smallest eigenvalue of that Hessian against the first
fundamental form).  vr_fillet then refuses, with a BallFitError naming the face and
its radius of curvature, the balls that the spine equations allow but that cut
through a face: a convex rim of a post narrower than the ball, the floor of a blind
hole narrower than the ball.  Before this check those calls ended in a
StepTooSmallError that said nothing of the cause.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

import cadquery as cq
import cq_vrfillet as vr
from cq_vrfillet import laws
from cq_vrfillet import surfaces as S
from cq_vrfillet.edges import edge_surfaces
from cq_vrfillet.spine import ball_curvature_ratio
from cq_vrfillet.topology import volume


def _hessian_ratio(surface, uv, centre, h=1e-4):
    """1 − λ_min of the squared-distance Hessian against I, by central differences of points."""
    def dist2(a, b):
        p = surface.value(np.array([a, b]))
        return 0.5 * float((centre - p) @ (centre - p))

    u, v = uv
    f0 = dist2(u, v)
    huu = (dist2(u + h, v) - 2 * f0 + dist2(u - h, v)) / h ** 2
    hvv = (dist2(u, v + h) - 2 * f0 + dist2(u, v - h)) / h ** 2
    huv = (dist2(u + h, v + h) - dist2(u + h, v - h) - dist2(u - h, v + h) + dist2(u - h, v - h)) / (4 * h ** 2)
    d = surface.derivatives(np.asarray(uv, dtype=float))
    first = np.array([[d.du @ d.du, d.du @ d.dv], [d.du @ d.dv, d.dv @ d.dv]])
    hessian = np.array([[huu, huv], [huv, hvv]])
    return 1.0 - float(scipy.linalg.eigh(hessian, first, eigvals_only=True)[0])


def _bump():
    grid = np.linspace(0.0, 3.0, 4)
    cp = np.array([[[x, y, 1.5 if 0 < i < 3 and 0 < j < 3 else 0.0] for j, y in enumerate(grid)]
                   for i, x in enumerate(grid)])
    return S.bezier_surface(cp)


SURFACES = {
    "cylinder": lambda: S.Cylinder(S.Frame.make((1, 2, 0), (0.2, 0.1, 1.0)), 2.0),
    "sphere": lambda: S.Sphere(S.Frame.make((0, 0, 1), (0, 1, 1)), 1.5),
    "torus": lambda: S.Torus(S.Frame.make((0, 0, 0), (0, 0, 1)), 3.0, 0.8),
    "bezier": _bump,
    "plane": lambda: S.Plane(S.Frame.make((0, 0, 0), (1, 1, 1))),
}


@pytest.mark.parametrize("name", sorted(SURFACES))
def test_ratio_is_the_distance_hessian(name):
    """On both sides of each face and at several radii, r·κ_max from the fundamental forms
    equals 1 − λ_min of the finite-difference Hessian of |S − P|²/2 (to 1e-5)."""
    surface = SURFACES[name]()
    rng = np.random.default_rng(7)
    lo_u, hi_u, lo_v, hi_v = surface.domain
    compared = 0
    for _ in range(6):
        u = rng.uniform(max(lo_u, -1.0), min(hi_u, 1.0)) if math.isinf(hi_u - lo_u) else rng.uniform(lo_u, hi_u)
        v = rng.uniform(max(lo_v, -1.0), min(hi_v, 1.0)) if math.isinf(hi_v - lo_v) else \
            rng.uniform(lo_v + 0.1 * (hi_v - lo_v), hi_v - 0.1 * (hi_v - lo_v))
        if name == "sphere":
            v = rng.uniform(-1.0, 1.0)  # away from the poles
        uv = np.array([u, v])
        point, normal = surface.value(uv), surface.normal(uv)
        for side in (1.0, -1.0):
            for r in (0.3, 1.0, 2.5):
                centre = point + side * r * normal
                ours = float(ball_curvature_ratio(surface, uv[None], centre[None])[0])
                assert ours == pytest.approx(_hessian_ratio(surface, uv, centre), abs=1e-5), (name, uv, side, r)
                compared += 1
    assert compared == 36


def test_ratio_closed_forms():
    """Inside a cylinder of radius R a ball of radius r gives r/R; outside, 0 (the straight
    direction along the axis); outside a sphere, −r/R.  A plane gives 0."""
    for name in ("cylinder", "sphere"):
        surface = SURFACES[name]()
        radius = surface.radius
        uv = np.array([[0.4, 0.3], [2.0, -0.5]])
        feet = surface.value(uv)
        axis_point = surface.frame.origin + ((feet - surface.frame.origin) @ surface.frame.z_dir)[:, None] \
            * surface.frame.z_dir if name == "cylinder" else surface.frame.origin
        inward = (axis_point - feet) / radius
        for r in (0.5, 1.0, 3.0):
            inside = ball_curvature_ratio(surface, uv, feet + r * inward)
            outside = ball_curvature_ratio(surface, uv, feet - r * inward)
            assert np.allclose(inside, r / radius, atol=1e-12)
            assert np.allclose(outside, 0.0 if name == "cylinder" else -r / radius, atol=1e-12)
    plane = SURFACES["plane"]()
    uv = np.array([[0.4, 0.3], [2.0, -0.5]])
    assert np.allclose(ball_curvature_ratio(plane, uv, plane.value(uv) + 2.0 * plane.normal(uv)), 0.0, atol=1e-12)


def _post(radius):
    return cq.Workplane().box(10, 10, 2).faces(">Z").workplane().circle(radius).extrude(3).findSolid()


def _circle_at(solid, z):
    return [e for e in solid.Edges() if e.geomType() == "CIRCLE" and abs(e.Center().z - z) < 1e-6]


@pytest.mark.parametrize("r", [2.5, 3.5])
def test_ball_wider_than_a_post_is_refused(r):
    """The top rim of a post of radius 2 with a ball of radius 2.5 or 3.5: the only spine
    the equations give touches the far wall.  BallFitError names the cylinder and its
    radius of curvature; the march's own failure is kept as the cause; the solid is untouched."""
    solid = _post(2.0)
    before = volume(solid.wrapped)
    edges = _circle_at(solid, 4.0)
    setup = edge_surfaces(solid.wrapped, edges[0].wrapped)
    with pytest.raises(vr.BallFitError) as caught:
        vr.vr_fillet(solid, edges, laws.constant(r))
    message = str(caught.value)
    assert "Cylinder" in message and "radius of curvature towards the ball is 2" in message
    assert f"radius {r:g}" in message
    assert isinstance(caught.value.__cause__, vr.SpineError)
    spine = caught.value.partial
    ratios = [ball_curvature_ratio(setup.P, spine.foot_p, spine.points),
              ball_curvature_ratio(setup.Q, spine.foot_q, spine.points)]
    assert max(float(np.nanmax(x)) for x in ratios) == pytest.approx(r / 2.0, rel=1e-9)
    assert volume(solid.wrapped) == before and solid.isValid()


def test_ball_narrower_than_the_post_is_made():
    """Radius 1.9 on the same rim (r·κ = 0.95) is a valid fillet that removes material."""
    solid = _post(2.0)
    result = vr.vr_fillet(solid, _circle_at(solid, 4.0), laws.constant(1.9))
    assert cq.Shape.cast(result).isValid()
    assert volume(result) < volume(solid.wrapped)


def test_ball_wider_than_a_blind_hole_floor_is_refused():
    """The floor rim of a blind hole of radius 2 (a concave edge) with a ball of radius 2.5:
    refused by name; 1.9 is made and adds material; the hole's top rim (convex, the wall
    bending away from the ball) takes 2.5."""
    solid = cq.Workplane().box(10, 10, 6).faces(">Z").workplane().hole(4, 3).findSolid()
    floor, top = _circle_at(solid, 0.0), _circle_at(solid, 3.0)
    with pytest.raises(vr.BallFitError, match="radius of curvature towards the ball is 2"):
        vr.vr_fillet(solid, floor, laws.constant(2.5))
    assert volume(vr.vr_fillet(solid, floor, laws.constant(1.9))) > volume(solid.wrapped)
    assert volume(vr.vr_fillet(solid, top, laws.constant(2.5))) < volume(solid.wrapped)


def _far_wall_ring(setup, radius, ball, height, samples=72):
    """The spine the equations also allow on the top rim of a bare cylinder narrower than
    the ball: centres at radial distance ball − radius, each ball touching the top and the
    far wall across the axis (session 7's ring_spine returned such spines)."""
    from cq_vrfillet.spine import Spine

    phi = np.linspace(0.0, 2.0 * math.pi, samples, endpoint=False)
    direction = np.column_stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)])
    centres = (ball - radius) * direction + [0.0, 0.0, height - ball]
    on_top = (ball - radius) * direction + [0.0, 0.0, height]
    on_wall = -radius * direction + [0.0, 0.0, height - ball]

    def feet(surface, points):
        uv = np.array([surface.project(p).uv for p in points])
        uv[:, 0] = np.unwrap(uv[:, 0])
        return uv

    p_is_plane = isinstance(setup.P, S.Plane)
    foot_p = feet(setup.P, on_top if p_is_plane else on_wall)
    foot_q = feet(setup.Q, on_wall if p_is_plane else on_top)
    tangents = np.column_stack([-np.sin(phi), np.cos(phi), np.zeros_like(phi)])
    return Spine(centres, foot_p, foot_q, tangents, np.full(samples, ball), np.full(samples, math.pi / 2),
                 True, method="ring")


def test_far_wall_ring_is_refused_and_the_fuzz_judge_sees_it(monkeypatch):
    """A far-wall ring spine handed to vr_fillet (ring_spine replaced): the product refuses
    it by name.  With that refusal switched off the same spine gives a valid solid that
    moves the volume the right way and is tangent along its boundaries, so only the ball
    check tells: ``check.ball_sides`` measures r·κ = 1/0.6 from OCCT's curvatures, and the
    fuzz harness's judge reports it."""
    from cq_vrfillet import fillet as fillet_module
    from cq_vrfillet.check import ball_sides, continuity
    from fuzz_cases import blend_edge_indices, judge_result

    selection = cq.Workplane().circle(0.6).extrude(3).edges(">Z")
    solid, edge = selection.findSolid().wrapped, selection.val().wrapped
    law = laws.constant(1.0)
    wrong = _far_wall_ring(edge_surfaces(solid, edge), 0.6, 1.0, 3.0)
    monkeypatch.setattr(fillet_module, "ring_spine", lambda *args, **kwargs: wrong)
    with pytest.raises(vr.BallFitError, match="radius of curvature towards the ball is 0.6"):
        vr.vr_fillet(solid, [edge], law)

    monkeypatch.setattr(fillet_module, "_check_ball_sides", lambda *args, **kwargs: None)
    result = vr.vr_fillet(solid, [edge], law)
    shape = cq.Shape.cast(result)
    assert shape.isValid() and volume(result) < volume(solid)
    report = continuity(shape, edges=blend_edge_indices(shape))
    assert report.edges and report.worst_angle < 1e-6
    (side,) = ball_sides(shape)
    assert side.measured == 14 and side.worst == pytest.approx(1.0 / 0.6, rel=1e-6)
    assert "cuts through a base face" in judge_result(result, law)


def test_ball_sides_of_made_fillets():
    """OCCT's curvatures on the result agree with r/R: 0.5 and 0.95 on the post's top rim
    (convex, the ball inside the post), 0 at its foot (the ball outside, the plate flat)."""
    from cq_vrfillet.check import ball_sides

    solid = _post(2.0)
    for z, r, expected in ((4.0, 1.0, 0.5), (4.0, 1.9, 0.95), (1.0, 1.5, 0.0)):
        (side,) = ball_sides(vr.vr_fillet(solid, _circle_at(solid, z), laws.constant(r)))
        assert side.measured == 14 and side.worst == pytest.approx(expected, abs=1e-8)
