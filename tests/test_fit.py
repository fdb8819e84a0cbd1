"""The simultaneous fit of centre and linkage curves (Sect. 6.2) on the paper's cases, numpy evaluators,
and its knots where a foot crosses a knot line of a B-spline base surface (numpy walls
and floors, and an OCCT wall filleted by vr_fillet).

The errors are measured here independently of the fit's own measure: at random β the
fitted feet seed the refinement oracle, which gives an exact spine point near them;
the exact spine is followed a little both ways from it and the fitted triple
(O(β), P(l_P(β)), Q(l_Q(β))) is compared with the nearest exact triple, in model units.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import cq_vrfillet as vr
from cq_vrfillet import laws
from cq_vrfillet.errors import FitError, VRFilletError
from cq_vrfillet import fit as fit_module
from cq_vrfillet.fit import (FittedCurve, breakpoint_knots, chord_length_params, contributing_centres, fit_spine,
                             knot_lines, least_squares_curve, minimum_count, open_uniform_knots,
                             periodic_uniform_knots, project_onto_fit)
from cq_vrfillet.march import refine_to_spine
from cq_vrfillet.spine import _angle_between, spine_system, spine_tangent

from conftest import TABLE_LAWS, two_cylinders
from wavy_wall import numpy_wavy_corner, numpy_wavy_floor_and_cylinder, occt_wavy_wall

TOL = 1e-7


# -- the independent measure --------------------------------------------------------------
def _exact_triple(P, Q, law, state, kind):
    """(O, P(s,t), Q(u,v)) of an exact state, shape (9,), and its R^9 tangent (9,)."""
    _, jac = spine_system(P, Q, law, state)
    t9 = spine_tangent(jac)
    t = t9[:3] / np.linalg.norm(t9[:3])
    S = state[:3]
    foot_p = P.value(state[3:5])
    centre = S + ((foot_p - S) @ t) * t if kind == "spherical" else S
    return np.concatenate([centre, foot_p, Q.value(state[5:7])]), t9


def distance_to_exact_spine(P, Q, law, fit, beta, kind, h=1e-3):
    """Per β: the errors (|ΔO|, |ΔP|, |ΔQ|) of the fitted triple from the exact spine, shape (n, 3)."""
    values = fit.curve(beta)
    out = []
    for row in values:
        fp, fq = row[3:5], row[5:7]
        n_p, n_q = P.normal(fp), Q.normal(fq)
        theta = _angle_between(n_p, n_q)
        r = float(law(theta))
        S = 0.5 * (P.value(fp) + r * n_p + Q.value(fq) + r * n_q)
        scale = max(1.0, r)
        x0, _ = refine_to_spine(P, Q, law, np.concatenate([S, fp, fq, [r, theta]]), 1e-12 * scale)
        g0, t9 = _exact_triple(P, Q, law, x0, kind)
        neighbours = []
        for sign in (-1.0, 1.0):
            x, _ = refine_to_spine(P, Q, law, x0 + sign * h * t9, 1e-12 * scale)
            g, _ = _exact_triple(P, Q, law, x, kind)
            neighbours.append((float((x[:3] - x0[:3]) @ t9[:3]), g))
        (sm, gm), (sp, gp) = neighbours
        slope = (gp - gm) / (sp - sm)
        fitted = np.concatenate([row[:3], P.value(fp), Q.value(fq)])
        d = fitted - g0
        sigma = float(d @ slope) / float(slope @ slope)
        residual = d - sigma * slope
        out.append([np.linalg.norm(residual[0:3]), np.linalg.norm(residual[3:6]), np.linalg.norm(residual[6:9])])
    return np.array(out)


def _spine(case, law_name):
    if case == "cylinder_on_inclined_plane":
        from conftest import INCLINE
        from cq_vrfillet import surfaces

        P = surfaces.Plane.through((0, 0, 0), (math.sin(INCLINE), 0, math.cos(INCLINE)), bounds=(-20, 20, -20, 20))
        Q = surfaces.Cylinder(surfaces.Frame.make((0, 0, -10), (0, 0, 1)), 3.0, bounds=(0, 2 * math.pi, 0, 30))
        start = np.array([3.0, 0.0, -3.0 * math.tan(INCLINE)])
        c = 1.0
    elif case == "bezier_pair":
        from conftest import BEZIER_FLOOR, BEZIER_WALL, intersection_point
        from cq_vrfillet import surfaces

        P = surfaces.bezier_surface(BEZIER_FLOOR)
        Q = surfaces.bezier_surface(BEZIER_WALL)
        start = intersection_point(P, Q, (1.0, 0.0, 0.5))
        c = 3.0
    else:
        P, Q, start = two_cylinders(3.0, 2.0)
        c = 1.0
    law = TABLE_LAWS[law_name](c)
    return P, Q, law, vr.march_spine(P, Q, law, start)


_SPINES = {}


def spine_of(case, law_name):
    key = (case, law_name)
    if key not in _SPINES:
        _SPINES[key] = _spine(case, law_name)
    return _SPINES[key]


_FAST = [
    ("cylinder_on_inclined_plane", "constant", "spherical"),
    ("cylinder_on_inclined_plane", "c/theta^2", "spherical"),
    ("cylinder_on_inclined_plane", "c*theta", "circular"),
    ("bezier_pair", "c/theta", "spherical"),
    ("two_cylinders", "constant", "spherical"),
    ("two_cylinders", "c*theta", "circular"),
]
_ALL = [(case, law, kind) for case in ("cylinder_on_inclined_plane", "bezier_pair", "two_cylinders")
        for law in TABLE_LAWS for kind in ("spherical", "circular")]
_SLOW = [pytest.param(*c, marks=pytest.mark.slow) for c in _ALL if c not in _FAST]


@pytest.mark.parametrize("case,law_name,kind", _FAST + _SLOW)
def test_fit_stays_within_tol_of_exact_spine_at_random_beta(case, law_name, kind):
    P, Q, law, spine = spine_of(case, law_name)
    fit = fit_spine(P, Q, law, spine, kind=kind, tol=TOL)
    assert fit.closed == spine.closed
    assert max(fit.centre_error, fit.linkage_error_p, fit.linkage_error_q) <= TOL
    rng = np.random.default_rng(7)
    count = 12 if case == "bezier_pair" else 30
    beta = rng.uniform(0.0, 1.0, count)
    errors = distance_to_exact_spine(P, Q, law, fit, beta, kind)
    assert errors.max() <= TOL, f"worst independent error {errors.max(axis=0)}"
    # the linkage curves lie in the parameter planes: their feet are on the faces' domains
    assert fit.linkage_p(beta).shape == (count, 2) and fit.centre(beta).shape == (count, 3)


def test_closed_fit_is_c2_across_the_seam_and_gains_one_turn():
    P, Q, law, spine = spine_of("cylinder_on_inclined_plane", "c/theta")
    fit = fit_spine(P, Q, law, spine, tol=TOL)
    curve = fit.curve
    assert curve.periodic
    # the foot angle u on the cylinder gains one period around the loop, nothing else does
    assert abs(abs(curve.drift[5]) - 2 * math.pi) < 1e-12
    assert np.all(curve.drift[[0, 1, 2, 3, 4, 6]] == 0.0)
    assert np.allclose(fit.linkage_q(1.0), fit.linkage_q(0.0) + curve.drift[5:7], rtol=0, atol=1e-12)
    assert np.allclose(fit.centre(1.0), fit.centre(0.0), rtol=0, atol=1e-12)
    for nu in (1, 2):
        start, end = curve(0.0, nu)[0], curve(1.0, nu)[0]
        assert np.all(np.abs(end - start) <= 1e-9 * np.abs(start).max()), nu
    # and on the surfaces: Q(l_Q(β)) closes with its tangent
    eps = 1e-6
    q_before = Q.value(fit.linkage_q(1.0 - eps))[0]
    q_after = Q.value(fit.linkage_q(eps))[0]
    q_seam = Q.value(fit.linkage_q(0.0))[0]
    assert np.linalg.norm(q_before + q_after - 2 * q_seam) < 1e-9


def test_bisection_finds_a_near_minimal_count_and_looser_tol_needs_fewer():
    P, Q, law, spine = spine_of("cylinder_on_inclined_plane", "constant")
    tight = fit_spine(P, Q, law, spine, tol=1e-7)
    loose = fit_spine(P, Q, law, spine, tol=1e-5)
    assert loose.control_point_count < tight.control_point_count
    assert loose.error <= 1e-5 and tight.error <= 1e-7
    # the count is near minimal: 80 % of it cannot meet the tolerance
    with pytest.raises(FitError):
        fit_spine(P, Q, law, spine, tol=1e-7, max_control_points=int(0.8 * tight.control_point_count))


@pytest.mark.parametrize("k", [2.0, 4.0, 5.5])
def test_the_count_search_lands_where_an_exact_power_law_meets_the_target(k):
    """Errors that fall as count^-k exactly: the trial is the first count that meets the
    target, from the bracket's ends alone; it always stays strictly inside the bracket."""
    def error(n: float) -> float:
        return 3.0 * n ** -k

    for low, high, wanted in ((4, 400, 57.3), (10, 30, 11.2), (7, 9, 8.6), (5, 2000, 1999.5)):
        trial = fit_module._power_law_count(low, error(low), high, error(high), error(wanted))
        assert trial == min(high - 1, math.ceil(wanted))
        assert error(trial) <= error(wanted) * (1 + 1e-12) or trial == high - 1
    # no decreasing law through the ends: the caller bisects
    assert fit_module._power_law_count(4, 1e-3, 40, 1e-3, 1e-4) is None
    assert fit_module._power_law_count(4, math.inf, 40, 1e-3, 1e-4) is None


