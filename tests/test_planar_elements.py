"""Elements, offsets, motions and the two-ray tangent cycle of cq_vrfillet.planar."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cq_vrfillet.errors import VRFilletError
from cq_vrfillet.planar import (
    Cycle,
    ParallelRaysError,
    PlanarInputError,
    Point,
    Ray,
    RigidMotion,
    cone_plane,
    cone_value,
    cycle_point,
    cycle_tangent_to_rays,
    intersect_three_planes,
    intersect_two_planes,
    ray_plane,
    tangency_residual,
    translate_plane,
)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240404)


def test_ray_is_normalised_and_oriented() -> None:
    ray = Ray(0.0, 2.0, 0.0)
    assert (ray.a, ray.b, ray.c) == (0.0, 1.0, 0.0)
    assert ray.direction == (1.0, -0.0) or ray.direction == (1.0, 0.0)
    assert ray.signed_distance(5.0, 3.0) == pytest.approx(3.0)  # left of +x is +y
    scaled = Ray(3.0, 4.0, 10.0)
    assert math.hypot(scaled.a, scaled.b) == pytest.approx(1.0)
    assert scaled.c == pytest.approx(2.0)


def test_invalid_elements_raise_named_errors() -> None:
    with pytest.raises(PlanarInputError, match="normal"):
        Ray(0.0, 0.0, 1.0)
    with pytest.raises(VRFilletError, match="Cycle"):
        Cycle(float("nan"), 0.0, 1.0)
    with pytest.raises(PlanarInputError, match="coincide"):
        Ray.through_points((1.0, 2.0), (1.0, 2.0))


def test_ray_constructors_agree() -> None:
    p, q = (1.0, 2.0), (4.0, 6.0)
    by_points = Ray.through_points(p, q)
    by_angle = Ray.through_point_at_angle(Point(*p), math.atan2(4.0, 3.0))
    for first, second in [(by_points.a, by_angle.a), (by_points.b, by_angle.b), (by_points.c, by_angle.c)]:
        assert first == pytest.approx(second)
    assert by_points.direction == pytest.approx((0.6, 0.8))
    assert by_points.signed_distance(*q) == pytest.approx(0.0, abs=1e-12)
    assert by_points.angle == pytest.approx(math.atan2(4.0, 3.0))


def test_translation_and_rotation_match_propositions(rng: np.random.Generator) -> None:
    for _ in range(20):
        a, b, c, d, theta = rng.normal(size=5)
        ray = Ray(a, b, c)
        moved = ray.translated(d)
        assert (moved.a, moved.b, moved.c) == pytest.approx((ray.a, ray.b, ray.c - ray.a * d))
        turned = ray.rotated(theta)
        cos_t, sin_t = math.cos(theta), math.sin(theta)
        assert (turned.a, turned.b, turned.c) == pytest.approx(
            (ray.a * cos_t - ray.b * sin_t, ray.a * sin_t + ray.b * cos_t, ray.c)
        )
        # A point on the ray stays on the moved ray.
        fx, fy = ray.foot
        assert turned.signed_distance(*Point(fx, fy).rotated(theta).center) == pytest.approx(0.0, abs=1e-12)
        about = tuple(rng.normal(size=2))
        assert ray.rotated(theta, about).signed_distance(
            *Point(fx, fy).rotated(theta, about).center
        ) == pytest.approx(0.0, abs=1e-12)
        cycle = Cycle(*rng.normal(size=3))
        assert cycle.translated(d).center == pytest.approx((cycle.x + d, cycle.y))
        assert cycle.rotated(theta).center == pytest.approx(
            (cycle.x * cos_t - cycle.y * sin_t, cycle.x * sin_t + cycle.y * cos_t)
        )


def test_offsets_preserve_tangency(rng: np.random.Generator) -> None:
    """Theorem 3: offsetting both elements by the same distance keeps tangency."""
    ray = Ray(*rng.normal(size=3))
    cycle = Cycle(*rng.normal(size=3))
    tangent = Cycle(cycle.x + 3.0 * 0.6, cycle.y + 3.0 * 0.8, cycle.r + 3.0)
    assert tangency_residual(tangent, cycle) == pytest.approx(0.0, abs=1e-12)
    for delta in (-2.0, 0.5, 7.0):
        assert tangency_residual(tangent.offset(delta), cycle.offset(delta)) == pytest.approx(0.0, abs=1e-12)
    fx, fy = ray.foot
    on_ray = Cycle(fx + 2.0 * ray.a, fy + 2.0 * ray.b, 2.0)
    assert tangency_residual(on_ray, ray) == pytest.approx(0.0, abs=1e-12)
    assert tangency_residual(on_ray.offset(1.5), ray.offset(1.5)) == pytest.approx(0.0, abs=1e-12)
    # A point offset by delta: tangency means distance |delta| from the point.
    point = Point(1.0, 2.0)
    at_distance = Cycle(1.0, 7.0, 2.0)  # centre 5 from the point, radius 2: distance 3
    assert tangency_residual(at_distance, point.offset(3.0)) == pytest.approx(0.0, abs=1e-12)


def test_reversal() -> None:
    ray = Ray(0.6, 0.8, 1.0)
    assert (-ray).direction == pytest.approx((-0.8, 0.6))
    assert (-Cycle(1.0, 2.0, 3.0)).r == -3.0
    assert Point(1.0, 2.0).reversed() == Point(1.0, 2.0)


def test_rigid_motion_to_ray_frame(rng: np.random.Generator) -> None:
    for _ in range(20):
        shared = Ray(*rng.normal(size=3))
        motion = RigidMotion.to_ray_frame(shared)
        image = motion.apply(shared)
        assert (image.a, image.b, image.c) == pytest.approx((0.0, 1.0, 0.0), abs=1e-12)
        x, y = rng.normal(size=2)
        assert motion.apply_point(x, y)[1] == pytest.approx(shared.signed_distance(x, y))
        back = motion.inverse().apply_point(*motion.apply_point(x, y))
        assert back == pytest.approx((x, y))
        other = Ray(*rng.normal(size=3))
        moved = motion.apply(other)
        assert moved.signed_distance(*motion.apply_point(x, y)) == pytest.approx(other.signed_distance(x, y))
        # d along the shared ray in the caller's frame is d along +x in the ray frame.
        ux, uy = shared.direction
        assert motion.apply_point(x + 2.0 * ux, y + 2.0 * uy) == pytest.approx(
            (motion.apply_point(x, y)[0] + 2.0, motion.apply_point(x, y)[1])
        )


def test_cyclographic_maps(rng: np.random.Generator) -> None:
    """Theorems 1-3: tangency is incidence with the cone / plane; P(C1, C2) holds the conic."""
    c1, c2 = Cycle(*rng.normal(size=3)), Cycle(*rng.normal(size=3))
    ray = Ray(*rng.normal(size=3))
    tangent = Cycle(c1.x + 0.8 * 2.5, c1.y - 0.6 * 2.5, c1.r + 2.5)
    assert cone_value(c1, *cycle_point(tangent)) == pytest.approx(0.0, abs=1e-12)
    fx, fy = ray.foot
    touching = Cycle(fx - 1.2 * ray.a, fy - 1.2 * ray.b, -1.2)
    assert np.dot(ray_plane(ray), cycle_point(touching)) == pytest.approx(0.0, abs=1e-12)
    plane = cone_plane(c1, c2)
    for t in np.linspace(0, 2 * np.pi, 7):
        # Points of C(c1) on P(c1, c2) also lie on C(c2).
        n = np.array(plane[:3])
        # parametrise the cone by direction (cos t, sin t, +-1), intersect with the plane
        for s in (1.0, -1.0):
            v = np.array([math.cos(t), math.sin(t), s])
            apex = np.array(cycle_point(c1)[:3])
            denom = n @ v
            if abs(denom) < 1e-9:
                continue
            lam = -(n @ apex + plane[3]) / denom
            p = apex + lam * v
            assert cone_value(c2, *p) == pytest.approx(0.0, abs=1e-9 * (1 + lam**2))
    moved = translate_plane(plane, 1.5)
    assert moved[3] == pytest.approx(plane[3] - plane[0] * 1.5)


def test_plane_intersections(rng: np.random.Generator) -> None:
    planes = rng.normal(size=(3, 4))
    h = intersect_three_planes(planes)
    p = np.append(h[:3] / h[3], 1.0)
    assert planes @ p == pytest.approx(np.zeros(3), abs=1e-10)
    line = intersect_two_planes(planes[0], planes[1])
    assert line is not None
    point, direction = line
    for t in (-2.0, 3.0):
        q = np.append(point + t * direction, 1.0)
        assert planes[:2] @ q == pytest.approx(np.zeros(2), abs=1e-10)
    assert intersect_two_planes(planes[0], 2.0 * planes[0] + [0, 0, 0, 1]) is None


def test_cycle_tangent_to_rays(rng: np.random.Generator) -> None:
    for _ in range(200):
        first, second = Ray(*rng.normal(size=3)), Ray(*rng.normal(size=3))
        radius = float(rng.normal() * 3.0)
        cycle = cycle_tangent_to_rays(first, second, radius)
        assert cycle.r == radius
        scale = 1.0 + abs(first.c) + abs(second.c) + abs(radius)
        assert abs(tangency_residual(cycle, first)) <= 1e-9 * scale * max(1.0, 1.0 / abs(first.a * second.b - first.b * second.a))
        assert abs(tangency_residual(cycle, second)) <= 1e-9 * scale * max(1.0, 1.0 / abs(first.a * second.b - first.b * second.a))


def test_cycle_tangent_to_rays_box_corner() -> None:
    """Right-angled corner: x-axis (+x) and y-axis (+y, pointing up: left is -x)."""
    floor = Ray(0.0, 1.0, 0.0)
    wall = Ray.through_points((0.0, 0.0), (0.0, 1.0))  # left of +y is -x
    cycle = cycle_tangent_to_rays(floor, wall, 2.0)
    assert cycle.center == pytest.approx((-2.0, 2.0))
    reversed_wall = cycle_tangent_to_rays(floor, -wall, 2.0)
    assert reversed_wall.center == pytest.approx((2.0, 2.0))


def test_cycle_tangent_to_parallel_rays_raises() -> None:
    with pytest.raises(ParallelRaysError, match="parallel"):
        cycle_tangent_to_rays(Ray(0.0, 1.0, 0.0), Ray(0.0, 1.0, -3.0), 1.0)
    with pytest.raises(VRFilletError):
        cycle_tangent_to_rays(Ray(0.0, 1.0, 0.0), Ray(0.0, -1.0, 3.0), 1.0)
