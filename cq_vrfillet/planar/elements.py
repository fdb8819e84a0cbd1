"""Oriented planar elements: points, rays (oriented lines) and cycles (oriented circles).

Conventions (the paper's Sect. 2.2):

- A :class:`Ray` ``[a, b, c]`` is the line ``a x + b y + c = 0`` with unit normal
  ``(a, b)`` and direction ``(b, -a)`` (the normal turned 90 degrees clockwise).
  ``a x + b y + c`` is the signed distance of ``(x, y)``: positive to the left of the
  ray seen along its direction. ``Ray(0, 1, 0)`` is the x-axis directed towards +x.
- A :class:`Cycle` ``(x, y, r)`` is the circle of centre ``(x, y)`` and radius ``|r|``,
  counter-clockwise when ``r > 0``, clockwise when ``r < 0``; ``r = 0`` is a point,
  which has both orientations.
- A :class:`Point` is a cycle of radius zero; it is kept as its own type because the
  solver treats "the circle passes through P" specially (no orientation to choose).

Two oriented elements are *tangent with orientation* when they touch and run in the
same direction at the contact: for a cycle and a ray, the signed distance of the centre
equals the signed radius; for two cycles, the distance of the centres equals
``|r1 - r2|``.

Offsets move an element to its *left* by a signed distance (a ray parallel to itself,
a counter-clockwise cycle inwards). Tangency is invariant under offsetting both
elements by the same distance (Theorem 3), which turns a "distance delta from E"
constraint into tangency to ``E.offset(delta)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Union

from cq_vrfillet.planar.errors import PlanarInputError

__all__ = [
    "Point",
    "Ray",
    "Cycle",
    "Element",
    "RigidMotion",
    "as_cycle",
    "tangency_residual",
]


def _finite(name: str, *values: float) -> None:
    for value in values:
        if not math.isfinite(value):
            raise PlanarInputError(f"{name}: coordinates must be finite, got {values!r}")


def _rotate(x: float, y: float, angle: float, about: tuple[float, float]) -> tuple[float, float]:
    cos_a, sin_a = math.cos(angle), math.sin(angle)
    dx, dy = x - about[0], y - about[1]
    return about[0] + cos_a * dx - sin_a * dy, about[1] + sin_a * dx + cos_a * dy


@dataclass(frozen=True)
class Point:
    """A point of the plane, the cycle of radius zero.

    Attributes:
        x: abscissa (model units).
        y: ordinate (model units).
    """

    x: float
    y: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", float(self.x))
        object.__setattr__(self, "y", float(self.y))
        _finite("Point", self.x, self.y)

    @property
    def center(self) -> tuple[float, float]:
        """The point as a pair ``(x, y)``."""
        return (self.x, self.y)

    @property
    def radius(self) -> float:
        """Zero: a point is the cycle of radius zero."""
        return 0.0

    def as_cycle(self) -> Cycle:
        """The cycle ``(x, y, 0)``."""
        return Cycle(self.x, self.y, 0.0)

    def reversed(self) -> Point:
        """The point itself (a point has both orientations)."""
        return self

    def offset(self, distance: float) -> Cycle:
        """The cycle of points at ``|distance|`` from this point, to its "left".

        Offsetting a point by ``distance`` gives ``Cycle(x, y, -distance)``, the same
        rule as for cycles: tangency to it means being at that distance from the point.
        """
        return Cycle(self.x, self.y, -float(distance))

    def translated(self, dx: float, dy: float = 0.0) -> Point:
        """The point moved by ``(dx, dy)`` (Proposition 4 with r = 0)."""
        return Point(self.x + dx, self.y + dy)

    def rotated(self, angle: float, about: tuple[float, float] = (0.0, 0.0)) -> Point:
        """The point turned counter-clockwise by ``angle`` (radians) about ``about``."""
        return Point(*_rotate(self.x, self.y, angle, about))


@dataclass(frozen=True)
class Ray:
    """An oriented line ``[a, b, c]``, normalised on construction to ``a² + b² = 1``.

    Attributes:
        a: x component of the unit normal (the normal points to the ray's left).
        b: y component of the unit normal.
        c: signed distance of the origin from the ray.

    Raises:
        PlanarInputError: if ``(a, b)`` is zero or a coefficient is not finite.
    """

    a: float
    b: float
    c: float

    def __post_init__(self) -> None:
        a, b, c = float(self.a), float(self.b), float(self.c)
        _finite("Ray", a, b, c)
        norm = math.hypot(a, b)
        if norm == 0.0 or not math.isfinite(1.0 / norm):
            raise PlanarInputError(f"Ray [{a}, {b}, {c}]: the normal (a, b) is zero")
        object.__setattr__(self, "a", a / norm)
        object.__setattr__(self, "b", b / norm)
        object.__setattr__(self, "c", c / norm)

    @classmethod
    def through_point_at_angle(cls, point: Point | tuple[float, float], angle: float) -> Ray:
        """The ray through ``point`` whose direction makes ``angle`` with +x.

        Args:
            point: a point of the ray.
            angle: direction angle, radians, counter-clockwise from the +x axis.
        """
        px, py = point.center if isinstance(point, Point) else (float(point[0]), float(point[1]))
        a, b = -math.sin(angle), math.cos(angle)
        return cls(a, b, -(a * px + b * py))

    @classmethod
    def through_points(
        cls, start: Point | tuple[float, float], end: Point | tuple[float, float]
    ) -> Ray:
        """The ray from ``start`` towards ``end`` (Proposition 1, normalised).

        Raises:
            PlanarInputError: if the two points coincide.
        """
        x1, y1 = start.center if isinstance(start, Point) else (float(start[0]), float(start[1]))
        x2, y2 = end.center if isinstance(end, Point) else (float(end[0]), float(end[1]))
        if x1 == x2 and y1 == y2:
            raise PlanarInputError(f"Ray.through_points: the points ({x1}, {y1}) coincide")
        return cls(y1 - y2, x2 - x1, x1 * y2 - x2 * y1)

    @property
    def normal(self) -> tuple[float, float]:
        """Unit normal ``(a, b)``, pointing to the left of the ray."""
        return (self.a, self.b)

    @property
    def direction(self) -> tuple[float, float]:
        """Unit direction ``(b, -a)``."""
        return (self.b, -self.a)

    @property
    def angle(self) -> float:
        """Direction angle, radians in (-pi, pi], counter-clockwise from +x."""
        return math.atan2(-self.a, self.b)

    @property
    def foot(self) -> tuple[float, float]:
        """The point of the ray closest to the origin, ``-c (a, b)``."""
        return (-self.c * self.a, -self.c * self.b)

    def signed_distance(self, x: float, y: float) -> float:
        """Signed distance of ``(x, y)``, positive to the left of the ray."""
        return self.a * x + self.b * y + self.c

    def reversed(self) -> Ray:
        """The same line with the opposite orientation, ``[-a, -b, -c]``."""
        return Ray(-self.a, -self.b, -self.c)

    def __neg__(self) -> Ray:
        return self.reversed()

    def offset(self, distance: float) -> Ray:
        """The parallel ray moved ``distance`` to its left, ``[a, b, c - distance]``."""
        return Ray(self.a, self.b, self.c - float(distance))

    def translated(self, dx: float, dy: float = 0.0) -> Ray:
        """The ray moved by ``(dx, dy)``; ``translated(d)`` is Proposition 2's T(L, d)."""
        return Ray(self.a, self.b, self.c - self.a * dx - self.b * dy)

    def rotated(self, angle: float, about: tuple[float, float] = (0.0, 0.0)) -> Ray:
        """The ray turned counter-clockwise by ``angle`` (radians) about ``about``.

        About the origin this is Proposition 2's R(L, angle).
        """
        cos_a, sin_a = math.cos(angle), math.sin(angle)
        moved = self.translated(-about[0], -about[1])
        turned = Ray(
            moved.a * cos_a - moved.b * sin_a, moved.a * sin_a + moved.b * cos_a, moved.c
        )
        return turned.translated(about[0], about[1])


@dataclass(frozen=True)
class Cycle:
    """An oriented circle: centre ``(x, y)`` and signed radius ``r``.

    Attributes:
        x: centre abscissa.
        y: centre ordinate.
        r: signed radius; > 0 counter-clockwise, < 0 clockwise, 0 a point.
    """

    x: float
    y: float
    r: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", float(self.x))
        object.__setattr__(self, "y", float(self.y))
        object.__setattr__(self, "r", float(self.r))
        _finite("Cycle", self.x, self.y, self.r)

    @property
    def center(self) -> tuple[float, float]:
        """The centre ``(x, y)``."""
        return (self.x, self.y)

    @property
    def radius(self) -> float:
        """The signed radius ``r``."""
        return self.r

    @property
    def is_point(self) -> bool:
        """True for the cycle of radius zero."""
        return self.r == 0.0

    def reversed(self) -> Cycle:
        """The same circle with the opposite orientation."""
        return Cycle(self.x, self.y, -self.r)

    def __neg__(self) -> Cycle:
        return self.reversed()

    def offset(self, distance: float) -> Cycle:
        """The concentric cycle moved ``distance`` to its left: ``(x, y, r - distance)``.

        For a counter-clockwise cycle, positive distances shrink it; a cycle may pass
        through radius zero and change orientation.
        """
        return Cycle(self.x, self.y, self.r - float(distance))

    def translated(self, dx: float, dy: float = 0.0) -> Cycle:
        """The cycle moved by ``(dx, dy)``; ``translated(d)`` is Proposition 4's T(C, d)."""
        return Cycle(self.x + dx, self.y + dy, self.r)

    def rotated(self, angle: float, about: tuple[float, float] = (0.0, 0.0)) -> Cycle:
        """The cycle turned counter-clockwise by ``angle`` (radians) about ``about``."""
        x, y = _rotate(self.x, self.y, angle, about)
        return Cycle(x, y, self.r)


Element = Union[Point, Ray, Cycle]


def as_cycle(element: Point | Cycle) -> Cycle:
    """A point or a cycle as a :class:`Cycle`."""
    return element.as_cycle() if isinstance(element, Point) else element


def check_element(element: object, where: str) -> Element:
    """Return ``element`` if it is a Point, Ray or Cycle, else raise naming ``where``."""
    if not isinstance(element, (Point, Ray, Cycle)):
        raise PlanarInputError(
            f"{where}: expected a Point, Ray or Cycle, got {type(element).__name__}"
        )
    return element


def tangency_residual(cycle: Cycle, element: Element) -> float:
    """Signed defect of the oriented tangency of ``cycle`` with ``element`` (a length).

    Zero exactly when the two touch with the same orientation (for a point: when the
    cycle passes through it).

    Args:
        cycle: the candidate tangent cycle.
        element: a Ray, Cycle or Point.

    Returns:
        For a ray, ``signed_distance(centre) - r``; for a cycle or point,
        ``|centre - centre'| - |r - r'|``.
    """
    if isinstance(element, Ray):
        return element.signed_distance(cycle.x, cycle.y) - cycle.r
    other = as_cycle(element)
    return math.hypot(cycle.x - other.x, cycle.y - other.y) - abs(cycle.r - other.r)


@dataclass(frozen=True)
class RigidMotion:
    """A proper rigid motion ``p -> R(angle) p + (tx, ty)`` of the plane.

    Stored by ``cos_angle`` and ``sin_angle`` so that frames built from a ray's normal
    are exact; orientation-preserving, so cycle and ray orientations are kept.
    """

    cos_angle: float
    sin_angle: float
    tx: float
    ty: float

    @classmethod
    def to_ray_frame(cls, ray: Ray) -> RigidMotion:
        """The motion taking ``ray`` onto the x-axis directed +x (``Ray(0, 1, 0)``).

        In the new frame ``x`` is the position along the ray from its foot point and
        ``y`` the signed distance from it.
        """
        ux, uy = ray.direction
        # Rows of the rotation are the ray's direction and normal.
        cos_a, sin_a = ux, -uy
        fx, fy = ray.foot
        return cls(cos_a, sin_a, -(cos_a * fx - sin_a * fy), -(sin_a * fx + cos_a * fy))

    def inverse(self) -> RigidMotion:
        """The inverse motion."""
        c, s = self.cos_angle, -self.sin_angle
        return RigidMotion(c, s, -(c * self.tx - s * self.ty), -(s * self.tx + c * self.ty))

    def apply_point(self, x: float, y: float) -> tuple[float, float]:
        """Image of the point ``(x, y)``."""
        c, s = self.cos_angle, self.sin_angle
        return (c * x - s * y + self.tx, s * x + c * y + self.ty)

    def apply_vector(self, x: float, y: float) -> tuple[float, float]:
        """Image of the vector ``[x, y]`` (rotation only)."""
        c, s = self.cos_angle, self.sin_angle
        return (c * x - s * y, s * x + c * y)

    def apply(self, element: Element) -> Element:
        """Image of a Point, Ray or Cycle."""
        if isinstance(element, Point):
            return Point(*self.apply_point(element.x, element.y))
        if isinstance(element, Cycle):
            x, y = self.apply_point(element.x, element.y)
            return Cycle(x, y, element.r)
        a, b = self.apply_vector(element.a, element.b)
        # signed distance is invariant: n'.p' + c' = n.p + c with p' = R p + t.
        return Ray(a, b, element.c - (a * self.tx + b * self.ty))
