"""Planning an in-place insertion (:mod:`cq_vrfillet.in_place`): which side of each blend a
face lies on, the runs of chain edges in its wires, where the linkage curves cross the
edges beside them, the end faces' corners, the joins of a chain across faces, and
where a cap's side goes in."""

from __future__ import annotations

from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from scipy.spatial import cKDTree

from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepTools import BRepTools_WireExplorer
from OCP.Bnd import Bnd_Box
from OCP.Extrema import Extrema_LocateExtPC
from OCP.GeomAdaptor import GeomAdaptor_Curve
from OCP.GeomAPI import GeomAPI_ExtremaCurveCurve, GeomAPI_ProjectPointOnCurve, GeomAPI_ProjectPointOnSurf
from OCP.GeomAbs import GeomAbs_SurfaceType
from OCP.TopAbs import TopAbs_FORWARD, TopAbs_WIRE
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face, TopoDS_Vertex, TopoDS_Wire
from OCP.gp import gp_Pnt

from .. import apart
from ..brep import subshapes
from ..errors import raised_by_occt
from ..vec import radial_and_height


Side = Tuple[int, int]  # (blend, 0 for its P side or 1 for its Q side)


def _plan(base: Sequence[TopoDS_Face], owner_of: Dict[int, int], sides_of: Dict[int, set], blends, end_at: dict,
          join_at: dict, tol: float, inserts: dict, set_back: Optional[dict] = None):
    """For each base face its wires, each with its runs of chain edges (None where none),
    the breaks of each linkage where it crosses the edges beside a run, and for each such
    edge where its ends move: (plans, breaks, shorten), or None where a wire holds runs of
    two blends side by side or a crossing is missing.  ``set_back``: by vertex key, the
    short blend's far side at a setback mitre (:class:`cq_vrfillet.mitres.Setback`) and
    its β at the mitre's end (see :func:`_register`)."""
    plans = []  # (face, [(wire, runs or None when the wire is unchanged)])
    breaks: Dict[Side, List[float]] = {}
    # an edge beside a run: (the edge, {vertex key: (side, β, t on the edge, gap)})
    shorten: Dict[int, Tuple[TopoDS_Edge, Dict[int, Tuple[Side, float, float, float]]]] = {}
    for face in base:
        wires = []
        forward = TopoDS.Face_s(face.Oriented(TopAbs_FORWARD))  # its wires and edges as stored
        for wire in map(TopoDS.Wire_s, subshapes(forward, TopAbs_WIRE)):
            edges = _ordered_edges(wire, forward)
            chain_at = _through_poles(edges, [owner_of.get(hash(edge)) for edge in edges], join_at)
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
                            run.betas[k] = join_at[hash(vertex)][run.side[0]][run.side[1]]
                            breaks.setdefault(run.side, []).append(run.betas[k])
                        continue
                    beta = _register(blends, run.side, neighbour, vertex, end_at, join_at, tol, breaks, shorten,
                                     inserts, set_back)
                    if beta is None:
                        return None
                    run.betas[k] = beta
            wires.append((wire, runs))
        plans.append((face, wires))
    return plans, breaks, shorten


def _through_poles(edges: List[TopoDS_Edge], chain_at: List[Optional[int]], join_at: dict) -> List[Optional[int]]:
    """The wire's edges' blends (``chain_at``), with a degenerate edge between two chain
    edges that meet at a join there taken into the run before it: a sphere's pole where
    two of its rims meet a third edge at a corner (a box less a sphere centred on its
    corner).  The new face's loop goes round the corner by the blends' linkages and
    leaves the pole out; the strip taken keeps it, between the two rims."""
    n = len(edges)
    made = list(chain_at)
    for k, edge in enumerate(edges):
        before, after = chain_at[k - 1], chain_at[(k + 1) % n]
        if made[k] is None and n > 2 and BRep_Tool.Degenerated_s(edge) and before is not None and \
                after is not None and before != after:
            joined = join_at.get(hash(TopExp.FirstVertex_s(edge)), {})
            if before in joined and after in joined:
                made[k] = before
    return made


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


