"""The new edges of an in-place insertion (:mod:`cq_vrfillet.in_place`): the linkage curves
cut into pieces, the edges beside the runs shortened, the joins' shared vertices and
cross sections, and the caps' sides."""

from __future__ import annotations

from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d, BRepAdaptor_Surface
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
from OCP.Geom import Geom_Plane
from OCP.Geom2d import Geom2d_Line
from OCP.ShapeFix import ShapeFix_Edge
from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve
from OCP.TopAbs import TopAbs_FORWARD, TopAbs_REVERSED
from OCP.TopExp import TopExp
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face, TopoDS_Vertex
from OCP.gp import gp_Dir2d, gp_Pnt, gp_Pnt2d

from .. import topology as T
from ..pcurves import circle_curve
from .plan import Side


def _join_vertices(joins: dict, meets: dict, blends, shorten: dict, tol: float, given: Optional[dict] = None
                   ) -> Optional[Dict[Side, Dict[float, TopoDS_Vertex]]]:
    """At each join, one vertex for each pair of its blends' sides that meet there
    (``meets``, :func:`.plan._meeting_sides`) for their linkage pieces (and the edge
    between their faces shortened to it): at the middle of the two linkage ends, its
    tolerance covering them and that edge's end, or the one ``given`` for (join key,
    one of the sides) (a sphere corner's arcs' own); None where those lie more than 5
    tol apart (the blends' ends do not meet)."""
    builder = BRep_Builder()
    shared: Dict[Side, Dict[float, TopoDS_Vertex]] = {}
    for key, pairs in meets.items():
        betas = dict(joins[key])
        for (a, side_a), (b, side_b) in pairs:
            ends = [np.array(BRep_Tool.Curve_s(blends[k].linkage_p if side == 0 else blends[k].linkage_q, 0.0, 1.0)
                             .Value(betas[k][side]).Coord()) for k, side in ((a, side_a), (b, side_b))]
            middle = 0.5 * (ends[0] + ends[1])
            reach = float(np.linalg.norm(ends[0] - ends[1])) / 2.0
            for edge, moved in shorten.values():  # the edge the two faces share, ending here
                if key in moved and moved[key][0] in ((a, side_a), (b, side_b)):
                    curve = BRep_Tool.Curve_s(edge, 0.0, 1.0)
                    reach = max(reach, float(np.linalg.norm(np.array(curve.Value(moved[key][2]).Coord()) - middle)))
            if reach > 5.0 * tol:
                return None
            vertex = (given or {}).get((key, (a, side_a)))
            if vertex is None:
                linkages = [blends[k].linkage_p if side == 0 else blends[k].linkage_q
                            for k, side in ((a, side_a), (b, side_b))]
                tolerance = max(1e-7, 1.5 * reach, *(BRep_Tool.Tolerance_s(linkage) for linkage in linkages))
                vertex = TopoDS_Vertex()
                builder.MakeVertex(vertex, gp_Pnt(*middle.tolist()), tolerance)
            shared.setdefault((a, side_a), {})[betas[a][side_a]] = vertex
            shared.setdefault((b, side_b), {})[betas[b][side_b]] = vertex
    return shared


def _mitre_edge(traced, at_start: TopoDS_Vertex, at_end: TopoDS_Vertex) -> Optional[TopoDS_Edge]:
    """A traced mitre (:class:`cq_vrfillet.mitres.TracedMitre`) as an edge between the two
    vertices its ends share with the linkage pieces (where the linkages cross on the
    shared face, where they meet on the third edge), with its curve, its pcurves on both
    blends and its tolerance; None where the edge cannot be made."""
    edge = traced.edge
    curve = BRep_Tool.Curve_s(edge, 0.0, 1.0)
    t0, t1 = BRep_Tool.Range_s(edge)
    maker = BRepBuilderAPI_MakeEdge(curve, at_start, at_end, t0, t1)
    if not maker.IsDone():
        return None
    made = maker.Edge()
    tolerance = BRep_Tool.Tolerance_s(edge)
    builder = BRep_Builder()
    builder.UpdateEdge(made, tolerance)
    for surface in traced.surfaces:
        location = TopLoc_Location()
        builder.UpdateEdge(made, BRep_Tool.CurveOnSurface_s(edge, surface, location, 0.0, 0.0), surface, location,
                           tolerance)
    return made


