"""Surface evaluators compared with OCCT on the same surface, to 1e-9.

Every numpy evaluator is checked against the OCCT geometry built from the same data
(frame, radii, control net, knots, weights): point, first and second partials
(``Geom_Surface.D2``), unit normal with its sign (``GeomLProp_SLProps``), and the
closest-point projection (``GeomAPI_ProjectPointOnSurf``).  Faces of real CadQuery
solids go through ``from_face`` and are compared with ``BRepAdaptor_Surface``; their
normals must point out of the solid (``BRepClass3d_SolidClassifier``) and agree with
``BRepGProp_Face``, which honours the face orientation.
"""

from __future__ import annotations

import math
import subprocess
import sys
import zlib

import numpy as np
import pytest

import cadquery as cq
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepClass3d import BRepClass3d_SolidClassifier
from OCP.BRepGProp import BRepGProp_Face
from OCP.BRepTools import BRepTools
from OCP.Geom import (Geom_BezierSurface, Geom_BSplineSurface, Geom_ConicalSurface, Geom_CylindricalSurface,
                      Geom_Plane, Geom_SphericalSurface, Geom_ToroidalSurface)
from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve, GeomAPI_ProjectPointOnSurf
from OCP.GeomLProp import GeomLProp_SLProps
from OCP.gp import gp_Ax3, gp_Dir, gp_Pnt, gp_Vec
from OCP.TColgp import TColgp_Array2OfPnt
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal, TColStd_Array2OfReal
from OCP.TopAbs import TopAbs_Orientation, TopAbs_State

from cq_vrfillet import surfaces as S
from cq_vrfillet.errors import SurfaceError, VRFilletError
from cq_vrfillet.surfaces.occt import OCCTSurface

TOL = 1e-9


# ======================================================================================
# OCCT helpers
# ======================================================================================
def occ_d2(geom, u: float, v: float) -> np.ndarray:
    """(6, 3): point, du, dv, duu, duv, dvv from OCCT's D2 (Geom_Surface or adaptor)."""
    p = gp_Pnt()
    d1u, d1v, d2u, d2v, d2uv = gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec()
    geom.D2(float(u), float(v), p, d1u, d1v, d2u, d2v, d2uv)
    return np.array([p.Coord(), d1u.Coord(), d1v.Coord(), d2u.Coord(), d2uv.Coord(), d2v.Coord()])


def ours_d2(surface, u: float, v: float) -> np.ndarray:
    d = surface.derivatives([u, v])
    return np.array([d.point, d.du, d.dv, d.duu, d.duv, d.dvv])


def occ_normal(geom, u: float, v: float) -> np.ndarray:
    props = GeomLProp_SLProps(geom, float(u), float(v), 1, 1e-12)
    assert props.IsNormalDefined()
    return np.array(props.Normal().Coord())


def occ_project(geom, point, bounds=None) -> tuple[np.ndarray, np.ndarray, float]:
    pnt = gp_Pnt(*map(float, point))
    if bounds is None:
        proj = GeomAPI_ProjectPointOnSurf(pnt, geom, 1e-12)
    else:
        proj = GeomAPI_ProjectPointOnSurf(pnt, geom, *bounds, 1e-12)
    assert proj.NbPoints() > 0
    u, v = proj.LowerDistanceParameters()
    return np.array([u, v]), np.array(proj.NearestPoint().Coord()), proj.LowerDistance()


def assert_close(a, b, tol=TOL, what=""):
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    scale = max(1.0, float(np.abs(b).max()))
    err = float(np.abs(a - b).max())
    assert err <= tol * scale, f"{what}: max error {err:.3e} > {tol * scale:.1e}\nours={a}\nocct={b}"


def make_ax3(direct: bool = True) -> gp_Ax3:
    ax3 = gp_Ax3(gp_Pnt(1.5, -2.0, 0.7), gp_Dir(0.3, -0.5, 0.8), gp_Dir(0.6, 0.6, 0.15))
    if not direct:
        ax3.YReverse()
    assert ax3.Direct() == direct
    return ax3


def frame_from_ax3(ax3: gp_Ax3) -> S.Frame:
    """Built through Frame.make (origin, Z, X and the sign of Y), not by copying Y."""
    return S.Frame.make(ax3.Location().Coord(), ax3.Direction().Coord(), ax3.XDirection().Coord(),
                        y_dir=ax3.YDirection().Coord())


# ======================================================================================
# Analytic surfaces on direct and indirect frames
# ======================================================================================
ANALYTIC = {
    # name: (OCCT constructor, numpy constructor, uv samples, curvature-safe offset)
    "plane": (lambda ax: Geom_Plane(ax), lambda f: S.Plane(f),
              [(0.0, 0.0), (1.3, -2.2), (-4.0, 0.5), (7.5, 3.25)], 2.0),
    "cylinder": (lambda ax: Geom_CylindricalSurface(ax, 2.3), lambda f: S.Cylinder(f, 2.3),
                 [(0.0, 0.0), (1.1, -1.5), (3.0, 2.2), (5.9, 0.4), (2 * math.pi + 0.7, 1.0), (-0.8, -3.0)], 1.0),
    "cone": (lambda ax: Geom_ConicalSurface(ax, 0.35, 1.7), lambda f: S.Cone(f, 1.7, 0.35),
             [(0.0, 0.0), (1.1, -1.5), (3.0, 2.2), (5.9, 0.4), (-0.8, 3.0)], 0.3),
    "cone_negative_angle": (lambda ax: Geom_ConicalSurface(ax, -0.5, 2.5), lambda f: S.Cone(f, 2.5, -0.5),
                            [(0.2, 0.0), (1.1, -1.5), (4.0, 1.2)], 0.3),
    "sphere": (lambda ax: Geom_SphericalSurface(ax, 1.9), lambda f: S.Sphere(f, 1.9),
               [(0.0, 0.0), (1.1, -1.2), (3.0, 0.9), (5.9, 0.3), (2.2, 1.5)], 0.8),
    "torus": (lambda ax: Geom_ToroidalSurface(ax, 3.0, 0.9), lambda f: S.Torus(f, 3.0, 0.9),
              [(0.0, 0.0), (1.1, -1.2), (3.0, 2.9), (5.9, 4.0), (2.2, 6.0), (-1.0, 7.0)], 0.5),
}


@pytest.fixture(params=[True, False], ids=["direct", "indirect"])
def direct(request):
    return request.param


@pytest.fixture(params=sorted(ANALYTIC))
def analytic_pair(request, direct):
    make_occ, make_np, samples, offset = ANALYTIC[request.param]
    ax3 = make_ax3(direct)
    return request.param, make_occ(ax3), make_np(frame_from_ax3(ax3)), samples, offset


