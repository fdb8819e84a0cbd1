"""Small numeric kernels of the planar solvers: polynomials in d, quadratics, polishing.

Polynomials are 1-D float arrays of coefficients, lowest degree first (the
``numpy.polynomial.polynomial`` convention). Planes with polynomial coefficients are
lists of four such arrays.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from numpy.polynomial import polynomial as npoly
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
Poly = FloatArray
PolyPlane = list  # four Poly coefficients [A, B, C, D]

ZERO = np.zeros(1)


def const(value: float) -> Poly:
    """The constant polynomial ``value``."""
    return np.array([float(value)])


def padd(*terms: Poly) -> Poly:
    """Sum of polynomials."""
    out = ZERO
    for term in terms:
        out = npoly.polyadd(out, term)
    return out


def pmul(*factors: Poly) -> Poly:
    """Product of polynomials."""
    out = const(1.0)
    for factor in factors:
        out = npoly.polymul(out, factor)
    return out


def psub(first: Poly, second: Poly) -> Poly:
    """Difference of two polynomials."""
    return npoly.polysub(first, second)


def det3(m: Sequence[Sequence[Poly]]) -> Poly:
    """Determinant of a 3x3 matrix of polynomials (cofactor expansion)."""
    return padd(
        pmul(m[0][0], psub(pmul(m[1][1], m[2][2]), pmul(m[1][2], m[2][1]))),
        -pmul(m[0][1], psub(pmul(m[1][0], m[2][2]), pmul(m[1][2], m[2][0]))),
        pmul(m[0][2], psub(pmul(m[1][0], m[2][1]), pmul(m[1][1], m[2][0]))),
    )


def intersect_poly_planes(planes: Sequence[PolyPlane]) -> list[Poly]:
    """Homogeneous common point ``(Δ1, Δ2, Δ3, Δ)`` of three polynomial planes (Prop. 5)."""
    normals = [[plane[0], plane[1], plane[2]] for plane in planes]
    rhs = [-plane[3] for plane in planes]
    out = []
    for k in range(3):
        replaced = [row[:k] + [rhs[i]] + row[k + 1 :] for i, row in enumerate(normals)]
        out.append(det3(replaced))
    out.append(det3(normals))
    return out


def trim(poly: Poly, rel_tol: float = 1e-13) -> Poly:
    """Drop leading coefficients below ``rel_tol`` times the largest one."""
    poly = np.atleast_1d(np.asarray(poly, dtype=float))
    size = float(np.max(np.abs(poly))) if poly.size else 0.0
    if size == 0.0:
        return ZERO
    nonzero = np.nonzero(np.abs(poly) > rel_tol * size)[0]
    return poly[: nonzero[-1] + 1]


def real_roots(poly: Poly, imag_tol: float = 1e-6) -> list[float]:
    """Real roots of a polynomial, accepting roots with a small imaginary part.

    Near-real complex pairs (a double root split by rounding) give their real part; the
    caller polishes and verifies every root, so accepting a little too much is safe.
    """
    poly = trim(poly)
    if poly.size <= 1:
        return []
    roots = npoly.polyroots(poly)
    return [float(z.real) for z in roots if abs(z.imag) <= imag_tol * (1.0 + abs(z))]


def poly_eval(poly: Poly, x: float) -> float:
    """Value of a polynomial at ``x``."""
    return float(npoly.polyval(x, poly))


def quadratic_roots(a: float, b: float, c: float, scale: float) -> list[float] | None:
    """Real roots of ``a t² + b t + c``; None when it vanishes identically.

    Args:
        a: quadratic coefficient.
        b: linear coefficient.
        c: constant.
        scale: a magnitude of the coefficients' terms, to judge zero.

    Returns:
        The real roots (a double root once), or None for the zero polynomial.
    """
    eps = 1e-11 * max(scale, 1e-300)
    if abs(a) <= eps and abs(b) <= eps:
        return None if abs(c) <= eps else []
    if abs(a) <= eps * 1e-3:
        return [-c / b]
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        if disc >= -1e-10 * max(b * b, abs(4.0 * a * c), 1e-300):
            return [-b / (2.0 * a)]
        return []
    root = math.sqrt(disc)
    q = -0.5 * (b + math.copysign(root, b))
    if q == 0.0:
        return [0.0]
    first, second = q / a, c / q
    return [first] if first == second else [first, second]


def line_cone_parameters(
    point: FloatArray, direction: FloatArray, apex: FloatArray
) -> list[float] | None:
    """Parameters t where ``point + t direction`` meets the normal cone of ``apex``.

    Returns None when the whole line lies on the cone.
    """
    u = point - apex
    metric = np.array([1.0, 1.0, -1.0])
    a = float(np.sum(metric * direction * direction))
    b = 2.0 * float(np.sum(metric * u * direction))
    c = float(np.sum(metric * u * u))
    scale = float(np.sum(direction**2) + np.sum(u**2))
    return quadratic_roots(a, b, c, scale)


def rank_and_null(matrix: FloatArray, rel_tol: float = 1e-9) -> tuple[int, FloatArray]:
    """Numerical rank of ``matrix`` and an orthonormal basis of its null space (rows)."""
    m = np.asarray(matrix, dtype=float)
    _, sing, vt = np.linalg.svd(m)
    top = sing[0] if sing.size and sing[0] > 0.0 else 1.0
    rank = int(np.sum(sing > rel_tol * top))
    return rank, vt[rank:]


def polish(
    residual: Callable[[FloatArray], FloatArray],
    jacobian: Callable[[FloatArray], FloatArray],
    guess: FloatArray,
    iterations: int = 4,
) -> FloatArray:
    """A few Gauss-Newton steps, each kept only if it lowers the residual norm."""
    x = np.asarray(guess, dtype=float)
    best = float(np.linalg.norm(residual(x)))
    for _ in range(iterations):
        if best == 0.0:
            break
        step = np.linalg.lstsq(jacobian(x), -residual(x), rcond=None)[0]
        trial = x + step
        value = float(np.linalg.norm(residual(trial)))
        if not value < best:
            break
        x, best = trial, value
    return x
