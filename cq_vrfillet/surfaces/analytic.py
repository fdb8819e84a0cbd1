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
its partials as combinations of the frame's O, X, Y, Z (:meth:`Frame.point`,
:meth:`Frame.vector`), in floats for the scalar loops and as arrays from those.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from ..errors import SurfaceError
from .base import (TWO_PI, Domain, PointFloats, Projection, SurfaceBase, SurfaceDerivatives, Vec3,
                   derivatives_from_floats, wrap_near)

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
    _rows: Tuple[Vec3, Vec3, Vec3, Vec3] = field(init=False, repr=False, compare=False)  # the same, floats

    def __post_init__(self) -> None:
        basis = np.array([self.origin, self.x_dir, self.y_dir, self.z_dir], dtype=float)
        basis.setflags(write=False)
        object.__setattr__(self, "_basis", basis)
        object.__setattr__(self, "_rows", tuple(tuple(row) for row in basis.tolist()))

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

    def local(self, point: ArrayLike) -> Vec3:
        """Coordinates of a point (an array (3,) or three floats) in the frame."""
        (o0, o1, o2), (x0, x1, x2), (y0, y1, y2), (z0, z1, z2) = self._rows
        p0, p1, p2 = point.tolist() if isinstance(point, np.ndarray) else point
        d0, d1, d2 = p0 - o0, p1 - o1, p2 - o2
        return x0 * d0 + x1 * d1 + x2 * d2, y0 * d0 + y1 * d1 + y2 * d2, z0 * d0 + z1 * d1 + z2 * d2

    def vector(self, c_x: float, c_y: float, c_z: float) -> Vec3:
        """c_X X + c_Y Y + c_Z Z as floats."""
        _, (x0, x1, x2), (y0, y1, y2), (z0, z1, z2) = self._rows
        return c_x * x0 + c_y * y0 + c_z * z0, c_x * x1 + c_y * y1 + c_z * z1, c_x * x2 + c_y * y2 + c_z * z2

    def point(self, c_x: float, c_y: float, c_z: float) -> Vec3:
        """O + c_X X + c_Y Y + c_Z Z as floats."""
        o0, o1, o2 = self._rows[0]
        v0, v1, v2 = self.vector(c_x, c_y, c_z)
        return o0 + v0, o1 + v1, o2 + v2


def _zeros_like_points(u: np.ndarray) -> np.ndarray:
    return np.zeros(np.shape(u) + (3,))


def _constant_rows(vector: np.ndarray, shape: tuple) -> np.ndarray:
    """``vector`` repeated to ``shape`` (..., 3), read-only as a broadcast view would be
    (numpy's ``broadcast_to`` costs a few microseconds of Python a call)."""
    out = np.empty(shape)
    out[...] = vector
    out.flags.writeable = False
    return out


def _guess_pair(guess: Optional[ArrayLike]) -> Optional[Tuple[float, float]]:
    if guess is None:
        return None
    u, v = np.asarray(guess, dtype=float)[:2].tolist()
    return u, v


def _finish(surface: SurfaceBase, point: np.ndarray, u: float, v: float) -> Projection:
    foot = surface._point_derivatives(u, v).point
    gap = point - foot
    return Projection(np.array([u, v]), foot, math.sqrt(float(gap @ gap)))


_ZERO3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class _ClosedForm(SurfaceBase):
    """What the closed forms share: a projection from the point's frame coordinates
    (``_closest_parameters``), and a single point in floats (``_evaluate_point_floats``)."""

    def _closest_parameters(self, local: Vec3, guess: Optional[Tuple[float, float]]) -> Tuple[float, float]:
        raise NotImplementedError  # pragma: no cover

    def _evaluate_point(self, u: float, v: float) -> SurfaceDerivatives:
        return derivatives_from_floats(self._point_derivative_floats(u, v))

    def project(self, point: ArrayLike, guess: Optional[ArrayLike] = None, extend: bool = False) -> Projection:
        point = np.asarray(point, dtype=float)
        u, v = self._closest_parameters(self.frame.local(point), _guess_pair(guess))  # type: ignore[attr-defined]
        return _finish(self, point, u, v)

    def _foot_and_normal(self, point: Vec3, guess: Tuple[float, float],
                         extend: bool = False) -> Tuple[Tuple[float, float], Vec3, Vec3]:
        u, v = self._closest_parameters(self.frame.local(point), guess)  # type: ignore[attr-defined]
        return (u, v), self._point_derivative_floats(u, v)[0], self._normal_floats(u, v)


