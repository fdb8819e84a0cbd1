"""The ancestor maps (``adjacency``) against exploring, and the check of a solid where it changed.

``Adjacency`` must answer what a ``TopExp_Explorer`` over the whole shape finds: the
faces of an edge, the edges and faces at a vertex, each once, in the order the explorer
meets them and as they are oriented there.  ``valid_where_changed`` runs
``BRepCheck_Analyzer`` on the faces that changed and on their neighbours by a vertex, and
checks the shells whole: it must agree with the analyzer of the whole solid wherever a
fault lies in that region, and it leaves faults elsewhere to the caller.
"""

from __future__ import annotations

from pathlib import Path
from typing import List

import cadquery as cq
import numpy as np
import pytest
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeVertex
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepTools import BRepTools, BRepTools_ReShape
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FORWARD, TopAbs_FACE, TopAbs_SHELL, TopAbs_VERTEX, TopAbs_WIRE
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Shape, TopoDS_Shell, TopoDS_Solid
from OCP.TopTools import TopTools_IndexedMapOfShape, TopTools_ListOfShape
from OCP.gp import gp_Pnt, gp_Vec, gp_Vec2d

import cq_vrfillet as vr
from cq_vrfillet import adjacency as adjacency_module
from cq_vrfillet import assembly, laws, topology
from cq_vrfillet.adjacency import adjacency, list_items
from cq_vrfillet.region_check import changed_region
from cq_vrfillet.region_check import shells_closed, valid_where_changed
from cq_vrfillet.topology import _compound, subshapes

PART = Path("/work/shared/parts/11752.stp")


# -- shapes ------------------------------------------------------------------------------
def _box(length: float = 10.0) -> TopoDS_Shape:
    return cq.Workplane().box(length, 6, 4).val().wrapped


def _box_with_hole() -> TopoDS_Shape:
    return cq.Workplane().box(10, 6, 4).faces(">Z").workplane().hole(2.0).solids().val().wrapped


def _rounded_box_with_hole() -> TopoDS_Shape:
    """Planes, cylinders of OCCT's own fillets, and a hole: faces with two wires."""
    part = cq.Workplane().box(10, 6, 4).edges("|Z").fillet(1.0).faces(">Z").workplane().hole(2.0)
    return part.solids().val().wrapped


def _cylinder() -> TopoDS_Shape:
    """A cylinder: its side face meets its seam edge twice."""
    return cq.Workplane().circle(2.0).extrude(5.0).val().wrapped


@pytest.fixture(scope="module")
def part() -> cq.Shape:
    if not PART.exists():
        pytest.skip(f"{PART} not present")
    return cq.importers.importStep(str(PART)).val()


SOLIDS = {"box": _box, "rounded box with hole": _rounded_box_with_hole, "cylinder": _cylinder, "11752.stp": None}


@pytest.fixture(scope="module", params=list(SOLIDS))
def solid(request) -> TopoDS_Shape:
    make = SOLIDS[request.param]
    return make() if make else request.getfixturevalue("part").wrapped


def _center(shape: TopoDS_Shape) -> np.ndarray:
    return np.array(cq.Shape.cast(shape).Center().toTuple())


def _point(vertex: TopoDS_Shape) -> np.ndarray:
    return np.array(BRep_Tool.Pnt_s(TopoDS.Vertex_s(vertex)).Coord())


# -- what exploring finds ---------------------------------------------------------------
def _explore(shape: TopoDS_Shape, kind) -> List[TopoDS_Shape]:
    """Every sub-shape of ``kind`` as a ``TopExp_Explorer`` meets it, repeats included."""
    explorer = TopExp_Explorer(shape, kind)
    met = []
    while explorer.More():
        met.append(explorer.Current())
        explorer.Next()
    return met


