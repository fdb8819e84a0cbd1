"""A (rational) B-spline surface as polynomial patches, for fast batched evaluation.

On each knot span pair the surface's homogeneous form is a polynomial of degree
(p, q) in the local coordinates s = (u − c_i) / h_i and t = (v − d_j) / k_j about the
span's centre (c_i, d_j), both in [−½, ½] on the span, which keeps the powers small.
Its power-basis coefficients are the scaled Taylor coefficients of the basis functions
at the centre (exact: the basis is polynomial on the span), computed once.  Evaluating many points is then a span search, a gather and two small tensor
contractions, with none of the per-degree loops of the Cox–de Boor recursion; one
point, as a march asks for, the same in scalar arithmetic.  The rational partials
follow by the quotient rule (Piegl & Tiller, A4.4).
"""

from __future__ import annotations

from bisect import bisect_right
from math import factorial
from typing import List, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import BSpline

FloatArray = np.ndarray


def _span_coefficients(knots: FloatArray, degree: int) -> Tuple[FloatArray, FloatArray, FloatArray]:
    """Breakpoints, span lengths and each span's power-basis coefficients of the basis.

    Returns:
        starts: the spans' first knots, shape (n_spans,).
        lengths: their lengths, shape (n_spans,).
        coefficients: ``coefficients[i, k, j]`` is the coefficient of s^k of basis
            function N_j on span i, s = (x − centre) / length ∈ [−½, ½]; shape
            (n_spans, degree + 1, n_ctrl).
    """
    p = degree
    n_ctrl = knots.size - p - 1
    inner = knots[p:n_ctrl + 1]
    starts = np.unique(inner)[:-1]
    ends = np.array([inner[inner > a].min() for a in starts])
    lengths = ends - starts
    basis = BSpline(knots, np.eye(n_ctrl), p, extrapolate=True)
    coefficients = np.empty((starts.size, p + 1, n_ctrl))
    centres = starts + 0.5 * lengths
    for k in range(p + 1):  # the Taylor coefficients at each span's centre
        coefficients[:, k, :] = basis(centres, nu=k) * (lengths[:, None] ** k / factorial(k))
    return starts, lengths, coefficients