def _angle(y: float, x: float, guess: Optional[float]) -> float:
    u = math.atan2(y, x)
    return wrap_near(u, guess, TWO_PI) if guess is not None else u


@dataclass(frozen=True)
class Plane(_ClosedForm):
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

    def _evaluate_point_floats(self, u: float, v: float) -> PointFloats:
        f = self.frame
        _, x, y, _ = f._rows
        return f.point(u, v, 0.0), x, y, _ZERO3, _ZERO3, _ZERO3  # O + u X + v Y, X, Y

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

    def _closest_parameters(self, local: Vec3, guess: Optional[Tuple[float, float]]) -> Tuple[float, float]:
        return local[0], local[1]

    def project_points(self, points: ArrayLike, guesses: ArrayLike, extend: bool = False) -> np.ndarray:
        d = np.asarray(points, dtype=float) - self.frame.origin
        return np.column_stack([d @ self.frame.x_dir, d @ self.frame.y_dir])


@dataclass(frozen=True)
class Cylinder(_ClosedForm):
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

    def _evaluate_point_floats(self, u: float, v: float) -> PointFloats:
        f, r, c, s = self.frame, self.radius, math.cos(u), math.sin(u)
        return (f.point(r * c, r * s, v),  # O + R e + v Z
                f.vector(-r * s, r * c, 0.0),  # R e'
                f._rows[3],  # Z
                f.vector(-r * c, -r * s, 0.0),  # −R e
                _ZERO3, _ZERO3)

    def _closest_parameters(self, local: Vec3, guess: Optional[Tuple[float, float]]) -> Tuple[float, float]:
        x, y, z = local
        return _angle(y, x, None if guess is None else guess[0]), z

    def project_points(self, points: ArrayLike, guesses: ArrayLike, extend: bool = False) -> np.ndarray:
        d = np.asarray(points, dtype=float) - self.frame.origin
        u = np.arctan2(d @ self.frame.y_dir, d @ self.frame.x_dir)
        return np.column_stack([wrap_near(u, np.asarray(guesses, dtype=float)[:, 0], TWO_PI), d @ self.frame.z_dir])


@dataclass(frozen=True)
class Cone(_ClosedForm):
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

    def _evaluate_point_floats(self, u: float, v: float) -> PointFloats:
        f = self.frame
        sa, ca = math.sin(self.semi_angle), math.cos(self.semi_angle)
        c, s = math.cos(u), math.sin(u)
        rho = self.radius + v * sa
        return (f.point(rho * c, rho * s, v * ca),  # O + ρ e + v cos a Z
                f.vector(-rho * s, rho * c, 0.0),  # ρ e'
                f.vector(sa * c, sa * s, ca),  # sin a e + cos a Z
                f.vector(-rho * c, -rho * s, 0.0),  # −ρ e
                f.vector(-sa * s, sa * c, 0.0),  # sin a e'
                _ZERO3)

    def _closest_parameters(self, local: Vec3, guess: Optional[Tuple[float, float]]) -> Tuple[float, float]:
        x, y, z = local
        sa, ca = math.sin(self.semi_angle), math.cos(self.semi_angle)
        rho_p = math.hypot(x, y)
        guess_u = None if guess is None else guess[0]
        u0 = _angle(y, x, guess_u)
        best = None
        # Both nappes: the meridian half-plane at u holds the point at (rho_p, z),
        # the one at u + π at (−rho_p, z); the generator there is (R + v sin a, v cos a).
        for u, rho in ((u0, rho_p), (u0 + math.pi, -rho_p)):
            v = (rho - self.radius) * sa + z * ca
            gap = abs((rho - self.radius) * ca - z * sa)
            if best is None or gap < best[0] - 1e-15:
                best = (gap, u, v)
        _, u, v = best
        if guess_u is not None:
            u = wrap_near(u, guess_u, TWO_PI)
        return u, v

    def project_points(self, points: ArrayLike, guesses: ArrayLike, extend: bool = False) -> np.ndarray:
        """:meth:`_closest_parameters` on the whole array: of the two nappes' generators in
        the point's meridian plane, the nearer."""
        d = np.asarray(points, dtype=float) - self.frame.origin
        x, y, z = d @ self.frame.x_dir, d @ self.frame.y_dir, d @ self.frame.z_dir
        sa, ca = math.sin(self.semi_angle), math.cos(self.semi_angle)
        rho = np.hypot(x, y)
        guess_u = np.asarray(guesses, dtype=float)[:, 0]
        u0 = wrap_near(np.arctan2(y, x), guess_u, TWO_PI)
        near_v, near_gap = (rho - self.radius) * sa + z * ca, np.abs((rho - self.radius) * ca - z * sa)
        far_v, far_gap = (-rho - self.radius) * sa + z * ca, np.abs((-rho - self.radius) * ca - z * sa)
        far = far_gap < near_gap - 1e-15
        u = wrap_near(np.where(far, u0 + math.pi, u0), guess_u, TWO_PI)
        return np.column_stack([u, np.where(far, far_v, near_v)])


