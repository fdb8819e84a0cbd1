"""The spine in R^3 (march) and R^9 (trace) on the paper's cases and closed forms, numpy evaluators."""

from __future__ import annotations

import math

import numpy as np
import pytest

import cq_vrfillet as vr
from cq_vrfillet import laws, surfaces
from cq_vrfillet.errors import BudgetExceededError, ThetaSingularityError

from conftest import TABLE_LAWS, two_cylinders

METHODS = [vr.march_spine, vr.trace_spine_hd]


def _agree(march: vr.Spine, trace: vr.Spine) -> None:
    """March and trace describe the same curve: same closed length, or same end points."""
    assert march.closed == trace.closed
    if march.closed:
        assert march.length() == pytest.approx(trace.length(), abs=1e-6)
    else:
        assert np.linalg.norm(march.points[0] - trace.points[0]) < 1e-6
        assert np.linalg.norm(march.points[-1] - trace.points[-1]) < 1e-6


def _march_on_trace_system(P, Q, law, march: vr.Spine) -> float:
    from conftest import normalised_system_residual

    return max(normalised_system_residual(P, Q, law, s) for s in march.states)


# -- two planes: the closed form ----------------------------------------------------------
@pytest.mark.parametrize("opening_deg", [30.0, 60.0, 90.0, 120.0, 150.0])
@pytest.mark.parametrize("method", METHODS)
def test_two_planes_constant_law_gives_straight_spine_at_known_offset(opening_deg, method, check_spine):
    """Planes meeting along the y axis with an opening angle φ: the spine is the line on the
    bisector at distance r / sin(φ/2) from the edge, and θ = π − φ."""
    phi = math.radians(opening_deg)
    floor = surfaces.Plane.through((0, 0, 0), (0, 0, 1), x_dir=(1, 0, 0), bounds=(-10, 10, -4, 4))
    wall_dir = np.array([math.cos(phi), 0.0, math.sin(phi)])  # in the wall, away from the edge
    wall_normal = np.array([math.sin(phi), 0.0, -math.cos(phi)])  # towards the opening
    wall = surfaces.Plane(surfaces.Frame.make((0, 0, 0), -np.cross((0, 1, 0), wall_dir) * 0 + wall_normal,
                                              x_dir=(0, 1, 0)), bounds=(-4, 4, -10, 10))
    if float(np.cross(wall.frame.x_dir, wall.frame.y_dir) @ wall_normal) < 0:
        wall = wall.reversed()
    law = laws.constant(0.7)
    spine = method(floor, wall, law, (0.0, 0.0, 0.0))
    check_spine(floor, wall, law, spine)
    bisector = np.array([math.cos(phi / 2), 0.0, math.sin(phi / 2)])
    expected_offset = 0.7 / math.sin(phi / 2)
    assert np.allclose(spine.points @ bisector, expected_offset, atol=1e-9)
    assert np.allclose(spine.points[:, [0, 2]] @ np.array([[-bisector[2]], [bisector[0]]]), 0.0, atol=1e-9)
    assert np.allclose(spine.theta, math.pi - phi, atol=1e-12)
    assert np.allclose(np.abs(spine.tangents[:, 1]), 1.0, atol=1e-9)
    assert not spine.closed
    # the feet leave the faces (|y| = 4) at both ends, located precisely
    assert spine.points[0, 1] == pytest.approx(-4.0, abs=1e-8)
    assert spine.points[-1, 1] == pytest.approx(4.0, abs=1e-8)


# -- the paper's Fig. 10 / Table 1 -------------------------------------------------------
@pytest.mark.parametrize("law_name", list(TABLE_LAWS))
def test_cylinder_on_inclined_plane_closed_spine_march_and_trace_agree(law_name, cylinder_on_inclined_plane,
                                                                       check_spine):
    plate, cylinder, start = cylinder_on_inclined_plane
    law = TABLE_LAWS[law_name](1.0)
    march = vr.march_spine(plate, cylinder, law, start)
    trace = vr.trace_spine_hd(plate, cylinder, law, start)
    for spine in (march, trace):
        assert spine.closed
        check_spine(plate, cylinder, law, spine)
        # the ring goes once around the cylinder: the foot angle on it spans 2π
        span = spine.foot_q[:, 0].max() - spine.foot_q[:, 0].min()
        assert 2 * math.pi * 0.9 < span < 2 * math.pi
    assert _march_on_trace_system(plate, cylinder, law, march) < 1e-9
    _agree(march, trace)