def test_frame_make_matches_ax3(direct):
    ax3 = make_ax3(direct)
    f = frame_from_ax3(ax3)
    assert_close(f.x_dir, ax3.XDirection().Coord(), 1e-15)
    assert_close(f.y_dir, ax3.YDirection().Coord(), 1e-15)
    assert_close(f.z_dir, ax3.Direction().Coord(), 1e-15)
    assert np.dot(np.cross(f.x_dir, f.y_dir), f.z_dir) == pytest.approx(1.0 if direct else -1.0)


def test_analytic_value_and_derivatives_match_occt(analytic_pair):
    name, geom, surface, samples, _ = analytic_pair
    for u, v in samples:
        assert_close(ours_d2(surface, u, v), occ_d2(geom, u, v), what=f"{name} D2 at {(u, v)}")
        assert_close(surface.value([u, v]), occ_d2(geom, u, v)[0], what=f"{name} value")


def test_analytic_normals_match_occt_with_sign(analytic_pair):
    name, geom, surface, samples, _ = analytic_pair
    for u, v in samples:
        n_occ = occ_normal(geom, u, v)
        assert_close(surface.normal([u, v]), n_occ, what=f"{name} normal")
        assert_close(surface.reversed().normal([u, v]), -n_occ, what=f"{name} reversed normal")
        assert np.linalg.norm(surface.normal([u, v])) == pytest.approx(1.0, abs=1e-14)


def test_analytic_vectorised_shapes(analytic_pair):
    _, _, surface, samples, _ = analytic_pair
    uv = np.array(samples, dtype=float)
    d = surface.derivatives(uv)
    for part in d:
        assert part.shape == (len(samples), 3)
    for k, (u, v) in enumerate(samples):
        assert_close(np.array([x[k] for x in d]), ours_d2(surface, u, v), 1e-15)
    grid = np.stack(np.meshgrid([0.1, 0.5, 0.9], [0.2, 0.4]), axis=-1)  # (2, 3, 2)
    assert surface.value(grid).shape == (2, 3, 3)
    assert surface.normal(grid).shape == (2, 3, 3)
    assert surface.value([0.3, 0.4]).shape == (3,)


def _offset_points(surface, samples, offset):
    """Points off the surface at ±offset along the normal, with their uv."""
    for u, v in samples:
        base = surface.value([u, v])
        n = surface.normal([u, v])
        for d in (offset, -0.6 * offset):
            yield (u, v), base + d * n


def test_analytic_projection_matches_occt(analytic_pair):
    name, geom, surface, samples, offset = analytic_pair
    periods = surface.periods
    for (u, v), point in _offset_points(surface, samples, offset):
        _, foot_occ, dist_occ = occ_project(geom, point)
        for guess in (None, (u + 0.05, v - 0.05)):
            proj = surface.project(point, guess=guess)
            assert_close(proj.point, foot_occ, what=f"{name} foot from {point} guess={guess}")
            assert proj.distance == pytest.approx(dist_occ, abs=TOL)
            assert_close(surface.value(proj.uv), proj.point, 1e-14)
        # With a guess the periodic angle is the representative nearest to the guess.
        proj = surface.project(point, guess=(u + 0.05, v - 0.05))
        if periods[0] is not None:
            assert abs(proj.uv[0] - u) < 1e-9
        if periods[1] is not None:
            assert abs(proj.uv[1] - v) < 1e-9


def test_analytic_projection_of_surface_points_is_identity(analytic_pair):
    name, _, surface, samples, _ = analytic_pair
    for u, v in samples:
        p = surface.value([u, v])
        proj = surface.project(p, guess=(u + 0.01, v))
        assert proj.distance < 1e-12
        assert_close(proj.point, p, 1e-12, what=name)


def test_projecting_many_points_agrees_with_one_at_a_time(analytic_pair):
    """project_points (a closed form on the whole array for the analytic surfaces, one
    projection each elsewhere) gives what project gives point by point, on the branch of
    each point's guess."""
    name, _, surface, samples, offset = analytic_pair
    found = list(_offset_points(surface, samples, offset))
    points = np.array([p for _, p in found])
    guesses = np.array([(u + 0.01 + 2 * math.pi * (k % 2), v) for k, ((u, v), _) in enumerate(found)])
    if all(period is None for period in surface.periods):
        guesses[:, 0] -= 2 * math.pi * (np.arange(len(found)) % 2)
    many = surface.project_points(points, guesses, extend=True)
    assert many.shape == (len(found), 2)
    for k, point in enumerate(points):
        one = surface.project(point, guesses[k], extend=True)
        assert_close(many[k], one.uv, 1e-9, what=f"{name} point {k}")


def test_cone_projection_from_inside_near_axis_picks_global_minimum():
    # A point near the axis of a wide cone: the closest generator may be on the opposite side.
    ax3 = make_ax3(True)
    geom = Geom_ConicalSurface(ax3, 0.6, 1.0)
    cone = S.Cone(frame_from_ax3(ax3), 1.0, 0.6)
    frame = cone.frame
    for local in [(0.05, 0.02, 0.3), (-0.1, 0.2, 1.5), (0.3, -0.4, -2.0), (0.0, 0.01, -1.9)]:
        point = frame.origin + local[0] * frame.x_dir + local[1] * frame.y_dir + local[2] * frame.z_dir
        _, foot_occ, dist_occ = occ_project(geom, point)
        proj = cone.project(point)
        assert proj.distance == pytest.approx(dist_occ, abs=TOL)
        assert_close(proj.point, foot_occ, what=f"cone foot from {local}")


# ======================================================================================
# B-spline and Bézier surfaces
# ======================================================================================
def full_knots(lo, hi, degree, interior):
    """Full knot vector on [lo, hi] with interior (fraction, multiplicity) pairs."""
    knots = [lo] * (degree + 1)
    for frac, mult in interior:
        knots += [lo + frac * (hi - lo)] * mult
    knots += [hi] * (degree + 1)
    return np.array(knots, dtype=float)


def occ_bspline(cp, ku, kv, pu, pv, weights=None):
    nu, nv = cp.shape[:2]
    poles = TColgp_Array2OfPnt(1, nu, 1, nv)
    for i in range(nu):
        for j in range(nv):
            poles.SetValue(i + 1, j + 1, gp_Pnt(*cp[i, j]))

    def knots_mults(k):
        values, counts = np.unique(k, return_counts=True)
        ka = TColStd_Array1OfReal(1, len(values))
        ma = TColStd_Array1OfInteger(1, len(values))
        for i, (x, m) in enumerate(zip(values, counts)):
            ka.SetValue(i + 1, float(x))
            ma.SetValue(i + 1, int(m))
        return ka, ma

    uk, um = knots_mults(ku)
    vk, vm = knots_mults(kv)
    if weights is None:
        return Geom_BSplineSurface(poles, uk, vk, um, vm, pu, pv, False, False)
    wa = TColStd_Array2OfReal(1, nu, 1, nv)
    for i in range(nu):
        for j in range(nv):
            wa.SetValue(i + 1, j + 1, float(weights[i, j]))
    return Geom_BSplineSurface(poles, wa, uk, vk, um, vm, pu, pv, False, False)