@dataclass(frozen=True)
class Sphere(_ClosedForm):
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

    def _evaluate_point_floats(self, u: float, v: float) -> PointFloats:
        f = self.frame
        c, s = math.cos(u), math.sin(u)
        rc, rs = self.radius * math.cos(v), self.radius * math.sin(v)
        return (f.point(rc * c, rc * s, rs),  # O + R cos v e + R sin v Z
                f.vector(-rc * s, rc * c, 0.0),  # R cos v e'
                f.vector(-rs * c, -rs * s, rc),  # −R sin v e + R cos v Z
                f.vector(-rc * c, -rc * s, 0.0),  # −R cos v e
                f.vector(rs * s, -rs * c, 0.0),  # −R sin v e'
                f.vector(-rc * c, -rc * s, -rs))  # −R cos v e − R sin v Z

    def _closest_parameters(self, local: Vec3, guess: Optional[Tuple[float, float]]) -> Tuple[float, float]:
        x, y, z = local
        u = _angle(y, x, None if guess is None else guess[0])
        return u, math.atan2(z, math.hypot(x, y))

    def project_points(self, points: ArrayLike, guesses: ArrayLike, extend: bool = False) -> np.ndarray:
        d = np.asarray(points, dtype=float) - self.frame.origin
        x, y, z = d @ self.frame.x_dir, d @ self.frame.y_dir, d @ self.frame.z_dir
        u = wrap_near(np.arctan2(y, x), np.asarray(guesses, dtype=float)[:, 0], TWO_PI)
        return np.column_stack([u, np.arctan2(z, np.hypot(x, y))])


@dataclass(frozen=True)
class Torus(_ClosedForm):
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

    def _evaluate_point_floats(self, u: float, v: float) -> PointFloats:
        f = self.frame
        c, s = math.cos(u), math.sin(u)
        rc, rs = self.minor_radius * math.cos(v), self.minor_radius * math.sin(v)
        rho = self.major_radius + rc
        return (f.point(rho * c, rho * s, rs),  # O + ρ e + r sin v Z
                f.vector(-rho * s, rho * c, 0.0),  # ρ e'
                f.vector(-rs * c, -rs * s, rc),  # −r sin v e + r cos v Z
                f.vector(-rho * c, -rho * s, 0.0),  # −ρ e
                f.vector(rs * s, -rs * c, 0.0),  # −r sin v e'
                f.vector(-rc * c, -rc * s, -rs))  # −r cos v e − r sin v Z

    def _closest_parameters(self, local: Vec3, guess: Optional[Tuple[float, float]]) -> Tuple[float, float]:
        x, y, z = local
        u = _angle(y, x, None if guess is None else guess[0])
        v = math.atan2(z, math.hypot(x, y) - self.major_radius)
        if guess is not None:
            v = wrap_near(v, guess[1], TWO_PI)
        return u, v

    def project_points(self, points: ArrayLike, guesses: ArrayLike, extend: bool = False) -> np.ndarray:
        d = np.asarray(points, dtype=float) - self.frame.origin
        x, y, z = d @ self.frame.x_dir, d @ self.frame.y_dir, d @ self.frame.z_dir
        guesses = np.asarray(guesses, dtype=float)
        u = wrap_near(np.arctan2(y, x), guesses[:, 0], TWO_PI)
        v = wrap_near(np.arctan2(z, np.hypot(x, y) - self.major_radius), guesses[:, 1], TWO_PI)
        return np.column_stack([u, v])