def _join_edge(first, beta_first: float, second, beta_second: float, at_p: TopoDS_Vertex, at_q: TopoDS_Vertex,
               tol: float) -> Optional[TopoDS_Edge]:
    """The cross section two blends share at a join: the first's row at β, from its P side
    to its Q side, with its pcurves on both blends (their iso-lines there) and a tolerance
    that covers the second's row; None where the rows lie more than 10 tol apart."""
    row = first.surface.VIso(beta_first)
    other = second.surface.VIso(beta_second)
    gap = max(row.Value(float(a)).Distance(other.Value(float(a))) for a in np.linspace(0.0, 1.0, 17))
    if gap > 10.0 * tol:
        return None
    maker = BRepBuilderAPI_MakeEdge(row, at_p, at_q, 0.0, 1.0)
    if not maker.IsDone():
        return None
    edge = maker.Edge()
    tolerance = max(1e-7, 1.5 * gap)
    builder = BRep_Builder()
    builder.UpdateEdge(edge, tolerance)
    for blend, beta in ((first, beta_first), (second, beta_second)):
        builder.UpdateEdge(edge, Geom2d_Line(gp_Pnt2d(0.0, beta), gp_Dir2d(1.0, 0.0)), blend.surface,
                           TopLoc_Location(), tolerance)
    return edge


def _side_edge(template: TopoDS_Edge, vertex: TopoDS_Vertex, at: TopoDS_Vertex, tol: float
               ) -> Optional[TopoDS_Edge]:
    """A cap's side made an edge of the solid: on its curve from the chain's end vertex
    to the linkage piece's vertex there, oriented that way; None where they are not on it."""
    curve = BRep_Tool.Curve_s(template, 0.0, 1.0)
    t0, t1 = BRep_Tool.Range_s(template)
    params = []
    for v in (vertex, at):
        projection = GeomAPI_ProjectPointOnCurve(BRep_Tool.Pnt_s(v), curve)
        if projection.NbPoints() == 0 or projection.LowerDistance() > max(10.0 * tol, BRep_Tool.Tolerance_s(v)):
            return None
        params.append(projection.LowerDistanceParameter())
    if params[0] < params[1]:
        maker = BRepBuilderAPI_MakeEdge(curve, vertex, at, params[0], params[1])
        forward = True
    else:
        maker = BRepBuilderAPI_MakeEdge(curve, at, vertex, params[1], params[0])
        forward = False
    if not maker.IsDone():
        return None
    edge = maker.Edge()
    BRep_Builder().UpdateEdge(edge, max(BRep_Tool.Tolerance_s(template), 1e-7))
    return edge if forward else TopoDS.Edge_s(edge.Reversed())


def _give_pcurve_on(arc: TopoDS_Edge, cut: TopoDS_Edge, face: TopoDS_Face) -> bool:
    """The cut curve's pcurve on the end face's surface given to its arc edge (a plane's
    is made when asked); where the cut has none there (a cut across a cylinder made by
    intersecting it with a blend of an earlier call), one projected by ``ShapeFix_Edge``,
    the edge's tolerance raised to cover its miss where the cut lies on the face only to
    its intersection's accuracy; False when none could be made."""
    location = TopLoc_Location()
    surface = BRep_Tool.Surface_s(face, location)
    pcurve = BRep_Tool.CurveOnSurface_s(cut, surface, location, 0.0, 0.0)
    if pcurve is None:
        return isinstance(BRep_Tool.Surface_s(face), Geom_Plane) or _projected_pcurve(arc, face)
    BRep_Builder().UpdateEdge(arc, pcurve, surface, location, BRep_Tool.Tolerance_s(arc))
    return True