def control_net(nu, nv, seed, span_u=6.0, span_v=5.0):
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.linspace(0, span_u, nu), np.linspace(0, span_v, nv), indexing="ij")
    z = 0.8 * np.sin(0.7 * i) * np.cos(0.5 * j) + 0.3 * rng.standard_normal((nu, nv))
    cp = np.stack([i + 0.1 * rng.standard_normal((nu, nv)), j + 0.1 * rng.standard_normal((nu, nv)), z], axis=-1)
    # Tilt the whole net so no coordinate plane is special.
    c, s = math.cos(0.4), math.sin(0.4)
    rot = np.array([[1, 0, 0], [0, c, -s], [0, s, c]]) @ np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return cp @ rot.T + np.array([0.5, -1.0, 2.0])


# degree_u, degree_v, (lo, hi) u, interior u, (lo, hi) v, interior v
BSPLINE_CASES = {
    "deg2x3": (2, 3, (0.0, 1.0), [(0.4, 2)], (-1.0, 2.5), [(0.5, 2), (0.7, 1)]),
    "deg3x3": (3, 3, (0.0, 4.0), [(0.3, 2), (0.6, 1)], (0.0, 1.0), [(0.5, 3)]),
    "deg4x2": (4, 2, (2.0, 3.0), [(0.5, 2)], (0.0, 10.0), [(0.25, 1), (0.6, 1)]),
    "deg5x4": (5, 4, (0.0, 1.0), [(0.35, 3), (0.7, 1)], (0.0, 1.0), [(0.5, 2)]),
}


def bspline_pair(name, rational, seed=None):
    pu, pv, (ul, uh), iu, (vl, vh), iv = BSPLINE_CASES[name]
    ku = full_knots(ul, uh, pu, iu)
    kv = full_knots(vl, vh, pv, iv)
    nu, nv = len(ku) - pu - 1, len(kv) - pv - 1
    if seed is None:
        seed = zlib.crc32(name.encode()) % 1000 + (7 if rational else 0)  # hash() changes per process
    cp = control_net(nu, nv, seed)
    weights = np.random.default_rng(seed + 1).uniform(0.5, 2.0, (nu, nv)) if rational else None
    geom = occ_bspline(cp, ku, kv, pu, pv, weights)
    surface = S.BSplineSurface(cp, ku, kv, pu, pv, weights)
    # Samples: a grid, the domain corners, and the knots where the surface is C2.
    us = list(np.linspace(ul, uh, 7)) + [ul + f * (uh - ul) for f, m in iu if m <= pu - 2]
    vs = list(np.linspace(vl, vh, 6)) + [vl + f * (vh - vl) for f, m in iv if m <= pv - 2]
    smooth_u = [ul + f * (uh - ul) for f, m in iu if m > pu - 2]
    smooth_v = [vl + f * (vh - vl) for f, m in iv if m > pv - 2]
    us = [u for u in us if all(abs(u - k) > 1e-12 for k in smooth_u)] + [ul + 0.123 * (uh - ul)]
    vs = [v for v in vs if all(abs(v - k) > 1e-12 for k in smooth_v)] + [vl + 0.877 * (vh - vl)]
    return geom, surface, us, vs


@pytest.fixture(params=[(n, r) for n in sorted(BSPLINE_CASES) for r in (False, True)],
                ids=lambda p: f"{p[0]}-{'rational' if p[1] else 'poly'}")
def bspline(request):
    return bspline_pair(*request.param)


def test_bspline_domain_matches_occt(bspline):
    geom, surface, _, _ = bspline
    assert_close(surface.domain, geom.Bounds(), 0.0)


def test_bspline_derivatives_match_occt(bspline):
    geom, surface, us, vs = bspline
    uu, vv = np.meshgrid(us, vs, indexing="ij")
    d = surface.derivatives(np.stack([uu, vv], axis=-1))
    assert d.point.shape == uu.shape + (3,)
    for idx in np.ndindex(uu.shape):
        ours = np.array([x[idx] for x in d])
        assert_close(ours, occ_d2(geom, uu[idx], vv[idx]), what=f"B-spline D2 at {(uu[idx], vv[idx])}")


def test_bspline_normals_match_occt(bspline):
    geom, surface, us, vs = bspline
    for u in us[::2]:
        for v in vs[::2]:
            assert_close(surface.normal([u, v]), occ_normal(geom, u, v), what="B-spline normal")
            assert_close(surface.reversed().normal([u, v]), -occ_normal(geom, u, v), what="reversed")


def test_bspline_projection_matches_occt(bspline):
    geom, surface, _, _ = bspline
    umin, umax, vmin, vmax = surface.domain
    # Interior parameters well away from the C0/C1 knots, small normal offsets.
    for fu, fv, d in [(0.15, 0.2, 0.08), (0.55, 0.3, -0.05), (0.85, 0.85, 0.06), (0.2, 0.62, -0.04)]:
        u = umin + fu * (umax - umin)
        v = vmin + fv * (vmax - vmin)
        point = surface.value([u, v]) + d * surface.normal([u, v])
        _, foot_occ, dist_occ = occ_project(geom, point)
        for guess in (None, (u + 0.02 * (umax - umin), v - 0.02 * (vmax - vmin))):
            proj = surface.project(point, guess=guess)
            assert_close(proj.point, foot_occ, what=f"B-spline foot guess={guess}")
            assert proj.distance == pytest.approx(dist_occ, abs=TOL)
            # The foot is a true critical point of the distance.
            dd = surface.derivatives(proj.uv)
            assert abs((point - proj.point) @ dd.du) < 1e-10 * np.linalg.norm(dd.du)
            assert abs((point - proj.point) @ dd.dv) < 1e-10 * np.linalg.norm(dd.dv)


@pytest.mark.parametrize("rational", [False, True])
@pytest.mark.parametrize("degrees", [(2, 2), (3, 3), (4, 2), (5, 3)])
def test_bezier_matches_occt(degrees, rational):
    pu, pv = degrees
    cp = control_net(pu + 1, pv + 1, seed=10 * pu + pv, span_u=3.0, span_v=2.5)
    nu, nv = cp.shape[:2]
    poles = TColgp_Array2OfPnt(1, nu, 1, nv)
    for i in range(nu):
        for j in range(nv):
            poles.SetValue(i + 1, j + 1, gp_Pnt(*cp[i, j]))
    if rational:
        weights = np.random.default_rng(pu * pv).uniform(0.5, 2.0, (nu, nv))
        wa = TColStd_Array2OfReal(1, nu, 1, nv)
        for i in range(nu):
            for j in range(nv):
                wa.SetValue(i + 1, j + 1, float(weights[i, j]))
        geom = Geom_BezierSurface(poles, wa)
        assert geom.IsURational() or geom.IsVRational()
    else:
        weights = None
        geom = Geom_BezierSurface(poles)
    surface = S.bezier_surface(cp, weights)
    assert surface.domain == (0.0, 1.0, 0.0, 1.0)
    assert (surface.degree_u, surface.degree_v) == (pu, pv)
    for u in np.linspace(0, 1, 5):
        for v in np.linspace(0, 1, 4):
            assert_close(ours_d2(surface, u, v), occ_d2(geom, u, v), what=f"Bezier D2 at {(u, v)}")
            assert_close(surface.normal([u, v]), occ_normal(geom, u, v), what="Bezier normal")
    for u, v, d in [(0.3, 0.4, 0.05), (0.7, 0.6, -0.07)]:
        point = surface.value([u, v]) + d * surface.normal([u, v])
        _, foot_occ, _ = occ_project(geom, point)
        assert_close(surface.project(point).point, foot_occ, what="Bezier projection")
        assert_close(surface.project(point, guess=(u, v)).point, foot_occ, what="Bezier projection guess")


