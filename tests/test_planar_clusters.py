"""merge_translational: degrees of Table 4, frames, orders, the paper's examples."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cq_vrfillet.errors import VRFilletError
from cq_vrfillet.planar import Cycle, PlanarInputError, Point, Ray, tangency_residual
from cq_vrfillet.planar.clusters import (
    PAPER_DEGREE,
    TranslationalFamily,
    TranslationalSolution,
    merge_translational,
)
from cq_vrfillet.planar.results import DegeneracyKind

SQRT2, SQRT3 = math.sqrt(2.0), math.sqrt(3.0)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(7)


def random_element(kind: str, rng: np.random.Generator):
    if kind == "L":
        angle = rng.uniform(0.0, 2.0 * np.pi)
        return Ray(np.cos(angle), np.sin(angle), rng.normal(scale=3.0))
    if kind == "C":
        return Cycle(*rng.normal(scale=3.0, size=2), rng.choice([-1, 1]) * rng.uniform(0.5, 3.0))
    return Point(*rng.normal(scale=3.0, size=2))


def prop8_ray(theta_deg: float, x0: float, y0: float) -> Ray:
    """The paper's Proposition 8: the ray at angle theta through (x0, y0)."""
    t = math.radians(theta_deg)
    return Ray(-math.sin(t), -math.cos(t), x0 * math.sin(t) + y0 * math.cos(t))


def check_solution(sol: TranslationalSolution, shared: Ray, cluster1, cluster2, scale: float) -> None:
    """Recompute the four oriented tangencies from scratch."""
    ux, uy = shared.direction
    placed = list(cluster1) + [e.translated(sol.d * ux, sol.d * uy) for e in cluster2]
    size = max(scale, abs(sol.d), abs(sol.radius), *map(abs, sol.center))
    for element, sign, reported in zip(placed, sol.signs, sol.residuals):
        oriented = element if sign > 0 else element.reversed()
        residual = tangency_residual(sol.cycle, oriented)
        assert abs(residual) <= 1e-9 * size
        assert residual == pytest.approx(reported, abs=1e-12 * size)


@pytest.mark.parametrize(
    "kinds",
    [("LL", "LL"), ("CL", "LL"), ("CL", "CL"), ("CC", "LL"), ("CC", "CL"), ("CC", "CC")],
)
def test_polynomial_degree_is_the_papers(kinds, rng: np.random.Generator) -> None:
    shared = Ray(0.0, 1.0, 0.0)
    cluster1 = [random_element(k, rng) for k in kinds[0]]
    cluster2 = [random_element(k, rng) for k in kinds[1]]
    result = merge_translational(shared, cluster1, cluster2)
    assert result.case == f"L({kinds[0]},{kinds[1]})"
    assert set(result.polynomial_degrees.values()) == {PAPER_DEGREE[result.case]}
    assert len(result.polynomial_degrees) == 8  # 2^4 orientations / global flip
    for sol in result.solutions:
        check_solution(sol, shared, cluster1, cluster2, 10.0)


def test_point_incident_to_its_line_gives_double_roots(rng: np.random.Generator) -> None:
    """Sect. 3.2, degeneracy 1: the circle must pass through a point lying on L2.

    The cone of the point meets the plane of L2 in a (double) line, the quadratic has a
    double root, and each orientation class gives one circle: four, since a point has no
    orientation of its own (the paper's "8" counts the point's two orientations).
    """
    line = Ray(0.3, -0.9, 1.0)
    fx, fy = line.foot
    on_line = Point(fx + 2.0 * line.b, fy - 2.0 * line.a)
    cluster2 = [random_element("L", rng), random_element("L", rng)]
    result = merge_translational(Ray(0.0, 1.0, 0.0), [on_line, line], cluster2)
    assert result.case == "L(CL,LL)"
    assert len(result.solutions) == 4
    assert len({s.signs for s in result.solutions}) == 4
    assert any(d.kind is DegeneracyKind.REPEATED_ROOT for d in result.degeneracies)
    for sol in result.solutions:
        check_solution(sol, Ray(0.0, 1.0, 0.0), [on_line, line], cluster2, 10.0)