def test_the_count_search_needs_fewer_trial_fits_than_bisection(monkeypatch):
    """On the cylinder on the inclined plane, the power-law search and plain bisection
    (the law switched off) end on counts that both pass, with fewer trial fits for the
    search."""
    P, Q, law, spine = spine_of("cylinder_on_inclined_plane", "constant")
    original = fit_module._fit_count
    trials = []

    def counting(count, *args, **kwargs):
        trials[-1] += 1
        return original(count, *args, **kwargs)

    monkeypatch.setattr(fit_module, "_fit_count", counting)
    fits = []
    for search in (fit_module._power_law_count, lambda *args: None):
        monkeypatch.setattr(fit_module, "_power_law_count", search)
        trials.append(0)
        fits.append(fit_spine(P, Q, law, spine, tol=1e-7))
    assert all(fit.error <= 1e-7 for fit in fits)
    assert abs(fits[0].control_point_count - fits[1].control_point_count) <= 0.05 * fits[1].control_point_count
    assert trials[0] < trials[1]


def test_open_fit_spans_the_spine_from_end_to_end():
    P, Q, law, spine = spine_of("bezier_pair", "c/theta")
    fit = fit_spine(P, Q, law, spine, kind="circular", tol=TOL)
    assert not fit.closed
    assert np.all(fit.curve.knots[:4] == 0.0) and np.all(fit.curve.knots[-4:] == 1.0)
    assert np.linalg.norm(fit.centre(0.0)[0] - spine.points[0]) <= TOL
    assert np.linalg.norm(fit.centre(1.0)[0] - spine.points[-1]) <= TOL
    assert np.linalg.norm(P.value(fit.linkage_p(1.0)[0]) - P.value(spine.foot_p[-1])) <= TOL
    assert fit.params[0] == pytest.approx(0.0, abs=1e-9) and fit.params[-1] == pytest.approx(1.0, abs=1e-9)
    assert np.all(np.diff(fit.params) > 0.0)


