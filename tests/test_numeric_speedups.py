"""The numeric core's fast paths against the slow ones they replace, on real surfaces.

Each fast path must give what the general form gives, to rounding or bit for bit: the
fit's banded normal equations (against dense least squares of the collocation matrix
built from the curve itself), the batched 9 × 9 null-vector solve (against the SVD),
the spine system in floats (against the batched arrays), OCCT's single-point D2
(against the batched loop), the patches' monomials (against the single-point rows), a
plane's kept normal, and the inside-face test of floats (against the classifier).  The
spine states and fits they build must still satisfy eqs. 2–9 and their tolerances.
"""

from __future__ import annotations

import math

import cadquery as cq
import numpy as np
import pytest

import cq_vrfillet as vr
from cq_vrfillet import fit as fit_module
from cq_vrfillet import laws, surfaces
from cq_vrfillet.edges import edge_surfaces
from cq_vrfillet.spine import _svd_tangents, spine_system_batch, spine_tangents_batch
from cq_vrfillet.surfaces.occt import OCCTSurface

from conftest import BEZIER_FLOOR, BEZIER_WALL, INCLINE, bezier_face, normalised_system_residual


@pytest.fixture(scope="module")
def occt_bezier_pair():
    """The Fig. 11 patches as OCCT faces, and a start point on their intersection."""
    floor = surfaces.from_face(bezier_face(BEZIER_FLOOR))
    wall = surfaces.from_face(bezier_face(BEZIER_WALL))
    from conftest import intersection_point

    return floor, wall, intersection_point(floor, wall, (1.0, 0.0, 0.5))


@pytest.fixture(scope="module")
def plate_and_cylinder():
    plate = surfaces.Plane.through((0, 0, 0), (math.sin(INCLINE), 0, math.cos(INCLINE)), bounds=(-20, 20, -20, 20))
    cylinder = surfaces.Cylinder(surfaces.Frame.make((0, 0, -10), (0, 0, 1)), 3.0, bounds=(0, 2 * math.pi, 0, 30))
    return plate, cylinder, np.array([3.0, 0.0, -3.0 * math.tan(INCLINE)])


# -- least squares on the banded normal equations ----------------------------------------
def _dense_collocation(beta: np.ndarray, knots: np.ndarray, count: int, periodic: bool) -> np.ndarray:
    """The collocation matrix built column by column from the curve itself (unit control
    points): independent of the solver and of the design-matrix code."""
    columns = []
    for j in range(count):
        unit = np.zeros((count, 1))
        unit[j] = 1.0
        columns.append(fit_module.FittedCurve(3, knots, unit, periodic)(beta)[:, 0])
    return np.column_stack(columns)


def _spine_data(P, Q, law, start):
    spine = vr.march_spine(P, Q, law, start)
    data = np.column_stack([spine.points, spine.foot_p, spine.foot_q])
    beta = fit_module.chord_length_params(spine.points, spine.closed)  # not the unwrapped angles' jump
    return spine, data, beta


@pytest.mark.parametrize("count", [4, 7, 10])
def test_banded_least_squares_equals_dense_least_squares_on_an_open_spine(occt_bezier_pair, count):
    floor, wall, start = occt_bezier_pair
    spine, data, beta = _spine_data(floor, wall, laws.constant(3.0), start)
    if count > len(spine) - 1:
        pytest.skip("more control points than the data supports")
    knots = fit_module.open_uniform_knots(count)
    values, first, _ = fit_module._collocation(beta, count, 3, False, knots)
    banded = fit_module._banded_least_squares(values, first, data, count, False)
    assert banded is not None  # the banded path itself, not its fallback
    reference, *_ = np.linalg.lstsq(_dense_collocation(beta, knots, count, False), data, rcond=None)
    scale = float(np.abs(reference).max())
    assert float(np.abs(banded - reference).max()) <= 1e-12 * scale
    curve = fit_module.least_squares_curve(data, beta, count, False)
    assert float(np.abs(curve.control_points - reference).max()) <= 1e-12 * scale


