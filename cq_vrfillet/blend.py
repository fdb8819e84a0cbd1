"""The blend surface: a rational quadratic arc swept along the linkage curves (Sect. 6.3).

At each β the cross section is the circular arc of eq. 10 from P0 = P(l_P(β)) to
P2 = Q(l_Q(β)), centred at the contributing circle's centre O(β) (Sect. 6.1): the
circle in the plane normal to the spine tangent for ``kind="spherical"``, the
greatest circle through the ball centre for ``kind="circular"``.  Its middle control
point P1 is where the tangent planes of P at P0 and of Q at P2 meet the arc's plane,
so the arc leaves each base surface tangentially whatever small error the fitted
curves carry; its weight is w1 = cos(γ/2), γ the arc's angle (eq. 11).

Along β the three control curves P0, w1·P1, P2 and the weight w1 are interpolated in
homogeneous form on one knot vector (cubic, periodic for a closed spine), with as
many samples as it takes for the boundary rows to stay on the base surfaces within
``tol``: one rational surface, degree 2 across and 3 along.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, Tuple

import numpy as np
from numpy.typing import ArrayLike
from scipy import sparse
from scipy.interpolate import BSpline, make_interp_spline
from scipy.sparse import linalg as sparse_linalg

from .errors import BlendError
from .surfaces.base import Surface
from .vec import angles_between, cross

FloatArray = np.ndarray


class LinkageCurves(Protocol):
    """The fitted centre and linkage curves of a spine (see :mod:`cq_vrfillet.fit`)."""

    def centre(self, beta: ArrayLike) -> FloatArray: ...

    def linkage_p(self, beta: ArrayLike) -> FloatArray: ...

    def linkage_q(self, beta: ArrayLike) -> FloatArray: ...


@dataclass(frozen=True)
class CrossSections:
    """Arcs at parameters β: end points, middle control points, weights, ball centres and
    the base surfaces' unit normals at the end points; shapes (n, 3) and (n,)."""

    beta: FloatArray
    p0: FloatArray
    p1: FloatArray
    p2: FloatArray
    weight: FloatArray
    centre: FloatArray
    normal_p: FloatArray
    normal_q: FloatArray

    def evaluate(self, alpha: ArrayLike) -> FloatArray:
        """Points B(α, β_i) of eq. 11, shape (len(alpha), n, 3)."""
        a = np.asarray(alpha, dtype=float)[:, None, None]
        w = self.weight[None, :, None]
        num = (1 - a) ** 2 * self.p0 + 2 * w * (1 - a) * a * self.p1 + a ** 2 * self.p2
        den = (1 - a) ** 2 + 2 * w * (1 - a) * a + a ** 2
        return num / den


def cross_sections(P: Surface, Q: Surface, curves: LinkageCurves, beta: ArrayLike) -> CrossSections:
    """The circular cross sections of the blend at parameters β (Sect. 6.3, eqs. 10–11).

    Curves that give their own sections (a ``sections(beta)`` method: a ring's, whose
    sections are one section turned, :class:`cq_vrfillet.revolved.RingCurves`) are asked.

    Raises:
        BlendError: where the arc degenerates (feet coincide or the tangent planes are
            parallel in the arc's plane).
    """
    beta = np.asarray(beta, dtype=float)
    own = getattr(curves, "sections", None)
    if own is not None:
        return own(beta)
    centre = curves.centre(beta)
    uv_p = curves.linkage_p(beta)
    uv_q = curves.linkage_q(beta)
    p0 = P.value(uv_p)
    p2 = Q.value(uv_q)
    n_p = P.normal(uv_p)
    n_q = Q.normal(uv_q)
    to_p0 = p0 - centre
    to_p2 = p2 - centre
    plane_normal = cross(to_p0, to_p2)
    size = np.linalg.norm(plane_normal, axis=1)
    if np.any(size <= 1e-14 * np.maximum(1.0, np.einsum("ij,ij->i", to_p0, to_p0))):
        k = int(np.argmin(size))
        raise BlendError(f"the blend's cross section at β = {beta[k]:.6g} degenerates (its arc has no plane)")
    plane_normal = plane_normal / size[:, None]
    # P1: the tangent planes of P at P0 and of Q at P2, cut by the arc's plane.
    A = np.stack([n_p, n_q, plane_normal], axis=1)
    b = np.stack([np.einsum("ij,ij->i", n_p, p0), np.einsum("ij,ij->i", n_q, p2),
                  np.einsum("ij,ij->i", plane_normal, p0)], axis=1)
    try:
        p1 = np.linalg.solve(A, b[..., None])[..., 0]
    except np.linalg.LinAlgError as exc:
        raise BlendError(f"the tangent planes at the blend's boundaries are parallel: {exc}") from None
    gamma = angles_between(to_p0, to_p2)
    return CrossSections(beta, p0, p1, p2, np.cos(0.5 * gamma), centre, n_p, n_q)


