"""Chains put into the solid in place: the faces around them rebuilt along the linkage
and cut curves, with no General Fuse.

A closed chain (a hole's rim, a post's foot or top, a cylinder through a plate) has no
ends, so its blend removes, or adds, one strip of each base face: the strip between the
chain's edges and the linkage curve on that face.  Each base face is rebuilt on its own
surface, with its other wires as they were:

- a wire made of chain edges only (the rim of a hole in a plate, the disk on top of a
  post) gives way to the linkage curve, whole;
- in a wire that also holds other edges (a cylinder's seam, the side lines of a
  cylinder split in two), each run of chain edges gives way to the piece of the linkage
  curve between the points where it crosses the edges before and after the run, and
  those edges are shortened to end there.

An open chain with one end face at each end (one face at the end vertex besides the
chain's own two) is put in the same way: its base faces' runs end at the edges they share
with the end faces, and each end face's corner at the chain's end vertex gives way to the
cut curve there, the two edges beside the corner shortened to the cut's ends (where the
cut meets the blend's sides).  The wire is the same whether the end face covers the
corner (a box's side at a convex edge, a pocket's floor at a concave one: the corner
goes) or not (a plate under a boss's convex edge, an L-block's side at its concave edge:
the face grows over it, where the General Fuse path adds a cap); the corner's strip,
bounded the same way, then runs against the face, and its share counts with the other
sign.  Where the end face stops short of the blend along a base face (a rib's toe on a
wider plate), the cap's side across that face (``topology._missing_cap_sides``) joins
the end vertex to the linkage's end: it goes into the base face's wire between the edge
beside the run, kept whole, and the linkage piece, and into the end face's corner
before the cut curve.

A chain across faces (a rounded box's top loop: one blend an edge, the other face
changing from edge to edge) is put in the same way: where two blends join at a cross
section their linkage pieces share one vertex a side (:func:`_join_vertices`), a run of
the common face through joins gives way to the blends' pieces in turn, and the join's
row is one edge of both blends, an iso-line on each (:func:`_join_edge`).

The linkage curves are cut into pieces at those crossings and, for a closed chain, at the
blend's own seam (its first cross section), so that every face around a piece shares its
edge and vertices; the blend face is bounded by the pieces and its seam or cut curves
(:func:`topology.bounded_blend_face`).  The General Fuse would have found the same
crossings by intersecting every tool edge with every face; here they are the crossings of
known curves.

Whenever the faces are not of that kind (a wire holds runs of two blends side by side
other than at a join, a shortened edge has a face that is not rebuilt, a crossing is
missing, two blends' strips could meet, an end face is also a base face of its own
blend, the solid so made is not valid where it changed), :func:`insert_in_place`
returns None and the caller takes the General Fuse
path, which also names what is wrong.
"""

from __future__ import annotations

import logging
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
from OCP.BRepTools import BRepTools, BRepTools_WireExplorer
from OCP.Bnd import Bnd_Box
from OCP.Geom import Geom_Plane
from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve, GeomAPI_ProjectPointOnSurf
from OCP.TopAbs import TopAbs_FACE, TopAbs_FORWARD, TopAbs_REVERSED, TopAbs_SHELL, TopAbs_WIRE
from OCP.TopExp import TopExp
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face, TopoDS_Shape, TopoDS_Vertex, TopoDS_Wire
from OCP.TopTools import TopTools_IndexedMapOfShape
from OCP.gp import gp_Pnt, gp_Vec2d

from .adjacency import adjacency
from .brep import subshapes
from . import topology as T
from .volumes import volume

log = logging.getLogger("cq_vrfillet")

Side = Tuple[int, int]  # (blend, 0 for its P side or 1 for its Q side)


