"""The faces an in-place insertion (:mod:`cq_vrfillet.in_place`) rebuilds on their own
surfaces, with the strips the change takes from them, and the pieces' pcurves."""

from __future__ import annotations

from typing import Dict, List, Optional, Tuple

import numpy as np

from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.BRepTools import BRepTools
from OCP.Geom import Geom_Plane
from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve
from OCP.TopAbs import TopAbs_FACE, TopAbs_FORWARD, TopAbs_REVERSED
from OCP.TopExp import TopExp, TopExp as Explorer
from OCP.TopLoc import TopLoc_Location
from OCP.TopTools import TopTools_IndexedMapOfShape
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face, TopoDS_Shape, TopoDS_Vertex
from OCP.gp import gp_Pnt, gp_Vec, gp_Vec2d

from .. import topology as T
from ..occt_geometry import known_arrays, remember_arrays
from .pieces import _Pieces, _projected_pcurve
from .plan import Side, _Corner, _Run, _ordered_edges


def _rebuilt_face(face: TopoDS_Face, wires, pieces: Dict[Side, _Pieces], shortened: Dict[int, TopoDS_Edge],
                  cut_off: Dict[int, Dict[int, TopoDS_Edge]], side_edges: Optional[dict] = None,
                  setback_edges: Optional[dict] = None) -> Optional[Tuple[TopoDS_Face, TopoDS_Face]]:
    """The face on its own surface with its changed wires rebuilt: each run replaced by
    the linkage pieces between its crossings (with their pcurves on the face, moved by
    whole periods into the face's parameter box), the edges beside runs shortened.

    Also the *strips* the change takes from the face, as one face: a wire of chain edges
    only with its linkage loop reversed (an annulus); each run with the pieces cut off
    the edges beside it and its linkage pieces reversed.  Their share (``faces_volume``)
    is the old face's less the new one's, without the unchanged wires (a plate's 90)
    and without the cancellation of two large shares of a face far from the reference
    point (3 rims of 11752.stp: 1.7e-5 of the change from whole faces by OCCT's rule,
    where trimmed cylinders get no closed form).

    ``side_edges`` and ``setback_edges``, by (edge key, vertex key): an edge that goes in
    between a run's linkage pieces and the edge beside it at that vertex, from that
    edge's end: a cap's side (the edge kept whole), or a setback mitre's long blend's
    cut (the edge, the third one, shortened to the cut's foot)."""
    builder = BRep_Builder()
    location = TopLoc_Location()
    surface = BRep_Tool.Surface_s(face, location)
    face_key = hash(face)  # as the pieces know it
    orientation, face = face.Orientation(), TopoDS.Face_s(face.Oriented(TopAbs_FORWARD))
    side_edges, setback_edges = side_edges or {}, setback_edges or {}

    def into(edge: TopoDS_Edge, vertex: TopoDS_Vertex) -> Optional[TopoDS_Edge]:
        """A cap's side or a setback's cut put in where ``edge`` meets ``vertex``, running
        away from ``edge``'s end."""
        made = side_edges.get((hash(edge), hash(vertex)), setback_edges.get((hash(edge), hash(vertex))))
        return None if made is None else TopoDS.Edge_s(made)

    def piece_off(edge: TopoDS_Edge, vertex: TopoDS_Vertex) -> TopoDS_Edge:
        return TopoDS.Edge_s(cut_off[hash(edge)][hash(vertex)].Oriented(edge.Orientation()))

    def tail(edge: TopoDS_Edge, vertex: TopoDS_Vertex) -> List[TopoDS_Edge]:
        """What the change takes beside ``edge`` up to ``vertex``, running towards it: the
        piece cut off, a cap's side, or a setback's cut and then the piece cut off."""
        side = into(edge, vertex)
        if side is None:
            return [piece_off(edge, vertex)]
        back = TopoDS.Edge_s(side.Reversed())
        return [back, piece_off(edge, vertex)] if (hash(edge), hash(vertex)) in setback_edges else [back]

    def head(edge: TopoDS_Edge, vertex: TopoDS_Vertex) -> List[TopoDS_Edge]:
        """The same from ``vertex`` along ``edge``, running away from it."""
        side = into(edge, vertex)
        if side is None:
            return [piece_off(edge, vertex)]
        return [piece_off(edge, vertex), side] if (hash(edge), hash(vertex)) in setback_edges else [side]

    new, strip = TopoDS_Face(), TopoDS_Face()
    builder.MakeFace(new, surface, location, BRep_Tool.Tolerance_s(face))
    builder.MakeFace(strip, surface, location, BRep_Tool.Tolerance_s(face))
    bounds = BRepTools.UVBounds_s(face)
    for wire, runs in wires:
        if runs is None:
            builder.Add(new, wire)
            continue
        loop: List[TopoDS_Edge] = []
        strip_loops: List[List[TopoDS_Edge]] = []
        if len(runs) == 1 and runs[0].before is None:  # a wire of one blend's chain edges only
            made = _run_pieces(runs[0], pieces[runs[0].side], None, None)
            if made is None:
                return None
            loop = made
        elif all(run.before is None and run.after is None for run in runs):  # of several, joined
            for run in runs:
                side = pieces[run.side]
                made = _run_pieces(run, side, side.index(run.betas[0]), side.index(run.betas[1]))
                if made is None:
                    return None
                loop += made
        else:
            edges = _ordered_edges(wire, face)
            first = next(k for k, e in enumerate(edges) if hash(e) not in {hash(x) for r in runs for x in r.edges})
            edges = edges[first:] + edges[:first]
            in_run = {hash(x): r for r in runs for x in r.edges}
            done = set()
            corners = [r for r in runs if isinstance(r, _Corner)]
            group_edges: Dict[int, Tuple[list, list]] = {}  # a group's chain edges and its pieces so far
            for edge in edges:
                run = in_run.get(hash(edge))
                if run is None:
                    replaced = shortened.get(hash(edge))
                    loop.append(edge if replaced is None else TopoDS.Edge_s(replaced.Oriented(edge.Orientation())))
                    corner = next((c for c in corners if c.before.IsSame(edge) and
                                   TopExp.LastVertex_s(edge, True).IsSame(c.vertex)), None)
                    if corner is not None:  # the cut curve across the corner, from where ``before`` now ends
                        side = into(corner.before, corner.vertex)
                        if side is not None:  # ``before`` kept: the cap's side from the vertex first
                            loop.append(side)
                        at = TopExp.LastVertex_s(loop[-1], True)
                        arc = corner.arc if TopExp.FirstVertex_s(corner.arc).IsSame(at) else corner.arc.Reversed()
                        loop.append(TopoDS.Edge_s(arc))
                        side = into(corner.after, corner.vertex)
                        if side is not None:  # ``after`` kept: back along the cap's side to the vertex
                            loop.append(TopoDS.Edge_s(side.Reversed()))
                        strip_loops.append(tail(corner.before, corner.vertex) + head(corner.after, corner.vertex) +
                                           [TopoDS.Edge_s(arc.Reversed())])
                elif id(run) not in done:
                    done.add(id(run))
                    side = pieces[run.side]
                    made = _run_pieces(run, side, side.index(run.betas[0]), side.index(run.betas[1]))
                    if made is None:
                        return None
                    first_side = into(run.before, run.start) if run.before is not None else None
                    last_side = into(run.after, run.end) if run.after is not None else None
                    loop += ([first_side] if first_side is not None else []) + made + \
                        ([TopoDS.Edge_s(last_side.Reversed())] if last_side is not None else [])
                    chain_edges, linkage = group_edges.setdefault(run.group, ([], []))
                    chain_edges += run.edges
                    linkage += made
                    if run.after is None:
                        continue  # the group goes on through a join
                    first = next(r for r in runs if r.group == run.group)
                    if first.before is None:
                        return None
                    strip_loops.append(tail(first.before, first.start) + chain_edges + head(run.after, run.end)
                                       + [TopoDS.Edge_s(e.Reversed()) for e in reversed(linkage)])
        periods = _periods(face)
        planar = isinstance(surface, Geom_Plane)
        for edge in loop:  # each piece's pcurve on this face; a cap's side across it its own (or projected)
            given = _pcurve_on(edge, surface, location, bounds, periods, pieces, face_key)
            if given is False:
                return None
            if given is None and not planar and BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 1.0) is None and \
                    not _projected_pcurve(edge, face):
                return None
        rebuilt = T.closed_wire(loop)
        if rebuilt is None:
            return None
        builder.Add(new, rebuilt)
        if not strip_loops:  # the annulus between the old loop and the new
            builder.Add(strip, wire)
            builder.Add(strip, rebuilt.Reversed())
        for strip_loop in strip_loops:
            made = T.closed_wire(strip_loop)
            if made is None:
                return None
            builder.Add(strip, made)
    return TopoDS.Face_s(new.Oriented(orientation)), TopoDS.Face_s(strip.Oriented(orientation))


