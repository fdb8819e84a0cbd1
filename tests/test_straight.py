"""The spine between two planes without a march (cq_vrfillet.straight), and the face
boundary's crossings it reads (FaceTrim.crossings)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import cadquery as cq
import numpy as np
import pytest

import cq_vrfillet as vr
from cq_vrfillet import fillet as fillet_module
from cq_vrfillet import laws
from cq_vrfillet.edges import edge_surfaces
from cq_vrfillet.fillet import vr_fillet
from cq_vrfillet.straight import straight_spine
from cq_vrfillet.volumes import volume

from conftest import recording_shares
from test_fillet import box_edge

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "examples"))

LAWS = [laws.constant(1.0), laws.arc_length(1.0), laws.chord(1.5), laws.power(1.0, 1.4)]
# the hole in the top face that the foot line x = 4 of the box's edge (radius 1) crosses
HOLE_CENTRE, HOLE_RADIUS = (3.8, 1.5), 0.5


def _box():
    solid = cq.Workplane().box(10, 6, 4).val()
    return solid, cq.Workplane().add(solid).edges(">Z and >X").val()


def _holed_box():
    solid = (cq.Workplane().box(10, 6, 4).faces(">Z").workplane().center(*HOLE_CENTRE)
             .hole(2.0 * HOLE_RADIUS).val())
    return solid, cq.Workplane().add(solid).edges(">Z and >X").val()


def _l_block():
    block = cq.Workplane("XZ").polyline([(0, 0), (8, 0), (8, 2), (2, 2), (2, 6), (0, 6)]).close().extrude(-5).val()
    inner = [e for e in block.Edges() if abs(e.Center().x - 2) < 1e-9 and abs(e.Center().z - 2) < 1e-9]
    return block, inner[0]


def _wedge():
    """A prism whose floor meets a slanted side at 60°: an acute convex edge (the spine's
    θ = 120°), end faces square to it."""
    top_x = 6.0 - 3.0 / math.tan(math.radians(60.0))
    solid = cq.Workplane("XZ").polyline([(0, 0), (6, 0), (top_x, 3), (0, 3)]).close().extrude(-5).val()
    acute = [e for e in solid.Edges() if abs(e.Center().z) < 1e-9 and abs(e.Center().x - 6) < 1e-9]
    return solid, acute[0]


PARTS = {"box": _box, "holed box": _holed_box, "L block (concave)": _l_block, "wedge": _wedge}


@pytest.mark.parametrize("law", LAWS, ids=lambda law: law.name)
@pytest.mark.parametrize("part", list(PARTS))
def test_a_spine_between_two_planes_is_the_line_the_march_finds(part, law, check_spine):
    """Sample by sample the straight spine is the march's (same count, the same points to
    the classifiers' 1e-9 band in which the march locates its ends), meets the spine
    conditions to 1e-9, and stops at the same faces' boundaries."""
    solid, edge = PARTS[part]()
    setup = edge_surfaces(solid, edge)
    options = dict(max_turn=math.radians(10.0), margin=1.0)
    marched = vr.march_spine(setup.P, setup.Q, law, edge, **options)
    straight = straight_spine(setup.P, setup.Q, law, edge, **options)
    assert straight is not None and straight.method == "straight" and not straight.closed
    check_spine(setup.P, setup.Q, law, straight)
    assert len(straight) == len(marched)
    assert straight.end_reasons == marched.end_reasons
    for mine, theirs in ((straight.points, marched.points), (straight.foot_p, marched.foot_p),
                         (straight.foot_q, marched.foot_q)):
        assert np.abs(mine - theirs).max() < 2e-9
    assert np.abs(straight.radius - marched.radius).max() < 1e-12


