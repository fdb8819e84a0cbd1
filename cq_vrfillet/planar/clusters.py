"""Variable-radius circles of translational cluster merging (the paper's Sect. 3).

Two rigid clusters share a line E0. Cluster 1 (fixed) holds two more elements E1, E2,
cluster 2 (sliding along E0 by d) holds E3, E4. :func:`merge_translational` finds every
placement d and every cycle tangent with orientation to all four, algebraically: three
planes of 3-space (the paper's Table 4) meet in a point whose homogeneous coordinates
are polynomials in d; putting it on the cone of the first cycle (or the plane of the
first ray) gives one univariate polynomial, of degree

======== ======= ======= ======= ======= ======= =======
case     LL,LL   CL,LL   CL,CL   CC,LL   CC,CL   CC,CC
degree   1       2       4       2       4       4
======== ======= ======= ======= ======= ======= =======

(a point counts as a cycle of radius zero; "PL" cases are these with r = 0). Each of
the 2^4 orientation choices, reduced by the global flip, is solved; the answers are
deduplicated as geometric circles.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Union

import numpy as np

from cq_vrfillet.planar import _algebra as alg
from cq_vrfillet.planar.cyclographic import intersect_two_planes
from cq_vrfillet.planar.elements import (
    Cycle,
    Element,
    Point,
    Ray,
    RigidMotion,
    as_cycle,
    check_element,
    tangency_residual,
)
from cq_vrfillet.planar.errors import PlanarInputError
from cq_vrfillet.planar.results import Degeneracy, DegeneracyKind

__all__ = [
    "TranslationalSolution",
    "TranslationalFamily",
    "TranslationalResult",
    "merge_translational",
    "case_name",
    "PAPER_DEGREE",
]

PAPER_DEGREE = {
    "L(LL,LL)": 1,
    "L(CL,LL)": 2,
    "L(CL,CL)": 4,
    "L(CC,LL)": 2,
    "L(CC,CL)": 4,
    "L(CC,CC)": 4,
}
"""Degree of the univariate polynomial in d per case (the paper's Table 4)."""

RESIDUAL_TOL = 1e-9
"""Accepted tangency residual, relative to the problem's size."""


@dataclass(frozen=True)
class TranslationalSolution:
    """One placement of cluster 2 and one cycle tangent to the four elements.

    Attributes:
        d: translation of cluster 2 along the shared ray's direction (model units).
        center: centre ``(x, y)`` of the tangent cycle, caller's frame.
        radius: its signed radius.
        signs: orientation of each element (cluster 1's two, then cluster 2's two):
            +1 as given, -1 reversed; points always +1.
        residuals: the four oriented-tangency residuals (lengths), same order, with
            cluster 2 translated by d.
        is_family: False (a :class:`TranslationalFamily` says True).
    """

    d: float
    center: tuple[float, float]
    radius: float
    signs: tuple[int, int, int, int]
    residuals: tuple[float, float, float, float]
    is_family: bool = field(default=False, repr=False)

    @property
    def cycle(self) -> Cycle:
        """The tangent cycle."""
        return Cycle(self.center[0], self.center[1], self.radius)


@dataclass(frozen=True)
class TranslationalFamily:
    """A one-parameter family of solutions for one orientation (a degenerate instance).

    Either the three planes share a line lying on the cone at one fixed d (parameter
    ``"t"``: the position along that line), or the polynomial in d vanishes identically
    (parameter ``"d"``).

    Attributes:
        parameter: ``"t"`` or ``"d"``.
        signs: orientation signs as in :class:`TranslationalSolution`.
        description: what degenerated.
        d: the fixed translation for a ``"t"`` family, None for a ``"d"`` family.
        is_family: True.
    """

    parameter: str
    signs: tuple[int, int, int, int]
    description: str
    d: float | None
    _evaluate: object = field(repr=False, compare=False)
    is_family: bool = field(default=True, repr=False)

    def at(self, value: float) -> tuple[TranslationalSolution, ...]:
        """The solutions of the family at parameter ``value`` (zero, one or two)."""
        return self._evaluate(float(value))  # type: ignore[operator]


@dataclass(frozen=True)
class TranslationalResult(Sequence):
    """Everything :func:`merge_translational` found.

    Iterating (or indexing) gives the point solutions first, then the families.

    Attributes:
        case: the paper's name of the case, e.g. ``"L(CL,CL)"`` (cluster with more
            cycles first, as the solver fixed it).
        solutions: the isolated solutions, deduplicated.
        families: one-parameter families found in degenerate orientations.
        degeneracies: every degenerate situation met, per orientation.
        polynomial_degrees: ``{signs: degree}`` of the univariate polynomial in d.
        fixed_cluster: 1 or 2, the cluster held fixed internally.
    """

    case: str
    solutions: tuple[TranslationalSolution, ...]
    families: tuple[TranslationalFamily, ...]
    degeneracies: tuple[Degeneracy, ...]
    polynomial_degrees: dict
    fixed_cluster: int

    def _items(self) -> tuple[Union[TranslationalSolution, TranslationalFamily], ...]:
        return self.solutions + self.families

    def __len__(self) -> int:
        return len(self.solutions) + len(self.families)

    def __getitem__(self, index):  # type: ignore[override]
        return self._items()[index]

    def __iter__(self) -> Iterator[Union[TranslationalSolution, TranslationalFamily]]:
        return iter(self._items())


def _is_cycle(element: Element) -> bool:
    return isinstance(element, (Cycle, Point))


def _is_point(element: Element) -> bool:
    return isinstance(element, Point) or (isinstance(element, Cycle) and element.r == 0.0)


def case_name(cluster1: Sequence[Element], cluster2: Sequence[Element]) -> str:
    """The paper's case name, cluster with more cycles first, e.g. ``"L(CC,CL)"``."""
    counts = sorted((sum(_is_cycle(e) for e in cluster1), sum(_is_cycle(e) for e in cluster2)))
    def part(n: int) -> str:
        return "C" * n + "L" * (2 - n)
    return f"L({part(counts[1])},{part(counts[0])})"


def _signed(element: Element, sign: int) -> Element:
    return element if sign > 0 else element.reversed()


@dataclass(frozen=True)
class _Slot:
    """An element of the internal (paper-frame, scaled) problem."""

    kind: str  # "ray" or "cycle"
    values: tuple[float, float, float]  # (a, b, c) or (x, y, r)
    moving: bool


def _plane_polys(slots: list[_Slot]) -> tuple[list, list]:
    """The Eqn and the three polynomial planes of Table 4 for ordered slots.

    Slots 0, 1 are fixed (cycles first), slots 2, 3 move (cycles first).
    """
    e1, e2, e3, e4 = slots
    c = alg.const

    def ray_plane(slot: _Slot) -> list:
        a, b, cc = slot.values
        if slot.moving:  # C(T(L, d)) = [a, b, -1, c - a d]
            return [c(a), c(b), c(-1.0), np.array([cc, -a])]
        return [c(a), c(b), c(-1.0), c(cc)]

    def fixed_cone_plane(first: _Slot, second: _Slot) -> list:
        x0, y0, z0 = first.values
        x1, y1, z1 = second.values
        return [
            c(x1 - x0),
            c(y1 - y0),
            c(z0 - z1),
            c(0.5 * (x0**2 + y0**2 - z0**2 - x1**2 - y1**2 + z1**2)),
        ]

    def moving_cone_plane(first: _Slot, second: _Slot) -> list:
        # P(C1, T(C3, d)): first coordinate linear, fourth quadratic in d.
        x0, y0, z0 = first.values
        x1, y1, z1 = second.values
        return [
            np.array([x1 - x0, 1.0]),
            c(y1 - y0),
            c(z0 - z1),
            np.array([0.5 * (x0**2 + y0**2 - z0**2 - x1**2 - y1**2 + z1**2), -x1, -0.5]),
        ]

    def translated(plane: list) -> list:
        # T(Π, d) = [a, b, c, D - a d] for a plane with constant coefficients.
        return [plane[0], plane[1], plane[2], alg.padd(plane[3], np.array([0.0, -plane[0][0]]))]

    if e1.kind == "ray":  # L(LL,LL): Eqn is the plane of L1.
        return ["plane", ray_plane(e1)], [ray_plane(e2), ray_plane(e3), ray_plane(e4)]
    planes = [fixed_cone_plane(e1, e2) if e2.kind == "cycle" else ray_plane(e2)]
    if e3.kind == "cycle":
        planes.append(moving_cone_plane(e1, e3))
        if e4.kind == "cycle":
            planes.append(translated(fixed_cone_plane(e3, e4)))  # T(P(C3, C4), d)
        else:
            planes.append(ray_plane(e4))
    else:
        planes.extend([ray_plane(e3), ray_plane(e4)])
    return ["cone", e1.values], planes


def _eqn_poly(eqn: list, point: list) -> tuple[np.ndarray, float]:
    """Substitute the homogeneous polynomial point into Eqn; also a magnitude."""
    X, Y, Z, W = point
    if eqn[0] == "plane":
        a, b, cc, dd = (float(p[0]) for p in eqn[1])
        terms = [alg.pmul(alg.const(a), X), alg.pmul(alg.const(b), Y), -Z, alg.pmul(alg.const(dd), W)]
        del cc
    else:
        x1, y1, z1 = eqn[1]
        u1 = alg.psub(X, x1 * W)
        u2 = alg.psub(Y, y1 * W)
        u3 = alg.psub(Z, z1 * W)
        terms = [alg.pmul(u1, u1), alg.pmul(u2, u2), -alg.pmul(u3, u3)]
    total = alg.padd(*terms)
    size = max(float(np.max(np.abs(t))) for t in terms)
    return total, size


def _eqn_value(eqn: list, p: np.ndarray) -> float:
    """Eqn at a homogeneous numeric point."""
    if eqn[0] == "plane":
        return float(np.dot([float(q[0]) for q in eqn[1]], p))
    x1, y1, z1 = eqn[1]
    X, Y, Z, W = p
    return (X - x1 * W) ** 2 + (Y - y1 * W) ** 2 - (Z - z1 * W) ** 2


def _numeric_planes(planes: list, d: float) -> np.ndarray:
    return np.array([[alg.poly_eval(coef, d) for coef in plane] for plane in planes])


def _residual_vector(slots: list[_Slot], unknown: np.ndarray) -> np.ndarray:
    d, x, y, r = unknown
    out = np.empty(4)
    for k, slot in enumerate(slots):
        shift = d if slot.moving else 0.0
        if slot.kind == "ray":
            a, b, c = slot.values
            out[k] = a * x + b * y + c - a * shift - r
        else:
            cx, cy, cr = slot.values
            out[k] = (x - cx - shift) ** 2 + (y - cy) ** 2 - (r - cr) ** 2
    return out


def _jacobian(slots: list[_Slot], unknown: np.ndarray) -> np.ndarray:
    d, x, y, r = unknown
    jac = np.zeros((4, 4))
    for k, slot in enumerate(slots):
        shift = d if slot.moving else 0.0
        if slot.kind == "ray":
            a, b, _ = slot.values
            jac[k] = [-a if slot.moving else 0.0, a, b, -1.0]
        else:
            cx, cy, cr = slot.values
            dx = x - cx - shift
            jac[k] = [-2.0 * dx if slot.moving else 0.0, 2.0 * dx, 2.0 * (y - cy), -2.0 * (r - cr)]
    return jac


def _true_residuals(slots: list[_Slot], unknown: np.ndarray) -> np.ndarray:
    """Residuals as lengths (not squared) in the internal frame."""
    d, x, y, r = unknown
    out = np.empty(4)
    for k, slot in enumerate(slots):
        shift = d if slot.moving else 0.0
        if slot.kind == "ray":
            a, b, c = slot.values
            out[k] = a * x + b * y + c - a * shift - r
        else:
            cx, cy, cr = slot.values
            out[k] = math.hypot(x - cx - shift, y - cy) - abs(r - cr)
    return out


def _check_cluster(cluster: Sequence[Element], name: str) -> tuple[Element, Element]:
    try:
        items = tuple(cluster)
    except TypeError as exc:
        raise PlanarInputError(f"{name}: expected a sequence of two elements") from exc
    if len(items) != 2:
        raise PlanarInputError(f"{name}: expected exactly two elements, got {len(items)}")
    return (check_element(items[0], f"{name}[0]"), check_element(items[1], f"{name}[1]"))


def merge_translational(
    shared: Ray,
    cluster1: Sequence[Element],
    cluster2: Sequence[Element],
    *,
    rel_tol: float = RESIDUAL_TOL,
) -> TranslationalResult:
    """Every cycle tangent to two elements of each of two clusters sliding on a shared ray.

    Cluster 1 stays put; cluster 2 moves by ``d`` along ``shared`` (in the direction of
    the ray). The problem is moved to the paper's frame (shared ray on the x-axis,
    directed +x), scaled to unit size, the cluster with more cycles is held fixed
    (Sect. 4), and each orientation class is solved through the plane construction of
    Table 4. Answers come back in the caller's frame and convention.

    Example:
        >>> res = merge_translational(Ray(0, 1, 0), [Ray(1, 0, 0), Ray(0, -1, 4)],
        ...                           [Ray(-1, 0, 0), Cycle(0, 2, 1)])

    Args:
        shared: the line common to both clusters.
        cluster1: two elements (Point, Ray or Cycle) of the fixed cluster, any order.
        cluster2: two elements of the sliding cluster, any order.
        rel_tol: residual accepted, relative to the problem size.

    Returns:
        A :class:`TranslationalResult`: solutions (``.d``, ``.center``, ``.radius``,
        ``.signs``, ``.residuals``), families, degeneracy reports.

    Raises:
        PlanarInputError: if ``shared`` is not a Ray or a cluster is not two elements.
    """
    if not isinstance(shared, Ray):
        raise PlanarInputError(f"shared: expected a Ray, got {type(shared).__name__}")
    first = _check_cluster(cluster1, "cluster1")
    second = _check_cluster(cluster2, "cluster2")
    caller_elements = first + second
    case = case_name(first, second)

    motion = RigidMotion.to_ray_frame(shared)
    framed = [motion.apply(e) for e in caller_elements]
    scale = 0.0
    for e in framed:
        vals = (abs(e.c),) if isinstance(e, Ray) else (abs(e.x), abs(e.y), abs(as_cycle(e).r))
        scale = max(scale, *vals)
    scale = scale or 1.0
    # Hold fixed the cluster with more cycles (Sect. 4).
    n1 = sum(_is_cycle(e) for e in first)
    n2 = sum(_is_cycle(e) for e in second)
    swapped = n2 > n1
    fixed_idx, moving_idx = ((2, 3), (0, 1)) if swapped else ((0, 1), (2, 3))

    def cycles_first(indices: tuple[int, int]) -> list[int]:
        return sorted(indices, key=lambda i: 0 if _is_cycle(caller_elements[i]) else 1)

    order = cycles_first(fixed_idx) + cycles_first(moving_idx)  # internal slot -> caller index
    free = [i for i in range(4) if not _is_point(caller_elements[i])]

    solutions: list[TranslationalSolution] = []
    families: list[TranslationalFamily] = []
    degeneracies: list[Degeneracy] = []
    degrees: dict = {}

    sign_choices = [()] if not free else [(1,) + rest for rest in itertools.product((1, -1), repeat=len(free) - 1)]
    for choice in sign_choices:
        signs = [1, 1, 1, 1]
        for i, s in zip(free, choice):
            signs[i] = s
        signs_t = tuple(signs)
        slots = []
        for k, caller_index in enumerate(order):
            e = _signed(framed[caller_index], signs[caller_index])
            if isinstance(e, Ray):
                slot = _Slot("ray", (e.a, e.b, e.c / scale), k >= 2)
            else:
                cyc = as_cycle(e)
                slot = _Slot("cycle", (cyc.x / scale, cyc.y / scale, cyc.r / scale), k >= 2)
            slots.append(slot)
        def d_out(d_int: float) -> float:
            return (-d_int if swapped else d_int) * scale

        found, fams, degs, degree = _solve_orientation(slots, signs_t, case, rel_tol, d_out)
        degrees[signs_t] = degree
        degeneracies.extend(degs)

        def to_caller(unknown: np.ndarray, signs_t: tuple = signs_t) -> TranslationalSolution:
            d_int, x, y, r = (float(v) * scale for v in unknown)
            d = -d_int if swapped else d_int
            if swapped:
                x -= d_int  # the caller's cluster 1 is fixed: undo the internal slide
            cx, cy = motion.inverse().apply_point(x, y)
            ux, uy = shared.direction
            cycle = Cycle(cx, cy, r)
            residuals = []
            for i, e in enumerate(caller_elements):
                placed = e.translated(d * ux, d * uy) if i >= 2 else e
                residuals.append(tangency_residual(cycle, _signed(placed, signs_t[i])))
            return TranslationalSolution(d, (cx, cy), r, signs_t, tuple(residuals))

        for unknown in found:
            solutions.append(to_caller(unknown))
        for kind, fixed_d, evaluate, description in fams:

            def at(value: float, evaluate=evaluate, to_caller=to_caller) -> tuple:
                return tuple(to_caller(u) for u in evaluate(value / scale))

            shown_d = None if fixed_d is None else (-fixed_d if swapped else fixed_d) * scale
            if kind == "d" and swapped:

                def at(value: float, evaluate=evaluate, to_caller=to_caller) -> tuple:  # noqa: F811
                    return tuple(to_caller(u) for u in evaluate(-value / scale))

            families.append(TranslationalFamily(kind, signs_t, description, shown_d, at))

    unique = _deduplicate(solutions, scale)
    return TranslationalResult(
        case=case,
        solutions=tuple(unique),
        families=tuple(families),
        degeneracies=tuple(degeneracies),
        polynomial_degrees=degrees,
        fixed_cluster=2 if swapped else 1,
    )


def _deduplicate(solutions: list[TranslationalSolution], scale: float) -> list[TranslationalSolution]:
    """Keep one solution per geometric circle and placement."""
    kept: list[TranslationalSolution] = []
    for sol in sorted(solutions, key=lambda s: max(abs(r) for r in s.residuals)):
        key = np.array([sol.d, sol.center[0], sol.center[1], abs(sol.radius)])
        size = scale + float(np.max(np.abs(key)))
        if any(
            np.max(np.abs(key - [k.d, k.center[0], k.center[1], abs(k.radius)])) <= 1e-7 * size
            for k in kept
        ):
            continue
        kept.append(sol)
    kept.sort(key=lambda s: (s.d, s.center[0], s.center[1], s.radius))
    return kept


def _solve_orientation(
    slots: list[_Slot],
    signs: tuple[int, ...],
    case: str,
    rel_tol: float,
    d_out: Callable[[float], float],
) -> tuple[list[np.ndarray], list, list[Degeneracy], int]:
    """Solve one orientation in the internal frame; unknowns are (d, x, y, r).

    ``d_out`` maps an internal translation to the caller's, for the reports.
    """
    eqn, planes = _plane_polys(slots)
    point = alg.intersect_poly_planes(planes)
    poly, size = _eqn_poly(eqn, point)
    poly_trimmed = alg.trim(np.where(np.abs(poly) <= 1e-12 * max(size, 1e-300), 0.0, poly))
    degree = len(poly_trimmed) - 1 if np.any(poly_trimmed) else -1
    found: list[np.ndarray] = []
    fams: list = []
    degs: list[Degeneracy] = []
    where = f"{case} with orientation {signs}"

    def accept(unknown: np.ndarray) -> None:
        unknown = alg.polish(
            lambda u: _residual_vector(slots, u), lambda u: _jacobian(slots, u), unknown
        )
        tol = rel_tol * max(1.0, float(np.max(np.abs(unknown))))
        if np.all(np.isfinite(unknown)) and np.max(np.abs(_true_residuals(slots, unknown))) <= tol:
            found.append(unknown)

    def line_solutions(d: float, line: tuple[np.ndarray, np.ndarray]) -> tuple[list, bool]:
        """Solutions on the common line of the planes at d; True if the line lies on Eqn."""
        p0, v = line
        if eqn[0] == "plane":
            n = np.array([float(q[0]) for q in eqn[1]])
            a, b = float(n[:3] @ v), float(n[:3] @ p0 + n[3])
            ts = alg.quadratic_roots(0.0, a, b, float(np.abs(n).sum() * (1 + np.abs(p0).sum())))
        else:
            ts = alg.line_cone_parameters(p0, v, np.array(eqn[1]))
        if ts is None:
            return [], True
        return [np.array([d, *(p0 + t * v)]) for t in ts], False

    # Special translations: where the three planes' normals are dependent.
    delta = point[3]
    special: list[float] = []
    delta_is_zero = not np.any(np.abs(delta) > 1e-12)
    if delta_is_zero:
        others = [p for p in point[:3] if np.any(np.abs(p) > 1e-12)]
        candidates = alg.real_roots(others[0]) if others else []
    else:
        candidates = alg.real_roots(delta, imag_tol=1e-9)
    if delta_is_zero and not candidates and not any(np.any(np.abs(p) > 1e-12) for p in point[:3]):
        degs.append(Degeneracy(DegeneracyKind.UNDERCONSTRAINED, signs,
                               f"{where}: the three planes share a line for every d"))
        return found, fams, degs, degree
    for s in candidates:
        m = _numeric_planes(planes, s)
        rank_n, _ = alg.rank_and_null(m[:, :3])
        if rank_n == 3:
            continue
        rank_m, null = alg.rank_and_null(m)
        special.append(s)
        if rank_m <= 1:
            degs.append(Degeneracy(DegeneracyKind.UNDERCONSTRAINED, signs,
                                   f"{where}: the three planes coincide at d = {d_out(s):.12g}", d_out(s)))
        elif rank_m == 3:
            direction = np.append(null[0][:3], 0.0) if null.size else np.zeros(4)
            if abs(_eqn_value(eqn, direction)) <= 1e-10:
                degs.append(Degeneracy(DegeneracyKind.INTERSECTION_AT_INFINITY, signs,
                                       f"{where}: the planes meet at infinity at d = {d_out(s):.12g}", d_out(s)))
        else:
            rows = m[np.argsort(-np.linalg.norm(m[:, :3], axis=1))]
            line = None
            for i, j in ((0, 1), (0, 2), (1, 2)):
                line = intersect_two_planes(rows[i], rows[j], rel_tol=1e-9)
                if line is not None:
                    break
            if line is None:
                continue
            sols, on_eqn = line_solutions(s, line)
            if on_eqn:
                p0, v = line

                def evaluate(t: float, p0=p0, v=v, s=s) -> tuple:
                    return (np.array([s, *(p0 + t * v)]),)

                fams.append(("t", s, evaluate, f"{where}: planes share a line lying on the cone at d = {d_out(s):.12g}"))
                degs.append(Degeneracy(DegeneracyKind.ONE_PARAMETER_FAMILY, signs,
                                       f"{where}: a one-parameter family at d = {d_out(s):.12g}", d_out(s)))
            else:
                degs.append(Degeneracy(DegeneracyKind.REPEATED_ROOT, signs,
                                       f"{where}: the planes share a line at d = {d_out(s):.12g} "
                                       f"(double root; {len(sols)} solution(s) on it)", d_out(s)))
                for u in sols:
                    accept(u)

    if degree < 0:  # the polynomial vanishes identically: a family in d
        if not delta_is_zero:

            def evaluate_d(d: float) -> tuple:
                m = _numeric_planes(planes, d)
                h = np.linalg.solve(m[:, :3], -m[:, 3])
                return (np.array([d, *h]),)

            fams.append(("d", None, evaluate_d, f"{where}: the polynomial in d vanishes identically"))
            degs.append(Degeneracy(DegeneracyKind.ONE_PARAMETER_FAMILY, signs,
                                   f"{where}: a solution for every d (one-parameter family)"))
        return found, fams, degs, degree
    roots = alg.real_roots(poly_trimmed)
    before = len(found)
    seen: list[float] = []
    for d in roots:
        if any(abs(d - s) <= 1e-5 * (1.0 + abs(s)) for s in special):
            continue
        if any(abs(d - t) <= 1e-7 * (1.0 + abs(t)) for t in seen):
            degs.append(Degeneracy(DegeneracyKind.REPEATED_ROOT, signs,
                                   f"{where}: repeated root d = {d_out(d):.12g}", d_out(d)))
            continue
        seen.append(d)
        h = np.array([alg.poly_eval(p, d) for p in point])
        if abs(h[3]) <= 1e-14 * max(1.0, float(np.max(np.abs(h[:3])))):
            degs.append(Degeneracy(DegeneracyKind.INTERSECTION_AT_INFINITY, signs,
                                   f"{where}: root d = {d_out(d):.12g} meets the cone at infinity", d_out(d)))
            continue
        accept(np.array([d, *(h[:3] / h[3])]))
    if len(found) == 0 and not fams and before == 0:
        degs.append(Degeneracy(DegeneracyKind.NO_REAL_SOLUTION, signs,
                               f"{where}: no real solution (degree-{degree} polynomial in d)"))
    return found, fams, degs, degree