def insert_in_place(shape: TopoDS_Shape, chain: Sequence[TopoDS_Edge], blends: Sequence, owners: Sequence[int],
                    near: np.ndarray, tol: float, ends: Sequence = (), sides: Optional[dict] = None
                    ) -> Optional[Tuple[TopoDS_Shape, float]]:
    """Chains replaced by their blends with the faces around them rebuilt in place (the
    module docstring); the new solid and its volume less the old one's, or None for the
    General Fuse path.  ``blends`` are :class:`topology.BlendFace`; ``owners[i]`` the blend
    of ``chain[i]``; ``near`` a point near the change (for the volume shares); ``ends``
    the open chains' ends (``topology._ChainEnd``), each cut by one curve.  Each blend
    has two ends, of those and of joins with the blends beside it (a chain across faces),
    or none and its own seam (a closed chain of one blend).  ``sides``: by end vertex key,
    the cap's sides across a base face where the end face stops short of the blend (a
    rib's toe: ``topology._missing_cap_sides``), each joining the vertex to the linkage's
    end there."""
    table = adjacency(shape)
    # an open chain's ends: where its cut curve crosses the blend's two sides, by vertex
    # (the end, its cut's β on P and Q, the cut, whether it runs from P, the cap's sides there)
    end_at: Dict[int, Tuple[object, Tuple[float, float], TopoDS_Edge, bool, List[TopoDS_Edge]]] = {}
    for end in ends:
        crossing = T._crossing(blends[end.blend].surface, end.cut)
        if crossing is None:
            return None
        beta_p, beta_q, cut, forward = crossing
        end_at[hash(end.vertex)] = (end, (beta_p, beta_q), cut, forward, list((sides or {}).get(hash(end.vertex), ())))
    joins = _joins(chain, owners, blends)
    if joins is None:
        return None
    join_at = {key: dict(pair) for key, pair in joins.items()}  # a join's vertex key: {blend: β of its end}
    # each blend has two ends (an open chain's ends or joins), or none and its own seam
    ended = [0] * len(blends)
    for b in [end.blend for end in ends] + [b for pair in joins.values() for b, _ in pair]:
        ended[b] += 1
    if any(count not in (0, 2) or (count == 0 and not blend.surface.IsVClosed())
           for count, blend in zip(ended, blends)):
        return None
    owner_of = {hash(edge): owners[i] for i, edge in enumerate(chain)}
    sides_of: Dict[int, set] = {}
    faces: Dict[int, TopoDS_Face] = {}
    for i, edge in enumerate(chain):
        around = table.faces_of_edge(edge)
        if len(around) != 2:
            return None
        for face in around:
            side = _side_of(face, blends[owners[i]], tol)
            if side is None:
                return None
            faces[hash(face)] = face
            sides_of.setdefault(hash(face), set()).add((owners[i], side))
    if any(len({b for b, _ in found}) != len(found) for found in sides_of.values()):
        return None  # one face on both sides of a blend
    if not _strips_apart(chain, owners, blends, sides_of, tol, joins):
        return None
    if any((end.blend, side) in sides_of.get(hash(end.face), ()) for end in ends for side in (0, 1)):
        return None  # an end face that is also a base face of its own blend
    base = list(faces.values())
    tools = [edge for blend in blends for edge in (blend.linkage_p, blend.linkage_q)]
    T._give_linkage_pcurves(blends, tools, base, tol)
    T._give_pcurves(base, tools, tol)
    T._give_planar_pcurves(base, tools)

    inserts: Dict[Tuple[int, int], tuple] = {}  # (edge key, vertex key): a cap's side to put in there
    planned = _plan(base, owner_of, sides_of, blends, end_at, join_at, tol, inserts)
    if planned is None:
        return None
    plans, breaks, shorten = planned
    arcs_of = _plan_corners(ends, table, sides_of, blends, end_at, join_at, tol, plans, breaks, shorten, inserts)
    if arcs_of is None:
        return None
    rebuilt_faces = set(faces) | {hash(end.face) for end in ends}
    for edge, _ in shorten.values():
        if any(hash(f) not in rebuilt_faces for f in table.faces_of_edge(edge)):
            return None  # a shortened edge of a face that stays as it is

    # the linkage curves cut into pieces at those crossings and at each blend's seam
    pieces: Dict[Side, "_Pieces"] = {}
    shared = _join_vertices(joins, blends, shorten, tol)  # (blend, side): {β: the vertex it shares there}
    if shared is None:
        return None
    for b, blend in enumerate(blends):
        for side in (0, 1):
            on_planes = all(isinstance(BRep_Tool.Surface_s(faces[key]), Geom_Plane)
                            for key, found in sides_of.items() if (b, side) in found)
            mine = breaks.get((b, side), [])
            made = (_cut_linkage(blend, side, mine, tol) if not ended[b] else
                    _cut_open_linkage(blend, side, mine, tol, on_planes, shared.get((b, side), {})))
            if made is None:
                return None
            pieces[(b, side)] = made
    for key, corner in arcs_of.items():  # the cut curves between the linkage pieces' ends
        end, betas, cut, forward, _ = end_at[key]
        at_p = pieces[(end.blend, 0)].vertex_at(betas[0])
        at_q = pieces[(end.blend, 1)].vertex_at(betas[1])
        corner.arc = T._arc_between(cut, at_p if forward else at_q, at_q if forward else at_p,
                                    blends[end.blend].surface)
        if corner.arc is None or not _give_pcurve_on(corner.arc, cut, end.face):
            return None
    side_edges: Dict[Tuple[int, int], TopoDS_Edge] = {}  # (edge key, vertex key): the side, from the vertex
    for (edge_key, vertex_key), (side, beta, template) in inserts.items():
        end = end_at[vertex_key][0]
        made = _side_edge(template, TopoDS.Vertex_s(end.vertex.Oriented(TopAbs_FORWARD)),
                          pieces[side].vertex_at(beta), tol)
        if made is None:
            return None
        side_edges[(edge_key, vertex_key)] = made
    shortened, cut_off = {}, {}
    for key, (edge, moved) in shorten.items():
        new = _shortened(edge, {v: pieces[s].vertex_at(beta) for v, (s, beta, t, gap) in moved.items()},
                         {v: t for v, (s, beta, t, gap) in moved.items()},
                         max([gap for (s, beta, t, gap) in moved.values()]), table.faces_of_edge(edge))
        if new is None:
            return None
        shortened[key] = new[0]
        cut_off[key] = new[1]

    new_faces, strips = [], []
    for face, wires in plans:
        rebuilt = _rebuilt_face(face, wires, pieces, shortened, cut_off, side_edges)
        if rebuilt is None:
            return None
        new_faces.append((face, rebuilt[0]))
        strips.append(rebuilt[1])
    made = _bounded_blends(blends, pieces, ends, end_at, arcs_of, joins, join_at, ended, tol)
    if made is None:
        return None
    blend_faces, join_edges = made

    base_map = TopTools_IndexedMapOfShape()
    for face in base + [end.face for end in ends]:
        base_map.Add(face)
    untouched = [f for f in subshapes(shape, TopAbs_FACE) if not base_map.Contains(f)]
    shells = [_face_map(shell) for shell in subshapes(shape, TopAbs_SHELL)]
    settled = []
    for old, new in new_faces:
        k = next((k for k, shell in enumerate(shells) if shell.Contains(old)), -1)
        if k < 0:
            return None
        settled.append((new, k))
    solid = T._assembled(shape, untouched, blend_faces, settled)
    if solid is None:
        log.debug("in place: the rebuilt faces do not make a closed shell; splitting instead")
        return None
    in_solid = _face_map(solid)
    blend_faces = [TopoDS.Face_s(in_solid.FindKey(in_solid.FindIndex(face))) for face in blend_faces]
    for face in blend_faces:
        T.sharpen_pcurves(solid, face, joins=join_edges)
    if not T.valid_where_changed(solid, shape, shells_known=True):  # through topology, where spies look
        log.debug("in place: the rebuilt faces do not make a valid solid; splitting instead")
        return None
    # the change: the blends' shares less the strips' (the faces' other wires cancel)
    blends_share, strips_share = T._share(blend_faces, near), T._share(strips, near)
    if blends_share is None or strips_share is None:
        return solid, volume(solid) - volume(shape)
    return solid, blends_share - strips_share