def _joins(chain, owners, blends, mitres: Sequence = (), corners: Sequence = ()
           ) -> Optional[Dict[int, Tuple[Tuple[int, Tuple[float, float]], ...]]]:
    """Where blends of a chain meet: for each chain vertex between edges of two blends (or
    three, at a sphere corner), (blend, (β of its end on its P side, on its Q side)) for
    each, by vertex key.

    At a cross section (a chain across faces) the two β's are one, the blend's end at
    the vertex.  Where the blend's edges run from this vertex to another, its ends go
    the way of its edges: the pairing of its end sections with the two vertices
    (:func:`_end_distances`) shorter by half at least than the crossed pairing (a short
    arc round a small blend, whose far end lies nearly as close to the vertex as its
    near one: a gusset's foot rolled round its rounded tip); else the end nearer the
    vertex by half at least.  At a mitre
    (:class:`cq_vrfillet.mitres.TracedMitre`, with ``mitres`` as (vertex, first blend,
    second blend, the traced mitre)) they are where the mitre meets each side; at a
    sphere corner (:class:`cq_vrfillet.mitres.SphereCorner`, in ``corners``) each blend's
    is its section through the ball's centre.  None where an end is not clear, or three
    blends meet at a vertex other than a sphere corner's."""
    mitred = {hash(vertex): (first, second, traced) for vertex, first, second, traced in mitres}
    cornered = {hash(corner.vertex): corner for corner in corners}
    at_vertex: Dict[int, Tuple[TopoDS_Vertex, set]] = {}
    for edge, owner in zip(chain, owners):
        for vertex in (TopExp.FirstVertex_s(edge), TopExp.LastVertex_s(edge)):
            at_vertex.setdefault(hash(vertex), (vertex, set()))[1].add(owner)
    path_ends = _path_ends(chain, owners)
    joins = {}
    for key, (vertex, found) in at_vertex.items():
        if len(found) < 2:
            continue
        if key in cornered:
            corner = cornered[key]
            if found != set(corner.blends):
                return None
            joins[key] = tuple((k, corner.betas[k]) for k in corner.blends)
            continue
        if len(found) > 2:
            return None
        if key in mitred:
            first, second, traced = mitred[key]
            if found != {first, second}:
                return None
            joins[key] = ((first, traced.betas[0]), (second, traced.betas[1]))
            continue
        point = np.array(BRep_Tool.Pnt_s(vertex).Coord())
        sides = []
        for b in sorted(found):
            surface = blends[b].surface
            if surface.IsVPeriodic():
                return None  # a closed blend has no ends to join
            ends = (surface.VKnot(1), surface.VKnot(surface.NbVKnots()))
            other = [v for v in path_ends.get(b, ()) if not v.IsSame(vertex)]
            if len(other) == 1:  # the blend's edges run from this vertex to that one: which way does it?
                to_here = _end_distances(surface, point)
                to_there = _end_distances(surface, np.array(BRep_Tool.Pnt_s(other[0]).Coord()))
                along, against = to_here[0] + to_there[1], to_here[1] + to_there[0]
                if not min(along, against) < 0.5 * max(along, against):
                    return None
                sides.append((b, (ends[0], ends[0]) if along < against else (ends[1], ends[1])))
                continue
            near, far = sorted(zip(_end_distances(surface, point), ends))
            if not near[0] < 0.5 * far[0]:
                return None
            sides.append((b, (near[1], near[1])))
        joins[key] = tuple(sides)
    return joins


