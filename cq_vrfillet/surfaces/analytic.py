"""Closed-form numpy evaluators: plane, cylinder, cone, sphere, torus.

Each follows OCCT's parametrisation of the matching ``gp`` primitive on a frame
(origin, X, Y, Z) — Z may be X × Y or its opposite, as in a left-handed ``gp_Ax3`` —
so a face's raw parameters mean the same here and in OCCT:

- plane:    P(u, v) = O + u X + v Y
- cylinder: P(u, v) = O + R e(u) + v Z
- cone:     P(u, v) = O + (R + v sin a) e(u) + v cos a Z
- sphere:   P(u, v) = O + R cos v e(u) + R sin v Z
- torus:    P(u, v) = O + (R + r cos v) e(u) + r sin v Z

with e(u) = cos u X + sin u Y.  Projections are closed forms; the periodic angle is
returned as the representative nearest the guess, which unwraps it along a march.
A single point, as a march asks for, is evaluated in scalar arithmetic: the point and
its partials as combinations of the frame's O, X, Y, Z (:meth:`Frame.combine`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from ..errors import SurfaceError
from .base import TWO_PI, Domain, Projection, SurfaceBase, SurfaceDerivatives, wrap_near

INF = math.inf


def _unit(vector: ArrayLike, what: str) -> np.ndarray:
    vec = np.asarray(vector, dtype=float).reshape(3)
    length = float(np.linalg.norm(vec))
    if not math.isfinite(length) or length < 1e-300:
        raise SurfaceError(f"{what} must be a non-zero finite 3-vector, got {vec.tolist()}")
    return vec / length


@dataclass(frozen=True)
class Frame:
    """An orthonormal frame (origin, X, Y, Z); Z = ±(X × Y)."""

    origin: np.ndarray
    x_dir: np.ndarray
    y_dir: np.ndarray
    z_dir: np.ndarray
    _basis: np.ndarray = field(init=False, repr=False, compare=False)  # rows O, X, Y, Z

    def __post_init__(self) -> None:
        basis = np.array([self.origin, self.x_dir, self.y_dir, self.z_dir], dtype=float)
        basis.setflags(write=False)
        object.__setattr__(self, "_basis", basis)

    @staticmethod
    def make(origin: ArrayLike = (0, 0, 0), z_dir: ArrayLike = (0, 0, 1),
             x_dir: Optional[ArrayLike] = None, y_dir: Optional[ArrayLike] = None) -> "Frame":
        """A frame from an origin, an axis Z and a reference direction X (made orthogonal).

        Y defaults to Z × X (a right-handed frame); give ``y_dir`` for a left-handed one.
        """
        z = _unit(z_dir, "frame axis z_dir")
        if x_dir is None:
            helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
            x_dir = helper - (helper @ z) * z
        x = np.asarray(x_dir, dtype=float)
        x = _unit(x - (x @ z) * z, "frame reference direction x_dir")
        y = np.cross(z, x)
        if y_dir is not None and float(np.dot(y_dir, y)) < 0.0:
            y = -y
        o = np.asarray(origin, dtype=float).reshape(3)
        return Frame(o, x, y, z)

    def radial(self, u: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """e(u) and e'(u), shape (..., 3)."""
        c = np.cos(u)[..., None]
        s = np.sin(u)[..., None]
        return c * self.x_dir + s * self.y_dir, -s * self.x_dir + c * self.y_dir

    def local(self, point: np.ndarray) -> Tuple[float, float, float]:
        """Coordinates of a point in the frame."""
        x, y, z = (self._basis[1:] @ (point - self.origin)).tolist()
        return x, y, z

    def combine(self, coefficients: list) -> np.ndarray:
        """Rows c_O O + c_X X + c_Y Y + c_Z Z, one for each (c_O, c_X, c_Y, c_Z); shape (rows, 3).

        c_O is 1 for a point and 0 for a vector of the frame.
        """
        return np.array(coefficients) @ self._basis


def _zeros_like_points(u: np.ndarray) -> np.ndarray:
    return np.zeros(np.shape(u) + (3,))


def _constant_rows(vector: np.ndarray, shape: tuple) -> np.ndarray:
    """``vector`` repeated to ``shape`` (..., 3), read-only as a broadcast view would be
    (numpy's ``broadcast_to`` costs a few microseconds of Python a call)."""
    out = np.empty(shape)
    out[...] = vector
    out.flags.writeable = False
    return out


def _guess_u(guess: Optional[ArrayLike]) -> Optional[float]:
    return None if guess is None else float(np.asarray(guess, dtype=float)[0])