def _brute_force_closest(surface, point):
    """Global closest point on the bounded patch: dense grid, then bounded L-BFGS-B."""
    from scipy.optimize import minimize

    umin, umax, vmin, vmax = surface.domain
    us, vs = np.linspace(umin, umax, 81), np.linspace(vmin, vmax, 81)
    uu, vv = np.meshgrid(us, vs, indexing="ij")
    dist = np.linalg.norm(surface.value(np.stack([uu, vv], axis=-1)) - point, axis=-1)
    best = math.inf
    for k in np.argsort(dist, axis=None)[:5]:
        res = minimize(lambda x: float(np.sum((surface.value(x) - point) ** 2)), [uu.flat[k], vv.flat[k]],
                       method="L-BFGS-B", bounds=[(umin, umax), (vmin, vmax)],
                       options=dict(ftol=1e-15, gtol=1e-12))
        best = min(best, math.sqrt(res.fun))
    return best


@pytest.mark.parametrize("name", sorted(BSPLINE_CASES))
def test_bspline_projection_of_arbitrary_points_is_global_and_bounded(name):
    # Points anywhere in a box around the patch, most of them with the closest point on the
    # patch boundary (where OCCT reports no orthogonal projection) or on a C0 crease.
    geom, surface, us, vs = bspline_pair(name, True)
    umin, umax, vmin, vmax = surface.domain
    net = surface.value(np.stack(np.meshgrid(us, vs), -1).reshape(-1, 2))
    lo, hi = net.min(0) - 1.0, net.max(0) + 1.0
    rng = np.random.default_rng(42)
    on_boundary = 0
    for point in lo + rng.random((8, 3)) * (hi - lo):
        proj = surface.project(point)
        u, v = proj.uv
        assert umin <= u <= umax and vmin <= v <= vmax
        assert proj.distance <= _brute_force_closest(surface, point) + 1e-9
        # KKT on each smooth piece holding the foot, with that piece's one-sided derivatives.
        assert_optimal_on_each_piece(geom, surface, point, proj, what=f"{name} {point}")
        on_boundary += not (umin < u < umax and vmin < v < vmax)
    assert on_boundary > 0


# ======================================================================================
# Projection across C0 creases: random creased surfaces against OCCT, piece by piece
# ======================================================================================
def crease_cuts(knots, degree):
    """The domain ends and the interior knots of multiplicity >= degree (C0 creases)."""
    values, counts = np.unique(knots[degree + 1:-degree - 1], return_counts=True)
    return [knots[degree], *values[counts >= degree], knots[-degree - 1]]


def creased_bspline(seed):
    """A random (rational or not) B-spline surface with C0 creases, and its OCCT twin.

    Degrees 1..5 each way; one or two creases (multiplicity = degree, the most OCCT
    allows inside) in u, none to two in v, and a smooth knot (multiplicity < degree)
    now and then; a random domain.
    """
    rng = np.random.default_rng(seed)
    degrees = [int(x) for x in rng.integers(1, 6, 2)]
    knots = []
    for k, degree in enumerate(degrees):
        n_creases = int(rng.integers(1, 3)) if k == 0 else int(rng.integers(0, 3))
        fracs = np.sort(rng.choice(np.linspace(0.2, 0.8, 7), n_creases, replace=False))
        interior = [(float(f), degree) for f in fracs]
        if degree > 1 and rng.random() < 0.5:
            interior.append((float(rng.choice([0.1, 0.45, 0.9])), int(rng.integers(1, degree))))
        interior.sort()
        lo = float(rng.uniform(-2.0, 2.0))
        knots.append(full_knots(lo, lo + float(rng.uniform(0.5, 5.0)), degree, interior))
    ku, kv = knots
    pu, pv = degrees
    nu, nv = len(ku) - pu - 1, len(kv) - pv - 1
    cp = control_net(nu, nv, seed)
    weights = rng.uniform(0.5, 2.0, (nu, nv)) if rng.random() < 0.5 else None
    return occ_bspline(cp, ku, kv, pu, pv, weights), S.BSplineSurface(cp, ku, kv, pu, pv, weights)


def _pieces(surface):
    cuts_u = crease_cuts(surface.knots_u, surface.degree_u)
    cuts_v = crease_cuts(surface.knots_v, surface.degree_v)
    return [(a, b, c, d) for a, b in zip(cuts_u, cuts_u[1:]) for c, d in zip(cuts_v, cuts_v[1:])]


def occ_closest_point(geom, surface, point):
    """The closest point by OCCT, knot span by knot span: the nearest of the orthogonal
    projections inside each polynomial cell (GeomAPI_ProjectPointOnSurf on its bounds),
    those on each cell edge (GeomAPI_ProjectPointOnCurve on quarters of the iso-curve
    segment: on a whole one it can miss a minimum) and the cell corners.

    Returns (distance, foot (3,), ambiguous): ambiguous when another foot farther than
    1e-6 is within 1e-7 of the same distance.
    """
    pnt = gp_Pnt(*map(float, point))
    knots_u, knots_v = np.unique(surface.knots_u), np.unique(surface.knots_v)
    feet = [geom.Value(u, v).Coord() for u in knots_u for v in knots_v]
    for a, b in zip(knots_u, knots_u[1:]):
        for c, d in zip(knots_v, knots_v[1:]):
            proj = GeomAPI_ProjectPointOnSurf(pnt, geom, a, b, c, d, 1e-12)
            feet += [proj.Point(k).Coord() for k in range(1, proj.NbPoints() + 1)]
    for isos, knots in (([geom.UIso(u) for u in knots_u], knots_v), ([geom.VIso(v) for v in knots_v], knots_u)):
        quarters = np.unique(np.linspace(knots[:-1], knots[1:], 5))  # each span in four
        for iso in isos:
            feet += [iso.Value(t).Coord() for t in quarters]
            for lo, hi in zip(quarters, quarters[1:]):
                proj = GeomAPI_ProjectPointOnCurve(pnt, iso, lo, hi)
                feet += [proj.Point(k).Coord() for k in range(1, proj.NbPoints() + 1)]
    feet = np.array(feet)
    dist = np.linalg.norm(feet - point, axis=1)
    best = int(np.argmin(dist))
    rivals = (dist <= dist[best] + 1e-7) & (np.linalg.norm(feet - feet[best], axis=1) > 1e-6)
    return float(dist[best]), feet[best], bool(rivals.any())