def _bounded_blends(blends, pieces: Dict[Side, "_Pieces"], ends, end_at: dict, arcs_of: dict, joins: dict,
                    join_at: dict, ended: List[int], tol: float
                    ) -> Optional[Tuple[List[TopoDS_Face], List[TopoDS_Edge]]]:
    """Each blend's face, bounded by its linkage pieces and, at each end, its cut curve or
    the cross section it shares with the next blend at a join (the lower β first), or its
    own seam; with the joins' edges.  None where an edge or a face cannot be made."""
    join_edges = {}  # a join's vertex key: the cross section its two blends share there
    for key, ((a, beta_a), (b, beta_b)) in joins.items():
        made = _join_edge(blends[a], beta_a, blends[b], beta_b, pieces[(a, 0)].vertex_at(beta_a),
                          pieces[(a, 1)].vertex_at(beta_a), tol)
        if made is None:
            return None
        join_edges[key] = made
    blend_faces = []
    for b, blend in enumerate(blends):
        p_side, q_side = pieces[(b, 0)], pieces[(b, 1)]
        if ended[b]:
            mine = [(sum(end_at[hash(end.vertex)][1]) / 2.0, arcs_of[hash(end.vertex)].arc, end_at[hash(end.vertex)][3])
                    for end in ends if end.blend == b]
            mine += [(join_at[key][b], join_edges[key], True) for key in joins if b in join_at[key]]
            ends_made = [(edge, forward) for _, edge, forward in sorted(mine, key=lambda e: e[0])]
        else:
            seam = T.closed_blend_seam(blend.surface, p_side.vertices[0], q_side.vertices[0])
            if seam is None:
                return None
            ends_made = [(seam, True), (seam, True)]
        made = T.bounded_blend_face(blend.surface, [p_side.edges, q_side.edges], ends_made,
                                    [p_side.along, q_side.along])
        if made is None:
            return None
        blend_faces.append(made)
    return blend_faces, list(join_edges.values())


def _plan(base: Sequence[TopoDS_Face], owner_of: Dict[int, int], sides_of: Dict[int, set], blends, end_at: dict,
          join_at: dict, tol: float, inserts: dict):
    """For each base face its wires, each with its runs of chain edges (None where none),
    the breaks of each linkage where it crosses the edges beside a run, and for each such
    edge where its ends move: (plans, breaks, shorten), or None where a wire holds runs of
    two blends side by side or a crossing is missing."""
    plans = []  # (face, [(wire, runs or None when the wire is unchanged)])
    breaks: Dict[Side, List[float]] = {}
    # an edge beside a run: (the edge, {vertex key: (side, β, t on the edge, gap)})
    shorten: Dict[int, Tuple[TopoDS_Edge, Dict[int, Tuple[Side, float, float, float]]]] = {}
    for face in base:
        wires = []
        forward = TopoDS.Face_s(face.Oriented(TopAbs_FORWARD))  # its wires and edges as stored
        for wire in map(TopoDS.Wire_s, subshapes(forward, TopAbs_WIRE)):
            edges = _ordered_edges(wire, forward)
            chain_at = [owner_of.get(hash(edge)) for edge in edges]
            if all(b is None for b in chain_at):
                wires.append((wire, None))
                continue
            runs = _runs(edges, chain_at, sides_of[hash(face)], join_at)
            if runs is None:
                return None
            for run in runs:
                for k, (neighbour, vertex) in enumerate(((run.before, run.start), (run.after, run.end))):
                    if neighbour is None:  # a join with the next blend, or a loop of one blend
                        if hash(vertex) in join_at:
                            run.betas[k] = join_at[hash(vertex)][run.side[0]]
                            breaks.setdefault(run.side, []).append(run.betas[k])
                        continue
                    beta = _register(blends, run.side, neighbour, vertex, end_at, join_at, tol, breaks, shorten,
                                     inserts)
                    if beta is None:
                        return None
                    run.betas[k] = beta
            wires.append((wire, runs))
        plans.append((face, wires))
    return plans, breaks, shorten


