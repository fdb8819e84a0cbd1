"""A (rational) B-spline surface as polynomial patches, for fast batched evaluation.

On each knot span pair the surface's homogeneous form is a polynomial of degree
(p, q) in the local coordinates s = (u − u_i) / h_i and t = (v − v_j) / k_j, both in
[0, 1].  Its power-basis coefficients are the scaled Taylor coefficients of the basis
functions at the span's start (exact: the basis is polynomial on the span), computed
once.  Evaluating many points is then a span search, a gather and two small tensor
contractions, with none of the per-degree loops of the Cox–de Boor recursion; the
rational partials follow by the quotient rule (Piegl & Tiller, A4.4).
"""

from __future__ import annotations

from math import factorial
from typing import Optional, Tuple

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
            function N_j on span i, s ∈ [0, 1]; shape (n_spans, degree + 1, n_ctrl).
    """
    p = degree
    n_ctrl = knots.size - p - 1
    inner = knots[p:n_ctrl + 1]
    starts = np.unique(inner)[:-1]
    ends = np.array([inner[inner > a].min() for a in starts])
    lengths = ends - starts
    basis = BSpline(knots, np.eye(n_ctrl), p, extrapolate=True)
    coefficients = np.empty((starts.size, p + 1, n_ctrl))
    # the Taylor coefficients at a span's start, from inside the span: scipy evaluates
    # at x with the knot interval t[l] <= x < t[l+1], so a point at the start is in it
    for k in range(p + 1):
        coefficients[:, k, :] = basis(starts, nu=k) * (lengths[:, None] ** k / factorial(k))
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

    @property
    def patch_count(self) -> Tuple[int, int]:
        return self._patches.shape[0], self._patches.shape[1]

    @staticmethod
    def _monomials(x: FloatArray, starts: FloatArray, lengths: FloatArray, degree: int,
                   span: Optional[FloatArray]) -> Tuple[FloatArray, FloatArray]:
        """Span index of each parameter and the monomials' values and first two
        derivatives with respect to the parameter (not s), shape (m, 3, degree + 1)."""
        if span is None:
            span = np.clip(np.searchsorted(starts, x, side="right") - 1, 0, starts.size - 1)
        h = lengths[span]
        s = (x - starts[span]) / h
        powers = np.arange(degree + 1)
        values = np.zeros((x.size, 3, degree + 1))
        values[:, 0] = s[:, None] ** powers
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
        iu, mu = self._monomials(u, self._starts_u, self._lengths_u, self.degree_u,
                                 None if span_u is None else np.asarray(span_u, dtype=int).ravel())
        iv, mv = self._monomials(v, self._starts_v, self._lengths_v, self.degree_v,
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
