"""A ball of constant radius between a plane and an oblique cylinder: exact curves, no fit.

Its centre runs on the ellipse where the plane moved by r meets the coaxial cylinder of
radius R ± r (:mod:`cq_vrfillet.elliptic`).  The tests build the ellipse from the
surfaces alone and check the marched spine against it, the curves' feet against the
ball's radius and the faces' normals, the blend's points against the ball, the result
against the general path (march, fit, sweep), and that a law of θ, whose radius
changes around the cylinder, is left to the fit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import cadquery as cq
import cq_vrfillet as vr
from cq_vrfillet import fillet as fillet_module
from cq_vrfillet import laws
from cq_vrfillet.check import blend_faces, continuity, law_residuals
from cq_vrfillet.edges import edge_surfaces
from cq_vrfillet.elliptic import EllipseCurves
from cq_vrfillet.march import march_spine
from cq_vrfillet.topology import volume
from test_fillet import ANGLE, GAP, cylinder_on_plate_ring


def _plate(tilt: float):
    return cq.Workplane().box(40, 40, 4).translate((0, 0, -2)).rotate((0, 0, 0), (0, 1, 0), tilt)


def hole_through_plate():
    """A hole of radius 2.5 drilled upright through a plate sloping at 40°: its top rim
    (convex) is an ellipse."""
    part = _plate(40.0).cut(cq.Workplane().circle(2.5).extrude(40).translate((0, 0, -20)))
    top = max(part.edges("%ELLIPSE").vals(), key=lambda e: e.Center().z)
    return part.newObject([top])


def half_boss_on_plate():
    """Half a cylinder (radius 3, its flat side through the axis) standing on a plate
    sloping at 30°: the elliptic arc at its foot is an open chain, its ends on the flat."""
    half = cq.Workplane().circle(3).extrude(20).translate((0, 0, -10)).intersect(
        cq.Workplane().box(10, 10, 40).translate((5, 0, 0)))
    part = _plate(30.0).union(half)
    arcs = [e for e in part.edges("%ELLIPSE").vals() if abs(e.Center().z) < 3.0 and e.Center().x > 0.0]
    return part.newObject(arcs)


#: name: (selection, convex, cylinder radius, tilt of the plate in degrees, ball radius)
PARTS = {
    "boss on a 30° plate": (cylinder_on_plate_ring, False, 3.0, 30.0, 1.0),
    "hole through a 40° plate": (hole_through_plate, True, 2.5, 40.0, 0.6),
    "half boss on a 30° plate": (half_boss_on_plate, False, 3.0, 30.0, 0.8),
}


def _filleted(name: str, law, **kwargs):
    make, convex, *_ = PARTS[name]
    selection = make()
    solid = selection.findSolid()
    records = []
    result = cq.Shape.cast(vr.vr_fillet(solid, selection.vals(), law, records=records, **kwargs))
    return selection, result, records, convex


def _fit_only(monkeypatch):
    """The general path: the spine marched, the curves fitted."""
    monkeypatch.setattr(fillet_module, "ellipse_curves", lambda *args: None)
    monkeypatch.setattr(fillet_module, "ellipse_spine", lambda *args, **kwargs: None)


def _plane_and_cylinder(curves: EllipseCurves):
    return (curves.P, curves.Q) if not hasattr(curves.P, "radius") else (curves.Q, curves.P)


@pytest.mark.parametrize("name", list(PARTS))
def test_the_ellipse_is_the_offset_surfaces_meeting(name):
    """The curves' semi-axes are R + r and (R + r) / cos(tilt); at 400 points the centre
    lies r from the base plane and R + r from the cylinder's axis (within 1e-11); a closed
    spine is the ellipse's (no march), and each sample of the march, run on its own, is
    the curves' centre at its own angle within 1e-9; and
    the ball touches both faces at its feet: |S − foot| = r within 1e-11, S − foot along
    the face's normal within 1e-9 rad, the foot's angle on the cylinder linear in β."""
    _, convex, R, tilt, r = PARTS[name]
    selection, result, records, _ = _filleted(name, laws.constant(r))
    (record,) = records
    curves = record.fit
    assert isinstance(curves, EllipseCurves)
    closed = name != "half boss on a 30° plate"
    assert curves.closed == closed
    # the ball at a boss's foot lies outside the cylinder, and at a hole's rim in the
    # material around the hole: R + r from the axis either way
    assert curves.b == pytest.approx(R + r, abs=1e-9)
    assert curves.a == pytest.approx((R + r) / math.cos(math.radians(tilt)), abs=1e-9)
    plane, cylinder = _plane_and_cylinder(curves)
    beta = np.linspace(0.0, 1.0, 400, endpoint=not closed)
    centres = curves.centre(beta)
    heights = (centres - plane.frame.origin) @ plane.frame.z_dir
    offsets = centres - cylinder.frame.origin
    radial = offsets - np.outer(offsets @ cylinder.frame.z_dir, cylinder.frame.z_dir)
    assert float(np.abs(np.abs(heights) - r).max()) <= 1e-11
    assert float(np.abs(np.linalg.norm(radial, axis=1) - (R + r)).max()) <= 1e-11
    assert record.spine.method == ("ellipse" if closed else "march")
    # the march's samples, an independent method, lie on the curves at their own angles
    setup = edge_surfaces(selection.findSolid().wrapped, selection.vals()[0].wrapped)
    marched = march_spine(setup.P, setup.Q, laws.constant(r), selection.vals()[0].wrapped,
                          max_turn=fillet_module.MARCH_TURN, margin=r)
    local = marched.points - curves.middle
    phi = np.arctan2((local @ curves.minor) / curves.b, (local @ curves.major) / curves.a)
    turned = curves.turn * (phi - curves.start)
    turned = np.mod(turned + math.pi, 2.0 * math.pi) - math.pi
    if closed:
        turned = np.mod(turned, 2.0 * math.pi)
    else:  # the march runs on past the arc's ends by the margin: the samples within it
        turned = turned[(turned >= 0.0) & (turned <= curves.span)]
        assert turned.size >= 10
    on_curve = curves.centre(turned / curves.span)
    nearest = np.linalg.norm(on_curve[:, None] - marched.points[None], axis=2).min(axis=1)
    assert float(nearest.max()) <= 1e-9
    for surface, uv in ((curves.P, curves.linkage_p(beta)), (curves.Q, curves.linkage_q(beta))):
        to_centre = centres - surface.value(uv)
        reach = np.linalg.norm(to_centre, axis=1)
        assert float(np.abs(reach - r).max()) <= 1e-11
        sines = np.linalg.norm(np.cross(to_centre / reach[:, None], surface.normal(uv)), axis=1)
        assert float(sines.max()) <= 1e-9
    angles = (curves.linkage_q(beta) if cylinder is curves.Q else curves.linkage_p(beta))[:, 0]
    assert float(np.ptp(np.diff(angles))) <= 1e-12


@pytest.mark.parametrize("name", list(PARTS))
def test_the_blend_is_the_rolling_ball_and_equals_the_fitted_one(name, monkeypatch):
    """The result is valid, one blend face, moves the volume the right way, meets its
    faces within the continuity limits and keeps the law to 1e-9; every point of the
    blend on a 9 × 801 grid lies r from the ball's centre at its β within the tolerance
    (1e-7); and the general path's result (march, fit, sweep) has the same volume within
    the blend's area times twice the tolerance (each surface within it of the true one)."""
    _, convex, R, tilt, r = PARTS[name]
    law = laws.constant(r)
    selection, ours, records, _ = _filleted(name, law)
    solid = selection.findSolid()
    (record,) = records
    assert isinstance(record.fit, EllipseCurves)
    before = volume(solid.wrapped)
    assert ours.isValid() and len(blend_faces(ours)) == 1
    assert (volume(ours.wrapped) < before) if convex else (volume(ours.wrapped) > before)
    report = continuity(ours)
    assert report.edges and report.worst_gap <= GAP and report.worst_angle <= ANGLE
    assert max(res.law for res in law_residuals(ours, law)) <= 1e-9
    beta = np.linspace(0.0, 1.0, 801)
    points = record.blend.evaluate(np.linspace(0.0, 1.0, 9), beta)
    miss = np.abs(np.linalg.norm(points - record.fit.centre(beta)[None], axis=2) - r)
    assert float(miss.max()) <= 1e-7
    _fit_only(monkeypatch)
    fitted_records = []
    fitted = cq.Shape.cast(vr.vr_fillet(solid, selection.vals(), law, records=fitted_records))
    assert not isinstance(fitted_records[0].fit, EllipseCurves) and fitted_records[0].spine.method == "march"
    area = sum(ours.Faces()[i].Area() for i in blend_faces(ours))
    assert abs(volume(ours.wrapped) - volume(fitted.wrapped)) <= area * 2e-7


def test_a_law_of_theta_is_left_to_the_fit():
    """Around an oblique cylinder the angle between the normals changes, so a chord law's
    radius does too and its spine is no ellipse: it is fitted, and the result is valid."""
    selection, result, records, convex = _filleted("boss on a 30° plate", laws.chord(1.5))
    solid = selection.findSolid()
    assert not isinstance(records[0].fit, EllipseCurves) and records[0].spine.method == "march"
    assert float(np.ptp(records[0].spine.radius)) > 0.1
    assert result.isValid() and volume(result.wrapped) > volume(solid.wrapped)
