"""Degenerate constructions: each reported degeneracy is met and named."""

from __future__ import annotations

import math

import pytest

from cq_vrfillet.planar import Cycle, Point, Ray, tangency_residual
from cq_vrfillet.planar.apollonius import ApolloniusFamily, apollonius
from cq_vrfillet.planar.clusters import TranslationalFamily, merge_translational
from cq_vrfillet.planar.results import DegeneracyKind

SHARED = Ray(0.0, 1.0, 0.0)


def kinds(result) -> set:
    return {d.kind for d in result.degeneracies}


def test_llll_family_when_l12_lies_in_the_swept_plane() -> None:
    """Sect. 3.1: L12 inside the plane swept by L34 gives a solution for every d."""
    floor, ceiling = Ray(0.0, 1.0, 0.0), Ray(0.0, -1.0, 2.0)  # y = 0 (+x), y = 2 (-x)
    apex = (0.0, 1.0 - math.sqrt(2.0))  # the 45-degree pair touching the circle ((0, 1), 1)
    up = Ray.through_point_at_angle(apex, math.pi / 4.0)
    down = Ray.through_point_at_angle(apex, 3.0 * math.pi / 4.0)
    result = merge_translational(SHARED, [floor, ceiling], [up, down])
    families = [f for f in result.families if isinstance(f, TranslationalFamily)]
    assert families and all(f.is_family for f in families)
    assert DegeneracyKind.ONE_PARAMETER_FAMILY in kinds(result)
    family = next(f for f in families if f.parameter == "d")
    for d in (-3.0, 0.0, 2.5):
        (member,) = family.at(d)
        assert member.d == pytest.approx(d)
        assert max(abs(r) for r in member.residuals) <= 1e-9
        assert abs(member.radius) == pytest.approx(1.0)
    assert family in list(result)  # iteration yields families after the solutions


def test_llll_no_solution_when_lead_coefficient_vanishes() -> None:
    """Cluster 2 parallel to the shared line: d drops out; the constant term does not vanish."""
    cluster1 = [Ray(1.0, 0.0, 0.0), Ray.through_point_at_angle((0.0, 0.0), math.pi / 3.0)]
    cluster2 = [Ray(0.0, 1.0, -3.0), Ray(0.0, -1.0, 5.5)]  # y = 3 (+x), y = 5.5 (-x)
    result = merge_translational(SHARED, cluster1, cluster2)
    assert not result.solutions and not result.families
    assert kinds(result) == {DegeneracyKind.NO_REAL_SOLUTION}
    assert all(deg == 0 or deg == -1 for deg in result.polynomial_degrees.values())
    assert all("L(LL,LL)" in d.message for d in result.degeneracies)


def test_coincident_planes_underconstrained() -> None:
    """Sect. 3.2 degeneracy 3: L2, L3, L4 one line parallel to the x-axis."""
    line = Ray(0.0, 1.0, -2.0)
    result = merge_translational(SHARED, [Cycle(1.0, 5.0, 1.0), line], [line, line])
    assert DegeneracyKind.UNDERCONSTRAINED in kinds(result)
    under = [d for d in result.degeneracies if d.kind is DegeneracyKind.UNDERCONSTRAINED]
    assert all("L(CL,LL)" in d.message for d in under)


def test_planes_share_a_line_at_one_d() -> None:
    """Sect. 3.3: at one d the three planes share a line; the line meets the cone twice."""
    cluster1 = [Cycle(0.0, 110.0, 10.0), Cycle(-8.0, 75.0, 18.0)]
    cluster2 = [Cycle(0.0, 22.0, 10.0), Cycle(35.0, 30.0, 18.0)]
    result = merge_translational(SHARED, cluster1, cluster2)
    repeated = [d for d in result.degeneracies if d.kind is DegeneracyKind.REPEATED_ROOT and d.d is not None]
    assert repeated and all(d.d == pytest.approx(-88.0) for d in repeated)
    on_line = [s for s in result.solutions if s.d == pytest.approx(-88.0) and s.signs == repeated[0].signs]
    assert len(on_line) == 2


def test_intersection_at_infinity_is_reported() -> None:
    """Two rays parallel with the same direction: their planes meet only at infinity."""
    result = apollonius(Ray(0.0, 1.0, 0.0), Ray(0.0, 1.0, -2.0), Ray(1.0, 0.0, 0.0))
    assert DegeneracyKind.INTERSECTION_AT_INFINITY in kinds(result)
    # the other orientation (opposite directions) has its two circles of radius 1
    assert sorted(abs(s.radius) for s in result.solutions) == pytest.approx([1.0, 1.0])


def test_merge_at_infinity_when_rays_of_both_clusters_are_parallel() -> None:
    """L2 parallel to L3 with the same orientation: Δ vanishes for every d."""
    cluster1 = [Cycle(0.0, 3.0, 1.0), Ray.through_point_at_angle((0.0, 1.0), 0.5)]
    cluster2 = [Ray.through_point_at_angle((4.0, 1.0), 0.5), Ray.through_point_at_angle((2.0, 0.0), 2.0)]
    result = merge_translational(SHARED, cluster1, cluster2)
    assert result.case == "L(CL,LL)"
    for sol in result.solutions:
        assert max(abs(r) for r in sol.residuals) <= 1e-9 * 10


def test_apollonius_family_of_cycles_tangent_at_a_point() -> None:
    """A cycle, a ray touching it at P, and P: every cycle tangent to the ray at P.

    The planes P(C, P) and C(L) coincide and touch the cone of C along a generator,
    which is the returned one-parameter family.
    """
    cycle = Cycle(0.0, 1.0, 1.0)
    floor = Ray(0.0, 1.0, 0.0)
    result = apollonius(cycle, floor, Point(0.0, 0.0))
    families = [f for f in result.families if isinstance(f, ApolloniusFamily)]
    assert families
    for f in families:
        for t in (-2.0, 0.3, 1.7):
            member = f.at(t)
            signed = [cycle if f.signs[0] > 0 else cycle.reversed(), floor if f.signs[1] > 0 else floor.reversed(), Point(0.0, 0.0)]
            assert max(abs(tangency_residual(member, e)) for e in signed) <= 1e-9


def test_apollonius_coincident_elements_underconstrained() -> None:
    result = apollonius(Cycle(0.0, 0.0, 1.0), Ray(0.0, 1.0, 2.0), Ray(0.0, 1.0, 2.0))
    assert DegeneracyKind.UNDERCONSTRAINED in kinds(result)
    assert any("coincide" in d.message for d in result.degeneracies)


def test_no_real_solution_nested_circles() -> None:
    """A circle strictly inside another, and a point outside both: nothing touches all."""
    result = apollonius(Cycle(0.0, 0.0, 5.0), Cycle(0.5, 0.0, 1.0), Point(10.0, 0.0))
    assert not result.solutions
    assert DegeneracyKind.NO_REAL_SOLUTION in kinds(result)
