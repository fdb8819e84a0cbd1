"""``valid_where_changed`` on faces of many wires: what it checks of them, and that it still
refuses what the analyzer of the whole face refuses where the change could reach.

A plate with six holes (top and bottom faces of seven wires, more than ``_FEW_WIRES``)
stands in for the 90-wire plates of 11752.stp.  An untouched plate beside a new face is
checked on the wires through the vertices it shares with that face; a new plate whose
wires are mostly the old plate's edges has its new wires checked against the outer wire
and the old wires near them, and its other old wires in its context, not all pairs
again.  Every fault below is put into a copy made for the test.
"""

from __future__ import annotations

from pathlib import Path

import cadquery as cq
import pytest
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakePolygon
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepTools import BRepTools_ReShape
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_VERTEX
from OCP.TopoDS import TopoDS, TopoDS_Iterator, TopoDS_Shape, TopoDS_Shell, TopoDS_Solid, TopoDS_Wire
from OCP.gp import gp_Ax2, gp_Circ, gp_Dir, gp_Pnt

import cq_vrfillet as vr
from cq_vrfillet import laws
from cq_vrfillet.brep import compound as _compound
from cq_vrfillet.brep import subshapes
from cq_vrfillet.region_check import _region_checks, _surface_at, _wires, changed_region, valid_where_changed

from test_adjacency import _center, _contains, _face_at, _new_faces, _recording_checks, _shift_pcurve, \
    _with_face_rebuilt

PART = Path("/work/shared/parts/11752.stp")
HOLES = [(x, y) for x in (-10.0, 0.0, 10.0) for y in (-5.0, 5.0)]  # radius 1.5, in a 40 x 30 plate


def _plate() -> TopoDS_Shape:
    """A 40 x 30 x 4 plate through which six holes of radius 1.5 go: its top and bottom
    faces have seven wires each."""
    plate = cq.Workplane().box(40, 30, 4).faces(">Z").workplane().pushPoints(HOLES).hole(3.0)
    return plate.solids().val().wrapped


def _before_and_after():
    """The plate, and the plate whose +x side is a new face on the same edges: the top and
    bottom are untouched neighbours of it, sharing its top (bottom) edge and two vertices."""
    plate = _plate()
    after = _with_face_rebuilt(plate, _face_at(plate, 0, 1.0))
    return plate, after


def _piece_for(checks, face: TopoDS_Shape) -> TopoDS_Shape:
    """The face the analyzer gets for ``face``: itself or a face on its surface holding
    some of its wires (same surface handle and location)."""
    surface = _surface_at(TopoDS.Face_s(face))[0]
    pieces = [f for f in checks.analysed if _surface_at(TopoDS.Face_s(f))[0] == surface]
    assert len(pieces) == 1
    return pieces[0]


def _top(shape: TopoDS_Shape) -> TopoDS_Shape:
    return _face_at(shape, 2, 1.0)


# -- an untouched neighbour of many wires ---------------------------------------------------------
def test_an_untouched_plate_is_checked_on_its_border_wire():
    """The top is an untouched neighbour of seven wires: the analyzer gets its outer wire
    alone (the one through the vertices it shares with the new side), and the six holes,
    away from that wire, are only classified inside it, one point each."""
    before, after = _before_and_after()
    top = _top(after)
    assert _contains(subshapes(before, TopAbs_FACE), top) and len(_wires(top)) == 7
    checks = _region_checks(after, before, _face_map(before))
    assert len(_wires(_piece_for(checks, top))) == 1
    assert [len(wires) for face, outer, wires in checks.inside if face.IsSame(top)] == [6]
    assert valid_where_changed(after, before) and BRepCheck_Analyzer(after).IsValid()


def _border_edge(before: TopoDS_Shape, after: TopoDS_Shape) -> TopoDS_Shape:
    """The edge the new side shares with the untouched top."""
    (side,) = _new_faces(after, before)
    top_edges = subshapes(_top(after), TopAbs_EDGE)
    return next(e for e in subshapes(side, TopAbs_EDGE) if _contains(top_edges, e))