def _projected_pcurve(edge: TopoDS_Edge, face: TopoDS_Face) -> bool:
    """An edge given a pcurve on a curved face where it has none, projected by
    ``ShapeFix_Edge``, its tolerance raised to cover its miss where the curve lies on the
    face only to an intersection's accuracy (a cut's: 2e-6 on a rim of 11752.stp); False
    when none could be made."""
    ShapeFix_Edge().FixAddPCurve(edge, face, False, BRep_Tool.Tolerance_s(edge))
    if BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 1.0) is None:
        return False
    miss = _pcurve_miss(edge, face)
    if miss > BRep_Tool.Tolerance_s(edge):
        BRep_Builder().UpdateEdge(edge, 2.0 * miss)
    return True


def _pcurve_miss(edge: TopoDS_Edge, face: TopoDS_Face, samples: int = 65) -> float:
    """The largest distance, at ``samples`` parameters, between an edge's curve and the
    face's surface along its pcurve there."""
    curve, pcurve = BRepAdaptor_Curve(edge), BRepAdaptor_Curve2d(edge, face)
    surface = BRepAdaptor_Surface(face)
    ts = np.linspace(curve.FirstParameter(), curve.LastParameter(), samples)
    return max(surface.Value(*pcurve.Value(float(t)).Coord()).Distance(curve.Value(float(t))) for t in ts)


# -- the pieces and the shortened edges ----------------------------------------------------


class _Pieces:
    """A linkage curve cut at its breaks: vertices at each break (the first at the blend's
    seam, β = the surface's first V knot) and the edges between them, forward along β."""

    def __init__(self, linkage: TopoDS_Edge, betas: List[float], vertices: List[TopoDS_Vertex],
                 edges: List[TopoDS_Edge], period: Optional[float], along: Tuple[float, float] = (1.0, 0.0),
                 pcurves: Optional[Dict[int, object]] = None) -> None:
        self.linkage, self.betas, self.vertices, self.edges, self.period = linkage, betas, vertices, edges, period
        # the pieces' parameter t = scale β + shift (a line's, a circle's), identity for the linkage's own
        self.along = along
        self.pcurves = pcurves or {}  # by face key: the whole curve's pcurve there (a circle's), if made
        self.closed = period is not None  # an open linkage has a vertex more than pieces

    def index(self, beta: float) -> int:
        if not self.closed:
            return int(np.argmin([abs(beta - b) for b in self.betas]))
        first = self.betas[0]
        wrapped = first + (beta - first) % self.period
        return int(np.argmin([min(abs(wrapped - b), abs(wrapped - b - self.period)) for b in self.betas]))

    def vertex_at(self, beta: float) -> TopoDS_Vertex:
        return self.vertices[self.index(beta)]


def _cut_linkage(blend, side: int, crossings: List[float], tol: float,
                 circle_pcurves: Optional[Dict[int, object]] = None) -> Optional[_Pieces]:
    """A closed linkage curve cut at its crossings (and at the blend's seam).  Given the
    exact pcurves of the circle the linkage is (a ring's, ``blend.circles``) on the base
    faces it runs on, by face key (:func:`cq_vrfillet.pcurves.circle_pcurve`), the pieces
    are arcs of that circle, t = 2πβ (its ``circle_scale`` β): exact in the solid and its STEP file, and OCCT's
    checks, areas and volumes of a circle are closed forms where those of the blend's
    242-span row are not."""
    linkage = blend.linkage_p if side == 0 else blend.linkage_q
    curve = BRep_Tool.Curve_s(linkage, 0.0, 1.0)
    surface = blend.surface
    first, last = surface.VKnot(1), surface.VKnot(surface.NbVKnots())
    period = last - first
    betas = [first]
    for beta in sorted(first + (b - first) % period for b in crossings):
        apart = min(curve.Value(beta).Distance(curve.Value(b)) for b in betas + [last])
        if apart > 10.0 * tol:
            betas.append(beta)
        elif apart > 1e-3 * tol:
            return None  # a crossing next to another or to the seam, not at it: no tiny edges
        # else the same crossing again (a seam before and after its run, a side line of two faces)
    edge_tol = BRep_Tool.Tolerance_s(linkage)
    builder = BRep_Builder()
    along = (1.0, 0.0)
    if circle_pcurves:
        curve = circle_curve(blend.circles[side])
        along = (blend.circle_scale, 0.0)
        linkage = BRepBuilderAPI_MakeEdge(curve).Edge()  # the whole circle, for its direction
    scale = along[0]
    vertices = _vertices_at(curve, [scale * beta for beta in betas], edge_tol)
    edges = []
    for k, beta in enumerate(betas):
        end = betas[k + 1] if k + 1 < len(betas) else last
        maker = BRepBuilderAPI_MakeEdge(curve, vertices[k], vertices[(k + 1) % len(betas)], scale * beta, scale * end)
        if not maker.IsDone():
            return None
        edge = maker.Edge()
        builder.UpdateEdge(edge, edge_tol)
        edges.append(edge)
    return _Pieces(linkage, betas, vertices, edges, period, along, circle_pcurves)


