"""The fit's fast paths against the reference computations they replace, on real cases.

The benchmark's cylinder on a 30° plate and two cylinders (analytic faces of OCCT
solids, through vr_fillet's own set-up) and the Fig. 11 Bézier pair as OCCT faces: the
count search started from the densification's estimate against the search from the
minimum count, and the projection that keeps its converged iterate's residual against
the one that evaluates the curves once more.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import BSpline

import cq_vrfillet as vr
from cq_vrfillet import fillet as fillet_module
from cq_vrfillet import fit as fit_module
from cq_vrfillet import laws, surfaces

from conftest import BEZIER_FLOOR, BEZIER_WALL, bezier_face, intersection_point

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import vs_occt  # noqa: E402

_BENCHMARKS = ("cylinder on 30° plate", "two cylinders R3 ∪ R2")
_CALLS: dict = {}


def _fit_calls(name: str) -> list:
    """The (args, kwargs) of each fit_spine call vr_fillet makes on a benchmark case
    (or the Fig. 11 Bézier pair, OCCT faces, at tol 1e-7)."""
    if name not in _CALLS:
        if name == "Bézier pair":
            floor = surfaces.from_face(bezier_face(BEZIER_FLOOR))
            wall = surfaces.from_face(bezier_face(BEZIER_WALL))
            law = laws.arc_length(3.0)
            spine = vr.march_spine(floor, wall, law, intersection_point(floor, wall, (1.0, 0.0, 0.5)))
            _CALLS[name] = [((floor, wall, law, spine), {"tol": 1e-7})]
        else:
            case = next(c for c in vs_occt.CASES if c.name == name)
            solid, edges = case.prepare()
            calls = []
            original = fillet_module.fit_spine

            def recording(*args, **kwargs):
                calls.append((args, kwargs))
                return original(*args, **kwargs)

            # the plates' and the cylinders' constant balls have exact curves
            # (cq_vrfillet.cylindrical): their marched spines fitted instead, as before them
            exact = fillet_module.cylinder_curves, fillet_module.cylinder_spine
            fillet_module.fit_spine = recording
            fillet_module.cylinder_curves = lambda *args: None
            fillet_module.cylinder_spine = lambda *args, **kwargs: None
            try:
                vr.vr_fillet(solid, edges, laws.constant(case.radius))
            finally:
                fillet_module.fit_spine = original
                fillet_module.cylinder_curves, fillet_module.cylinder_spine = exact
            _CALLS[name] = calls
    return _CALLS[name]


def _counting(monkeypatch) -> list:
    """(control-point count, worst error over the data and check points) of the trial
    fits, in order, as fit_spine makes them."""
    original = fit_module._fit_count
    counts: list = []

    def counting(count, *args, **kwargs):
        made = original(count, *args, **kwargs)
        counts.append((count, max(float(made[2].max(initial=0.0)), float(made[3].max(initial=0.0)))))
        return made

    monkeypatch.setattr(fit_module, "_fit_count", counting)
    return counts


def _search_trials(trials: list, target: float) -> list:
    """The count search's trials: those after the first passing fit (the densification
    rounds' fits fail until one passes, and the search starts from it)."""
    first = next(k for k, (_, worst) in enumerate(trials) if worst <= target)
    return trials[first + 1:]