def _plan_corners(ends, table, sides_of: Dict[int, set], blends, end_at: dict, join_at: dict, tol: float,
                  plans: list, breaks: Dict[Side, List[float]], shorten: dict, inserts: dict
                  ) -> Optional[Dict[int, "_Corner"]]:
    """Each end face's corner at an open chain's end vertex, between the edges it shares
    with P and Q: the end faces added to ``plans``, those edges' new ends to ``breaks`` and
    ``shorten`` (as :func:`_plan` does for the runs); the corners by end vertex, or None
    where a corner or a crossing is not found.  An end face may hold several chains' ends."""
    arcs_of: Dict[int, _Corner] = {}
    end_faces: Dict[int, List[object]] = {}
    for end in ends:
        end_faces.setdefault(hash(end.face), []).append(end)
    for mine in end_faces.values():
        face = mine[0].face
        forward = TopoDS.Face_s(face.Oriented(TopAbs_FORWARD))
        corners = []
        for end in mine:
            corner = _corner(forward, end, table, sides_of)
            if corner is None:
                return None
            for neighbour, side in ((corner.before, corner.before_side), (corner.after, corner.after_side)):
                if _register(blends, (end.blend, side), neighbour, end.vertex, end_at, join_at, tol, breaks,
                             shorten, inserts) is None:
                    return None
            arcs_of[hash(end.vertex)] = corner
            corners.append(corner)
        planned = next((k for k, (known, _) in enumerate(plans) if known.IsSame(face)), None)
        if planned is not None:  # an end face that is also a base face (of another chain): one plan
            wires = [(wire, (runs or []) + [c for c in corners if wire.IsSame(c.wire)] or None)
                     for wire, runs in plans[planned][1]]
            plans[planned] = (plans[planned][0], wires)
            continue
        wires = []
        for wire in map(TopoDS.Wire_s, subshapes(forward, TopAbs_WIRE)):
            here = [c for c in corners if wire.IsSame(c.wire)]
            wires.append((wire, here or None))
        plans.append((face, wires))
    return arcs_of


# -- which side, runs, crossings ---------------------------------------------------------
def _joins(chain, owners, blends) -> Optional[Dict[int, Tuple[Tuple[int, float], Tuple[int, float]]]]:
    """Where two blends of a chain across faces meet at a cross section: for each chain
    vertex between edges of two blends, (blend, β of its end there) for both, by vertex
    key; the end is the one whose P-side point is the nearer to the vertex (by half at
    least).  None where that end is not clear, or three blends meet at a vertex."""
    at_vertex: Dict[int, Tuple[TopoDS_Vertex, set]] = {}
    for edge, owner in zip(chain, owners):
        for vertex in (TopExp.FirstVertex_s(edge), TopExp.LastVertex_s(edge)):
            at_vertex.setdefault(hash(vertex), (vertex, set()))[1].add(owner)
    joins = {}
    for key, (vertex, found) in at_vertex.items():
        if len(found) < 2:
            continue
        if len(found) > 2:
            return None
        point = BRep_Tool.Pnt_s(vertex)
        sides = []
        for b in sorted(found):
            surface = blends[b].surface
            ends = (surface.VKnot(1), surface.VKnot(surface.NbVKnots()))
            curve = BRep_Tool.Curve_s(blends[b].linkage_p, 0.0, 1.0)
            near, far = sorted(((curve.Value(beta).Distance(point), beta) for beta in ends))
            if not near[0] < 0.5 * far[0]:
                return None
            sides.append((b, near[1]))
        joins[key] = tuple(sides)
    return joins


def _join_vertices(joins: dict, blends, shorten: dict, tol: float) -> Optional[Dict[Side, Dict[float, TopoDS_Vertex]]]:
    """At each join, one vertex a side for the two blends' linkage pieces (and the edge
    between their faces shortened to it): at the middle of the two linkage ends, its
    tolerance covering them and that edge's end; None where those lie more than 10 tol
    apart (the two blends' end rows are not one cross section)."""
    builder = BRep_Builder()
    shared: Dict[Side, Dict[float, TopoDS_Vertex]] = {}
    for key, ((a, beta_a), (b, beta_b)) in joins.items():
        for side in (0, 1):
            ends = [np.array(BRep_Tool.Curve_s(blend.linkage_p if side == 0 else blend.linkage_q, 0.0, 1.0)
                             .Value(beta).Coord()) for blend, beta in ((blends[a], beta_a), (blends[b], beta_b))]
            middle = 0.5 * (ends[0] + ends[1])
            reach = float(np.linalg.norm(ends[0] - ends[1])) / 2.0
            for edge, moved in shorten.values():  # the edge the two faces share, ending here
                if key in moved and moved[key][0][1] == side:
                    curve = BRep_Tool.Curve_s(edge, 0.0, 1.0)
                    reach = max(reach, float(np.linalg.norm(np.array(curve.Value(moved[key][2]).Coord()) - middle)))
            if reach > 5.0 * tol:
                return None
            linkages = [blend.linkage_p if side == 0 else blend.linkage_q for blend in (blends[a], blends[b])]
            tolerance = max(1e-7, 1.5 * reach, *(BRep_Tool.Tolerance_s(linkage) for linkage in linkages))
            vertex = TopoDS_Vertex()
            builder.MakeVertex(vertex, gp_Pnt(*middle.tolist()), tolerance)
            shared.setdefault((a, side), {})[beta_a] = vertex
            shared.setdefault((b, side), {})[beta_b] = vertex
    return shared