def _faulty(fault: str) -> tuple:
    """(before, after) with one fault on the top's border, where only the top sees it: its
    pcurve of the shared edge, or where it puts a shared vertex on its surface."""
    before, after = _before_and_after()
    top = _top(after)
    edge = _border_edge(before, after)
    if fault == "pcurve 0.1 off the shared edge":
        _shift_pcurve(edge, top, 0.1, 0.1)
    elif fault == "pcurve 1e-9 off the shared edge":  # within the edge's tolerance (1e-7)
        _shift_pcurve(edge, top, 1e-9, 0.0)
    elif fault == "shared vertex 1e-3 off its point on the top":
        vertex = TopoDS.Vertex_s(subshapes(edge, TopAbs_VERTEX)[0])
        uv = BRep_Tool.Parameters_s(vertex, TopoDS.Face_s(top))
        BRep_Builder().UpdateVertex(vertex, uv.X() + 1e-3, uv.Y(), TopoDS.Face_s(top), BRep_Tool.Tolerance_s(vertex))
    elif fault == "shared vertex 1e-5 off, tolerance 1e-7":  # too small a tolerance for where its edges end
        vertex = TopoDS.Vertex_s(subshapes(edge, TopAbs_VERTEX)[0])
        point = BRep_Tool.Pnt_s(vertex)
        BRep_Builder().UpdateVertex(vertex, gp_Pnt(point.X(), point.Y() + 1e-5, point.Z()), BRep_Tool.Tolerance_s(vertex))
    return before, after


FAULTS = ["pcurve 0.1 off the shared edge", "shared vertex 1e-3 off its point on the top",
          "shared vertex 1e-5 off, tolerance 1e-7"]


@pytest.mark.parametrize("fault", FAULTS)
def test_a_fault_on_the_border_of_an_untouched_plate_is_caught(fault):
    """Faults an update in place could leave on the top's border, which the new side's own
    checks do not all see: each is refused, as the analyzer of the whole solid refuses it."""
    before, after = _faulty(fault)
    assert not BRepCheck_Analyzer(after).IsValid()
    assert not valid_where_changed(after, before)


@pytest.mark.parametrize("fault", FAULTS + ["pcurve 1e-9 off the shared edge", None])
def test_on_an_untouched_plate_the_border_check_says_what_the_whole_face_check_says(fault):
    """For the untouched top, whose faces, wires, edges and vertices are ``before``'s but for
    what its border may have had changed: the analyzer of the whole region (the check this
    replaces) and the border check agree, faulty or not."""
    before, after = _faulty(fault) if fault else _before_and_after()
    region = changed_region(after, before)
    assert valid_where_changed(after, before) == BRepCheck_Analyzer(_compound(region)).IsValid()


def test_a_fault_on_an_untouched_plate_away_from_the_change_is_not_looked_at():
    """A hole wire of the untouched top has no vertex of the new side: the check does not
    look at it (a fault there is ``before``'s own, as ``test_a_fault_far_from_the_change_is_not_reported``
    has it), where the analyzer of the whole region did."""
    before, after = _before_and_after()
    top = _top(after)
    hole = next(e for e in subshapes(top, TopAbs_EDGE) if abs(_center(e)[0] + 10.0) < 1e-6)
    _shift_pcurve(hole, top, 0.1, 0.1)
    assert not BRepCheck_Analyzer(_compound(changed_region(after, before))).IsValid()
    assert valid_where_changed(after, before)


# -- a new face of many wires ------------------------------------------------------------------
def _same_edges(wire: TopoDS_Shape) -> TopoDS_Wire:
    """A new wire of the same edges, turned the same ways (as the splitter rebuilds wires)."""
    copy = TopoDS_Wire()
    builder = BRep_Builder()
    builder.MakeWire(copy)
    iterator = TopoDS_Iterator(wire, False, False)
    while iterator.More():
        builder.Add(copy, iterator.Value())
        iterator.Next()
    copy.Orientation(wire.Orientation())
    return copy


def _circle_wire(x: float, y: float, radius: float, z: float = 2.0) -> TopoDS_Shape:
    edge = BRepBuilderAPI_MakeEdge(gp_Circ(gp_Ax2(gp_Pnt(x, y, z), gp_Dir(0, 0, 1)), radius)).Edge()
    wire = TopoDS_Wire()
    builder = BRep_Builder()
    builder.MakeWire(wire)
    builder.Add(wire, edge)
    return wire