def test_plass_stone_correction_beats_chord_length_parameters():
    """At one count, projecting the data onto the curve and refitting lowers the error.

    Measured on the march's own samples of a spine whose speed varies (two cylinders,
    c/θ², where r runs from 0.4 to 2.8), at a count well below the sample count.
    """
    P, Q, law, spine = spine_of("two_cylinders", "c/theta^2")
    states = spine.states
    data = states[:, :7]
    targets = np.column_stack([states[:, :3], P.value(states[:, 3:5]), Q.value(states[:, 5:7])])
    drift = np.zeros(7)
    for c in (3, 5):  # the foot angles on the two cylinders
        drift[c] = 2 * math.pi * round((states[-1, c] - states[0, c]) / (2 * math.pi))
    count = len(spine) // 4
    beta = chord_length_params(states[:, :3], closed=True)
    errors = []
    for _ in range(4):
        curve = least_squares_curve(data, beta, count, True, drift)
        beta, error = project_onto_fit(curve, beta, targets, P, Q)
        beta[0] = 0.0
        errors.append(error.max())
    assert errors[-1] < 0.8 * errors[0]
    assert np.all(np.diff(errors) < 0.0)


def test_too_few_control_points_raise_fit_error_with_the_achieved_error():
    P, Q, law, spine = spine_of("cylinder_on_inclined_plane", "constant")
    with pytest.raises(FitError) as info:
        fit_spine(P, Q, law, spine, tol=TOL, max_control_points=20)
    assert isinstance(info.value, VRFilletError)
    assert info.value.achieved_error > TOL
    assert 4 <= info.value.control_points <= 20
    assert "20" in str(info.value)