class _Explored:
    """The ancestors of each sub-shape found by exploring the whole shape: in the order the
    explorer meets them, each once (by ``IsSame``), as the explorer gives them."""

    def __init__(self, shape: TopoDS_Shape, kind, ancestor_kind) -> None:
        self._index = TopTools_IndexedMapOfShape()  # IsSame -> a number, nothing more
        TopExp.MapShapes_s(shape, kind, self._index)
        self._ancestors: List[List[TopoDS_Shape]] = [[] for _ in range(self._index.Extent() + 1)]
        for ancestor in _explore(shape, ancestor_kind):
            for sub in _explore(ancestor, kind):
                listed = self._ancestors[self._index.FindIndex(sub)]
                if not any(a.IsSame(ancestor) for a in listed):
                    listed.append(ancestor)

    def __call__(self, sub: TopoDS_Shape) -> List[TopoDS_Shape]:
        return self._ancestors[self._index.FindIndex(sub)]


def _assert_same_list(found: List[TopoDS_Shape], explored: List[TopoDS_Shape], what: str) -> None:
    """The same shapes (``IsSame``) in the same order, each oriented the same: ``IsEqual``."""
    assert len(found) == len(explored), f"{what}: {len(found)} shapes where exploring finds {len(explored)}"
    for k, (a, b) in enumerate(zip(found, explored)):
        assert a.IsSame(b), f"{what}: item {k} is another shape than exploring finds"
        assert a.Orientation() == b.Orientation(), \
            f"{what}: item {k} is {a.Orientation()}, exploring finds {b.Orientation()}"


# -- Adjacency against exploring ----------------------------------------------------------
def test_faces_of_each_edge_are_those_exploring_finds(solid):
    table = adjacency(solid)
    explored = _Explored(solid, TopAbs_EDGE, TopAbs_FACE)
    edges = subshapes(solid, TopAbs_EDGE)
    for k, edge in enumerate(edges):
        faces = table.faces_of_edge(edge)
        assert all(f.ShapeType() == TopAbs_FACE for f in faces)
        _assert_same_list(faces, explored(edge), f"edge {k}")
        _assert_same_list(table.faces_of_edge(TopoDS.Edge_s(edge.Reversed())), explored(edge), f"edge {k} reversed")
    assert any(len(table.faces_of_edge(e)) == 2 for e in edges)


def test_a_seam_edge_lists_its_face_once():
    cylinder = _cylinder()
    side = next(f for f in subshapes(cylinder, TopAbs_FACE) if cq.Shape.cast(f).geomType() == "CYLINDER")
    met = _explore(side, TopAbs_EDGE)
    seam = next(e for e in met if sum(m.IsSame(e) for m in met) == 2)
    faces = adjacency(cylinder).faces_of_edge(seam)
    assert len(faces) == 1 and faces[0].IsSame(side)


def test_edges_and_faces_at_each_vertex_are_those_exploring_finds(solid):
    table = adjacency(solid)
    edges_explored = _Explored(solid, TopAbs_VERTEX, TopAbs_EDGE)
    faces_explored = _Explored(solid, TopAbs_VERTEX, TopAbs_FACE)
    for k, vertex in enumerate(subshapes(solid, TopAbs_VERTEX)):
        _assert_same_list(table.edges_at_vertex(vertex), edges_explored(vertex), f"edges at vertex {k}")
        _assert_same_list(table.faces_at_vertex(vertex), faces_explored(vertex), f"faces at vertex {k}")


def test_edge_index_is_the_index_in_subshapes(solid):
    table = adjacency(solid)
    for k, edge in enumerate(subshapes(solid, TopAbs_EDGE)):
        assert table.edge_index(edge) == k
        assert table.edge_index(edge.Reversed()) == k
    stranger = subshapes(_box(), TopAbs_EDGE)[0]
    assert table.edge_index(stranger) == -1 and table.faces_of_edge(stranger) == []