def _rectangle_wire(x0: float, y0: float, x1: float, y1: float, z: float = 2.0) -> TopoDS_Shape:
    polygon = BRepBuilderAPI_MakePolygon()
    for x, y in ((x0, y0), (x1, y0), (x1, y1), (x0, y1)):
        polygon.Add(gp_Pnt(x, y, z))
    polygon.Close()
    return polygon.Wire()


def _new_top(before: TopoDS_Shape, extra: TopoDS_Shape = None, outer: TopoDS_Shape = None) -> TopoDS_Shape:
    """``before`` whose top is a new face on the same surface (the same handle, location and
    sense) with new wires of the old edges, and with one more wire, or with another outer
    wire: each new wire turned the way that makes the face valid when nothing crosses.  The
    shell is open along a new wire's edges (no face behind them): call with ``shells_known``."""
    top = TopoDS.Face_s(_top(before))
    old_outer = max(_wires(top), key=lambda w: len(subshapes(w, TopAbs_EDGE)))
    kept = [w for w in _wires(top) if outer is None or not w.IsSame(old_outer)]

    def build(new_wire):
        face = TopoDS.Face_s(top.EmptyCopied())
        builder = BRep_Builder()
        for wire in kept:
            builder.Add(face, _same_edges(wire))
        if new_wire is not None:
            builder.Add(face, new_wire)
        return face

    new = extra if extra is not None else outer
    faces = [build(new), build(new.Reversed())] if new is not None else [build(None)]
    face = next((f for f in faces if BRepCheck_Analyzer(f).IsValid()), faces[0])
    reshape = BRepTools_ReShape()
    reshape.Replace(top, face)
    return reshape.Apply(before)


def _oriented_like_valid(wire_maker, good_args, bad_args):
    """The new wire at ``bad_args``, turned as the one at ``good_args`` must be for a valid
    face (the crossing face is invalid either way, so its sense is taken from the good one)."""
    before = _plate()
    good = _new_top(before, extra=wire_maker(*good_args))
    new_wire = next(w for w in _wires(_top(good)) if not any(
        e.IsSame(o) for e in subshapes(w, TopAbs_EDGE) for o in subshapes(before, TopAbs_EDGE)))
    sense = new_wire.Orientation()
    bad = wire_maker(*bad_args)
    return before, good, bad.Oriented(sense)


def test_a_new_plate_is_checked_on_its_new_wire_the_outer_and_nearby_holes():
    """A new top with the old edges and one more hole wire, in the clear: valid, and the
    analyzer gets the new wire with the outer wire only; the six old holes are checked in
    the face's context, not against each other again."""
    before, after, _ = _oriented_like_valid(_circle_wire, (-15.0, 0.0, 1.0), (0.0, 0.0, 1.0))
    top = _top(after)
    assert not _contains(subshapes(before, TopAbs_FACE), top) and len(_wires(top)) == 8
    assert BRepCheck_Analyzer(top).IsValid()
    checks = _region_checks(after, before, _face_map(before))
    assert len(_wires(_piece_for(checks, top))) == 2
    assert [len(wires) for face, wires in checks.in_context if face.IsSame(top)] == [6]
    assert valid_where_changed(after, before, shells_known=True)


def test_a_fault_on_an_old_hole_of_the_new_plate_is_caught():
    """The six old holes of the new top are checked in its context, not against each other:
    a hole edge whose pcurve on the top's surface is 0.1 off (the pcurve the old top had
    too: same surface) is refused, as the analyzer of the whole face refuses it."""
    before, after, _ = _oriented_like_valid(_circle_wire, (-15.0, 0.0, 1.0), (0.0, 0.0, 1.0))
    top = _top(after)
    hole = next(e for e in subshapes(top, TopAbs_EDGE) if abs(_center(e)[0] - 10.0) < 1e-6)
    assert valid_where_changed(after, before, shells_known=True)
    _shift_pcurve(hole, top, 0.1, 0.1)
    assert not BRepCheck_Analyzer(top).IsValid()
    assert not valid_where_changed(after, before, shells_known=True)


