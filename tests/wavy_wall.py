"""A wall whose cross section is a wave: a B-spline only C2 at its knots, as a numpy
surface pair and as an OCCT solid.

Where a foot of the rolling ball crosses one of the wall's knot lines the ball's
centre, an offset of the wall, is only C1: the case the fit's knots at the crossings
are for (see :func:`cq_vrfillet.fit.knot_lines`).
"""

from __future__ import annotations

import math

import numpy as np

from cq_vrfillet import surfaces

WAVE, AMP, WIDTH, HEIGHT = 10.0, 1.0, 6.0, 4.0


def wave_points(periods: int, per_wave: int = 16) -> np.ndarray:
    """Samples (x, A sin(2π x / W), 0) of the wave, shape (per_wave · periods + 1, 3)."""
    x = np.linspace(0.0, WAVE * periods, per_wave * periods + 1)
    return np.column_stack([x, AMP * np.sin(2.0 * math.pi * x / WAVE), np.zeros_like(x)])


def numpy_wavy_corner(periods: int = 1, tilt: float = 0.0):
    """A wavy wall standing on a floor, both numpy evaluators: (floor, wall, start point).

    The wall is the cubic interpolant (simple knots, so C2 and no more) of the wave,
    extruded from z = −1 to z = 3; its u is x.  The floor is the plane z = 0 turned by
    ``tilt`` (radians) about the x axis, so that the angle between the two normals, and
    with it a variable radius, changes along the wave.  Both normals point into the
    concave corner on the +y side of the wall, where the ball rolls.
    """
    from scipy.interpolate import make_interp_spline

    from conftest import intersection_point

    points = wave_points(periods)
    spline = make_interp_spline(points[:, 0], points[:, :2], k=3)  # u = x: x(u) is exact
    c = np.asarray(spline.c)
    rows = [np.column_stack([c, np.full(len(c), z)]) for z in (-1.0, 3.0)]
    wall = surfaces.BSplineSurface(np.stack(rows, axis=1), spline.t, np.array([0.0, 0.0, 1.0, 1.0]), 3, 1,
                                   sense=-1)
    normal = (0.0, -math.sin(tilt), math.cos(tilt))
    length = WAVE * periods
    floor = surfaces.Plane.through((0.0, 0.0, 0.0), normal, bounds=(-5.0, length + 5.0, -20.0, 20.0))
    start = intersection_point(floor, wall, (0.5 * length + 0.1, 0.0, 0.0))
    return floor, wall, start


def numpy_wavy_floor_and_cylinder(radius: float = 3.0, wave: float = 4.0, amp: float = 0.3):
    """A cylinder standing on a wavy floor, numpy evaluators: (floor, cylinder, start point).

    The floor z = amp · sin(2π x / wave) is a cubic interpolant in x (C2 at its knots),
    linear in y; the ball rolls around the cylinder in the concave corner outside both
    (normals up and outward), a closed spine whose foot on the floor crosses the floor's
    knot lines on the way round and whose foot on the cylinder gains one turn.
    """
    from scipy.interpolate import make_interp_spline

    from conftest import intersection_point

    x = np.linspace(-2.0 * wave, 2.0 * wave, 33)
    spline = make_interp_spline(x, np.column_stack([x, amp * np.sin(2.0 * math.pi * x / wave)]), k=3)
    c = np.asarray(spline.c)
    rows = [np.column_stack([c[:, 0], np.full(len(c), y), c[:, 1]]) for y in (-2.0 * wave, 2.0 * wave)]
    floor = surfaces.BSplineSurface(np.stack(rows, axis=1), spline.t, np.array([0.0, 0.0, 1.0, 1.0]), 3, 1)
    cylinder = surfaces.Cylinder(surfaces.Frame.make((0, 0, -5), (0, 0, 1)), radius, bounds=(0, 2 * math.pi, 0, 10))
    start = intersection_point(floor, cylinder, (radius, 0.0, 0.0))
    return floor, cylinder, start


def occt_wavy_wall(periods: int = 2, degree: int = 5):
    """A solid block whose +y side is the wave extruded along z (``GeomAPI_PointsToBSpline``
    of the samples, C2 at its knots: multiplicity degree − 2), and its top edge along the
    wave: (solid as a cq.Solid, that edge as a cq.Edge)."""
    import cadquery as cq
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    from OCP.GeomAbs import GeomAbs_Shape
    from OCP.GeomAPI import GeomAPI_PointsToBSpline
    from OCP.TColgp import TColgp_Array1OfPnt
    from OCP.gp import gp_Pnt

    points = wave_points(periods)
    array = TColgp_Array1OfPnt(1, len(points))
    for i, p in enumerate(points):
        array.SetValue(i + 1, gp_Pnt(*p.tolist()))
    curve = GeomAPI_PointsToBSpline(array, degree, degree, GeomAbs_Shape.GeomAbs_C2, 1e-7).Curve()
    wave = cq.Edge(BRepBuilderAPI_MakeEdge(curve).Edge())
    length = WAVE * periods
    corner_a, corner_b = cq.Vector(length, -WIDTH, 0), cq.Vector(0, -WIDTH, 0)
    outline = cq.Wire.assembleEdges([wave, cq.Edge.makeLine(wave.endPoint(), corner_a),
                                     cq.Edge.makeLine(corner_a, corner_b),
                                     cq.Edge.makeLine(corner_b, wave.startPoint())])
    solid = cq.Solid.extrudeLinear(cq.Face.makeFromWires(outline), cq.Vector(0, 0, HEIGHT))
    top = [e for e in solid.Edges() if e.geomType() == "BSPLINE" and abs(e.Center().z - HEIGHT) < 1e-6]
    return solid, top[0]
