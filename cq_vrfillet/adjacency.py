"""Which faces an edge bounds, which edges meet at a vertex: OCCT's ancestor maps of a
shape, built once and kept for the few shapes in use; and the faces' bounding boxes.

A part read from STEP has a thousand faces; asking "the faces of this edge" by
exploring the whole shape costs milliseconds each time, and a fillet asks it dozens of
times per chain.  The maps answer in microseconds.  They are kept for the last few
shapes asked about (the cache holds those shapes, so an address cannot be reused while
its entry lives) and are valid as long as the shape's topology is not changed in place,
which nothing in this package does to a shape after it has been built.  ``vr_fillet``
empties the cache as it starts and ends (:func:`forget`): a caller's shape is not held
after the call, nor trusted from an earlier one.

A face's bounding box is kept by the face (its TShape and location), for any shape it
is part of: an insertion leaves most of a part's faces as they were, and the next one
asks for their boxes again (1018 faces of a STEP part, 7 to 18 µs each).  Kept until
:func:`forget`, under the same trust: nothing changes a face's geometry or tolerances in
place once it has been built.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import List, Optional, Sequence, Tuple

import numpy as np

from OCP.BRep import BRep_Tool
from OCP.BRepBndLib import BRepBndLib
from OCP.Bnd import Bnd_Box
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_VERTEX
from OCP.TopExp import TopExp
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_IndexedMapOfShape, TopTools_ListOfShape
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face, TopoDS_Shape, TopoDS_Vertex

FloatArray = np.ndarray

_KEPT = 8  # shapes whose maps are kept
_BOXES_KEPT = 200_000  # face boxes kept (a few large parts' worth)


def list_items(shapes: TopTools_ListOfShape) -> List[TopoDS_Shape]:
    """The shapes of an OCCT list.  Python's iteration over a ``TopTools_ListOfShape``
    costs about 0.2 ms whatever its length; ``First``/``Last``, or popping a copy, cost
    microseconds."""
    count = shapes.Size()
    if count <= 2:
        return [] if count == 0 else [shapes.First()] if count == 1 else [shapes.First(), shapes.Last()]
    rest = TopTools_ListOfShape()
    rest.Assign(shapes)
    items = []
    while not rest.IsEmpty():
        items.append(rest.First())
        rest.RemoveFirst()
    return items


class Adjacency:
    """The ancestor maps of one shape.

    Lists come in OCCT's exploration order of the shape, the order a ``TopExp_Explorer``
    over the whole shape meets them (so the first face of an edge is the one an explorer
    finds first), each sub-shape once, as it is oriented in the shape.
    """

    def __init__(self, shape: TopoDS_Shape) -> None:
        self.shape = shape
        self._edges: Optional[TopTools_IndexedMapOfShape] = None
        self._ancestors: dict = {}  # (kind, ancestor kind): the map, each made when first asked for
        self._vertex_points: Optional[np.ndarray] = None
        self._faces: Optional[TopTools_IndexedMapOfShape] = None

    @property
    def edges(self) -> TopTools_IndexedMapOfShape:
        """The shape's edges in ``subshapes`` order (mapped when first asked for)."""
        if self._edges is None:
            self._edges = self._mapped(TopAbs_EDGE)
        return self._edges

    def _mapped(self, kind) -> TopTools_IndexedMapOfShape:
        """The shape's sub-shapes of ``kind``, in ``subshapes`` order."""
        found = TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(self.shape, kind, found)
        return found

    def _ancestor_map(self, kind, ancestor) -> TopTools_IndexedDataMapOfShapeListOfShape:
        """Each sub-shape of ``kind`` with its ancestors of kind ``ancestor``; mapped when
        first asked for (a result's checks ask for edges' faces only: each map of a STEP
        part of 1018 faces costs about a millisecond)."""
        found = self._ancestors.get((kind, ancestor))
        if found is None:
            found = self._ancestors[(kind, ancestor)] = TopTools_IndexedDataMapOfShapeListOfShape()
            TopExp.MapShapesAndUniqueAncestors_s(self.shape, kind, ancestor, found)
        return found

    @property
    def _edge_faces(self) -> TopTools_IndexedDataMapOfShapeListOfShape:
        return self._ancestor_map(TopAbs_EDGE, TopAbs_FACE)

    @property
    def _vertex_edges(self) -> TopTools_IndexedDataMapOfShapeListOfShape:
        return self._ancestor_map(TopAbs_VERTEX, TopAbs_EDGE)

    @property
    def _vertex_faces(self) -> TopTools_IndexedDataMapOfShapeListOfShape:
        return self._ancestor_map(TopAbs_VERTEX, TopAbs_FACE)

    @staticmethod
    def _listed(data_map: TopTools_IndexedDataMapOfShapeListOfShape, key: TopoDS_Shape, cast) -> List:
        index = data_map.FindIndex(key)
        return [cast(s) for s in list_items(data_map.FindFromIndex(index))] if index else []

    def faces_of_edge(self, edge: TopoDS_Edge) -> List[TopoDS_Face]:
        return self._listed(self._edge_faces, edge, TopoDS.Face_s)

    def edges_at_vertex(self, vertex: TopoDS_Vertex) -> List[TopoDS_Edge]:
        return self._listed(self._vertex_edges, vertex, TopoDS.Edge_s)

    def faces_at_vertex(self, vertex: TopoDS_Vertex) -> List[TopoDS_Face]:
        return self._listed(self._vertex_faces, vertex, TopoDS.Face_s)

    def edge_index(self, edge: TopoDS_Shape) -> int:
        """The edge's index in the shape's edge list (``subshapes`` order), -1 if not there."""
        return self.edges.FindIndex(edge) - 1

    @property
    def faces(self) -> TopTools_IndexedMapOfShape:
        """The shape's faces in ``subshapes`` order (mapped when first asked for)."""
        if self._faces is None:
            self._faces = self._mapped(TopAbs_FACE)
        return self._faces

    def face_index(self, face: TopoDS_Shape) -> int:
        """The face's index in the shape's face list (``subshapes`` order), -1 if not there."""
        return self.faces.FindIndex(face) - 1

    def vertices_near(self, point: np.ndarray, tol: float) -> List[TopoDS_Vertex]:
        """The shape's vertices whose points lie within ``tol`` of ``point``."""
        if self._vertex_points is None:
            self._vertex_points = np.array([BRep_Tool.Pnt_s(TopoDS.Vertex_s(self._vertex_edges.FindKey(i))).Coord()
                                            for i in range(1, self._vertex_edges.Extent() + 1)]).reshape(-1, 3)
        close = np.flatnonzero(np.linalg.norm(self._vertex_points - np.asarray(point, dtype=float), axis=1) < tol)
        return [TopoDS.Vertex_s(self._vertex_edges.FindKey(int(i) + 1)) for i in close]


