"""Cyclographic maps: cycles to points and cones of 3-space, rays to planes.

The cycle ``(x, y, r)`` is the point ``(x, y, r, 1)`` of 3-space (homogeneous, W last);
its *normal cone* ``C(C)`` is the cone of half-angle 45 degrees with that apex and a
vertical axis (Theorem 1)::

    (X - x W)^2 + (Y - y W)^2 - (Z - r W)^2 = 0.

A point of the cone is a cycle tangent (with orientation) to ``C``. The ray
``[a, b, c]`` maps to the plane ``[a, b, -1, c]``, ``a X + b Y - Z + c W = 0``: its
points are the cycles tangent to the ray. Two cones meet in a conic lying in the plane
``P(C1, C2)`` of Theorem 2, so every tangency problem reduces to planes and one cone.

Planes are 4-tuples ``[A, B, C, D]`` meaning ``A X + B Y + C Z + D W = 0``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from cq_vrfillet.planar.elements import Cycle, Point, Ray, as_cycle
from cq_vrfillet.planar.errors import ParallelRaysError

__all__ = [
    "cycle_point",
    "ray_plane",
    "cone_value",
    "cone_plane",
    "translate_plane",
    "rotate_plane",
    "intersect_three_planes",
    "intersect_two_planes",
    "cycle_tangent_to_rays",
]

FloatArray = NDArray[np.float64]


def cycle_point(cycle: Cycle | Point) -> tuple[float, float, float, float]:
    """The cyclographic image ``(x, y, r, 1)`` of a cycle (apex of its normal cone)."""
    c = as_cycle(cycle)
    return (c.x, c.y, c.r, 1.0)


def ray_plane(ray: Ray) -> tuple[float, float, float, float]:
    """The cyclographic plane ``[a, b, -1, c]`` of a ray (Theorem 1)."""
    return (ray.a, ray.b, -1.0, ray.c)


def cone_value(apex: Cycle | Point, X: float, Y: float, Z: float, W: float = 1.0) -> float:
    """The normal-cone form of ``apex`` at the homogeneous point ``(X, Y, Z, W)``.

    Zero exactly when the cycle ``(X/W, Y/W, Z/W)`` is tangent to ``apex`` with
    orientation (Theorem 3).
    """
    c = as_cycle(apex)
    return (X - c.x * W) ** 2 + (Y - c.y * W) ** 2 - (Z - c.r * W) ** 2


def cone_plane(first: Cycle | Point, second: Cycle | Point) -> tuple[float, float, float, float]:
    """The plane ``P(C1, C2)`` holding the finite intersection of two normal cones.

    Theorem 2: ``[x1 - x0, y1 - y0, z0 - z1, (x0² + y0² - z0² - x1² - y1² + z1²) / 2]``.
    It is the difference of the two cone equations, so on either cone it is exact.
    """
    c0, c1 = as_cycle(first), as_cycle(second)
    return (
        c1.x - c0.x,
        c1.y - c0.y,
        c0.r - c1.r,
        0.5 * (c0.x**2 + c0.y**2 - c0.r**2 - c1.x**2 - c1.y**2 + c1.r**2),
    )


def translate_plane(
    plane: tuple[float, float, float, float], d: float
) -> tuple[float, float, float, float]:
    """The plane moved by ``d`` along X: ``[a, b, c, D - a d]`` (Proposition 3)."""
    a, b, c, D = plane
    return (a, b, c, D - a * d)


def rotate_plane(
    plane: tuple[float, float, float, float], angle: float
) -> tuple[float, float, float, float]:
    """The plane turned counter-clockwise about the Z axis by ``angle`` radians (Prop. 3)."""
    a, b, c, D = plane
    cos_a, sin_a = math.cos(angle), math.sin(angle)
    return (a * cos_a - b * sin_a, a * sin_a + b * cos_a, c, D)


def intersect_three_planes(planes: FloatArray) -> FloatArray:
    """Homogeneous common point ``(Δ1, Δ2, Δ3, Δ)`` of three planes (Proposition 5).

    Args:
        planes: shape (3, 4), rows ``[A, B, C, D]``.

    Returns:
        shape (4,). ``Δ = det[A B C]``; ``Δ = 0`` with some ``Δk != 0`` is a point at
        infinity, all four zero means the planes share a line (or coincide).
    """
    m = np.asarray(planes, dtype=float)
    normals, rhs = m[:, :3], -m[:, 3]
    delta = np.linalg.det(normals)
    out = np.empty(4)
    for k in range(3):
        replaced = normals.copy()
        replaced[:, k] = rhs
        out[k] = np.linalg.det(replaced)
    out[3] = delta
    return out


def intersect_two_planes(
    first: tuple[float, float, float, float] | FloatArray,
    second: tuple[float, float, float, float] | FloatArray,
    rel_tol: float = 1e-12,
) -> tuple[FloatArray, FloatArray] | None:
    """The common line of two planes as ``(point, direction)`` (Proposition 6).

    Args:
        first: plane ``[A, B, C, D]``.
        second: plane ``[A, B, C, D]``.
        rel_tol: relative size of the normals' cross product below which the planes
            are taken as parallel.

    Returns:
        ``(point, direction)``, both shape (3,), point the one closest to the origin;
        None when the planes are parallel or coincide.
    """
    p1, p2 = np.asarray(first, dtype=float), np.asarray(second, dtype=float)
    n1, n2 = p1[:3], p2[:3]
    direction = np.cross(n1, n2)
    size = np.linalg.norm(direction)
    if size <= rel_tol * np.linalg.norm(n1) * np.linalg.norm(n2):
        return None
    # Point on both planes and on the plane through the origin normal to the line.
    system = np.array([n1, n2, direction])
    point = np.linalg.solve(system, np.array([-p1[3], -p2[3], 0.0]))
    return point, direction / size


def cycle_tangent_to_rays(first: Ray, second: Ray, radius: float) -> Cycle:
    """The cycle of signed radius ``radius`` tangent with orientation to two rays.

    Cyclographically, the common point of the planes ``C(first)``, ``C(second)`` and
    ``Z = radius``: the centre solves ``a_k x + b_k y + c_k = radius`` for k = 1, 2.
    This is Sect. 5.2 step 2d of the blending paper (the ball's circle in the normal
    plane touching both tangent lines). Plain float arithmetic, for inner loops.

    Args:
        first: the first ray.
        second: the second ray.
        radius: signed radius (model units); > 0 puts the centre to the left of both rays.

    Returns:
        The tangent cycle.

    Raises:
        ParallelRaysError: if the rays are parallel (no or infinitely many centres).
    """
    a1, b1, a2, b2 = first.a, first.b, second.a, second.b
    det = a1 * b2 - a2 * b1
    if abs(det) <= 1e-14:
        raise ParallelRaysError(
            f"cycle_tangent_to_rays: rays [{a1:.6g}, {b1:.6g}, {first.c:.6g}] and "
            f"[{a2:.6g}, {b2:.6g}, {second.c:.6g}] are parallel (sine of angle {det:.3g})"
        )
    rhs1 = radius - first.c
    rhs2 = radius - second.c
    return Cycle((rhs1 * b2 - rhs2 * b1) / det, (a1 * rhs2 - a2 * rhs1) / det, radius)