@dataclass(frozen=True)
class BlendSurface:
    """A rational B-spline surface: degree 2 in α ∈ [0, 1], cubic in β.

    Attributes:
        knots: the β knot vector of the three control curves (scipy's full form).
        poles: control points, shape (3, m, 3): rows P0, P1, P2 along β.
        weights: shape (3, m).
        periodic: whether the surface closes on itself in β (a ring blend).
        degree: the degree in β.
        boundary_error: largest measured distance of the α = 0 and α = 1 rows from
            the base surfaces' linkage curves, model units.
    """

    knots: FloatArray
    poles: FloatArray
    weights: FloatArray
    periodic: bool
    degree: int
    boundary_error: float

    def rows(self) -> BSpline:
        """The three homogeneous control curves (P0, 1), (w1·P1, w1), (P2, 1) side by side,
        one 12-D scipy B-spline: columns 4i to 4i + 3 are row i."""
        coeffs = np.concatenate([np.concatenate([self.poles[i] * self.weights[i][:, None], self.weights[i][:, None]], 1)
                                 for i in range(3)], 1)
        return BSpline(self.knots, coeffs, self.degree, extrapolate="periodic" if self.periodic else False)

    def evaluate(self, alpha: ArrayLike, beta: ArrayLike) -> FloatArray:
        """Points B(α, β) on the grid, shape (len(alpha), len(beta), 3)."""
        beta = np.asarray(beta, dtype=float)
        together = self.rows()(beta)
        rows = [together[:, 4 * i:4 * i + 4] for i in range(3)]
        a = np.asarray(alpha, dtype=float)[:, None, None]
        basis = [(1 - a) ** 2, 2 * (1 - a) * a, a ** 2]
        h = sum(b * r[None] for b, r in zip(basis, rows))
        return h[..., :3] / h[..., 3:]


def _homogeneous_rows(sections: CrossSections) -> FloatArray:
    """The three control rows (P0, 1), (w1·P1, w1), (P2, 1) side by side, shape (n, 12)."""
    ones = np.ones((len(sections.beta), 1))
    return np.concatenate([sections.p0, ones, sections.p1 * sections.weight[:, None], sections.weight[:, None],
                           sections.p2, ones], axis=1)


def _poles_and_weights(coefficients: FloatArray) -> tuple:
    """Poles (3, m, 3) and weights (3, m) from interpolated homogeneous rows (m, 12)."""
    coeffs = coefficients.reshape(len(coefficients), 3, 4)
    return (coeffs[..., :3] / coeffs[..., 3:]).transpose(1, 0, 2), coeffs[..., 3].T


def _interpolate_rows(sections: CrossSections, periodic: bool, degree: int) -> tuple:
    data = _homogeneous_rows(sections)  # (n, 12)
    if periodic:
        data[-1] = data[0]
        knots, coefficients = periodic_interpolation(sections.beta, data, degree)
    else:
        spline = make_interp_spline(sections.beta, data, k=degree)
        knots, coefficients = spline.t, spline.c
    return (knots, *_poles_and_weights(coefficients))


def periodic_interpolation(x: FloatArray, data: FloatArray, degree: int) -> tuple:
    """The periodic spline through (x_i, data_i), data[-1] == data[0], in scipy's layout
    (knots t, coefficients c with the last ``degree`` repeating the first).

    On uniform parameters a periodic cubic's interpolation matrix is circulant, with
    (1, 4, 1) / 6 around its diagonal, so the coefficients come from one FFT division
    (O(n log n), exact to rounding); scipy's general periodic solver, which this
    replaces there, is kept for anything else.
    """
    x = np.asarray(x, dtype=float)
    m = len(x) - 1
    h = (x[-1] - x[0]) / m
    if degree != 3 or m < 4 or not np.allclose(np.diff(x), h, rtol=1e-12, atol=0.0):
        spline = make_interp_spline(x, data, k=degree, bc_type="periodic")
        return spline.t, spline.c
    kernel = np.zeros(m)
    kernel[0], kernel[1], kernel[-1] = 4.0 / 6.0, 1.0 / 6.0, 1.0 / 6.0
    unique = np.real(np.fft.ifft(np.fft.fft(data[:-1], axis=0) / np.fft.fft(kernel)[:, None], axis=0))
    unique = np.roll(unique, 1, axis=0)
    knots = x[0] + h * np.arange(-3, m + 4)
    return knots, np.concatenate([unique, unique[:3]])