def test_any_frame_any_order_any_fixed_cluster(rng: np.random.Generator) -> None:
    """Rigidly moving everything moves the answers; orders and roles do not matter."""
    shared = Ray(0.0, 1.0, 0.0)
    cluster1 = [random_element("C", rng), random_element("L", rng)]
    cluster2 = [random_element("C", rng), random_element("C", rng)]
    base = merge_translational(shared, cluster1, cluster2)
    assert base.case == "L(CC,CL)" and base.fixed_cluster == 2
    angle, shift = 0.7, (3.0, -2.0)

    def move(e):
        return e.rotated(angle).translated(*shift)

    moved = merge_translational(move(shared), [move(e) for e in cluster1[::-1]], [move(e) for e in cluster2[::-1]])
    assert len(moved.solutions) == len(base.solutions) > 0
    for sol in moved.solutions:
        check_solution(sol, move(shared), [move(e) for e in cluster1[::-1]], [move(e) for e in cluster2[::-1]], 10.0)
    cos_a, sin_a = math.cos(angle), math.sin(angle)
    expected = sorted(
        (round(s.d, 6), round(cos_a * s.center[0] - sin_a * s.center[1] + shift[0], 6),
         round(sin_a * s.center[0] + cos_a * s.center[1] + shift[1], 6), round(abs(s.radius), 6))
        for s in base.solutions
    )
    got = sorted((round(s.d, 6), round(s.center[0], 6), round(s.center[1], 6), round(abs(s.radius), 6)) for s in moved.solutions)
    assert got == expected
    # Swapping the clusters: sliding cluster 1 by -d is the same as cluster 2 by +d.
    swapped = merge_translational(shared, cluster2, cluster1)
    assert sorted(round(-s.d, 6) for s in swapped.solutions) == sorted(round(s.d, 6) for s in base.solutions)
    # Reversing the shared ray reverses the sliding direction.
    flipped = merge_translational(shared.reversed(), cluster1, cluster2)
    assert sorted(round(-s.d, 6) for s in flipped.solutions) == sorted(round(s.d, 6) for s in base.solutions)


def test_invalid_input_names_the_element() -> None:
    with pytest.raises(PlanarInputError, match="cluster2"):
        merge_translational(Ray(0, 1, 0), [Ray(1, 0, 0), Ray(0, 1, 1)], [Ray(1, 0, 0)])
    with pytest.raises(PlanarInputError, match=r"cluster1\[1\]"):
        merge_translational(Ray(0, 1, 0), [Ray(1, 0, 0), (1.0, 2.0)], [Ray(1, 0, 0), Ray(1, 1, 0)])
    with pytest.raises(VRFilletError, match="shared"):
        merge_translational(Cycle(0, 0, 1), [Ray(1, 0, 0), Ray(0, 1, 1)], [Ray(1, 0, 0), Ray(1, 1, 0)])


# --- the paper's worked examples, built from their geometric descriptions -------------


def example1():
    """Example 1: angles 120/60 degrees through (0, -10), 70/40 degrees through (0, -5)."""
    cluster1 = [prop8_ray(120.0, 0.0, -10.0), prop8_ray(60.0, 0.0, -10.0)]
    cluster2 = [prop8_ray(70.0, 0.0, -5.0), prop8_ray(40.0, 0.0, -5.0)]
    return Ray(0.0, 1.0, 0.0), cluster1, cluster2


def test_example1_all_eight_orientations() -> None:
    shared, cluster1, cluster2 = example1()
    result = merge_translational(shared, cluster1, cluster2)
    assert result.case == "L(LL,LL)"
    # One solution per orientation class: eight (Sect. 3.1, "up to eight solutions").
    assert len(result.solutions) == 8
    assert len({s.signs for s in result.solutions}) == 8
    for sol in result.solutions:
        check_solution(sol, shared, cluster1, cluster2, 10.0)
        # Tangent to both lines of cluster 1, whose bisectors are x = 0 and y = -10.
        assert abs(sol.center[0]) <= 1e-9 * 10 or abs(sol.center[1] + 10.0) <= 1e-9 * 10


def example2():
    """Example 2 from its description (see docs/planar.md for the printed data)."""
    c1 = Cycle(0.0, 7.5 - 40.0 * SQRT3, 15.0)
    c3 = Cycle(0.0, 22.5 * SQRT2, 20.0)
    # L2: the 120-degree tangent of C1 with normal (sqrt3/2, 1/2), C1 on its right;
    # L4: the tangent of C3 with normal (-1/sqrt2, 1/sqrt2), C3 on its right.
    l2 = Ray(SQRT3 / 2.0, 0.5, -c1.r - 0.5 * c1.y)
    l4 = Ray(-1.0 / SQRT2, 1.0 / SQRT2, -c3.r - c3.y / SQRT2)
    # "translate the rays away from their normals by 25 and 30 units"
    return Ray(0.0, 1.0, 0.0), [c1, l2.offset(-25.0)], [c3, l4.offset(-30.0)], (l2, l4)


def test_example2_from_description() -> None:
    shared, cluster1, cluster2, (l2, l4) = example2()
    assert tangency_residual(Cycle(*cluster1[0].center, -cluster1[0].r), l2) == pytest.approx(0.0, abs=1e-12)
    assert tangency_residual(Cycle(*cluster2[0].center, -cluster2[0].r), l4) == pytest.approx(0.0, abs=1e-12)
    result = merge_translational(shared, cluster1, cluster2)
    assert result.case == "L(CL,CL)"
    as_given = [s for s in result.solutions if s.signs == (1, 1, 1, 1)]
    assert len(as_given) == 4  # "We get four solutions": the quartic's four real roots
    for sol in result.solutions:
        check_solution(sol, shared, cluster1, cluster2, 100.0)
        # the circle's distance to the unshifted rays is the stated one (30 / 25 in the
        # statement, 25 / 30 in the construction the text carries out)
    for sol in as_given:
        assert l2.signed_distance(*sol.center) - sol.radius == pytest.approx(-25.0, abs=1e-8)
        placed = l4.translated(sol.d)
        assert placed.signed_distance(*sol.center) - sol.radius == pytest.approx(-30.0, abs=1e-8)