_caches: List["ShapeCache"] = []  # every ShapeCache, for forget


class ShapeCache:
    """What was made of a shape, for the shapes asked about lately: by OCCT's hash of the
    TShape and location (and ``extra``), found again only for a shape equal to the one
    it was made of (``IsEqual``: TShape, location and orientation; a shape of the same
    key, turned the other way, replaces it).  The newest ``kept`` are kept, until
    :func:`forget` empties every cache."""

    def __init__(self, kept: int) -> None:
        self.kept = kept
        self._entries: "OrderedDict[tuple, Tuple[TopoDS_Shape, object]]" = OrderedDict()
        _caches.append(self)

    def get(self, shape: TopoDS_Shape, make, extra: tuple = ()):
        key = (hash(shape),) + tuple(extra)
        found = self._entries.get(key)
        if found is not None and found[0].IsEqual(shape):
            self._entries.move_to_end(key)
            return found[1]
        made = make()
        self._entries.pop(key, None)  # the new one is newest
        self._entries[key] = (shape, made)
        while len(self._entries) > self.kept:
            self._entries.popitem(last=False)
        return made

    def clear(self) -> None:
        self._entries.clear()

    def __len__(self) -> int:
        return len(self._entries)


_cache = ShapeCache(_KEPT)


def adjacency(shape: TopoDS_Shape) -> Adjacency:
    """The maps of ``shape``, from the cache when it was asked about lately."""
    return _cache.get(shape, lambda: Adjacency(shape))


_boxes: "OrderedDict[int, Tuple[TopoDS_Shape, Tuple[float, ...]]]" = OrderedDict()


def face_boxes(faces: Sequence[TopoDS_Shape]) -> np.ndarray:
    """The faces' bounding boxes, (n, 6) rows of xmin, ymin, zmin, xmax, ymax, zmax, as
    ``BRepBndLib.Add`` gives them without triangulation (the edges' and the face's
    tolerances included); each computed once and then kept (by the face, which the cache
    holds, so that its address cannot be reused while the entry lives) until
    :func:`forget`."""
    rows = []
    for face in faces:
        key = hash(face)  # of the TShape and location: a face turned the other way has the same box
        found = _boxes.get(key)
        if found is None or not found[0].IsSame(face):
            box = Bnd_Box()
            BRepBndLib.Add_s(face, box, False)
            found = _boxes[key] = (face, box.Get())
        rows.append(found[1])
    while len(_boxes) > _BOXES_KEPT:
        _boxes.popitem(last=False)
    return np.array(rows, dtype=float).reshape(-1, 6)


def forget() -> None:
    """Empty the caches (the shapes they hold are let go)."""
    for cache in _caches:
        cache.clear()
    _boxes.clear()
def boxes_meet(boxes: FloatArray, pieces: FloatArray, block: int = 24, at_once: int = 10_000) -> FloatArray:
    """Which of the boxes, (n, 6) rows of xmin, ymin, zmin, xmax, ymax, zmax, meet at least
    one of the pieces' (m, 6), shape (n,) of bool.  Each run of ``block`` consecutive
    pieces (a tool's, along it) is first tried as the one box around them, so that a
    box far from a tool is compared with it once rather than with each of its pieces:
    the (n, m) comparison of 1018 faces with 384 pieces costs 19 ms.  Up to ``at_once``
    pairs (a box's six faces and four tools) are compared at once, which costs less
    than the loop over the runs (35 µs against 95)."""
    def overlap(a: FloatArray, b: FloatArray) -> FloatArray:
        return np.all(a[..., :3] <= b[..., 3:], axis=-1) & np.all(b[..., :3] <= a[..., 3:], axis=-1)

    if len(boxes) * len(pieces) <= at_once:
        return overlap(boxes[:, None, :], pieces[None, :, :]).any(axis=1)
    hit = np.zeros(len(boxes), dtype=bool)
    for start in range(0, len(pieces), block):
        run = pieces[start:start + block]
        around = np.r_[run[:, :3].min(axis=0), run[:, 3:].max(axis=0)]
        near = np.flatnonzero(~hit & overlap(boxes, around))
        if near.size:
            hit[near] = overlap(boxes[near, None, :], run[None, :, :]).any(axis=1)
    return hit
