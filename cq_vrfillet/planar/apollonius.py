"""Every cycle tangent with orientation to three given elements (the "sequential" cases).

Cyclographically the answer is the intersection of three maps: with at least one cycle
C1 among the elements, the cone C(C1) cut by two planes -- ``P(C1, Ck)`` for the other
cycles (Theorem 2), ``C(Lk)`` for the rays -- so a line meets a cone: one quadratic.
Three rays give three planes and one linear solve. Three cycles is Apollonius' problem.
Each orientation class (2^3 choices reduced by the global flip; points carry none) is
solved and the answers are deduplicated as geometric circles.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Union

import numpy as np

from cq_vrfillet.planar import _algebra as alg
from cq_vrfillet.planar.cyclographic import cone_plane, intersect_two_planes, ray_plane
from cq_vrfillet.planar.elements import (
    Cycle,
    Element,
    Point,
    Ray,
    as_cycle,
    check_element,
    tangency_residual,
)
from cq_vrfillet.planar.results import Degeneracy, DegeneracyKind

__all__ = ["ApolloniusSolution", "ApolloniusFamily", "ApolloniusResult", "apollonius"]


@dataclass(frozen=True)
class ApolloniusSolution:
    """A cycle tangent with orientation to the three elements.

    Attributes:
        center: centre ``(x, y)``.
        radius: signed radius.
        signs: orientation of each element (+1 as given, -1 reversed; points +1).
        residuals: the three oriented-tangency residuals (lengths).
        is_family: False.
    """

    center: tuple[float, float]
    radius: float
    signs: tuple[int, int, int]
    residuals: tuple[float, float, float]
    is_family: bool = field(default=False, repr=False)

    @property
    def cycle(self) -> Cycle:
        """The tangent cycle."""
        return Cycle(self.center[0], self.center[1], self.radius)


@dataclass(frozen=True)
class ApolloniusFamily:
    """A one-parameter family of tangent cycles: a line of 3-space on all three maps.

    The cycles are ``(x, y, r) = origin + t * direction`` for every real t.

    Attributes:
        signs: orientation signs of the elements.
        origin: a member ``(x, y, r)`` of the family.
        direction: unit direction ``(dx, dy, dr)`` of the family in 3-space.
        description: what degenerated.
        is_family: True.
    """

    signs: tuple[int, int, int]
    origin: tuple[float, float, float]
    direction: tuple[float, float, float]
    description: str
    is_family: bool = field(default=True, repr=False)

    def at(self, t: float) -> Cycle:
        """The member cycle at parameter ``t``."""
        return Cycle(*(o + t * v for o, v in zip(self.origin, self.direction)))


@dataclass(frozen=True)
class ApolloniusResult(Sequence):
    """Everything :func:`apollonius` found; iterating gives solutions, then families.

    Attributes:
        solutions: the isolated tangent cycles, deduplicated.
        families: one-parameter families (degenerate orientations).
        degeneracies: the degenerate situations met, per orientation.
    """

    solutions: tuple[ApolloniusSolution, ...]
    families: tuple[ApolloniusFamily, ...]
    degeneracies: tuple[Degeneracy, ...]

    def _items(self) -> tuple[Union[ApolloniusSolution, ApolloniusFamily], ...]:
        return self.solutions + self.families

    def __len__(self) -> int:
        return len(self.solutions) + len(self.families)

    def __getitem__(self, index):  # type: ignore[override]
        return self._items()[index]

    def __iter__(self) -> Iterator[Union[ApolloniusSolution, ApolloniusFamily]]:
        return iter(self._items())


def _is_point(element: Element) -> bool:
    return isinstance(element, Point) or (isinstance(element, Cycle) and element.r == 0.0)


def _signed(element: Element, sign: int) -> Element:
    return element if sign > 0 else element.reversed()


def _scaled(element: Element, scale: float) -> Element:
    if isinstance(element, Ray):
        return Ray(element.a, element.b, element.c / scale)
    c = as_cycle(element)
    return Cycle(c.x / scale, c.y / scale, c.r / scale)


def _equations(elements: Sequence[Element], unknown: np.ndarray) -> np.ndarray:
    x, y, r = unknown
    out = np.empty(len(elements))
    for k, e in enumerate(elements):
        if isinstance(e, Ray):
            out[k] = e.a * x + e.b * y + e.c - r
        else:
            out[k] = (x - e.x) ** 2 + (y - e.y) ** 2 - (r - e.r) ** 2
    return out


def _jacobian(elements: Sequence[Element], unknown: np.ndarray) -> np.ndarray:
    x, y, r = unknown
    jac = np.empty((len(elements), 3))
    for k, e in enumerate(elements):
        if isinstance(e, Ray):
            jac[k] = [e.a, e.b, -1.0]
        else:
            jac[k] = [2.0 * (x - e.x), 2.0 * (y - e.y), -2.0 * (r - e.r)]
    return jac


def apollonius(
    e1: Element, e2: Element, e3: Element, *, rel_tol: float = 1e-9
) -> ApolloniusResult:
    """Every cycle tangent, with orientation, to three points, rays or cycles.

    Example:
        >>> [s.radius for s in apollonius(Ray(0, 1, 0), Ray(-1, 0, 0), Ray(0, -1, 2))]

    Args:
        e1: first element.
        e2: second element.
        e3: third element.
        rel_tol: residual accepted, relative to the problem's size.

    Returns:
        An :class:`ApolloniusResult`; each solution has ``.center``, ``.radius``,
        ``.signs`` (orientation of e1, e2, e3 it touches) and ``.residuals``.

    Raises:
        PlanarInputError: if an argument is not a Point, Ray or Cycle.
    """
    given = tuple(check_element(e, f"apollonius: element {k + 1}") for k, e in enumerate((e1, e2, e3)))
    sizes = [abs(e.c) if isinstance(e, Ray) else max(abs(e.x), abs(e.y), abs(as_cycle(e).r)) for e in given]
    scale = max(sizes) or 1.0
    order = sorted(range(3), key=lambda i: 0 if isinstance(given[i], (Cycle, Point)) else 1)
    free = [i for i in range(3) if not _is_point(given[i])]
    choices = [()] if not free else [(1,) + rest for rest in itertools.product((1, -1), repeat=len(free) - 1)]

    solutions: list[ApolloniusSolution] = []
    families: list[ApolloniusFamily] = []
    degeneracies: list[Degeneracy] = []
    for choice in choices:
        signs = [1, 1, 1]
        for i, s in zip(free, choice):
            signs[i] = s
        signs_t = tuple(signs)
        internal = [_scaled(_signed(given[i], signs[i]), scale) for i in order]
        where = f"apollonius with orientation {signs_t}"
        candidates, fams, degs = _solve_orientation(internal, where, signs_t)
        degeneracies.extend(degs)
        for origin, direction, description in fams:
            families.append(
                ApolloniusFamily(
                    signs_t,
                    tuple(float(v) * scale for v in origin),
                    tuple(float(v) for v in direction),
                    description,
                )
            )
        found_any = False
        for guess in candidates:
            unknown = alg.polish(
                lambda u: _equations(internal, u), lambda u: _jacobian(internal, u), guess
            )
            cycle = Cycle(*(float(v) * scale for v in unknown))
            residuals = tuple(tangency_residual(cycle, _signed(given[i], signs[i])) for i in range(3))
            tol = rel_tol * scale * max(1.0, float(np.max(np.abs(unknown))))
            if max(abs(r) for r in residuals) <= tol:
                solutions.append(ApolloniusSolution(cycle.center, cycle.r, signs_t, residuals))
                found_any = True
        if not found_any and not fams and not any(
            d.kind is DegeneracyKind.UNDERCONSTRAINED for d in degs
        ):
            degeneracies.append(Degeneracy(DegeneracyKind.NO_REAL_SOLUTION, signs_t,
                                           f"{where}: no real tangent cycle"))
    return ApolloniusResult(tuple(_deduplicate(solutions, scale)), tuple(families), tuple(degeneracies))


def _deduplicate(solutions: list[ApolloniusSolution], scale: float) -> list[ApolloniusSolution]:
    kept: list[ApolloniusSolution] = []
    for sol in sorted(solutions, key=lambda s: max(abs(r) for r in s.residuals)):
        key = np.array([sol.center[0], sol.center[1], abs(sol.radius)])
        size = scale + float(np.max(np.abs(key)))
        if any(np.max(np.abs(key - [k.center[0], k.center[1], abs(k.radius)])) <= 1e-7 * size for k in kept):
            continue
        kept.append(sol)
    kept.sort(key=lambda s: (s.center[0], s.center[1], s.radius))
    return kept


def _solve_orientation(
    elements: list[Element], where: str, signs: tuple[int, ...]
) -> tuple[list[np.ndarray], list, list[Degeneracy]]:
    """Candidate (x, y, r) for one orientation, internal (scaled) frame, cycles first."""
    degs: list[Degeneracy] = []
    if isinstance(elements[0], Ray):  # three rays: three planes
        m = np.array([ray_plane(e) for e in elements])
        rank_n, _ = alg.rank_and_null(m[:, :3], 1e-11)
        if rank_n == 3:
            return [np.linalg.solve(m[:, :3], -m[:, 3])], [], degs
        rank_m, _ = alg.rank_and_null(m, 1e-11)
        if rank_m == 3:
            degs.append(Degeneracy(DegeneracyKind.INTERSECTION_AT_INFINITY, signs,
                                   f"{where}: the three ray planes meet only at infinity "
                                   "(two rays parallel with the same direction)"))
            return [], [], degs
        if rank_m <= 1:
            degs.append(Degeneracy(DegeneracyKind.UNDERCONSTRAINED, signs,
                                   f"{where}: the three ray planes coincide"))
            return [], [], degs
        line = intersect_two_planes(m[0], m[1], 1e-11) or intersect_two_planes(m[0], m[2], 1e-11)
        if line is None:
            line = intersect_two_planes(m[1], m[2], 1e-11)
        if line is None:
            return [], [], degs
        degs.append(Degeneracy(DegeneracyKind.ONE_PARAMETER_FAMILY, signs,
                               f"{where}: the three ray planes share a line"))
        return [], [(line[0], line[1], f"{where}: the three ray planes share a line")], degs

    apex = as_cycle(elements[0])
    planes = [cone_plane(apex, e) if not isinstance(e, Ray) else ray_plane(e) for e in elements[1:]]
    line = intersect_two_planes(planes[0], planes[1], 1e-11)
    if line is None:
        p, q = np.array(planes[0]), np.array(planes[1])
        rank, _ = alg.rank_and_null(np.array([p, q]), 1e-11)
        if rank <= 1:
            a, b, c, d = p / np.linalg.norm(p[:3])
            through_apex = abs(a * apex.x + b * apex.y + c * apex.r + d) <= 1e-11
            if through_apex and abs(a * a + b * b - c * c) <= 1e-11:
                # The plane touches the cone along a generator: a line of solutions.
                direction = np.array([a, b, -c]) / math.sqrt(2.0 * c * c)
                origin = np.array([apex.x, apex.y, apex.r])
                description = (f"{where}: the planes of elements 2 and 3 coincide and touch "
                               "the cone along a generator (cycles tangent at one point)")
                degs.append(Degeneracy(DegeneracyKind.ONE_PARAMETER_FAMILY, signs, description))
                return [], [(origin, direction, description)], degs
            degs.append(Degeneracy(DegeneracyKind.UNDERCONSTRAINED, signs,
                                   f"{where}: the planes of elements 2 and 3 coincide "
                                   "(the solutions are the conic cut from the cone of "
                                   "element 1, not enumerated)"))
        else:
            degs.append(Degeneracy(DegeneracyKind.INTERSECTION_AT_INFINITY, signs,
                                   f"{where}: the planes of elements 2 and 3 are parallel"))
        return [], [], degs
    point, direction = line
    ts = alg.line_cone_parameters(point, direction, np.array([apex.x, apex.y, apex.r]))
    if ts is None:
        degs.append(Degeneracy(DegeneracyKind.ONE_PARAMETER_FAMILY, signs,
                               f"{where}: the common line of the planes lies on the cone"))
        return [], [(point, direction, f"{where}: the planes' common line lies on the cone")], degs
    metric = np.array([1.0, 1.0, -1.0])
    if abs(float(np.sum(metric * direction**2))) <= 1e-11 and len(ts) == 1:
        degs.append(Degeneracy(DegeneracyKind.INTERSECTION_AT_INFINITY, signs,
                               f"{where}: the line is parallel to a generator of the cone: "
                               "one solution went to infinity"))
    if len(ts) == 1 and abs(float(np.sum(metric * direction**2))) > 1e-11:
        degs.append(Degeneracy(DegeneracyKind.REPEATED_ROOT, signs,
                               f"{where}: the line touches the cone (double root)"))
    return [point + t * direction for t in ts], [], degs
