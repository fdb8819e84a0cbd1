"""The spine on OCCT faces taken from real CadQuery / build123d solids, against the numpy cases."""

from __future__ import annotations

import math

import cadquery as cq
import numpy as np
import pytest
from OCP.BRepAdaptor import BRepAdaptor_Surface

import cq_vrfillet as vr
from cq_vrfillet import laws, surfaces
from cq_vrfillet.edges import edge_surfaces
from cq_vrfillet.surfaces.occt import OCCTSurface

from conftest import BEZIER_FLOOR, BEZIER_WALL, TABLE_LAWS, bezier_face, two_cylinders

FINE = dict(max_turn=math.radians(2.0))


def _surface_kind(face: cq.Face) -> str:
    return str(BRepAdaptor_Surface(face.wrapped).GetType()).rsplit("_", 1)[-1]


def _edges_between(solid: cq.Shape, kinds: tuple) -> list:
    found = []
    for edge in solid.Edges():
        faces = [f for f in solid.Faces() if any(edge.isSame(x) for x in f.Edges())]
        if sorted(_surface_kind(f) for f in faces) == sorted(kinds):
            found.append(edge)
    return found


@pytest.fixture(scope="module")
def cylinder_on_plate_solid() -> cq.Shape:
    """A cylinder of radius 3 through a plate whose top face is inclined by 30° (Fig. 10)."""
    plate = cq.Workplane().box(40, 40, 4).translate((0, 0, -2)).rotate((0, 0, 0), (0, 1, 0), 30)
    cylinder = cq.Workplane().circle(3).extrude(20).translate((0, 0, -10))
    solid = plate.union(cylinder).val()
    assert solid.isValid()
    return solid


def _top_ring_edge(solid: cq.Shape) -> cq.Edge:
    """The intersection of the cylinder with the plate's upper face (through the origin)."""
    edges = _edges_between(solid, ("Cylinder", "Plane"))
    return min(edges, key=lambda e: np.linalg.norm(np.array(e.Center().toTuple())))


def test_box_edge_convex_constant_law_straight_spine(check_spine):
    box = cq.Workplane().box(10, 6, 4).val()
    edge = cq.Workplane().add(box).edges(">Z and >X").val()
    setup = edge_surfaces(box, edge)
    assert setup.convex
    law = laws.constant(1.0)
    spine = vr.march_spine(setup.P, setup.Q, law, edge)
    check_spine(setup.P, setup.Q, law, spine)
    # the ball sits inside the box, 1 below the top and 1 in from the side, along the whole edge
    assert np.allclose(spine.points[:, 0], 4.0, atol=1e-9)
    assert np.allclose(spine.points[:, 2], 1.0, atol=1e-9)
    assert np.allclose(spine.theta, math.pi / 2, atol=1e-12)
    assert spine.points[:, 1].min() == pytest.approx(-3.0, abs=1e-8)
    assert spine.points[:, 1].max() == pytest.approx(3.0, abs=1e-8)


def test_concave_edge_puts_the_ball_outside(check_spine):
    """An L-shaped block: the inner edge is concave and the ball rolls outside the material."""
    block = (cq.Workplane("XZ").polyline([(0, 0), (8, 0), (8, 2), (2, 2), (2, 6), (0, 6)]).close()
             .extrude(-5).val())
    edge = min(block.Edges(), key=lambda e: np.linalg.norm(np.array(e.Center().toTuple()) - (2, 2.5, 2)))
    setup = edge_surfaces(block, edge)
    assert not setup.convex
    law = laws.chord(1.5)
    spine = vr.march_spine(setup.P, setup.Q, law, edge)
    check_spine(setup.P, setup.Q, law, spine)
    r = 1.5 / (2 * math.sin(math.pi / 4))
    assert np.allclose(spine.points[:, [0, 2]], 2.0 + r, atol=1e-9)
    # the chord between the two contact points is the law's constant width
    feet_p = setup.P.value(spine.foot_p)
    feet_q = setup.Q.value(spine.foot_q)
    assert np.allclose(np.linalg.norm(feet_p - feet_q, axis=1), 1.5, atol=1e-9)


@pytest.mark.parametrize("exact_occt", [False, True], ids=["closed-form", "occt-evaluated"])
@pytest.mark.parametrize("law_name", ["c*theta", "constant", "c/theta", "c/theta^2"])
def test_cylinder_on_plate_faces_match_numpy_case(law_name, exact_occt, cylinder_on_plate_solid,
                                                  cylinder_on_inclined_plane, check_spine):
    law = TABLE_LAWS[law_name](1.0)
    edge = _top_ring_edge(cylinder_on_plate_solid)
    setup = edge_surfaces(cylinder_on_plate_solid, edge, exact_occt=exact_occt)
    assert not setup.convex
    P, Q = setup.P, setup.Q
    assert isinstance(P, OCCTSurface) == exact_occt and isinstance(Q, OCCTSurface) == exact_occt
    spine = vr.march_spine(P, Q, law, edge, **FINE)
    assert spine.closed
    check_spine(P, Q, law, spine)
    plate, cylinder, start = cylinder_on_inclined_plane
    reference = vr.march_spine(plate, cylinder, law, start, **FINE)
    assert spine.length() == pytest.approx(reference.length(), abs=1e-6)