def _finish(surface: SurfaceBase, point: np.ndarray, u: float, v: float) -> Projection:
    foot = surface._point_derivatives(u, v).point
    gap = point - foot
    return Projection(np.array([u, v]), foot, math.sqrt(float(gap @ gap)))


_ZERO_VECTOR = (0.0, 0.0, 0.0, 0.0)  # (c_O, c_X, c_Y, c_Z) of the zero vector, for Frame.combine


def _angle(y: float, x: float, guess: Optional[float]) -> float:
    u = math.atan2(y, x)
    return wrap_near(u, guess, TWO_PI) if guess is not None else u


@dataclass(frozen=True)
class Plane(SurfaceBase):
    """P(u, v) = O + u X + v Y."""

    frame: Frame
    bounds: Domain = (-INF, INF, -INF, INF)
    sense: int = 1
    trim: Any = field(default=None, compare=False, repr=False)

    @staticmethod
    def through(origin: ArrayLike, normal: ArrayLike, x_dir: Optional[ArrayLike] = None,
                bounds: Domain = (-INF, INF, -INF, INF)) -> "Plane":
        """The plane through ``origin`` whose natural normal X × Y is ``normal``."""
        return Plane(Frame.make(origin, normal, x_dir), bounds)

    def _derivatives(self, u: np.ndarray, v: np.ndarray) -> SurfaceDerivatives:
        f = self.frame
        uu = np.asarray(u)[..., None]
        vv = np.asarray(v)[..., None]
        zero = _zeros_like_points(u)
        du = _constant_rows(f.x_dir, zero.shape)
        dv = _constant_rows(f.y_dir, zero.shape)
        return SurfaceDerivatives(f.origin + uu * f.x_dir + vv * f.y_dir, du, dv, zero, zero, zero)

    def _evaluate_point(self, u: float, v: float) -> SurfaceDerivatives:
        return SurfaceDerivatives(*self.frame.combine([
            (1.0, u, v, 0.0),  # O + u X + v Y
            (0.0, 1.0, 0.0, 0.0),  # X
            (0.0, 0.0, 1.0, 0.0),  # Y
            _ZERO_VECTOR, _ZERO_VECTOR, _ZERO_VECTOR]))

    def normal(self, uv: ArrayLike) -> np.ndarray:
        """The unit normal; at one parameter pair the same read-only array every time.

        It is ``unit_normal`` of the partials X and Y, which are the same at every (u, v):
        computed at the first pair asked and kept (a march asks at every projection).
        """
        if np.shape(uv) != (2,):
            return super().normal(uv)
        n = self.__dict__.get("_unit_normal")
        if n is None:
            n = super().normal(uv)
            n.flags.writeable = False
            object.__setattr__(self, "_unit_normal", n)
        return n

    def project(self, point: ArrayLike, guess: Optional[ArrayLike] = None, extend: bool = False) -> Projection:
        point = np.asarray(point, dtype=float)
        x, y, _ = self.frame.local(point)
        return _finish(self, point, x, y)

    def project_points(self, points: ArrayLike, guesses: ArrayLike, extend: bool = False) -> np.ndarray:
        d = np.asarray(points, dtype=float) - self.frame.origin
        return np.column_stack([d @ self.frame.x_dir, d @ self.frame.y_dir])


@dataclass(frozen=True)
class Cylinder(SurfaceBase):
    """P(u, v) = O + R e(u) + v Z; u periodic with period 2π."""

    frame: Frame
    radius: float
    bounds: Domain = (0.0, TWO_PI, -INF, INF)
    sense: int = 1
    trim: Any = field(default=None, compare=False, repr=False)
    PERIODS = (TWO_PI, None)  # class constant (not a field): the parameters' periods

    def __post_init__(self) -> None:
        if not (self.radius > 0.0 and math.isfinite(self.radius)):
            raise SurfaceError(f"Cylinder radius must be finite and > 0, got {self.radius!r}")

    def _derivatives(self, u: np.ndarray, v: np.ndarray) -> SurfaceDerivatives:
        f, r = self.frame, self.radius
        e, de = f.radial(np.asarray(u, dtype=float))
        vv = np.asarray(v)[..., None]
        zero = _zeros_like_points(u)
        return SurfaceDerivatives(
            f.origin + r * e + vv * f.z_dir, r * de, _constant_rows(f.z_dir, zero.shape), -r * e, zero, zero
        )

    def _evaluate_point(self, u: float, v: float) -> SurfaceDerivatives:
        r, c, s = self.radius, math.cos(u), math.sin(u)
        return SurfaceDerivatives(*self.frame.combine([
            (1.0, r * c, r * s, v),  # O + R e + v Z
            (0.0, -r * s, r * c, 0.0),  # R e'
            (0.0, 0.0, 0.0, 1.0),  # Z
            (0.0, -r * c, -r * s, 0.0),  # −R e
            _ZERO_VECTOR, _ZERO_VECTOR]))

    def project(self, point: ArrayLike, guess: Optional[ArrayLike] = None, extend: bool = False) -> Projection:
        point = np.asarray(point, dtype=float)
        x, y, z = self.frame.local(point)
        return _finish(self, point, _angle(y, x, _guess_u(guess)), z)

    def project_points(self, points: ArrayLike, guesses: ArrayLike, extend: bool = False) -> np.ndarray:
        d = np.asarray(points, dtype=float) - self.frame.origin
        u = np.arctan2(d @ self.frame.y_dir, d @ self.frame.x_dir)
        return np.column_stack([wrap_near(u, np.asarray(guesses, dtype=float)[:, 0], TWO_PI), d @ self.frame.z_dir])