def test_a_new_wire_crossing_an_old_hole_is_caught():
    """The new hole wire crosses the old hole at (-10, -5): the whole face's analyzer says
    the wires intersect, and so must the check that sees the new wire against the holes
    whose boxes meet its box only."""
    from OCP.BRepCheck import BRepCheck_Face, BRepCheck_IntersectingWires

    before, _, crossing = _oriented_like_valid(_circle_wire, (-15.0, 0.0, 1.0), (-10.0, -3.0, 1.0))
    after = _new_top(before, extra=crossing)
    top = TopoDS.Face_s(_top(after))
    assert BRepCheck_Face(top).IntersectWires() == BRepCheck_IntersectingWires
    checks = _region_checks(after, before, _face_map(before))
    assert len(_wires(_piece_for(checks, top))) == 3  # the new wire, the outer wire, the hole it crosses
    assert not valid_where_changed(after, before, shells_known=True)


def test_a_new_outer_wire_holding_the_old_holes_is_valid():
    """A new top whose outer wire is a smaller rectangle round all six holes: the analyzer
    gets that wire alone, and each hole is classified inside it by one point."""
    before = _plate()
    after = _new_top(before, outer=_rectangle_wire(-18.0, -12.0, 18.0, 12.0))
    top = _top(after)
    assert BRepCheck_Analyzer(top).IsValid()
    checks = _region_checks(after, before, _face_map(before))
    assert len(_wires(_piece_for(checks, top))) == 1
    assert [len(wires) for face, outer, wires in checks.inside if face.IsSame(top)] == [6]
    assert valid_where_changed(after, before, shells_known=True)


def test_a_new_outer_wire_leaving_an_old_hole_outside_is_caught():
    """The new outer rectangle stops at x = 5: the two holes at x = 10 lie outside it, far
    from its edges (so the analyzer does not get them); the face is invalid, and the check
    must find them outside."""
    before = _plate()
    good = _new_top(before, outer=_rectangle_wire(-18.0, -12.0, 18.0, 12.0))
    sense = next(w for w in _wires(_top(good)) if len(subshapes(w, TopAbs_EDGE)) == 4).Orientation()
    after = _new_top(before, outer=_rectangle_wire(-18.0, -12.0, 5.0, 12.0).Oriented(sense))
    top = _top(after)
    assert not BRepCheck_Analyzer(top).IsValid()
    checks = _region_checks(after, before, _face_map(before))
    assert len(_wires(_piece_for(checks, top))) == 1
    assert not valid_where_changed(after, before, shells_known=True)


# -- the real part ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def part() -> cq.Shape:
    if not PART.exists():
        pytest.skip(f"{PART} not present")
    return cq.importers.importStep(str(PART)).val()


def test_ten_rims_of_the_real_part_are_checked_on_few_wires(part, monkeypatch):
    """The ten hole rims of 11752.stp (two insertions; the region holds the two 90-wire
    plates, untouched in the first, cut in the second): each check says valid as the
    analyzer of the whole solid does, and gives the analyzer no face of more than a few
    wires (it had the two plates whole: 80 and 150 ms of the 110 and 180)."""
    from test_real_part import _rims

    calls = _recording_checks(monkeypatch)
    result = vr.vr_fillet(part, _rims(part, 10), laws.constant(0.3))
    assert BRepCheck_Analyzer(result).IsValid()
    assert len(calls) == 2
    for shape, before, answer in calls:
        assert answer is True and BRepCheck_Analyzer(shape).IsValid()
        checks = _region_checks(shape, before, _face_map(before))
        assert max(len(_wires(f)) for f in changed_region(shape, before)) == 90
        assert max(len(_wires(f)) for f in checks.analysed) < 10


def _face_map(shape: TopoDS_Shape):
    from OCP.TopExp import TopExp
    from OCP.TopTools import TopTools_IndexedMapOfShape

    faces = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, faces)
    return faces


# -- the in-place insertion keeps before's edges and vertices ------------------------------------
_REPRESENTATION_PARTS = ("Curve3D", "PCurve", "PCurve2", "Surface", "Surface2", "Curve", "Polygon3D",
                         "Polygon", "Polygon2", "Triangulation", "PolygonOnTriangulation", "Continuity",
                         "Parameter", "Parameter2", "First", "Last")


def _representation(rep) -> list:
    """A curve or point representation of a TShape: its type and whatever of its parts it
    has, handles as the objects OCP gives (held, so a replaced handle is another object)."""
    parts = [type(rep).__name__, rep.Location()]
    for name in _REPRESENTATION_PARTS:
        method = getattr(rep, name, None)
        if method is None:
            continue
        try:
            parts.append((name, method()))
        except Exception:  # noqa: BLE001 - OCCT's "not this kind of representation"
            parts.append((name, None))
    return parts


