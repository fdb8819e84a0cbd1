"""Small 3-vector kernels for the inner loops (numpy's ``cross`` costs ~30 µs on one pair)."""

from __future__ import annotations

import math

import numpy as np

FloatArray = np.ndarray


def cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """a × b for 3-vectors, or row by row for (..., 3) arrays."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.ndim == 1 and b.ndim == 1:
        a0, a1, a2 = a.tolist()
        b0, b1, b2 = b.tolist()
        return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])
    if a.shape != b.shape:
        a, b = np.broadcast_arrays(a, b)
    # the columns written into one array (np.stack's and broadcast's set-up cost more than
    # the products on a ring's few hundred rows)
    out = np.empty(a.shape)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def angle_between(a: FloatArray, b: FloatArray) -> float:
    """The angle between two 3-vectors in [0, π], accurate near 0 and π (atan2 of |a×b|, a·b)."""
    a0, a1, a2 = np.asarray(a, dtype=float).tolist()
    b0, b1, b2 = np.asarray(b, dtype=float).tolist()
    c0, c1, c2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    return math.atan2(math.sqrt(c0 * c0 + c1 * c1 + c2 * c2), a0 * b0 + a1 * b1 + a2 * b2)


def angles_between(a: FloatArray, b: FloatArray) -> FloatArray:
    """:func:`angle_between` row by row for (n, 3) arrays, shape (n,)."""
    return np.arctan2(np.linalg.norm(cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))


def turned(points: FloatArray, origin: FloatArray, axis: FloatArray, angles) -> FloatArray:
    """Points (n, 3), or one point (3,), turned about the axis through ``origin`` along the
    unit ``axis`` by ``angles`` (radians: one, or one a point, or several for one point;
    Rodrigues), shape (max(n, len(angles)), 3).  A direction turns with ``origin`` zero."""
    points = np.atleast_2d(np.asarray(points, dtype=float))
    angles = np.atleast_1d(np.asarray(angles, dtype=float))[:, None]
    offset = points - origin
    along = (offset @ axis)[:, None] * axis
    radial = offset - along
    ortho = cross(np.broadcast_to(axis, radial.shape), radial)
    return origin + along + np.cos(angles) * radial + np.sin(angles) * ortho


def radial_and_height(points: FloatArray, origin: FloatArray, axis: FloatArray) -> "tuple[FloatArray, FloatArray]":
    """Points (n, 3) about the axis through ``origin`` along the unit ``axis``: their
    distances from it and their heights along it, each shape (n,)."""
    offset = np.atleast_2d(np.asarray(points, dtype=float)) - origin
    height = offset @ axis
    return np.linalg.norm(offset - np.outer(height, axis), axis=1), height