@pytest.mark.parametrize("name", _BENCHMARKS + ("Bézier pair",))
def test_count_search_from_the_estimate_ends_as_near_the_smallest_count_as_the_search_from_the_minimum(
        name, monkeypatch):
    """The search started from the last failing densification round and the reference
    search (the minimum count first) both end on a passing count with one of their own
    failing trials at most the slack below it (``fit._COUNT_SLACK`` of the count: the
    search's stopping rule, measured on the trials' errors), within that slack of each
    other; none of the estimate's trials is at the minimum count, and they are fewer
    over the case's fits."""
    trials = _counting(monkeypatch)
    original = fit_module._smallest_passing_count
    fast_total = reference_total = 0
    for args, kwargs in _fit_calls(name):
        trials.clear()
        fast = fit_module.fit_spine(*args, **kwargs)
        fast_trials = list(trials)

        def from_the_minimum(evaluate, minimum, passing, estimate, target_error):
            return original(evaluate, minimum, passing, None, target_error)

        monkeypatch.setattr(fit_module, "_smallest_passing_count", from_the_minimum)
        trials.clear()
        reference = fit_module.fit_spine(*args, **kwargs)
        reference_trials = list(trials)
        monkeypatch.setattr(fit_module, "_smallest_passing_count", original)

        target = 0.8 * fast.tol  # the sampled error the fit holds (fit._SAMPLED_FRACTION)
        minimum = fit_module.minimum_count([], fast.closed)
        searches = []
        for fit, made in ((fast, fast_trials), (reference, reference_trials)):
            assert fit.error <= target
            count = fit.control_point_count
            slack = max(1, int(fit_module._COUNT_SLACK * count))
            search = _search_trials(made, target)
            searches.append(search)
            failing = [c for c, worst in search if worst > target]
            assert count == minimum or any(count - slack <= c < count for c in failing)
            assert all(worst > target for c, worst in search if c < count - slack)  # below: all failed
        assert abs(fast.control_point_count - reference.control_point_count) <= \
            max(1, int(fit_module._COUNT_SLACK * max(fast.control_point_count, reference.control_point_count)))
        fast_total, reference_total = fast_total + len(searches[0]), reference_total + len(searches[1])
        assert minimum in (c for c, _ in searches[1]) and minimum not in (c for c, _ in searches[0])
    assert fast_total < reference_total


def _projection_reference(curve, beta, targets, P, Q, max_step=0.02):
    """project_onto_fit as it was: iterate until no point moves, then evaluate the curves
    and surfaces once more where the last step landed."""
    beta = np.array(beta, dtype=float)
    for _ in range(fit_module._PROJECTION_ITERATIONS):
        geometry, d_geometry = fit_module._geometry(curve, beta, P, Q)
        residual = geometry - targets
        step = -np.einsum("ij,ij->i", residual, d_geometry) / np.maximum(
            np.einsum("ij,ij->i", d_geometry, d_geometry), 1e-300)
        moved = beta + np.clip(step, -max_step, max_step)
        if not curve.periodic:
            moved = np.clip(moved, 0.0, 1.0)
        step, beta = moved - beta, moved
        if float(np.max(np.abs(step), initial=0.0)) < 1e-15:
            break
    residual = fit_module._geometry(curve, beta, P, Q)[0] - targets
    return beta, np.column_stack([np.linalg.norm(residual[:, 3 * j:3 * j + 3], axis=1) for j in range(3)])


@pytest.mark.parametrize("name", _BENCHMARKS + ("Bézier pair",))
def test_projection_keeps_its_converged_residual_and_agrees_with_one_more_evaluation(name):
    """From chord-length parameters (the fit's first round) and from the fit's own
    parameters pushed off by 1e-3: the parameters agree with the reference's to 1e-15,
    so the errors to what 1e-15 in β moves the curves (and the rounding of the model's
    size), and the errors returned are those at the parameters returned (to rounding)."""
    (P, Q, law, spine), kwargs = _fit_calls(name)[0]
    fitted = fit_module.fit_spine(P, Q, law, spine, **kwargs)
    states = fitted.states
    centres = fitted.centre(fitted.params)  # near the data centres: the O rows' targets
    targets = np.column_stack([centres, P.value(states[:, 3:5]), Q.value(states[:, 5:7])])
    size = float(np.abs(targets).max())
    speed = float(np.abs(fit_module._geometry(fitted.curve, fitted.params, P, Q)[1]).max())  # |d(O, P, Q)/dβ|
    chord = fit_module.chord_length_params(targets, fitted.closed)
    pushed = np.clip(fitted.params + 1e-3 * np.sin(np.arange(fitted.params.size)), 0.0, 1.0)
    for start in (chord, pushed):
        beta, errors = fit_module.project_onto_fit(fitted.curve, start, targets, P, Q)
        ref_beta, ref_errors = _projection_reference(fitted.curve, start, targets, P, Q)
        assert float(np.abs(beta - ref_beta).max()) < 1e-15
        assert float(np.abs(errors - ref_errors).max()) <= 2e-15 * speed + 1e-15 * size
        residual = fit_module._geometry(fitted.curve, beta, P, Q)[0] - targets
        again = np.column_stack([np.linalg.norm(residual[:, 3 * j:3 * j + 3], axis=1) for j in range(3)])
        assert np.allclose(errors, again, rtol=1e-14, atol=0.0)