def _join_edge(first, beta_first: float, second, beta_second: float, at_p: TopoDS_Vertex, at_q: TopoDS_Vertex,
               tol: float) -> Optional[TopoDS_Edge]:
    """The cross section two blends share at a join: the first's row at β, from its P side
    to its Q side, with its pcurves on both blends (their iso-lines there) and a tolerance
    that covers the second's row; None where the rows lie more than 10 tol apart."""
    from OCP.Geom2d import Geom2d_Line
    from OCP.gp import gp_Dir2d, gp_Pnt2d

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


def _side_of(face: TopoDS_Face, blend, tol: float) -> Optional[int]:
    """0 when the blend's P linkage lies on the face's surface, 1 for its Q linkage."""
    surface = BRep_Tool.Surface_s(face)
    for side, linkage in ((0, blend.linkage_p), (1, blend.linkage_q)):
        curve = BRep_Tool.Curve_s(linkage, 0.0, 1.0)
        t0, t1 = BRep_Tool.Range_s(linkage)
        point = curve.Value(t0 + 0.381966 * (t1 - t0))
        projection = GeomAPI_ProjectPointOnSurf(point, surface)
        if projection.NbPoints() and projection.LowerDistance() <= max(10.0 * tol, BRep_Tool.Tolerance_s(linkage)):
            return side
    return None


def _ordered_edges(wire: TopoDS_Wire, face: TopoDS_Face) -> List[TopoDS_Edge]:
    """The wire's edges in the order they run on the face, each oriented as it runs."""
    explorer = BRepTools_WireExplorer(TopoDS.Wire_s(wire), face)
    edges = []
    while explorer.More():
        edges.append(TopoDS.Edge_s(explorer.Current()))
        explorer.Next()
    return edges


class _Run:
    """A run of chain edges of one blend in a wire: its edges as they run, the edges
    before and after it (None for a wire of chain edges only) and its end vertices."""

    def __init__(self, side: Side, edges: List[TopoDS_Edge], before: Optional[TopoDS_Edge],
                 after: Optional[TopoDS_Edge], group: int = 0) -> None:
        self.side, self.edges, self.before, self.after = side, edges, before, after
        self.group = group  # runs of one group follow each other through joins
        self.start = TopExp.FirstVertex_s(edges[0], True)
        self.end = TopExp.LastVertex_s(edges[-1], True)
        self.betas = [0.0, 0.0]  # where the linkage crosses ``before`` and ``after``


def _runs(edges: List[TopoDS_Edge], chain_at: List[Optional[int]], sides: set, join_at: dict
          ) -> Optional[List[_Run]]:
    """The wire's runs of chain edges, one per blend: a run ends at an edge of no chain (its
    ``before`` or ``after``) or at a join with the next blend's run (None there, as for a
    wire that is one blend's loop); runs through joins make one group.  None where runs
    of two blends meet other than at a join."""
    side_of = {b: side for b, side in sides}
    n = len(edges)
    if all(b is not None for b in chain_at):
        if len(set(chain_at)) == 1:
            return [_Run((chain_at[0], side_of[chain_at[0]]), edges, None, None)]
        start = next(k for k in range(n) if chain_at[k] != chain_at[k - 1])  # begin at a join
    else:
        start = next(k for k, b in enumerate(chain_at) if b is None)  # begin on an edge of no chain
    edges, chain_at = edges[start:] + edges[:start], chain_at[start:] + chain_at[:start]
    runs, k, group = [], 0, 0
    while k < n:
        if chain_at[k] is None:
            k += 1
            group += 1
            continue
        j = k
        while j < n and chain_at[j] == chain_at[k]:
            j += 1
        joined_before = chain_at[k - 1] is not None
        joined_after = chain_at[j % n] is not None
        for joined, vertex in ((joined_before, TopExp.FirstVertex_s(edges[k], True)),
                               (joined_after, TopExp.LastVertex_s(edges[j - 1], True))):
            if joined and not (hash(vertex) in join_at and chain_at[k] in join_at[hash(vertex)]):
                return None  # runs of two blends meet other than at a join
        runs.append(_Run((chain_at[k], side_of[chain_at[k]]), edges[k:j], None if joined_before else edges[k - 1],
                         None if joined_after else edges[j % n], group))
        k = j
    return runs


def _crossing(blend, side: int, edge: TopoDS_Edge, vertex: TopoDS_Vertex, tol: float
              ) -> Optional[Tuple[float, float, float]]:
    """Where the blend's linkage on ``side`` crosses ``edge`` near the edge's end at
    ``vertex``: (β on the linkage, t on the edge, their distance); None when they do not
    meet inside the edge.  Found by projecting each curve's point onto the other in turn,
    from the linkage's point nearest the vertex (the two cross on their face at a good
    angle, a seam across a ring's contact circle at a right one: a few rounds;
    ``GeomAPI_ExtremaCurveCurve`` missed a sphere's seam across one)."""
    linkage = blend.linkage_p if side == 0 else blend.linkage_q
    curve = BRep_Tool.Curve_s(linkage, 0.0, 1.0)
    b0, b1 = BRep_Tool.Range_s(linkage)
    other = BRep_Tool.Curve_s(edge, 0.0, 1.0)
    if other is None:
        return None
    t0, t1 = BRep_Tool.Range_s(edge)

    def nearest(point: gp_Pnt, on, lo: float, hi: float) -> Optional[float]:
        projection = GeomAPI_ProjectPointOnCurve(point, on, lo, hi)
        return projection.LowerDistanceParameter() if projection.NbPoints() else None

    beta = nearest(BRep_Tool.Pnt_s(vertex), curve, b0, b1)
    t = None
    for _ in range(30):
        if beta is None:
            return None
        t = nearest(curve.Value(beta), other, t0, t1)
        if t is None:
            return None
        moved = nearest(other.Value(t), curve, b0, b1)
        if moved is None:
            return None
        done = curve.Value(moved).Distance(curve.Value(beta)) <= 1e-3 * tol
        beta = moved
        if done:
            break
    gap = curve.Value(beta).Distance(other.Value(t))
    if gap > max(10.0 * tol, BRep_Tool.Tolerance_s(linkage), BRep_Tool.Tolerance_s(edge)):
        return None
    margin = 1e-9 * (t1 - t0)
    if not (t0 + margin < t < t1 - margin):
        return None
    return beta, t, gap