def test_a_hole_across_the_foot_line_ends_the_spine_on_the_hole():
    """The foot on the top runs along x = 4 into the hole: the spine's end there has its
    foot on the hole's rim, at the closed-form crossing of the line and the circle."""
    solid, edge = _holed_box()
    setup = edge_surfaces(solid, edge)
    spine = straight_spine(setup.P, setup.Q, laws.constant(1.0), edge)
    top = setup.P if abs(setup.P.frame.z_dir[2]) > 0.5 else setup.Q
    feet = top.value(spine.foot_p if top is setup.P else spine.foot_q)
    # the sample where the foot stops: the last before the run past the end (margin r = 1)
    ends = [k for k in range(len(spine)) if abs(np.hypot(feet[k, 0] - HOLE_CENTRE[0], feet[k, 1] - HOLE_CENTRE[1])
                                                 - HOLE_RADIUS) < 1e-9]
    assert len(ends) == 1
    y_end = HOLE_CENTRE[1] - math.sqrt(HOLE_RADIUS ** 2 - (4.0 - HOLE_CENTRE[0]) ** 2)
    assert feet[ends[0], 1] == pytest.approx(y_end, abs=1e-9)
    assert np.abs(feet[:, 0] - 4.0).max() < 1e-12


def test_a_spine_not_between_faces_planes_is_left_to_the_march():
    plate = cq.Workplane().box(20, 20, 2).faces(">Z").workplane().circle(3).extrude(5).val()
    rim = [e for e in plate.Edges() if e.geomType() == "CIRCLE" and abs(e.Center().z - 1) < 1e-9][0]
    setup = edge_surfaces(plate, rim)
    assert straight_spine(setup.P, setup.Q, laws.constant(1.0), rim) is None
    # numpy planes have no face boundary to cross
    floor = vr.surfaces.Plane.through((0, 0, 0), (0, 0, 1), bounds=(-5, 5, -5, 5))
    wall = vr.surfaces.Plane.through((0, 0, 0), (1, 0, 0), x_dir=(0, 1, 0), bounds=(-5, 5, 0, 5))
    assert straight_spine(floor, wall, laws.constant(1.0), (0.0, 0.0, 0.0)) is None


def _classifier_flips(trim, origin, rate, near, probe=1e-7):
    inside = [trim.contains(*(np.asarray(origin) + lam * np.asarray(rate)).tolist()) for lam in (near - probe, near + probe)]
    return inside[0] != inside[1]


def test_crossings_are_where_the_classifier_changes_its_mind():
    """FaceTrim.crossings against the classifier, an independent judge: along random
    lines over a plate with a round hole and a rounded slot (segments, circles), every
    crossing has the classifier flip across it, and bisection on the classifier between
    successive crossings finds no other flip."""
    plate = (cq.Workplane().box(12, 8, 1).faces(">Z").workplane().center(-3, 1).hole(2.0)
             .center(6, -2).slot2D(4, 1.5, 30).cutThruAll().val())
    top = [f for f in plate.Faces() if abs(f.Center().z - 0.5) < 1e-9][0]
    setup_surface = vr.surfaces.from_face(top)
    trim = setup_surface.trim
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(40):
        u0, u1, v0, v1 = setup_surface.domain
        origin = (rng.uniform(u0, u1), rng.uniform(v0, v1))
        angle = rng.uniform(0.0, 2.0 * math.pi)
        rate = (math.cos(angle), math.sin(angle))
        meetings = trim.crossings(origin, rate)
        assert meetings is not None
        for lam in meetings:
            assert _classifier_flips(trim, origin, rate, lam)
            checked += 1
        # between and beyond the crossings the classifier keeps one answer
        bounds = [-30.0] + list(meetings) + [30.0]
        for a, b in zip(bounds[:-1], bounds[1:]):
            if b - a < 1e-5:
                continue
            samples = np.linspace(a + 1e-6, b - 1e-6, 25)
            states = {trim.contains(*(np.asarray(origin) + lam * np.asarray(rate)).tolist()) for lam in samples}
            assert len(states) == 1
    assert checked > 100


def test_crossings_decline_a_line_along_an_edge():
    solid, edge = _box()
    top = edge_surfaces(solid, edge).P
    u0, u1, v0, v1 = top.domain
    assert top.trim.crossings((u0, v0), (0.0, 1.0)) is None  # along the edge u = u0
    assert top.trim.crossings((u0 + 1.0, v0 + 1.0), (0.0, 1.0)) is not None


