"""The sampled bounds of cq_vrfillet.apart against OCCT's exact distance, on a tube's faces."""

from __future__ import annotations

import math

import cadquery as cq
import pytest
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
from OCP.GeomConvert import GeomConvert
from OCP.Geom import Geom_Circle
from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

from cq_vrfillet.apart import certainly_apart, curve_samples, gap
from cq_vrfillet.topology import distance

TOL = 1e-7


def _tube_face(which: str):
    """The tube's top annulus, or its outer cylinder."""
    tube = cq.Workplane().circle(10).circle(7).extrude(20)
    if which == "top":
        return tube.faces(">Z").val().wrapped
    return max(tube.faces("%CYLINDER").vals(), key=lambda f: f.BoundingBox().xmax).wrapped


def _circle(radius: float, z: float, spline: bool):
    circle = Geom_Circle(gp_Ax2(gp_Pnt(0.3, -0.2, z) if radius < 0 else gp_Pnt(0, 0, z), gp_Dir(0, 0, 1)), abs(radius))
    if not spline:
        return BRepBuilderAPI_MakeEdge(circle).Edge()
    return BRepBuilderAPI_MakeEdge(GeomConvert.CurveToBSplineCurve_s(circle)).Edge()


# (face, circle radius (< 0: off the axis), height, shown apart): inside the annulus, on
# its rims, in its hole, outside it, above it; inside, on and outside the outer cylinder
CASES = [
    ("top", 8.5, 20.0, False), ("top", 10.0, 20.0, False), ("top", 7.0, 20.0, False),
    ("top", 5.0, 20.0, True), ("top", 12.0, 20.0, True), ("top", 8.5, 20.5, True), ("top", -6.0, 20.0, True),
    ("outer", 7.5, 10.0, True), ("outer", 10.0, 10.0, False), ("outer", 10.0, 25.0, False),
    ("outer", 11.0, 10.0, True),
]


@pytest.mark.parametrize("spline", [False, True], ids=["circle", "bspline"])
@pytest.mark.parametrize("which, radius, z, shown", CASES)
def test_a_curve_shown_apart_is_farther_than_tol_by_occts_distance(which, radius, z, shown, spline):
    """Each curve shown apart is farther than tol from the face by OCCT's exact
    distance, and the curves that lie clear of the face by a wide margin are shown
    apart: in the annulus's hole, outside it, half a unit above it, inside the cylinder.
    A curve on the face, on its boundary, or on its surface beyond it (a circle of the
    outer cylinder above the tube's top, 5 away) is not shown apart: the exact distance
    decides those."""
    face = _tube_face(which)
    edge = _circle(radius, z, spline)
    apart = certainly_apart(face, edge, TOL)
    exact = distance(face, edge)
    assert apart == shown
    if apart:
        assert exact > TOL


def test_a_curves_samples_lie_on_it_and_their_gap_covers_it():
    """The samples of a B-spline circle lie on the circle, and every point of the circle
    (4096 of them) lies within the reported gap of a sample."""
    edge = _circle(7.5, 0.0, True)
    points = curve_samples(edge)
    radii = (points[:, 0] ** 2 + points[:, 1] ** 2) ** 0.5
    assert abs(radii - 7.5).max() < 1e-9
    dense = [(7.5 * math.cos(a), 7.5 * math.sin(a), 0.0) for a in (2 * math.pi * k / 4096 for k in range(4096))]
    worst = max(min(math.dist(p, q) for q in points) for p in dense)
    assert worst <= gap(points)


@pytest.mark.parametrize("major, minor", [(6.0, 2.0), (1.0, 3.0)], ids=["ring-torus", "spindle-torus"])
def test_a_tori_bound_is_below_occts_distance(major, minor):
    """On a torus face, ring or spindle (whose meridian circle reaches past the axis), a
    circle about the axis at several radii and heights: shown apart only where OCCT's
    exact distance is over tol, and shown apart where it is clearly so."""
    torus = cq.Solid.makeTorus(major, minor).Faces()[0].wrapped
    shown = 0
    for radius in (0.5, 2.0, 4.0, 9.0, 12.0):
        for z in (-4.0, 0.0, 1.0, 5.0):
            edge = _circle(radius, z, True)
            if certainly_apart(torus, edge, TOL):
                assert distance(torus, edge) > TOL
                shown += 1
    assert shown >= 8