def test_contributing_centres_lie_in_the_normal_plane_through_the_foot():
    P, Q, law, spine = spine_of("cylinder_on_inclined_plane", "c/theta")
    spherical = contributing_centres(spine, P, "spherical")
    circular = contributing_centres(spine, P, "circular")
    assert np.array_equal(circular, spine.points)
    offset = spherical - spine.points
    # O − S is along T, and P − O is normal to T (Sect. 6.1, Fig. 8)
    assert np.allclose(np.linalg.norm(np.cross(offset, spine.tangents), axis=1), 0.0, atol=1e-12)
    along = np.einsum("ij,ij->i", P.value(spine.foot_p) - spherical, spine.tangents)
    assert np.allclose(along, 0.0, atol=1e-12)
    with pytest.raises(ValueError):
        contributing_centres(spine, P, "elliptic")


def test_fitted_curve_knots_and_validation():
    assert open_uniform_knots(6).tolist() == [0, 0, 0, 0, 1 / 3, 2 / 3, 1, 1, 1, 1]
    periodic = periodic_uniform_knots(5)
    assert periodic.size == 5 + 7 and periodic[3] == 0.0 and periodic[8] == 1.0
    cps = np.arange(10.0).reshape(5, 2)
    with pytest.raises(ValueError, match="non-decreasing"):
        FittedCurve(3, periodic[::-1], cps, True)
    with pytest.raises(ValueError, match="knots"):
        FittedCurve(3, open_uniform_knots(6), cps, False)
    curve = FittedCurve(3, periodic, cps, True, drift=np.array([1.0, 0.0]))
    assert np.allclose(curve(0.3 + 1.0), curve(0.3) + [1.0, 0.0])
    with pytest.raises(ValueError):
        fit_spine(None, None, laws.constant(1.0), None, kind="elliptic")