def _path_ends(chain, owners) -> Dict[int, List[TopoDS_Vertex]]:
    """Each blend's edges' two end vertices (those of its edges' vertices that only one
    of them has), by blend; none for a blend whose edges close."""
    counted: Dict[int, Dict[int, list]] = {}
    for edge, owner in zip(chain, owners):
        for vertex in (TopExp.FirstVertex_s(edge), TopExp.LastVertex_s(edge)):
            counted.setdefault(owner, {}).setdefault(hash(vertex), [vertex, 0])[1] += 1
    return {b: [v for v, n in found.values() if n == 1] for b, found in counted.items()}


def _end_distances(surface, point: np.ndarray) -> Tuple[float, float]:
    """How far ``point`` (a join's vertex, on the chain's sharp edge) lies from each end
    of a blend: from the middle pole of its end cross section, where the tangent lines
    at the section's two contact points meet, which is the sharp edge's point in the
    section's plane.  A blend's linkage ends can lie nearly as far from the vertex at
    one end as at the other (a ball nearly as wide as a rounded corner), and a half
    ring's two end sections lie in one plane; its middle poles stay one at the vertex,
    one across the arc."""
    middle = (surface.NbUPoles() + 1) // 2
    return tuple(float(np.linalg.norm(np.array(surface.Pole(middle, column).Coord()) - point))
                 for column in (1, surface.NbVPoles()))


def _meeting_sides(joins: dict, mitres: Sequence = (), corners: Sequence = (), set_back: Optional[dict] = None
                   ) -> Dict[int, List[Tuple[Side, Side]]]:
    """At each join, the sides of its blends that meet at one vertex, in pairs.  At a cross
    section P meets P and Q meets Q; at a mitre the two sides on the shared face meet
    where their linkages cross, the other two on the third edge (but at a setback, whose
    vertex keys ``set_back`` holds: those end apart); at a sphere corner the two sides on
    each of its three faces, where the ball touches it."""
    meets: Dict[int, List[Tuple[Side, Side]]] = {}
    for key, entries in joins.items():
        (a, _), (b, _) = entries[:2]
        meets[key] = [((a, 0), (b, 0)), ((a, 1), (b, 1))]
    for vertex, first, second, traced in mitres:
        a, b = traced.touching
        meets[hash(vertex)] = [((first, a), (second, b))] + \
            ([] if set_back and hash(vertex) in set_back else [((first, 1 - a), (second, 1 - b))])
    for corner in corners:
        meets[hash(corner.vertex)] = [(one, other) for one, other, _ in corner.meets]
    return meets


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


def _linkage_crossing(blend, side: int, edge: TopoDS_Edge, vertex: TopoDS_Vertex, tol: float
              ) -> Optional[Tuple[float, float, float]]:
    """Where the blend's linkage on ``side`` crosses ``edge`` near the edge's end at
    ``vertex``: (β on the linkage, t on the edge, their distance); None when they do not
    meet inside the edge.  Found by projecting each curve's point onto the other in turn,
    from the linkage's point nearest the vertex (the two cross on their face at a good
    angle, a seam across a ring's contact circle at a right one: a few rounds;
    ``GeomAPI_ExtremaCurveCurve`` missed a sphere's seam across one), and where those
    settle off a crossing, among the curves' extrema (:func:`_extremal_crossing`)."""
    linkage = blend.linkage_p if side == 0 else blend.linkage_q
    curve = BRep_Tool.Curve_s(linkage, 0.0, 1.0)
    b0, b1 = BRep_Tool.Range_s(linkage)
    other = BRep_Tool.Curve_s(edge, 0.0, 1.0)
    if other is None:
        return None
    t0, t1 = BRep_Tool.Range_s(edge)

    def nearest(point: gp_Pnt, on, lo: float, hi: float, start: Optional[float] = None) -> Optional[float]:
        if start is not None:  # from a foot nearby: OCCT's local search (a global projection
            # samples the whole curve: 0.7 ms on an 872-pole linkage, the local one 0.015)
            local = Extrema_LocateExtPC(point, GeomAdaptor_Curve(on, lo, hi), start, 1e-12 * (hi - lo))
            if local.IsDone() and local.IsMin():
                return local.Point().Parameter()
        projection = GeomAPI_ProjectPointOnCurve(point, on, lo, hi)
        return projection.LowerDistanceParameter() if projection.NbPoints() else None

    reach = max(10.0 * tol, BRep_Tool.Tolerance_s(linkage), BRep_Tool.Tolerance_s(edge))
    margin = 1e-9 * (t1 - t0)
    found = _alternating_crossing(curve, b0, b1, other, t0, t1, BRep_Tool.Pnt_s(vertex), tol, nearest)
    if found is None or found[2] > reach or not (t0 + margin < found[1] < t1 - margin):
        found = _extremal_crossing(curve, b0, b1, other, t0, t1, BRep_Tool.Pnt_s(vertex), reach, margin)
    return found