@pytest.mark.parametrize("tol", [1e-6, 2.5, 4.5])
def test_vertices_near_a_point_are_those_within_tol(solid, tol):
    """At each vertex's own point: that vertex, and exactly the vertices closer than tol."""
    table = adjacency(solid)
    index = TopTools_IndexedMapOfShape()  # IsSame -> its number in subshapes order, plus one
    TopExp.MapShapes_s(solid, TopAbs_VERTEX, index)
    vertices = subshapes(solid, TopAbs_VERTEX)
    points = np.array([_point(v) for v in vertices])
    for k, vertex in enumerate(vertices):
        near = table.vertices_near(points[k], tol)
        assert any(v.IsSame(vertex) for v in near), f"vertex {k} not found at its own point"
        found = sorted(index.FindIndex(v) - 1 for v in near)
        expected = np.flatnonzero(np.linalg.norm(points - points[k], axis=1) < tol).tolist()
        assert found == expected, f"vertex {k}: {found} found, {expected} within {tol}"


@pytest.mark.parametrize("count", [0, 1, 2, 5])
def test_list_items_in_order(count):
    shapes = [BRepBuilderAPI_MakeVertex(gp_Pnt(float(i), 0.0, 0.0)).Vertex() for i in range(count)]
    occt_list = TopTools_ListOfShape()
    for shape in shapes:
        occt_list.Append(shape)
    items = list_items(occt_list)
    assert len(items) == count and all(a.IsEqual(b) for a, b in zip(items, shapes))
    assert occt_list.Size() == count  # the list itself is left as it was


# -- the cache ------------------------------------------------------------------------------
def test_the_maps_of_a_shape_are_built_once():
    box = _box()
    table = adjacency(box)
    assert adjacency(box) is table
    assert adjacency(TopoDS.Solid_s(box)) is table  # another Python object, the same shape


def test_a_shape_turned_over_has_maps_of_its_own():
    """The cache's key ignores orientation (OCCT's hash); the maps of a reversed solid list
    its faces reversed, as exploring it does, and the solid's own maps are rebuilt right."""
    box = _box()
    turned = box.Reversed()
    assert hash(turned) == hash(box)
    for shape in (box, turned, box):
        explored = _Explored(shape, TopAbs_EDGE, TopAbs_FACE)
        table = adjacency(shape)
        assert table.shape.IsEqual(shape)
        for k, edge in enumerate(subshapes(shape, TopAbs_EDGE)):
            _assert_same_list(table.faces_of_edge(edge), explored(edge), f"edge {k}")


def test_the_oldest_shape_is_evicted_and_answers_stay_right():
    kept = adjacency_module._KEPT
    boxes = [_box(5.0 + i) for i in range(kept + 1)]
    tables = [adjacency(b) for b in boxes[:kept]]
    assert all(adjacency(b) is t for b, t in zip(boxes[:kept], tables))  # all kept, in the same order
    adjacency(boxes[kept])  # one more: the oldest, boxes[0], goes
    assert adjacency(boxes[kept - 1]) is tables[kept - 1]
    rebuilt = adjacency(boxes[0])
    assert rebuilt is not tables[0]
    explored = _Explored(boxes[0], TopAbs_EDGE, TopAbs_FACE)
    for table in (rebuilt, tables[0]):  # the new maps and the evicted ones, which hold their shape
        for k, edge in enumerate(subshapes(boxes[0], TopAbs_EDGE)):
            _assert_same_list(table.faces_of_edge(edge), explored(edge), f"edge {k}")


# -- the check where a solid changed --------------------------------------------------------
def _with_face_rebuilt(shape: TopoDS_Shape, face: TopoDS_Shape, shift: float = 0.0) -> TopoDS_Shape:
    """``shape`` with ``face`` replaced by a new face on its surface moved ``shift`` along z,
    bounded by the same wire: a new face on the same edges and vertices, every other face
    the same TShape as in ``shape``."""
    assert len(subshapes(face, TopAbs_WIRE)) == 1
    forward = TopoDS.Face_s(face.Oriented(TopAbs_FORWARD))  # the new face is made forward, so is the one replaced
    surface = BRep_Tool.Surface_s(forward).Translated(gp_Vec(0.0, 0.0, shift))
    rebuilt = BRepBuilderAPI_MakeFace(surface, BRepTools.OuterWire_s(forward), True).Face()
    reshape = BRepTools_ReShape()
    reshape.Replace(forward, rebuilt)
    return reshape.Apply(shape)