@pytest.mark.parametrize("n", [5, 9, 64, 257])
def test_periodic_interpolation_by_fft_matches_scipy(n):
    """The circulant (FFT) periodic cubic through uniform samples is scipy's periodic
    interpolating spline: same knots, same coefficients, and it passes through the data."""
    from scipy.interpolate import BSpline, make_interp_spline

    from cq_vrfillet.blend import periodic_interpolation

    x = np.linspace(0.0, 1.0, n)
    rng = np.random.default_rng(n)
    data = rng.standard_normal((n, 12))
    data[-1] = data[0]
    knots, coefficients = periodic_interpolation(x, data, 3)
    reference = make_interp_spline(x, data, k=3, bc_type="periodic")
    assert np.allclose(knots, reference.t, atol=1e-14)
    assert np.allclose(coefficients, reference.c, atol=1e-10)
    ours = BSpline(knots, coefficients, 3, extrapolate="periodic")
    assert np.abs(ours(x) - data).max() < 1e-12
    assert np.abs(ours(0.0, 2) - ours(1.0, 2)).max() < 1e-9  # C2 across the seam


# -- knots where a foot crosses a knot line ------------------------------------------------
def test_breakpoint_knots_hold_each_break_with_its_multiplicity_and_uniform_pieces_between():
    assert np.array_equal(breakpoint_knots(9, [], [], False), open_uniform_knots(9))
    assert np.array_equal(breakpoint_knots(9, [], [], True), periodic_uniform_knots(9))
    # open: 10 control points, a double knot at 0.3 and 6 spans shared 2 : 4 by the widest-first rule
    assert np.allclose(breakpoint_knots(10, [0.3], [2], False),
                       [0, 0, 0, 0, 0.15, 0.3, 0.3, 0.475, 0.65, 0.825, 1, 1, 1, 1])
    assert minimum_count([2, 3], False) == 3 + 3 + 3 and minimum_count([2, 2], True) == 5
    with pytest.raises(ValueError, match="too few"):
        breakpoint_knots(8, [0.3, 0.6], [2, 3], False)
    with pytest.raises(ValueError, match="increase"):
        breakpoint_knots(12, [0.6, 0.3], [2, 2], False)
    # one more control point never takes a span from a piece, and the widest span shrinks
    def spans(count):
        knots = breakpoint_knots(count, [0.2, 0.7], [2, 2], False)
        return [np.count_nonzero((knots > lo) & (knots < hi)) + 1 for lo, hi in ((0, 0.2), (0.2, 0.7), (0.7, 1))]

    for count in range(9, 30):
        assert all(a <= b for a, b in zip(spans(count), spans(count + 1)))
        assert sum(spans(count + 1)) == sum(spans(count)) + 1
    rng = np.random.default_rng(3)
    for periodic, breaks in ((False, [0.3, 0.55]), (True, [0.3, 0.55]), (True, [0.0, 0.55])):
        count = 14
        knots = breakpoint_knots(count, breaks, [2, 2], periodic)
        curve = FittedCurve(3, knots, rng.standard_normal((count, 2)), periodic)
        for b in breaks:  # C1 at a double knot, with a jump of the second derivative
            left, right = b - 1e-12, b + 1e-12
            assert np.abs(curve(left, 1) - curve(right, 1)).max() < 1e-6
            assert np.abs(curve(left, 2) - curve(right, 2)).max() > 1e-3
        if periodic:  # every derivative closes across the seam unless a break is there
            for nu in ((0,) if breaks[0] == 0.0 else (0, 1, 2)):
                assert np.allclose(curve(0.0, nu), curve(1.0, nu), atol=1e-9)


def test_knot_lines_are_the_knots_where_a_surface_is_less_than_c3():
    floor, wall, _ = numpy_wavy_corner()
    assert knot_lines(floor) == ([], [])
    lines_u, lines_v = knot_lines(wall)  # a cubic with simple knots: C2 at each
    interior = np.unique(wall.knots_u[4:-4])
    assert [x for x, _ in lines_u] == interior.tolist() and {c for _, c in lines_u} == {2}
    assert lines_v == []
    # an OCCT face: the wave of degree 5 is C2 at its knots (multiplicity 3), extruded along v
    solid, edge = occt_wavy_wall(periods=2, degree=5)
    from cq_vrfillet.edges import edge_surfaces

    setup = edge_surfaces(solid.wrapped, edge.wrapped)
    wave = setup.P if knot_lines(setup.P)[0] else setup.Q
    lines_u, lines_v = knot_lines(wave)
    assert len(lines_u) == 9 and {c for _, c in lines_u} == {2} and lines_v == []