def _alternating_crossing(curve, b0: float, b1: float, other, t0: float, t1: float, corner: gp_Pnt, tol: float,
                          nearest) -> Optional[Tuple[float, float, float]]:
    """:func:`_linkage_crossing`'s alternating projections from the linkage's point nearest
    ``corner``: (β, t, distance), or None where a projection fails.  After the first
    projection onto each curve, each starts from the last foot on it."""
    beta = nearest(corner, curve, b0, b1)
    t = None
    for _ in range(30):
        if beta is None:
            return None
        t = nearest(curve.Value(beta), other, t0, t1, t)
        if t is None:
            return None
        moved = nearest(other.Value(t), curve, b0, b1, beta)
        if moved is None:
            return None
        done = curve.Value(moved).Distance(curve.Value(beta)) <= 1e-3 * tol
        beta = moved
        if done:
            break
    return beta, t, curve.Value(beta).Distance(other.Value(t))


def _extremal_crossing(curve, b0: float, b1: float, other, t0: float, t1: float, corner: gp_Pnt, reach: float,
                       margin: float) -> Optional[Tuple[float, float, float]]:
    """Where the alternating projections settle off the crossing (a linkage round a thin
    cylinder whose point nearest the vertex lies far round it from where it crosses the
    seam: they stop where the two curves pass closest without meeting), the crossings
    among the curves' extrema (``GeomAPI_ExtremaCurveCurve``): of those within ``reach``
    inside the edge, the one nearest ``corner``; or None (also where OCCT's extrema fail,
    as on parallel curves)."""
    try:
        extrema = GeomAPI_ExtremaCurveCurve(curve, other, b0, b1, t0, t1)
        found = [(extrema.Distance(i), *extrema.Parameters(i)) for i in range(1, extrema.NbExtrema() + 1)]
    except Exception as exc:  # noqa: BLE001 - OCCT's own failures only
        if not raised_by_occt(exc):
            raise
        return None
    best = None
    for gap, beta, t in found:
        if gap <= reach and t0 + margin < t < t1 - margin:
            along = other.Value(t).Distance(corner)
            if best is None or along < best[0]:
                best = (along, (beta, t, gap))
    return None if best is None else best[1]