def _fit_data(name: str):
    """A benchmark fit's data: the 7-D points of its exact states, their fitted parameters,
    the fitted count and knots, the closed spine's drift."""
    (P, Q, law, spine), kwargs = _fit_calls(name)[0]
    fitted = fit_module.fit_spine(P, Q, law, spine, **kwargs)
    states = fitted.states
    data = np.column_stack([fitted.centre(fitted.params), states[:, 3:7]])
    drift = fitted.curve.drift
    return data - fitted.params[:, None] * drift[None, :], fitted.params, fitted.curve


@pytest.mark.parametrize("name", _BENCHMARKS + ("Bézier pair",))
def test_least_squares_products_through_csr_equal_numpys_and_dense_least_squares(name, monkeypatch):
    """The products with B through scipy's CSR (from _CSR_ROWS data points) and through
    numpy's bincount and einsum, both ways on the same real data (492 to 1167 points, the
    cyclic bands and their Schur complement where the spine is closed, the open bands on
    the Bézier pair's), against each other and against dense least squares."""
    target, beta, curve = _fit_data(name)
    count = curve.control_points.shape[0]
    values, first, _ = fit_module._collocation(beta, count, 3, curve.periodic, curve.knots)
    solutions = []
    for rows in (0, 10 ** 9):  # CSR always, numpy always
        monkeypatch.setattr(fit_module, "_CSR_ROWS", rows)
        solutions.append(fit_module._banded_least_squares(values, first, target, count, curve.periodic))
    assert solutions[0] is not None and solutions[1] is not None
    matrix = fit_module._design_matrix(values, first, count, curve.periodic).toarray()
    reference, *_ = np.linalg.lstsq(matrix, target, rcond=None)
    scale = float(np.abs(reference).max())
    assert float(np.abs(solutions[0] - solutions[1]).max()) <= 1e-15 * scale
    assert float(np.abs(solutions[0] - reference).max()) <= 1e-13 * scale


