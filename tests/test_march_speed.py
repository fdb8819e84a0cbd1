"""The march's scalar fast paths agree with the reference computations on real surfaces.

Each per-sample shortcut of the R^3 march is compared with the computation it
replaces: the tangent's 9 × 9 solve with the SVD's null vector, the floats of a
single-point evaluation with the batched arrays (and, for OCCT faces, with OCCT's own
``D2``), the float Newton projection with a numpy Newton written as the arrays gave
it, ``_foot_and_normal`` with ``project`` + ``normal``, and the refinement in floats
with the same refinement through ``project`` + ``normal`` (a surface without the fast
path).
The secant on step 2's radius is compared with the paper's plain fixed point.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import cq_vrfillet as vr
from cq_vrfillet import laws, surfaces
from cq_vrfillet.march import RadiusSecant, constant_radius_tangent, refine_to_spine
from cq_vrfillet.spine import spine_system, spine_tangent
from conftest import BEZIER_FLOOR, BEZIER_WALL, INCLINE, bezier_face, intersection_point


def _numpy_surfaces():
    frame = surfaces.Frame.make((0.3, -0.2, 0.5), (0.2, 0.4, 1.0), (1.0, 0.1, 0.0))
    left = surfaces.Frame(frame.origin, frame.x_dir, -frame.y_dir, frame.z_dir)  # a left-handed gp_Ax3
    return [
        surfaces.Plane(frame),
        surfaces.Cylinder(frame, 2.5),
        surfaces.Cylinder(left, 2.5, sense=-1),
        surfaces.Cone(frame, 1.5, 0.4),
        surfaces.Sphere(frame, 3.0),
        surfaces.Torus(frame, 4.0, 1.2),
        surfaces.Torus(left, 4.0, 1.2, sense=-1),
        surfaces.bezier_surface(BEZIER_WALL),
        surfaces.bezier_surface(BEZIER_FLOOR, np.linspace(0.5, 2.0, 16).reshape(4, 4)),  # rational
        _creased_bspline(),
        _creased_bspline()._pieces[1],  # one smooth piece, its own polynomial past its edges
    ]


def _creased_bspline():
    """A bicubic B-spline with a triple knot in u (a C0 crease: two smooth pieces)."""
    rng = np.random.default_rng(0)
    knots_u = np.r_[np.zeros(4), 0.4, 0.4, 0.4, np.ones(4)]
    knots_v = np.r_[np.zeros(4), 0.5, np.ones(4)]
    net = np.stack(np.meshgrid(np.linspace(0, 6, 7), np.linspace(0, 5, 5), indexing="ij"), axis=-1)
    net = np.concatenate([net, rng.uniform(-0.5, 0.5, (7, 5, 1))], axis=-1)
    return surfaces.BSplineSurface(net, knots_u, knots_v, 3, 3)


def _occt_faces():
    """Evaluators of real OCCT faces: Bézier (patches), the same exactly by OCCT, and
    analytic faces of a cadquery solid through ``from_face``."""
    import cadquery as cq

    floor = bezier_face(BEZIER_FLOOR)
    solid = cq.Workplane().cylinder(4.0, 2.0).faces(">Z").workplane().sphere(1.0).val()
    return ([surfaces.from_face(floor), surfaces.from_face(floor, exact_occt=True)]
            + [surfaces.from_face(face) for face in solid.Faces()])


SURFACES = _numpy_surfaces()


def _parameters(surface, rng, n=12):
    umin, umax, vmin, vmax = surface.domain
    umin, umax = (umin, umax) if math.isfinite(umin) else (-3.0, 3.0)
    vmin, vmax = (vmin, vmax) if math.isfinite(vmin) else (-3.0, 3.0)
    return np.column_stack([rng.uniform(umin, umax, n), rng.uniform(vmin, vmax, n)])


def _gap(reference, fast) -> float:
    return max(float(np.abs(np.asarray(a) - np.asarray(b)).max()) for a, b in zip(reference, fast))


@pytest.fixture(scope="module")
def occt_faces():
    return _occt_faces()


def _all(occt_faces):
    return SURFACES + occt_faces


def test_point_floats_match_the_batched_arrays(occt_faces):
    rng = np.random.default_rng(1)
    for surface in _all(occt_faces):
        for u, v in _parameters(surface, rng):
            batched = surface._derivatives(np.array([u]), np.array([v]))
            floats = surface._point_derivative_floats(float(u), float(v))
            assert _gap([part[0] for part in batched], floats) < 1e-13, (surface, u, v)
            assert _gap(floats, surface._point_derivatives(float(u), float(v))) == 0.0


def test_analytic_faces_match_occt_d2(occt_faces):
    """The closed forms of ``from_face`` against OCCT's own evaluation of the same face."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.gp import gp_Pnt, gp_Vec

    rng = np.random.default_rng(2)
    checked = 0
    for surface in occt_faces:
        if type(surface).__name__ == "OCCTSurface":
            continue
        adaptor = BRepAdaptor_Surface(surface.trim._face, True)
        for u, v in _parameters(surface, rng, 6):
            p, d1u, d1v, d2u, d2v, d2uv = gp_Pnt(), gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec()
            adaptor.D2(float(u), float(v), p, d1u, d1v, d2u, d2v, d2uv)
            occt = [x.Coord() for x in (p, d1u, d1v, d2u, d2uv, d2v)]
            assert _gap(occt, surface._point_derivative_floats(float(u), float(v))) < 1e-12
            checked += 1
    assert checked >= 12