def _register(blends, side: Side, neighbour: TopoDS_Edge, vertex: TopoDS_Vertex, end_at: dict, join_at: dict,
              tol: float, breaks: Dict[Side, List[float]], shorten: dict, inserts: dict,
              set_back: Optional[dict] = None) -> Optional[float]:
    """Where the linkage on ``side`` crosses ``neighbour`` near ``vertex``, noted as a break
    of the linkage and as the new end of ``neighbour`` there; its β, or None.  At an open
    chain's end vertex the crossing is where the end's cut curve meets the blend's side
    (exact on a plane), the edge's parameter there by projection.  At a setback mitre the
    short blend's far side ends where the mitre does, off ``neighbour`` (the third edge,
    which the long blend's side shortens): the break only, and the long blend's cut
    noted in ``inserts`` to go between the two."""
    b, alpha = side
    if set_back and hash(vertex) in set_back and set_back[hash(vertex)][0] == side:
        beta = set_back[hash(vertex)][1]
        breaks.setdefault(side, []).append(beta)
        inserts[(hash(neighbour), hash(vertex))] = (side, beta, None)
        return beta
    if hash(vertex) in end_at:
        beta = end_at[hash(vertex)][1][alpha]
        crossing = _end_crossing(blends[b], alpha, neighbour, beta, tol)
        template = None if crossing is not None else _side_to(end_at[hash(vertex)][4], vertex, blends[b], alpha,
                                                              beta, tol)
        if template is not None:  # the end face stops short: a cap's side from the vertex, the edge kept
            breaks.setdefault(side, []).append(beta)
            inserts[(hash(neighbour), hash(vertex))] = (side, beta, template)
            return beta
    elif hash(vertex) in join_at:  # a join: the blend's end meets the edge between the next faces
        crossing = _end_crossing(blends[b], alpha, neighbour, join_at[hash(vertex)][b][alpha], tol)
    else:
        crossing = _linkage_crossing(blends[b], alpha, neighbour, vertex, tol)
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


def _strips_apart(chain, owners, blends, sides_of, tol: float, joins: dict, faces: dict,
                  end_at: Optional[dict] = None) -> bool:
    """Whether no two blends on one face could reach each other's strips: the boxes of each
    blend's chain edges and linkages do not meet, or for two rings about one axis their
    boxes in (radius, height) about it (:func:`_rings_apart`; a tube's rims, whose boxes
    hold each other), or the outlines of their strips on the face keep apart
    (:func:`_outlines_apart`; a slanted hole's rims beside the groove it cuts in the top),
    else the General Fuse path, which measures the strips and names an overlap; but for
    two blends joined at a cross section, which meet there.  ``faces``: the base faces by
    their keys in ``sides_of``; ``end_at``: the open ends by vertex key, as
    :func:`cq_vrfillet.in_place.insert_in_place` holds them (the end, its β on P and Q,
    ...)."""
    joined = {frozenset((b, c)) for sides in joins.values() for b, _ in sides for c, _ in sides if b != c}
    if len(blends) < 2:
        return True
    edges_of = [[e for i, e in enumerate(chain) if owners[i] == b] for b in range(len(blends))]
    boxes = []
    for b, blend in enumerate(blends):
        box = Bnd_Box()
        for edge in edges_of[b] + [blend.linkage_p, blend.linkage_q]:
            BRepBndLib.Add_s(edge, box, False)
        box.Enlarge(10.0 * tol)
        boxes.append(box)
    shared: Dict[int, List[int]] = {}
    for found in sides_of.values():
        for b, _ in found:
            shared.setdefault(b, [])
        for b, _ in found:
            shared[b].extend(c for c, _ in found if c != b)
    on = {}  # each blend's base faces
    for key, found in sides_of.items():
        for b, _ in found:
            on.setdefault(b, []).append(faces.get(key))
    outlines: Dict[Tuple[int, int], Optional["_Outline"]] = {}
    ends_of = _blend_ends(chain, joins, end_at or {})
    for b, others in shared.items():
        for c in others:
            if frozenset((b, c)) in joined or boxes[b].IsOut(boxes[c]):
                continue
            if _rings_apart(blends[b], blends[c], edges_of[b], edges_of[c], on.get(b, []) + on.get(c, []), tol):
                continue
            common = [key for key, found in sides_of.items() if {b, c} <= {k for k, _ in found}]
            if not all(_outlines_apart(outlines, blends, edges_of, ends_of, sides_of[key], faces.get(key), b, c, tol)
                       for key in common):
                return False
    return True


