"""Tensor-product B-spline and Bézier surfaces in numpy (rational or not, any degree).

Non-periodic knot vectors, given in full (each knot repeated by its multiplicity),
the domain being [knots[p], knots[-p-1]] in each direction.  Derivatives come from
the basis-function derivatives (Piegl & Tiller, The NURBS Book, A2.3) and, for
rational surfaces, the quotient rule on the homogeneous derivatives (A4.4).  A single
point, as a march asks for, is evaluated on its knot span's power-basis polynomial
(:meth:`PolynomialPatches.point_derivatives`), a few microseconds where the recursion
takes a hundred.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, List, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from ..errors import SurfaceError
from .base import (Domain, PointFloats, Projection, SurfaceBase, SurfaceDerivatives, Vec3, _newton_from,
                   flat_parameters, newton_project)
from .patches import PolynomialPatches, rational_partials


def piece_spans(knots: np.ndarray, degree: int, lo: float, hi: float) -> Tuple[int, int]:
    """The first and last knot spans of the piece [lo, hi] between two knots.

    Evaluating with the span clipped to these (see :func:`basis_derivatives`) gives the
    piece's own polynomials up to and at both its ends: at a C0 knot the derivatives
    are the one-sided ones of the piece's side (the left piece at its right end takes
    the span ending there, ``searchsorted(side='left')``), not those of its neighbour.
    """
    n_ctrl = knots.size - degree - 1
    first = int(np.searchsorted(knots, lo, side="right")) - 1
    last = int(np.searchsorted(knots, hi, side="left")) - 1
    return max(first, degree), min(last, n_ctrl - 1)


def basis_derivatives(knots: np.ndarray, degree: int, x: np.ndarray, n_deriv: int,
                      spans: Optional[Tuple[int, int]] = None) -> Tuple[np.ndarray, np.ndarray]:
    """Non-zero B-spline basis functions and their derivatives at many parameters.

    Args:
        knots: full knot vector, shape (n + p + 1,), non-decreasing.
        degree: the degree p.
        x: parameters, shape (m,).
        n_deriv: the highest derivative wanted.
        spans: the first and last knot span to use (from :func:`piece_spans`); by
            default the whole domain's, each parameter taking the span it starts
            (the right-hand one at a knot).

    Returns:
        span: index i of the knot span of each parameter, shape (m,); the non-zero
            functions are N_{i−p} … N_i.
        ders: ders[m, k, j] = k-th derivative of N_{span−p+j}, shape (m, n_deriv + 1, p + 1).
    """
    p = degree
    x = np.asarray(x, dtype=float).ravel()
    m = x.size
    first, last = (p, knots.size - p - 2) if spans is None else spans
    span = np.clip(np.searchsorted(knots, x, side="right") - 1, first, last)
    ndu = np.zeros((m, p + 1, p + 1))
    ndu[:, 0, 0] = 1.0
    left = np.zeros((m, p + 1))
    right = np.zeros((m, p + 1))
    for j in range(1, p + 1):
        left[:, j] = x - knots[span + 1 - j]
        right[:, j] = knots[span + j] - x
        saved = np.zeros(m)
        for r in range(j):
            ndu[:, j, r] = right[:, r + 1] + left[:, j - r]
            temp = ndu[:, r, j - 1] / ndu[:, j, r]
            ndu[:, r, j] = saved + right[:, r + 1] * temp
            saved = left[:, j - r] * temp
        ndu[:, j, j] = saved
    ders = np.zeros((m, n_deriv + 1, p + 1))
    ders[:, 0, :] = ndu[:, :, p]
    for r in range(p + 1):
        s1, s2 = 0, 1
        a = np.zeros((m, 2, p + 1))
        a[:, 0, 0] = 1.0
        for k in range(1, n_deriv + 1):
            d = np.zeros(m)
            rk, pk = r - k, p - k
            if pk < 0:
                break
            if r >= k:
                a[:, s2, 0] = a[:, s1, 0] / ndu[:, pk + 1, rk]
                d = a[:, s2, 0] * ndu[:, rk, pk]
            j1 = 1 if rk >= -1 else -rk
            j2 = k - 1 if r - 1 <= pk else p - r
            for j in range(j1, j2 + 1):
                a[:, s2, j] = (a[:, s1, j] - a[:, s1, j - 1]) / ndu[:, pk + 1, rk + j]
                d = d + a[:, s2, j] * ndu[:, rk + j, pk]
            if r <= pk:
                a[:, s2, k] = -a[:, s1, k - 1] / ndu[:, pk + 1, r]
                d = d + a[:, s2, k] * ndu[:, r, pk]
            ders[:, k, r] = d
            s1, s2 = s2, s1
    factor = float(p)
    for k in range(1, n_deriv + 1):
        ders[:, k, :] *= factor
        factor *= p - k
    return span, ders


def _check_knots(knots: np.ndarray, degree: int, n_ctrl: int, direction: str) -> None:
    if degree < 1:
        raise SurfaceError(f"B-spline degree in {direction} must be >= 1, got {degree}")
    if knots.ndim != 1 or knots.size != n_ctrl + degree + 1:
        raise SurfaceError(
            f"B-spline knots in {direction}: expected {n_ctrl + degree + 1} knots for "
            f"{n_ctrl} control points of degree {degree}, got {knots.size}"
        )
    if np.any(np.diff(knots) < 0.0) or not np.all(np.isfinite(knots)):
        raise SurfaceError(f"B-spline knots in {direction} must be finite and non-decreasing")
    if knots[degree] >= knots[-degree - 1]:
        raise SurfaceError(f"B-spline knots in {direction} give an empty domain")


@dataclass(frozen=True)
class BSplineSurface(SurfaceBase):
    """A (rational) tensor-product B-spline surface.

    Args:
        control_points: shape (nu, nv, 3).
        knots_u, knots_v: full knot vectors, shapes (nu + pu + 1,), (nv + pv + 1,).
        degree_u, degree_v: the degrees.
        weights: shape (nu, nv), positive; None for a polynomial surface.
    """

    control_points: np.ndarray
    knots_u: np.ndarray
    knots_v: np.ndarray
    degree_u: int
    degree_v: int
    weights: Optional[np.ndarray] = None
    sense: int = 1
    trim: Any = field(default=None, compare=False, repr=False)
    _homogeneous: np.ndarray = field(init=False, repr=False, compare=False)
    _pieces: Tuple["_Piece", ...] = field(init=False, repr=False, compare=False)
    _polynomials: PolynomialPatches = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        cp = np.asarray(self.control_points, dtype=float)
        if cp.ndim != 3 or cp.shape[2] != 3:
            raise SurfaceError(f"B-spline control points must have shape (nu, nv, 3), got {cp.shape}")
        ku = np.asarray(self.knots_u, dtype=float)
        kv = np.asarray(self.knots_v, dtype=float)
        _check_knots(ku, int(self.degree_u), cp.shape[0], "u")
        _check_knots(kv, int(self.degree_v), cp.shape[1], "v")
        if self.weights is None:
            w = np.ones(cp.shape[:2])
        else:
            w = np.asarray(self.weights, dtype=float)
            if w.shape != cp.shape[:2] or np.any(w <= 0.0) or not np.all(np.isfinite(w)):
                raise SurfaceError(f"B-spline weights must be positive with shape {cp.shape[:2]}")
        object.__setattr__(self, "control_points", cp)
        object.__setattr__(self, "knots_u", ku)
        object.__setattr__(self, "knots_v", kv)
        object.__setattr__(self, "_homogeneous", np.concatenate([cp * w[..., None], w[..., None]], axis=2))
        object.__setattr__(self, "_polynomials", PolynomialPatches(cp, ku, kv, int(self.degree_u), int(self.degree_v),
                                                                   None if self.weights is None else w))
        cuts_u = _crease_cuts(ku, int(self.degree_u))
        cuts_v = _crease_cuts(kv, int(self.degree_v))
        pieces = () if len(cuts_u) == 2 and len(cuts_v) == 2 else tuple(
            _Piece(self, (a, b, c, d)) for a, b in zip(cuts_u, cuts_u[1:]) for c, d in zip(cuts_v, cuts_v[1:]))
        object.__setattr__(self, "_pieces", pieces)

    @staticmethod
    def bezier(control_points: ArrayLike, weights: Optional[ArrayLike] = None) -> "BSplineSurface":
        """A tensor-product Bézier patch on [0, 1]², degrees (nu − 1, nv − 1)."""
        cp = np.asarray(control_points, dtype=float)
        pu, pv = cp.shape[0] - 1, cp.shape[1] - 1
        ku = np.r_[np.zeros(pu + 1), np.ones(pu + 1)]
        kv = np.r_[np.zeros(pv + 1), np.ones(pv + 1)]
        return BSplineSurface(cp, ku, kv, pu, pv, None if weights is None else np.asarray(weights, float))

    @property
    def domain(self) -> Domain:
        pu, pv = self.degree_u, self.degree_v
        return (float(self.knots_u[pu]), float(self.knots_u[-pu - 1]),
                float(self.knots_v[pv]), float(self.knots_v[-pv - 1]))

    def _derivatives(self, u: np.ndarray, v: np.ndarray) -> SurfaceDerivatives:
        return self._derivatives_on_spans(u, v, None, None)

    def _evaluate_point(self, u: float, v: float) -> SurfaceDerivatives:
        return SurfaceDerivatives(*self._polynomials.point_derivatives(u, v))

    def _evaluate_point_floats(self, u: float, v: float) -> PointFloats:
        return self._polynomials.point_derivative_floats(u, v)

    def _foot_and_normal(self, point: Vec3, guess: Tuple[float, float],
                         extend: bool = False) -> Tuple[Tuple[float, float], Vec3, Vec3]:
        """:meth:`project` from ``guess`` and the normal there, in floats: with ``extend``
        Newton on the natural extension when it converges (as :meth:`project` takes
        it), else :meth:`project` itself."""
        if extend:
            result = _newton_from(self, np.array(point), guess[0], guess[1], extend=True)
            if result is not None:
                u, v = result
                return (u, v), self._point_derivative_floats(u, v)[0], self._normal_floats(u, v)
        return super()._foot_and_normal(point, guess, extend)

    def _derivatives_on_spans(self, u: np.ndarray, v: np.ndarray, spans_u: Optional[Tuple[int, int]],
                              spans_v: Optional[Tuple[int, int]]) -> SurfaceDerivatives:
        """Point and partials with the knot spans limited to ``spans_u`` × ``spans_v``
        (None: the whole domain), as :func:`basis_derivatives` takes them."""
        shape, uf, vf = flat_parameters(u, v)
        pu, pv = self.degree_u, self.degree_v
        span_u, nu = basis_derivatives(self.knots_u, pu, uf, 2, spans_u)
        span_v, nv = basis_derivatives(self.knots_v, pv, vf, 2, spans_v)
        iu = span_u[:, None] - pu + np.arange(pu + 1)
        iv = span_v[:, None] - pv + np.arange(pv + 1)
        local = self._homogeneous[iu[:, :, None], iv[:, None, :]]  # (m, pu+1, pv+1, 4)
        # h[m, k, l] = Σ_a Σ_b nu[m, k, a] nv[m, l, b] local[m, a, b]: two batched matrix
        # products (a three-operand einsum is some twenty times slower)
        along_u = np.matmul(nu, local.reshape(uf.size, pu + 1, -1)).reshape(uf.size, 3, pv + 1, 4)
        h = np.matmul(nv[:, None], along_u)  # (m, 3, 3, 4) homogeneous partials
        out = shape + (3,)
        return SurfaceDerivatives(*(x.reshape(out) for x in rational_partials(h)))

    def _grid_parameters(self, n: int) -> Tuple[np.ndarray, np.ndarray]:
        umin, umax, vmin, vmax = self.domain
        return span_samples(self.knots_u, umin, umax, n), span_samples(self.knots_v, vmin, vmax, n)

    def project(self, point: ArrayLike, guess: Optional[ArrayLike] = None, extend: bool = False) -> Projection:
        """The closest point; Newton runs on each smooth piece between C0 knots (creases).

        Each piece is evaluated as its own polynomial surface, with one-sided derivatives
        at its edges, so Newton and its bound test see that piece; the nearest of the
        pieces' closest points is the closest point.  Pieces are tried nearest control
        box first, and one whose box is no nearer than the best foot so far is skipped
        (a piece lies in the hull of its control points).  ``extend=True`` with a guess
        projects on the natural extension (see :func:`.base.newton_project`), without
        splitting at creases.
        """
        point = np.asarray(point, dtype=float)
        pieces = self._pieces
        if not pieces or (extend and guess is not None):
            return newton_project(self, point, guess, extend)
        if guess is not None:
            g = np.asarray(guess, dtype=float)
            home = [p for p in pieces if p.bounds[0] <= g[0] <= p.bounds[1] and p.bounds[2] <= g[1] <= p.bounds[3]]
            if home:
                local = newton_project(home[0], point, guess)
                if not any(np.isclose(local.uv[0], home[0].bounds[:2])) and \
                        not any(np.isclose(local.uv[1], home[0].bounds[2:])):
                    return local  # an interior critical point of the guess's piece
        best: Optional[Projection] = None
        for box_distance, piece in sorted(((p.box_distance(point), p) for p in pieces), key=lambda bp: bp[0]):
            if best is not None and box_distance >= best.distance:
                break
            candidate = newton_project(piece, point)
            if best is None or candidate.distance < best.distance:
                best = candidate
        return best


def span_samples(knots: np.ndarray, lo: float, hi: float, n: int, per_span: int = 4) -> np.ndarray:
    """Parameters on [lo, hi]: ``n`` uniform ones and ``per_span`` intervals of every knot span
    in it, so that a short span (where the surface may turn fast) is sampled too; sorted."""
    inner = np.unique(knots[(knots > lo) & (knots < hi)])
    ends = np.r_[lo, inner, hi]
    in_spans = np.linspace(ends[:-1], ends[1:], per_span + 1).ravel()
    return np.unique(np.r_[np.linspace(lo, hi, n), in_spans])


def _crease_cuts(knots: np.ndarray, degree: int) -> List[float]:
    """Domain ends and the interior knots of multiplicity ≥ degree (where the surface is only C0)."""
    values, counts = np.unique(knots[degree + 1:-degree - 1], return_counts=True)
    return [float(knots[degree])] + [float(x) for x in values[counts >= degree]] + [float(knots[-degree - 1])]


@dataclass(frozen=True)
class _Piece(SurfaceBase):
    """A B-spline surface restricted to one smooth sub-rectangle (for projection only).

    Evaluated on its own knot spans only: on its edges it gives the one-sided
    derivatives of its side of a crease, and past them its polynomial extension.
    """

    surface: BSplineSurface
    bounds: Domain
    sense: int = 1
    _spans: Tuple[Tuple[int, int], Tuple[int, int]] = field(init=False, repr=False, compare=False)
    _polynomial_ranges: Tuple[Tuple[int, int], Tuple[int, int]] = field(init=False, repr=False, compare=False)
    _box: Tuple[np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        s = self.surface
        umin, umax, vmin, vmax = self.bounds
        (first_u, last_u), (first_v, last_v) = spans = (piece_spans(s.knots_u, s.degree_u, umin, umax),
                                                        piece_spans(s.knots_v, s.degree_v, vmin, vmax))
        net = s.control_points[first_u - s.degree_u:last_u + 1, first_v - s.degree_v:last_v + 1].reshape(-1, 3)
        object.__setattr__(self, "_spans", spans)
        # the patches that start at the first and last knot span's first knots
        object.__setattr__(self, "_polynomial_ranges", tuple(
            (s._polynomials.patch_of(k, float(knots[first])), s._polynomials.patch_of(k, float(knots[last])))
            for k, (knots, (first, last)) in enumerate(((s.knots_u, spans[0]), (s.knots_v, spans[1])))))
        object.__setattr__(self, "_box", (net.min(axis=0), net.max(axis=0)))

    def box_distance(self, point: np.ndarray) -> float:
        """The distance from ``point`` to the bounding box of the piece's control points,
        a lower bound of its distance to the piece (positive weights keep it in their hull)."""
        lo, hi = self._box
        return float(np.linalg.norm(np.maximum(lo - point, 0.0) + np.maximum(point - hi, 0.0)))

    @property
    def domain(self) -> Domain:
        return self.bounds

    def _grid_parameters(self, n: int) -> Tuple[np.ndarray, np.ndarray]:
        umin, umax, vmin, vmax = self.bounds
        s = self.surface
        return span_samples(s.knots_u, umin, umax, n), span_samples(s.knots_v, vmin, vmax, n)

    def _derivatives(self, u: np.ndarray, v: np.ndarray) -> SurfaceDerivatives:
        return self.surface._derivatives_on_spans(u, v, *self._spans)

    def _evaluate_point(self, u: float, v: float) -> SurfaceDerivatives:
        return SurfaceDerivatives(*self.surface._polynomials.point_derivatives(u, v, *self._polynomial_ranges))

    def _evaluate_point_floats(self, u: float, v: float) -> PointFloats:
        return self.surface._polynomials.point_derivative_floats(u, v, *self._polynomial_ranges)


def bezier_surface(control_points: ArrayLike, weights: Optional[ArrayLike] = None) -> BSplineSurface:
    """A tensor-product Bézier patch on [0, 1]² from its control net, shape (nu, nv, 3)."""
    return BSplineSurface.bezier(control_points, weights)