def _numpy_newton(surface, point, u, v, max_iter=40):
    """Reference: the unbounded (``extend``) Newton of ``_newton_from`` on numpy arrays."""
    converged = 1e-12 * (1.0 + float(np.abs(point).max()))
    for _ in range(max_iter):
        d = surface._derivatives(np.array(u), np.array(v))
        diff = d.point - point
        partials = np.array(d[1:])
        g_u, g_v, c_uu, c_uv, c_vv = partials @ diff
        (e, f), (_, g) = partials[:2] @ partials[:2].T
        h_uu, h_uv, h_vv = e + c_uu, f + c_uv, g + c_vv
        det = h_uu * h_vv - h_uv * h_uv
        step_u = -(h_vv * g_u - h_uv * g_v) / det
        step_v = -(h_uu * g_v - h_uv * g_u) / det
        moved = math.hypot(step_u * math.sqrt(e), step_v * math.sqrt(g))
        u, v = u + step_u, v + step_v
        if moved <= converged:
            return u, v
    return None


def test_float_newton_matches_numpy_newton(occt_faces):
    from cq_vrfillet.surfaces.base import _newton_from

    rng = np.random.default_rng(3)
    compared = 0
    occt_only = [s for s in occt_faces if type(s).__name__ == "OCCTSurface"]
    for surface in occt_only + [surfaces.bezier_surface(BEZIER_WALL)]:
        for u, v in _parameters(surface, rng, 10):
            d = surface._derivatives(np.array(u), np.array(v))
            n = np.cross(d.du, d.dv)
            point = d.point + 0.7 * n / np.linalg.norm(n) + 0.05 * d.du
            start = (float(u) + 0.02, float(v) - 0.02)
            reference = _numpy_newton(surface, point, *start)
            fast = _newton_from(surface, point, *start, extend=True)
            assert (reference is None) == (fast is None)
            if reference is not None:
                assert max(abs(reference[0] - fast[0]), abs(reference[1] - fast[1])) < 1e-12
                compared += 1
    assert compared >= 20


def test_foot_and_normal_matches_project_and_normal(occt_faces):
    rng = np.random.default_rng(4)
    for surface in _all(occt_faces):
        for u, v in _parameters(surface, rng, 8):
            d = surface._derivatives(np.array(u), np.array(v))
            normal = surface.normal(np.array([u, v]))
            point = d.point + 0.3 * normal + 0.01 * d.du
            guess = (float(u), float(v))
            foot = surface.project(point, np.array(guess), extend=True)
            uv, foot_point, foot_normal = surface._foot_and_normal(tuple(point.tolist()), guess, True)
            assert _gap([foot.uv, foot.point, surface.normal(foot.uv)], [uv, foot_point, foot_normal]) < 1e-13
            # and it is a closest point: the gap is along the normal
            gap = point - np.array(foot_point)
            assert np.linalg.norm(gap - (gap @ np.array(foot_normal)) * np.array(foot_normal)) < 1e-9