class PolynomialPatches:
    """The power-basis patches of a (rational) tensor-product B-spline surface.

    Args:
        control_points: shape (nu, nv, 3).
        knots_u, knots_v: full knot vectors (each knot repeated by its multiplicity).
        degree_u, degree_v: the degrees.
        weights: shape (nu, nv), positive; None for a polynomial surface.

    Parameters beyond the domain are evaluated on the end patches' polynomials (the
    surface's natural extension).
    """

    def __init__(self, control_points: ArrayLike, knots_u: ArrayLike, knots_v: ArrayLike, degree_u: int,
                 degree_v: int, weights: Optional[ArrayLike] = None) -> None:
        points = np.asarray(control_points, dtype=float)
        w = np.ones(points.shape[:2]) if weights is None else np.asarray(weights, dtype=float)
        homogeneous = np.concatenate([points * w[..., None], w[..., None]], axis=2)
        self._starts_u, self._lengths_u, coef_u = _span_coefficients(np.asarray(knots_u, float), int(degree_u))
        self._starts_v, self._lengths_v, coef_v = _span_coefficients(np.asarray(knots_v, float), int(degree_v))
        # (spans_u, spans_v, p + 1, q + 1, 4)
        self._patches = np.einsum("ika,jlb,abd->ijkld", coef_u, coef_v, homogeneous, optimize=True)
        self._rational = weights is not None and not np.allclose(w, w.flat[0], rtol=0.0, atol=0.0)
        if weights is not None and not self._rational:
            self._patches = self._patches / w.flat[0]  # constant weights: a polynomial surface
        self.degree_u, self.degree_v = int(degree_u), int(degree_v)

        self._centres_u = self._starts_u + 0.5 * self._lengths_u
        self._centres_v = self._starts_v + 0.5 * self._lengths_v
        self._starts_lists = (self._starts_u.tolist(), self._starts_v.tolist())
        self._centres_lists = (self._centres_u.tolist(), self._centres_v.tolist())
        self._lengths_lists = (self._lengths_u.tolist(), self._lengths_v.tolist())

    @property
    def patch_count(self) -> Tuple[int, int]:
        return self._patches.shape[0], self._patches.shape[1]

    @property
    def rational(self) -> bool:
        """Whether the weights differ (equal weights make a polynomial surface)."""
        return self._rational

    def patch_of(self, direction: int, x: float) -> int:
        """The index along u (``direction`` 0) or v (1) of the patch holding x (the
        right-hand one at a breakpoint, the end ones beyond the domain)."""
        starts = self._starts_lists[direction]
        return min(max(bisect_right(starts, x) - 1, 0), len(starts) - 1)

    def point_derivatives(self, u: float, v: float, bounds_u: Optional[Tuple[int, int]] = None,
                          bounds_v: Optional[Tuple[int, int]] = None) -> Tuple[FloatArray, ...]:
        """Point and partials (S, Su, Sv, Suu, Suv, Svv) at one parameter pair, each shape
        (3,), as :meth:`derivatives` gives them: scalar monomial rows and two small
        products, a few microseconds where the batched form's array set-up costs tens.
        ``bounds_u``/``bounds_v`` (first, last patch index) keep the patch within a
        piece of the surface (one-sided derivatives at its edges, its own polynomial
        past them)."""
        h = self._homogeneous_partials(u, v, bounds_u, bounds_v)
        if not self._rational:
            return h[0, 0, :3], h[1, 0, :3], h[0, 1, :3], h[2, 0, :3], h[1, 1, :3], h[0, 2, :3]
        return tuple(x[0] for x in rational_partials(h[None]))

    def point_derivative_floats(self, u: float, v: float, bounds_u: Optional[Tuple[int, int]] = None,
                                bounds_v: Optional[Tuple[int, int]] = None) -> tuple:
        """:meth:`point_derivatives` as six (x, y, z) tuples of floats (one conversion of
        the homogeneous partials, where six arrays cost a conversion each)."""
        h = self._homogeneous_partials(u, v, bounds_u, bounds_v)
        if self._rational:
            return tuple(tuple(x[0]) for x in np.array(rational_partials(h[None])).tolist())
        (h00, h01, h02), (h10, h11, _), (h20, _, _) = h[..., :3].tolist()
        return tuple(h00), tuple(h10), tuple(h01), tuple(h20), tuple(h11), tuple(h02)

    def _homogeneous_partials(self, u: float, v: float, bounds_u: Optional[Tuple[int, int]],
                              bounds_v: Optional[Tuple[int, int]]) -> FloatArray:
        """h[a, b] = ∂^(a+b) (w·S, w) / ∂u^a ∂v^b at one pair, a, b ≤ 2, shape (3, 3, 4)."""
        i, rows_u = _monomial_rows(u, self._starts_lists[0], self._centres_lists[0], self._lengths_lists[0],
                                   self.degree_u, bounds_u)
        j, rows_v = _monomial_rows(v, self._starts_lists[1], self._centres_lists[1], self._lengths_lists[1],
                                   self.degree_v, bounds_v)
        patch = self._patches[i, j]  # (p + 1, q + 1, 4)
        p1, q1 = patch.shape[:2]
        return np.array(rows_v) @ (np.array(rows_u) @ patch.reshape(p1, q1 * 4)).reshape(3, q1, 4)

    @staticmethod
    def _monomials(x: FloatArray, starts: FloatArray, centres: FloatArray, lengths: FloatArray, degree: int,
                   span: Optional[FloatArray]) -> Tuple[FloatArray, FloatArray]:
        """Span index of each parameter and the monomials' values and first two
        derivatives with respect to the parameter (not s), shape (m, 3, degree + 1)."""
        if span is None:  # the last start at or below x, the first and last beyond the ends
            span = np.searchsorted(starts[1:], x, side="right")
        h = lengths[span]
        s = (x - centres[span]) / h
        powers = np.arange(degree + 1)
        values = np.zeros((x.size, 3, degree + 1))
        values[:, 0, 0] = 1.0
        for k in range(1, degree + 1):  # s^k by products, as the single-point rows form them
            values[:, 0, k] = values[:, 0, k - 1] * s  # (pow with an array of exponents costs twice)
        values[:, 1, 1:] = powers[1:] * values[:, 0, :-1] / h[:, None]
        values[:, 2, 2:] = powers[2:] * (powers[2:] - 1) * values[:, 0, :-2] / (h * h)[:, None]
        return span, values

    def span_of(self, u: ArrayLike, v: ArrayLike) -> Tuple[FloatArray, FloatArray]:
        """The patch indices (i, j) that hold parameters u, v (right-continuous; the last
        patch also holds the domain's end)."""
        u = np.asarray(u, dtype=float).ravel()
        v = np.asarray(v, dtype=float).ravel()
        i = np.clip(np.searchsorted(self._starts_u, u, side="right") - 1, 0, self._starts_u.size - 1)
        j = np.clip(np.searchsorted(self._starts_v, v, side="right") - 1, 0, self._starts_v.size - 1)
        return i, j

    def derivatives(self, u: ArrayLike, v: ArrayLike, span_u: Optional[ArrayLike] = None,
                    span_v: Optional[ArrayLike] = None) -> Tuple[FloatArray, ...]:
        """Point and partials (S, Su, Sv, Suu, Suv, Svv) at flat parameter arrays, each
        shape (m, 3); ``span_u``/``span_v`` force the patch (one-sided derivatives at a
        patch edge)."""
        u = np.asarray(u, dtype=float).ravel()
        v = np.asarray(v, dtype=float).ravel()
        iu, mu = self._monomials(u, self._starts_u, self._centres_u, self._lengths_u, self.degree_u,
                                 None if span_u is None else np.asarray(span_u, dtype=int).ravel())
        iv, mv = self._monomials(v, self._starts_v, self._centres_v, self._lengths_v, self.degree_v,
                                 None if span_v is None else np.asarray(span_v, dtype=int).ravel())
        patches = self._patches[iu, iv]  # (m, p + 1, q + 1, 4)
        m, p1, q1 = patches.shape[:3]
        # h[m, a, b] = Σ_k Σ_l mu[m, a, k] mv[m, b, l] patches[m, k, l]: two batched
        # matrix products (an einsum over all four operands is ten times slower)
        along_u = np.matmul(mu, patches.reshape(m, p1, q1 * 4)).reshape(m, 3, q1, 4)
        h = np.matmul(mv[:, None], along_u)  # (m, 3, 3, 4) homogeneous partials
        if not self._rational:
            a = h[..., :3]
            return a[:, 0, 0], a[:, 1, 0], a[:, 0, 1], a[:, 2, 0], a[:, 1, 1], a[:, 0, 2]
        return rational_partials(h)


