"""Simultaneous B-spline fit of the centre curve and the two linkage curves (Sect. 6).

Each exact spine state X_i = (S_i, s_i, t_i, u_i, v_i, r_i, θ_i) gives one 7-D data
point (O_i, s_i, t_i, u_i, v_i): the centre O_i of its contributing circle (Sect. 6.1)
and its two foot parameters.  All seven coordinates are fitted as one B-spline curve
of the parameter β ∈ [0, 1] (Sect. 6.2), so that O(β), l_P(β) = (s, t)(β) and
l_Q(β) = (u, v)(β) keep the point correspondence of the spine:

1. chord-length parameters β_i, the chords measured between the data points as the
   geometry they stand for, (O_i, P(s_i, t_i), Q(u_i, v_i)) in R^9, model units (a
   chord of the parameter-space coordinates would mix units; a chord of the spine
   points alone under-weights where the ball turns fast and its feet sweep far);
2. open uniform knots (periodic uniform knots for a closed spine: no seam), except
   where a foot crosses a knot line of its surface across which the surface is less
   than C3 (a knot of multiplicity ≥ degree − 2): the ball's centre, an offset of the
   surface, is only C1 there, and uniform knots would converge as h² instead of h⁴.
   Those crossings are found exactly (the refinement oracle in the hyperplane of the
   crossed parameter), join the data with their parameter held fixed, and carry a
   double knot (C1; triple, C0, where the surface is only C1, or where a spherical
   centre moves off the spine point because the radius changes); the knots between
   them stay uniform piece by piece (:func:`breakpoint_knots`);
3. least squares for the control points (fewer control points than data points);
4. the parameters corrected by Newton's method as Plass and Stone (1983) do: every
   data point is projected onto the current curve and the curve is fitted again;
5. the number of control points found by bisection (binary search) so that the
   error stays within the tolerance, to within 5 % of the smallest count that does
   (``_COUNT_SLACK``).

The error is measured in model units, through the surfaces: at the parameter β_i
where a data point projects, |O(β_i) − O_i|, |P(l_P(β_i)) − P(s_i, t_i)| and
|Q(l_Q(β_i)) − Q(u_i, v_i)|.  It is measured not only at the data points but also at
exact spine points half way between them, obtained from the refinement oracle
:func:`cq_vrfillet.march.refine_to_spine` (a Hermite prediction in R^9, refined);
where the curve misses one of those by more than the tolerance, the point joins the
data and the fit is repeated (the paper leaves the data density open).  The sampled
error is held to 0.8 tol, a margin for the error between the samples.

Closed spines on periodic surfaces: the march unwraps a periodic foot parameter along
the spine, so around a closed loop it grows by a whole number of periods (2π for the
foot angle on a cylinder).  That column is fitted as a periodic spline plus a linear
term: x(β) = p(β) + J β with p periodic (period 1 in β) and J the number of periods
times the period (:attr:`FittedCurve.drift`).  Hence ``linkage_q(1.0) ==
linkage_q(0.0) + (J_u, J_v)`` and every derivative agrees at β = 0 and β = 1, so the
linkage curve on the surface, Q(l_Q(β)), is C2 across the seam.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike
from scipy import sparse
from scipy.interpolate import BSpline
from scipy.linalg import cho_solve_banded, cholesky_banded
from scipy.sparse import linalg as sparse_linalg

from .errors import FitError
from .laws import RadiusLaw
from .hdtrace import newton_to_spine_batch
from .march import refine_to_spine
from .spine import Spine, spine_system_batch, spine_tangents_batch
from .surfaces.base import Surface, wrap_near

log = logging.getLogger("cq_vrfillet")

FloatArray = np.ndarray

DEGREE = 3
KINDS = ("spherical", "circular")
# Columns of the 7-D data point.
CENTRE, FOOT_P, FOOT_Q = slice(0, 3), slice(3, 5), slice(5, 7)

# Budgets (bounded work everywhere).
_PROJECTION_ITERATIONS = 12
_DENSIFY_ROUNDS = 14
_CORRECTION_GAIN = 0.02  # a Plass–Stone round that lowers the worst error by less ends the rounds
_CAP_FRACTION = 0.6  # knot spans (1/m) at least 1/_CAP_FRACTION data intervals wide
# The sampled error (data and check points) is held to this fraction of tol, so that the
# error between samples, which the samples only bound to second order, stays within tol.
_SAMPLED_FRACTION = 0.8
_GROWTH = 1.5  # how fast the control-point cap grows at least between densification rounds
# ... and at most: the count where a cubic's error, ∝ count^-4, meets the target from the
# round's, with a margin (Sect. 6.2's bisection then searches below it)
_JUMP, _JUMP_MARGIN = 4.0, 1.1
# Sect. 6.2's bisection of the count ends within this fraction above the smallest passing one
_COUNT_SLACK = 0.05
# A base surface less than C^_SMOOTH across a knot line makes the spine less than C2
# where a foot crosses it: a fit knot goes there (see knot_lines).
_SMOOTH = 3
_SAME_POINT = 1e-9  # fractions of a chord this close to a record are that record
_RADIUS_RATE = 1e-9  # |r dr/ds| above which a spherical centre kinks at a crossing
_MERGE_BETA = 1e-6  # breaks this close in β make one knot
_CSR_ROWS = 300  # data points from which the least squares' products with B go through scipy's CSR


# -- the curve -------------------------------------------------------------------------
@dataclass(frozen=True)
class FittedCurve:
    """A B-spline curve x(β) in R^d, β ∈ [0, 1], open or periodic.

    Attributes:
        degree: the polynomial degree k (3 unless told).
        knots: the full knot vector.  Open: length m + k + 1, clamped at 0 and 1.
            Periodic: the knot vector scipy's ``BSpline(..., extrapolate="periodic")``
            uses, length m + 2k + 1, t[k] = 0 and t[m+k] = 1, periodically extended
            (t[i + m] = t[i] + 1).  Uniform (spacing 1/m) unless the spine crosses knot
            lines (:func:`breakpoint_knots`).
        control_points: shape (m, d); for a periodic curve the m distinct control
            points (scipy's coefficients repeat the first k at the end).
        periodic: whether the curve is periodic in β with period 1.
        drift: shape (d,); a linear term added to the spline, x(β) = p(β) + drift · β.
            Zero for open curves; for a closed spine, the whole periods a periodic
            surface parameter gains around the loop (see the module docstring).
        scipy_spline: the ``scipy.interpolate.BSpline`` of p(β) (handles wrap-around).
    """

    degree: int
    knots: FloatArray
    control_points: FloatArray
    periodic: bool
    drift: Optional[FloatArray] = None
    scipy_spline: BSpline = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        k = int(self.degree)
        if k < 1:
            raise ValueError(f"degree must be at least 1, got {self.degree}")
        knots = np.array(self.knots, dtype=float)
        cps = np.array(self.control_points, dtype=float)
        if cps.ndim != 2:
            raise ValueError(f"control_points must have shape (m, d), got {cps.shape}")
        m, d = cps.shape
        if knots.ndim != 1 or np.any(np.diff(knots) < 0.0):
            raise ValueError("knots must be a 1-D array in non-decreasing order")
        expected = m + 2 * k + 1 if self.periodic else m + k + 1
        if knots.size != expected:
            raise ValueError(f"{'periodic' if self.periodic else 'open'} curve with {m} control points and degree "
                             f"{k} needs {expected} knots, got {knots.size}")
        if m < k + 1:
            raise ValueError(f"a degree-{k} curve needs at least {k + 1} control points, got {m}")
        if not np.all(np.isfinite(knots)) or not knots[k] < knots[knots.size - k - 1]:
            raise ValueError("knots must be finite and leave a parameter interval between t[k] and t[-k-1]")
        drift = np.zeros(d) if self.drift is None else np.array(self.drift, dtype=float).reshape(d)
        for name, arr in (("knots", knots), ("control_points", cps), ("drift", drift)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "degree", k)
        # the checks above are those of scipy's constructor: construct_fast skips repeating them
        if self.periodic:
            coefficients = np.vstack([cps, cps[:k]])
            spline = BSpline.construct_fast(knots, coefficients, k, extrapolate="periodic")
        else:
            spline = BSpline.construct_fast(knots, cps, k, extrapolate=True)
        object.__setattr__(self, "scipy_spline", spline)

    @property
    def dimension(self) -> int:
        return int(self.control_points.shape[1])

    def __call__(self, beta: ArrayLike, nu: int = 0) -> FloatArray:
        """Values (nu = 0) or nu-th derivatives with respect to β, shape (n, d).

        Args:
            beta: parameters, a scalar or shape (n,).  Periodic curves accept any β
                (β + 1 gives the same point plus ``drift``); open curves are meant
                for [0, 1] and extrapolate their end polynomials outside it.
            nu: the order of the derivative, 0 ≤ nu.
        """
        b = np.atleast_1d(np.asarray(beta, dtype=float)).ravel()
        out = np.asarray(self.scipy_spline(b, nu), dtype=float).reshape(b.size, self.dimension)
        if nu == 0:
            out = out + b[:, None] * self.drift[None, :]
        elif nu == 1:
            out = out + self.drift[None, :]
        return out

    def values_and_slopes(self, beta: FloatArray) -> Tuple[FloatArray, FloatArray]:
        """x(β) and x'(β), each shape (n, d), at parameters already a 1-D float array:
        ``self(beta)`` and ``self(beta, 1)`` without their conversions (a trusted fast
        path for the projection, which asks for both at every iteration)."""
        values = self.scipy_spline(beta)
        slopes = self.scipy_spline(beta, 1)
        if self.periodic:  # an open curve's drift is zero
            values += beta[:, None] * self.drift[None, :]
            slopes += self.drift[None, :]
        return values, slopes


def open_uniform_knots(count: int, degree: int = DEGREE) -> FloatArray:
    """The open uniform (clamped) knot vector on [0, 1] for ``count`` control points, shape (count + degree + 1,)."""
    return np.concatenate([np.zeros(degree), np.linspace(0.0, 1.0, count - degree + 1), np.ones(degree)])


def periodic_uniform_knots(count: int, degree: int = DEGREE) -> FloatArray:
    """scipy's periodic knot vector for ``count`` distinct control points, period 1, shape (count + 2 degree + 1,)."""
    return np.arange(-degree, count + degree + 1, dtype=float) / count


def breakpoint_knots(count: int, breaks: ArrayLike, multiplicities: ArrayLike, periodic: bool,
                     degree: int = DEGREE) -> FloatArray:
    """The knot vector of ``count`` control points with given knots at ``breaks`` and uniform ones between.

    Each break β_j is a knot of multiplicity μ_j (the curve is C^(degree − μ_j) there);
    the pieces between breaks (and the ends, or the seam β = 0 of a periodic curve) share
    the remaining knot spans, each piece uniform inside, by repeatedly giving one more
    span to the piece whose spans are widest: one more control point never takes a span
    from a piece.

    Args:
        count: the number of (distinct) control points m.
        breaks: β_j, shape (K,), increasing, in (0, 1) (periodic: in [0, 1)).
        multiplicities: μ_j, shape (K,), 1 ≤ μ_j ≤ degree.
        periodic: scipy's periodic layout (length m + 2 degree + 1, t[degree] = 0,
            t[m + degree] = 1), else clamped at 0 and 1 (length m + degree + 1).

    Returns:
        The full knot vector; without breaks :func:`open_uniform_knots` or
        :func:`periodic_uniform_knots`.

    Raises:
        ValueError: ``count`` is below :func:`minimum_count` or the breaks are not
            increasing inside the interval.
    """
    breaks = np.asarray(breaks, dtype=float).reshape(-1)
    mult = np.asarray(multiplicities, dtype=int).reshape(-1)
    if breaks.size == 0:
        return periodic_uniform_knots(count, degree) if periodic else open_uniform_knots(count, degree)
    if mult.shape != breaks.shape or np.any(mult < 1) or np.any(mult > degree):
        raise ValueError(f"multiplicities must be one in 1..{degree} per break, got {mult.tolist()}")
    low_ok = breaks[0] >= 0.0 if periodic else breaks[0] > 0.0
    if not (low_ok and breaks[-1] < 1.0 and np.all(np.diff(breaks) > 0.0)):
        raise ValueError(f"breaks must increase inside (0, 1), got {breaks.tolist()}")
    if count < minimum_count(mult, periodic, degree):
        raise ValueError(f"{count} control points are too few for {breaks.size} breaks "
                         f"(at least {minimum_count(mult, periodic, degree)})")
    at_seam = bool(periodic and breaks[0] == 0.0)
    seam_mult = int(mult[0]) if at_seam else 1
    inner, inner_mult = (breaks[1:], mult[1:]) if at_seam else (breaks, mult)
    bounds = np.concatenate([[0.0], inner, [1.0]])
    lengths = np.diff(bounds)
    if periodic:
        spans = count - (seam_mult - 1) - int(np.sum(inner_mult - 1))
    else:
        spans = count - degree - int(np.sum(inner_mult - 1))
    pieces = np.ones(lengths.size, dtype=int)
    for _ in range(spans - lengths.size):  # the widest spans split first
        pieces[int(np.argmax(lengths / pieces))] += 1
    inside: List[float] = []  # knots in (0, 1) with their multiplicity
    for j, (lo, hi) in enumerate(zip(bounds[:-1], bounds[1:])):
        inside.extend(np.linspace(lo, hi, pieces[j] + 1)[1:-1].tolist())
        if j < inner.size:
            inside.extend([float(inner[j])] * int(inner_mult[j]))
    if not periodic:
        return np.concatenate([np.zeros(degree + 1), inside, np.ones(degree + 1)])
    circle = np.concatenate([np.zeros(seam_mult), inside])  # the m knots of [0, 1)
    m = circle.size
    return np.concatenate([circle[m - degree:] - 1.0, circle, circle[:degree + 1] + 1.0])


def minimum_count(multiplicities: ArrayLike, periodic: bool, degree: int = DEGREE) -> int:
    """The fewest control points :func:`breakpoint_knots` takes for breaks of these multiplicities.

    One knot span per piece: open, degree + (K + 1) + Σ(μ_j − 1); periodic, (K + 1) +
    Σ(μ_j − 1) (one piece fewer if a break is at the seam, so this bounds it from above),
    and never below degree + 1.
    """
    mult = np.asarray(multiplicities, dtype=int).reshape(-1)
    extra = int(np.sum(mult - 1)) + mult.size + 1
    return max(degree + 1, extra + (0 if periodic else degree))


def _collocation(beta: FloatArray, count: int, degree: int, periodic: bool,
                 knots: Optional[FloatArray] = None) -> Tuple[FloatArray, FloatArray, FloatArray]:
    """The nonzero basis values at β: row i holds ``values[i]`` (shape (n, degree + 1)) in
    the consecutive columns ``first[i] + p`` (modulo ``count`` when periodic), and the knot
    vector; ``knots`` the full knot vector (:func:`breakpoint_knots`), uniform when None."""
    if periodic:
        knots = periodic_uniform_knots(count, degree) if knots is None else knots
        x = np.clip(np.mod(beta, 1.0), 0.0, 1.0)
    else:
        knots = open_uniform_knots(count, degree) if knots is None else knots
        x = np.clip(beta, 0.0, 1.0)
    values, first = _basis_rows(x, knots, degree)
    return values, first, knots


def _basis_rows(x: FloatArray, knots: FloatArray, degree: int) -> Tuple[FloatArray, FloatArray]:
    """The degree + 1 nonzero B-spline basis values at each x, shape (n, degree + 1), and
    the index of the first of them, shape (n,): the rows of scipy's
    ``BSpline.design_matrix(x, knots, degree)`` without building its sparse matrix.

    The knot span t[j] ≤ x < t[j + 1] (the last nonempty one at the right end), then the
    Cox–de Boor triangle on all x at once (de Boor's BSPLVB, the recurrence scipy's
    evaluator uses).  Every denominator spans the nonempty knot span, so none is zero.
    """
    n = x.size
    last = knots.size - degree - 2  # the last span with a basis function
    span = np.clip(np.searchsorted(knots, x, side="right") - 1, degree, last)
    basis = np.zeros((degree + 1, n))
    basis[0] = 1.0
    left = np.empty((degree + 1, n))
    right = np.empty((degree + 1, n))
    for j in range(1, degree + 1):
        left[j] = x - knots[span + 1 - j]
        right[j] = knots[span + j] - x
        saved = np.zeros(n)
        for r in range(j):
            term = basis[r] / (right[r + 1] + left[j - r])
            basis[r] = saved + right[r + 1] * term
            saved = left[j - r] * term
        basis[j] = saved
    return np.ascontiguousarray(basis.T), span - degree


def _design_matrix(values: FloatArray, first: FloatArray, count: int, periodic: bool):
    """The collocation matrix of :func:`_collocation`'s rows, sparse CSR of shape (n, count)
    (a periodic curve's repeated coefficients are the first ones: their columns fold back)."""
    n, k1 = values.shape
    columns = first[:, None] + np.arange(k1)
    if periodic:
        columns = columns % count
    rows = np.repeat(np.arange(n), k1)
    return sparse.csr_matrix((values.ravel(), (rows, columns.ravel())), shape=(n, count))


def least_squares_curve(data: ArrayLike, beta: ArrayLike, count: int, periodic: bool,
                        drift: Optional[ArrayLike] = None, degree: int = DEGREE,
                        knots: Optional[ArrayLike] = None) -> FittedCurve:
    """The least-squares B-spline with ``count`` control points (Sect. 6.2), uniform knots unless given.

    Args:
        data: data points, shape (n, d).
        beta: their parameters, shape (n,); periodic fits take them modulo 1.
        count: the number of (distinct) control points m, degree < m.
        periodic: a closed curve on periodic uniform knots, else open uniform knots.
        drift: shape (d,); the linear term J of x(β) = p(β) + J β (periodic only).
        knots: the full knot vector for ``count`` control points, e.g. from
            :func:`breakpoint_knots`; None: open or periodic uniform knots.

    Returns:
        The fitted curve.
    """
    data = np.asarray(data, dtype=float)
    beta = np.asarray(beta, dtype=float)
    drift_arr = np.zeros(data.shape[1]) if drift is None else np.asarray(drift, dtype=float)
    values, first, knots = _collocation(beta, count, degree, periodic,
                                        None if knots is None else np.asarray(knots, dtype=float))
    target = data - beta[:, None] * drift_arr[None, :]
    banded = not periodic or count >= 2 * degree + 1
    control = _banded_least_squares(values, first, target, count, periodic) if banded else None
    if control is None:
        # Not positive definite numerically, or too few periodic control points for the
        # bands: the normal equations by sparse LU, one step of iterative refinement,
        # and least squares of the whole matrix if that is singular too.
        matrix = _design_matrix(values, first, count, periodic)
        normal = (matrix.T @ matrix).tocsc()
        try:
            factor = sparse_linalg.splu(normal)
            control = factor.solve(np.asarray(matrix.T @ target))
            control = control + factor.solve(np.asarray(matrix.T @ (target - matrix @ control)))
            if not np.all(np.isfinite(control)):
                raise RuntimeError("non-finite solution")
        except (RuntimeError, ValueError):  # singular: some knot span holds no data
            control, *_ = np.linalg.lstsq(matrix.toarray(), target, rcond=None)
    return FittedCurve(degree, knots, control, periodic, drift_arr if periodic else None)


def _normal_bands(values: FloatArray, first: FloatArray, count: int, periodic: bool) -> FloatArray:
    """The bands of N = BᵀB from the collocation rows, shape (degree + 1, count).

    Row i of B holds the degree + 1 basis values ``values[i]`` in the consecutive
    columns ``first[i] + p`` (taken modulo ``count`` when periodic), so N has bandwidth
    ``degree`` (cyclically when periodic): ``bands[d, j] = N[j − d, j]`` (row index
    modulo ``count``), each a sum over the rows.
    """
    k1 = values.shape[1]
    bands = np.empty((k1, count))
    for d in range(k1):
        products = values[:, :k1 - d] * values[:, d:]
        cols = first[:, None] + np.arange(d, k1)
        if periodic:
            cols = cols % count
        bands[d] = np.bincount(cols.ravel(), products.ravel(), minlength=count)
    return bands


def _banded_least_squares(values: FloatArray, first: FloatArray, target: FloatArray, count: int,
                          periodic: bool) -> Optional[FloatArray]:
    """Least squares on the banded normal equations, control points of shape (count, d).

    The open curve's N is banded: ``cholesky_banded``.  The periodic curve's is banded
    but for its corners (the last ``degree`` columns touch the first): its leading
    block A (count − degree unknowns) is banded and positive definite as N is, so the
    solve is A's banded Cholesky and the degree × degree Schur complement of the rest.
    Either way one step of iterative refinement on the least-squares residual follows,
    as for the sparse LU this replaces (the same solution to rounding, without the
    sparse products' set-up).  None when N is not numerically positive definite (a
    knot span without data): the caller solves as before.
    """
    n, dim = target.shape
    k1 = values.shape[1]
    degree = k1 - 1
    bands = _normal_bands(values, first, count, periodic)
    columns = first[:, None] + np.arange(k1)
    if periodic:
        columns = columns % count
    if n >= _CSR_ROWS:
        # B as CSR (k1 entries a row, in distinct columns: count ≥ 2 degree + 1 when
        # periodic); its transpose is the same arrays read as CSC.  Both products run in
        # scipy's loops, at twice numpy's speed once the constructors' cost is paid.
        matrix = sparse.csr_matrix((values.ravel(), columns.ravel(), np.arange(0, n * k1 + 1, k1)),
                                   shape=(n, count))
        transposed_product, product = matrix.T.__matmul__, matrix.__matmul__
    else:
        slots = (columns[:, :, None] * dim + np.arange(dim)).ravel()

        def transposed_product(y: FloatArray) -> FloatArray:  # Bᵀy, shape (count, dim)
            return np.bincount(slots, (values[:, :, None] * y[:, None, :]).ravel(),
                               minlength=count * dim).reshape(count, dim)

        def product(control: FloatArray) -> FloatArray:  # Bc, shape (n, dim)
            return np.einsum("ik,ikd->id", values, control[columns])

    try:
        if not periodic:
            factor = cholesky_banded(bands[::-1], lower=False, check_finite=False)

            def solve(rhs: FloatArray) -> FloatArray:
                return cho_solve_banded((factor, False), rhs, check_finite=False)
        else:
            solve = _cyclic_solver(bands, count, degree)
    except np.linalg.LinAlgError:
        return None
    control = solve(transposed_product(target))
    control = control + solve(transposed_product(target - product(control)))
    return control if np.all(np.isfinite(control)) else None


def _cyclic_solver(bands: FloatArray, count: int, degree: int):
    """A solver of N x = b for the cyclically banded positive definite N of
    :func:`_normal_bands` (count ≥ 2 degree + 1, so no two bands share an entry).

    N = [[A, B], [Bᵀ, C]] with A the leading count − degree unknowns: A is banded, B
    nonzero only in its first and last ``degree`` rows, and x_2 solves the Schur
    complement C − BᵀA⁻¹B.

    Raises:
        numpy.linalg.LinAlgError: A or the complement is not positive definite.
    """
    m, k = count, degree
    inner = m - k

    def entry(a: int, b: int) -> float:
        d = (b - a) % m
        if d <= k:
            return float(bands[d, b])
        d = (a - b) % m
        return float(bands[d, a]) if d <= k else 0.0

    upper = bands[::-1, :inner].copy()  # upper form of A: row k − d holds N[j − d, j]
    for d in range(1, k + 1):
        upper[k - d, :d] = 0.0  # the entries wrapping round the corner belong to B
    factor = cholesky_banded(upper, lower=False, check_finite=False)
    border = np.zeros((inner, k))
    for c in range(k):
        for a in list(range(k)) + list(range(inner - k, inner)):
            border[a, c] = entry(a, inner + c)
    corner = np.array([[entry(inner + r, inner + c) for c in range(k)] for r in range(k)])
    solved_border = cho_solve_banded((factor, False), border, check_finite=False)
    schur = corner - border.T @ solved_border
    np.linalg.cholesky(schur)  # raises where the complement is not positive definite
    # the degree × degree complement's inverse once, a product a solve (two solves of
    # its Cholesky factor cost more in numpy's call overhead than in arithmetic)
    schur_inverse = np.linalg.inv(schur)

    def solve(rhs: FloatArray) -> FloatArray:
        y = cho_solve_banded((factor, False), rhs[:inner], check_finite=False)
        x2 = schur_inverse @ (rhs[inner:] - border.T @ y)
        return np.vstack([y - solved_border @ x2, x2])

    return solve


# -- the fit of a spine ----------------------------------------------------------------
@dataclass(frozen=True)
class SpineFit:
    """The fitted centre and linkage curves of one spine (Sect. 6.2).

    Attributes:
        kind: "spherical" or "circular" (then the centre is the spine point, O = S).
        curve: the 7-D curve, columns O_x, O_y, O_z, s, t, u, v.
        params: β_i of the data points after the Plass–Stone correction, shape (n,).
        centre_error: worst |O(β) − O_exact| over data and check points, model units.
        linkage_error_p: worst |P(l_P(β)) − P(s, t)_exact|, model units.
        linkage_error_q: worst |Q(l_Q(β)) − Q(u, v)_exact|, model units.
        states: the exact spine states fitted (the march's samples plus the added
            oracle points), in order along the spine, shape (n, 9).
        tol: the tolerance the fit was made for, model units.
        checked: how many exact points the error was measured on (data and checks).
    """

    kind: str
    curve: FittedCurve
    params: FloatArray
    centre_error: float
    linkage_error_p: float
    linkage_error_q: float
    states: FloatArray = field(default_factory=lambda: np.zeros((0, 9)))
    tol: float = float("nan")
    checked: int = 0

    def __post_init__(self) -> None:
        for name in ("params", "states"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @property
    def control_point_count(self) -> int:
        return int(self.curve.control_points.shape[0])

    @property
    def closed(self) -> bool:
        return bool(self.curve.periodic)

    @property
    def breaks(self) -> FloatArray:
        """β of the fit's knots of multiplicity > 1, where the spine is only C1 (or C0),
        shape (K,): where a foot crosses a knot line of its surface (see :func:`knot_lines`)."""
        curve = self.curve
        k = curve.degree
        inside = curve.knots[k:-k] if curve.periodic else curve.knots[k + 1:-k - 1]
        values, counts = np.unique(inside, return_counts=True)
        keep = (counts > 1) & (values < 1.0) & ((values > 0.0) | curve.periodic)
        return values[keep]

    @property
    def error(self) -> float:
        """The worst of the three errors, model units."""
        return max(self.centre_error, self.linkage_error_p, self.linkage_error_q)

    def centre(self, beta: ArrayLike, nu: int = 0) -> FloatArray:
        """O(β) (or its nu-th derivative), shape (n, 3)."""
        return self.curve(beta, nu)[:, CENTRE]

    def linkage_p(self, beta: ArrayLike, nu: int = 0) -> FloatArray:
        """l_P(β) = (s(β), t(β)) in P's parameter plane, shape (n, 2)."""
        return self.curve(beta, nu)[:, FOOT_P]

    def linkage_q(self, beta: ArrayLike, nu: int = 0) -> FloatArray:
        """l_Q(β) = (u(β), v(β)) in Q's parameter plane, shape (n, 2)."""
        return self.curve(beta, nu)[:, FOOT_Q]


def _centres_of(points: FloatArray, foot_points_p: FloatArray, tangents: FloatArray, kind: str) -> FloatArray:
    """Sect. 6.1 on arrays: O = S + ((P − S)·T̂) T̂ (spherical) or O = S (circular), shape (n, 3)."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    points = np.asarray(points, dtype=float)
    if kind == "circular":
        return points.copy()
    unit = tangents / np.linalg.norm(tangents, axis=1, keepdims=True)
    along = np.einsum("ij,ij->i", foot_points_p - points, unit)
    return points + along[:, None] * unit


def contributing_centres(spine: Spine, P: Surface, kind: str) -> FloatArray:
    """The centres O_i of the contributing circles (Sect. 6.1), shape (n, 3).

    Args:
        spine: the spine samples.
        P: the first base surface (the one ``spine.foot_p`` lies on).
        kind: "spherical": the circle lies in the plane through the foot points normal
            to the spine tangent, O_i = S_i + ((P(s_i, t_i) − S_i) · T̂_i) T̂_i;
            "circular": the greatest circle of the ball, O_i = S_i.
    """
    return _centres_of(spine.points, P.value(spine.foot_p), spine.tangents, kind)


class _Pool:
    """Exact spine states in order along the spine: data points and check points.

    Every interval between consecutive data points holds at most one check point, the
    oracle point half way along it (Hermite prediction in R^9, refined).
    """

    def __init__(self, P: Surface, Q: Surface, law: RadiusLaw, kind: str, closed: bool, refine_tol: float) -> None:
        self.P, self.Q, self.law, self.kind, self.closed, self.refine_tol = P, Q, law, kind, closed, refine_tol
        self.states: List[FloatArray] = []
        self.tangents: List[FloatArray] = []
        self.is_data: List[bool] = []
        self.multiplicity: List[int] = []  # > 0: a data point on a knot line, a fit knot there
        periods = list(P.periods) + list(Q.periods)
        self.periods: List[Optional[float]] = periods
        self.oracle_calls = 0
        # the states' geometry (states, data points, targets) as arrays, with the count of
        # additions it was computed at: only add() changes the states, and the fit asks for
        # the arrays again after each promotion (a change of is_data alone); add_checks
        # puts its new rows in when the arrays were current
        self._additions = 0
        self._geometry: Optional[Tuple[int, FloatArray, FloatArray, FloatArray]] = None

    def add(self, state: FloatArray, tangent: FloatArray, is_data: bool, at: Optional[int] = None,
            multiplicity: int = 0) -> None:
        at = len(self.states) if at is None else at
        self.states.insert(at, state)
        self.tangents.insert(at, tangent)
        self.is_data.insert(at, is_data)
        self.multiplicity.insert(at, multiplicity)
        self._additions += 1

    def drift(self) -> FloatArray:
        """Whole periods gained by each column around a closed spine, shape (7,)."""
        drift = np.zeros(7)
        if not self.closed:
            return drift
        first = next(s for s, d in zip(self.states, self.is_data) if d)
        last = next(s for s, d in zip(reversed(self.states), reversed(self.is_data)) if d)
        for c, period in enumerate(self.periods):
            if period is not None:
                drift[3 + c] = period * round((last[3 + c] - first[3 + c]) / period)
        return drift

    def _predictions(self, starts: List[int], b_states: List[FloatArray],
                     b_tangents: List[FloatArray]) -> Tuple[FloatArray, FloatArray, FloatArray]:
        """The Hermite predictions half way from each state ``starts[j]`` to its following
        state, and the mean tangents there (the normals of their Newton hyperplanes),
        each shape (n, 9), and the chords between the spine points, shape (n, 3)."""
        xa = np.array([self.states[a] for a in starts])
        ta = np.array([self.tangents[a] for a in starts])
        xb, tb = np.array(b_states), np.array(b_tangents)
        chords = xb[:, :3] - xa[:, :3]
        h = np.linalg.norm(chords, axis=1)
        predicted = 0.5 * (xa + xb) + 0.125 * h[:, None] * (ta - tb)
        normals = ta + tb
        return predicted, normals / np.linalg.norm(normals, axis=1, keepdims=True), chords

    def midpoints(self, starts: List[int], b_states: List[FloatArray],
                  b_tangents: List[FloatArray]) -> List[Tuple[FloatArray, FloatArray]]:
        """The exact spine points half way along many intervals (the oracle): from state
        ``a`` to the following state ``b`` of each.

        The Hermite predictions are close, so Newton on eqs. 2–9 (all of them in one
        batched solve) lands in 2 to 3 quadratic steps, where the geometric refinement
        takes several linear rounds of projections; it remains the fallback for any
        prediction Newton does not bring in.
        """
        predicted, normals, chords = self._predictions(starts, b_states, b_tangents)
        exact, converged, jacobians = newton_to_spine_batch(self.P, self.Q, self.law, predicted, normals,
                                                            self.refine_tol, jacobians=True)
        refined = np.flatnonzero(~converged)
        for k in refined:
            exact[k], _ = refine_to_spine(self.P, self.Q, self.law, predicted[k], self.refine_tol)
        self.oracle_calls += len(starts)
        for c, period in enumerate(self.periods):  # keep the unwrapped branch of the prediction
            exact[:, 3 + c] = wrap_near(exact[:, 3 + c], predicted[:, 3 + c], period)
        if refined.size:  # Newton's last Jacobian serves the others (within a step below refine_tol)
            jacobians[refined] = spine_system_batch(self.P, self.Q, self.law, exact[refined])[1]
        tangents = spine_tangents_batch(jacobians, chords)
        return list(zip(exact, tangents))

    def _successor(self, i: int) -> Tuple[FloatArray, FloatArray]:
        """The state following record i (across the seam of a closed spine, unwrapped)."""
        if i + 1 < len(self.states):
            return self.states[i + 1], self.tangents[i + 1]
        shifted = self.states[0].copy()
        shifted[3:7] += self.drift()[3:7]
        return shifted, self.tangents[0]

    def insert_crossings(self, lines: List[Tuple[int, float, int]]) -> int:
        """Exact spine states where a foot crosses a knot line, added as data points.

        Each crossing between two consecutive records (across the seam of a closed
        spine too) is predicted by the cubic Hermite interpolant in R^9 at the linear
        fraction of the crossed column, and brought onto the spine by Newton on eqs. 2–9
        in the hyperplane where that column equals the knot: the exact crossing.  The
        record carries the fit knot's multiplicity (a crossing Newton does not bring in
        is left out, and that stretch of the spine is fitted on uniform knots).

        Args:
            lines: (column 3..6 of the state, raw parameter of the knot line, fit knot
                multiplicity), e.g. from :func:`knot_lines`.

        Returns:
            How many records were added.
        """
        count = len(self.states)
        intervals = count if self.closed else count - 1
        if not lines or intervals < 1:
            return 0
        following = [self._successor(i) for i in range(intervals)]
        xa, ta = np.array(self.states[:intervals]), np.array(self.tangents[:intervals])
        xb, tb = np.array([x for x, _ in following]), np.array([t for _, t in following])
        found = []  # (interval, column, knot value on the unwrapped branch, multiplicity)
        for column, value, multiplicity in lines:
            a, b = xa[:, column], xb[:, column]
            lo, hi = np.minimum(a, b), np.maximum(a, b)
            period = self.periods[column - 3]
            shifted = np.full(intervals, value) if period is None else value + period * np.floor((hi - value) / period)
            for i in np.flatnonzero((lo < shifted) & (shifted < hi)):
                found.append((int(i), column, float(shifted[i]), int(multiplicity)))
            # a record on the line (a march that starts on a knot line) is the crossing itself
            near = np.abs(wrap_near(a, value, period) - value) <= _SAME_POINT * max(1.0, abs(value))
            for i in np.flatnonzero(near):
                own = self._knot_multiplicity(int(multiplicity), self.states[i], self.tangents[i])
                self.multiplicity[i] = max(self.multiplicity[i], own)
        if not found:
            return 0
        index = np.array([f[0] for f in found])
        column = np.array([f[1] for f in found])
        value = np.array([f[2] for f in found])
        rows = np.arange(len(found))
        fraction = (value - xa[index, column]) / (xb[index, column] - xa[index, column])
        h = np.linalg.norm(xb[index, :3] - xa[index, :3], axis=1)[:, None]
        tau = fraction[:, None]
        predicted = ((2 * tau ** 3 - 3 * tau ** 2 + 1) * xa[index] + (tau ** 3 - 2 * tau ** 2 + tau) * h * ta[index]
                     + (3 * tau ** 2 - 2 * tau ** 3) * xb[index] + (tau ** 3 - tau ** 2) * h * tb[index])
        predicted[rows, column] = value
        normals = np.zeros_like(predicted)
        normals[rows, column] = 1.0
        exact, converged, jacobians = newton_to_spine_batch(self.P, self.Q, self.law, predicted, normals,
                                                            self.refine_tol, jacobians=True)
        for c, period in enumerate(self.periods):
            exact[:, 3 + c] = wrap_near(exact[:, 3 + c], predicted[:, 3 + c], period)
        chords = xb[index, :3] - xa[index, :3]
        along = np.einsum("ij,ij->i", exact[:, :3] - xa[index, :3], chords) / np.maximum(
            np.einsum("ij,ij->i", chords, chords), 1e-300)
        near = np.linalg.norm(exact[:, :3] - predicted[:, :3], axis=1) <= h[:, 0]
        good = converged & near & (along > 0.0) & (along < 1.0)
        for k in np.flatnonzero(~good):
            log.debug("fit: a foot's crossing of the knot line %.9g (state column %d) between records %d and %d "
                      "did not converge; fitted on uniform knots there", value[k], column[k], index[k], index[k] + 1)
        keep = np.flatnonzero(good)
        if keep.size == 0:
            return 0
        tangents = spine_tangents_batch(jacobians[keep], chords[keep])  # Newton's last (converged: within tol)
        added = 0
        # the last interval first, and inside one the farthest crossing first: the
        # records keep their order along the spine
        order = sorted(range(keep.size), key=lambda j: (index[keep[j]], along[keep[j]]), reverse=True)
        previous: Optional[Tuple[int, float]] = None
        for j in order:
            k = keep[j]
            i, sigma = int(index[k]), float(along[k])
            multiplicity = self._knot_multiplicity(int(found[k][3]), exact[k], tangents[j])
            if sigma <= _SAME_POINT or sigma >= 1.0 - _SAME_POINT:  # on a record already
                at = i if sigma <= _SAME_POINT else (i + 1) % count
                self.multiplicity[at] = max(self.multiplicity[at], multiplicity)
                continue
            if previous is not None and previous[0] == i and previous[1] - sigma <= _SAME_POINT:
                self.multiplicity[i + 1] = max(self.multiplicity[i + 1], multiplicity)  # two lines at one point
                continue
            self.add(exact[k], tangents[j], True, i + 1, multiplicity)
            previous = (i, sigma)
            added += 1
        return added

    def _knot_multiplicity(self, multiplicity: int, state: FloatArray, tangent: FloatArray) -> int:
        """The fit knot's multiplicity at a crossing, one more for a spherical fit where the
        radius changes along the spine: the centre O = S + ((P − S)·T̂) T̂ is offset from S
        by r dr/ds along T̂, so the jump of the curvature of S reaches O's first derivative."""
        if self.kind == "spherical" and abs(float(state[7]) * float(tangent[7])) > _RADIUS_RATE:
            return min(DEGREE, multiplicity + 1)
        return multiplicity

    def add_checks(self) -> None:
        """A check point in every interval between consecutive data points that has none."""
        is_data = np.array(self.is_data, dtype=bool)
        # data followed by data; the last record is followed across the seam when closed,
        # by nothing when open
        unchecked = is_data & np.append(is_data[1:], self.closed)
        starts = np.flatnonzero(unchecked).tolist()
        if not starts:
            return
        following = [self._successor(i) for i in starts]
        found = self.midpoints(starts, [s for s, _ in following], [t for _, t in following])
        current = self._geometry is not None and self._geometry[0] == self._additions
        for i, (mid, tangent) in zip(reversed(starts), reversed(found)):
            self.add(mid, tangent, False, i + 1)
        if current:  # the new rows' geometry only, put in after their starts
            rows = np.array([mid for mid, _ in found])
            new = (rows,) + self._rows_geometry(rows, np.array([tangent for _, tangent in found]))
            at = np.array(starts) + 1
            arrays = [np.insert(old, at, added, axis=0) for old, added in zip(self._geometry[1:], new)]
            for arr in arrays:
                arr.setflags(write=False)
            self._geometry = (self._additions, *arrays)

    def promote(self, data_indices: List[int]) -> None:
        """Make the check points after the given data points (data numbering) data points."""
        chosen = set(data_indices)
        positions = [i for i, is_data in enumerate(self.is_data) if is_data]
        for count, i in enumerate(positions):
            if count in chosen and i + 1 < len(self.states) and not self.is_data[i + 1]:
                self.is_data[i + 1] = True

    def arrays(self) -> Tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """(states (N, 9), 7-D data points (N, 7), geometric targets (N, 9), is_data (N,),
        fit knot multiplicity at each record (N,), 0 where it is no knot).  The first three
        are computed once per set of states, read-only."""
        if self._geometry is None or self._geometry[0] != self._additions:
            states = np.array(self.states)
            data, targets = self._rows_geometry(states, np.array(self.tangents))
            for arr in (states, data, targets):
                arr.setflags(write=False)
            self._geometry = (self._additions, states, data, targets)
        _, states, data, targets = self._geometry
        return states, data, targets, np.array(self.is_data), np.array(self.multiplicity, dtype=int)

    def _rows_geometry(self, states: FloatArray, tangents: FloatArray) -> Tuple[FloatArray, FloatArray]:
        """The 7-D data points (n, 7) and geometric targets (n, 9) of states (n, 9) with
        their R^9 tangents (n, 9), row by row (add_checks computes only its new rows)."""
        foot_p = self.P.value(states[:, 3:5])
        foot_q = self.Q.value(states[:, 5:7])
        centres = _centres_of(states[:, :3], foot_p, tangents[:, :3], self.kind)
        return np.column_stack([centres, states[:, 3:7]]), np.column_stack([centres, foot_p, foot_q])


# -- where the spine loses smoothness --------------------------------------------------
def knot_lines(surface: Surface) -> Tuple[List[Tuple[float, int]], List[Tuple[float, int]]]:
    """The interior knot lines of a surface across which it is less than C3, per direction.

    Where a foot point crosses such a line the ball centre, an offset of the surface,
    is one order less smooth still: across a C2 line (a knot of multiplicity ≥ degree
    − 2) the spine is only C1, and a cubic fit on uniform knots converges as h² there
    instead of h⁴.  Numpy B-splines give the lines from their knot vectors (a knot of
    multiplicity μ is C^(degree − μ)); OCCT-backed faces from the intervals of
    continuity of their untrimmed surface (B-splines, Béziers, extrusions and
    revolutions of B-spline curves, offsets); analytic surfaces have none.

    Returns:
        (u_lines, v_lines), each a list of (raw parameter, continuity c), 0 ≤ c ≤ 2,
        in increasing order.
    """
    if hasattr(surface, "knots_u") and hasattr(surface, "degree_u"):
        return (_bspline_lines(surface.knots_u, int(surface.degree_u)),
                _bspline_lines(surface.knots_v, int(surface.degree_v)))
    adaptor = getattr(surface, "adaptor", None)
    if adaptor is not None and hasattr(adaptor, "NbUIntervals"):
        return _occt_lines(adaptor)
    return [], []


def _bspline_lines(knots: ArrayLike, degree: int) -> List[Tuple[float, int]]:
    """Interior knots of multiplicity μ ≥ degree − 2, with their continuity degree − μ."""
    knots = np.asarray(knots, dtype=float)
    values, counts = np.unique(knots, return_counts=True)
    keep = (values > knots[degree]) & (values < knots[-degree - 1]) & (degree - counts < _SMOOTH)
    return [(float(x), max(0, degree - int(mu))) for x, mu in zip(values[keep], counts[keep])]


def _occt_lines(adaptor) -> Tuple[List[Tuple[float, int]], List[Tuple[float, int]]]:
    """Knot lines of an OCCT-backed face: the interval ends of C1, C2 and C3 continuity of
    its untrimmed surface (the march runs past the face's own bounds), and the seam of a
    periodic B-spline direction, which those intervals leave out.

    OCP is imported here only, and only for a surface that is OCCT-backed already.
    """
    from OCP.GeomAbs import GeomAbs_Shape
    from OCP.GeomAdaptor import GeomAdaptor_Surface
    from OCP.TColStd import TColStd_Array1OfReal

    untrimmed = GeomAdaptor_Surface(adaptor.Surface().Surface())
    orders = (GeomAbs_Shape.GeomAbs_C1, GeomAbs_Shape.GeomAbs_C2, GeomAbs_Shape.GeomAbs_C3)

    def direction(count, fill, seam: Optional[Tuple[float, int]]) -> List[Tuple[float, int]]:
        lines: List[Tuple[float, int]] = [] if seam is None or seam[1] >= _SMOOTH else [seam]
        for continuity, order in enumerate(orders):  # a break of C^(c+1) intervals is C^c at most
            n = int(count(order))
            ends = TColStd_Array1OfReal(1, n + 1)
            fill(ends, order)
            for i in range(2, n + 1):
                x = float(ends.Value(i))
                if not any(abs(x - known) <= 1e-12 * max(1.0, abs(x)) for known, _ in lines):
                    lines.append((x, continuity))
        return sorted(lines)

    seam_u, seam_v = _occt_seams(untrimmed)
    return (direction(untrimmed.NbUIntervals, untrimmed.UIntervals, seam_u),
            direction(untrimmed.NbVIntervals, untrimmed.VIntervals, seam_v))


def _occt_seams(surface) -> Tuple[Optional[Tuple[float, int]], Optional[Tuple[float, int]]]:
    """(parameter, continuity) of the seam of each periodic B-spline direction of an OCCT
    surface (a B-spline, or the extrusion or revolution of a periodic B-spline curve),
    None elsewhere.  A periodic interpolation (``GeomAPI_Interpolate``, CadQuery's
    ``spline(periodic=True)``) leaves a knot of multiplicity 2 there: C1 only."""
    from OCP.GeomAbs import GeomAbs_CurveType, GeomAbs_SurfaceType

    def of_curve(curve) -> Optional[Tuple[float, int]]:
        if not curve.IsPeriodic():
            return None
        first = curve.FirstUKnotIndex()
        return float(curve.Knot(first)), int(curve.Degree()) - int(curve.Multiplicity(first))

    kind = surface.GetType()
    if kind == GeomAbs_SurfaceType.GeomAbs_BSplineSurface:
        spline = surface.BSpline()
        seams: List[Optional[Tuple[float, int]]] = [None, None]
        if spline.IsUPeriodic():
            first = spline.FirstUKnotIndex()
            seams[0] = (float(spline.UKnot(first)), int(spline.UDegree()) - int(spline.UMultiplicity(first)))
        if spline.IsVPeriodic():
            first = spline.FirstVKnotIndex()
            seams[1] = (float(spline.VKnot(first)), int(spline.VDegree()) - int(spline.VMultiplicity(first)))
        return seams[0], seams[1]
    if kind in (GeomAbs_SurfaceType.GeomAbs_SurfaceOfExtrusion, GeomAbs_SurfaceType.GeomAbs_SurfaceOfRevolution):
        basis = surface.BasisCurve()
        if basis.GetType() != GeomAbs_CurveType.GeomAbs_BSplineCurve:
            return None, None
        seam = of_curve(basis.BSpline())
        # the basis curve runs along u on an extrusion, along v on a revolution
        return (seam, None) if kind == GeomAbs_SurfaceType.GeomAbs_SurfaceOfExtrusion else (None, seam)
    return None, None


def _crossing_lines(P: Surface, Q: Surface) -> List[Tuple[int, float, int]]:
    """The knot lines of both base surfaces as (state column, raw parameter, fit knot
    multiplicity): across a C^c line the spine is C^(c − 1), a cubic knot of
    multiplicity degree + 1 − c (2 for a C2 line), at most degree."""
    out: List[Tuple[int, float, int]] = []
    for first, surface in ((3, P), (5, Q)):
        for offset, lines in enumerate(knot_lines(surface)):
            out.extend((first + offset, x, min(DEGREE, DEGREE + 1 - c)) for x, c in lines)
    return out


def _geometry(curve: FittedCurve, beta: FloatArray, P: Surface, Q: Surface) -> Tuple[FloatArray, FloatArray]:
    """(O, P(l_P), Q(l_Q)) at β and its β-derivative, each shape (n, 9)."""
    values, slopes = curve.values_and_slopes(beta)
    dp = P.derivatives(values[:, FOOT_P])
    dq = Q.derivatives(values[:, FOOT_Q])
    geometry = np.empty((beta.size, 9))
    geometry[:, CENTRE] = values[:, CENTRE]
    geometry[:, 3:6] = dp.point
    geometry[:, 6:9] = dq.point
    d_geometry = np.empty((beta.size, 9))
    d_geometry[:, CENTRE] = slopes[:, CENTRE]
    d_geometry[:, 3:6] = dp.du * slopes[:, 3:4] + dp.dv * slopes[:, 4:5]
    d_geometry[:, 6:9] = dq.du * slopes[:, 5:6] + dq.dv * slopes[:, 6:7]
    return geometry, d_geometry


def project_onto_fit(curve: FittedCurve, beta: ArrayLike, targets: ArrayLike, P: Surface, Q: Surface,
                     max_step: float = 0.02) -> Tuple[FloatArray, FloatArray]:
    """Newton projection of exact points onto the fitted curves (Plass and Stone 1983).

    Minimises, for each point, |O(β) − O_i|² + |P(l_P(β)) − P_i|² + |Q(l_Q(β)) − Q_i|²
    over β by Gauss–Newton steps from the given β (the residual is tiny, so this is
    Newton's method to first order), a fixed number of iterations.

    Args:
        curve: the fitted 7-D curve.
        beta: starting parameters, shape (n,).
        targets: exact (O_i, P_i, Q_i), shape (n, 9), model units.
        P, Q: the base surfaces.
        max_step: the largest change of β in one iteration.

    Returns:
        The parameters, shape (n,), and the errors (|ΔO|, |ΔP|, |ΔQ|), shape (n, 3).
    """
    beta = np.array(beta, dtype=float)
    targets = np.asarray(targets, dtype=float)
    for _ in range(_PROJECTION_ITERATIONS):
        geometry, d_geometry = _geometry(curve, beta, P, Q)
        residual = geometry - targets
        step = -np.einsum("ij,ij->i", residual, d_geometry) / np.maximum(
            np.einsum("ij,ij->i", d_geometry, d_geometry), 1e-300)
        step = np.clip(step, -max_step, max_step)
        moved = beta + step
        if not curve.periodic:
            moved = np.clip(moved, 0.0, 1.0)
        # converged when no point moves any more (by less than 1e-15: round-off), and then
        # the residual just measured is the one at β; an end point pressed against β = 0
        # or 1 keeps asking for a step it cannot take, which is no reason to iterate on
        if float(np.max(np.abs(moved - beta), initial=0.0)) < 1e-15:
            break
        beta = moved
    else:  # out of iterations: the residual where the last step landed
        geometry, _ = _geometry(curve, beta, P, Q)
        residual = geometry - targets
    return beta, _triple_errors(residual)


def _triple_errors(residual: FloatArray) -> FloatArray:
    """(|ΔO|, |ΔP|, |ΔQ|) of residuals (n, 9) of the (O, P, Q) triples, shape (n, 3)."""
    blocks = residual.reshape(-1, 3, 3)
    return np.sqrt(np.einsum("ijk,ijk->ij", blocks, blocks))


def chord_length_params(points: ArrayLike, closed: bool) -> FloatArray:
    """β_i ∈ [0, 1] proportional to the chord length along the points, shape (n,).

    Args:
        points: shape (n, D), any dimension (fit_spine passes the (O, P, Q) triples, D = 9).
        closed: whether the polygon closes.

    A closed polygon includes its closing chord: β_0 = 0 and the last point gets a
    parameter below 1 (β = 1 is the first point again).
    """
    points = np.asarray(points, dtype=float)
    chords = np.linalg.norm(np.diff(points, axis=0), axis=1)
    if closed:
        chords = np.append(chords, np.linalg.norm(points[0] - points[-1]))
    total = float(chords.sum())
    if total <= 0.0:
        raise FitError("the spine has zero length: nothing to fit", 0.0, 0)
    return np.concatenate([[0.0], np.cumsum(chords)[: points.shape[0] - 1]]) / total


@dataclass
class _Attempt:
    curve: FittedCurve
    params: FloatArray
    errors: FloatArray  # (N, 3) over all pool points (data then checks, pool order)

    @property
    def worst(self) -> float:
        return float(self.errors.max(initial=0.0))


def _fit_count(count: int, data: FloatArray, targets: FloatArray, beta0: FloatArray, check_beta: FloatArray,
               check_targets: FloatArray, closed: bool, drift: FloatArray, P: Surface, Q: Surface,
               corrections: int, break_rows: FloatArray, break_multiplicities: FloatArray,
               start: Optional[FloatArray] = None) -> Tuple[FittedCurve, FloatArray, FloatArray, FloatArray]:
    """Least squares with ``count`` control points and Plass–Stone parameter correction.

    The data rows ``break_rows`` lie where the spine loses smoothness: the knot vector
    has knots of ``break_multiplicities`` at their parameters, which stay put through
    the correction rounds as the ends do.  The first round's parameters are ``start``
    (default ``beta0``, the chord lengths), with the ends and break rows at ``beta0``'s.

    Returns the best curve of the rounds, its data parameters, the errors at the data
    points (n, 3) and at the check points (n_c, 3).
    """
    beta = beta0 if start is None else _pinned(start, beta0, break_rows, closed)
    knots = breakpoint_knots(count, *_merged_breaks(beta0[break_rows], break_multiplicities), closed)
    best = None
    for round_ in range(corrections + 1):
        curve = least_squares_curve(data, beta, count, closed, drift, knots=knots)
        projected, errors = project_onto_fit(curve, beta, targets, P, Q)
        worst = float(errors.max(initial=0.0))
        if best is None or worst < best[0]:
            settled = best is not None and worst > (1.0 - _CORRECTION_GAIN) * best[0]
            best = (worst, curve, projected, errors)
            if settled:
                break  # the correction has done what it does (rounds after it gain a fraction of this)
        else:
            break  # the correction stopped helping
        if round_ < corrections:
            beta = _pinned(projected, beta0, break_rows, closed)
    _, curve, params, errors = best
    _, check_errors = project_onto_fit(curve, check_beta, check_targets, P, Q)
    return curve, params, errors, check_errors


def _pinned(beta: FloatArray, beta0: FloatArray, break_rows: FloatArray, closed: bool) -> FloatArray:
    """Data parameters with the first (and, when open, the last) at 0 (1) and the break
    rows at their chord-length parameters, where the knots are."""
    beta = beta.copy()
    beta[0] = 0.0
    if not closed:
        beta[-1] = 1.0
    beta[break_rows] = beta0[break_rows]
    return beta


def _power_law_count(low: int, low_error: float, high: int, high_error: float, target: float) -> Optional[int]:
    """The count between ``low`` (failing) and ``high`` (passing) where the power law
    error ∝ count^-k through both meets ``target``, rounded up and kept strictly inside
    the bracket; None when the errors give no decreasing law."""
    if not (math.isfinite(low_error) and low_error > high_error > 0.0 and target > 0.0):
        return None
    slope = (math.log(high_error) - math.log(low_error)) / (math.log(high) - math.log(low))
    count = math.exp(math.log(low) + (math.log(target) - math.log(low_error)) / slope)
    if not math.isfinite(count):
        return None
    return min(high - 1, max(low + 1, int(math.ceil(count))))


def _predicted_count(count: int, error: float, target: float) -> int:
    """The count at which the error of a fit of ``count`` control points, falling as the
    cubic's count^-(degree + 1), meets ``target``, times _JUMP_MARGIN; at most _JUMP
    times ``count`` (few control points are not yet in that law's range)."""
    if not (math.isfinite(error) and error > target > 0.0):
        return count
    predicted = count * (error / target) ** (1.0 / (DEGREE + 1)) * _JUMP_MARGIN
    return int(math.ceil(min(predicted, _JUMP * count)))


def _merged_breaks(beta: FloatArray, multiplicities: FloatArray) -> Tuple[FloatArray, FloatArray]:
    """Breaks closer than _MERGE_BETA in β as one knot of the larger multiplicity (a foot
    that passes a knot-grid vertex crosses two lines almost at once), shapes (K',)."""
    if beta.size < 2:
        return beta, multiplicities
    keep_beta, keep_mult = [float(beta[0])], [int(multiplicities[0])]
    for b, mu in zip(beta[1:], multiplicities[1:]):
        if b - keep_beta[-1] < _MERGE_BETA:
            keep_mult[-1] = max(keep_mult[-1], int(mu))
        else:
            keep_beta.append(float(b))
            keep_mult.append(int(mu))
    return np.array(keep_beta), np.array(keep_mult)


def _data_gaps(pool: "_Pool") -> FloatArray:
    """Chord-length parameter widths of the data intervals, shape (n - 1,) or (n,) if closed.

    The chords are those of the fit: between the geometric triples (O, P, Q), R^9.
    """
    beta = chord_length_params(pool.arrays()[2][np.array(pool.is_data)], pool.closed)
    return np.diff(np.append(beta, 1.0) if pool.closed else beta)


def _count_cap(pool: "_Pool", arrays, max_control_points: int, minimum: int) -> int:
    """The largest control-point count the data supports: every knot span holds data."""
    n_data = int(arrays[3].sum())
    gap = float(_data_gaps(pool).max())
    cap = min(max_control_points, int(_CAP_FRACTION / gap), n_data - 1)
    return max(minimum, cap)


def _wide_intervals(pool: "_Pool", width: float) -> List[int]:
    """Data intervals (numbered by their first data point) wider than ``width`` in β."""
    return [int(j) for j in np.flatnonzero(_data_gaps(pool) > width)]


def _failing_intervals(is_data: FloatArray, record_error: FloatArray, tol: float, closed: bool) -> List[int]:
    """Data intervals (numbered by their first data point) holding a point with error > tol."""
    data_positions = np.flatnonzero(is_data)
    if data_positions.size == 0:
        return []
    # the worst from each data point up to the next one (the last's up to the end), then
    # with the next data point itself: record 0 across the seam of a closed spine
    worst = np.maximum.reduceat(record_error, data_positions)
    worst = np.maximum(worst, record_error[np.append(data_positions[1:], 0)])
    if not closed:
        worst = worst[:-1]
    return np.flatnonzero(worst > tol).tolist()


def _smallest_passing_count(evaluate, minimum: int, passing: "_Attempt", estimate: Optional[Tuple[int, float]],
                            target_error: float, slack: float = _COUNT_SLACK) -> "_Attempt":
    """The fit of the smallest passing number of control points, from a passing one,
    to within ``slack``.

    Bracketed as by the bisection of Sect. 6.2, each trial placed where the error's
    power law through the bracket's ends meets the target (a bisection step after three
    trials on one side).  Until a trial fails, the bracket's lower end is only the
    convention below the minimum count, and the law runs through ``estimate`` instead:
    (count, error) of a failing fit on part of the data, a guess at the law, not an end
    of the bracket.  Without a usable estimate the first trial is the minimum count.
    The search ends when a failing count lies within ``slack`` of the passing one,
    max(1, ⌊slack · high⌋) below it (or on the minimum), and each trial is at least
    that far below the passing end, so that a failing trial closes the bracket: near
    the target the error is not monotone in the count to a control point or two, and a
    law through two close trials predicts the next a step away, one trial a control
    point.  The count is the fit's own business (the blend's rows are sampled apart from
    its knots), so a few per cent more of them cost nothing downstream.

    Args:
        evaluate: the trial fit of a count, an :class:`_Attempt`, given the attempt whose
            parameters it starts from: always ``passing``, so that the fit of a count does
            not depend on the trials before it.
        minimum: the fewest control points the knot vector takes.
        passing: an attempt that meets ``target_error``.
        estimate: (count, worst error) of a failing attempt on fewer data, or None.
        target_error: the sampled error to meet, model units.
        slack: how far above the smallest passing count the search may end, as a
            fraction of the count.
    """
    def step(high: int) -> int:  # the bracket's width at which the search ends
        return max(1, int(slack * high))

    result = passing
    high = result.curve.control_points.shape[0]
    low = minimum - 1  # "fails" by convention: no knot vector has fewer control points
    low_error = math.inf
    if estimate is not None and not (minimum <= estimate[0] < high
                                     and _power_law_count(*estimate, high, result.worst, target_error) is not None):
        estimate = None
    if estimate is None:
        first = evaluate(minimum, passing) if minimum < high else result
        if first.worst <= target_error:
            high, result = minimum, first
        else:
            low, low_error = minimum, first.worst
    sides: List[bool] = []  # whether each trial passed
    while high - low > step(high):
        # the law through the ends is off when three trials in a row fell on one side
        wandering = len(sides) >= 3 and len(set(sides[-3:])) == 1
        middle = None if wandering else _power_law_count(low, low_error, high, result.worst, target_error)
        if middle is None and not wandering and estimate is not None and estimate[0] < high:
            middle = _power_law_count(*estimate, high, result.worst, target_error)
            middle = None if middle is None else min(high - 1, max(low + 1, middle))
        if middle is None:  # the minimum first while no trial has failed
            middle = minimum if math.isinf(low_error) else (low + high) // 2
        middle = max(low + 1, min(middle, high - step(high)))
        attempt = evaluate(middle, passing)
        sides.append(attempt.worst <= target_error)
        if sides[-1]:
            high, result = middle, attempt
        else:
            low, low_error = middle, attempt.worst
    return result


def straight_fit(P: Surface, Q: Surface, spine: Spine, kind: str = "spherical", tol: float = 1e-7
                 ) -> Optional[SpineFit]:
    """The exact fit of an open spine between two planes (or cylinders along it), or None.

    Between two planes the normals do not turn, so θ and with it r(θ) are constant for
    any law, and the spine is the straight line at distance r from both: the centres
    (O = S for either kind, the feet being square to the line) and the foot parameters
    (affine on a plane, and on a cylinder whose axis the line runs along: a generator, u
    fixed) are affine in arc length.  The cubic Bézier on β ∈ [0, 1] with its control
    points at thirds of the chord from the first state's 7-D data point to the last
    one's is then that line, with β proportional to arc length (the chord-length
    parameters of :func:`fit_spine`, exact on a line).

    The error is measured, as :func:`fit_spine` measures it, at every sample: each is an
    exact point of the spine from the march.  Both the spine and the fit are lines, so
    their distance along an interval is largest at its ends, the samples: no oracle
    points are needed between them.  None when P or Q is neither a plane nor a
    cylinder, the spine is closed or has fewer than two samples, or some sample misses
    the line by more than ``_SAMPLED_FRACTION`` · ``tol`` (the march then did not find a
    straight spine, or a cylinder's axis does not run along it, and :func:`fit_spine`
    takes over).
    """
    from .surfaces.analytic import Cylinder, Plane

    if not (isinstance(P, (Plane, Cylinder)) and isinstance(Q, (Plane, Cylinder))) or spine.closed or len(spine) < 2:
        return None
    states = spine.states
    foot_p, foot_q = P.value(states[:, 3:5]), Q.value(states[:, 5:7])
    centres = _centres_of(states[:, :3], foot_p, spine.tangents, kind)
    data = np.column_stack([centres, states[:, 3:7]])
    targets = np.column_stack([centres, foot_p, foot_q])
    beta = chord_length_params(targets, False)
    thirds = np.linspace(0.0, 1.0, DEGREE + 1)[:, None]
    curve = FittedCurve(DEGREE, np.r_[np.zeros(DEGREE + 1), np.ones(DEGREE + 1)],
                        data[0] + thirds * (data[-1] - data[0]), False)
    geometry, _ = _geometry(curve, beta, P, Q)
    errors = _triple_errors(geometry - targets).max(axis=0)
    if float(errors.max()) > _SAMPLED_FRACTION * tol:
        return None
    return SpineFit(kind, curve, beta, float(errors[0]), float(errors[1]), float(errors[2]), states, tol,
                    int(states.shape[0]))


def fit_spine(P: Surface, Q: Surface, law: RadiusLaw, spine: Spine, kind: str = "spherical", tol: float = 1e-7,
              max_control_points: int = 2000, refine_tol: Optional[float] = None,
              corrections: int = 3) -> SpineFit:
    """Fit the centre curve and both linkage curves of a spine as one 7-D B-spline (Sect. 6.2).

    Args:
        P, Q: the base surfaces the spine was traced on (``spine.foot_p`` on P).
        law: the radius law of the spine (for the refinement oracle).
        spine: the exact spine samples, e.g. from :func:`cq_vrfillet.march_spine`.
        kind: "spherical" or "circular" (Sect. 6.1: which contributing circle).
        tol: the largest admissible error of each of the centre curve and the two
            linkage curves on their surfaces, model units.
        max_control_points: the budget of control points; beyond it, FitError.
        refine_tol: tolerance of the oracle refining added spine points; default
            1e-12 · max(1, largest radius).
        corrections: rounds of Plass–Stone parameter correction per trial fit
            (0: chord-length parameters only).

    Returns:
        The fit, with the measured errors.

    Raises:
        FitError: the tolerance cannot be met with at most ``max_control_points``
            control points (the error carries the best error and its count).
        RefinementError: an added spine point could not be refined.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    if not tol > 0.0:
        raise ValueError(f"tol must be positive, got {tol}")
    n0 = len(spine)
    if n0 < 2:
        raise FitError(f"a spine of {n0} sample(s) cannot be fitted", float("nan"), 0)
    if max_control_points < DEGREE + 1:
        raise FitError(f"max_control_points = {max_control_points} is below the minimum {DEGREE + 1} "
                       f"of a degree-{DEGREE} curve", float("inf"), max_control_points)
    scale = max(1.0, float(np.max(np.abs(spine.radius))))
    refine_tol = 1e-12 * scale if refine_tol is None else float(refine_tol)
    closed = bool(spine.closed)
    pool = _Pool(P, Q, law, kind, closed, refine_tol)
    states = spine.states
    _, jacobians = spine_system_batch(P, Q, law, states)  # the R^9 tangents, oriented as the march's
    for state, tangent in zip(states, spine_tangents_batch(jacobians, spine.tangents)):
        pool.add(state, tangent, True)
    # fit knots where a foot crosses a knot line of its surface (Sect. 6.2 leaves the knots open)
    crossings = pool.insert_crossings(_crossing_lines(P, Q))
    if not closed:  # a crossing on an end record is no interior knot
        pool.multiplicity[0] = pool.multiplicity[-1] = 0
    pool.add_checks()
    break_multiplicities = [mu for mu in pool.multiplicity if mu > 0]
    minimum = minimum_count(break_multiplicities, closed)
    if minimum > max_control_points:  # more crossings than the budget: uniform knots after all
        log.debug("fit: %d knot-line crossings need %d control points, over the budget of %d; uniform knots",
                  len(break_multiplicities), minimum, max_control_points)
        pool.multiplicity = [0] * len(pool.multiplicity)
        break_multiplicities, minimum = [], DEGREE + 1
    if break_multiplicities:
        log.debug("fit: %d fit knots where feet cross knot lines (%d exact points added)",
                  len(break_multiplicities), crossings)
    max_data = n0 + crossings + 4 * max_control_points
    target_error = _SAMPLED_FRACTION * tol

    best_failure: Optional[_Attempt] = None
    last_failure: Optional[_Attempt] = None  # the failing attempt of the last densification round

    def evaluate(count: int, arrays, start: Optional[_Attempt] = None) -> _Attempt:
        states, data_all, targets_all, is_data, multiplicity = arrays
        data_idx = np.flatnonzero(is_data)
        check_idx = np.flatnonzero(~is_data)
        beta0 = chord_length_params(targets_all[data_idx], closed)
        break_rows = np.flatnonzero(multiplicity[data_idx] > 0)
        # the parameters to start from: the chord lengths, or a fit's of another count on
        # the same data (its corrected parameters, near those of this one)
        first = beta0 if start is None else start.params
        # a check point follows its data point: start half way to the next parameter
        position = np.searchsorted(data_idx, check_idx) - 1
        following = np.append(first[1:], 1.0)
        check_beta = 0.5 * (first[position] + following[position])
        curve, params, errors, check_errors = _fit_count(
            count, data_all[data_idx], targets_all[data_idx], beta0, check_beta, targets_all[check_idx],
            closed, pool.drift(), P, Q, corrections, break_rows, multiplicity[data_idx][break_rows], first)
        all_errors = np.zeros((states.shape[0], 3))
        all_errors[data_idx] = errors
        all_errors[check_idx] = check_errors
        return _Attempt(curve, params, all_errors)

    result: Optional[_Attempt] = None
    for round_ in range(_DENSIFY_ROUNDS):
        arrays = pool.arrays()
        is_data = arrays[3]
        n_data = int(is_data.sum())
        cap = _count_cap(pool, arrays, max_control_points, minimum)
        top = evaluate(cap, arrays)
        if top.worst <= target_error:
            result = top
            break
        if best_failure is None or top.worst < best_failure.worst:
            best_failure = top
        last_failure = top
        if cap >= max_control_points or n_data >= max_data:
            break
        # More data where the fit misses, and everywhere the data is too sparse for a
        # larger count of uniform knots: intervals whose check point or ends fail, and
        # intervals wider than _CAP_FRACTION knot spans of the next count.
        grown = max(cap + 1, int(_GROWTH * cap), _predicted_count(cap, top.worst, target_error))
        target = min(max_control_points, grown)
        record_error = top.errors.max(axis=1)
        failing = _failing_intervals(is_data, record_error, target_error, closed)
        log.debug("fit round %d: %d data points, %d control points, error %.3g; %d intervals fail",
                  round_, n_data, cap, top.worst, len(failing))
        pool.promote(failing)
        pool.add_checks()
        for _ in range(8):
            wide = _wide_intervals(pool, _CAP_FRACTION / target)
            if not wide:
                break
            pool.promote(wide)
            pool.add_checks()
    if result is None:
        worst = best_failure.worst if best_failure is not None else float("inf")
        count = best_failure.curve.control_points.shape[0] if best_failure is not None else 0
        raise FitError(
            f"the spine cannot be fitted within tol = {tol:.3g} with at most {max_control_points} control "
            f"points: the best error is {worst:.3g} with {count} control points ({len(spine)} samples, "
            f"{'closed' if closed else 'open'}, law {law.name})",
            worst, int(count))

    # the last failing densification round's count fell short of the target on part of
    # this data: an estimate of the error's law for the count search
    estimate = None
    if last_failure is not None:
        estimate = (last_failure.curve.control_points.shape[0], last_failure.worst)
    # each trial starts from the parameters of the passing fit, on the same data
    result = _smallest_passing_count(lambda count, start: evaluate(count, arrays, start), minimum, result, estimate,
                                     target_error)
    high = result.curve.control_points.shape[0]
    errors = result.errors.max(axis=0)
    states = arrays[0][arrays[3]]
    log.debug("fit: %d control points for %d data points (%d oracle points), error %.3g",
              high, states.shape[0], pool.oracle_calls, result.worst)
    return SpineFit(kind, result.curve, result.params, float(errors[0]), float(errors[1]), float(errors[2]),
                    states, tol, int(arrays[0].shape[0]))