def assert_closest(geom, surface, point, proj, what=""):
    """The projection is a point of the patch and no farther than OCCT's closest point (to
    TOL), at the same foot when that is unique."""
    umin, umax, vmin, vmax = surface.domain
    assert umin <= proj.uv[0] <= umax and vmin <= proj.uv[1] <= vmax, what
    assert_close(surface.value(proj.uv), proj.point, 1e-14, what=what)
    assert proj.distance == pytest.approx(np.linalg.norm(point - proj.point), abs=1e-14), what
    distance, foot, ambiguous = occ_closest_point(geom, surface, point)
    assert proj.distance <= distance + TOL, f"{what}: {proj.distance} > OCCT's {distance}"
    if not ambiguous and proj.distance >= distance - TOL:
        assert_close(proj.point, foot, what=what)


def assert_optimal_on_each_piece(geom, surface, point, proj, tol=1e-9, what=""):
    """First-order conditions of ½|S(u,v) − X|² at the result on every piece that holds it,
    with that piece's own (one-sided) derivatives from OCCT's LocalD1: zero gradient in a
    parameter inside the piece, and on a piece edge a gradient pointing out of the piece.
    A closest point on a crease is the closest point of both pieces, so both must agree."""
    u, v = proj.uv
    knots_u, knots_v = np.unique(surface.knots_u), np.unique(surface.knots_v)
    holding = 0
    for a, b, c, d in _pieces(surface):
        eps_u, eps_v = 1e-12 * (b - a), 1e-12 * (d - c)
        if not (a - eps_u <= u <= b + eps_u and c - eps_v <= v <= d + eps_v):
            continue
        holding += 1
        p, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
        # LocalD1 takes the span (1-based knot indices k, k + 1) to evaluate the polynomial of.
        span_u = np.clip(np.searchsorted(knots_u, u, side="right"), *np.searchsorted(knots_u, [a, b]) + [1, 0])
        span_v = np.clip(np.searchsorted(knots_v, v, side="right"), *np.searchsorted(knots_v, [c, d]) + [1, 0])
        geom.LocalD1(float(u), float(v), int(span_u), int(span_u) + 1, int(span_v), int(span_v) + 1, p, du, dv)
        diff = np.array(p.Coord()) - point
        assert_close(p.Coord(), proj.point, 1e-12, what=f"{what} foot")
        for name, partial, x, lo, hi, eps in (("u", du, u, a, b, eps_u), ("v", dv, v, c, d, eps_v)):
            partial = np.array(partial.Coord())
            grad = float(diff @ partial)
            bound = tol * np.linalg.norm(partial) * max(1.0, np.linalg.norm(diff))
            where = f"{what}: d/d{name} = {grad:.3e} on piece {(a, b, c, d)} at uv={proj.uv}"
            if x <= lo + eps:
                assert grad >= -bound, where + " points into the piece at its lower edge"
            elif x >= hi - eps:
                assert grad <= bound, where + " points into the piece at its upper edge"
            else:
                assert abs(grad) <= bound, where + " is not zero inside the piece"
    assert holding, f"{what}: uv={proj.uv} lies on no piece"


def crease_probe_points(surface, rng, per_crease=4):
    """Points off the surface near its creases: parameters on a crease or just either side
    of it (1e-4 to 5e-2 of the domain), offset along the normal and sideways."""
    umin, umax, vmin, vmax = surface.domain
    creases = [(0, x) for x in crease_cuts(surface.knots_u, surface.degree_u)[1:-1]] + \
              [(1, x) for x in crease_cuts(surface.knots_v, surface.degree_v)[1:-1]]
    lows, spans = np.array([umin, vmin]), np.array([umax - umin, vmax - vmin])
    for axis, crease in creases:
        for side in rng.choice([0.0, -1e-4, 1e-4, -1e-2, 1e-2, -5e-2, 5e-2], per_crease, replace=False):
            uv = lows + rng.random(2) * spans
            uv[axis] = crease + side * spans[axis]
            nudged = uv.copy()
            nudged[axis] += (1e-9 if side >= 0 else -1e-9) * spans[axis]  # the normal of one side
            normal = surface.normal(nudged)
            yield uv, surface.value(uv) + rng.uniform(-1.5, 1.5) * normal + 0.1 * rng.standard_normal(3)


def sweep_creased_projections(seeds):
    """Project points near the creases of ``creased_bspline(seed)`` for each seed, without
    and with a guess by the crease; the number of points checked."""
    checked = 0
    for seed in seeds:
        geom, surface = creased_bspline(seed)
        rng = np.random.default_rng(1000 + seed)
        for k, (uv, point) in enumerate(crease_probe_points(surface, rng)):
            what = f"seed {seed} point {k} {point.tolist()}"
            proj = surface.project(point)
            assert_optimal_on_each_piece(geom, surface, point, proj, what=what)
            assert_closest(geom, surface, point, proj, what=what)
            # From a guess by the crease: a critical point of the guess's piece.
            local = surface.project(point, guess=uv)
            assert_optimal_on_each_piece(geom, surface, point, local, what=what + " with a guess")
            checked += 1
    return checked


def test_bspline_pieces_are_one_sided_at_a_crease():
    # Split at the crease u = 0.4 only, each piece evaluates its own polynomial there and
    # past it: OCCT's LocalD2 on the piece's span, not the neighbour's.
    geom, surface, _, _ = bspline_pair("deg2x3", True, seed=328)
    left, right = surface._pieces
    assert (left.bounds[1], right.bounds[0]) == (0.4, 0.4)
    knots_v = np.unique(surface.knots_v)
    for u, v in [(0.4, -1.0), (0.4, 0.3), (0.4, 0.75), (0.4, 2.5), (0.41, 1.0), (0.39, 2.0)]:
        span_v = int(np.clip(np.searchsorted(knots_v, v, side="right"), 1, len(knots_v) - 1))
        for piece, span_u in ((left, 1), (right, 2)):
            p, d1u, d1v, d2u, d2v, d2uv = gp_Pnt(), gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec()
            geom.LocalD2(u, v, span_u, span_u + 1, span_v, span_v + 1, p, d1u, d1v, d2u, d2v, d2uv)
            occ = np.array([p.Coord(), d1u.Coord(), d1v.Coord(), d2u.Coord(), d2uv.Coord(), d2v.Coord()])
            assert_close(ours_d2(piece, u, v), occ, what=f"piece {piece.bounds} at {(u, v)}")
    at_crease = (ours_d2(left, 0.4, 0.3), ours_d2(right, 0.4, 0.3))
    assert_close(at_crease[0][0], at_crease[1][0], 1e-14, what="C0")
    assert np.abs(at_crease[0][1] - at_crease[1][1]).max() > 0.1  # a crease: du jumps