def _register(blends, side: Side, neighbour: TopoDS_Edge, vertex: TopoDS_Vertex, end_at: dict, join_at: dict,
              tol: float, breaks: Dict[Side, List[float]], shorten: dict, inserts: dict) -> Optional[float]:
    """Where the linkage on ``side`` crosses ``neighbour`` near ``vertex``, noted as a break
    of the linkage and as the new end of ``neighbour`` there; its β, or None.  At an open
    chain's end vertex the crossing is where the end's cut curve meets the blend's side
    (exact on a plane), the edge's parameter there by projection."""
    b, alpha = side
    if hash(vertex) in end_at:
        beta = end_at[hash(vertex)][1][alpha]
        crossing = _end_crossing(blends[b], alpha, neighbour, beta, tol)
        template = None if crossing is not None else _side_to(end_at[hash(vertex)][4], vertex, blends[b], alpha,
                                                              beta, tol)
        if template is not None:  # the end face stops short: a cap's side from the vertex, the edge kept
            breaks.setdefault(side, []).append(beta)
            inserts[(hash(neighbour), hash(vertex))] = (side, beta, template)
            return beta
    elif hash(vertex) in join_at:  # a join: the blend's end row meets the edge between the next faces
        crossing = _end_crossing(blends[b], alpha, neighbour, join_at[hash(vertex)][b], tol)
    else:
        crossing = _crossing(blends[b], alpha, neighbour, vertex, tol)
    if crossing is None:
        return None
    beta, t, gap = crossing
    breaks.setdefault(side, []).append(beta)
    known = shorten.setdefault(hash(neighbour), (neighbour, {}))
    known[1][hash(vertex)] = (side, beta, t, gap)
    return beta


def _side_to(sides: Sequence[TopoDS_Edge], vertex: TopoDS_Vertex, blend, alpha: int, beta: float, tol: float
             ) -> Optional[TopoDS_Edge]:
    """Of a sided end's cap sides, the one from ``vertex`` to the linkage's point at β on
    side ``alpha`` (each end within 10 tol), or None."""
    linkage = blend.linkage_p if alpha == 0 else blend.linkage_q
    point = BRep_Tool.Curve_s(linkage, 0.0, 1.0).Value(beta)
    corner = BRep_Tool.Pnt_s(vertex)
    for side in sides:
        curve = BRep_Tool.Curve_s(side, 0.0, 1.0)
        t0, t1 = BRep_Tool.Range_s(side)
        ends = [curve.Value(t0), curve.Value(t1)]
        reach = max(10.0 * tol, BRep_Tool.Tolerance_s(side))
        if any(ends[k].Distance(corner) <= reach and ends[1 - k].Distance(point) <= reach for k in (0, 1)):
            return side
    return None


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


def _end_crossing(blend, side: int, edge: TopoDS_Edge, beta: float, tol: float
                  ) -> Optional[Tuple[float, float, float]]:
    """(β, the parameter on ``edge`` of the linkage's point at β, their distance); None
    when that point is not on the edge, inside it."""
    linkage = blend.linkage_p if side == 0 else blend.linkage_q
    point = BRep_Tool.Curve_s(linkage, 0.0, 1.0).Value(beta)
    other = BRep_Tool.Curve_s(edge, 0.0, 1.0)
    if other is None:
        return None
    t0, t1 = BRep_Tool.Range_s(edge)
    projection = GeomAPI_ProjectPointOnCurve(point, other, t0, t1)
    if projection.NbPoints() == 0:
        return None
    t, gap = projection.LowerDistanceParameter(), projection.LowerDistance()
    margin = 1e-9 * (t1 - t0)
    if gap > max(10.0 * tol, BRep_Tool.Tolerance_s(linkage), BRep_Tool.Tolerance_s(edge)) or \
            not (t0 + margin < t < t1 - margin):
        return None
    return beta, t, gap


class _Corner:
    """An end face's corner at an open chain's end vertex: its wire, the edges before and
    after the vertex as the wire runs (one shared with P, one with Q) and their sides; the
    cut curve between them (``arc``, once made) replaces the corner."""

    def __init__(self, wire: TopoDS_Wire, before: TopoDS_Edge, after: TopoDS_Edge, before_side: int,
                 after_side: int, vertex: TopoDS_Vertex) -> None:
        self.wire, self.before, self.after = wire, before, after
        self.before_side, self.after_side, self.vertex = before_side, after_side, vertex
        self.edges: List[TopoDS_Edge] = []  # a corner holds no chain edge (a run does)
        self.arc: Optional[TopoDS_Edge] = None


