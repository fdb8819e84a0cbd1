"""The surface Protocol every downstream stage talks to, and the shared machinery.

A surface is evaluated at raw parameters (u, v) — OCCT's own, never renormalised —
and gives its point, first and second partial derivatives, a unit normal oriented
by ``sense`` (+1: the natural normal Pu × Pv, −1: reversed, as a REVERSED face), a
closest-point projection from a starting guess, its parameter domain, and whether a
parameter pair lies inside its (possibly trimmed) face.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import ClassVar, NamedTuple, Optional, Protocol, Tuple, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ProjectionError
from ..vec import cross

FloatArray = np.ndarray
Domain = Tuple[float, float, float, float]
Vec3 = Tuple[float, float, float]
# a point and its partials (P, P_u, P_v, P_uu, P_uv, P_vv) as tuples of floats
PointFloats = Tuple[Vec3, Vec3, Vec3, Vec3, Vec3, Vec3]

TWO_PI = 2.0 * math.pi


class SurfaceDerivatives(NamedTuple):
    """Point and partial derivatives at parameters; each array has shape (..., 3)."""

    point: FloatArray
    du: FloatArray
    dv: FloatArray
    duu: FloatArray
    duv: FloatArray
    dvv: FloatArray


class Projection(NamedTuple):
    """A closest point: parameters (2,), the foot point (3,) and its distance."""

    uv: FloatArray
    point: FloatArray
    distance: float


@runtime_checkable
class Surface(Protocol):
    """What every evaluator offers (numpy closed forms, numpy B-splines, OCCT faces)."""

    sense: int

    @property
    def domain(self) -> Domain: ...

    @property
    def periods(self) -> Tuple[Optional[float], Optional[float]]: ...

    def value(self, uv: ArrayLike) -> FloatArray: ...

    def derivatives(self, uv: ArrayLike) -> SurfaceDerivatives: ...

    def normal(self, uv: ArrayLike) -> FloatArray: ...

    def project(self, point: ArrayLike, guess: Optional[ArrayLike] = None, extend: bool = False) -> Projection: ...

    def contains(self, uv: ArrayLike, tol: float = 1e-9) -> bool: ...

    def reversed(self) -> "Surface": ...


class TrimRegion(Protocol):
    """A face boundary: whether a parameter pair lies on the face (OCCT-backed)."""

    def contains(self, u: float, v: float, tol: float) -> bool: ...


def wrap_near(value: float, reference: float, period: Optional[float]) -> float:
    """The representative of ``value`` modulo ``period`` nearest to ``reference``."""
    if period is None:
        return value
    return reference + (value - reference + 0.5 * period) % period - 0.5 * period


@dataclass(frozen=True)
class SurfaceBase:
    """Shared behaviour: oriented normal, Newton projection, domain test, reversal.

    Subclasses implement ``_derivatives(u, v)`` on float arrays of one shape and set
    ``domain`` and ``periods``; analytic surfaces override ``project`` with a closed form.
    One parameter pair goes through ``_point_derivatives`` (arrays) or
    ``_point_derivative_floats`` (tuples of floats, for the scalar loops of Newton and
    the march), each remembering the last one.
    """

    def _derivatives(self, u: FloatArray, v: FloatArray) -> SurfaceDerivatives:  # pragma: no cover
        raise NotImplementedError

    # sense and trim are declared by each subclass as dataclass fields (last, with defaults).

    PERIODS: ClassVar[Tuple[Optional[float], Optional[float]]] = (None, None)

    @property
    def domain(self) -> Domain:
        """The parameter box (umin, umax, vmin, vmax): the ``bounds`` field by default."""
        return self.bounds  # type: ignore[attr-defined]

    @property
    def periods(self) -> Tuple[Optional[float], Optional[float]]:
        """The periods of u and v (None where not periodic)."""
        return self.PERIODS

    # -- evaluation -------------------------------------------------------------------
    def derivatives(self, uv: ArrayLike) -> SurfaceDerivatives:
        """Point and partials up to second order at uv, shape (2,) or (n, 2)."""
        uv = np.asarray(uv, dtype=float)
        if uv.shape == (2,):
            return self._point_derivatives(float(uv[0]), float(uv[1]))
        return self._derivatives(uv[..., 0], uv[..., 1])

    def _point_derivatives(self, u: float, v: float) -> SurfaceDerivatives:
        """Point and partials at one parameter pair, each shape (3,) and read-only.

        A march asks for one pair several times running (a projection's last Newton
        iterate, its foot point, the normal there, the next projection's start, the
        tangent's system), so the last pair's result is kept: a memo of a pure function,
        which changes what a call costs and nothing it returns.  It is one attribute
        replaced whole, outside the dataclass fields (``replace`` and ``==`` ignore it).
        """
        last = self.__dict__.get("_last_point")
        if last is not None and last[0] == u and last[1] == v:
            return last[2]
        d = self._evaluate_point(u, v)
        for part in d:
            part.flags.writeable = False
        object.__setattr__(self, "_last_point", (u, v, d))
        return d

    def _evaluate_point(self, u: float, v: float) -> SurfaceDerivatives:
        """``_derivatives`` at one pair, uncached; subclasses may give a faster single-point form."""
        return self._derivatives(np.array(u), np.array(v))

    def _point_derivative_floats(self, u: float, v: float) -> PointFloats:
        """:meth:`_point_derivatives` as six (x, y, z) tuples of floats, for the scalar
        loops (Newton projection, the march's refinement), where numpy's calls on
        3-vectors cost more than the arithmetic.  The last pair's result is kept, as there.
        """
        last = self.__dict__.get("_last_floats")
        if last is not None and last[0] == u and last[1] == v:
            return last[2]
        d = self._evaluate_point_floats(u, v)
        object.__setattr__(self, "_last_floats", (u, v, d))
        return d

    def _evaluate_point_floats(self, u: float, v: float) -> PointFloats:
        """The floats of :meth:`_point_derivatives`; evaluators with a scalar form give
        it here and build ``_evaluate_point`` from it (:func:`derivatives_from_floats`)."""
        return tuple(tuple(part.tolist()) for part in self._point_derivatives(u, v))  # type: ignore[return-value]

    def _foot_and_normal(self, point: Vec3, guess: Tuple[float, float],
                         extend: bool = False) -> Tuple[Tuple[float, float], Vec3, Vec3]:
        """:meth:`project` from ``guess`` and :meth:`normal` at the foot, in floats:
        the foot parameters, the foot point and the unit normal there.

        A trusted fast path for the march's refinement (one point, a guess always
        given); the same numbers as ``project`` and ``normal`` up to rounding.  Here it
        calls them; evaluators with a scalar projection override it.
        """
        foot = self.project(np.array(point), np.array(guess), extend=extend)
        u, v = foot.uv.tolist()
        return (u, v), tuple(foot.point.tolist()), self._normal_floats(u, v)  # type: ignore[return-value]

    def _normal_floats(self, u: float, v: float) -> Vec3:
        """The unit normal at (u, v) as floats: :func:`unit_normal` in scalar arithmetic."""
        _, (a0, a1, a2), (b0, b1, b2), *_ = self._point_derivative_floats(u, v)
        n0, n1, n2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
        scale = self.sense / math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)  # type: ignore[attr-defined]
        return n0 * scale, n1 * scale, n2 * scale

    def value(self, uv: ArrayLike) -> FloatArray:
        """The point P(u, v), shape (..., 3)."""
        return self.derivatives(uv).point

    def normal(self, uv: ArrayLike) -> FloatArray:
        """The unit normal sense · (Pu × Pv) / |Pu × Pv|, shape (..., 3)."""
        d = self.derivatives(uv)
        return unit_normal(d, self.sense)

    def reversed(self) -> "SurfaceBase":
        """The same surface with its normal reversed."""
        return replace(self, sense=-self.sense)

    # -- domain -------------------------------------------------------------------------
    def contains(self, uv: ArrayLike, tol: float = 1e-9) -> bool:
        """Whether (u, v) lies on the face: its trim when it has one, else its domain box."""
        u, v = float(uv[0]), float(uv[1])  # a pair of floats or an array (..., 2 or more)
        trim = getattr(self, "trim", None)
        if trim is not None:
            return bool(trim.contains(u, v, tol))
        umin, umax, vmin, vmax = self.domain
        pu, pv = self.periods
        inside_u = pu is not None or (umin - tol <= u <= umax + tol)
        inside_v = pv is not None or (vmin - tol <= v <= vmax + tol)
        return bool(inside_u and inside_v)

    # -- projection ---------------------------------------------------------------------
    def project(self, point: ArrayLike, guess: Optional[ArrayLike] = None, extend: bool = False) -> Projection:
        """The closest point to ``point``: Newton from ``guess``, grid starts as fallback.

        ``extend=True`` lets a local projection (one with a guess) run past the domain
        on the surface's natural extension, as a march needs.
        """
        return newton_project(self, np.asarray(point, dtype=float), guess, extend)

    def _grid_parameters(self, n: int) -> Tuple[FloatArray, FloatArray]:
        """The u and v samples of the grid a projection without a guess starts from:
        ``n`` each, uniform over the (finite) domain.  B-splines add samples in every
        knot span."""
        umin, umax, vmin, vmax = self.domain
        return np.linspace(umin, umax, n), np.linspace(vmin, vmax, n)

    def project_points(self, points: ArrayLike, guesses: ArrayLike, extend: bool = False) -> FloatArray:
        """The parameters of the closest points to many points (n, 3), each from its guess
        (n, 2); shape (n, 2).  One :meth:`project` each here; analytic surfaces override
        it with their closed form on the whole array."""
        points = np.asarray(points, dtype=float)
        guesses = np.asarray(guesses, dtype=float)
        return np.array([self.project(p, g, extend=extend).uv for p, g in zip(points, guesses)]).reshape(-1, 2)


def newton_project_batch(surface: SurfaceBase, points: FloatArray, guesses: FloatArray, extend: bool = False,
                         max_iter: int = 40) -> Tuple[FloatArray, np.ndarray]:
    """:func:`_newton_from` for many points at once, each from its guess: the same Newton
    steps on ½|P(u,v) − X|², all points' in one evaluation of the surface an iteration
    (for surfaces whose batched evaluation is cheap: B-spline patches in numpy).

    Without ``extend``, a point whose iterate leaves a non-periodic side of the domain is
    not followed (``_newton_from``'s held-bound steps are per point), nor is one whose
    Newton model is not a minimum or that has not converged in ``max_iter``.

    Returns:
        The parameters, shape (n, 2), and which converged, shape (n,) bool; the caller
        projects the others one by one.
    """
    uv = np.array(guesses, dtype=float).reshape(-1, 2)
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    converged = 1e-12 * (1.0 + np.abs(points).max(axis=1))
    done = np.zeros(len(uv), dtype=bool)
    active = np.flatnonzero(np.all(np.isfinite(uv), axis=1))
    umin, umax, vmin, vmax = surface.domain
    pu, pv = surface.periods
    for _ in range(max_iter):
        if active.size == 0:
            break
        d = surface.derivatives(uv[active])
        diff = d.point - points[active]
        g_u, g_v = np.einsum("ij,ij->i", d.du, diff), np.einsum("ij,ij->i", d.dv, diff)
        e, f, g = (np.einsum("ij,ij->i", a, b) for a, b in ((d.du, d.du), (d.du, d.dv), (d.dv, d.dv)))
        h_uu = e + np.einsum("ij,ij->i", d.duu, diff)
        h_uv = f + np.einsum("ij,ij->i", d.duv, diff)
        h_vv = g + np.einsum("ij,ij->i", d.dvv, diff)
        det = h_uu * h_vv - h_uv * h_uv
        good = np.isfinite(det) & (det > 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            step_u = -(h_vv * g_u - h_uv * g_v) / det
            step_v = -(h_uu * g_v - h_uv * g_u) / det
        new_u, new_v = uv[active, 0] + step_u, uv[active, 1] + step_v
        if not extend:  # leaving the domain: the per-point projection holds it on the bound
            if pu is None and math.isfinite(umin):
                good &= (new_u >= umin) & (new_u <= umax)
            if pv is None and math.isfinite(vmin):
                good &= (new_v >= vmin) & (new_v <= vmax)
        moved = np.hypot(step_u * np.sqrt(e), step_v * np.sqrt(g))
        kept = active[good]
        uv[kept, 0], uv[kept, 1] = new_u[good], new_v[good]
        finished = good & (moved <= converged[active])
        done[active[finished]] = True
        active = active[good & ~finished]
    return uv, done


def derivatives_from_floats(d: PointFloats) -> SurfaceDerivatives:
    """The arrays (3,) of a point's derivatives given as floats (one array, six row views)."""
    return SurfaceDerivatives(*np.array(d))


def flat_parameters(u: ArrayLike, v: ArrayLike) -> Tuple[tuple, FloatArray, FloatArray]:
    """The broadcast shape of (u, v) and both flattened to 1-D, for per-point evaluators."""
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    if u.shape == v.shape:  # the usual case: no broadcasting to set up
        return u.shape, u.ravel(), v.ravel()
    shape = np.broadcast(u, v).shape
    return shape, np.broadcast_to(u, shape).ravel(), np.broadcast_to(v, shape).ravel()


def unit_normal(d: SurfaceDerivatives, sense: int) -> FloatArray:
    """Oriented unit normal from the first partials."""
    n = cross(d.du, d.dv)
    if n.ndim == 1:
        return n * (sense / math.sqrt(float(n @ n)))
    return sense * n / np.linalg.norm(n, axis=-1, keepdims=True)


def _clamp_to_domain(surface: SurfaceBase, u: float, v: float) -> Tuple[float, float]:
    umin, umax, vmin, vmax = surface.domain
    pu, pv = surface.periods
    if pu is None and math.isfinite(umin):
        u = min(max(u, umin), umax)
    if pv is None and math.isfinite(vmin):
        v = min(max(v, vmin), vmax)
    return u, v


def _at_bound(surface: SurfaceBase, u: float, v: float, g_u: float, g_v: float) -> Tuple[bool, bool]:
    """Which parameters sit on a (non-periodic) domain bound with descent pointing out."""
    umin, umax, vmin, vmax = surface.domain
    pu, pv = surface.periods
    held_u = pu is None and ((u <= umin and g_u > 0.0) or (u >= umax and g_u < 0.0))
    held_v = pv is None and ((v <= vmin and g_v > 0.0) or (v >= vmax and g_v < 0.0))
    return held_u, held_v


def _newton_from(surface: SurfaceBase, point: FloatArray, u: float, v: float,
                 max_iter: int = 40, extend: bool = False) -> Optional[Tuple[float, float]]:
    """Newton on ½|P(u,v) − X|² from (u, v), within the domain; None when it does not converge.

    A parameter held on a domain bound (the descent direction points out of the
    domain) is fixed and Newton runs in the other one, so closest points on the
    boundary of a bounded patch converge too.
    """
    converged = 1e-12 * (1.0 + float(np.abs(point).max()))
    x0, y0, z0 = point.tolist()
    for _ in range(max_iter):
        # in floats: numpy's calls on 3-vectors cost more than this arithmetic
        (px, py, pz), s_u, s_v, s_uu, s_uv, s_vv = surface._point_derivative_floats(u, v)
        dx, dy, dz = px - x0, py - y0, pz - z0
        # the gradient (diff · S_u, diff · S_v), diff · the second partials, and the metric
        g_u = s_u[0] * dx + s_u[1] * dy + s_u[2] * dz
        g_v = s_v[0] * dx + s_v[1] * dy + s_v[2] * dz
        c_uu = s_uu[0] * dx + s_uu[1] * dy + s_uu[2] * dz
        c_uv = s_uv[0] * dx + s_uv[1] * dy + s_uv[2] * dz
        c_vv = s_vv[0] * dx + s_vv[1] * dy + s_vv[2] * dz
        e = s_u[0] * s_u[0] + s_u[1] * s_u[1] + s_u[2] * s_u[2]
        f = s_u[0] * s_v[0] + s_u[1] * s_v[1] + s_u[2] * s_v[2]
        g = s_v[0] * s_v[0] + s_v[1] * s_v[1] + s_v[2] * s_v[2]
        h_uu, h_uv, h_vv = e + c_uu, f + c_uv, g + c_vv
        det = h_uu * h_vv - h_uv * h_uv
        held_u, held_v = (False, False) if extend else _at_bound(surface, u, v, g_u, g_v)
        if held_u and held_v:
            return u, v  # a corner of the domain is the constrained minimum
        if held_u or held_v:
            # One-dimensional Newton along the boundary in the free parameter.
            grad, hess, metric = (g_v, h_vv, g) if held_u else (g_u, h_uu, e)
            if metric <= 0.0:
                return None
            step = -grad / (hess if hess > 0.0 and math.isfinite(hess) else metric)
            step_u, step_v = (0.0, step) if held_u else (step, 0.0)
        elif det <= 0.0 or not math.isfinite(det):
            # Not a local minimum model: fall back to a gradient step scaled by the metric.
            if e <= 0.0 or g <= 0.0:
                return None
            step_u, step_v = -g_u / e, -g_v / g
        else:
            step_u = -(h_vv * g_u - h_uv * g_v) / det
            step_v = -(h_uu * g_v - h_uv * g_u) / det
        u_new, v_new = (u + step_u, v + step_v) if extend else _clamp_to_domain(surface, u + step_u, v + step_v)
        moved = math.hypot((u_new - u) * math.sqrt(e), (v_new - v) * math.sqrt(g))
        u, v = u_new, v_new
        if moved <= converged:
            return u, v
    return None


def _grid_starts(surface: SurfaceBase, point: FloatArray, n: int = 24,
                 count: int = 4) -> Tuple[list, list]:
    """Start parameters from a grid (see ``_grid_parameters``): the ``count`` grid points
    nearest to ``point`` and the ``count`` nearest grid-local minima; then, apart, the
    ``count`` nearest minima along the grid's edges not among those."""
    umin, umax, vmin, vmax = surface.domain
    if not all(math.isfinite(x) for x in (umin, umax, vmin, vmax)):
        raise ProjectionError(
            f"{type(surface).__name__}: a projection without a starting guess needs a finite domain"
        )
    us, vs = surface._grid_parameters(n)
    uu, vv = np.meshgrid(us, vs, indexing="ij")
    pts = surface._derivatives(uu, vv).point
    dist2 = np.sum((pts - point) ** 2, axis=-1)
    # Discrete local minima of the distance (each may lead to a different basin), nearest first.
    n_u, n_v = dist2.shape
    padded = np.pad(dist2, 1, constant_values=np.inf)
    neighbours = np.min([padded[1 + di:n_u + 1 + di, 1 + dj:n_v + 1 + dj]
                         for di in (-1, 0, 1) for dj in (-1, 0, 1) if di or dj], axis=0)
    minima = np.flatnonzero(dist2 <= neighbours)
    # And those along each edge of the grid: a closest point on the boundary (in a narrow
    # basin against it) need not be a minimum of the whole grid.
    flat = dist2.ravel()
    index = np.arange(flat.size).reshape(n_u, n_v)
    edge_minima = []
    for edge in (index[0], index[-1], index[:, 0], index[:, -1]):
        line = np.pad(flat[edge], 1, constant_values=np.inf)
        edge_minima.extend(edge[(line[1:-1] <= line[:-2]) & (line[1:-1] <= line[2:])])
    edge_minima = np.array(edge_minima, dtype=int)
    nearest = np.argsort(dist2, axis=None)[:count]
    order = dict.fromkeys(list(nearest) + list(minima[np.argsort(flat[minima])][:count]))
    on_edges = [k for k in edge_minima[np.argsort(flat[edge_minima])][:count] if k not in order]
    return ([(float(us[k // n_v]), float(vs[k % n_v])) for k in order],
            [(float(us[k // n_v]), float(vs[k % n_v])) for k in on_edges])


def _grid_start(surface: SurfaceBase, point: FloatArray, n: int = 24) -> Tuple[float, float]:
    return _grid_starts(surface, point, n, 1)[0][0]


def _minimise_from(surface: SurfaceBase, point: FloatArray, u: float,
                   v: float) -> Optional[Tuple[float, float]]:
    """Bounded quasi-Newton on ½|P − X|² (robust where Newton is not, e.g. on a C0 crease)."""
    from scipy.optimize import minimize

    umin, umax, vmin, vmax = surface.domain
    pu, pv = surface.periods
    bounds = [(None, None) if pu is not None else (umin, umax),
              (None, None) if pv is not None else (vmin, vmax)]

    def objective(x: FloatArray) -> Tuple[float, FloatArray]:
        d = surface._point_derivatives(float(x[0]), float(x[1]))
        diff = d.point - point
        return 0.5 * float(diff @ diff), np.array([diff @ d.du, diff @ d.dv])

    res = minimize(objective, [u, v], jac=True, method="L-BFGS-B", bounds=bounds,
                   options={"ftol": 1e-16, "gtol": 1e-13, "maxiter": 500})
    if not np.all(np.isfinite(res.x)):
        return None
    # L-BFGS-B stops on its own criteria (they vary with rounding); polish with Newton
    # from its answer when that converges, which it does away from creases.  The polished
    # point is kept unless it is farther by more than rounding: L-BFGS-B's unconverged
    # answer can be nearer by an ulp, and then won over converged Newton answers.
    polished = _newton_from(surface, point, float(res.x[0]), float(res.x[1]), max_iter=8)
    if polished is not None:
        d_new = surface._point_derivatives(*polished).point - point
        d_old = surface._point_derivatives(float(res.x[0]), float(res.x[1])).point - point
        if float(d_new @ d_new) <= float(d_old @ d_old) * (1.0 + 1e-12):
            return polished
    return float(res.x[0]), float(res.x[1])


def newton_project(surface: SurfaceBase, point: FloatArray,
                   guess: Optional[ArrayLike] = None, extend: bool = False) -> Projection:
    """Closest point by Newton iteration, with grid starts and a bounded minimiser as fallback.

    With a ``guess`` the local closest point near it is returned when Newton converges
    from there; otherwise the nearest of several grid starts' results (the global
    closest point in all but contrived cases).

    Raises:
        ProjectionError: when no start converges.

    With ``extend`` and a guess, Newton runs on the surface's natural extension past its
    domain (a marching foot point may leave the face; the march then stops).
    """
    def finish(uv_pair: Tuple[float, float]) -> Projection:
        uv = np.array(uv_pair)
        foot = surface._point_derivatives(*uv_pair).point
        return Projection(uv, foot, float(np.linalg.norm(point - foot)))

    if guess is not None:
        start = tuple(float(x) for x in np.asarray(guess, dtype=float)[:2])
        result = _newton_from(surface, point, *start, extend=extend)
        if result is not None:
            return finish(result)
    starts, edge_starts = _grid_starts(surface, point)
    results = [_newton_from(surface, point, *start) or _minimise_from(surface, point, *start) for start in starts]
    # The edge minima are a second look, by Newton only (the minimiser costs much there and finds little).
    results += [_newton_from(surface, point, *start) for start in edge_starts]
    candidates = [finish(result) for result in results if result is not None]
    if not candidates:
        raise ProjectionError(
            f"{type(surface).__name__}: projection of point {point.tolist()} did not converge"
        )
    return min(candidates, key=lambda candidate: candidate.distance)