def _fit_counts(P, Q, law, spine, tols, kind="spherical", uniform=False):
    """The fit at each tol, on knots at the crossings or (uniform=True) on uniform knots only."""
    saved = fit_module._crossing_lines
    if uniform:
        fit_module._crossing_lines = lambda P, Q: []
    try:
        return [fit_spine(P, Q, law, spine, kind=kind, tol=tol) for tol in tols]
    finally:
        fit_module._crossing_lines = saved


def _check_breaks_on_knot_lines(fit, surface, columns):
    """Each double (or triple) knot of the fit lies where the fitted foot is on a knot line;
    returns the knots' multiplicities."""
    lines = np.array([x for x, _ in knot_lines(surface)[0]])
    breaks = fit.breaks
    assert breaks.size > 0
    feet = fit.curve(breaks)[:, columns]
    assert np.abs(feet[:, None] - lines[None, :]).min(axis=1).max() < 1e-6
    knots = np.round(fit.curve.knots, 14)
    return [int(np.count_nonzero(knots == b)) for b in np.round(breaks, 14)]


def test_wavy_wall_fit_has_knots_at_the_crossings_and_converges_at_the_cubic_rate():
    """A floor and a wall that is a cubic B-spline, C2 at its knots: the spine is C1 where the
    wall foot crosses them.  With knots there the count grows like tol^(-1/4), on uniform
    knots like tol^(-1/2) (measured: 57, 90, 137 for 1e-5, 1e-6, 1e-7; uniform 560 at 1e-6)."""
    floor, wall, start = numpy_wavy_corner()
    law = laws.constant(1.0)
    spine = vr.march_spine(floor, wall, law, start)
    tols = (1e-5, 1e-6, 1e-7)
    fits = _fit_counts(floor, wall, law, spine, tols)
    counts = [f.control_point_count for f in fits]
    for f, tol in zip(fits, tols):
        assert f.error <= tol
    (uniform,) = _fit_counts(floor, wall, law, spine, (1e-6,), uniform=True)
    assert uniform.error <= 1e-6
    assert counts[1] < uniform.control_point_count / 3
    # h^4: 100x tighter costs 100^(1/4) = 3.2x the count; h^2 would cost 10x
    assert counts[2] / counts[0] < 100 ** 0.3
    assert set(_check_breaks_on_knot_lines(fits[1], wall, 5)) == {2}  # column 5: the wall foot's u
    rng = np.random.default_rng(11)
    errors = distance_to_exact_spine(floor, wall, law, fits[1], rng.uniform(0.0, 1.0, 30), "spherical")
    assert errors.max() <= 1e-6, errors.max(axis=0)
    # and where it matters most, either side of each knot
    near = np.concatenate([fits[1].breaks - 1e-4, fits[1].breaks + 1e-4])
    assert distance_to_exact_spine(floor, wall, law, fits[1], near, "spherical").max() <= 1e-6


@pytest.mark.parametrize("kind", ["spherical", "circular"])
def test_variable_radius_over_the_wavy_wall_keeps_the_cubic_rate(kind):
    """The floor tilted by 20°: θ and with it r = 1.5/θ change along the wave.  The
    spherical centre O = S + r r' T̂ then kinks where the curvature of S jumps, and gets
    a triple knot (a double one at the two crests, where r' = 0); the circular centre
    O = S a double one."""
    floor, wall, start = numpy_wavy_corner(tilt=math.radians(20.0))
    law = laws.arc_length(1.5)
    spine = vr.march_spine(floor, wall, law, start)
    assert np.ptp(spine.radius) > 0.02
    fits = _fit_counts(floor, wall, law, spine, (1e-5, 1e-7), kind=kind)
    assert all(f.error <= tol for f, tol in zip(fits, (1e-5, 1e-7)))
    assert fits[1].control_point_count / fits[0].control_point_count < 100 ** 0.3
    multiplicities = _check_breaks_on_knot_lines(fits[1], wall, 5)
    if kind == "circular":
        assert set(multiplicities) == {2}
    else:
        assert set(multiplicities) == {2, 3} and multiplicities.count(2) <= 2
    errors = distance_to_exact_spine(floor, wall, law, fits[1], np.random.default_rng(5).uniform(0, 1, 12), kind)
    assert errors.max() <= 1e-7, errors.max(axis=0)