@pytest.mark.parametrize("law_name", ["c*theta", "constant", "c/theta^1.4"])
def test_bezier_faces_match_numpy_patches(law_name, bezier_pair, check_spine):
    floor, wall, start = bezier_pair
    law = TABLE_LAWS[law_name](3.0)
    occ_floor = surfaces.from_face(bezier_face(BEZIER_FLOOR))
    occ_wall = surfaces.from_face(bezier_face(BEZIER_WALL))
    assert isinstance(occ_floor, OCCTSurface)
    spine = vr.march_spine(occ_floor, occ_wall, law, start)
    check_spine(occ_floor, occ_wall, law, spine)
    reference = vr.march_spine(floor, wall, law, start)
    assert np.linalg.norm(spine.points[0] - reference.points[0]) < 1e-6
    assert np.linalg.norm(spine.points[-1] - reference.points[-1]) < 1e-6
    trace = vr.trace_spine_hd(occ_floor, occ_wall, law, start)
    assert np.linalg.norm(spine.points[-1] - trace.points[-1]) < 1e-6


@pytest.mark.parametrize("law", [laws.arc_length(1.0), laws.arc_length(1.0, r_max=8.0)], ids=["plain", "eps"])
def test_two_cylinders_union_faces_match_numpy_case(law, check_spine):
    solid = (cq.Workplane("XY").circle(3).extrude(10, both=True)
             .union(cq.Workplane("YZ").circle(2).extrude(10, both=True)).val())
    assert solid.isValid()
    edge = _edges_between(solid, ("Cylinder", "Cylinder"))[0]
    setup = edge_surfaces(solid, edge)
    assert not setup.convex
    spine = vr.march_spine(setup.P, setup.Q, law, edge, **FINE)
    assert spine.closed
    check_spine(setup.P, setup.Q, law, spine)
    big, small, start = two_cylinders(3.0, 2.0)
    reference = vr.march_spine(big, small, law, start, **FINE)
    assert spine.length() == pytest.approx(reference.length(), abs=1e-6)


def test_build123d_faces_and_edges_are_accepted(check_spine):
    import build123d as bd

    box = bd.Box(10, 6, 4)
    edge = box.edges().filter_by(bd.Axis.Y).sort_by(bd.Axis.Z)[-1]
    setup = edge_surfaces(box, edge)
    assert setup.convex
    law = laws.arc_length(1.0)
    spine = vr.march_spine(setup.P, setup.Q, law, edge)
    check_spine(setup.P, setup.Q, law, spine)
    assert np.allclose(spine.radius, 1.0 / (math.pi / 2), atol=1e-12)


def test_edge_with_one_face_is_rejected():
    face = cq.Workplane().rect(2, 2).extrude(1).faces(">Z").val()
    with pytest.raises(vr.SelectionError, match="bounds 1 face"):
        edge_surfaces(face, face.Edges()[0])


@pytest.fixture(scope="module")
def equal_cylinders_solid() -> cq.Shape:
    solid = (cq.Workplane("XY").circle(2).extrude(8, both=True)
             .union(cq.Workplane("YZ").circle(2).extrude(8, both=True)).val())
    assert solid.isValid()
    return solid


def test_equal_cylinders_union_plain_law_raises_where_normals_coincide(equal_cylinders_solid):
    edge = _edges_between(equal_cylinders_solid, ("Cylinder", "Cylinder"))[0]
    setup = edge_surfaces(equal_cylinders_solid, edge)
    with pytest.raises(vr.ThetaSingularityError, match="r_max"):
        vr.march_spine(setup.P, setup.Q, laws.arc_length(1.0), edge)


def test_equal_cylinders_union_eps_law_runs_to_the_crossing_vertices(equal_cylinders_solid, check_spine):
    """On the B-rep the faces end at the two points (0, ±2, 0) where the normals coincide:
    the ε spine runs from one to the other, its feet reaching the faces' ends there."""
    edge = _edges_between(equal_cylinders_solid, ("Cylinder", "Cylinder"))[0]
    setup = edge_surfaces(equal_cylinders_solid, edge)
    law = laws.arc_length(1.0, r_max=4.0)
    spine = vr.march_spine(setup.P, setup.Q, law, edge)
    check_spine(setup.P, setup.Q, law, spine)
    assert not spine.closed
    crossings = [np.array([0.0, 2.0, 0.0]), np.array([0.0, -2.0, 0.0])]
    ends = [setup.P.value(spine.foot_p[end]) for end in (0, -1)]
    for foot in ends:
        assert min(np.linalg.norm(foot - c) for c in crossings) < 1e-3
    assert np.linalg.norm(ends[0] - ends[1]) == pytest.approx(4.0, abs=2e-3)
    assert np.all(spine.theta[[0, -1]] < 1e-3)
    assert spine.radius.max() == pytest.approx(4.0, abs=1e-3)