def _run_pieces(run: _Run, side: _Pieces, start: Optional[int], end: Optional[int]) -> Optional[List[TopoDS_Edge]]:
    """The linkage pieces that replace a run, as they run along it: from the vertex
    ``start`` to ``end`` (indices into the breaks; None for a whole loop)."""
    n = len(side.edges)
    ahead = _same_way(run, side)
    if not side.closed:  # vertices 0 and 1 of the one piece
        if ahead and (start, end) == (0, 1):
            return list(side.edges)
        if not ahead and (start, end) == (1, 0):
            return [TopoDS.Edge_s(side.edges[0].Reversed())]
        return None
    if start is None:
        start = end = 0
    if ahead:
        order = [(start + k) % n for k in range(((end - start) % n) or n)]
        return [side.edges[k] for k in order]
    order = [(start - 1 - k) % n for k in range(((start - end) % n) or n)]
    return [TopoDS.Edge_s(side.edges[k].Reversed()) for k in order]


def _same_way(run: _Run, side: _Pieces) -> bool:
    """Whether the run, as it runs in its wire, goes the way the linkage's β does."""
    edge = run.edges[len(run.edges) // 2]
    adaptor = BRepAdaptor_Curve(edge)
    middle = 0.5 * (adaptor.FirstParameter() + adaptor.LastParameter())
    point, tangent = gp_Pnt(), _vec()
    adaptor.D1(middle, point, tangent)
    if edge.Orientation() == TopAbs_REVERSED:
        tangent.Reverse()
    curve = BRep_Tool.Curve_s(side.linkage, 0.0, 1.0)
    projection = GeomAPI_ProjectPointOnCurve(point, curve)
    if projection.NbPoints() == 0:
        return True
    along = _vec()
    curve.D1(projection.LowerDistanceParameter(), gp_Pnt(), along)
    return tangent.Dot(along) > 0.0


def _vec():
    return gp_Vec()


def _periods(face: TopoDS_Face) -> Tuple[float, float]:
    """The face's periods in u and v (0 where not periodic), as its adaptor sees them: a
    trimmed cylinder (``Geom_RectangularTrimmedSurface``, as STEP files give them) has its
    basis's period, which the trimmed surface itself does not report."""
    adaptor = BRepAdaptor_Surface(face, False)
    return (adaptor.UPeriod() if adaptor.IsUPeriodic() else 0.0, adaptor.VPeriod() if adaptor.IsVPeriodic() else 0.0)


def _pcurve_on(edge: TopoDS_Edge, surface, location: TopLoc_Location, bounds, periods: Tuple[float, float],
               pieces: Dict[Side, _Pieces], face_key: int) -> Optional[bool]:
    """A linkage piece's pcurve on the face (``face_key``: its hash), from its whole
    linkage's (or the circle's the pieces were cut from), moved by whole periods so that
    the piece's middle lies in the face's parameter box; False when the linkage has none
    there, None for an edge that is not a piece (it has its own)."""
    owner = next((p for p in pieces.values() if any(edge.IsSame(e) for e in p.edges)), None)
    if owner is None:
        return None
    if owner.along != (1.0, 0.0) and face_key not in owner.pcurves:
        return isinstance(surface, Geom_Plane)  # a line on a plane: OCCT makes its pcurve when asked
    whole = owner.pcurves.get(face_key)
    if whole is None:
        whole = BRep_Tool.CurveOnSurface_s(owner.linkage, surface, location, 0.0, 0.0)
    if whole is None:
        return False
    b0, b1 = BRep_Tool.Range_s(edge)
    middle = whole.Value(0.5 * (b0 + b1))
    shift = [0.0, 0.0]
    for k, (period, lo, hi, value) in enumerate(((periods[0], bounds[0], bounds[1], middle.X()),
                                                 (periods[1], bounds[2], bounds[3], middle.Y()))):
        if period:
            shift[k] = period * np.round((0.5 * (lo + hi) - value) / period)
    pcurve = whole if shift == [0.0, 0.0] else _translated(whole, shift)
    BRep_Builder().UpdateEdge(TopoDS.Edge_s(edge.Oriented(TopAbs_FORWARD)), pcurve, surface, location,
                              BRep_Tool.Tolerance_s(edge))
    return True


def _translated(pcurve, shift: List[float]):
    """A pcurve moved by whole periods; a B-spline whose arrays this package keeps keeps
    them moved too (the volume shares and the sharpening read them: 875 poles through
    OCCT a call each took 2 ms)."""
    moved = pcurve.Translated(gp_Vec2d(*shift))
    known = known_arrays(pcurve)
    if known is not None:
        knots, poles, weights, degree, periodic = known
        remember_arrays(moved, knots, poles + np.asarray(shift), degree, periodic, weights)
    return moved


def _face_map(shape: TopoDS_Shape) -> TopTools_IndexedMapOfShape:
    found = TopTools_IndexedMapOfShape()
    Explorer.MapShapes_s(shape, TopAbs_FACE, found)
    return found