def test_closed_spine_over_a_wavy_floor_has_knots_at_the_crossings():
    """A cylinder on a floor that is a cubic B-spline in x: the closed spine crosses the
    floor's knot lines 22 times; measured 79 control points at 1e-5 (uniform: 363) and
    119 at 1e-6."""
    floor, cylinder, start = numpy_wavy_floor_and_cylinder(wave=6.0, amp=0.15)
    law = laws.constant(1.0)
    spine = vr.march_spine(floor, cylinder, law, start)
    assert spine.closed
    fit, tight = _fit_counts(floor, cylinder, law, spine, (1e-5, 1e-6))
    (uniform,) = _fit_counts(floor, cylinder, law, spine, (1e-5,), uniform=True)
    assert fit.closed and tight.closed and fit.error <= 1e-5 and tight.error <= 1e-6
    assert fit.control_point_count < uniform.control_point_count / 3
    assert set(_check_breaks_on_knot_lines(tight, floor, 3)) == {2}  # column 3: the floor foot's s
    curve = tight.curve
    assert abs(abs(curve.drift[5]) - 2 * math.pi) < 1e-12  # one turn round the cylinder
    assert np.allclose(tight.centre(1.0), tight.centre(0.0), rtol=0, atol=1e-12)
    errors = distance_to_exact_spine(floor, cylinder, law, tight, np.random.default_rng(2).uniform(0, 1, 20),
                                     "spherical")
    assert errors.max() <= 1e-6, errors.max(axis=0)


def test_vr_fillet_of_a_wavy_occt_wall_is_valid_and_tangent():
    """The top edge of a block whose side is a degree-5 B-spline wave (``GeomAPI_PointsToBSpline``,
    C2 at its 9 interior knots): the fit finds the knots through the OCCT face and the
    fillet is a valid solid meeting its faces within the continuity limits of its tol.

    At tol = 1e-5: at the default tol the blend surface and the base faces' pcurves,
    sampled on uniform parameters, need thousands of sections across the C1 knots."""
    import cadquery as cq

    from cq_vrfillet.check import DEFAULT_ANGLE_LIMIT, DEFAULT_GAP_LIMIT, DEFAULT_LAW_LIMIT, continuity
    from cq_vrfillet.fillet import DEFAULT_TOL

    solid, edge = occt_wavy_wall(periods=2, degree=5)
    tol = 1e-5
    records = []
    result = vr.vr_fillet(solid, [edge], laws.arc_length(1.0), tol=tol, records=records)
    assert cq.Shape.cast(result).isValid()
    (record,) = records
    assert record.fit.breaks.size == 9
    assert record.fit.error <= tol
    assert record.fit.control_point_count < 200  # measured 119; on uniform knots 506
    looser = tol / DEFAULT_TOL
    report = continuity(result, gap_limit=DEFAULT_GAP_LIMIT * looser, angle_limit=DEFAULT_ANGLE_LIMIT * looser,
                        law_limit=DEFAULT_LAW_LIMIT * looser)
    assert report.ok, (report.worst_gap, report.worst_angle, [r.law for r in report.law_residuals])
    assert report.edges and report.law_residuals  # the blend's tangent edges and its law were measured