def _shift_pcurve(edge: TopoDS_Shape, face: TopoDS_Shape, du: float, dv: float) -> None:
    """Move ``edge``'s pcurve on ``face`` off the edge's 3-D curve, in place: the edge's
    TShape is changed in every shape that holds it."""
    edge, face = TopoDS.Edge_s(edge), TopoDS.Face_s(face)
    pcurve = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0)
    BRep_Builder().UpdateEdge(edge, pcurve.Translated(gp_Vec2d(du, dv)), face, BRep_Tool.Tolerance_s(edge))


def _new_faces(shape: TopoDS_Shape, before: TopoDS_Shape) -> List[TopoDS_Shape]:
    old = subshapes(before, TopAbs_FACE)
    return [f for f in subshapes(shape, TopAbs_FACE) if not any(f.IsSame(o) for o in old)]


def _contains(faces: List[TopoDS_Shape], face: TopoDS_Shape) -> bool:
    return any(f.IsSame(face) for f in faces)


def _face_at(shape: TopoDS_Shape, axis: int, side: float) -> TopoDS_Shape:
    """The face of ``shape`` whose centre lies farthest along ``side`` × the axis."""
    return max(subshapes(shape, TopAbs_FACE), key=lambda f: side * _center(f)[axis])


def _recording_checks(monkeypatch) -> list:
    """Every (shape, before, answer) the insertions ask of ``valid_where_changed``: the
    real function, called where the package calls it.  Where the caller names the new
    faces (the in-place insertion), they are the faces of ``shape`` that ``before`` does
    not have, each once, as ``shape`` holds them (the same orientation)."""
    calls = []
    check = topology.valid_where_changed

    def recorded(shape, before, shells_known=False, edges_kept=False, new_faces=None):
        if new_faces is not None:
            found = _new_faces(shape, before)
            assert len(new_faces) == len(found)
            for face in found:
                (named,) = [f for f in new_faces if f.IsSame(face)]
                assert named.Orientation() == face.Orientation()
        answer = check(shape, before, shells_known, edges_kept, new_faces)
        calls.append((shape, before, answer))
        return answer

    monkeypatch.setattr(topology, "valid_where_changed", recorded)  # the in-place path's and the split's
    monkeypatch.setattr(assembly, "valid_where_changed", recorded)  # the sewn path's
    return calls


def test_a_fillet_is_valid_where_changed_and_as_a_whole(monkeypatch):
    """The pair each insertion checks (the solid before it, the sewn one after): valid
    where changed and by the analyzer of the whole solid; the region holds every new face."""
    calls = _recording_checks(monkeypatch)
    box = cq.Workplane().box(10, 6, 4)
    result = vr.vr_fillet(box.val(), box.edges(">Z and >X").vals(), laws.arc_length(1.0))
    assert BRepCheck_Analyzer(result).IsValid()
    assert len(calls) == 1, f"{len(calls)} calls of topology.valid_where_changed, one insertion expected"
    shape, before, answer = calls[0]
    assert answer is True and BRepCheck_Analyzer(shape).IsValid()
    region = changed_region(shape, before)
    new = _new_faces(shape, before)
    assert new and all(_contains(region, f) for f in new)


def test_a_fillet_of_the_real_part_is_checked_on_a_few_faces(part, monkeypatch):
    """One hole rim of the 1018-face part: the check covers the faces at the rim only, and
    says valid as the analyzer of the whole solid does."""
    rim = next(e for e in part.Edges() if e.geomType() == "CIRCLE" and e.IsClosed() and e.radius() > 1.0
               and {cq.Shape.cast(f).geomType() for f in adjacency(part.wrapped).faces_of_edge(e.wrapped)}
               == {"PLANE", "CYLINDER"})
    calls = _recording_checks(monkeypatch)
    vr.vr_fillet(part, [rim], laws.constant(0.3))
    assert len(calls) == 1, f"{len(calls)} calls of topology.valid_where_changed, one insertion expected"
    shape, before, answer = calls[0]
    region = changed_region(shape, before)
    assert answer is True and BRepCheck_Analyzer(shape).IsValid()
    assert len(region) < 20 < len(subshapes(shape, TopAbs_FACE))