def _edge_and_vertex_state(shape: TopoDS_Shape) -> dict:
    """Every edge's and vertex's TShape data in ``shape``: tolerance, flags, the point of a
    vertex, and each curve (point) representation (:func:`_representation`)."""
    state = {}
    for edge in subshapes(shape, TopAbs_EDGE):
        tshape = edge.TShape()
        state[("edge", hash(edge))] = [tshape.Tolerance(), tshape.SameParameter(), tshape.SameRange(),
                                       tshape.Degenerated(), [_representation(r) for r in tshape.Curves()]]
    for vertex in subshapes(shape, TopAbs_VERTEX):
        tshape = vertex.TShape()
        state[("vertex", hash(vertex))] = [tshape.Tolerance(), tshape.Pnt().Coord(),
                                           [_representation(r) for r in tshape.Points()]]
    return state


def _same(a, b) -> bool:
    """Equal states: numbers, flags and enums equal, handles the same objects, locations equal."""
    if isinstance(a, (list, tuple)):
        return isinstance(b, (list, tuple)) and len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, (bool, int, float, str, type(None))) or hasattr(type(a), "__members__"):  # enums too
        return a == b
    if hasattr(a, "IsEqual") and type(a).__name__ == "TopLoc_Location":
        return type(b) is type(a) and a.IsEqual(b)
    return a is b


def _changed_entries(before: dict, after: dict) -> list:
    return [key for key in before if key not in after or not _same(before[key], after[key])]


def test_the_state_snapshot_sees_updates_in_place():
    """The snapshot below is blind to nothing an update in place does: a pcurve replaced, an
    edge's or a vertex's tolerance raised, a vertex moved, each shows as a change."""
    box = cq.Workplane().box(10, 6, 4).val().wrapped
    before = _edge_and_vertex_state(box)
    assert _changed_entries(before, _edge_and_vertex_state(box)) == []
    edge = TopoDS.Edge_s(subshapes(box, TopAbs_EDGE)[0])
    face = TopoDS.Face_s(next(f for f in subshapes(box, TopAbs_FACE) if _contains(subshapes(f, TopAbs_EDGE), edge)))
    _shift_pcurve(edge, face, 0.0, 0.0)  # the same curve as a new object
    assert _changed_entries(before, _edge_and_vertex_state(box)) == [("edge", hash(edge))]
    box = cq.Workplane().box(10, 6, 4).val().wrapped
    before = _edge_and_vertex_state(box)
    edge, vertex = TopoDS.Edge_s(subshapes(box, TopAbs_EDGE)[1]), TopoDS.Vertex_s(subshapes(box, TopAbs_VERTEX)[2])
    BRep_Builder().UpdateEdge(edge, 2e-7)
    BRep_Builder().UpdateVertex(vertex, 2e-7)
    assert sorted(_changed_entries(before, _edge_and_vertex_state(box))) == sorted(
        [("edge", hash(edge)), ("vertex", hash(vertex))])
    box = cq.Workplane().box(10, 6, 4).val().wrapped
    before = _edge_and_vertex_state(box)
    vertex = TopoDS.Vertex_s(subshapes(box, TopAbs_VERTEX)[3])
    point = BRep_Tool.Pnt_s(vertex)
    BRep_Builder().UpdateVertex(vertex, gp_Pnt(point.X() + 1e-9, point.Y(), point.Z()), BRep_Tool.Tolerance_s(vertex))
    assert _changed_entries(before, _edge_and_vertex_state(box)) == [("vertex", hash(vertex))]


def _in_place_cases():
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
    import bracket as bracket_example
    from test_fillet import box_edge, cylinder_on_plate_ring, l_block_inner_edge, rib_toe, top_ring

    def selected(make):
        def prepare():
            workplane = make()
            return workplane.findSolid().wrapped, [e.wrapped for e in workplane.vals()], 1.0
        return prepare

    def bracket():
        part = bracket_example.bracket()
        return (part.val().wrapped, [part.edges(bracket_example.Near(p)).val().wrapped
                                     for p in bracket_example.EDGES.values()], 1.414)

    return {"box edge": selected(box_edge), "concave L edge": selected(l_block_inner_edge),
            "rib toe": selected(rib_toe), "cylinder top ring": selected(top_ring),
            "cylinder on 30° plate": selected(cylinder_on_plate_ring), "bracket's edges": bracket}


