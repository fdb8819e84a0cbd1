"""Completeness of the planar solvers against a multi-start numerical solve.

On random instances of every case, a batched Newton iteration from many random starts
solves the same oriented tangency equations; every real root it converges to must be
among the algebraic solutions, and every algebraic solution must satisfy the equations.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from cq_vrfillet.planar import Cycle, Point, Ray
from cq_vrfillet.planar.apollonius import apollonius
from cq_vrfillet.planar.clusters import merge_translational

SEED = 4_2024


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(SEED)


def random_element(kind: str, rng: np.random.Generator):
    if kind == "L":
        angle = rng.uniform(0.0, 2.0 * np.pi)
        return Ray(np.cos(angle), np.sin(angle), rng.normal(scale=3.0))
    if kind == "C":
        return Cycle(rng.normal(scale=3.0), rng.normal(scale=3.0), rng.choice([-1, 1]) * rng.uniform(0.5, 3.0))
    return Point(rng.normal(scale=3.0), rng.normal(scale=3.0))


def _rows(elements, signs, moving, direction):
    """Numeric description (kind, params, moving) of the signed elements."""
    rows = []
    for e, s, m in zip(elements, signs, moving):
        if isinstance(e, Ray):
            e = e if s > 0 else e.reversed()
            rows.append(("ray", np.array([e.a, e.b, e.c]), m))
        else:
            c = e.as_cycle() if isinstance(e, Point) else e
            c = c if s > 0 else c.reversed()
            rows.append(("cycle", np.array([c.x, c.y, c.r]), m))
    return rows


def _batched_newton(rows, starts, direction, iterations=60):
    """Newton on F(d, x, y, r) (or F(x, y, r) when no row moves), all starts at once."""
    u = starts.copy()
    has_d = u.shape[1] == 4
    ux, uy = direction
    for _ in range(iterations):
        if has_d:
            d, x, y, r = u.T
        else:
            x, y, r = u.T
            d = np.zeros_like(x)
        F = np.empty((len(u), len(rows)))
        J = np.zeros((len(u), len(rows), u.shape[1]))
        for k, (kind, p, m) in enumerate(rows):
            sx, sy = (ux * d, uy * d) if m else (0.0 * d, 0.0 * d)
            off = 1 if has_d else 0
            if kind == "ray":
                a, b, c = p
                F[:, k] = a * (x - sx) + b * (y - sy) + c - r
                if has_d and m:
                    J[:, k, 0] = -(a * ux + b * uy)
                J[:, k, off:] = [a, b, -1.0]
            else:
                cx, cy, cr = p
                dx, dy = x - sx - cx, y - sy - cy
                F[:, k] = dx**2 + dy**2 - (r - cr) ** 2
                if has_d and m:
                    J[:, k, 0] = -2.0 * (dx * ux + dy * uy)
                J[:, k, off] = 2.0 * dx
                J[:, k, off + 1] = 2.0 * dy
                J[:, k, off + 2] = -2.0 * (r - cr)
        with np.errstate(all="ignore"):
            ok = np.abs(np.linalg.det(J)) > 1e-14
            step = np.zeros_like(u)
            step[ok] = np.linalg.solve(J[ok], -F[ok][..., None])[..., 0]
            norm = np.linalg.norm(step, axis=1, keepdims=True)
            step = np.where(norm > 5.0, step * 5.0 / np.maximum(norm, 1e-300), step)
        u = u + step
    return u, np.max(np.abs(F), axis=1)


def _orientations(elements):
    free = [i for i, e in enumerate(elements) if not isinstance(e, Point)]
    for rest in itertools.product((1, -1), repeat=max(len(free) - 1, 0)):
        signs = [1] * len(elements)
        for i, s in zip(free, (1,) + rest):
            signs[i] = s
        yield tuple(signs)


MERGE_CASES = [
    ("LL", "LL"), ("CL", "LL"), ("CL", "CL"), ("CC", "LL"), ("CC", "CL"), ("CC", "CC"),
    ("PL", "LL"), ("PL", "PL"), ("LL", "CL"), ("LC", "CC"), ("PC", "CP"), ("LL", "PP"),
]


@pytest.mark.parametrize("kinds", MERGE_CASES, ids=lambda k: f"L({k[0]},{k[1]})")
def test_merge_translational_is_complete(kinds, rng: np.random.Generator) -> None:
    numeric_found = 0
    for _instance in range(3):
        shared = random_element("L", rng)
        cluster1 = [random_element(k, rng) for k in kinds[0]]
        cluster2 = [random_element(k, rng) for k in kinds[1]]
        elements = cluster1 + cluster2
        result = merge_translational(shared, cluster1, cluster2)
        scale = 10.0
        keys = np.array([[s.d, *s.center, abs(s.radius)] for s in result.solutions]).reshape(-1, 4)
        for sol in result.solutions:  # the equations accept every algebraic root
            size = max(scale, abs(sol.d), abs(sol.radius), *map(abs, sol.center))
            assert max(abs(r) for r in sol.residuals) <= 1e-9 * size
        for signs in _orientations(elements):
            rows = _rows(elements, signs, (False, False, True, True), shared.direction)
            starts = rng.uniform(-3 * scale, 3 * scale, size=(300, 4))
            u, fmax = _batched_newton(rows, starts, shared.direction)
            good = (fmax < 1e-9) & np.all(np.abs(u) < 1e3, axis=1)
            for root in u[good]:
                numeric_found += 1
                key = np.array([root[0], root[1], root[2], abs(root[3])])
                tol = 1e-5 * (1.0 + np.max(np.abs(key)))
                assert keys.size and np.min(np.max(np.abs(keys - key), axis=1)) <= tol, (
                    f"numeric root {root} with signs {signs} missed by the algebraic solver "
                    f"({kinds}, instance {_instance})"
                )
    assert numeric_found > 0  # the check is not vacuous


APOLLONIUS_CASES = ["LLL", "CLL", "CCL", "CCC", "PLL", "PPL", "PPP", "PCL", "PPC", "PCC", "LCL", "LLC"]


@pytest.mark.parametrize("kinds", APOLLONIUS_CASES)
def test_apollonius_is_complete(kinds, rng: np.random.Generator) -> None:
    numeric_found = 0
    for _instance in range(4):
        elements = [random_element(k, rng) for k in kinds]
        result = apollonius(*elements)
        keys = np.array([[*s.center, abs(s.radius)] for s in result.solutions]).reshape(-1, 3)
        for sol in result.solutions:
            size = max(10.0, abs(sol.radius), *map(abs, sol.center))
            assert max(abs(r) for r in sol.residuals) <= 1e-9 * size
        for signs in _orientations(elements):
            rows = _rows(elements, signs, (False,) * 3, (1.0, 0.0))
            starts = rng.uniform(-30.0, 30.0, size=(200, 3))
            u, fmax = _batched_newton(rows, starts, (1.0, 0.0))
            good = (fmax < 1e-9) & np.all(np.abs(u) < 1e3, axis=1)
            for root in u[good]:
                numeric_found += 1
                key = np.array([root[0], root[1], abs(root[2])])
                tol = 1e-5 * (1.0 + np.max(np.abs(key)))
                assert keys.size and np.min(np.max(np.abs(keys - key), axis=1)) <= tol, (
                    f"numeric root {root} with signs {signs} missed ({kinds})"
                )
    assert numeric_found > 0