@pytest.mark.parametrize("name", _BENCHMARKS + ("Bézier pair",))
def test_basis_rows_equal_scipys_design_matrix(name):
    """At a benchmark fit's parameters (and at 0 and 1): the fit's own knots, and knots of
    multiplicity 2 and 3 at data parameters (the x on a multiple knot itself)."""
    _, beta, curve = _fit_data(name)
    x = np.concatenate([[0.0, 1.0], np.clip(np.mod(beta, 1.0), 0.0, 1.0) if curve.periodic else beta])
    count = curve.control_points.shape[0]
    breaks = np.sort(beta[[len(beta) // 5, len(beta) // 2]])
    for knots in (curve.knots, fit_module.breakpoint_knots(count, breaks, [2, 3], curve.periodic)):
        values, first = fit_module._basis_rows(x, knots, 3)
        reference = BSpline.design_matrix(x, knots, 3)
        assert np.array_equal(first, reference.indices[::4])
        assert float(np.abs(values - reference.data.reshape(-1, 4)).max()) <= 1e-15
        assert np.allclose(values.sum(axis=1), 1.0, rtol=0.0, atol=1e-15)  # a partition of unity


@pytest.mark.parametrize("name", _BENCHMARKS + ("Bézier pair",))
def test_values_and_slopes_equal_the_curves_own_evaluation(name):
    """The projection's fast path against ``curve(β)`` and ``curve(β, 1)`` on a benchmark
    fit's curve (periodic with a drift on the closed spines, open on the Bézier pair's), at
    its parameters and past the seam of a periodic one."""
    _, beta, curve = _fit_data(name)
    at = np.concatenate([beta, beta + 1.0]) if curve.periodic else beta
    values, slopes = curve.values_and_slopes(at)
    assert np.array_equal(values, curve(at)) and np.array_equal(slopes, curve(at, 1))
    if curve.periodic:
        assert np.any(curve.drift != 0.0)  # the drift term is exercised


def _failing_intervals_reference(is_data, record_error, tol, closed):
    """_failing_intervals as it was: a loop over the data intervals."""
    positions = np.flatnonzero(is_data)
    failing = []
    for j, i in enumerate(positions):
        if j + 1 < len(positions):
            span = record_error[i:positions[j + 1] + 1]
        elif closed:
            span = np.r_[record_error[i:], record_error[0]]
        else:
            continue
        if float(span.max()) > tol:
            failing.append(j)
    return failing


@pytest.mark.parametrize("name", _BENCHMARKS + ("Bézier pair",))
def test_failing_intervals_and_check_points_of_the_densification_rounds(name, monkeypatch):
    """Each densification round's failing intervals as the loop found them, at the round's
    target and at the quartiles of its errors; and after every round each interval between
    consecutive data points holds exactly one check point (across the seam when closed,
    none after an open spine's last data point)."""
    original = fit_module._failing_intervals
    rounds = []

    def recording(is_data, record_error, tol, closed):
        rounds.append((np.array(is_data), np.array(record_error), tol, closed))
        return original(is_data, record_error, tol, closed)

    add_checks = fit_module._Pool.add_checks
    layouts = []

    def checking(pool):
        add_checks(pool)
        layouts.append((np.array(pool.is_data), pool.closed))

    monkeypatch.setattr(fit_module, "_failing_intervals", recording)
    monkeypatch.setattr(fit_module._Pool, "add_checks", checking)
    (P, Q, law, spine), kwargs = _fit_calls(name)[0]
    fit_module.fit_spine(P, Q, law, spine, **kwargs)
    assert rounds and layouts
    for is_data, record_error, tol, closed in rounds:
        for level in [tol, *np.quantile(record_error, [0.25, 0.5, 0.75])]:
            assert original(is_data, record_error, level, closed) == _failing_intervals_reference(
                is_data, record_error, level, closed)
    for is_data, closed in layouts:
        assert is_data[0]
        between = np.diff(np.flatnonzero(np.append(is_data, True) if closed else is_data)) - 1
        assert np.all(between == 1)
        if not closed:
            assert is_data[-1]


@pytest.mark.parametrize("name", _BENCHMARKS + ("Bézier pair",))
def test_pool_arrays_grown_by_add_checks_equal_arrays_built_afresh(name, monkeypatch):
    """After each add_checks of a fit that found its arrays current and put only the new
    rows in: the states, data points and targets equal those built from all the records."""
    add_checks = fit_module._Pool.add_checks
    compared = []

    def checking(pool):
        add_checks(pool)
        if pool._geometry is not None and pool._geometry[0] == pool._additions:
            states = np.array(pool.states)
            data, targets = pool._rows_geometry(states, np.array(pool.tangents))
            grown = pool._geometry[1:]
            assert np.array_equal(grown[0], states)
            for mine, afresh in zip(grown[1:], (data, targets)):
                assert float(np.abs(mine - afresh).max()) <= 1e-15 * max(1.0, float(np.abs(afresh).max()))
            compared.append(states.shape[0])

    monkeypatch.setattr(fit_module._Pool, "add_checks", checking)
    (P, Q, law, spine), kwargs = _fit_calls(name)[0]
    fit_module.fit_spine(P, Q, law, spine, **kwargs)
    assert len(compared) >= 2  # the densification's rounds grew the arrays