class _WithoutFastPath:
    """A surface seen only through the Protocol (no ``_foot_and_normal``)."""

    def __init__(self, surface):
        self._surface = surface

    def __getattr__(self, name):
        if name == "_foot_and_normal":
            raise AttributeError(name)
        return getattr(self._surface, name)


def _cases():
    plate = surfaces.Plane.through((0, 0, 0), (math.sin(INCLINE), 0, math.cos(INCLINE)), bounds=(-20, 20, -20, 20))
    cylinder = surfaces.Cylinder(surfaces.Frame.make((0, 0, -10), (0, 0, 1)), 3.0, bounds=(0, 2 * math.pi, 0, 30))
    yield plate, cylinder, np.array([3.0, 0.0, -3.0 * math.tan(INCLINE)]), laws.arc_length(1.0)
    floor, wall = surfaces.bezier_surface(BEZIER_FLOOR), surfaces.bezier_surface(BEZIER_WALL)
    yield floor, wall, intersection_point(floor, wall, (1, 0, 0.5)), laws.range_distance(3.0)
    floor_face = surfaces.from_face(bezier_face(BEZIER_FLOOR))
    wall_face = surfaces.from_face(bezier_face(BEZIER_WALL))
    yield floor_face, wall_face, intersection_point(floor_face, wall_face, (1, 0, 0.5)), laws.constant(3.0)


@pytest.mark.parametrize("case", range(3))
def test_refinement_in_floats_matches_project_and_normal(case):
    P, Q, start, law = list(_cases())[case]
    spine = vr.march_spine(P, Q, law, start)
    rng = np.random.default_rng(5)
    for state, tangent in zip(spine.states[::2], spine.tangents[::2]):
        predicted = state + np.r_[0.2 * tangent + rng.normal(scale=0.02, size=3), np.zeros(6)]
        fast, n_fast = refine_to_spine(P, Q, law, predicted, 1e-11)
        reference, n_reference = refine_to_spine(_WithoutFastPath(P), _WithoutFastPath(Q), law, predicted, 1e-11)
        assert n_fast == n_reference
        assert np.abs(fast - reference).max() < 1e-12


@pytest.mark.parametrize("case", range(3))
def test_the_constant_radius_tangent_is_the_null_vector(case):
    """Sect. 5.1's tangent of a constant-radius spine (n_P × n_Q, the feet's rates from
    the offsets by Weingarten's equations) against the null vector of the R^9 Jacobian,
    at every sample: the cylinder on the plate, the Bézier pair in numpy and as OCCT
    faces.  The march steps along it for a constant law."""
    P, Q, start, _ = list(_cases())[case]
    law = laws.constant(3.0 if case else 1.0)
    spine = vr.march_spine(P, Q, law, start)
    for state, tangent in zip(spine.states, spine.tangents):
        ours = constant_radius_tangent(P, Q, state, tangent)
        null = spine_tangent(spine_system(P, Q, law, state)[1], tangent)
        assert np.abs(ours - null).max() < 1e-9 * max(1.0, np.abs(null).max())
        assert np.linalg.norm(ours[:3]) == pytest.approx(1.0, abs=1e-12) and ours[7] == 0.0


class _PaperFixedPoint(RadiusSecant):
    """Step 2c with r(θ) in every round, as the paper gives it: no slope is ever taken."""

    def measure(self, before, distance, law_radius):
        pass


_VARIABLE_LAWS = [laws.power(1.0, -1.0), laws.arc_length(1.0), laws.range_distance(1.0), laws.power(1.0, 2.0)]