def test_a_rebuilt_face_as_it_was_is_valid():
    """The construction the next tests corrupt: a box whose top face is a new face on the
    same surface and edges.  Valid both ways; the region is the top and the four sides."""
    box = _box()
    after = _with_face_rebuilt(box, _face_at(box, 2, 1.0))
    region = changed_region(after, box)
    assert valid_where_changed(after, box) and BRepCheck_Analyzer(after).IsValid()
    assert len(_new_faces(after, box)) == 1 and len(region) == 5
    assert not _contains(region, _face_at(box, 2, -1.0))


@pytest.mark.parametrize("fault", ["surface moved 0.1 off its edges", "pcurve moved 0.1 off its edge"])
def test_a_faulty_new_face_is_caught(fault):
    box = _box()
    top = _face_at(box, 2, 1.0)
    after = _with_face_rebuilt(box, top, shift=0.1 if fault.startswith("surface") else 0.0)
    (new_top,) = _new_faces(after, box)
    if fault.startswith("pcurve"):
        _shift_pcurve(subshapes(new_top, TopAbs_EDGE)[0], new_top, 0.1, 0.1)
    assert not BRepCheck_Analyzer(after).IsValid()
    assert not valid_where_changed(after, box)


def test_an_unchanged_neighbour_corrupted_in_place_is_caught():
    """A side face the change did not rebuild (its TShape is the one ``before`` has), which
    shares a vertex with the new top, gets a bad pcurve on its bottom edge, an edge no new
    face has: OCCT's updates in place reach such faces, so they are in the region.  The
    new face alone passes the analyzer; the region does not."""
    box = _box()
    after = _with_face_rebuilt(box, _face_at(box, 2, 1.0))
    (new_top,) = _new_faces(after, box)
    side = _face_at(after, 0, 1.0)
    assert _contains(subshapes(box, TopAbs_FACE), side)  # unchanged
    assert any(v.IsSame(w) for v in subshapes(side, TopAbs_VERTEX) for w in subshapes(new_top, TopAbs_VERTEX))
    bottom_edge = min(subshapes(side, TopAbs_EDGE), key=lambda e: _center(e)[2])
    assert not _contains(subshapes(new_top, TopAbs_EDGE), bottom_edge)
    assert valid_where_changed(after, box)
    _shift_pcurve(bottom_edge, side, 0.1, 0.1)
    assert _contains(changed_region(after, box), side)
    assert BRepCheck_Analyzer(_compound([new_top])).IsValid()
    assert not BRepCheck_Analyzer(after).IsValid()
    assert not valid_where_changed(after, box)


def test_a_fault_far_from_the_change_is_not_reported():
    """The intended contract: faces the operation did not touch, and that share no vertex
    with a face it made, are the caller's, as they were; a fault there (a bad seam pcurve
    on the hole, here) is not this check's business.  The analyzer of the whole solid sees
    it; ``valid_where_changed`` does not look there."""
    holed = _box_with_hole()
    after = _with_face_rebuilt(holed, _face_at(holed, 0, 1.0))
    (new_side,) = _new_faces(after, holed)
    hole = next(f for f in subshapes(after, TopAbs_FACE) if cq.Shape.cast(f).geomType() == "CYLINDER")
    assert not any(v.IsSame(w) for v in subshapes(hole, TopAbs_VERTEX) for w in subshapes(new_side, TopAbs_VERTEX))
    seam = next(e for e in subshapes(hole, TopAbs_EDGE) if BRep_Tool.IsClosed_s(TopoDS.Edge_s(e), TopoDS.Face_s(hole)))
    edge, face = TopoDS.Edge_s(seam), TopoDS.Face_s(hole)
    forward = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0)
    backward = BRep_Tool.CurveOnSurface_s(TopoDS.Edge_s(edge.Reversed()), face, 0.0, 0.0)
    BRep_Builder().UpdateEdge(edge, forward.Translated(gp_Vec2d(0.1, 0.0)), backward.Translated(gp_Vec2d(0.1, 0.0)),
                              face, BRep_Tool.Tolerance_s(edge))
    assert not _contains(changed_region(after, holed), hole)
    assert not BRepCheck_Analyzer(after).IsValid()
    assert valid_where_changed(after, holed)