def _blend_ends(chain, joins: dict, end_at: dict) -> Dict[int, List[Tuple[np.ndarray, Tuple[float, float]]]]:
    """Each blend's ends, by blend: (the vertex's point, the end's β on P and on Q), at
    its joins and at the chain's open ends."""
    points = {hash(v): v for edge in chain for v in (TopExp.FirstVertex_s(edge), TopExp.LastVertex_s(edge))}
    ends: Dict[int, List[Tuple[np.ndarray, Tuple[float, float]]]] = {}
    for key, pairs in joins.items():
        for b, betas in pairs:
            ends.setdefault(b, []).append((np.array(BRep_Tool.Pnt_s(points[key]).Coord()), betas))
    for key, (end, betas, *_) in end_at.items():
        ends.setdefault(end.blend, []).append((np.array(BRep_Tool.Pnt_s(end.vertex).Coord()), betas))
    return ends


def _outlines_apart(outlines: dict, blends, edges_of, ends_of, found: set, face: Optional[TopoDS_Face], b: int,
                    c: int, tol: float) -> bool:
    """Whether the strips of blends ``b`` and ``c`` on one face (``found``: its (blend,
    side) pairs) lie apart: their outlines (:class:`_Outline`, kept in ``outlines`` by
    (blend, side)) keep more than 10 tol apart, less how far each outline's curves may
    stray from their samples, so the strips are apart or one holds the other; and
    neither holds the other, for each one's chain edges lie farther from the other's
    than that one's strip is wide (a hole's rim inside another's strip: its edges lie
    within the strip's width of that strip's edges)."""
    sides = {k: s for k, s in found}
    made = []
    for k in (b, c):
        if (k, sides[k]) not in outlines:
            outlines[(k, sides[k])] = _Outline.of(blends[k], sides[k], edges_of[k], ends_of.get(k, []), face)
        made.append(outlines[(k, sides[k])])
    first, second = made
    if first is None or second is None:
        return False
    if _nearest(first.points, second.points) - first.reach - second.reach <= 10.0 * tol:
        return False
    edges_apart = _nearest(first.edge_points, second.edge_points) - first.edge_reach - second.edge_reach
    return edges_apart > max(first.width, second.width) + 10.0 * tol


def _nearest(points: np.ndarray, others: np.ndarray) -> float:
    """The least distance between two sets of points."""
    return float(cKDTree(others).query(points, k=1)[0].min())


#: samples of each curve of a strip's outline (:class:`_Outline`)
_OUTLINE_SAMPLES = 129


class _Outline:
    """Samples of the outline of a blend's strip on one of its base faces, and bounds.

    The outline: its chain edges, its linkage there between its two ends' β (the whole
    linkage where it has no ends: a ring's), and at each end the segment from the
    vertex to the linkage's end, which the face's boundary or the join there follows
    (on a curved face bent from it by at most a quarter of its length).  ``reach``: how
    far the outline may lie from its samples ``points``, the curves between samples
    taken as at most 1.5 times their chords (:mod:`cq_vrfillet.apart`); ``edge_points``
    and ``edge_reach`` the same of the chain edges alone; ``width``: how far the strip
    may lie from its chain edges, 1.5 times its linkage's greatest distance from them
    plus the reaches (its cross curves run from edge to linkage)."""

    def __init__(self, points, reach: float, edge_points, edge_reach: float, width: float) -> None:
        self.points, self.reach = points, reach
        self.edge_points, self.edge_reach, self.width = edge_points, edge_reach, width

    @classmethod
    def of(cls, blend, side: int, edges: Sequence[TopoDS_Edge], ends, face: Optional[TopoDS_Face]
           ) -> Optional["_Outline"]:
        """The outline of ``blend``'s strip on ``face``, its side ``side``; None where the
        blend has neither two ends nor none."""
        if len(ends) not in (0, 2) or face is None:
            return None
        linkage = BRepAdaptor_Curve(blend.linkage_p if side == 0 else blend.linkage_q)
        if ends:
            low, high = sorted(float(betas[side]) for _, betas in ends)
        else:
            low, high = linkage.FirstParameter(), linkage.LastParameter()
        edge_samples = [_samples(BRepAdaptor_Curve(edge), None) for edge in edges]
        edge_points = np.vstack([points for points, _ in edge_samples])
        edge_reach = max(reach for _, reach in edge_samples)
        along, linkage_reach = _samples(linkage, (low, high))
        pieces, reach = [edge_points, along], max(edge_reach, linkage_reach)
        planar = BRepAdaptor_Surface(face).GetType() == GeomAbs_SurfaceType.GeomAbs_Plane
        for point, betas in ends:
            at = np.array(linkage.Value(float(betas[side])).Coord())
            length = float(np.linalg.norm(at - point))
            segment = point + np.linspace(0.0, 1.0, 17)[:, None] * (at - point)
            pieces.append(segment)
            reach = max(reach, apart.gap(segment) + (0.0 if planar else 0.25 * length))
        width = 1.5 * float(cKDTree(edge_points).query(along, k=1)[0].max()) + edge_reach + linkage_reach
        return cls(np.vstack(pieces), reach, edge_points, edge_reach, width)