def _vertices_at(curve, betas: Sequence[float], tolerance: float) -> List[TopoDS_Vertex]:
    """A vertex at the curve's point at each β (tolerance at least 1e-7)."""
    builder = BRep_Builder()
    vertices = []
    for beta in betas:
        vertex = TopoDS_Vertex()
        builder.MakeVertex(vertex, curve.Value(beta), max(tolerance, 1e-7))
        vertices.append(vertex)
    return vertices


def _cut_open_linkage(blend, side: int, crossings: List[float], tol: float, on_planes: bool,
                      shared: Optional[Dict[float, TopoDS_Vertex]] = None,
                      circle_pcurves: Optional[Dict[int, object]] = None) -> Optional[_Pieces]:
    """An open chain's linkage curve between its two ends' crossings (or joins): one piece;
    on planes, a straight one is made a line (``topology._straight_linkage``), as the
    General Fuse path makes it: kept a B-spline, a box edge's solid moved its volume by
    4.9e-9 in a STEP round trip (as a line, 5e-14).  At a join the piece ends at the
    vertex it shares with the next blend's (``shared``, by β).  Given the exact pcurves
    of the circle the linkage runs on (a partial ring's, ``blend.circles``) on its base
    faces, by face key, the piece is an arc of that circle, t = ``blend.circle_scale`` β,
    as :func:`_cut_linkage` makes a whole ring's."""
    linkage = blend.linkage_p if side == 0 else blend.linkage_q
    curve = BRep_Tool.Curve_s(linkage, 0.0, 1.0)
    betas: List[float] = []
    for beta in sorted(crossings):
        if not betas or curve.Value(beta).Distance(curve.Value(betas[-1])) > 1e-3 * tol:
            betas.append(beta)
    if len(betas) != 2:
        return None
    edge_tol = BRep_Tool.Tolerance_s(linkage)
    builder = BRep_Builder()
    scale = 1.0
    if circle_pcurves:
        curve, scale = circle_curve(blend.circles[side]), blend.circle_scale
    vertices = _vertices_at(curve, [scale * beta for beta in betas], edge_tol)
    for k, beta in enumerate(betas):
        for at, vertex in (shared or {}).items():
            if abs(at - beta) <= 1e-12:
                vertices[k] = vertex
    maker = BRepBuilderAPI_MakeEdge(curve, vertices[0], vertices[1], scale * betas[0], scale * betas[1])
    if not maker.IsDone():
        return None
    edge = maker.Edge()
    builder.UpdateEdge(edge, edge_tol)
    if circle_pcurves:
        return _Pieces(BRepBuilderAPI_MakeEdge(curve).Edge(), betas, vertices, [edge], None, (scale, 0.0),
                       circle_pcurves)
    along = (1.0, 0.0)
    straight = T._straight_linkage(edge) if on_planes else None
    if straight is not None:  # a line, as the General Fuse path gives it
        line_edge, scale, shift = straight
        line = BRep_Tool.Curve_s(line_edge, 0.0, 1.0)
        t0, t1 = (scale * beta + shift for beta in betas)
        maker = BRepBuilderAPI_MakeEdge(line, vertices[0], vertices[1], t0, t1)
        if maker.IsDone():
            edge = maker.Edge()
            builder.UpdateEdge(edge, edge_tol)
            along = (scale, shift)
    return _Pieces(linkage, betas, vertices, [edge], None, along)