def _corner(face: TopoDS_Face, end, table, sides_of: Dict[int, set]) -> Optional[_Corner]:
    """The corner of ``face`` (forward) at ``end.vertex``, or None unless one wire runs
    through the vertex by two edges, each shared with one of the blend's base faces."""
    found = None
    for wire in map(TopoDS.Wire_s, subshapes(face, TopAbs_WIRE)):
        edges = _ordered_edges(wire, face)
        for k, edge in enumerate(edges):
            after = edges[(k + 1) % len(edges)]
            if not TopExp.LastVertex_s(edge, True).IsSame(end.vertex):
                continue
            if found is not None:
                return None
            sides = []
            for neighbour in (edge, after):
                others = [f for f in table.faces_of_edge(neighbour) if not f.IsSame(face)]
                side = [s for f in others for b, s in sides_of.get(hash(f), ()) if b == end.blend]
                if len(others) != 1 or len(side) != 1:
                    return None
                sides.append(side[0])
            if sides[0] == sides[1]:
                return None
            found = _Corner(wire, edge, after, sides[0], sides[1], end.vertex)
    return found


def _give_pcurve_on(arc: TopoDS_Edge, cut: TopoDS_Edge, face: TopoDS_Face) -> bool:
    """The cut curve's pcurve on the end face's surface given to its arc edge (a plane's
    is made when asked); False when there is none."""
    from OCP.Geom import Geom_Plane

    location = TopLoc_Location()
    surface = BRep_Tool.Surface_s(face, location)
    pcurve = BRep_Tool.CurveOnSurface_s(cut, surface, location, 0.0, 0.0)
    if pcurve is None:
        return isinstance(BRep_Tool.Surface_s(face), Geom_Plane)
    BRep_Builder().UpdateEdge(arc, pcurve, surface, location, BRep_Tool.Tolerance_s(arc))
    return True


def _strips_apart(chain, owners, blends, sides_of, tol: float, joins: dict) -> bool:
    """Whether no two blends on one face could reach each other's strips: the boxes of each
    blend's chain edges and linkages do not meet (else the General Fuse path, which
    measures the strips and names an overlap), but for two blends joined at a cross
    section, which meet there."""
    joined = {frozenset(b for b, _ in sides) for sides in joins.values()}
    if len(blends) < 2:
        return True
    boxes = []
    for b, blend in enumerate(blends):
        box = Bnd_Box()
        for edge in [e for i, e in enumerate(chain) if owners[i] == b] + [blend.linkage_p, blend.linkage_q]:
            BRepBndLib.Add_s(edge, box, False)
        box.Enlarge(10.0 * tol)
        boxes.append(box)
    shared: Dict[int, List[int]] = {}
    for found in sides_of.values():
        for b, _ in found:
            shared.setdefault(b, [])
        for b, _ in found:
            shared[b].extend(c for c, _ in found if c != b)
    return not any(not boxes[b].IsOut(boxes[c]) for b, others in shared.items() for c in others
                   if frozenset((b, c)) not in joined)


# -- the pieces, the shortened edges, the faces -------------------------------------------
class _Pieces:
    """A linkage curve cut at its breaks: vertices at each break (the first at the blend's
    seam, β = the surface's first V knot) and the edges between them, forward along β."""

    def __init__(self, linkage: TopoDS_Edge, betas: List[float], vertices: List[TopoDS_Vertex],
                 edges: List[TopoDS_Edge], period: Optional[float], along: Tuple[float, float] = (1.0, 0.0)) -> None:
        self.linkage, self.betas, self.vertices, self.edges, self.period = linkage, betas, vertices, edges, period
        self.along = along  # the pieces' parameter t = scale β + shift (a line's), identity for the linkage's own
        self.closed = period is not None  # an open linkage has a vertex more than pieces

    def index(self, beta: float) -> int:
        if not self.closed:
            return int(np.argmin([abs(beta - b) for b in self.betas]))
        first = self.betas[0]
        wrapped = first + (beta - first) % self.period
        return int(np.argmin([min(abs(wrapped - b), abs(wrapped - b - self.period)) for b in self.betas]))

    def vertex_at(self, beta: float) -> TopoDS_Vertex:
        return self.vertices[self.index(beta)]


def _cut_linkage(blend, side: int, crossings: List[float], tol: float) -> Optional[_Pieces]:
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
    vertices = _vertices_at(curve, betas, edge_tol)
    edges = []
    for k, beta in enumerate(betas):
        end = betas[k + 1] if k + 1 < len(betas) else last
        maker = BRepBuilderAPI_MakeEdge(curve, vertices[k], vertices[(k + 1) % len(betas)], beta, end)
        if not maker.IsDone():
            return None
        edge = maker.Edge()
        builder.UpdateEdge(edge, edge_tol)
        edges.append(edge)
    return _Pieces(linkage, betas, vertices, edges, period)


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
                      shared: Optional[Dict[float, TopoDS_Vertex]] = None) -> Optional[_Pieces]:
    """An open chain's linkage curve between its two ends' crossings (or joins): one piece;
    on planes, a straight one is made a line (``topology._straight_linkage``), as the
    General Fuse path makes it: kept a B-spline, a box edge's solid moved its volume by
    4.9e-9 in a STEP round trip (as a line, 5e-14).  At a join the piece ends at the
    vertex it shares with the next blend's (``shared``, by β)."""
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
    vertices = _vertices_at(curve, betas, edge_tol)
    for k, beta in enumerate(betas):
        for at, vertex in (shared or {}).items():
            if abs(at - beta) <= 1e-12:
                vertices[k] = vertex
    maker = BRepBuilderAPI_MakeEdge(curve, vertices[0], vertices[1], betas[0], betas[1])
    if not maker.IsDone():
        return None
    edge = maker.Edge()
    builder.UpdateEdge(edge, edge_tol)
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


