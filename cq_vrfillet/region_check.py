"""Whether a solid an insertion made is valid where it changed: the faces it made and
their neighbours checked by OCCT's own checks, on what can differ from the solid it was
made from (:func:`valid_where_changed`), and its shells closed and coherent.

Checking a part of a thousand faces whole costs half a second; an insertion changes a
few of them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np

from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepCheck import (BRepCheck_Analyzer, BRepCheck_Edge, BRepCheck_NoError, BRepCheck_Shell, BRepCheck_Solid,
                           BRepCheck_Vertex, BRepCheck_Wire)
from OCP.BRepTools import BRepTools
from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
from OCP.Bnd import Bnd_Box2d
from OCP.BndLib import BndLib_Add2dCurve
from OCP.Precision import Precision
from OCP.TopAbs import (TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD, TopAbs_IN, TopAbs_OUT, TopAbs_REVERSED, TopAbs_SHELL,
                        TopAbs_SOLID, TopAbs_VERTEX)
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopLoc import TopLoc_Location
from OCP.TopTools import TopTools_IndexedMapOfShape
from OCP.TopoDS import TopoDS, TopoDS_Face, TopoDS_Iterator, TopoDS_Shape

from .adjacency import adjacency
from .brep import compound as _compound
from .brep import pcurve_adaptor, subshapes


def changed_region(shape: TopoDS_Shape, before: TopoDS_Shape,
                   before_faces: Optional[TopTools_IndexedMapOfShape] = None) -> List[TopoDS_Face]:
    """The faces of ``shape`` that are not faces of ``before``, and the faces that share
    a vertex with one of them: every face whose edges or vertices an operation between
    the two could have touched, including OCCT's updates in place (tolerances, pcurves)
    of the edges and vertices on the border of what it rebuilt."""
    if before_faces is None:
        before_faces = TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(before, TopAbs_FACE, before_faces)
    return _changed_region(shape, before_faces)[0]


def _changed_region(shape: TopoDS_Shape, before_faces: TopTools_IndexedMapOfShape
                    ) -> Tuple[List[TopoDS_Face], TopTools_IndexedMapOfShape]:
    """:func:`changed_region`, and the vertices of the new faces (the border)."""
    table = adjacency(shape)
    faces = table.faces  # the shape's faces in subshapes order, mapped once for the shape
    region = TopTools_IndexedMapOfShape()
    border = TopTools_IndexedMapOfShape()
    for index in range(1, faces.Extent() + 1):  # (two calls a face: 0.75 ms on a part of 1024)
        face = faces.FindKey(index)
        if before_faces.Contains(face):
            continue
        region.Add(face)
        seen = border.Extent()
        TopExp.MapShapes_s(face, TopAbs_VERTEX, border)
        for k in range(seen + 1, border.Extent() + 1):  # its vertices not met before, in its order
            for neighbour in table.faces_at_vertex(border.FindKey(k)):
                region.Add(neighbour)
    return [TopoDS.Face_s(region.FindKey(i)) for i in range(1, region.Extent() + 1)], border


def shells_closed(shape: TopoDS_Shape) -> bool:
    """Whether every shell of ``shape`` is closed (each edge between two of its faces)
    and coherently oriented: ``BRepCheck_Shell``, the part of the analyzer's check that
    is about the whole shell, costs milliseconds on a part of a thousand faces."""
    for shell in subshapes(shape, TopAbs_SHELL):
        check = BRepCheck_Shell(TopoDS.Shell_s(shell))
        if check.Closed(False) != BRepCheck_NoError or check.Orientation(False) != BRepCheck_NoError:
            return False
    return True


def shells_closed_where_changed(solid: TopoDS_Shape, before_shells: Sequence[TopTools_IndexedMapOfShape],
                                gone: Sequence[Sequence[TopoDS_Shape]], new: Sequence[Sequence[TopoDS_Face]],
                                before_edges: TopTools_IndexedMapOfShape) -> bool:
    """:func:`shells_closed` of ``solid``, whose k-th shell is made of the faces of the
    k-th shell of a closed, coherent solid ``before`` less ``gone[k]`` (the others as they
    are in ``before``) and of the faces ``new[k]`` (as they are in ``solid``);
    ``before_shells[k]`` maps that shell's faces as they are in ``before``, ``before_edges``
    its edges.

    In ``before`` each edge but a degenerate one was run once each way (by its two
    faces, or twice by a seam's one face).  The faces that went take their runs of their
    edges with them and the new faces bring theirs, so only those edges can have lost
    that: for each, its runs each way in the shell are its runs in ``before`` (one each
    way if it is an edge of ``before``, else none) less the gone faces' plus the new
    faces', and they must be one each way again, or none (the edge went with its faces).
    An edge of another shell of ``before`` counted as this one's can only make that
    fail.  Only the gone and the new faces are walked; ``BRepCheck_Shell`` walks every
    face (7 ms on 11752.stp's three shells of 1018 faces).  A shell with an internal or
    external edge among those is left to :func:`shells_closed`."""
    def count(face: TopoDS_Shape, sign: int, runs: dict) -> bool:
        explorer = TopExp_Explorer(face, TopAbs_EDGE)
        while explorer.More():
            edge = explorer.Current()
            explorer.Next()
            orientation = edge.Orientation()
            if orientation not in (TopAbs_FORWARD, TopAbs_REVERSED):
                return False
            entry = runs.setdefault(hash(edge), [edge, 0, 0])
            entry[1 if orientation == TopAbs_FORWARD else 2] += sign
        return True

    if len(subshapes(solid, TopAbs_SHELL)) != len(before_shells):
        return False
    for went, added in zip(gone, new):
        runs: dict = {}  # an edge's key: [the edge, its runs forward, its runs reversed] in solid less before
        if not (all(count(face, -1, runs) for face in went) and all(count(face, 1, runs) for face in added)):
            return shells_closed(solid)
        for edge, forward, backward in runs.values():
            if BRep_Tool.Degenerated_s(TopoDS.Edge_s(edge)):
                continue
            if before_edges.Contains(edge):
                forward, backward = forward + 1, backward + 1
            if (forward, backward) not in ((1, 1), (0, 0)):
                return False
    return True


def _shells_keep_their_sense(shape: TopoDS_Shape, before_faces: TopTools_IndexedMapOfShape) -> bool:
    """Whether each shell of ``shape`` has a face of ``before`` in it turned as it was
    there: a coherent shell is then as much the right way out (outer shell or void) as
    in ``before``."""
    for shell in subshapes(shape, TopAbs_SHELL):
        explorer = TopExp_Explorer(shell, TopAbs_FACE)
        while explorer.More():
            index = before_faces.FindIndex(explorer.Current())
            if index:
                if explorer.Current().Orientation() != before_faces.FindKey(index).Orientation():
                    return False
                break
            explorer.Next()
        else:
            return False  # no face of before: nothing to judge its sense by
    return True


def valid_where_changed(shape: TopoDS_Shape, before: TopoDS_Shape, shells_known: bool = False,
                        edges_kept: bool = False, new_faces: Optional[Sequence[TopoDS_Face]] = None) -> bool:
    """``BRepCheck_Analyzer``'s verdict where ``shape`` differs from ``before``, and its shells whole.

    The faces looked at are :func:`changed_region`'s: the new faces, and the untouched
    faces that share a vertex with one (their TShapes are ``before``'s).  Each is checked
    by OCCT's own checks (``BRepCheck_Face``, ``_Wire``, ``_Edge``, ``_Vertex``) on what
    could differ from ``before`` (:func:`_region_checks`):

    - a new face with its wires, edges and vertices, in its context; its wires against
      each other (no two crossing, one outer wire holding the others, each turned the
      right way) only where that can differ from the face of ``before`` it was cut from
      (same surface, location and sense): the wires that face did not have, against
      each other, the outer wire and the old wires whose 2-D boxes meet theirs (or, for
      a new outer wire, a piece of it), and when the outer wire is new, each other old
      wire found inside it by one point.  The other pairs are pairs of that valid face,
      on the same pcurves;
    - an untouched face through the wires that hold a vertex of a new face (the border,
      where OCCT's tools could have updated a shared edge or vertex in place: pcurve,
      tolerance, point): those wires, their edges and vertices, in its context, and those
      wires against the old outer wire and the wires whose boxes meet theirs.  Its other
      wires are ``before``'s, as they were.

    The shells must be closed and coherent (:func:`shells_closed`), and each the right
    way out: that is known when a face of ``before`` in it is turned as it was (else
    ``BRepCheck_Solid`` decides, which classifies the shells against each other: tens of
    milliseconds on a large part).  So a valid ``before`` gives a valid ``shape`` when
    this holds; an invalid one stays as invalid as it was away from the change, which is
    not this check's business (nor OCCT's own fillet's).  On a part of a thousand faces
    this is a few faces' check instead of half a second, and a face of a hundred hole
    wires is not classified wire against wire again for one changed hole.  A shape that
    is not one solid is not valid here.  ``shells_known``: the caller has just found this
    shape's shells closed and coherent (:func:`shells_closed`, 6 ms on that part), so
    that is not asked again.

    ``edges_kept``: the caller vouches that every edge and vertex of ``before`` that
    ``shape`` holds is as it was (it made new ones wherever it changed one and updated
    none in place, as the in-place insertion does: ``tests/test_region_check.py``
    measures it).  The untouched faces and the kept wires of the new faces then read
    only what they read in ``before``, so their checks are ``before``'s and are not
    run: the region is the new faces, and of each only its new wires with the wires
    near them (on 11752.stp's ten rims, 186 faces and 177 kept hole wires fewer).
    ``new_faces``, with ``edges_kept``: the faces of ``shape`` that ``before`` does not
    have, as ``shape`` holds them, from the caller that made them (the in-place
    insertion), so that they are not looked for among a large part's thousand (1 ms).
    """
    if shape.ShapeType() != TopAbs_SOLID or not (shells_known or shells_closed(shape)):
        return False
    before_faces = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(before, TopAbs_FACE, before_faces)
    if not _shells_keep_their_sense(shape, before_faces):
        check = BRepCheck_Solid(TopoDS.Solid_s(shape))
        check.Minimum()
        if any(status != BRepCheck_NoError for status in check.Status()):
            return False
    checks = _region_checks(shape, before, before_faces, edges_kept, new_faces)
    # on OCCT's thread pool: the same verdict, 0.6 of the time on a large part's region
    if checks.analysed and not BRepCheck_Analyzer(_compound(checks.analysed), True, True).IsValid():
        return False
    return all(_valid_in(face, wires) for face, wires in checks.in_context) and \
        all(_inside(face, outer, wires) for face, outer, wires in checks.inside)


# Faces with at most this many wires are checked whole: their wires' checks against each
# other (BRepCheck_Face::ClassifyWires, a 2-D classifier per wire for every other wire)
# cost little; a plate of 90 hole wires costs 40 ms there.
_FEW_WIRES = 4


@dataclass(frozen=True)
class _RegionChecks:
    """What :func:`valid_where_changed` runs on :func:`changed_region`.

    ``analysed``: faces for ``BRepCheck_Analyzer``, whole or a face's surface with some of
    its wires (:func:`_with_wires`); ``in_context``: (face, wires) whose wires, edges and
    vertices are checked in that face's context without the face's check of its wires
    against each other (:func:`_valid_in`); ``inside``: (face, outer wire, wires) where
    each of those wires must lie inside the face's new outer wire (:func:`_inside`).
    """

    analysed: List[TopoDS_Face]
    in_context: List[Tuple[TopoDS_Face, List[TopoDS_Shape]]]
    inside: List[Tuple[TopoDS_Face, TopoDS_Shape, List[TopoDS_Shape]]]


def _region_checks(shape: TopoDS_Shape, before: TopoDS_Shape, before_faces: TopTools_IndexedMapOfShape,
                   edges_kept: bool = False, new_faces: Optional[Sequence[TopoDS_Face]] = None) -> _RegionChecks:
    """The checks of :func:`valid_where_changed` for each face of :func:`changed_region`.

    A face of few wires is checked whole.  An untouched face: the wires through a vertex of
    a new face, with the outer wire and the wires whose boxes meet theirs.  A new face cut
    from a face of ``before`` (:func:`_kept_wires`): its new wires with the outer wire and
    the kept wires near them (:func:`_meeting`) on one face, and its other kept wires in its
    context; when its outer wire is new, those other wires must also lie inside it.

    With ``edges_kept`` (before's edges and vertices as they were) the region is the new
    faces alone, and a new face's kept wires away from its new ones are not checked in
    its context: they read the same surface, location, sense, edges and vertices as in
    the face of ``before`` they come from; ``new_faces``, when given, are those faces."""
    if edges_kept and new_faces is not None:
        region, border = list(new_faces), None
    elif edges_kept:
        faces = adjacency(shape).faces
        region = [TopoDS.Face_s(face) for face in (faces.FindKey(i) for i in range(1, faces.Extent() + 1))
                  if not before_faces.Contains(face)]
        border = None
    else:
        region, border = _changed_region(shape, before_faces)  # border: the vertices of the new faces
    checks = _RegionChecks([], [], [])
    for face in region:
        wires = _wires(face)
        if len(wires) <= _FEW_WIRES:
            checks.analysed.append(face)
            continue
        if before_faces.Contains(face):  # untouched: the wires through the border
            touched = [k for k, wire in enumerate(wires)
                       if any(border.Contains(v) for v in subshapes(wire, TopAbs_VERTEX))]
            outer = _outer_index(face, wires)
            chosen, far = _meeting(face, wires, touched, outer)
            checks.analysed.append(_with_wires(face, wires, chosen))
            if far:
                checks.inside.append((face, wires[outer], [wires[k] for k in far]))
            continue
        found = _kept_wires(face, wires, _parent_candidates(wires, before))
        if found is not None:
            kept, outer = found
            if outer is None:  # the old outer wire is gone: the new one must not be an old hole
                outer = _outer_index(face, wires)
                found = None if outer in kept else found
        if found is None:
            checks.analysed.append(face)
            continue
        chosen, far = _meeting(face, wires, [k for k in range(len(wires)) if k not in kept], outer)
        checks.analysed.append(_with_wires(face, wires, chosen))
        rest = [wires[k] for k in sorted(kept.difference(chosen))]
        if rest and not edges_kept:
            checks.in_context.append((face, rest))
        if far:
            checks.inside.append((face, wires[outer], [wires[k] for k in far]))
    return checks


def _wires(face: TopoDS_Face) -> List[TopoDS_Shape]:
    """The wires of a face as its checks meet them (orientation and location composed),
    each as often as the face holds it."""
    wires = []
    iterator = TopoDS_Iterator(face)
    while iterator.More():
        wires.append(iterator.Value())
        iterator.Next()
    return wires


def _surface_at(face: TopoDS_Face) -> Tuple[object, TopLoc_Location]:
    """The face's surface as its TShape holds it (the handle, not a moved copy) and the
    location it is placed at."""
    location = TopLoc_Location()
    return BRep_Tool.Surface_s(face, location), location


def _edge_key(wire: TopoDS_Shape, edges: TopTools_IndexedMapOfShape) -> Optional[Tuple[Tuple[int, int], ...]]:
    """A wire as BRepCheck sees it in its face: its edges, by index in ``edges``, each with
    its orientation there; None when an edge is not in ``edges``."""
    key = []
    iterator = TopoDS_Iterator(wire)
    while iterator.More():
        index = edges.FindIndex(iterator.Value())
        if not index:
            return None
        key.append((index, iterator.Value().Orientation().value))
        iterator.Next()
    return tuple(sorted(key))


def _parent_candidates(wires: Sequence[TopoDS_Shape], before: TopoDS_Shape
                       ) -> List[Tuple[TopoDS_Face, Tuple[object, TopLoc_Location]]]:
    """The faces of ``before`` a new face with these wires could have been cut from, with
    their surfaces (:func:`_surface_at`): those holding the first edge of one of the
    wires.  A kept wire's edges are its old face's, so that face is among them; mapping
    every face of a part of a thousand takes milliseconds."""
    table = adjacency(before)
    found = TopTools_IndexedMapOfShape()
    for wire in wires:
        iterator = TopoDS_Iterator(wire)
        if iterator.More():
            for old in table.faces_of_edge(TopoDS.Edge_s(iterator.Value())):
                found.Add(old)
    return [(TopoDS.Face_s(found.FindKey(i)), _surface_at(TopoDS.Face_s(found.FindKey(i))))
            for i in range(1, found.Extent() + 1)]


def _kept_wires(face: TopoDS_Face, wires: Sequence[TopoDS_Shape], parents: Sequence[Tuple[TopoDS_Face, tuple]]
                ) -> Optional[Tuple[set, Optional[int]]]:
    """The wires of a new face that the face of ``before`` it was cut from has too (same
    edges, turned the same ways: the splitter makes new wires of old edges), by index in
    ``wires``, and the index among them of that face's outer wire (None if it is not
    kept).  The face it was cut from has the same surface (the same handle), location and
    sense, and the most such wires.  None when there is no such face or when a wire
    repeats (BRepCheck must see that)."""
    surface, location = _surface_at(face)
    best = None
    for old, (old_surface, old_location) in parents:
        if old_surface != surface or not old_location.IsEqual(location) or old.Orientation() != face.Orientation():
            continue
        edges = TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(old, TopAbs_EDGE, edges)
        old_keys = {_edge_key(wire, edges) for wire in _wires(old)}
        keys = [_edge_key(wire, edges) for wire in wires]
        kept = {k for k, key in enumerate(keys) if key is not None and key in old_keys}
        if kept and (best is None or len(kept) > len(best[0])):
            best = (kept, keys, _edge_key(BRepTools.OuterWire_s(old), edges))
    if best is None:
        return None
    kept, keys, outer_key = best
    if len(set(keys)) < len(keys):
        return None
    return kept, (keys.index(outer_key) if outer_key in keys else None)


def _outer_index(face: TopoDS_Face, wires: Sequence[TopoDS_Shape]) -> int:
    """The index in ``wires`` of the face's outer wire (``BRepTools.OuterWire``: the wire
    whose 2-D box holds the others', as a valid face's outer wire does)."""
    outer = BRepTools.OuterWire_s(face)
    return next((k for k, wire in enumerate(wires) if wire.IsEqual(outer)),
                next(k for k, wire in enumerate(wires) if wire.IsSame(outer)))


def _pcurve_boxes(face: TopoDS_Face, wires: Sequence[TopoDS_Shape], pieces: Sequence[int] = (),
                  whole: Sequence[int] = ()) -> List[Optional[np.ndarray]]:
    """2-D boxes of the wires' pcurves on the face, as ``BRepCheck_Face`` bounds them
    (``BndLib_Add2dCurve`` on a range of the pcurve): for each wire one box per edge, or
    for the wires in ``pieces`` one per 32nd of each edge's range, as rows (u0, v0, u1,
    v1); enlarged by 1e-6 of their whole span and 1e-9.  None for a wire with an edge it
    cannot bound (it meets every box).  The wires in ``whole`` (old wires, whose edges
    have their pcurves) get one box, ``BRepTools.UVBounds`` of the wire: a fifth of the
    time on a plate of 90 holes."""
    boxes: List[Optional[np.ndarray]] = []
    whole = set(whole).difference(pieces)
    for k, wire in enumerate(wires):
        if k in whole:
            try:
                u0, u1, v0, v1 = BRepTools.UVBounds_s(face, TopoDS.Wire_s(wire))
            except Exception:  # noqa: BLE001 - OCCT's failure: the box is not known
                boxes.append(None)
                continue
            finite = all(math.isfinite(x) for x in (u0, u1, v0, v1)) and u0 <= u1 and v0 <= v1
            boxes.append(np.array([[u0, v0, u1, v1]]) if finite else None)
            continue
        cuts = np.linspace(0.0, 1.0, 33 if k in pieces else 2)
        rows: Optional[List[Tuple[float, float, float, float]]] = []
        iterator = TopoDS_Iterator(wire)
        try:
            while iterator.More():
                pcurve = pcurve_adaptor(TopoDS.Edge_s(iterator.Value()), face)
                t0, t1 = pcurve.FirstParameter(), pcurve.LastParameter()
                for a, b in zip(cuts[:-1], cuts[1:]):
                    box = Bnd_Box2d()
                    BndLib_Add2dCurve.Add_s(pcurve, t0 + float(a) * (t1 - t0), t0 + float(b) * (t1 - t0), 0.0, box)
                    if box.IsVoid():
                        raise ValueError("an empty box")
                    rows.append(box.Get())
                iterator.Next()
        except Exception:  # no pcurve: BRepCheck says so, on the face made with this wire
            rows = None
        boxes.append(np.array(rows, dtype=float) if rows else None)
    known = [b for b in boxes if b is not None]
    if known:
        every = np.vstack(known)
        low, high = every[:, :2].min(axis=0), every[:, 2:].max(axis=0)
        margin = 1e-6 * math.hypot(*(high - low)) + 1e-9
        for wire_boxes in known:
            wire_boxes[:, :2] -= margin
            wire_boxes[:, 2:] += margin
    return boxes


def _apart(boxes: np.ndarray, others: np.ndarray) -> np.ndarray:
    """Whether each box (rows u0, v0, u1, v1) misses each of the others, shape (n, m):
    ``Bnd_Box2d.IsOut`` on boxes whose gaps are in their bounds (touching is meeting)."""
    return ((boxes[:, None, 0] > others[None, :, 2]) | (others[None, :, 0] > boxes[:, None, 2]) |
            (boxes[:, None, 1] > others[None, :, 3]) | (others[None, :, 1] > boxes[:, None, 3]))


def _meeting(face: TopoDS_Face, wires: Sequence[TopoDS_Shape], changed: Sequence[int], outer: int
             ) -> Tuple[List[int], List[int]]:
    """The wires, by index, that a face's check of its wires against each other must see
    for the ``changed`` ones: those, the outer wire, and every wire whose 2-D box meets a
    changed one's, or, for a changed outer wire, the box of a piece of it.  And the others,
    when the outer wire is changed: each must lie inside it (:func:`_inside`).

    A wire whose box misses a changed wire's neither crosses it nor holds it nor lies inside
    it (BRepCheck_Face classifies a wire by a point of it against a face of the other
    alone); one whose box misses every piece of the outer wire lies wholly inside or
    outside it, and does not hold it (the outer wire's points are outside its box)."""
    outer_changed = outer in changed
    boxes = _pcurve_boxes(face, wires, pieces=(outer,) if outer_changed else (),
                          whole=set(range(len(wires))).difference(changed))
    hulls = np.full((len(wires), 4), np.nan)
    for k, wire_boxes in enumerate(boxes):
        if wire_boxes is not None:
            hulls[k] = (*wire_boxes[:, :2].min(axis=0), *wire_boxes[:, 2:].max(axis=0))
    unknown = np.isnan(hulls[:, 0])
    holes = [c for c in changed if c != outer]
    near = unknown.copy()  # a wire without a box meets everything
    if holes:
        hole_rows = np.array(holes)
        near |= unknown[hole_rows].any() | ~_apart(np.nan_to_num(hulls), hulls[hole_rows]).all(axis=1)
    if outer_changed:
        if boxes[outer] is None:
            near[:] = True
        else:
            near |= ~_apart(np.nan_to_num(hulls), boxes[outer]).all(axis=1)
    chosen = set(changed) | {outer} | {int(k) for k in np.flatnonzero(near)}
    far = [k for k in range(len(wires)) if k not in chosen] if outer_changed else []
    return sorted(chosen), far


def _inside(face: TopoDS_Face, outer: TopoDS_Shape, wires: Sequence[TopoDS_Shape]) -> bool:
    """Whether each wire lies inside the outer wire, as ``BRepCheck_Face::ClassifyWires``
    finds it: a point of the wire's pcurves (the middle of its first edge's) classified by
    ``BRepTopAdaptor_FClass2d`` on a face of the outer wire alone, which has the infinite
    point outside it.  The wires are those :func:`_meeting` leaves out: away from the outer
    wire, so one point stands for the whole wire."""
    alone = TopoDS.Face_s(face.EmptyCopied())
    BRep_Builder().Add(alone, outer)
    alone.Orientation(TopAbs_FORWARD)  # as ClassifyWires makes it, the wire turned as in the face
    try:
        classifier = BRepTopAdaptor_FClass2d(alone, Precision.PConfusion_s())
        if classifier.PerformInfinitePoint() != TopAbs_OUT:
            return False
        for wire in wires:
            pcurve = pcurve_adaptor(TopoDS.Edge_s(TopoDS_Iterator(wire).Value()), face)
            point = pcurve.Value(0.5 * (pcurve.FirstParameter() + pcurve.LastParameter()))
            if classifier.Perform(point, False) != TopAbs_IN:
                return False
    except Exception:  # an OCCT failure: the analyzer marks the face invalid
        return False
    return True


def _with_wires(face: TopoDS_Face, wires: Sequence[TopoDS_Shape], chosen: Sequence[int]) -> TopoDS_Face:
    """A face on the face's surface, at its location, in its sense and with its tolerance,
    holding only the chosen wires.  BRepCheck_Analyzer on it runs the checks of those wires,
    their edges and vertices as on the face (they read the face's surface, location, sense
    and tolerance, not its other wires), and the face's check of its wires against each
    other on their pairs only."""
    if len(chosen) == len(wires):
        return face
    piece = TopoDS.Face_s(face.EmptyCopied())
    builder = BRep_Builder()
    for k in chosen:
        builder.Add(piece, wires[k])
    return piece


def _valid_in(face: TopoDS_Face, wires: Sequence[TopoDS_Shape]) -> bool:
    """BRepCheck's checks of some wires of a face, of their edges and their vertices, in
    the face's context, as BRepCheck_Analyzer runs them on the face (its check of its wires
    against each other apart): each wire connected, closed in 3-D and on the face's
    parameter plane, turned consistently and not crossing itself; each edge with one 3-D
    curve, its range and flags right and its pcurve on the face within its tolerance of the
    3-D curve; each vertex within its tolerance of the ends of each of its edges' curves and
    of its points on the face."""
    def clear(statuses) -> bool:  # BRepCheck::Add drops NoError when it adds a fault
        return statuses.IsEmpty() or (statuses.Size() == 1 and statuses.First() == BRepCheck_NoError)

    def fine(check, context: TopoDS_Shape) -> bool:  # (iterating an OCP list costs 0.5 ms)
        return clear(check.Status()) and clear(check.StatusOnShape(context))

    try:
        for wire in wires:
            for edge in subshapes(wire, TopAbs_EDGE):
                edge_check = BRepCheck_Edge(edge)
                edge_check.InContext(face)
                if not fine(edge_check, face) or edge_check.CheckPolygonOnTriangulation(edge) != BRepCheck_NoError:
                    return False
                for vertex in subshapes(edge, TopAbs_VERTEX):
                    vertex_check = BRepCheck_Vertex(vertex)
                    vertex_check.InContext(edge)
                    vertex_check.InContext(face)
                    if not (fine(vertex_check, edge) and fine(vertex_check, face)):
                        return False
            wire_check = BRepCheck_Wire(TopoDS.Wire_s(wire))
            wire_check.InContext(face)
            if not fine(wire_check, face):
                return False
    except Exception:  # an OCCT failure in a check: the analyzer marks the shape invalid
        return False
    return True
