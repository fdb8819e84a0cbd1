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
from typing import NamedTuple, Optional, Protocol, Tuple, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ProjectionError

FloatArray = np.ndarray
Domain = Tuple[float, float, float, float]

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

    def project(self, point: ArrayLike, guess: Optional[ArrayLike] = None) -> Projection: ...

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
    """

    def _derivatives(self, u: FloatArray, v: FloatArray) -> SurfaceDerivatives:  # pragma: no cover
        raise NotImplementedError

    # sense and trim are declared by each subclass as dataclass fields (last, with defaults).

    @property
    def domain(self) -> Domain:  # pragma: no cover - overridden
        raise NotImplementedError

    @property
    def periods(self) -> Tuple[Optional[float], Optional[float]]:
        return (None, None)

    # -- evaluation -------------------------------------------------------------------
    def derivatives(self, uv: ArrayLike) -> SurfaceDerivatives:
        """Point and partials up to second order at uv, shape (2,) or (n, 2)."""
        uv = np.asarray(uv, dtype=float)
        return self._derivatives(uv[..., 0], uv[..., 1])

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
        u, v = (float(x) for x in np.asarray(uv, dtype=float)[:2])
        trim = getattr(self, "trim", None)
        if trim is not None:
            return bool(trim.contains(u, v, tol))
        umin, umax, vmin, vmax = self.domain
        pu, pv = self.periods
        inside_u = pu is not None or (umin - tol <= u <= umax + tol)
        inside_v = pv is not None or (vmin - tol <= v <= vmax + tol)
        return bool(inside_u and inside_v)

    # -- projection ---------------------------------------------------------------------
    def project(self, point: ArrayLike, guess: Optional[ArrayLike] = None) -> Projection:
        """The closest point to ``point``: Newton from ``guess``, grid start as fallback."""
        return newton_project(self, np.asarray(point, dtype=float), guess)


def unit_normal(d: SurfaceDerivatives, sense: int) -> FloatArray:
    """Oriented unit normal from the first partials."""
    n = np.cross(d.du, d.dv)
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    return sense * n / length


def _clamp_to_domain(surface: SurfaceBase, u: float, v: float) -> Tuple[float, float]:
    umin, umax, vmin, vmax = surface.domain
    pu, pv = surface.periods
    if pu is None and math.isfinite(umin):
        u = min(max(u, umin), umax)
    if pv is None and math.isfinite(vmin):
        v = min(max(v, vmin), vmax)
    return u, v


def _newton_from(surface: SurfaceBase, point: FloatArray, u: float, v: float,
                 max_iter: int = 40) -> Optional[Tuple[float, float]]:
    """Newton on ½|P(u,v) − X|² from (u, v); None when it does not converge."""
    for _ in range(max_iter):
        d = surface._derivatives(np.array(u), np.array(v))
        diff = d.point - point
        g_u = float(diff @ d.du)
        g_v = float(diff @ d.dv)
        h_uu = float(d.du @ d.du + diff @ d.duu)
        h_uv = float(d.du @ d.dv + diff @ d.duv)
        h_vv = float(d.dv @ d.dv + diff @ d.dvv)
        det = h_uu * h_vv - h_uv * h_uv
        if det <= 0.0 or not math.isfinite(det):
            # Not a local minimum model: fall back to a gradient step scaled by the metric.
            e = float(d.du @ d.du)
            g = float(d.dv @ d.dv)
            if e <= 0.0 or g <= 0.0:
                return None
            step_u, step_v = -g_u / e, -g_v / g
        else:
            step_u = -(h_vv * g_u - h_uv * g_v) / det
            step_v = -(h_uu * g_v - h_uv * g_u) / det
        u_new, v_new = _clamp_to_domain(surface, u + step_u, v + step_v)
        moved = math.hypot((u_new - u) * math.sqrt(float(d.du @ d.du)),
                           (v_new - v) * math.sqrt(float(d.dv @ d.dv)))
        u, v = u_new, v_new
        if moved <= 1e-15 * (1.0 + float(np.abs(point).max())):
            return u, v
    return None


def _grid_start(surface: SurfaceBase, point: FloatArray, n: int = 24) -> Tuple[float, float]:
    umin, umax, vmin, vmax = surface.domain
    if not all(math.isfinite(x) for x in (umin, umax, vmin, vmax)):
        raise ProjectionError(
            f"{type(surface).__name__}: a projection without a starting guess needs a finite domain"
        )
    us = np.linspace(umin, umax, n)
    vs = np.linspace(vmin, vmax, n)
    uu, vv = np.meshgrid(us, vs, indexing="ij")
    pts = surface._derivatives(uu, vv).point
    k = int(np.argmin(np.sum((pts - point) ** 2, axis=-1)))
    i, j = divmod(k, n)
    return float(us[i]), float(vs[j])


def newton_project(surface: SurfaceBase, point: FloatArray,
                   guess: Optional[ArrayLike] = None) -> Projection:
    """Closest point by Newton iteration with a grid-search fallback.

    Raises:
        ProjectionError: when neither the guess nor the grid start converges.
    """
    if guess is not None:
        start = tuple(float(x) for x in np.asarray(guess, dtype=float)[:2])
        from_grid = False
    else:
        start = _grid_start(surface, point)
        from_grid = True
    while True:
        result = _newton_from(surface, point, *start)
        if result is not None:
            uv = np.array(result)
            foot = surface._derivatives(uv[0], uv[1]).point
            return Projection(uv, foot, float(np.linalg.norm(point - foot)))
        if from_grid:
            break
        start = _grid_start(surface, point)
        from_grid = True
    raise ProjectionError(
        f"{type(surface).__name__}: projection of point {point.tolist()} did not converge"
    )