@dataclass(frozen=True)
class Cone(SurfaceBase):
    """P(u, v) = O + (R + v sin a) e(u) + v cos a Z; a the semi-angle, |a| < π/2."""

    frame: Frame
    radius: float
    semi_angle: float
    bounds: Domain = (0.0, TWO_PI, -INF, INF)
    sense: int = 1
    trim: Any = field(default=None, compare=False, repr=False)
    PERIODS = (TWO_PI, None)  # class constant (not a field): the parameters' periods

    def __post_init__(self) -> None:
        if not (self.radius >= 0.0 and math.isfinite(self.radius)):
            raise SurfaceError(f"Cone reference radius must be finite and >= 0, got {self.radius!r}")
        if not (0.0 < abs(self.semi_angle) < 0.5 * math.pi):
            raise SurfaceError(f"Cone semi-angle must satisfy 0 < |a| < pi/2, got {self.semi_angle!r}")

    def _derivatives(self, u: np.ndarray, v: np.ndarray) -> SurfaceDerivatives:
        f = self.frame
        sa, ca = math.sin(self.semi_angle), math.cos(self.semi_angle)
        e, de = f.radial(np.asarray(u, dtype=float))
        vv = np.asarray(v, dtype=float)[..., None]
        rho = self.radius + vv * sa
        zero = _zeros_like_points(u)
        return SurfaceDerivatives(
            f.origin + rho * e + (vv * ca) * f.z_dir,
            rho * de,
            sa * e + ca * f.z_dir,
            -rho * e,
            sa * de,
            zero,
        )

    def _evaluate_point(self, u: float, v: float) -> SurfaceDerivatives:
        sa, ca = math.sin(self.semi_angle), math.cos(self.semi_angle)
        c, s = math.cos(u), math.sin(u)
        rho = self.radius + v * sa
        return SurfaceDerivatives(*self.frame.combine([
            (1.0, rho * c, rho * s, v * ca),  # O + ρ e + v cos a Z
            (0.0, -rho * s, rho * c, 0.0),  # ρ e'
            (0.0, sa * c, sa * s, ca),  # sin a e + cos a Z
            (0.0, -rho * c, -rho * s, 0.0),  # −ρ e
            (0.0, -sa * s, sa * c, 0.0),  # sin a e'
            _ZERO_VECTOR]))

    def project(self, point: ArrayLike, guess: Optional[ArrayLike] = None, extend: bool = False) -> Projection:
        point = np.asarray(point, dtype=float)
        x, y, z = self.frame.local(point)
        sa, ca = math.sin(self.semi_angle), math.cos(self.semi_angle)
        rho_p = math.hypot(x, y)
        u0 = _angle(y, x, _guess_u(guess))
        best = None
        # Both nappes: the meridian half-plane at u holds the point at (rho_p, z),
        # the one at u + π at (−rho_p, z); the generator there is (R + v sin a, v cos a).
        for u, rho in ((u0, rho_p), (u0 + math.pi, -rho_p)):
            v = (rho - self.radius) * sa + z * ca
            gap = abs((rho - self.radius) * ca - z * sa)
            if best is None or gap < best[0] - 1e-15:
                best = (gap, u, v)
        _, u, v = best
        if guess is not None:
            u = wrap_near(u, _guess_u(guess), TWO_PI)
        return _finish(self, point, u, v)