def piecewise_sites(breaks: FloatArray, n: int, periodic: bool) -> tuple:
    """Interpolation sites on [0, 1], uniform in each piece between ``breaks`` (about n in
    all, at least 4 a piece, both ends and every break included), and a cubic knot
    vector for them: the sites as knots, double at each break (C1), less the knot after
    each break and, open, the not-a-knot ones next to the ends, so that there are as many
    coefficients as sites (periodic: as distinct sites)."""
    breaks = np.asarray(breaks, dtype=float)
    at_seam = bool(periodic and breaks[0] == 0.0)
    inner = breaks[1:] if at_seam else breaks
    bounds = np.concatenate([[0.0], inner, [1.0]])
    sites, inside = [0.0], []
    for j, (lo, hi) in enumerate(zip(bounds[:-1], bounds[1:])):
        x = np.linspace(lo, hi, max(4, int(math.ceil(n * (hi - lo)))) + 1)
        sites.extend(x[1:].tolist())
        interior = x[1:-1].tolist()
        inside.extend(interior[1:] if (j > 0 or at_seam) else interior)  # C2 over a piece's first two spans
        if j < inner.size:
            inside.extend([float(hi)] * 2)
    k = 3
    if not periodic:
        inside = inside[1:-1]  # not-a-knot at both ends
        return np.array(sites), np.concatenate([np.zeros(k + 1), inside, np.ones(k + 1)])
    circle = np.concatenate([[0.0] * (2 if at_seam else 1), inside])
    m = circle.size
    return np.array(sites), np.concatenate([circle[m - k:] - 1.0, circle, circle[:k + 1] + 1.0])


def _interpolate_rows_on(sections: CrossSections, periodic: bool, knots: FloatArray) -> tuple:
    """:func:`_interpolate_rows` on a given cubic knot vector (:func:`piecewise_sites`)."""
    k = 3
    data = _homogeneous_rows(sections)  # (n, 12)
    x = sections.beta
    if periodic:
        x, data = x[:-1], data[:-1]  # β = 1 is β = 0
        m = len(knots) - 2 * k - 1
        full = BSpline.design_matrix(x, knots, k).tocoo()
        matrix = sparse.csr_matrix((full.data, (full.row, full.col % m)), shape=(x.size, m))
    else:
        matrix = BSpline.design_matrix(x, knots, k).tocsr()
    unique = sparse_linalg.splu(matrix.tocsc()).solve(data)
    coefficients = np.vstack([unique, unique[:k]]) if periodic else unique
    return (knots, *_poles_and_weights(coefficients))