@pytest.mark.parametrize("law", _VARIABLE_LAWS, ids=lambda law: law.name)
def test_the_radius_secant_lands_on_the_paper_fixed_points_in_fewer_rounds(law):
    P, Q, start, _ = next(_cases())
    spine = vr.march_spine(P, Q, law, start)
    rng = np.random.default_rng(7)
    rounds_plain = rounds_secant = 0
    for state, tangent in zip(spine.states[::3], spine.tangents[::3]):
        predicted = state + np.r_[0.2 * tangent + rng.normal(scale=0.02, size=3), np.zeros(6)]
        plain, n_plain = refine_to_spine(P, Q, law, predicted, 1e-11, secant=_PaperFixedPoint())
        fast, n_fast = refine_to_spine(P, Q, law, predicted, 1e-11)
        # both on the spine (eqs. 2-9), the same point of it but for a drift along it:
        # the refinement does not fix where along the spine it lands
        for refined in (fast, plain):
            assert np.abs(spine_system(P, Q, law, refined)[0]).max() < 1e-9
        along = spine_tangent(spine_system(P, Q, law, plain)[1])[:3]
        along /= np.linalg.norm(along)
        apart = fast[:3] - plain[:3]
        assert np.linalg.norm(apart) < 1e-7
        assert np.linalg.norm(apart - (apart @ along) * along) < 1e-10
        rounds_plain += n_plain
        rounds_secant += n_fast
    assert rounds_secant < 0.75 * rounds_plain, (rounds_secant, rounds_plain)


@pytest.mark.parametrize("case", range(2))
def test_the_march_with_the_secant_follows_the_plain_marchs_curve(case, monkeypatch):
    P, Q, start, law = list(_cases())[case]
    fast = vr.march_spine(P, Q, law, start)
    monkeypatch.setattr("cq_vrfillet.march.RadiusSecant", _PaperFixedPoint)
    plain = vr.march_spine(P, Q, law, start)
    # the same curve: every sample on eqs. 2-9, the same ends (or closed length); the
    # samples themselves drift apart along the spine, each step starting from its last
    assert len(fast) == len(plain)
    for state in fast.states:
        assert np.abs(spine_system(P, Q, law, state)[0]).max() < 1e-9
    assert abs(fast.length() - plain.length()) < 1e-9 * fast.length()
    if not fast.closed:
        assert np.abs(fast.points[[0, -1]] - plain.points[[0, -1]]).max() < 1e-9
    assert fast.refinement_steps.mean() < 0.75 * plain.refinement_steps.mean()


@pytest.mark.parametrize("case", range(3))
def test_tangent_by_solve_matches_the_svd(case):
    P, Q, start, law = list(_cases())[case]
    spine = vr.march_spine(P, Q, law, start)
    for state, tangent in zip(spine.states, spine.tangents):
        _, jac = spine_system(P, Q, law, state)
        _, _, vt = np.linalg.svd(jac)
        reference = vt[-1] / np.linalg.norm(vt[-1][:3])
        reference = reference if reference[:3] @ tangent > 0.0 else -reference
        assert np.abs(spine_tangent(jac, tangent) - reference).max() < 1e-12
        # the orientation is the SVD's rule: against a 9-vector, or the reverse
        assert np.abs(spine_tangent(jac, -np.r_[tangent, np.zeros(6)]) + reference).max() < 1e-12


def test_tangent_falls_back_to_the_svd_when_the_orientation_is_orthogonal():
    P, Q, start, law = list(_cases())[0]
    spine = vr.march_spine(P, Q, law, start)
    _, jac = spine_system(P, Q, law, spine.states[3])
    _, _, vt = np.linalg.svd(jac)
    null = vt[-1]
    orthogonal = np.cross(null[:3], [0.3, -0.2, 0.9])  # p · t = 0 on the spatial part
    t = spine_tangent(jac, orthogonal)
    reference = null / np.linalg.norm(null[:3])
    reference = -reference if reference[:3] @ orthogonal < 0.0 else reference
    assert np.abs(t - reference).max() < 1e-12
    assert np.linalg.norm(jac @ t) < 1e-12 * np.linalg.norm(jac)


class _ArraysOnly:
    """A surface seen only through ``derivatives`` (no scalar form of a single point)."""

    def __init__(self, surface):
        self._surface = surface

    def __getattr__(self, name):
        if name == "_point_derivative_floats":
            raise AttributeError(name)
        return getattr(self._surface, name)


