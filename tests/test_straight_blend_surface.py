"""Our own straight blends read back as closed forms (surfaces/blends.py): a blend made
between two planes is a right circular cylinder in its own (α, β), and ``from_face``
evaluates it so, matching OCCT's evaluation of the B-spline; other blends stay OCCT's."""

from __future__ import annotations

import math

import cadquery as cq
import numpy as np
import pytest

from conftest import recorded_returns

import cq_vrfillet as vr
from cq_vrfillet import fillet, laws
from cq_vrfillet.check import blend_faces
from cq_vrfillet.revolved import common_axis
from cq_vrfillet.surfaces.blends import StraightBlend
from cq_vrfillet.surfaces.occt import OCCTSurface, from_face
from cq_vrfillet.topology import volume


def _blends(part: cq.Workplane):
    shape = part.val()
    return [shape.Faces()[k] for k in blend_faces(shape)]


@pytest.fixture(scope="module")
def prism_blends():
    """A pentagonal prism's five vertical edges with a chord law (108°: r = 0.851), and a
    box's top edge with a constant one, both kinds."""
    made = _blends(cq.Workplane().polygon(5, 10).extrude(3).edges("|Z").vrfillet(laws.chord(1.0)))
    made += _blends(cq.Workplane().box(6, 4, 3).edges(">Z and >Y").vrfillet(laws.constant(0.7), kind="circular"))
    return made


def test_straight_blends_are_their_cylinders_in_their_own_parameters(prism_blends):
    """Values, the five partials and the oriented normals at (α, β) in and beyond the
    face (α from −0.2 to 1.2) agree with OCCT's evaluation of the B-spline to 1e-12 of
    the part's size (4e-14 to 6e-13 measured); the radius is the law's, the arc's angle
    θ (the angle between the planes' normals); the axis lies r from every point."""
    rng = np.random.default_rng(7)
    for face in prism_blends:
        ours, occt = from_face(face), from_face(face, exact_occt=True)
        assert isinstance(ours, StraightBlend) and isinstance(occt, OCCTSurface)
        uv = np.column_stack([rng.uniform(-0.2, 1.2, 64), rng.uniform(*occt.domain[2:], 64)])
        for got, want in zip(ours.derivatives(uv), occt.derivatives(uv)):
            assert np.abs(got - want).max() <= 1e-12 * 10.0
        assert np.abs(ours.normal(uv) - occt.normal(uv)).max() <= 1e-12
        floats = ours._point_derivative_floats(0.37, float(uv[0, 1]))
        exact = occt._point_derivatives(0.37, float(uv[0, 1]))
        assert max(float(np.abs(np.array(a) - b).max()) for a, b in zip(floats, exact)) <= 1e-12 * 10.0
        origin, axis = ours.axis
        points = occt.value(uv)
        offsets = points - origin - np.outer((points - origin) @ axis, axis)
        assert np.abs(np.linalg.norm(offsets, axis=1) - ours.radius).max() <= 1e-12 * 10.0
    vertical = from_face(prism_blends[0])
    assert vertical.radius == pytest.approx(float(laws.chord(1.0)(math.radians(72.0))), rel=1e-12)
    assert 2.0 * vertical.half_angle == pytest.approx(math.radians(72.0), rel=1e-12)


def test_straight_blends_project_in_closed_form(prism_blends):
    """Points off the face along its normal (0.3 out, 0.2 in) project back to their
    parameters to 1e-12, one at a time and many at once, and at the distance they were
    moved; OCCT's Newton projection onto the B-spline agrees."""
    rng = np.random.default_rng(3)
    for face in prism_blends:
        ours, occt = from_face(face), from_face(face, exact_occt=True)
        uv = np.column_stack([rng.uniform(0.0, 1.0, 32), rng.uniform(*occt.domain[2:], 32)])
        for lift in (0.3, -0.2):
            points = occt.value(uv) + lift * occt.normal(uv)
            assert np.abs(ours.project_points(points, uv) - uv).max() <= 1e-12
            for k in range(0, 32, 8):
                found = ours.project(points[k], uv[k])
                assert np.abs(found.uv - uv[k]).max() <= 1e-12 and found.distance == pytest.approx(abs(lift), abs=1e-12)
                assert np.abs(occt.project(points[k], uv[k]).uv - found.uv).max() <= 1e-9


def test_a_straight_blend_and_a_plane_square_to_it_share_an_axis(prism_blends):
    """The prism's vertical blend and its top face: coaxial, so that a blend between them
    is an arc of a ring (turned and exact, not marched)."""
    part = cq.Workplane().polygon(5, 10).extrude(3).edges("|Z").vrfillet(laws.chord(1.0))
    top = from_face(part.faces(">Z").val())
    vertical = from_face(prism_blends[0])
    found = common_axis(top, vertical, 1e-9)
    assert found is not None and abs(abs(float(found[1] @ vertical.axis[1])) - 1.0) <= 1e-12


def test_other_blends_stay_occts():
    """A ring's blend (round a cylinder's top) and a cylinder's on a sloping plate are
    not straight blends: OCCT evaluates them."""
    ring = _blends(cq.Workplane().circle(3).extrude(4).faces(">Z").edges().vrfillet(laws.constant(0.5)))
    plate = cq.Workplane().box(30, 30, 4).translate((0, 0, -2)).rotate((0, 0, 0), (0, 1, 0), 25).union(
        cq.Workplane().circle(3).extrude(20).translate((0, 0, -10)))
    rim = plate.edges("%ELLIPSE").edges(cq.selectors.NearestToPointSelector((0, 0, 0)))
    sloped = _blends(rim.vrfillet(laws.constant(0.5)))
    for face in ring + sloped:
        assert not isinstance(from_face(face), StraightBlend)


def test_a_top_loop_rolls_round_vrfillet_rounded_corners_as_round_occts(monkeypatch):
    """A box's vertical edges rounded by vrfillet, then its top loop with a law of θ: the
    loop's arcs lie between the top face and our straight blends, now cylinders with an
    axis, so their spines are turned (``arc_spine``), not marched; the solid is valid and
    tangent, and its volume that of the same top loop on OCCT's rounded corners to 1e-8
    of the two steps' change (the two rounded corners agree to the blends' tolerance).
    The rounded corners, rebuilt by the second call as its base faces, keep their own
    law's record (before, they took the second call's, and the continuity check found
    them 0.75 off it)."""
    turned = recorded_returns(monkeypatch, fillet, "arc_spine")
    law = laws.arc_length(1.2)
    box = cq.Workplane().box(20, 14, 6)
    ours = box.edges("|Z").vrfillet(laws.constant(3.0)).edges(">Z").vrfillet(law).val()
    theirs = box.edges("|Z").fillet(3.0).edges(">Z").vrfillet(law).val()
    assert sum(spine is not None for spine in turned) >= 4  # the four arcs of our rounded corners (and OCCT's)
    report = vr.check.continuity(ours)
    assert ours.isValid() and report.ok
    names = sorted(r.law_name for r in report.law_residuals)
    assert names.count(laws.constant(3.0).name) == 4 and names.count(law.name) == len(names) - 4 >= 8
    change = volume(theirs.wrapped) - volume(box.val().wrapped)
    assert abs(volume(ours.wrapped) - volume(theirs.wrapped)) <= 1e-8 * abs(change)