def test_cylinder_on_inclined_plane_theta_range(cylinder_on_inclined_plane):
    """Around the ring θ runs between π/2 − 30° and π/2 + 30° (the plate's tilt)."""
    plate, cylinder, start = cylinder_on_inclined_plane
    spine = vr.march_spine(plate, cylinder, laws.constant(1.0), start)
    assert spine.theta.min() == pytest.approx(math.pi / 2 - math.radians(30), abs=2e-3)
    assert spine.theta.max() == pytest.approx(math.pi / 2 + math.radians(30), abs=2e-3)


# -- the paper's Fig. 11 / Table 2 -------------------------------------------------------
@pytest.mark.parametrize("law_name", list(TABLE_LAWS))
def test_bezier_pair_open_spine_march_and_trace_agree(law_name, bezier_pair, check_spine):
    floor, wall, start = bezier_pair
    law = TABLE_LAWS[law_name](3.0)
    march = vr.march_spine(floor, wall, law, start)
    trace = vr.trace_spine_hd(floor, wall, law, start)
    for spine in (march, trace):
        assert not spine.closed
        check_spine(floor, wall, law, spine)
        # each end stops where a foot point reaches the boundary of its patch
        for end in (0, -1):
            feet = np.r_[spine.foot_p[end], spine.foot_q[end]]
            assert np.min(np.minimum(np.abs(feet), np.abs(feet - 1.0))) < 1e-7
    assert _march_on_trace_system(floor, wall, law, march) < 1e-9
    _agree(march, trace)


# -- the paper's Fig. 12: two cylinders at right angles ------------------------------------
@pytest.mark.parametrize("law", [laws.arc_length(1.0), laws.arc_length(1.0, r_max=8.0)], ids=["plain", "eps"])
def test_two_cylinders_different_radii_closed_spine(law, check_spine):
    big, small, start = two_cylinders(3.0, 2.0)
    march = vr.march_spine(big, small, law, start)
    trace = vr.trace_spine_hd(big, small, law, start)
    for spine in (march, trace):
        assert spine.closed
        check_spine(big, small, law, spine)
    _agree(march, trace)


def test_two_cylinders_eps_lowers_the_largest_radius():
    """ε bounds the radius: the regularised law gives a smaller maximum radius than the plain one."""
    big, small, start = two_cylinders(3.0, 2.0)
    plain = vr.march_spine(big, small, laws.arc_length(1.0), start)
    regular = vr.march_spine(big, small, laws.arc_length(1.0, r_max=8.0), start)
    assert regular.radius.max() < plain.radius.max()
    assert regular.radius.max() <= 8.0


@pytest.mark.parametrize("method", METHODS)
def test_two_equal_cylinders_plain_law_stops_with_clear_error(method):
    """Equal radii: the normals coincide where the intersection curves cross; r = L/θ has no
    finite value there, so the march must stop with a named error, never a wrong curve."""
    a, b, start = two_cylinders(2.0, 2.0)
    with pytest.raises(ThetaSingularityError, match="r_max") as info:
        method(a, b, laws.arc_length(1.0), start)
    partial = info.value.partial
    assert partial is not None and len(partial) > 3
    # the traced part is genuine spine, and ran towards θ → 0
    assert partial.theta[-1] < 0.1 * partial.theta[0]


def test_unbounded_faces_run_out_of_budget():
    """A spine that never leaves its (infinite) faces raises instead of running forever."""
    floor = surfaces.Plane.through((0, 0, 0), (0, 0, 1))
    wall = surfaces.Plane.through((0, 0, 0), (1, 0, 0), x_dir=(0, 1, 0))
    with pytest.raises(BudgetExceededError):
        vr.march_spine(floor, wall, laws.constant(1.0), (0, 0, 0), max_samples=50)


