"""apollonius: closed-form instances for every element combination."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from cq_vrfillet.planar import Cycle, PlanarInputError, Point, Ray, tangency_residual
from cq_vrfillet.planar.apollonius import ApolloniusSolution, apollonius


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(11)


def verify(result, elements, size=10.0) -> None:
    for sol in result.solutions:
        assert isinstance(sol, ApolloniusSolution)
        for e, s in zip(elements, sol.signs):
            oriented = e if s > 0 else e.reversed()
            assert abs(tangency_residual(sol.cycle, oriented)) <= 1e-9 * max(size, abs(sol.radius))


def test_triangle_incircle_and_excircles() -> None:
    """Three lines in general position: the incircle and three excircles."""
    a, b, c = (0.0, 0.0), (4.0, 0.0), (0.0, 3.0)
    rays = [Ray.through_points(a, b), Ray.through_points(b, c), Ray.through_points(c, a)]
    result = apollonius(*rays)
    assert len(result.solutions) == 4
    radii = sorted(abs(s.radius) for s in result.solutions)
    area, s = 6.0, 6.0  # 3-4-5 triangle: r = A/s, r_a = A/(s - a)
    assert radii == pytest.approx(sorted([area / s, area / (s - 5.0), area / (s - 3.0), area / (s - 4.0)]))
    incircle = next(sol for sol in result.solutions if sol.signs == (1, 1, 1))
    assert incircle.center == pytest.approx((1.0, 1.0)) and incircle.radius == pytest.approx(1.0)
    verify(result, rays)


def test_three_points_circumcircle() -> None:
    pts = [Point(0.0, 0.0), Point(4.0, 0.0), Point(0.0, 3.0)]
    result = apollonius(*pts)
    assert len(result.solutions) == 1
    (sol,) = result.solutions
    assert sol.center == pytest.approx((2.0, 1.5)) and abs(sol.radius) == pytest.approx(2.5)
    assert sol.signs == (1, 1, 1)


def test_classical_apollonius_eight_circles() -> None:
    """Three mutually external circles: the classical eight tangent circles."""
    cycles = [Cycle(0.0, 0.0, 1.0), Cycle(6.0, 0.0, 1.5), Cycle(2.0, 5.0, 0.7)]
    result = apollonius(*cycles)
    assert len(result.solutions) == 8
    assert len({s.signs for s in result.solutions}) == 4  # two per orientation class
    verify(result, cycles)


def test_two_points_and_a_line() -> None:
    """Circles through (-1, 1), (1, 1) tangent to y = 0: centre (0, 1 + ...)."""
    result = apollonius(Point(-1.0, 1.0), Point(1.0, 1.0), Ray(0.0, 1.0, 0.0))
    # centre (0, k): k^2 = 1 + (k - 1)^2 -> k = 1; radius 1 (one circle, up to orientation)
    assert len(result.solutions) == 1
    assert result.solutions[0].center == pytest.approx((0.0, 1.0))
    assert abs(result.solutions[0].radius) == pytest.approx(1.0)


@pytest.mark.parametrize("kinds", ["".join(k) for k in itertools.product("PLC", repeat=3)])
def test_every_combination_random(kinds: str, rng: np.random.Generator) -> None:
    def element(kind):
        if kind == "L":
            t = rng.uniform(0, 2 * np.pi)
            return Ray(math.cos(t), math.sin(t), rng.normal(scale=3))
        if kind == "C":
            return Cycle(*rng.normal(scale=3, size=2), rng.uniform(0.3, 2.0) * rng.choice([-1, 1]))
        return Point(*rng.normal(scale=3, size=2))

    count = 0
    for _ in range(6):
        elements = [element(k) for k in kinds]
        result = apollonius(*elements)
        verify(result, elements)
        count += len(result.solutions)
        # no two solutions are the same geometric circle
        keys = {(round(s.center[0], 7), round(s.center[1], 7), round(abs(s.radius), 7)) for s in result.solutions}
        assert len(keys) == len(result.solutions)
        free = 3 - kinds.count("P")
        classes = 2 ** max(free - 1, 0)  # orientations reduced by the global flip
        assert len(result.solutions) <= 2 * classes  # a line meets a cone twice
    assert count > 0


def test_input_errors() -> None:
    with pytest.raises(PlanarInputError, match="element 2"):
        apollonius(Ray(0, 1, 0), "x", Ray(1, 0, 0))