def _shortened(edge: TopoDS_Edge, vertices: Dict[int, TopoDS_Vertex], params: Dict[int, float], gap: float,
               around: Sequence[TopoDS_Face]) -> Optional[Tuple[TopoDS_Edge, Dict[int, TopoDS_Edge]]]:
    """The edge with its end at each vertex key of ``vertices`` moved to that new vertex,
    at the parameter ``params`` gives; and at each moved end the piece cut off (forward
    along the curve, between the old vertex and the new), for the strips.  Both on the edge's
    own curve and pcurves."""
    forward = TopoDS.Edge_s(edge.Oriented(TopAbs_FORWARD))
    t0, t1 = BRep_Tool.Range_s(forward)
    old = [TopExp.FirstVertex_s(forward), TopExp.LastVertex_s(forward)]
    ends, params_at = list(old), [t0, t1]
    for k, vertex in enumerate(old):
        if hash(vertex) in vertices:
            ends[k] = vertices[hash(vertex)]
            params_at[k] = params[hash(vertex)]
    if not params_at[0] < params_at[1]:
        return None
    tolerance = max(BRep_Tool.Tolerance_s(forward), 2.0 * gap)
    shortened = _piece_of(forward, ends[0], ends[1], params_at[0], params_at[1], tolerance, around)
    if shortened is None:
        return None
    cut_off = {}
    for k, vertex in enumerate(old):
        if hash(vertex) in vertices:
            piece = (_piece_of(forward, vertex, ends[0], t0, params_at[0], tolerance, around) if k == 0 else
                     _piece_of(forward, ends[1], vertex, params_at[1], t1, tolerance, around))
            if piece is None:
                return None
            cut_off[hash(vertex)] = piece
    return shortened, cut_off


def _piece_of(forward: TopoDS_Edge, first: TopoDS_Vertex, last: TopoDS_Vertex, t0: float, t1: float,
              tolerance: float, around: Sequence[TopoDS_Face]) -> Optional[TopoDS_Edge]:
    """The part [t0, t1] of an edge, between the given vertices, on its curve and its
    pcurves on the faces ``around`` (a seam's two)."""
    builder = BRep_Builder()
    new = TopoDS_Edge()
    builder.MakeEdge(new, BRep_Tool.Curve_s(forward, 0.0, 1.0), TopLoc_Location(), tolerance)
    builder.Add(new, first.Oriented(TopAbs_FORWARD))
    builder.Add(new, last.Oriented(TopAbs_REVERSED))
    for face in around:
        face = TopoDS.Face_s(face.Oriented(TopAbs_FORWARD))  # a seam's two pcurves as stored
        location = TopLoc_Location()
        surface = BRep_Tool.Surface_s(face, location)
        if BRep_Tool.IsClosed_s(forward, face):
            pcurves = [BRep_Tool.CurveOnSurface_s(TopoDS.Edge_s(forward.Oriented(o)), face, 0.0, 0.0)
                       for o in (TopAbs_FORWARD, TopAbs_REVERSED)]
            if any(p is None for p in pcurves):
                return None
            builder.UpdateEdge(new, pcurves[0], pcurves[1], surface, location, tolerance)
        else:
            pcurve = BRep_Tool.CurveOnSurface_s(forward, face, 0.0, 0.0)
            if pcurve is None:
                return None
            builder.UpdateEdge(new, pcurve, surface, location, tolerance)
    builder.Range(new, t0, t1)
    builder.SameParameter(new, BRep_Tool.SameParameter_s(forward))
    builder.SameRange(new, BRep_Tool.SameRange_s(forward))
    return new