def test_projection_near_creases_is_global_and_optimal_on_each_piece():
    # ~7 s.  Before the pieces had one-sided derivatives, seeds 2, 4 and 7 failed here and
    # 28 of the seeds 0-199; with those alone, 4 of the 200 still did: two where L-BFGS-B's
    # unpolished answer won by an ulp, two where no grid start lay in the basin (a short
    # knot span; a narrow one against the patch edge).
    assert sweep_creased_projections(range(8)) >= 60


@pytest.mark.slow
def test_projection_near_creases_wide_sweep():
    assert sweep_creased_projections(range(8, 400)) >= 3000


def test_projection_on_the_surface_that_failed_with_pythonhashseed_6():
    # Before fc66be3 the B-spline cases were seeded with hash(name): with PYTHONHASHSEED=6
    # "deg2x3" (rational) drew seed 328, and the second of its arbitrary points projected
    # to u = 0.3931 beside the crease u = 0.4 with the u-gradient 1e-7: Newton from the grid
    # start on the crease saw the other piece's derivatives and wandered off, and the
    # L-BFGS-B fallback's unpolished answer won by a rounding of the distance.
    geom, surface, us, vs = bspline_pair("deg2x3", True, seed=328)
    net = surface.value(np.stack(np.meshgrid(us, vs), -1).reshape(-1, 2))
    lo, hi = net.min(0) - 1.0, net.max(0) + 1.0
    points = lo + np.random.default_rng(42).random((8, 3)) * (hi - lo)
    assert_close(points[1], (4.786431618745558, -1.4393563650930474, 4.6519341516071915), 1e-15)
    for k, point in enumerate(points):
        proj = surface.project(point)
        assert_optimal_on_each_piece(geom, surface, point, proj, what=f"point {k}")
        assert_closest(geom, surface, point, proj, what=f"point {k}")
    assert surface.project(points[1]).uv[0] == pytest.approx(0.393127341864658, abs=1e-12)


def test_projection_onto_patch_edge_and_corner():
    # A flat bilinear patch [0,1]x[0,1] in z=0: closed-form constrained closest points.
    cp = np.array([[[0, 0, 0], [0, 1, 0]], [[1, 0, 0], [1, 1, 0]]], dtype=float)
    patch = S.bezier_surface(cp)
    cases = [((0.3, 1.7, 0.4), (0.3, 1.0, 0.0)), ((2.0, 0.5, -1.0), (1.0, 0.5, 0.0)),
             ((-1.0, -2.0, 0.5), (0.0, 0.0, 0.0)), ((0.25, 0.75, 3.0), (0.25, 0.75, 0.0))]
    for point, foot in cases:
        for guess in (None, (0.5, 0.5), (0.9, 0.1)):
            proj = patch.project(point, guess=guess)
            assert_close(proj.point, foot, 1e-12, what=f"patch foot of {point} guess={guess}")


def test_bspline_validation_errors():
    cp = control_net(4, 4, 0)
    k = full_knots(0, 1, 3, [])
    with pytest.raises(SurfaceError, match="knots"):
        S.BSplineSurface(cp, k[:-1], k, 3, 3)
    with pytest.raises(SurfaceError, match="non-decreasing"):
        S.BSplineSurface(cp, k[::-1], k, 3, 3)
    with pytest.raises(SurfaceError, match="weights"):
        S.BSplineSurface(cp, k, k, 3, 3, -np.ones((4, 4)))
    with pytest.raises(SurfaceError, match="shape"):
        S.BSplineSurface(cp[..., :2], k, k, 3, 3)
    assert issubclass(SurfaceError, VRFilletError)


def test_contains_uses_domain_box_without_trim():
    _, surface, _, _ = bspline_pair("deg3x3", False)
    assert surface.contains([2.0, 0.5])
    assert surface.contains([4.0, 1.0])
    assert not surface.contains([4.1, 0.5])
    assert not surface.contains([2.0, -0.01])
    sphere = S.Sphere(frame_from_ax3(make_ax3()), 1.0)
    assert sphere.contains([20.0, 0.3])  # periodic in u
    assert not sphere.contains([0.0, 1.6])


# ======================================================================================
# Faces of real CadQuery solids
# ======================================================================================
def _located(solid: cq.Shape) -> cq.Shape:
    """The solid rotated and moved by a location (non-identity TopLoc_Location)."""
    return solid.moved(cq.Location(cq.Vector(3.0, -1.0, 2.0), cq.Vector(1, 2, 3), 37.0))


def _mirrored(solid: cq.Shape) -> cq.Shape:
    return solid.mirror("XZ", (0, 0.5, 0))


def _box_with_hole():
    return cq.Workplane().box(10, 8, 4).faces(">Z").workplane().hole(3.0).val()


def _loft():
    return (cq.Workplane().circle(3.0).workplane(offset=4.0).ellipse(2.0, 1.2)
            .loft(ruled=False).val())


SOLIDS = {
    "box": lambda: _located(cq.Solid.makeBox(3, 4, 5)),
    "box_with_hole": lambda: _located(_box_with_hole()),
    "cylinder": lambda: _located(cq.Solid.makeCylinder(2.0, 5.0, cq.Vector(1, 2, 3), cq.Vector(1, 1, 2))),
    "cylinder_half": lambda: cq.Solid.makeCylinder(2.0, 5.0, cq.Vector(1, 2, 3), cq.Vector(0, 1, 1), 180),
    "cone": lambda: _located(cq.Solid.makeCone(3.0, 1.0, 4.0, cq.Vector(0, 0, 1), cq.Vector(1, 0, 1))),
    "cone_apex": lambda: cq.Solid.makeCone(2.0, 0.0, 3.0),
    "sphere": lambda: _located(cq.Solid.makeSphere(2.5, cq.Vector(1, 1, 1), angleDegrees1=-90)),
    "torus": lambda: _located(cq.Solid.makeTorus(4.0, 1.2, cq.Vector(0, 1, 0), cq.Vector(0, 1, 1))),
    "mirrored_cone": lambda: _mirrored(cq.Solid.makeCone(3.0, 1.0, 4.0, cq.Vector(0, 0, 1), cq.Vector(1, 0, 1))),
    "mirrored_torus": lambda: _mirrored(cq.Solid.makeTorus(4.0, 1.2, cq.Vector(0, 1, 0), cq.Vector(0, 1, 1))),
    "mirrored_hole": lambda: _mirrored(_box_with_hole()),
    "loft": lambda: _located(_loft()),
}


@pytest.fixture(scope="module")
def solids():
    return {name: make() for name, make in SOLIDS.items()}