@pytest.mark.parametrize("case", range(3))
def test_spine_system_from_floats_matches_the_arrays(case):
    P, Q, start, law = list(_cases())[case]
    spine = vr.march_spine(P, Q, law, start)
    for state in spine.states:
        F, J = spine_system(P, Q, law, state)
        F_ref, J_ref = spine_system(_ArraysOnly(P), _ArraysOnly(Q), law, state)
        assert np.abs(F - F_ref).max() < 1e-13 and np.abs(J - J_ref).max() < 1e-13


def test_face_trim_state_test_matches_the_classifier(occt_faces):
    """``contains`` compares the classifier's state by value: the same answers as the
    enum objects, inside, outside and on the boundary of real faces."""
    from OCP.gp import gp_Pnt2d
    from OCP.TopAbs import TopAbs_State

    rng = np.random.default_rng(6)
    answers = set()
    for surface in occt_faces:
        trim = surface.trim
        umin, umax, vmin, vmax = surface.domain
        us = np.r_[rng.uniform(umin - 0.3, umax + 0.3, 30), umin, umax, umin - 1e-12, umax + 1e-7]
        vs = np.r_[rng.uniform(vmin - 0.3, vmax + 0.3, 30), vmin, vmax, 0.5 * (vmin + vmax), vmax + 1e-7]
        for u, v in zip(us.tolist(), vs.tolist()):
            state = trim._classifier.Perform(gp_Pnt2d(u, v), True)
            expected = state in (TopAbs_State.TopAbs_IN, TopAbs_State.TopAbs_ON)
            assert trim.contains(u, v) == expected
            answers.add(expected)
    assert answers == {True, False}


def test_plane_e_centre_is_the_planar_modules_cycle_bit_for_bit():
    """Step 2d's centre without the Ray and Cycle objects: the same floats as
    ``cycle_tangent_to_rays`` on the rays of real refinement rounds (and of random
    ones), and its errors where the rays are parallel or a value is not finite."""
    from cq_vrfillet import march
    from cq_vrfillet.planar import Ray, cycle_tangent_to_rays
    from cq_vrfillet.planar.errors import PlanarError

    seen = []
    original = march._centre_tangent_to_rays

    def spy(*args):
        seen.append(args)
        return original(*args)

    march._centre_tangent_to_rays = spy
    try:
        for P, Q, start, law in _cases():
            vr.march_spine(P, Q, law, start)
    finally:
        march._centre_tangent_to_rays = original
    rng = np.random.default_rng(7)
    for theta in rng.uniform(1e-6, math.pi - 1e-6, 200):
        seen.append((math.cos(theta), math.sin(theta), *rng.normal(size=2), abs(rng.normal()) + 0.1))
    assert len(seen) > 300
    for cos_theta, sin_theta, dist_p, dist_q, radius in seen:
        cycle = cycle_tangent_to_rays(Ray(1.0, 0.0, dist_p), Ray(cos_theta, sin_theta, dist_q), radius)
        assert original(cos_theta, sin_theta, dist_p, dist_q, radius) == (cycle.x, cycle.y)
    for bad in [(1.0, 1e-16, 0.5, 0.5, 1.0), (0.5, 0.8, math.inf, 0.5, 1.0), (0.5, 0.8, 0.5, 0.5, math.nan)]:
        with pytest.raises(PlanarError):
            original(*bad)