def test_vr_fillet_of_a_wavy_occt_wall_at_the_default_tolerance():
    """The same wall at the default tol (one wave): the blend is swept piece by piece
    between the fit's C1 knots and the base faces' pcurves are interpolated piece by piece
    across them, so the result is valid and within the default continuity limits (it
    raised FitError before the fit had knots at the crossings)."""
    import cadquery as cq

    from cq_vrfillet.check import continuity

    solid, edge = occt_wavy_wall(periods=1, degree=5)
    records = []
    result = cq.Shape.cast(vr.vr_fillet(solid, [edge], laws.arc_length(1.0), records=records))
    assert result.isValid()
    assert records[0].fit.breaks.size > 0
    report = continuity(result)
    assert report.ok and report.edges, (report.worst_gap, report.worst_angle)


# -- a spine between two planes is a line ----------------------------------------------------
def _planes_at(opening_deg):
    """A floor z = 0 and a wall through the y axis opening φ from it, normals towards the
    opening, as in test_spine's two-plane case (bounded so the spine ends at |y| = 4)."""
    from cq_vrfillet import surfaces

    phi = math.radians(opening_deg)
    floor = surfaces.Plane.through((0, 0, 0), (0, 0, 1), x_dir=(1, 0, 0), bounds=(-10, 10, -4, 4))
    wall_normal = np.array([math.sin(phi), 0.0, -math.cos(phi)])
    wall = surfaces.Plane(surfaces.Frame.make((0, 0, 0), wall_normal, x_dir=(0, 1, 0)), bounds=(-4, 4, -10, 10))
    if float(np.cross(wall.frame.x_dir, wall.frame.y_dir) @ wall_normal) < 0:
        wall = wall.reversed()
    return floor, wall


@pytest.mark.parametrize("opening_deg,law,kind", [
    (90.0, laws.constant(0.7), "spherical"),
    (60.0, laws.arc_length(1.0), "circular"),
    (120.0, laws.chord(1.5), "spherical"),
    (45.0, laws.power(1.0, 1.4), "circular"),
])
def test_a_spine_between_two_planes_is_fitted_exactly_by_a_line(opening_deg, law, kind):
    """The straight fit (4 control points, no oracle) meets the exact spine, measured by the
    independent measure at random β, and has the iterative fit's end points."""
    floor, wall = _planes_at(opening_deg)
    spine = vr.march_spine(floor, wall, law, (0.0, 0.0, 0.0))
    straight = fit_module.straight_fit(floor, wall, spine, kind, TOL)
    assert straight is not None and straight.control_point_count == 4
    assert max(straight.centre_error, straight.linkage_error_p, straight.linkage_error_q) < 1e-12
    beta = np.random.default_rng(3).uniform(0.0, 1.0, 40)
    assert distance_to_exact_spine(floor, wall, law, straight, beta, kind).max() < 1e-10
    iterative = fit_spine(floor, wall, law, spine, kind=kind, tol=TOL)
    for at in (0.0, 1.0):
        assert np.allclose(straight.curve(np.array([at]))[0], iterative.curve(np.array([at]))[0], atol=1e-9)


def test_the_straight_fit_declines_what_is_not_a_line_between_planes():
    """A cylinder on a plane, a closed spine, and a plane spine with one sample moved off the
    line by 1e-5 (more than the tolerance) all go to the iterative fit."""
    from dataclasses import replace

    P, Q, law, spine = spine_of("cylinder_on_inclined_plane", "constant")
    assert fit_module.straight_fit(P, Q, spine, "spherical", TOL) is None
    floor, wall = _planes_at(90.0)
    law = laws.constant(0.7)
    straight_spine = vr.march_spine(floor, wall, law, (0.0, 0.0, 0.0))
    assert fit_module.straight_fit(floor, wall, replace(straight_spine, closed=True), "spherical", TOL) is None
    moved = straight_spine.points.copy()
    moved[len(moved) // 2, 0] += 1e-5
    assert fit_module.straight_fit(floor, wall, replace(straight_spine, points=moved), "circular", TOL) is None
    assert fit_module.straight_fit(floor, wall, straight_spine, "circular", TOL) is not None