@pytest.mark.parametrize("case", list(_in_place_cases()))
def test_an_in_place_insertion_leaves_the_solids_edges_and_vertices_as_they_were(case, monkeypatch):
    """What ``edges_kept`` vouches for, measured: after ``vr_fillet`` every edge and vertex
    of the caller's solid holds the same tolerance, flags, point and representations (the
    same curve and surface objects) as before, so the faces of the result that are the
    solid's own, and the old wires of its new faces, read what they read there.  And the
    in-place path's check (``edges_kept``) says what the check of the whole changed region
    with its neighbours says."""
    solid, edges, radius = _in_place_cases()[case]()
    calls = _recording_checks(monkeypatch)
    state = _edge_and_vertex_state(solid)
    result = vr.vr_fillet(solid, edges, laws.constant(radius))
    assert _changed_entries(state, _edge_and_vertex_state(solid)) == []
    assert BRepCheck_Analyzer(result).IsValid()
    assert calls, "no insertion was checked"
    for shape, before, answer in calls:
        assert answer is True
        assert valid_where_changed(shape, before, shells_known=True, edges_kept=True)
        assert valid_where_changed(shape, before, shells_known=True, edges_kept=False)


def test_ten_rims_in_place_leave_the_real_parts_edges_as_they_were(part, monkeypatch):
    """The same on 11752.stp's ten rims, where ``edges_kept`` leaves out the 186 faces round
    the two 90-wire plates and their 177 old hole wires: the part's edges and vertices are
    as they were, and the check without ``edges_kept`` agrees."""
    from test_real_part import _rims

    calls = _recording_checks(monkeypatch)
    state = _edge_and_vertex_state(part.wrapped)
    result = vr.vr_fillet(part, _rims(part, 10), laws.constant(0.3))
    assert _changed_entries(state, _edge_and_vertex_state(part.wrapped)) == []
    assert BRepCheck_Analyzer(result).IsValid()
    assert calls
    for shape, before, answer in calls:
        assert answer is True and valid_where_changed(shape, before, shells_known=True, edges_kept=False)
        kept = _region_checks(shape, before, _face_map(before), edges_kept=True)
        whole = _region_checks(shape, before, _face_map(before))
        assert len(kept.analysed) < len(whole.analysed) and not kept.in_context


def test_with_edges_kept_a_fault_on_a_new_wire_is_still_caught():
    """``edges_kept`` leaves out only what ``before`` had: the new top's new hole wire
    crossing an old hole is refused with it too, and a pcurve of the new wire 0.1 off."""
    before, _, crossing = _oriented_like_valid(_circle_wire, (-15.0, 0.0, 1.0), (-10.0, -3.0, 1.0))
    after = _new_top(before, extra=crossing)
    assert not valid_where_changed(after, before, shells_known=True, edges_kept=True)
    before, after, _ = _oriented_like_valid(_circle_wire, (-15.0, 0.0, 1.0), (0.0, 0.0, 1.0))
    assert valid_where_changed(after, before, shells_known=True, edges_kept=True)
    top = _top(after)
    new_edge = next(e for e in subshapes(top, TopAbs_EDGE) if not _contains(subshapes(before, TopAbs_EDGE), e))
    _shift_pcurve(new_edge, top, 0.1, 0.1)
    assert not BRepCheck_Analyzer(top).IsValid()
    assert not valid_where_changed(after, before, shells_known=True, edges_kept=True)


def _recording_shell_checks(monkeypatch) -> list:
    """The arguments and answer of every ``shells_closed_where_changed`` call."""
    from cq_vrfillet import assembly, region_check

    calls = []
    original = region_check.shells_closed_where_changed

    def recorded(*args):
        answer = original(*args)
        calls.append((args, answer))
        return answer

    monkeypatch.setattr(assembly, "shells_closed_where_changed", recorded)
    return calls