@pytest.mark.parametrize("make", ["box edge", "bracket, example's 8"])
def test_fillets_with_the_straight_spine_are_the_marched_spine_fillets(make, monkeypatch):
    """vr_fillet with the straight spine and with the march (the straight spine switched
    off): both valid, the same faces, the volumes to 1e-12 relative."""
    if make == "box edge":
        wp = box_edge()
        solid, edges, law = wp.findSolid().wrapped, [e.wrapped for e in wp.vals()], laws.constant(1.0)
    else:
        import bracket
        part = bracket.bracket()
        solid, law = part.val().wrapped, laws.arc_length(math.sqrt(2.0))
        edges = [part.edges(bracket.Near(p)).val().wrapped for p in bracket.EDGES.values()]
    records: list = []
    straight = vr_fillet(solid, edges, law, records=records)
    methods = [record.spine.method for record in records]
    assert "straight" in methods and "march" not in methods
    monkeypatch.setattr(fillet_module, "straight_spine", lambda *args, **kwargs: None)
    records.clear()
    marched = vr_fillet(solid, edges, law, records=records)
    assert [record.spine.method for record in records] == [
        "march" if method == "straight" else method for method in methods]
    a, b = cq.Shape.cast(straight), cq.Shape.cast(marched)
    assert a.isValid() and b.isValid()
    assert len(a.Faces()) == len(b.Faces())
    assert volume(straight) == pytest.approx(volume(marched), rel=1e-12)


def _slanted_ends():
    """A trapezoid prism's top front edge: between two planes, its end faces slanted at
    about 63° to it, so that they cut the blend along curves that are no iso-lines."""
    solid = cq.Workplane("XY").polyline([(0, 0), (10, 0), (8, 4), (2, 4)]).close().extrude(3).val()
    edge = [e for e in solid.Edges() if abs(e.Center().y) < 1e-9 and abs(e.Center().z - 3) < 1e-9]
    return solid, edge[0]


def _straight_shares(monkeypatch, make, law):
    """Each blend face whose share went through ``straight_share`` during one vr_fillet
    (:func:`conftest.recording_shares`)."""
    taken = recording_shares(monkeypatch, "straight_share")
    solid, edge = make()
    vr_fillet(solid, [edge], law)
    return taken


@pytest.mark.parametrize("law", [laws.constant(1.0), laws.chord(1.5)], ids=lambda law: law.name)
@pytest.mark.parametrize("part", ["box", "L block (concave)", "wedge"])
def test_a_straight_blends_share_from_its_first_section_is_occts(monkeypatch, part, law):
    """A blend between two planes is its first cross section moved along a line, and
    trimmed square by end faces square to the edge: its volume share is the arc's
    integral times the length (``volumes.straight_share``).  Against OCCT's adaptive rule
    at eps 1e-13 about the insertion's point and two far ones: within 1e-10."""
    taken = _straight_shares(monkeypatch, PARTS[part], law)
    assert taken
    for face, share, occt, ours, _, _ in taken:
        assert share is not None and share == ours[0]
        for reference, value in zip(occt, ours):
            assert abs(value - reference) <= 1e-10 * max(1.0, abs(reference)), (part, value, reference)