@pytest.mark.parametrize("count", [5, 7, 11, 20, 40])
def test_periodic_least_squares_equals_dense_least_squares_on_a_closed_spine(plate_and_cylinder, count):
    """The cyclic bands through the Schur complement (count ≥ 7), and the sparse LU below
    that, both against the dense solution, with the closed spine's drift."""
    plate, cylinder, start = plate_and_cylinder
    spine, data, beta = _spine_data(plate, cylinder, laws.arc_length(1.0), start)
    assert spine.closed
    drift = np.zeros(7)
    drift[5] = 2.0 * math.pi * round((data[-1, 5] - data[0, 5]) / (2.0 * math.pi))
    knots = fit_module.periodic_uniform_knots(count)
    target = data - beta[:, None] * drift[None, :]
    reference, *_ = np.linalg.lstsq(_dense_collocation(beta, knots, count, True), target, rcond=None)
    scale = float(np.abs(reference).max())
    curve = fit_module.least_squares_curve(data, beta, count, True, drift)
    assert float(np.abs(curve.control_points - reference).max()) <= 1e-12 * scale
    values, first, _ = fit_module._collocation(beta, count, 3, True, knots)
    banded = fit_module._banded_least_squares(values, first, target, count, True) if count >= 7 else None
    if count >= 7:
        assert banded is not None
        assert float(np.abs(banded - reference).max()) <= 1e-12 * scale


def test_periodic_least_squares_with_fit_knots_at_breaks(plate_and_cylinder):
    plate, cylinder, start = plate_and_cylinder
    _, data, beta = _spine_data(plate, cylinder, laws.arc_length(1.0), start)
    count = 16
    knots = fit_module.breakpoint_knots(count, [0.0, 0.31, 0.62], [2, 3, 2], True)
    reference, *_ = np.linalg.lstsq(_dense_collocation(beta, knots, count, True), data, rcond=None)
    curve = fit_module.least_squares_curve(data, beta, count, True, knots=knots)
    assert float(np.abs(curve.control_points - reference).max()) <= 1e-12 * float(np.abs(reference).max())


def test_a_knot_span_without_data_falls_back_to_the_minimum_norm_solution():
    """Data only in the first half: N is singular, Cholesky refuses, lstsq answers."""
    beta = np.linspace(0.0, 0.45, 30)
    data = np.column_stack([np.sin(beta), np.cos(beta)])
    knots = fit_module.open_uniform_knots(10)
    values, first, _ = fit_module._collocation(beta, 10, 3, False, knots)
    assert fit_module._banded_least_squares(values, first, data, 10, False) is None
    curve = fit_module.least_squares_curve(data, beta, 10, False)
    reference, *_ = np.linalg.lstsq(_dense_collocation(beta, knots, 10, False), data, rcond=None)
    assert float(np.abs(curve.control_points - reference).max()) <= 1e-12
    assert np.all(curve.control_points[-3:] == 0.0)  # the minimum norm: nothing where no data is


# -- null vectors of the spine's Jacobian --------------------------------------------------
def _jacobians(P, Q, law, spine):
    _, jacobians = spine_system_batch(P, Q, law, spine.states)
    return jacobians


@pytest.mark.parametrize("law", [laws.constant(3.0), laws.arc_length(3.0), laws.power(3.0, 1.4)],
                         ids=["constant", "c/theta", "c/theta^1.4"])
def test_batched_null_vectors_equal_the_svd_on_occt_bezier_faces(occt_bezier_pair, law):
    floor, wall, start = occt_bezier_pair
    spine = vr.march_spine(floor, wall, law, start)
    jacobians = _jacobians(floor, wall, law, spine)
    fast = spine_tangents_batch(jacobians, spine.tangents)
    slow = _svd_tangents(jacobians, spine.tangents)
    assert float(np.abs(fast - slow).max()) <= 1e-12
    assert np.allclose(np.linalg.norm(fast[:, :3], axis=1), 1.0, rtol=0.0, atol=1e-14)
    residual = np.einsum("nij,nj->ni", jacobians, fast)
    assert float(np.abs(residual).max()) <= 1e-12 * float(np.abs(jacobians).max())
    assert np.all(np.einsum("ij,ij->i", fast[:, :3], spine.tangents) > 0.0)