def interior_uvs(face_surface, topo_face, n=7):
    """Parameter pairs strictly inside the trimmed face (by OCCT's classifier)."""
    umin, umax, vmin, vmax = BRepTools.UVBounds_s(topo_face)
    out = []
    for fu in np.linspace(0.07, 0.93, n):
        for fv in np.linspace(0.09, 0.91, n - 1):
            u, v = umin + fu * (umax - umin), vmin + fv * (vmax - vmin)
            if face_surface.contains([u, v]):
                out.append((u, v))
    return out


def _classify(solid, point):
    cls = BRepClass3d_SolidClassifier(solid.wrapped, gp_Pnt(*map(float, point)), 1e-9)
    return cls.State()


@pytest.mark.parametrize("name", sorted(SOLIDS))
def test_faces_match_brep_adaptor_and_point_outward(solids, name):
    solid = solids[name]
    assert solid.isValid()
    kinds = set()
    n_reversed = 0
    for face in solid.Faces():
        topo = face.wrapped
        surface = S.from_face(face)
        kinds.add(type(surface).__name__)
        adaptor = BRepAdaptor_Surface(topo, True)
        gprop = BRepGProp_Face(topo)
        reversed_face = topo.Orientation() == TopAbs_Orientation.TopAbs_REVERSED
        n_reversed += reversed_face
        assert surface.sense == (-1 if reversed_face else 1)
        uvs = interior_uvs(surface, topo)
        assert uvs, f"{name}: no interior sample on a {adaptor.GetType()} face"
        exact = S.from_face(face, exact_occt=True)
        assert isinstance(exact, OCCTSurface)
        for u, v in uvs:
            ref = occ_d2(adaptor, u, v)
            assert_close(ours_d2(surface, u, v), ref, what=f"{name} {type(surface).__name__} D2 at {(u, v)}")
            assert_close(ours_d2(exact, u, v), ref, 1e-15, what=f"{name} exact_occt D2")
            normal = surface.normal([u, v])
            p, nv = gp_Pnt(), gp_Vec()
            gprop.Normal(u, v, p, nv)
            n_ref = np.array(nv.Coord()) / nv.Magnitude()
            assert_close(normal, n_ref, what=f"{name} oriented normal vs BRepGProp_Face")
            assert_close(exact.normal([u, v]), n_ref, what=f"{name} exact_occt normal")
            point = ref[0]
            assert _classify(solid, point + 1e-3 * normal) == TopAbs_State.TopAbs_OUT, f"{name}: normal points in"
            assert _classify(solid, point - 1e-3 * normal) == TopAbs_State.TopAbs_IN, f"{name}: normal points out"
    if name.startswith("mirrored") or name in ("box_with_hole", "box"):
        assert n_reversed > 0, f"{name} was meant to exercise REVERSED faces"
    if name == "loft":
        assert "OCCTSurface" in kinds


def test_from_face_routes_analytic_kinds(solids):
    expect = {"box": {"Plane"}, "cylinder": {"Plane", "Cylinder"}, "cone": {"Plane", "Cone"},
              "sphere": {"Sphere"}, "torus": {"Torus"}, "box_with_hole": {"Plane", "Cylinder"},
              "mirrored_torus": {"Torus"}}
    for name, kinds in expect.items():
        got = {type(S.from_face(f)).__name__ for f in solids[name].Faces()}
        assert got == kinds, name


def test_indirect_frames_occur_and_are_handled(solids):
    # The mirror copies geometry with a negative transform: left-handed gp_Ax3 frames.
    indirect = 0
    for name in ("mirrored_cone", "mirrored_torus", "mirrored_hole"):
        for face in solids[name].Faces():
            surface = S.from_face(face)
            if hasattr(surface, "frame"):
                f = surface.frame
                indirect += np.dot(np.cross(f.x_dir, f.y_dir), f.z_dir) < 0
    assert indirect > 0


def test_face_projection_matches_occt(solids):
    from OCP.BRep import BRep_Tool

    for name in ("cylinder", "cone", "sphere", "torus", "loft", "mirrored_cone"):
        for face in solids[name].Faces():
            surface = S.from_face(face)
            geom = BRep_Tool.Surface_s(face.wrapped)
            bounds = BRepTools.UVBounds_s(face.wrapped)
            for u, v in interior_uvs(surface, face.wrapped, n=4)[::3]:
                point = surface.value([u, v]) + 0.05 * surface.normal([u, v])
                _, foot_occ, dist_occ = occ_project(geom, point, bounds)
                for guess in (None, (u + 0.01, v + 0.01)):
                    proj = surface.project(point, guess=guess)
                    assert_close(proj.point, foot_occ, what=f"{name} face projection guess={guess}")
                    assert proj.distance == pytest.approx(dist_occ, abs=TOL)
                    assert proj.distance == pytest.approx(0.05, abs=1e-9)


def test_contains_face_with_hole():
    solid = cq.Workplane().box(10, 8, 4).faces(">Z").workplane().hole(3.0).val()
    top = solid.faces(">Z")
    surface = S.from_face(top)
    assert isinstance(surface, S.Plane)

    def uv_of(xyz):
        proj = surface.project(xyz)
        assert proj.distance < 1e-12
        return proj.uv

    assert not surface.contains(uv_of((0.0, 0.0, 2.0)))  # hole centre
    assert not surface.contains(uv_of((1.2, 0.5, 2.0)))  # inside the hole, off centre
    assert surface.contains(uv_of((1.7, 0.0, 2.0)))  # just outside the hole
    assert surface.contains(uv_of((4.5, 3.5, 2.0)))  # near a corner
    assert not surface.contains(uv_of((5.5, 0.0, 2.0)))  # beyond the box
    assert not surface.contains(uv_of((0.0, 4.2, 2.0)))
    # The hole's wall is a REVERSED cylinder whose normal points towards the axis.
    wall = [f for f in solid.Faces() if f.geomType() == "CYLINDER"][0]
    assert wall.wrapped.Orientation() == TopAbs_Orientation.TopAbs_REVERSED
    wall_s = S.from_face(wall)
    proj = wall_s.project((1.5, 0.0, 0.0))
    n = wall_s.normal(proj.uv)
    assert_close(n, (-1.0, 0.0, 0.0), 1e-12, what="hole wall normal")
    # The wall spans z in [-2, 2]: parameters past its ends are outside the face.
    assert wall_s.contains(proj.uv)
    assert not wall_s.contains(wall_s.project((1.5, 0.0, 2.5), guess=proj.uv).uv)


def test_contains_partial_cylinder_and_periodic_unwrapping():
    solid = cq.Solid.makeCylinder(2.0, 5.0, angleDegrees=180)
    side = [f for f in solid.Faces() if f.geomType() == "CYLINDER"][0]
    surface = S.from_face(side)
    umin, umax, vmin, vmax = BRepTools.UVBounds_s(side.wrapped)
    assert (umin, umax) == pytest.approx((0.0, math.pi))
    assert surface.contains([0.5 * math.pi, 2.5])
    assert not surface.contains([1.5 * math.pi, 2.5])
    assert not surface.contains([0.5 * math.pi, 5.5])
    # The face's 2-D classifier is periodic-aware: an unwrapped angle is the same point.
    assert surface.contains([0.5 * math.pi + 2 * math.pi, 2.5])
    assert not surface.contains([1.5 * math.pi - 2 * math.pi * 2, 2.5])