def _monomial_rows(x: float, starts: List[float], centres: List[float], lengths: List[float], degree: int,
                   bounds: Optional[Tuple[int, int]]) -> Tuple[int, List[List[float]]]:
    """The patch of x (within ``bounds``, the first and last patch, if given) and the
    rows s^k, d(s^k)/dx, d²(s^k)/dx² for k = 0 … degree, s = (x − centre) / length."""
    first, last = (0, len(starts) - 1) if bounds is None else bounds
    i = min(max(bisect_right(starts, x) - 1, first), last)
    h = lengths[i]
    s = (x - centres[i]) / h
    powers = [1.0]
    for _ in range(degree):
        powers.append(powers[-1] * s)
    first_derivative = [0.0] + [k * powers[k - 1] / h for k in range(1, degree + 1)]
    second_derivative = [0.0, 0.0][:degree + 1] + [k * (k - 1) * powers[k - 2] / (h * h) for k in range(2, degree + 1)]
    return i, [powers, first_derivative, second_derivative]


def rational_partials(h: FloatArray) -> Tuple[FloatArray, ...]:
    """Cartesian point and partials up to order 2 from homogeneous ones.

    Args:
        h: ``h[m, a, b]`` = ∂^(a+b) (w·S, w) / ∂u^a ∂v^b, shape (m, 3, 3, 4).

    Returns:
        (S, Su, Sv, Suu, Suv, Svv), each shape (m, 3) (Piegl & Tiller, A4.4).
    """
    a, w = h[..., :3], h[..., 3:]
    s00 = a[:, 0, 0] / w[:, 0, 0]
    s10 = (a[:, 1, 0] - w[:, 1, 0] * s00) / w[:, 0, 0]
    s01 = (a[:, 0, 1] - w[:, 0, 1] * s00) / w[:, 0, 0]
    s20 = (a[:, 2, 0] - 2 * w[:, 1, 0] * s10 - w[:, 2, 0] * s00) / w[:, 0, 0]
    s11 = (a[:, 1, 1] - w[:, 1, 0] * s01 - w[:, 0, 1] * s10 - w[:, 1, 1] * s00) / w[:, 0, 0]
    s02 = (a[:, 0, 2] - 2 * w[:, 0, 1] * s01 - w[:, 0, 2] * s00) / w[:, 0, 0]
    return s00, s10, s01, s20, s11, s02