def test_start_point_off_the_edge_is_refined_onto_the_spine(cylinder_on_inclined_plane, check_spine):
    plate, cylinder, start = cylinder_on_inclined_plane
    law = laws.arc_length(1.0)
    near = start + np.array([0.8, 0.1, 0.9])
    spine = vr.march_spine(plate, cylinder, law, near)
    check_spine(plate, cylinder, law, spine)
    reference = vr.march_spine(plate, cylinder, law, start)
    assert spine.length() == pytest.approx(reference.length(), abs=1e-6)


def test_spine_is_frozen(cylinder_on_inclined_plane):
    plate, cylinder, start = cylinder_on_inclined_plane
    spine = vr.march_spine(plate, cylinder, laws.constant(1.0), start)
    with pytest.raises(ValueError):
        spine.points[0, 0] = 1.0
    with pytest.raises(AttributeError):
        spine.closed = False


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("r_max", [4.0, 8.0])
def test_two_equal_cylinders_eps_law_passes_through(method, r_max, check_spine):
    """With ε the radius stays finite where the normals coincide and the spine passes the two
    crossing points: a closed ring in the symmetry plane x = z of the two cylinders."""
    a, b, start = two_cylinders(2.0, 2.0)
    law = laws.arc_length(1.0, r_max=r_max)
    spine = method(a, b, law, start)
    assert spine.closed
    check_spine(a, b, law, spine)
    assert np.abs(spine.points[:, 0] - spine.points[:, 2]).max() < 1e-9
    # it went through both places where θ → 0, (0, ±(2 + r_max), 0), coming close to r_max
    assert spine.theta.min() < 0.05
    assert spine.points[:, 1].min() < -(2.0 + 0.85 * r_max)
    assert spine.points[:, 1].max() > 2.0 + 0.85 * r_max
    assert spine.radius.max() <= r_max


# -- the batched system and Newton (the fit's oracle) -------------------------------------
@pytest.mark.parametrize("pair", ["cylinder_on_inclined_plane", "bezier_pair"])
def test_batched_system_and_newton_agree_with_one_at_a_time(pair, request):
    """spine_system_batch gives each row's residuals and Jacobian as spine_system does; the
    batched tangents are null vectors; batched Newton from perturbed samples lands on the
    spine where the one-at-a-time Newton does."""
    from cq_vrfillet.hdtrace import newton_to_spine, newton_to_spine_batch
    from cq_vrfillet.spine import spine_system, spine_system_batch, spine_tangents_batch

    P, Q, start = request.getfixturevalue(pair)
    law = laws.arc_length(1.0) if pair == "cylinder_on_inclined_plane" else laws.power(3.0, 1.4)
    spine = vr.march_spine(P, Q, law, start)
    states = spine.states[:: max(1, len(spine) // 12)]
    rng = np.random.default_rng(3)
    off = states + 1e-3 * rng.standard_normal(states.shape)  # off the spine: nonzero residuals
    F, J = spine_system_batch(P, Q, law, off)
    for k, state in enumerate(off):
        f1, j1 = spine_system(P, Q, law, state)
        assert np.allclose(F[k], f1, rtol=1e-12, atol=1e-12)
        assert np.allclose(J[k], j1, rtol=1e-12, atol=1e-12)
    _, J_on = spine_system_batch(P, Q, law, states)
    tangents = spine_tangents_batch(J_on, spine.tangents[:: max(1, len(spine) // 12)])
    assert np.abs(np.einsum("nij,nj->ni", J_on, tangents)).max() < 1e-9
    assert np.allclose(np.linalg.norm(tangents[:, :3], axis=1), 1.0)
    normals = tangents / np.linalg.norm(tangents, axis=1)[:, None]
    batch, converged = newton_to_spine_batch(P, Q, law, off, normals, 1e-12)
    assert converged.all()
    assert np.abs(spine_system_batch(P, Q, law, batch)[0]).max() < 1e-9
    for k in range(len(off)):
        single, _ = newton_to_spine(P, Q, law, off[k], normals[k], 1e-12)
        assert np.allclose(batch[k], single, atol=1e-9)