def test_batched_null_vectors_equal_the_svd_on_a_closed_spine_with_nine_vector_orientation(plate_and_cylinder):
    plate, cylinder, start = plate_and_cylinder
    law = laws.power(1.0, 2.0)
    spine = vr.march_spine(plate, cylinder, law, start)
    jacobians = _jacobians(plate, cylinder, law, spine)
    nine = _svd_tangents(jacobians, spine.tangents)
    fast = spine_tangents_batch(jacobians, np.roll(nine, 1, axis=0))  # the neighbour's tangent
    assert float(np.abs(fast - _svd_tangents(jacobians, np.roll(nine, 1, axis=0))).max()) <= 1e-12


def test_an_orientation_orthogonal_to_the_tangent_takes_the_svd(plate_and_cylinder):
    """[J; p] is singular when p ⟂ the null vector: those rows are the SVD's, the rest solved."""
    plate, cylinder, start = plate_and_cylinder
    law = laws.constant(1.0)
    spine = vr.march_spine(plate, cylinder, law, start)
    jacobians = _jacobians(plate, cylinder, law, spine)
    exact = _svd_tangents(jacobians, spine.tangents)
    previous = exact.copy()
    previous[::2] = np.cross(exact[::2, :3], [0.0, 0.0, 1.0]) @ np.eye(3, 9)  # ⟂ the spatial tangent, zero feet
    previous[::2, 3:] = 0.0
    fast = spine_tangents_batch(jacobians, previous)
    assert np.array_equal(fast[::2], _svd_tangents(jacobians[::2], previous[::2]))
    assert float(np.abs(fast[1::2] - exact[1::2]).max()) <= 1e-12


# -- single points and inside tests on OCCT faces ------------------------------------------
def test_occt_single_point_evaluation_is_the_batched_loop_exactly(occt_bezier_pair):
    floor, wall, _ = occt_bezier_pair
    cylinder_face = cq.Workplane().cylinder(4.0, 1.5).faces("not %PLANE").val()
    exact_cylinder = surfaces.from_face(cylinder_face, exact_occt=True)
    assert isinstance(exact_cylinder, OCCTSurface) and exact_cylinder.patches is None
    rng = np.random.default_rng(7)
    for surface in (floor, wall, exact_cylinder):
        umin, umax, vmin, vmax = surface.domain
        for u, v in zip(rng.uniform(umin - 0.2, umax + 0.2, 20), rng.uniform(vmin - 0.2, vmax + 0.2, 20)):
            single = surface._evaluate_point(float(u), float(v))
            looped = surface._derivatives(np.array(u), np.array(v))  # one point: OCCT's D2, not the patches
            for a, b in zip(single, looped):
                assert np.array_equal(a, b)


def test_inside_test_of_floats_tuples_and_arrays_agree_with_the_classifier():
    box = cq.Workplane().box(4, 3, 2).faces(">Z").workplane().hole(1.0).val()
    top = [f for f in box.Faces() if f.Center().z > 0.99][0]
    surface = surfaces.from_face(top)
    rng = np.random.default_rng(3)
    umin, umax, vmin, vmax = surface.domain
    for u, v in zip(rng.uniform(umin - 0.5, umax + 0.5, 300), rng.uniform(vmin - 0.5, vmax + 0.5, 300)):
        expected = bool(surface.trim.contains(float(u), float(v), 1e-9))
        assert surface.contains(np.array([u, v])) is expected
        assert surface.contains((float(u), float(v))) is expected
        assert surface.contains(np.array([u, v, 0.0, 0.0])[:2]) is expected


# -- what the fast paths build still lies on the spine -------------------------------------
def test_fit_of_a_box_edge_on_occt_faces_keeps_its_control_points_and_exact_states():
    box = cq.Workplane().box(10, 6, 4).val()
    edge = cq.Workplane().add(box).edges(">Z and >X").val()
    setup = edge_surfaces(box, edge)
    law = laws.arc_length(1.0)
    spine = vr.march_spine(setup.P, setup.Q, law, edge)
    fitted = fit_module.fit_spine(setup.P, setup.Q, law, spine, tol=1e-8)
    assert fitted.control_point_count == 4  # a straight spine
    assert fitted.error <= 0.8e-8
    for state in fitted.states:
        assert normalised_system_residual(setup.P, setup.Q, law, state) < 1e-9