@pytest.mark.parametrize("exact_occt", [False, True])
@pytest.mark.parametrize("name", ["cylinder", "torus"])
def test_projection_unwraps_periodic_angle_near_guess(name, exact_occt):
    if name == "cylinder":
        solid = cq.Solid.makeCylinder(2.0, 5.0)
        face = [f for f in solid.Faces() if f.geomType() == "CYLINDER"][0]
        v = 2.0
    else:
        solid = cq.Solid.makeTorus(4.0, 1.0)
        face = solid.Faces()[0]
        v = 0.4
    surface = S.from_face(face, exact_occt=exact_occt)
    assert surface.periods[0] == pytest.approx(2 * math.pi)
    point = surface.value([0.1, v]) + 0.02 * surface.normal([0.1, v])
    for turns in (1, 2, -1):
        guess = (2 * math.pi * turns + 0.05, v + 0.03)
        proj = surface.project(point, guess=guess)
        assert proj.uv[0] == pytest.approx(2 * math.pi * turns + 0.1, abs=1e-9)
        assert proj.uv[1] == pytest.approx(v, abs=1e-9)
        assert proj.distance == pytest.approx(0.02, abs=1e-12)


# ======================================================================================
# Input types and the two CAD front ends in one process
# ======================================================================================
def test_from_face_accepts_cq_build123d_and_topods_faces():
    import build123d as bd

    cq_face = cq.Workplane().box(2, 3, 4).faces(">Z").val()
    bd_face = bd.Box(2, 3, 4).faces().sort_by(bd.Axis.Z)[-1]
    topo = cq_face.wrapped
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS_Shape

    explorer = TopExp_Explorer(cq_face.wrapped, TopAbs_FACE)
    generic = explorer.Current()  # the face typed as a generic TopoDS_Shape
    assert type(generic) is TopoDS_Shape
    results = [S.from_face(x) for x in (cq_face, bd_face, topo, generic, bd.Face(topo))]
    for surface in results:
        proj = surface.project((0.3, -0.4, 7.0))
        assert_close(proj.point, (0.3, -0.4, 2.0), 1e-12, what="top face foot")
        assert_close(surface.normal(proj.uv), (0, 0, 1), 1e-12, what="top face normal")
        assert surface.contains(proj.uv)
        assert not surface.contains(surface.project((1.1, 0.0, 2.0)).uv)
    with pytest.raises(SurfaceError):
        S.from_face(cq.Workplane().box(1, 1, 1).edges().val())
    with pytest.raises(SurfaceError):
        S.from_face("not a face")
    with pytest.raises(SurfaceError):
        S.from_face(TopoDS_Shape())


def test_build123d_solid_faces_point_outward():
    import build123d as bd

    part = bd.Cylinder(2.0, 3.0) - bd.Box(1.0, 1.0, 5.0)
    for face in part.faces():
        surface = S.from_face(face)
        uvs = interior_uvs(surface, face.wrapped, n=5)
        u, v = uvs[len(uvs) // 2]
        p = surface.value([u, v])
        n = surface.normal([u, v])
        state = BRepClass3d_SolidClassifier(part.wrapped, gp_Pnt(*(p + 1e-3 * n)), 1e-9).State()
        assert state == TopAbs_State.TopAbs_OUT


def test_cadquery_and_build123d_import_together_in_a_fresh_process():
    code = (
        "import cadquery as cq, build123d as bd, cq_vrfillet as vr\n"
        "import OCP\n"
        "b = bd.Box(1, 2, 3); w = cq.Workplane().box(1, 2, 3)\n"
        "assert abs(b.volume - w.val().Volume()) < 1e-9\n"
        "s = vr.surfaces.from_face(bd.Face(w.faces('>Z').val().wrapped))\n"
        "print(type(s).__name__)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "Plane"


@pytest.mark.parametrize("extend", [False, True], ids=["in the domain", "extended"])
def test_batched_projection_onto_a_bezier_face_is_the_one_at_a_time_projection(extend):
    """``OCCTSurface.project_points`` on a face with polynomial patches (the Fig. 11
    patches, as OCCT faces of a real solid) runs Newton for all points at once and
    :meth:`project` for those it leaves (iterates that leave the domain, when not
    ``extend``): its feet are the one-at-a-time projections' to 1e-10, true critical
    points of the distance, and the batch leaves only the points near the boundary."""
    import sys
    from pathlib import Path

    from cq_vrfillet.surfaces.base import newton_project_batch
    from cq_vrfillet.surfaces.occt import from_face

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
    import fig11_bezier

    part = fig11_bezier.build_part().val()
    faces = [f for f in part.Faces() if f.geomType() == "BEZIER"]
    assert len(faces) == 2
    rng = np.random.default_rng(7)
    for face in faces:
        surface = from_face(face)
        assert surface.patches is not None
        umin, umax, vmin, vmax = surface.domain
        # 300 points up to 0.3 off the face, above parameters that run 5 % past its sides
        uv = np.column_stack([rng.uniform(umin - 0.05 * (umax - umin), umax + 0.05 * (umax - umin), 300),
                              rng.uniform(vmin - 0.05 * (vmax - vmin), vmax + 0.05 * (vmax - vmin), 300)])
        d = surface.derivatives(uv)
        normal = np.cross(d.du, d.dv)
        points = d.point + rng.uniform(-0.3, 0.3, (300, 1)) * normal / np.linalg.norm(normal, axis=1, keepdims=True)
        guesses = uv + rng.normal(0.0, 0.01, uv.shape) * np.array([umax - umin, vmax - vmin])
        if not extend:
            guesses = np.clip(guesses, [umin, vmin], [umax, vmax])
        batched = surface.project_points(points, guesses, extend=extend)
        one_by_one = np.array([surface.project(p, g, extend=extend).uv for p, g in zip(points, guesses)])
        assert np.abs(surface.value(batched) - surface.value(one_by_one)).max() < 1e-10
        _, done = newton_project_batch(surface, points, guesses, extend)
        inside = np.all((uv > [umin + 0.1 * (umax - umin), vmin + 0.1 * (vmax - vmin)])
                        & (uv < [umax - 0.1 * (umax - umin), vmax - 0.1 * (vmax - vmin)]), axis=1)
        assert done[inside].all() and (done.all() if extend else not done.all())
        feet = surface.derivatives(batched[done])
        offsets = points[done] - feet.point
        assert np.abs(np.einsum("ij,ij->i", offsets, feet.du)).max() < 1e-9
        assert np.abs(np.einsum("ij,ij->i", offsets, feet.dv)).max() < 1e-9
