"""Single-point evaluation: the fast forms a march uses agree with the batched ones.

A march evaluates one (u, v) at a time, through ``SurfaceBase._point_derivatives``:
B-splines on their knot span's power-basis polynomial, analytic surfaces in scalar
arithmetic, and every surface remembering its last pair.  Each must give the batched
evaluation's values to rounding, and the memo must hand out nothing a caller could
change.
"""

from __future__ import annotations

import numpy as np
import pytest

from cq_vrfillet import surfaces as S
from cq_vrfillet.surfaces.bspline import BSplineSurface

# relative to max(1, |value|): rounding of a power form of degree <= 4 a little past its domain
RELATIVE = 1e-13


def _relative_gap(batched, single) -> float:
    return max(float(np.abs(a - b).max()) / max(1.0, float(np.abs(a).max())) for a, b in zip(batched, single))


def _random_knots(rng, n_ctrl: int, degree: int) -> np.ndarray:
    """Clamped knots on [−0.5, 3.5]; sometimes a knot of multiplicity ``degree`` (a crease)."""
    inner = np.sort(rng.uniform(0.0, 3.0, n_ctrl - degree - 1))
    if inner.size > degree and rng.random() < 0.4:
        inner[1:1 + degree] = inner[0]
    return np.r_[np.full(degree + 1, -0.5), np.sort(inner), np.full(degree + 1, 3.5)]


@pytest.mark.parametrize("seed", range(12))
def test_bspline_span_polynomials_match_the_recursion(seed):
    """At random points, the knots and the domain's corners (a little past the domain
    too, where a march's Newton may go), on the surface and on each creased piece."""
    rng = np.random.default_rng(seed)
    pu, pv = (int(x) for x in rng.integers(1, 5, 2))
    nu, nv = pu + int(rng.integers(1, 5)), pv + int(rng.integers(1, 5))
    weights = rng.uniform(0.5, 2.0, (nu, nv)) if seed % 2 else None
    surface = BSplineSurface(rng.normal(size=(nu, nv, 3)) * 5.0, _random_knots(rng, nu, pu),
                             _random_knots(rng, nv, pv), pu, pv, weights)
    for piece in (surface,) + tuple(surface._pieces):
        umin, umax, vmin, vmax = piece.domain
        us = np.r_[rng.uniform(umin - 0.2, umax + 0.2, 15), np.clip(surface.knots_u, umin, umax)]
        vs = np.r_[rng.uniform(vmin - 0.2, vmax + 0.2, 15), np.clip(surface.knots_v, vmin, vmax)]
        for u, v in zip(us, np.resize(vs, us.size)):
            batched = piece._derivatives(np.array(u), np.array(v))
            assert _relative_gap(batched, piece._evaluate_point(float(u), float(v))) < RELATIVE, (u, v)


def test_bspline_with_equal_weights_is_evaluated_as_a_polynomial():
    rng = np.random.default_rng(3)
    cp = rng.normal(size=(4, 4, 3))
    plain = S.bezier_surface(cp)
    weighted = S.bezier_surface(cp, np.full((4, 4), 2.5))
    assert not weighted._polynomials.rational
    for u, v in rng.uniform(-0.1, 1.1, (10, 2)):
        assert _relative_gap(plain._evaluate_point(u, v), weighted._evaluate_point(u, v)) < RELATIVE


def test_point_memo_is_read_only_and_per_surface():
    """The remembered arrays cannot be written; the same pair gives the same values,
    another pair new ones, and a reversed copy its own normal."""
    patch = S.bezier_surface(np.random.default_rng(5).normal(size=(4, 4, 3)))
    first = patch.derivatives([0.3, 0.6])
    with pytest.raises(ValueError):
        first.point[0] = 1.0
    again = patch.derivatives(np.array([0.3, 0.6]))
    assert all(np.array_equal(a, b) for a, b in zip(first, again))
    other = patch.derivatives([0.7, 0.2])
    assert not np.array_equal(first.point, other.point)
    assert np.array_equal(patch.reversed().normal([0.7, 0.2]), -patch.normal([0.7, 0.2]))
    assert _relative_gap(patch._derivatives(np.array([0.3]), np.array([0.6])),
                         [x[None] for x in patch.derivatives([0.3, 0.6])]) < RELATIVE


def _analytic_surfaces():
    frame = S.Frame.make((1.0, -2.0, 0.5), (0.3, -0.4, 0.87), (1.0, 0.2, 0.0))
    left_handed = S.Frame.make((0.0, 1.0, 2.0), (0.0, 0.6, 0.8), (1.0, 0.0, 0.0), y_dir=(0.0, -0.8, 0.6))
    return [S.Plane(frame), S.Cylinder(frame, 2.5), S.Cone(frame, 1.5, 0.4), S.Cone(left_handed, 2.0, -0.7),
            S.Sphere(frame, 3.0), S.Torus(frame, 4.0, 1.25), S.Torus(left_handed, 4.0, 1.25).reversed()]


@pytest.mark.parametrize("surface", _analytic_surfaces(), ids=lambda s: type(s).__name__)
def test_analytic_scalar_forms_match_the_vectorised_ones(surface):
    rng = np.random.default_rng(11)
    for u, v in np.column_stack([rng.uniform(-7.0, 7.0, 40), rng.uniform(-3.0, 3.0, 40)]):
        batched = surface._derivatives(np.array(u), np.array(v))
        assert _relative_gap(batched, surface._evaluate_point(float(u), float(v))) < 1e-14, (u, v)
        normal = surface.normal([u, v])
        d = surface._derivatives(np.array([u]), np.array([v]))
        assert np.allclose(normal, S.base.unit_normal(d, surface.sense)[0], rtol=0.0, atol=1e-14)
