"""Polynomial patches of B-spline faces against OCCT's own evaluation.

``from_face`` evaluates batches of points on a B-spline or Bézier face through the
surface's power-basis patches (numpy) and single points through OCCT; both must give
the same surface, at the raw OCCT parameters, on rational and polynomial surfaces,
across knots of every multiplicity, and beyond one period of a periodic surface.
"""

from __future__ import annotations

import numpy as np
import pytest

import cadquery as cq
from OCP.BRep import BRep_Tool
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_NurbsConvert
from OCP.Geom import Geom_BezierSurface
from OCP.TColgp import TColgp_Array2OfPnt
from OCP.gp import gp_Pnt

from cq_vrfillet.surfaces.occt import from_face
from cq_vrfillet.surfaces.patches import PolynomialPatches
from test_surfaces import control_net, full_knots, occ_bspline

REL = 1e-11


def _face(geometry, bounds):
    return BRepBuilderAPI_MakeFace(geometry, *bounds, 1e-7).Face()


def _spline_face(degree_u, degree_v, interior_u, interior_v, rational, seed):
    ku = full_knots(0.0, 2.0, degree_u, interior_u)
    kv = full_knots(-1.0, 1.5, degree_v, interior_v)
    nu, nv = len(ku) - degree_u - 1, len(kv) - degree_v - 1
    cp = control_net(nu, nv, seed)
    weights = np.random.default_rng(seed).uniform(0.5, 2.0, (nu, nv)) if rational else None
    return _face(occ_bspline(cp, ku, kv, degree_u, degree_v, weights), (0.0, 2.0, -1.0, 1.5)), ku, kv


def _bezier_face():
    cp = control_net(4, 4, 7)
    poles = TColgp_Array2OfPnt(1, 4, 1, 4)
    for i in range(4):
        for j in range(4):
            poles.SetValue(i + 1, j + 1, gp_Pnt(*cp[i, j]))
    return _face(Geom_BezierSurface(poles), (0.0, 1.0, 0.0, 1.0))


def _assert_same(batched, pointwise, scale):
    for name, a, b in zip(("S", "Su", "Sv", "Suu", "Suv", "Svv"), batched, pointwise):
        size = max(1.0, float(np.abs(b).max()))
        assert np.abs(a - b).max() <= REL * size * scale, name


def _pointwise(exact, uv):
    rows = [exact.derivatives(p) for p in uv]
    return [np.array([r[k] for r in rows]) for k in range(6)]


@pytest.mark.parametrize("degrees, interior_u, interior_v, rational", [
    ((3, 3), [(0.3, 1), (0.6, 2)], [(0.5, 1)], False),
    ((2, 3), [(0.4, 2)], [(0.5, 3), (0.7, 1)], True),   # C0 in v at 0.5
    ((5, 4), [(0.35, 3), (0.7, 1)], [(0.5, 2)], True),
    ((7, 1), [(0.2, 1), (0.5, 1), (0.8, 1)], [], False),
], ids=["bicubic", "rational-C0", "quintic-rational", "degree7x1"])
def test_batched_evaluation_equals_occt(degrees, interior_u, interior_v, rational):
    """At random parameters and at every knot (both coordinates), the batch through the
    patches equals OCCT's point-by-point evaluation: point and partials to 1e-11 relative."""
    face, ku, kv = _spline_face(*degrees, interior_u, interior_v, rational, seed=sum(degrees))
    fast, exact = from_face(face), from_face(face, exact_occt=True)
    assert fast.patches is not None and exact.patches is None
    rng = np.random.default_rng(3)
    uv = np.column_stack([rng.uniform(0.0, 2.0, 200), rng.uniform(-1.0, 1.5, 200)])
    knots = np.array(np.meshgrid(np.unique(ku), np.unique(kv))).reshape(2, -1).T
    uv = np.vstack([uv, knots])
    _assert_same(fast.derivatives(uv), _pointwise(exact, uv), 1.0)


def test_bezier_face_and_its_extension():
    """A Bézier face converts to one patch; beyond its domain the patch's polynomial is
    the surface's natural extension, as OCCT's own evaluation continues it."""
    face = _bezier_face()
    fast, exact = from_face(face), from_face(face, exact_occt=True)
    assert fast.patches.surface.patch_count == (1, 1)
    uv = np.random.default_rng(5).uniform(-0.2, 1.2, (50, 2))
    _assert_same(fast.derivatives(uv), _pointwise(exact, uv), 10.0)


def test_periodic_face_wraps_parameters():
    """A periodic B-spline (a cylinder's lateral face through NurbsConvert) evaluates a
    parameter one period on, or one before, to the same point as OCCT does."""
    converted = BRepBuilderAPI_NurbsConvert(cq.Solid.makeCylinder(2.0, 5.0).wrapped, True).Shape()
    face = next(f.wrapped for f in cq.Shape.cast(converted).Faces()
                if BRep_Tool.Surface_s(f.wrapped).IsUPeriodic())
    fast, exact = from_face(face), from_face(face, exact_occt=True)
    assert fast.patches is not None and fast.patches.period_u is not None
    period = fast.patches.period_u
    rng = np.random.default_rng(11)
    uv = np.column_stack([rng.uniform(-period, 2.0 * period, 100), rng.uniform(0.0, 5.0, 100)])
    _assert_same(fast.derivatives(uv), _pointwise(exact, uv), 1.0)


def test_forced_patch_gives_one_sided_derivatives_at_a_crease():
    """At a C0 knot the left patch's derivative is the limit from the left: forcing the
    span reproduces a finite-difference slope taken inside that patch."""
    ku = full_knots(0.0, 1.0, 2, [(0.5, 2)])
    kv = full_knots(0.0, 1.0, 2, [])
    cp = control_net(len(ku) - 3, len(kv) - 3, 2)
    patches = PolynomialPatches(cp, ku, kv, 2, 2)
    i_right, _ = patches.span_of([0.5], [0.3])
    left = patches.derivatives([0.5], [0.3], span_u=i_right - 1)[1][0]
    right = patches.derivatives([0.5], [0.3], span_u=i_right)[1][0]
    h = 1e-6
    slope_left = (patches.derivatives([0.5], [0.3], span_u=i_right - 1)[0][0]
                  - patches.derivatives([0.5 - h], [0.3])[0][0]) / h
    slope_right = (patches.derivatives([0.5 + h], [0.3])[0][0] - patches.derivatives([0.5], [0.3])[0][0]) / h
    assert np.linalg.norm(left - slope_left) < 1e-4 * np.linalg.norm(left)
    assert np.linalg.norm(right - slope_right) < 1e-4 * np.linalg.norm(right)
    assert np.linalg.norm(left - right) > 1e-2 * np.linalg.norm(left)  # a real crease


def test_extruded_spline_face_evaluates_through_patches():
    """A B-spline curve extruded (a wall of ``tests/wavy_wall.py``) converts to a B-spline
    surface of degree 1 along the extrusion: batches through its patches equal OCCT's
    evaluation, inside the face and a little beyond it."""
    from wavy_wall import occt_wavy_wall

    solid, _ = occt_wavy_wall(periods=1, degree=5)
    face = next(f.wrapped for f in solid.Faces() if f.geomType() == "EXTRUSION")
    fast, exact = from_face(face), from_face(face, exact_occt=True)
    assert fast.patches is not None
    u0, u1, v0, v1 = fast.domain
    rng = np.random.default_rng(13)
    uv = np.column_stack([rng.uniform(u0, u1, 100), rng.uniform(v0 - 0.5, v1 + 0.5, 100)])
    _assert_same(fast.derivatives(uv), _pointwise(exact, uv), 10.0)