def test_a_straight_blend_trimmed_otherwise_takes_its_share_by_greens_theorem(monkeypatch):
    """End faces that cut the blend obliquely (no iso-lines), and a face on half of a
    straight blend's surface across: the share by Green's theorem over the face's
    pcurves (``volumes._straight_green``), against OCCT's adaptive rule at eps 1e-13
    about the insertion's point and two far ones, within 1e-10.  Poles moved off the
    line by 1e-9 of the part, and weights that change along a row: None (OCCT's rule
    takes the share)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
    from OCP.BRepGProp import BRepGProp_Domain, BRepGProp_Face, BRepGProp_Vinert
    from OCP.gp import gp_Pnt

    from cq_vrfillet import volumes

    slanted = _straight_shares(monkeypatch, _slanted_ends, laws.constant(1.0))
    assert slanted
    for face, share, occt, ours, _, _ in slanted:
        assert share is not None and share == ours[0]
        for reference, value in zip(occt, ours):
            assert abs(value - reference) <= 1e-10 * max(1.0, abs(reference)), (value, reference)
    monkeypatch.undo()

    ((face, share, _, _, surface, arrays),) = _straight_shares(monkeypatch, _box, laws.constant(1.0))
    assert share is not None and arrays is not None
    half = BRepBuilderAPI_MakeFace(surface, 0.0, 0.5, 0.2, 0.8, 1e-7).Face()
    poles, weights = (np.array(a) for a in arrays)
    flat = surface.VKnotSequence()
    knots = np.array([flat.Value(i) for i in range(flat.Lower(), flat.Upper() + 1)])
    direction = volumes.straight_direction(poles, weights, knots, surface.VDegree())
    assert direction is not None
    x0 = np.array([1.0, -2.0, 3.0])
    theirs = BRepGProp_Vinert(BRepGProp_Face(half), BRepGProp_Domain(half), gp_Pnt(*x0.tolist()), 1e-13).Mass()
    ours = volumes._straight_green(half, poles, weights, direction, x0, 1e-13)
    assert ours == pytest.approx(theirs, rel=1e-10, abs=1e-12)
    moved = poles.copy()
    moved[2, 4, 1] += 1e-9 * np.ptp(poles.reshape(-1, 3), axis=0).max()
    uneven = weights.copy()
    uneven[1, 5] *= 1.0 + 1e-9
    assert volumes.straight_direction(moved, weights, knots, surface.VDegree()) is None
    assert volumes.straight_direction(poles, uneven, knots, surface.VDegree()) is None


def _d_shaft_flat_area(R: float, d: float, r: float) -> float:
    """The area a ball of radius r rounds off the corner of a disc of radius R cut by the
    line x = d (the disc's part x ≤ d), by Green's theorem round its three sides: the
    flat from the contact A up to the corner E, the disc's arc from E to the contact B,
    and the ball's arc from B back to A."""
    c = math.sqrt((R - r) ** 2 - (d - r) ** 2)  # the centre (d − r, c), R − r from the disc's
    e = math.sqrt(R * R - d * d)

    def arc(cx: float, cy: float, rho: float, a0: float, a1: float) -> float:
        return rho * (cx * (math.sin(a1) - math.sin(a0)) - cy * (math.cos(a1) - math.cos(a0))) + rho * rho * (a1 - a0)

    towards = math.atan2(c, d - r)
    twice = d * e - d * c  # the flat, (d, c) to (d, e): x0 y1 − x1 y0
    twice += arc(0.0, 0.0, R, math.atan2(e, d), towards)
    twice += arc(d - r, c, r, towards, 0.0)
    return 0.5 * twice


@pytest.mark.parametrize("law", [laws.constant(0.8), laws.chord(1.2)], ids=lambda law: law.name)
def test_a_d_shafts_flat_edges_are_lines_between_a_plane_and_a_cylinder(law, monkeypatch):
    """A D-shaft's flat (x = 3 on a shaft of radius 5) meets the cylinder along two lines
    parallel to its axis: along them neither normal turns, so the spine is a line found
    without a march and fitted exactly (``straight_spine``, ``straight_fit`` with the
    cylinder's foot on one generator), as between two planes.  The volume removed is
    the exact prism's, twice the rounded corner's area (closed form) times the length,
    to 1e-10 of it; with the straight spine switched off the march and the fit make the
    same solid (1e-9)."""
    shaft = cq.Workplane().circle(5).extrude(8).cut(cq.Workplane().center(5, 0).rect(4, 12).extrude(8))
    flat = shaft.edges("|Z").vals()
    assert len(flat) == 2 and all(e.geomType() == "LINE" for e in flat)
    solid = shaft.findSolid().wrapped
    records: list = []
    ours = vr_fillet(solid, [e.wrapped for e in flat], law, records=records)
    assert [record.spine.method for record in records] == ["straight", "straight"]
    assert cq.Shape.cast(ours).isValid() and vr.check.continuity(cq.Shape.cast(ours)).ok
    r = float(records[0].spine.radius[0])
    exact = -2.0 * _d_shaft_flat_area(5.0, 3.0, r) * 8.0
    change = volume(ours, 1e-13) - volume(solid, 1e-13)
    assert abs(change - exact) <= 1e-10 * abs(exact)
    monkeypatch.setattr(fillet_module, "straight_spine", lambda *args, **kwargs: None)
    marched = vr_fillet(solid, [e.wrapped for e in flat], law)
    assert abs(volume(marched, 1e-13) - volume(ours, 1e-13)) <= 1e-9 * abs(exact)