def test_fit_of_the_bezier_pair_holds_its_tolerance_at_exact_spine_points(occt_bezier_pair):
    floor, wall, start = occt_bezier_pair
    law = laws.arc_length(3.0)
    spine = vr.march_spine(floor, wall, law, start)
    fitted = fit_module.fit_spine(floor, wall, law, spine, tol=1e-7)
    assert fitted.error <= 0.8e-7
    for state in fitted.states:
        assert normalised_system_residual(floor, wall, law, state) < 1e-9
    # the curve's linkage points against the exact feet of the data states
    beta = fitted.params
    feet_p = floor.value(fitted.linkage_p(beta))
    assert float(np.linalg.norm(feet_p - floor.value(fitted.states[:, 3:5]), axis=1).max()) <= 1e-7


# -- the spine system in floats, the patches' monomials ------------------------------------
@pytest.mark.parametrize("case", ["bezier", "plate"])
def test_scalar_spine_system_equals_the_batched_one(case, occt_bezier_pair, plate_and_cylinder):
    """spine_system (floats) against spine_system_batch (arrays), two implementations of
    eqs. 2–9, on the spine and off it (perturbed states)."""
    if case == "bezier":
        P, Q, start = occt_bezier_pair
        law = laws.power(3.0, 1.4)
    else:
        P, Q, start = plate_and_cylinder
        law = laws.range_distance(1.0)
    spine = vr.march_spine(P, Q, law, start)
    states = spine.states
    perturbed = states + 1e-2 * np.random.default_rng(5).normal(size=states.shape)
    for batch in (states, perturbed):
        F_batch, J_batch = spine_system_batch(P, Q, law, batch)
        for state, F_ref, J_ref in zip(batch, F_batch, J_batch):
            F, J = vr.spine_system(P, Q, law, state)
            assert float(np.abs(F - F_ref).max()) <= 1e-12 * max(1.0, float(np.abs(F_ref).max()))
            assert float(np.abs(J - J_ref).max()) <= 1e-12 * float(np.abs(J_ref).max())
    assert max(normalised_system_residual(P, Q, law, s) for s in states) < 1e-9


def test_batched_monomials_are_the_single_point_rows_exactly():
    """s^k by products in both forms, so a patch's monomials agree bit for bit."""
    from cq_vrfillet.surfaces.patches import _monomial_rows

    rng = np.random.default_rng(11)
    starts = np.array([-1.0, -0.2, 0.5, 1.7])
    lengths = np.array([0.8, 0.7, 1.2, 0.9])
    centres = starts + 0.5 * lengths
    x = rng.uniform(-1.5, 3.0, 500)
    for degree in (1, 2, 3, 5):
        span, values = surfaces.patches.PolynomialPatches._monomials(x, starts, centres, lengths, degree, None)
        for k in range(x.size):
            i, rows = _monomial_rows(float(x[k]), starts.tolist(), centres.tolist(), lengths.tolist(), degree, None)
            assert span[k] == i
            assert np.array_equal(values[k], np.array(rows))


def test_a_planes_kept_normal_is_the_normal_of_its_partials_at_every_pair():
    box = cq.Workplane().box(4, 3, 2).val()
    plane = surfaces.from_face([f for f in box.Faces() if f.Center().x > 1.99][0])
    assert isinstance(plane, surfaces.Plane)
    flipped = plane.reversed()
    rng = np.random.default_rng(2)
    for surface in (plane, flipped):
        for u, v in rng.uniform(-3.0, 3.0, (25, 2)):
            kept = surface.normal(np.array([u, v]))
            assert np.array_equal(kept, surfaces.base.unit_normal(surface._evaluate_point(u, v), surface.sense))
            assert not kept.flags.writeable
        batch = surface.normal(rng.uniform(-3.0, 3.0, (7, 2)))
        assert batch.shape == (7, 3) and np.array_equal(batch[3], surface.normal((0.5, 0.5)))
    assert np.array_equal(flipped.normal((0.0, 0.0)), -plane.normal((0.0, 0.0)))


def test_fitted_curve_refuses_what_scipys_constructor_refused():
    cps = np.zeros((4, 2))
    with pytest.raises(ValueError, match="finite"):
        fit_module.FittedCurve(3, [0, 0, 0, 0, 1, 1, 1, np.inf], cps, False)
    with pytest.raises(ValueError, match="interval"):
        fit_module.FittedCurve(3, np.zeros(8), cps, False)