@dataclass(frozen=True)
class Sphere(SurfaceBase):
    """P(u, v) = O + R cos v e(u) + R sin v Z, v in [−π/2, π/2]."""

    frame: Frame
    radius: float
    bounds: Domain = (0.0, TWO_PI, -0.5 * math.pi, 0.5 * math.pi)
    sense: int = 1
    trim: Any = field(default=None, compare=False, repr=False)
    PERIODS = (TWO_PI, None)  # class constant (not a field): the parameters' periods

    def __post_init__(self) -> None:
        if not (self.radius > 0.0 and math.isfinite(self.radius)):
            raise SurfaceError(f"Sphere radius must be finite and > 0, got {self.radius!r}")

    def _derivatives(self, u: np.ndarray, v: np.ndarray) -> SurfaceDerivatives:
        f, r = self.frame, self.radius
        e, de = f.radial(np.asarray(u, dtype=float))
        cv = np.cos(v)[..., None]
        sv = np.sin(v)[..., None]
        return SurfaceDerivatives(
            f.origin + r * cv * e + r * sv * f.z_dir,
            r * cv * de,
            -r * sv * e + r * cv * f.z_dir,
            -r * cv * e,
            -r * sv * de,
            -r * cv * e - r * sv * f.z_dir,
        )

    def _evaluate_point(self, u: float, v: float) -> SurfaceDerivatives:
        c, s = math.cos(u), math.sin(u)
        rc, rs = self.radius * math.cos(v), self.radius * math.sin(v)
        return SurfaceDerivatives(*self.frame.combine([
            (1.0, rc * c, rc * s, rs),  # O + R cos v e + R sin v Z
            (0.0, -rc * s, rc * c, 0.0),  # R cos v e'
            (0.0, -rs * c, -rs * s, rc),  # −R sin v e + R cos v Z
            (0.0, -rc * c, -rc * s, 0.0),  # −R cos v e
            (0.0, rs * s, -rs * c, 0.0),  # −R sin v e'
            (0.0, -rc * c, -rc * s, -rs)]))  # −R cos v e − R sin v Z

    def project(self, point: ArrayLike, guess: Optional[ArrayLike] = None, extend: bool = False) -> Projection:
        point = np.asarray(point, dtype=float)
        x, y, z = self.frame.local(point)
        u = _angle(y, x, _guess_u(guess))
        return _finish(self, point, u, math.atan2(z, math.hypot(x, y)))


@dataclass(frozen=True)
class Torus(SurfaceBase):
    """P(u, v) = O + (R + r cos v) e(u) + r sin v Z; both parameters periodic."""

    frame: Frame
    major_radius: float
    minor_radius: float
    bounds: Domain = (0.0, TWO_PI, 0.0, TWO_PI)
    sense: int = 1
    trim: Any = field(default=None, compare=False, repr=False)
    PERIODS = (TWO_PI, TWO_PI)  # class constant (not a field): the parameters' periods

    def __post_init__(self) -> None:
        if not (self.minor_radius > 0.0 and math.isfinite(self.minor_radius)):
            raise SurfaceError(f"Torus minor radius must be finite and > 0, got {self.minor_radius!r}")
        if not math.isfinite(self.major_radius):
            raise SurfaceError(f"Torus major radius must be finite, got {self.major_radius!r}")

    def _derivatives(self, u: np.ndarray, v: np.ndarray) -> SurfaceDerivatives:
        f, big, small = self.frame, self.major_radius, self.minor_radius
        e, de = f.radial(np.asarray(u, dtype=float))
        cv = np.cos(v)[..., None]
        sv = np.sin(v)[..., None]
        rho = big + small * cv
        return SurfaceDerivatives(
            f.origin + rho * e + small * sv * f.z_dir,
            rho * de,
            -small * sv * e + small * cv * f.z_dir,
            -rho * e,
            -small * sv * de,
            -small * cv * e - small * sv * f.z_dir,
        )

    def _evaluate_point(self, u: float, v: float) -> SurfaceDerivatives:
        c, s = math.cos(u), math.sin(u)
        rc, rs = self.minor_radius * math.cos(v), self.minor_radius * math.sin(v)
        rho = self.major_radius + rc
        return SurfaceDerivatives(*self.frame.combine([
            (1.0, rho * c, rho * s, rs),  # O + ρ e + r sin v Z
            (0.0, -rho * s, rho * c, 0.0),  # ρ e'
            (0.0, -rs * c, -rs * s, rc),  # −r sin v e + r cos v Z
            (0.0, -rho * c, -rho * s, 0.0),  # −ρ e
            (0.0, rs * s, -rs * c, 0.0),  # −r sin v e'
            (0.0, -rc * c, -rc * s, -rs)]))  # −r cos v e − r sin v Z

    def project(self, point: ArrayLike, guess: Optional[ArrayLike] = None, extend: bool = False) -> Projection:
        point = np.asarray(point, dtype=float)
        x, y, z = self.frame.local(point)
        u = _angle(y, x, _guess_u(guess))
        v = math.atan2(z, math.hypot(x, y) - self.major_radius)
        if guess is not None:
            v = wrap_near(v, float(np.asarray(guess, dtype=float)[1]), TWO_PI)
        return _finish(self, point, u, v)
