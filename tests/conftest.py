"""Shared fixtures: the paper's configurations as numpy evaluators and as OCCT faces."""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
import pytest
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepClass import BRepClass_FaceClassifier
from OCP.BRepLProp import BRepLProp_SLProps
from OCP.BRepTools import BRepTools
from OCP.TopAbs import TopAbs_IN
from OCP.gp import gp_Pnt2d

import cq_vrfillet as vr
from cq_vrfillet import laws, surfaces
from cq_vrfillet.spine import _angle_between

INCLINE = math.radians(30.0)

# The radius laws of the paper's Table 1 (c = 1.0) and Table 2 (c = 3.0).
TABLE_LAWS = {
    "c*theta": lambda c: laws.power(c, -1.0),
    "constant": lambda c: laws.constant(c),
    "c/theta": lambda c: laws.arc_length(c),
    "c/tan(theta/2)": lambda c: laws.range_distance(c),
    "c/theta^1.4": lambda c: laws.power(c, 1.4),
    "c/theta^2": lambda c: laws.power(c, 2.0),
}


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--runslow", action="store_true", default=False, help="run slow tests")


def pytest_collection_modifyitems(config: pytest.Config, items: list) -> None:
    if config.getoption("--runslow"):
        return
    skip = pytest.mark.skip(reason="slow: run with --runslow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


# -- numpy configurations ---------------------------------------------------------------
@pytest.fixture
def cylinder_on_inclined_plane():
    """The paper's Fig. 10: a cylinder of radius 3 standing on a plane inclined by 30°.

    Both normals point away from the material (plate below, cylinder inside), so the
    ball rolls in the concave corner outside both: a ring-shaped, closed spine.
    Returns (plate, cylinder, start point on their intersection).
    """
    plate = surfaces.Plane.through((0, 0, 0), (math.sin(INCLINE), 0, math.cos(INCLINE)),
                                   bounds=(-20, 20, -20, 20))
    cylinder = surfaces.Cylinder(surfaces.Frame.make((0, 0, -10), (0, 0, 1)), 3.0, bounds=(0, 2 * math.pi, 0, 30))
    return plate, cylinder, np.array([3.0, 0.0, -3.0 * math.tan(INCLINE)])


BEZIER_FLOOR = np.array([
    [[-10 + 20 * i / 3, -10 + 20 * j / 3, z] for j, z in enumerate(row)]
    for i, row in enumerate([[0.0, 0.8, 0.6, 0.0], [0.5, 1.6, 1.2, 0.4], [0.2, 1.0, 1.4, 0.6], [-0.5, 0.2, 0.4, -0.2]])
])
BEZIER_WALL = np.array([
    [[1.0 + dx, -10 + 20 * i / 3, -6 + 16 * j / 3] for j, dx in enumerate(row)]
    for i, row in enumerate([[0.0, 0.6, -0.4, 0.3], [0.8, 0.2, 0.5, -0.6], [-0.3, 0.9, 0.1, 0.4], [0.2, -0.5, 0.7, 0.0]])
])


def bezier_face(net: np.ndarray):
    """The OCCT face (a ``cq.Face``) of a Bézier surface with the given (n, m, 3) control net."""
    import cadquery as cq
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
    from OCP.Geom import Geom_BezierSurface
    from OCP.TColgp import TColgp_Array2OfPnt
    from OCP.gp import gp_Pnt

    poles = TColgp_Array2OfPnt(1, net.shape[0], 1, net.shape[1])
    for i in range(net.shape[0]):
        for j in range(net.shape[1]):
            poles.SetValue(i + 1, j + 1, gp_Pnt(*net[i, j].tolist()))
    return cq.Face(BRepBuilderAPI_MakeFace(Geom_BezierSurface(poles), 1e-9).Face())


@pytest.fixture
def bezier_pair():
    """The paper's Fig. 11: two intersecting bicubic Bézier patches (a floor and a wall).

    Returns (floor, wall, a start point on their intersection).
    """
    floor = surfaces.bezier_surface(BEZIER_FLOOR)
    wall = surfaces.bezier_surface(BEZIER_WALL)
    return floor, wall, intersection_point(floor, wall, (1.0, 0.0, 0.5))


def intersection_point(P, Q, guess) -> np.ndarray:
    """A point of P ∩ Q near ``guess`` by alternating projections."""
    x = np.asarray(guess, dtype=float)
    uv_p = uv_q = None
    for _ in range(200):
        pp = P.project(x, uv_p)
        qq = Q.project(pp.point, uv_q)
        uv_p, uv_q = pp.uv, qq.uv
        # move to the intersection of the two tangent planes closest to the current points
        n_p, n_q = P.normal(uv_p), Q.normal(uv_q)
        A = np.vstack([n_p, n_q, np.cross(n_p, n_q)])
        b = np.array([n_p @ pp.point, n_q @ qq.point, np.cross(n_p, n_q) @ pp.point])
        x_new = np.linalg.solve(A, b)
        if np.linalg.norm(x_new - x) < 1e-14:
            break
        x = x_new
    return x


def two_cylinders(radius_a: float, radius_b: float):
    """Two cylinders at right angles (axes z and x), normals outward: the concave union edge."""
    a = surfaces.Cylinder(surfaces.Frame.make((0, 0, -10), (0, 0, 1)), radius_a, bounds=(0, 2 * math.pi, 0, 20))
    b = surfaces.Cylinder(surfaces.Frame.make((-10, 0, 0), (1, 0, 0)), radius_b, bounds=(0, 2 * math.pi, 0, 20))
    y = 0.0
    start = np.array([math.sqrt(radius_a ** 2 - y * y), y, math.sqrt(radius_b ** 2 - y * y)])
    return a, b, start


# -- the measured facts every spine sample must satisfy ---------------------------------
def spine_defects(P, Q, law, spine) -> dict:
    """The worst defect of each spine property over all samples (see the issue's list)."""
    worst = dict(dist_p=0.0, dist_q=0.0, law=0.0, normal_p=0.0, normal_q=0.0, theta=0.0, system=0.0)
    for i in range(len(spine)):
        S = spine.points[i]
        r = float(spine.radius[i])
        scale = max(1.0, r)
        to_p = S - P.value(spine.foot_p[i])
        to_q = S - Q.value(spine.foot_q[i])
        worst["dist_p"] = max(worst["dist_p"], abs(np.linalg.norm(to_p) - r) / scale)
        worst["dist_q"] = max(worst["dist_q"], abs(np.linalg.norm(to_q) - r) / scale)
        worst["law"] = max(worst["law"], abs(r - float(law(spine.theta[i]))) / scale)
        worst["normal_p"] = max(worst["normal_p"], _angle_between(to_p, P.normal(spine.foot_p[i])))
        worst["normal_q"] = max(worst["normal_q"], _angle_between(to_q, Q.normal(spine.foot_q[i])))
        worst["theta"] = max(worst["theta"], abs(_angle_between(to_p, to_q) - float(spine.theta[i])))
        worst["system"] = max(worst["system"], normalised_system_residual(P, Q, law, spine.states[i]))
    return worst


def normalised_system_residual(P, Q, law, state) -> float:
    """Eqs. 2–9 at a state, each made dimensionless (distances over max(1, r), cosines, angles)."""
    F, _ = vr.spine_system(P, Q, law, state)
    r = float(state[7])
    scale = max(1.0, r)
    dp = P.derivatives(state[3:5])
    dq = Q.derivatives(state[5:7])
    return max(
        abs(F[0]) / (2 * r * scale), abs(F[3]) / (2 * r * scale),
        abs(F[1]) / (np.linalg.norm(dp.du) * scale), abs(F[2]) / (np.linalg.norm(dp.dv) * scale),
        abs(F[4]) / (np.linalg.norm(dq.du) * scale), abs(F[5]) / (np.linalg.norm(dq.dv) * scale),
        abs(F[6]) / (law.f(state[8]) + law.eps) / scale, abs(F[7]),
    )


@pytest.fixture
def check_spine() -> Callable:
    """Assert every sample of a spine satisfies the spine conditions to 1e-9."""

    def check(P, Q, law, spine, limit: float = 1e-9) -> dict:
        defects = spine_defects(P, Q, law, spine)
        bad = {k: v for k, v in defects.items() if not v <= limit}
        assert not bad, f"spine defects above {limit}: {bad}"
        # the ball lies on the side the normals point to
        to_p = spine.points - P.value(spine.foot_p)
        assert np.all(np.einsum("ij,ij->i", to_p, P.normal(spine.foot_p)) > 0.0)
        assert np.allclose(np.linalg.norm(spine.tangents, axis=1), 1.0)
        return defects

    return check


def recorded_returns(monkeypatch, module, name: str) -> list:
    """What ``module.<name>`` returns on each call while the test runs, in order (a spy
    put in its place)."""
    original = getattr(module, name)
    taken = []

    def spy(*args, **kwargs):
        made = original(*args, **kwargs)
        taken.append(made)
        return made

    monkeypatch.setattr(module, name, spy)
    return taken


def recording_shares(monkeypatch, name: str) -> list:
    """Each blend face whose volume share goes through ``cq_vrfillet.volumes.<name>``
    (``turned_share``, ``straight_share``) while its arrays are known, recorded by a spy:
    (the face, what the function gave about the insertion's point, OCCT's adaptive rule at
    eps 1e-13 about that point and two far ones, the function about those, the face's
    surface and its arrays)."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepGProp import BRepGProp_Domain, BRepGProp_Face, BRepGProp_Vinert
    from OCP.gp import gp_Pnt

    from cq_vrfillet import volumes
    from cq_vrfillet.check import is_blend_face
    from cq_vrfillet.occt_geometry import known_surface_arrays

    original = getattr(volumes, name)
    taken = []

    def spy(face, near, *args, **kwargs):
        share = original(face, near, *args, **kwargs)
        if is_blend_face(face):
            points = [np.asarray(near, dtype=float), np.array([40.0, -70.0, 30.0]), np.array([900.0, 300.0, -500.0])]
            occt = [BRepGProp_Vinert(BRepGProp_Face(face), BRepGProp_Domain(face), gp_Pnt(*p.tolist()), 1e-13).Mass()
                    for p in points]
            surface = BRep_Tool.Surface_s(face)
            taken.append((face, share, occt, [original(face, p) for p in points], surface,
                          known_surface_arrays(surface)))
        return share

    monkeypatch.setattr(volumes, name, spy)
    return taken


def tetrahedron(a: float = 6.0, b: float = 8.0, c: float = 10.0):
    """The solid corner x, y, z ≥ 0 cut by the plane x/a + y/b + z/c = 1: at its three
    far vertices the edges meet their faces at three different angles."""
    import cadquery as cq

    corners = [cq.Vector(0, 0, 0), cq.Vector(a, 0, 0), cq.Vector(0, b, 0), cq.Vector(0, 0, c)]
    faces = [cq.Face.makeFromWires(cq.Wire.makePolygon([corners[i] for i in three], close=True))
             for three in ((0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3))]
    return cq.Workplane().add(cq.Solid.makeSolid(cq.Shell.makeShell(faces)).fix())


def ball_residual(face, r: float, offsets) -> float:
    """The largest error, over interior points X of a blend face (a ``cq.Face``; a 9 × 17
    grid of its parameter box, those inside its boundary), of the rolling ball's
    conditions: its centre C = X ± r n(X) (the sign that fits better) lies at the
    distances from its two base surfaces that ``offsets(C)`` gives, as a pair of errors.
    An independent check of a constant ball's blend: OCCT's evaluation of the face, and
    the caller's own distances to the base surfaces."""
    u0, u1, v0, v1 = BRepTools.UVBounds_s(face.wrapped)
    surface = BRepAdaptor_Surface(face.wrapped)
    worst, inside = 0.0, 0
    for u in np.linspace(u0, u1, 9)[1:-1]:
        for v in np.linspace(v0, v1, 17)[1:-1]:
            if BRepClass_FaceClassifier(face.wrapped, gp_Pnt2d(u, v), 1e-9).State() != TopAbs_IN:
                continue
            inside += 1
            props = BRepLProp_SLProps(surface, u, v, 1, 1e-9)
            point, normal = np.array(props.Value().Coord()), np.array(props.Normal().Coord())
            worst = max(worst, min(float(np.abs(offsets(point + sign * r * normal)).max()) for sign in (1.0, -1.0)))
    assert inside > 0
    return worst


def point_distance(shape, point) -> float:
    """OCCT's distance from a point to a shape (a ``cq`` shape)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape
    from OCP.gp import gp_Pnt

    vertex = BRepBuilderAPI_MakeVertex(gp_Pnt(*[float(x) for x in point])).Vertex()
    return BRepExtrema_DistShapeShape(vertex, shape.wrapped).Value()


def nearest_faces(faces, point, count: int) -> list:
    """The ``count`` faces nearest a point."""
    return sorted(faces, key=lambda face: point_distance(face, point))[:count]


def on_the_ball(face, base, r: float) -> float:
    """:func:`ball_residual` of a constant ball's blend face against the two faces of
    ``base`` (the part's, before the fillet) nearest the blend's centre: its two base
    faces, trimmed, their distances OCCT's."""
    two = nearest_faces(base, face.Center().toTuple(), 2)
    return ball_residual(face, r, lambda centre: (point_distance(two[0], centre) - r,
                                                  point_distance(two[1], centre) - r))