def test_example2_printed_data_is_inconsistent_with_its_description() -> None:
    """The printed L'2 is not a tangent of C1 shifted by 25 or 30 (nor L'4 of C3)."""
    c1 = Cycle(0.0, 7.5 - 40.0 * SQRT3, 15.0)
    l2p = Ray(SQRT3 / 2.0, 0.5, 15.0 / 4.0 + 22.5 * SQRT3)
    c3 = Cycle(0.0, 22.5 * SQRT2, 20.0)
    l4p = Ray(-1.0 / SQRT2, 1.0 / SQRT2, 55.0)
    assert l2p.signed_distance(*c1.center) == pytest.approx(7.5 + 2.5 * SQRT3)
    assert l4p.signed_distance(*c3.center) == pytest.approx(77.5)
    for shift in (25.0, 30.0):
        for side in (15.0, -15.0):
            assert abs(abs(l2p.signed_distance(*c1.center)) - abs(side + shift)) > 1.0
            assert abs(abs(l2p.signed_distance(*c1.center)) - abs(side - shift)) > 1.0
    printed = merge_translational(Ray(0.0, 1.0, 0.0), [c1, l2p], [c3, l4p])
    assert len(printed.solutions) == 4  # over all orientations; none for (+,+,+,+)
    assert not [s for s in printed.solutions if s.signs == (1, 1, 1, 1)]
    for sol in printed.solutions:
        check_solution(sol, Ray(0.0, 1.0, 0.0), [c1, l2p], [c3, l4p], 100.0)


def example3():
    """Example 3: C2, C4 enlarged by 3 (distances 12 and 15 to circles of radius 10, 15)."""
    cluster1 = [Cycle(0.0, 110.0, 10.0), Cycle(-8.0, 75.0, 15.0).offset(-3.0)]
    cluster2 = [Cycle(0.0, 22.0, 10.0), Cycle(35.0, 30.0, 15.0).offset(-3.0)]
    return Ray(0.0, 1.0, 0.0), cluster1, cluster2


def test_example3_repeated_root_gives_two_solutions() -> None:
    shared, cluster1, cluster2 = example3()
    assert cluster1[1] == Cycle(-8.0, 75.0, 18.0) and cluster2[1] == Cycle(35.0, 30.0, 18.0)
    result = merge_translational(shared, cluster1, cluster2)
    assert result.case == "L(CC,CC)"
    as_given = sorted((s for s in result.solutions if s.signs == (1, 1, 1, 1)), key=lambda s: s.d)
    assert len(as_given) == 4
    # The repeated root: C1 and T(C3, d) stacked symmetrically... the planes share a
    # line at d = -88 and it carries two solutions; the other two roots are simple.
    assert as_given[0].d == pytest.approx(-88.0) and as_given[1].d == pytest.approx(-88.0)
    assert as_given[0].radius != pytest.approx(as_given[1].radius)
    assert as_given[2].d > 0 and as_given[3].d > 0
    assert any(
        d.kind is DegeneracyKind.REPEATED_ROOT and d.signs == (1, 1, 1, 1) for d in result.degeneracies
    )
    for sol in result.solutions:
        check_solution(sol, shared, cluster1, cluster2, 110.0)
    for sol in as_given:
        # The sketch circle is the solution offset back by 12 (|r| 12 smaller when the
        # circles lie outside each other, as the paper says).
        sketch_circle = sol.cycle.offset(-12.0)
        placed = [Cycle(0.0, 22.0 + 0.0, 10.0).translated(sol.d), Cycle(35.0, 30.0, 15.0).translated(sol.d)]
        originals = [Cycle(0.0, 110.0, 10.0), Cycle(-8.0, 75.0, 15.0), *placed]
        for original, distance in zip(originals, (12.0, 15.0, 12.0, 15.0)):
            gap = math.hypot(sketch_circle.x - original.x, sketch_circle.y - original.y)
            assert abs(gap - abs(sketch_circle.r - original.r)) == pytest.approx(distance, abs=1e-7)
    assert len(result.solutions) == 32  # every orientation class has its four


def test_result_is_a_sequence_of_solutions() -> None:
    shared, cluster1, cluster2 = example1()
    result = merge_translational(shared, cluster1, cluster2)
    assert len(result) == 8 and list(result) == list(result.solutions)
    assert isinstance(result[0], TranslationalSolution) and not result[0].is_family
    assert not any(isinstance(item, TranslationalFamily) for item in result)