def build_blend_surface(P: Surface, Q: Surface, curves: LinkageCurves, periodic: bool, *,
                        tol: float = 1e-8, samples: int = 8, max_samples: int = 65536,
                        degree: int = 3, affine: bool = False) -> BlendSurface:
    """Sweep the cross-section arc along the linkage curves into one rational surface.

    Args:
        P, Q: the base surfaces (normals towards the ball).
        curves: the fitted centre and linkage curves, parameter β in [0, 1].
        periodic: whether the spine is closed.
        tol: how far the boundary rows may stray from P(l_P(β)) and Q(l_Q(β)), model units.
        samples: the first number of cross sections.  Until the rows hold half of
            ``tol`` and the boundary normals half of 10 tol / |P1 − P0| at the midpoints,
            the next number is what the errors' decay (h^4, h^3) predicts for an eighth
            of them (:func:`_predicted_sections`), within the budget.
        max_samples: the budget of cross sections.
        affine: the curves are affine in β and P, Q planes (a straight spine's fit,
            :func:`cq_vrfillet.fit.straight_fit`).  Each section is then the first one
            moved along a line in proportion to β, its arc unchanged (θ and r are
            constant), so the homogeneous rows are affine in β and the cubic through
            the first ``samples`` sections reproduces them to rounding: they are not
            measured between the sites, and ``boundary_error`` is 0.

    Raises:
        BlendError: when ``tol`` is not met within ``max_samples`` cross sections.
    """
    n = max(8, int(samples))
    # where the fit has C1 (or C0) knots the cross sections are only C1: sample each piece
    # between them on its own and keep double knots there (interpolating across them
    # converges as h^2 instead of h^4)
    breaks = np.asarray(getattr(curves, "breaks", ()), dtype=float)
    while True:
        if breaks.size and degree == 3:
            beta, knots = piecewise_sites(breaks, n, periodic)
            sections = cross_sections(P, Q, curves, beta)
            knots, poles, weights = _interpolate_rows_on(sections, periodic, knots)
        elif not periodic and degree == 3 and hasattr(curves, "turned_rows"):
            # a partial ring's rows: every span the first one turned, through every
            # section (``RingCurves.turned_rows``), as a whole ring's periodic rows are
            beta = np.linspace(0.0, 1.0, n + 1)
            knots, coefficients = curves.turned_rows(n)
            poles, weights = _poles_and_weights(coefficients)
        else:
            beta = np.linspace(0.0, 1.0, n + 1)
            sections = cross_sections(P, Q, curves, beta)
            knots, poles, weights = _interpolate_rows(sections, periodic, degree)
        if affine and not periodic:
            return BlendSurface(knots, poles, weights, periodic, degree, 0.0)
        surface = BlendSurface(knots, poles, weights, periodic, degree, math.inf)
        check = (beta[:-1] + beta[1:]) * 0.5
        exact = cross_sections(P, Q, curves, check)
        error, turn = _boundary_errors(surface, exact)
        # the rows within tol of the linkage curves, and the normals across the two
        # boundaries within 10 tol over the arc's tangent length (the continuity check's
        # 1e-6 rad at the default tolerance); half of each, as the largest miss between
        # these midpoints runs up to 1.5 times theirs
        reach = float(np.minimum(np.linalg.norm(exact.p1 - exact.p0, axis=1),
                                 np.linalg.norm(exact.p1 - exact.p2, axis=1)).min())
        turn_tol = 10.0 * tol / max(reach, 1e-300)
        miss = max(error / tol, turn / turn_tol)
        if miss <= 0.5:
            return BlendSurface(knots, poles, weights, periodic, degree, error)
        if n >= max_samples:
            raise BlendError(
                f"the blend surface stays {error:.3g} from its linkage curves (tolerance {tol:.3g}) and its "
                f"normals {turn:.3g} rad off the base faces' (tolerance {turn_tol:.3g}) with {n} cross "
                f"sections; raise max_samples or the tolerance"
            )
        # positions converge as h^4, the normals (a derivative) as h^3
        n = min(max_samples, max(_predicted_sections(n, error, tol), _predicted_sections(n, turn, turn_tol, 3)))


def _boundary_errors(surface: BlendSurface, exact: CrossSections) -> Tuple[float, float]:
    """At the parameters of ``exact``: the largest distance of the boundary rows from the
    exact arcs' end points, and the largest angle between the surface's normals along
    its two boundaries and the base surfaces' there (radians, either sense)."""
    rows = surface.rows()
    together, slopes = rows(exact.beta), rows.derivative()(exact.beta)
    p0, p1, p2 = (together[:, 4 * i:4 * i + 3] / together[:, 4 * i + 3:4 * i + 4] for i in range(3))
    error = float(max(np.linalg.norm(p0 - exact.p0, axis=1).max(), np.linalg.norm(p2 - exact.p2, axis=1).max()))
    turn = 0.0
    for column, end, middle, normal in ((0, p0, p1, exact.normal_p), (8, p2, p1, exact.normal_q)):
        along = slopes[:, column:column + 3]  # the boundary rows have weight 1
        angle = angles_between(cross(middle - end, along), normal)
        turn = max(turn, float(np.minimum(angle, np.pi - angle).max()))
    return error, turn


def _predicted_sections(n: int, error: float, tol: float, order: int = 4) -> int:
    """The number of cross sections at which an interpolation ``error`` at ``n`` that
    decays as h^order (4 for the cubic rows' positions, 3 for their slopes) falls to an
    eighth of ``tol``, and never fewer than n + 1: the margin keeps the rows as far
    inside the tolerance as doubling from 64 sections used to (the volumes of rings
    agree with OCCT's tori to 1e-9 with it, not without), and a straight blend keeps its
    first 8 sections where doubling kept 65."""
    if not math.isfinite(error):
        return 2 * n
    return max(n + 1, int(math.ceil(n * (8.0 * error / tol) ** (1.0 / order))))
