"""B-rep edges as spine seeds: the two faces of an edge, oriented for the ball.

For a solid, a face's oriented normal points out of the material.  A convex edge
(the fillet removes material) puts the ball inside the material, so both contact
normals are the faces' normals reversed; a concave edge (material is added) puts it
outside.  Convexity is read off the faces at the edge's midpoint: with n1 the normal
of the first face and b1 = n1 × T the direction from the edge into that face (T the
edge tangent as the face's wire runs), the edge is convex when n2 · b1 < 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, List, Tuple

import numpy as np

from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.TopAbs import TopAbs_EDGE, TopAbs_Orientation
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face, TopoDS_Shape
from OCP.gp import gp_Pnt, gp_Vec

from .adjacency import ShapeCache, adjacency
from .errors import SelectionError
from .surfaces.base import SurfaceBase
from .vec import cross
from .surfaces.occt import from_face

FloatArray = np.ndarray


def as_topods_edge(edge: Any) -> TopoDS_Edge:
    """The ``TopoDS_Edge`` of a cq.Edge, a build123d Edge or a TopoDS_Edge."""
    shape = getattr(edge, "wrapped", edge)
    if isinstance(shape, TopoDS_Edge):
        return shape
    if isinstance(shape, TopoDS_Shape) and not shape.IsNull() and shape.ShapeType() == TopAbs_EDGE:
        return TopoDS.Edge_s(shape)
    raise SelectionError(f"expected an edge (cq.Edge, build123d Edge or TopoDS_Edge), got {type(edge).__name__}")


def edge_point_and_tangent(edge: Any, fraction: float = 0.5) -> Tuple[FloatArray, FloatArray]:
    """A point of the edge (at a fraction of its parameter range) and its unit tangent."""
    curve = BRepAdaptor_Curve(as_topods_edge(edge))
    t = curve.FirstParameter() + fraction * (curve.LastParameter() - curve.FirstParameter())
    p, d1 = gp_Pnt(), gp_Vec()
    curve.D1(t, p, d1)
    tangent = np.array(d1.Coord())
    return np.array(p.Coord()), tangent / np.linalg.norm(tangent)


def faces_of_edge(shape: Any, edge: Any) -> List[TopoDS_Face]:
    """The faces of ``shape`` bounded by ``edge``, each as it is oriented in the shape."""
    return adjacency(getattr(shape, "wrapped", shape)).faces_of_edge(as_topods_edge(edge))


def _edge_in_face(face: TopoDS_Face, edge: TopoDS_Edge) -> TopoDS_Edge:
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        if explorer.Current().IsSame(edge):
            return TopoDS.Edge_s(explorer.Current())
        explorer.Next()
    raise SelectionError("edge is not on the face")  # pragma: no cover - guarded by faces_of_edge


@dataclass(frozen=True)
class EdgeSurfaces:
    """The two faces of an edge as surfaces oriented towards the ball, and a seed.

    Attributes:
        P, Q: the evaluators, normals pointing to the side the ball lies on.
        convex: whether the edge is convex (the fillet removes material).
        point: a point of the edge (its parameter midpoint), shape (3,).
        tangent: the edge's unit tangent there, shape (3,).
        face_p, face_q: the faces P and Q were made from, as oriented in the shape.
    """

    P: SurfaceBase
    Q: SurfaceBase
    convex: bool
    point: FloatArray
    tangent: FloatArray
    face_p: TopoDS_Face
    face_q: TopoDS_Face


#: the evaluators :func:`edge_surfaces` made, by face (as oriented): a plate's, with its
#: boundary classifier once built, serves each of its hole rims in one call.  A solid's
#: faces do not change once it exists (an insertion makes new ones where it changes one,
#: and updates none of the given solid's edges in place), so an entry stays right until
#: :func:`cq_vrfillet.adjacency.forget`.
_evaluators = ShapeCache(64)


def _evaluator(face: TopoDS_Face, exact_occt: bool) -> SurfaceBase:
    """:func:`from_face` of a face, made once while it is kept."""
    return _evaluators.get(face, lambda: from_face(face, exact_occt=exact_occt),
                           (face.Orientation().value, exact_occt))


def edge_surfaces(shape: Any, edge: Any, *, exact_occt: bool = False) -> EdgeSurfaces:
    """Orient the two faces of a B-rep edge of a solid for a rolling-ball fillet.

    Args:
        shape: the solid (cq / build123d shape or TopoDS_Shape) the edge belongs to.
        edge: the edge (cq / build123d Edge or TopoDS_Edge).
        exact_occt: evaluate the faces through OCCT even when they are analytic.

    Raises:
        SelectionError: when the edge does not bound exactly two faces of the shape.
    """
    topo_edge = as_topods_edge(edge)
    faces = faces_of_edge(shape, topo_edge)
    point, tangent = edge_point_and_tangent(topo_edge)
    if len(faces) != 2:
        raise SelectionError(
            f"edge at {np.round(point, 6).tolist()} bounds {len(faces)} face(s) of the shape; "
            f"a fillet needs exactly two"
        )
    P, Q = _evaluator(faces[0], exact_occt), _evaluator(faces[1], exact_occt)
    oriented = _edge_in_face(faces[0], topo_edge)
    wire_tangent = -tangent if oriented.Orientation() == TopAbs_Orientation.TopAbs_REVERSED else tangent
    n1 = P.normal(P.project(point).uv)
    n2 = Q.normal(Q.project(point).uv)
    into_face1 = cross(n1, wire_tangent)
    convex = float(n2 @ into_face1) < 0.0
    if convex:
        P, Q = P.reversed(), Q.reversed()
    return EdgeSurfaces(P, Q, convex, point, tangent, faces[0], faces[1])