def _solid_of_shells(shells) -> TopoDS_Solid:
    builder, solid = BRep_Builder(), TopoDS_Solid()
    builder.MakeSolid(solid)
    for faces in shells:
        shell = TopoDS_Shell()
        builder.MakeShell(shell)
        for face in faces:
            builder.Add(shell, face)
        builder.Add(solid, shell)
    return solid


@pytest.mark.parametrize("case", list(_in_place_cases()) + ["ten rims"])
def test_the_shell_check_where_changed_says_what_the_whole_shell_check_says(case, part, monkeypatch):
    """The assembly's closed-and-coherent check counts the runs of the edges of the new
    faces and of the faces that went, instead of walking every face: on six parts and the
    ten rims of 11752.stp (three shells, 1018 faces) it gives BRepCheck_Shell's verdict
    on each solid it judged (all closed), and on the same solid with one new face left
    out (an open shell) or turned over (an incoherent one) it refuses as BRepCheck_Shell
    does."""
    from OCP.TopTools import TopTools_IndexedMapOfShape

    from cq_vrfillet.region_check import shells_closed, shells_closed_where_changed
    from test_real_part import _rims

    from cq_vrfillet import assembly

    calls = _recording_shell_checks(monkeypatch)
    monkeypatch.setattr(assembly, "_LARGE_PART_FACES", 0)  # the small parts' too (they take BRepCheck_Shell)
    if case == "ten rims":
        vr.vr_fillet(part, _rims(part, 10), laws.constant(0.3))
    else:
        solid, edges, radius = _in_place_cases()[case]()
        vr.vr_fillet(solid, edges, laws.constant(radius))
    assert calls
    for (solid, before_shells, gone, new, before_edges), answer in calls:
        assert answer is True and shells_closed(solid)
        kept_faces = []
        for shell_map, went in zip(before_shells, gone):
            went_map = TopTools_IndexedMapOfShape()
            for face in went:
                went_map.Add(face)
            kept_faces.append([TopoDS.Face_s(shell_map.FindKey(i)) for i in range(1, shell_map.Extent() + 1)
                               if not went_map.Contains(shell_map.FindKey(i))])
        for k, added in enumerate(new):
            for j in range(len(added)):
                for faces in ([f for i, f in enumerate(added) if i != j],
                              [f if i != j else TopoDS.Face_s(f.Reversed()) for i, f in enumerate(added)]):
                    changed = [faces if i == k else list(other) for i, other in enumerate(new)]
                    broken = _solid_of_shells([kept_faces[i] + changed[i] for i in range(len(gone))])
                    assert not shells_closed(broken)
                    assert not shells_closed_where_changed(broken, before_shells, gone, changed, before_edges)


@pytest.mark.parametrize("case", list(_in_place_cases()) + ["ten rims"])
def test_the_blends_edges_meet_the_same_faces_among_the_new_ones(case, part):
    """The sharpening and the continuity check look a blend's edges up among the change's
    new faces (``pcurves.faces_of_edge_among``) instead of mapping every edge of the
    solid: on six parts and the ten rims of 11752.stp each blend edge meets there the
    faces the whole solid's map gives it (the same faces, each as oriented in the solid),
    and none falls back to that map but through its own test."""
    from cq_vrfillet.adjacency import adjacency
    from cq_vrfillet.check import is_blend_face
    from cq_vrfillet.pcurves import faces_of_edge_among
    from test_real_part import _rims

    if case == "ten rims":
        before = part.wrapped
        result = vr.vr_fillet(part, _rims(part, 10), laws.constant(0.3))
    else:
        before, edges, radius = _in_place_cases()[case]()
        result = vr.vr_fillet(before, edges, laws.constant(radius))
    old = adjacency(before).faces
    faces = adjacency(result).faces
    new = [TopoDS.Face_s(faces.FindKey(i)) for i in range(1, faces.Extent() + 1) if not old.Contains(faces.FindKey(i))]
    around = adjacency(_compound(new))
    checked = 0
    for blend in (face for face in new if is_blend_face(face)):
        for edge in subshapes(blend, TopAbs_EDGE):
            among = faces_of_edge_among(result, around, edge)
            whole = adjacency(result).faces_of_edge(edge)
            assert len(among) == len(whole) and all(
                any(a.IsEqual(w) for w in whole) for a in among), (case, len(among), len(whole))
            assert len(around.faces_of_edge(edge)) in (1, 2)
            checked += 1
    assert checked >= 3