def _samples(curve: BRepAdaptor_Curve, span: Optional[Tuple[float, float]]) -> Tuple[np.ndarray, float]:
    """A curve's points at equal steps of its parameter over ``span`` (its whole range when
    None), and how far the curve may lie from them (:func:`cq_vrfillet.apart.gap`)."""
    t0, t1 = span if span is not None else (curve.FirstParameter(), curve.LastParameter())
    points = np.array([curve.Value(float(t)).Coord() for t in np.linspace(t0, t1, _OUTLINE_SAMPLES)])
    return points, apart.gap(points)


#: base faces whose meridian about a ring's axis is a straight line
_STRAIGHT_MERIDIANS = (GeomAbs_SurfaceType.GeomAbs_Plane, GeomAbs_SurfaceType.GeomAbs_Cylinder,
                       GeomAbs_SurfaceType.GeomAbs_Cone)


def _rings_apart(first, second, first_edges, second_edges, faces, tol: float) -> bool:
    """Whether two ring blends (each linkage a circle, :attr:`topology.BlendFace.circles`)
    about one axis lie apart: their boxes in (radius, height) about the axis, each of its
    edge's points and its two contact circles, do not meet by 10 tol.  A blend's section
    lies in the triangle of its edge point and its contacts, and its strips on its faces
    run along their meridians, straight on a plane, a cylinder or a cone (``faces``, all
    of which must be such), so each blend turned about the axis lies in its box turned."""
    if any(circle is None for blend in (first, second) for circle in blend.circles):
        return False
    if any(face is None or BRepAdaptor_Surface(face).GetType() not in _STRAIGHT_MERIDIANS for face in faces):
        return False
    origin = np.asarray(first.circles[0][0], dtype=float)
    axis = np.asarray(first.circles[0][1], dtype=float)
    scale = max(1.0, float(np.abs(origin).max()))

    boxes = []
    for blend, edges in ((first, first_edges), (second, second_edges)):
        rows = []
        for centre, direction, _, radius in blend.circles:
            off_axis, height = radial_and_height(centre, origin, axis)
            if float(np.linalg.norm(np.cross(direction, axis))) > 1e-9 or float(off_axis[0]) > 1e-9 * scale:
                return False  # not about the same axis
            rows.append((float(radius), float(height[0])))
        for edge in edges:
            curve = BRepAdaptor_Curve(edge)
            ts = np.linspace(curve.FirstParameter(), curve.LastParameter(), 9)
            turned = np.c_[radial_and_height(np.array([curve.Value(t).Coord() for t in ts]), origin, axis)]
            if float(np.ptp(turned, axis=0).max()) > 1e-9 * scale:
                return False  # the edge is no circle about the axis
            rows.extend(map(tuple, turned))
        rows = np.array(rows)
        boxes.append((rows.min(axis=0), rows.max(axis=0)))
    (low_a, high_a), (low_b, high_b) = boxes
    return bool(((low_b - high_a) > 10.0 * tol).any() or ((low_a - high_b) > 10.0 * tol).any())