def test_a_void_of_the_wrong_sense_is_caught():
    """A box with a cubic void, one face of the void rebuilt, and the void's shell turned
    (matter inside the void): the analyzer of the whole solid refuses it."""
    before = cq.Workplane().box(10, 10, 10).cut(cq.Workplane().box(4, 4, 4)).solids().val().wrapped
    void_before = min(subshapes(before, TopAbs_SHELL), key=lambda s: cq.Shape.cast(s).BoundingBox().xlen)
    after = _with_face_rebuilt(before, _face_at(void_before, 2, 1.0))
    outer, void = sorted(subshapes(after, TopAbs_SHELL), key=lambda s: -cq.Shape.cast(s).BoundingBox().xlen)
    assert valid_where_changed(after, before) and BRepCheck_Analyzer(after).IsValid()
    assert all(_contains(subshapes(void, TopAbs_FACE), f) for f in _new_faces(after, before))
    turned = TopoDS_Solid()
    builder = BRep_Builder()
    builder.MakeSolid(turned)
    builder.Add(turned, outer)
    builder.Add(turned, void.Reversed())
    assert not BRepCheck_Analyzer(turned).IsValid()
    assert not valid_where_changed(turned, before)


# -- shells ------------------------------------------------------------------------------------
def _shell(faces: List[TopoDS_Shape]) -> TopoDS_Shell:
    shell = TopoDS_Shell()
    builder = BRep_Builder()
    builder.MakeShell(shell)
    for face in faces:
        builder.Add(shell, face)
    return shell


def _solid(shell: TopoDS_Shell) -> TopoDS_Solid:
    solid = TopoDS_Solid()
    builder = BRep_Builder()
    builder.MakeSolid(solid)
    builder.Add(solid, shell)
    return solid


def test_shells_closed_of_a_closed_solid():
    faces = subshapes(_box(), TopAbs_FACE)
    assert shells_closed(_box()) and shells_closed(_solid(_shell(faces)))


def test_shells_closed_of_a_shell_with_a_face_removed():
    faces = subshapes(_box(), TopAbs_FACE)
    assert not shells_closed(_shell(faces[1:]))
    assert not shells_closed(_solid(_shell(faces[1:])))
    assert not BRepCheck_Analyzer(_solid(_shell(faces[1:]))).IsValid()


def test_shells_closed_of_a_shell_with_a_face_turned():
    faces = subshapes(_box(), TopAbs_FACE)
    turned = _solid(_shell([faces[0].Reversed()] + faces[1:]))
    assert not shells_closed(turned) and not BRepCheck_Analyzer(turned).IsValid()


def test_vr_fillet_lets_the_callers_shape_go_and_does_not_trust_old_maps(monkeypatch):
    """vr_fillet empties the cache as it starts and ends: no shape of the call (the
    caller's included) is held after it, and maps made before it (of a shape a caller
    might since have changed in place) are not used in it."""
    box = cq.Workplane().box(6, 4, 2).val()
    stale = adjacency(box.wrapped)
    assert adjacency_module._cache
    seen = []
    original = adjacency_module.Adjacency.__init__

    def recording(self, shape):
        seen.append(shape)
        original(self, shape)

    monkeypatch.setattr(adjacency_module.Adjacency, "__init__", recording)
    vr.vr_fillet(box, [box.Edges()[0]], laws.constant(0.5))
    assert not adjacency_module._cache
    assert any(shape.IsEqual(box.wrapped) for shape in seen)  # rebuilt in the call, not the stale one
    assert adjacency(box.wrapped) is not stale