def _rebuilt_face(face: TopoDS_Face, wires, pieces: Dict[Side, _Pieces], shortened: Dict[int, TopoDS_Edge],
                  cut_off: Dict[int, Dict[int, TopoDS_Edge]], side_edges: Optional[dict] = None
                  ) -> Optional[Tuple[TopoDS_Face, TopoDS_Face]]:
    """The face on its own surface with its changed wires rebuilt: each run replaced by
    the linkage pieces between its crossings (with their pcurves on the face, moved by
    whole periods into the face's parameter box), the edges beside runs shortened.

    Also the *strips* the change takes from the face, as one face: a wire of chain edges
    only with its linkage loop reversed (an annulus); each run with the pieces cut off
    the edges beside it and its linkage pieces reversed.  Their share (``faces_volume``)
    is the old face's less the new one's, without the unchanged wires (a plate's 90)
    and without the cancellation of two large shares of a face far from the reference
    point (3 rims of 11752.stp: 1.7e-5 of the change from whole faces by OCCT's rule,
    where trimmed cylinders get no closed form)."""
    builder = BRep_Builder()
    location = TopLoc_Location()
    surface = BRep_Tool.Surface_s(face, location)
    orientation, face = face.Orientation(), TopoDS.Face_s(face.Oriented(TopAbs_FORWARD))
    side_edges = side_edges or {}

    def into(edge: TopoDS_Edge, vertex: TopoDS_Vertex) -> Optional[TopoDS_Edge]:
        """A cap's side put in where ``edge`` meets ``vertex``, running away from it."""
        made = side_edges.get((hash(edge), hash(vertex)))
        return None if made is None else TopoDS.Edge_s(made)

    def tail(edge: TopoDS_Edge, vertex: TopoDS_Vertex) -> TopoDS_Edge:
        """What the change takes beside ``edge`` up to ``vertex``, running towards it: the
        piece cut off, or a cap's side."""
        side = into(edge, vertex)
        if side is not None:
            return TopoDS.Edge_s(side.Reversed())
        return TopoDS.Edge_s(cut_off[hash(edge)][hash(vertex)].Oriented(edge.Orientation()))

    def head(edge: TopoDS_Edge, vertex: TopoDS_Vertex) -> TopoDS_Edge:
        """The same from ``vertex`` along ``edge``, running away from it."""
        side = into(edge, vertex)
        if side is not None:
            return side
        return TopoDS.Edge_s(cut_off[hash(edge)][hash(vertex)].Oriented(edge.Orientation()))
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
                        strip_loops.append([tail(corner.before, corner.vertex), head(corner.after, corner.vertex),
                                            TopoDS.Edge_s(arc.Reversed())])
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
                    strip_loops.append([tail(first.before, first.start)] + chain_edges + [head(run.after, run.end)]
                                       + [TopoDS.Edge_s(e.Reversed()) for e in reversed(linkage)])
        periods = _periods(face)
        for edge in loop:  # each piece's pcurve on this face
            if _pcurve_on(edge, surface, location, bounds, periods, pieces) is False:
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
    from OCP.gp import gp_Vec

    return gp_Vec()


def _periods(face: TopoDS_Face) -> Tuple[float, float]:
    """The face's periods in u and v (0 where not periodic), as its adaptor sees them: a
    trimmed cylinder (``Geom_RectangularTrimmedSurface``, as STEP files give them) has its
    basis's period, which the trimmed surface itself does not report."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface

    adaptor = BRepAdaptor_Surface(face, False)
    return (adaptor.UPeriod() if adaptor.IsUPeriodic() else 0.0, adaptor.VPeriod() if adaptor.IsVPeriodic() else 0.0)


def _pcurve_on(edge: TopoDS_Edge, surface, location: TopLoc_Location, bounds, periods: Tuple[float, float],
               pieces: Dict[Side, _Pieces]) -> Optional[bool]:
    """A linkage piece's pcurve on the face, from its whole linkage's, moved by whole
    periods so that the piece's middle lies in the face's parameter box; False when the
    linkage has none there, None for an edge that is not a piece (it has its own)."""
    owner = next((p for p in pieces.values() if any(edge.IsSame(e) for e in p.edges)), None)
    if owner is None:
        return None
    if owner.along != (1.0, 0.0):  # a line on a plane: OCCT makes its pcurve when asked
        return isinstance(surface, Geom_Plane)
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
    pcurve = whole if shift == [0.0, 0.0] else whole.Translated(gp_Vec2d(*shift))
    BRep_Builder().UpdateEdge(TopoDS.Edge_s(edge.Oriented(TopAbs_FORWARD)), pcurve, surface, location,
                              BRep_Tool.Tolerance_s(edge))
    return True


def _face_map(shape: TopoDS_Shape) -> TopTools_IndexedMapOfShape:
    from OCP.TopExp import TopExp as Explorer

    found = TopTools_IndexedMapOfShape()
    Explorer.MapShapes_s(shape, TopAbs_FACE, found)
    return found