def _trimmed_edges():
    """Open spines that end where a foot leaves its face: a box edge, an L block's
    concave edge, and the Fig. 11 part's B1 ∩ B2 (a foot leaves a trimmed Bézier face)."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "examples"))
    import fig11_bezier
    from test_fillet import box_edge, l_block_inner_edge

    cases = []
    for make in (box_edge, l_block_inner_edge):
        wp = make()
        cases.append((wp.findSolid().wrapped, wp.val().wrapped, 1.0))
    solid = fig11_bezier.build_part().val()
    cases.append((solid.wrapped, solid.Edges()[15].wrapped, 3.0))
    return cases


@pytest.mark.parametrize("index", range(3), ids=["box edge", "L edge", "Bézier B1 ∩ B2"])
def test_the_located_end_is_where_a_foot_leaves_its_face(index):
    """The end search takes each face's boundary crossing where it can, else bisects its
    classifiers in a window about its last prediction: either way, at each end both feet
    are on their faces and one of them lies on its face's boundary, within 1e-8 of the
    boundary's edges in space (a hundred times the search's tolerance)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape
    from OCP.BRepTools import BRepTools
    from OCP.gp import gp_Pnt

    from cq_vrfillet.edges import edge_surfaces

    solid, edge, radius = _trimmed_edges()[index]
    setup = edge_surfaces(solid, edge)
    spine = vr.march_spine(setup.P, setup.Q, laws.constant(radius), edge, max_turn=math.radians(10.0))
    assert not spine.closed

    def off_boundary(face, point) -> float:
        vertex = BRepBuilderAPI_MakeVertex(gp_Pnt(*point.tolist())).Vertex()
        return BRepExtrema_DistShapeShape(vertex, BRepTools.OuterWire_s(face)).Value()

    for end in (0, -1):
        feet = np.r_[spine.foot_p[end], spine.foot_q[end]]
        assert setup.P.contains(feet[:2]) and setup.Q.contains(feet[2:])
        gaps = [off_boundary(setup.face_p, setup.P.value(feet[:2])), off_boundary(setup.face_q, setup.Q.value(feet[2:]))]
        assert min(gaps) < 1e-8


def test_face_trim_builds_its_classifier_when_first_asked(occt_faces):
    """from_face builds no classifier until a point is tested; then its answers are those
    of a classifier built at once, inside, outside and on the boundary."""
    from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
    from OCP.gp import gp_Pnt2d
    from OCP.TopAbs import TopAbs_State

    from cq_vrfillet.surfaces.occt import FaceTrim

    rng = np.random.default_rng(7)
    for surface in occt_faces:
        trim = FaceTrim(surface.trim._face)
        assert trim._built is None
        eager = BRepTopAdaptor_FClass2d(surface.trim._face, 1e-9)
        umin, umax, vmin, vmax = surface.domain
        us, vs = rng.uniform(umin - 0.3, umax + 0.3, 40), rng.uniform(vmin - 0.3, vmax + 0.3, 40)
        for u, v in zip(us.tolist(), vs.tolist()):
            state = eager.Perform(gp_Pnt2d(u, v), True)
            assert trim.contains(u, v) == (state in (TopAbs_State.TopAbs_IN, TopAbs_State.TopAbs_ON))
        assert trim._built is not None


@pytest.mark.parametrize("method", ["march", "trace"])
@pytest.mark.parametrize("law", [laws.constant(3.0), laws.arc_length(3.0), laws.power(3.0, 2.0)],
                         ids=lambda law: law.name)
def test_the_end_search_on_a_bare_patch_stops_at_its_domain(method, law):
    """Fig. 11's Bézier patches without a face: the end search bisects their domain test
    along the feet's secant.  At each end both feet are on their patches (the domain
    test's band is 1e-9) and one lies within 2e-9 of an edge of its square (the
    search's tolerance is 3e-10 of step length), and the march and the trace end at
    the same points."""
    floor, wall = surfaces.bezier_surface(BEZIER_FLOOR), surfaces.bezier_surface(BEZIER_WALL)
    start = intersection_point(floor, wall, (1.0, 0.0, 0.5))
    run = vr.march_spine if method == "march" else vr.trace_spine_hd
    spine = run(floor, wall, law, start)
    other = (vr.trace_spine_hd if method == "march" else vr.march_spine)(floor, wall, law, start)
    assert not spine.closed
    for end in (0, -1):
        feet = np.r_[spine.foot_p[end], spine.foot_q[end]]
        assert floor.contains(feet[:2]) and wall.contains(feet[2:]), feet
        assert np.min(np.abs(np.minimum(feet, 1.0 - feet))) < 2e-9, feet
        assert np.linalg.norm(spine.points[end] - other.points[end]) < 1e-6
