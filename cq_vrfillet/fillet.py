"""The one core operation: ``vr_fillet(shape, edges, law, kind, tol)``.

For each selected edge: orient its two faces for the ball (convex or concave), march
the spine (past the face ends by a margin), fit centre and linkage curves together,
sweep the cross-section arc into the blend surface, and put the blend into the solid.
The caller's shape is never modified: every stage builds new OCCT shapes.  The result
is a valid solid (``BRepCheck_Analyzer``) or the call raises a :class:`VRFilletError`:
what each insertion made is checked with the faces around it, the shells whole, and
the faces it did not touch are the caller's own (a fault there, far from the fillets,
is the caller's as it was; ``BRepCheck_Analyzer`` of the input tells).
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import math
from dataclasses import dataclass
from typing import Any, Iterable, List, Optional, Sequence, Tuple

import numpy as np

from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.BRepBndLib import BRepBndLib
from OCP.Bnd import Bnd_Box
from OCP.TopAbs import TopAbs_EDGE, TopAbs_SOLID, TopAbs_VERTEX
from OCP.TopExp import TopExp
from OCP.TopTools import TopTools_IndexedMapOfShape
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face, TopoDS_Shape
from OCP.gp import gp_Pnt, gp_Vec

from .adjacency import adjacency, face_boxes, forget
from .apart import forget_samples
from .blend import build_blend_surface
from .brep import compound
from .check import DEFAULT_ANGLE_LIMIT, DEFAULT_GAP_LIMIT, edges_continuity, is_blend_face
from .cylindrical import cylinder_curves
from .cylindrical_spines import cylinder_arc_spine, cylinder_spine
from .edges import as_topods_edge, edge_point_and_tangent, edge_surfaces, faces_of_edge
from .errors import (BallFitError, BudgetExceededError, OverlapError, RefinementError, SelectionError, SpineError,
                     StepTooSmallError, VRFilletError)
from .fit import fit_spine, straight_fit
from .follow import MarchOptions
from .groups import Groups
from .laws import RadiusLaw
from .march import march_spine
from .occt_geometry import blend_geom_surface, forget_curves
from .pcurves import faces_of_edge_among
from .mitres import (Junction, MixedCorner, insert_mitred_blends, mitre_possible, mixed_first, rolled_first,
                     sphere_corner_possible)
from .records import record_law, recorded_law
from .revolved import RingCurves, arc_spine, common_axis, ring_curves, ring_spine
from .spine import _angle_between, ball_curvature_ratio, spine_system, spine_tangent
from .straight import straight_spine
from .surfaces.occt import from_face
from .topology import (CornerError, TopologyError, chain_end, chain_end_vertices, distance, edges_at_vertex,
                       faces_at_vertex, has_vertex, insert_blend_chain, make_blend_face, point_vertex, subshapes,
                       with_arc_pcurves, with_linkage_pcurves)
from .vec import angle_between

log = logging.getLogger("cq_vrfillet")

KINDS = ("spherical", "circular")


@dataclass(frozen=True)
class BlendRecord:
    """What was made for one edge: the law, the spine, the fit, for reports and checks.

    ``fit`` is the :class:`cq_vrfillet.fit.SpineFit`, or the exact curves: for a ring
    between coaxial surfaces of revolution :class:`cq_vrfillet.revolved.RingCurves`, for
    a ball round a cylinder or a cone, of one radius or of a law of θ against a plane,
    :class:`cq_vrfillet.cylindrical.CylinderCurves`.
    """

    edge_index: int
    law: RadiusLaw
    kind: str
    convex: bool
    spine: Any
    fit: Any
    blend: Any


#: the march's largest turn between samples in vr_fillet, radians (march_spine's own
#: default is 4°, as the paper's tables count samples): the samples only seed the fit,
#: whose error is checked against exact spine points between them, so denser samples
#: buy no accuracy, and a wider turn halves the march on curved spines
MARCH_TURN = math.radians(10.0)

#: the same for a closed chain between coaxial surfaces of revolution (a hole's rim, a
#: boss's foot), with no cap on the step: its centre and contact curves are circles in
#: closed form (revolved.py), and the samples only confirm that the spine is that circle
RING_TURN = math.radians(20.0)

#: the default tolerance, OCCT's confusion distance; the floor relative to the part's size
DEFAULT_TOL = 1e-7

#: an edge whose faces' normals are closer than this at its midpoint (radians) is smooth:
#: the faces meet tangentially there, and there is no edge to round
SMOOTH_THETA = 1e-6
RELATIVE_TOL_FLOOR = 1e-10


def default_tolerance(shape: Any) -> float:
    """The fitting tolerance used when none is given: ``max(1e-7, 1e-10 · size)``.

    ``size`` is the diagonal of the shape's bounding box.  Parts up to 1000 units across
    get OCCT's absolute 1e-7; larger parts get a tolerance that grows with them, since an
    absolute 1e-7 on a part 30 000 units across asks for 3e-12 relative accuracy, below
    what a fit of double-precision spine samples reaches.  Scaling a part by k then scales
    every blend by k, to within the tolerance.
    """
    box = Bnd_Box()
    BRepBndLib.Add_s(_topods(shape), box)
    if box.IsVoid():
        return DEFAULT_TOL
    xmin, ymin, zmin, xmax, ymax, zmax = box.Get()
    size = math.dist((xmin, ymin, zmin), (xmax, ymax, zmax))
    return max(DEFAULT_TOL, RELATIVE_TOL_FLOOR * size)


def _topods(shape: Any) -> TopoDS_Shape:
    topo = getattr(shape, "wrapped", shape)
    if not isinstance(topo, TopoDS_Shape) or topo.IsNull():
        raise SelectionError(f"vr_fillet needs a solid (cq / build123d shape or TopoDS_Shape), "
                             f"got {type(shape).__name__}")
    return topo


def _single_solid(topo: TopoDS_Shape) -> TopoDS_Shape:
    if topo.ShapeType() == TopAbs_SOLID:
        return topo
    solids = subshapes(topo, TopAbs_SOLID)
    if len(solids) != 1:
        raise SelectionError(f"vr_fillet works on one solid; the shape holds {len(solids)}")
    return solids[0]


def _edge_index(solid: TopoDS_Shape, edge: TopoDS_Edge) -> int:
    return adjacency(solid).edge_index(edge)


def _find_image(solid: TopoDS_Shape, original: TopoDS_Edge, tol: float) -> TopoDS_Edge:
    """The edge of a (re-built) solid that is the given original edge, by its geometry:
    itself if the solid still has it, else an edge through the original's middle and
    ends (looked for among the edges at vertices by those ends first, then among all)."""
    table = adjacency(solid)
    index = table.edge_index(original)
    if index >= 0:
        return TopoDS.Edge_s(table.edges.FindKey(index + 1))
    mid = point_vertex(edge_point_and_tangent(original, 0.5)[0])
    end_points = [edge_point_and_tangent(original, f)[0] for f in (0.0, 1.0)]
    ends = [point_vertex(p) for p in end_points]

    def image(candidates: Iterable[TopoDS_Edge]) -> Optional[TopoDS_Edge]:
        for candidate in candidates:
            if distance(candidate, mid) < tol and all(distance(candidate, e) < tol for e in ends):
                return candidate
        return None

    at_ends = [e for v in table.vertices_near(end_points[0], tol) for e in table.edges_at_vertex(v)]
    found = image(at_ends) or image(subshapes(solid, TopAbs_EDGE))
    if found is None:
        raise TopologyError("the edge was consumed by an earlier blend of the same call (a blend before it "
                            "reached the edge and removed it); fillet it in a call of its own, or with a smaller law")
    return found


def _shared_vertices(a: Sequence[Any], b: Sequence[Any]) -> List[Any]:
    """The vertices two edges share, of their vertices ``a`` and ``b``: none, one, or both
    ends (two edges closing a loop, a D-shaped face's arc and line)."""
    shared = []
    for va in a:
        if any(va.IsSame(vb) for vb in b) and not any(va.IsSame(v) for v in shared):
            shared.append(va)
    return shared


def _tangent_at(a: TopoDS_Edge, b: TopoDS_Edge, vertex: Any, angle: float = 1e-3) -> bool:
    """Whether two edges sharing ``vertex`` continue each other tangentially there."""
    point = BRep_Tool.Pnt_s(vertex)
    directions = []
    for edge in (a, b):
        curve = BRepAdaptor_Curve(edge)
        first, last = curve.FirstParameter(), curve.LastParameter()
        # the end at the vertex (the nearer end point; either end of a closed edge)
        t = first if curve.Value(first).Distance(point) <= curve.Value(last).Distance(point) else last
        p, d1 = gp_Pnt(), gp_Vec()
        curve.D1(t, p, d1)
        directions.append(d1)
    return directions[0].CrossMagnitude(directions[1]) < angle * directions[0].Magnitude() * directions[1].Magnitude()


def _continues_across(solid: TopoDS_Shape, a: TopoDS_Edge, b: TopoDS_Edge, vertex: Any) -> bool:
    """Whether b continues a tangentially at ``vertex`` along one common face (the other
    face changes there, tangent-continuously: a rounded box's top loop)."""
    if not (has_vertex(a, vertex) and has_vertex(b, vertex)):
        return False
    fa, fb = faces_of_edge(solid, a), faces_of_edge(solid, b)
    if not (len(fa) == len(fb) == 2 and sum(any(x.IsSame(y) for y in fb) for x in fa) == 1):
        return False
    return _tangent_at(a, b, vertex)


def _common_face(solid: TopoDS_Shape, chain: Sequence[TopoDS_Edge]):
    candidates = faces_of_edge(solid, chain[0])
    for face in candidates:
        if all(any(face.IsSame(f) for f in faces_of_edge(solid, e)) for e in chain):
            return face
    return None


def _same_faces(solid: TopoDS_Shape, a: TopoDS_Edge, b: TopoDS_Edge) -> bool:
    fa, fb = faces_of_edge(solid, a), faces_of_edge(solid, b)
    return len(fa) == len(fb) == 2 and all(any(x.IsSame(y) for y in fb) for x in fa)


def _chains(solid: TopoDS_Shape, edges: Sequence[TopoDS_Edge], indices: Sequence[int]
            ) -> Tuple[List[List[int]], List[Tuple[Tuple[int, ...], Any]]]:
    """Group the selected edges into spines: edges meeting at a vertex between the same two
    faces continue one spine (a tangent chain, e.g. a ring split at a seam).  Where
    spines end at one vertex without continuing each other, they meet at a *junction*
    (:mod:`cq_vrfillet.mitres`), returned as (their edges, the vertex): two edges at a
    vertex of three faces that share one of them, the third edge there not selected, end
    in a mitre; the three edges of a vertex of three faces end on a sphere there.  Other
    edges meeting between different faces need a corner patch and raise."""
    spines = Groups(len(edges))
    junctions: List[Tuple[Tuple[int, ...], Any]] = []
    at_corner: set = set()
    vertices = [subshapes(e, TopAbs_VERTEX) for e in edges]
    pairs = [(a, b, vertex) for a in range(len(edges)) for b in range(a + 1, len(edges))
             for vertex in _shared_vertices(vertices[a], vertices[b])]
    for a, b, vertex in pairs:
        if _same_faces(solid, edges[a], edges[b]) or _continues_across(solid, edges[a], edges[b], vertex):
            spines.join(b, a)
            continue
        p = np.round(BRep_Tool.Pnt_s(vertex).Coord(), 6).tolist()
        if _tangent_at(edges[a], edges[b], vertex):
            raise CornerError(
                f"edges {indices[a]} and {indices[b]} continue each other tangentially at {p} but between "
                f"different faces: a blend that passes from one pair of faces to another is not "
                f"supported yet; fillet them in separate calls"
            )
        there = [i for i in range(len(edges)) if any(v.IsSame(vertex) for v in vertices[i])]
        if len(there) == 2 and mitre_possible(solid, edges[a], edges[b], vertex):
            junctions.append(((a, b), vertex))
            continue
        if len(there) in (3, 4) and sphere_corner_possible(solid, vertex) and \
                len(there) == len(faces_at_vertex(solid, vertex)):
            if hash(vertex) not in at_corner:
                at_corner.add(hash(vertex))
                junctions.append((tuple(there), vertex))
            continue
        raise CornerError(
            f"edges {indices[a]} and {indices[b]} meet at the vertex at {p}: a corner patch "
            f"would be needed there (not supported yet); fillet them in separate calls"
        )
    groups: dict = {}
    for i in range(len(edges)):
        groups.setdefault(spines.root(i), []).append(i)
    return list(groups.values()), junctions


def _one_chain_a_loop(solid: TopoDS_Shape, chains: List[List[int]], edges: Sequence[TopoDS_Edge]) -> List[List[int]]:
    """The chains with those that one tangent chain holds made one: two edges of a rounded
    box's bottom loop, apart in the selection, are filleted by the one blend of the loop
    (:func:`_complete_chain`), as OCCT's fillet makes one contour of them."""
    if len(chains) < 2:
        return chains
    merged: List[List[int]] = []
    held: List[TopTools_IndexedMapOfShape] = []
    for chain in chains:
        completed = TopTools_IndexedMapOfShape()
        for edge in _complete_chain(solid, [edges[i] for i in chain]):
            completed.Add(edge)
        k = next((k for k, other in enumerate(held) if any(other.Contains(edges[i]) for i in chain)), None)
        if k is None:
            merged.append(list(chain))
            held.append(completed)
        else:
            merged[k].extend(chain)
    return merged


def _complete_chain(solid: TopoDS_Shape, chain: List[TopoDS_Edge]) -> List[TopoDS_Edge]:
    """Extend a selection along its tangent chain, as OCCT's fillet does: edges that
    continue it at a vertex between the same two faces (a ring split at seams) join it."""
    chain = list(chain)
    for _ in range(adjacency(solid).edges.Extent()):  # each round adds an edge, or it is done
        grown = False
        for vertex in chain_end_vertices(chain):
            ending = [e for e in chain if has_vertex(e, vertex)]  # the one that ends there
            for candidate in edges_at_vertex(solid, vertex):
                if any(candidate.IsSame(e) for e in chain):
                    continue
                if _same_faces(solid, candidate, chain[0]) or \
                        any(_continues_across(solid, candidate, e, vertex) for e in ending):
                    chain.append(candidate)
                    grown = True
        if not grown:
            return chain
    return chain


def _check_joins(solid: TopoDS_Shape, chain: Sequence[TopoDS_Edge], where: str) -> None:
    """At each join of a chain across faces three faces meet: the common one and the two
    the chain passes between.  A vertex of more (a turned hexagon's corner lying on the
    turned cylinder, where two of its sides meet the rim too) would need their corners
    cut by the blend where it passes: CornerError, naming the vertex."""
    for k, edge in enumerate(chain):
        for vertex in subshapes(edge, TopAbs_VERTEX):
            if not any(has_vertex(other, vertex) for other in chain[k + 1:]):
                continue
            count = len(faces_at_vertex(solid, vertex))
            if count > 3:
                p = np.round(BRep_Tool.Pnt_s(vertex).Coord(), 6).tolist()
                raise CornerError(f"{where} passes the vertex at {p}, where {count} faces meet: the blend would "
                                  f"cut the corner of the others there, which is not supported yet")


def _check_chain_ends(solid: TopoDS_Shape, chain: Sequence[TopoDS_Edge], where: str) -> None:
    """Each end of an open chain must meet exactly one more face (the one that trims the
    blend), and must not go on tangentially into an edge the chain could not take."""
    for vertex in chain_end_vertices(chain):
        k, _, others = chain_end(solid, chain, vertex)
        p = np.round(BRep_Tool.Pnt_s(vertex).Coord(), 6).tolist()
        for other in edges_at_vertex(solid, vertex):
            if BRep_Tool.Degenerated_s(other):
                continue  # a sphere's pole where the chain ends (a box less a sphere at its corner): no tangent
            if not any(other.IsSame(e) for e in chain) and _tangent_at(chain[k], other, vertex):
                raise CornerError(
                    f"{where} continues tangentially at {p} into an edge that shares neither of its faces: "
                    f"a blend that passes onto two new faces at once is not supported yet"
                )
        if len(others) > 2:
            raise CornerError(
                f"{where} ends at the vertex at {p} where {len(others) + 2} faces meet; a corner patch "
                f"would be needed there (not supported yet)"
            )  # (at four faces: four edges may end on a sphere, or an end on two faces, judged later)


def _forgetting_adjacency(function):
    """``function`` run with the adjacency cache (and the arrays of the curves made,
    :func:`cq_vrfillet.occt_geometry.known_arrays`, the faces' evaluators,
    :func:`cq_vrfillet.edges.edge_surfaces`, and the curves' samples,
    :func:`cq_vrfillet.apart.curve_samples`) empty as it starts and ends."""
    def forget_all() -> None:
        forget()  # the adjacency maps, the face boxes, the setups' evaluators
        forget_curves()
        forget_samples()

    @functools.wraps(function)
    def run(*args: Any, **kwargs: Any) -> Any:
        forget_all()
        try:
            return function(*args, **kwargs)
        finally:
            forget_all()
    return run


def vr_fillet(shape: Any, edges: Iterable[Any], law: RadiusLaw, kind: str = "spherical", tol: Optional[float] = None,
              *, margin: Optional[float] = None, records: Optional[List[BlendRecord]] = None,
              **user_options: Any) -> TopoDS_Shape:
    """Variable-radius rolling-ball fillet of edges of a solid.

    Args:
        shape: the solid (cq / build123d shape or TopoDS_Shape); never modified.  The
            result shares with it the faces the fillet leaves untouched, as OCCT's own
            operations share what they do not change.
        edges: edges of that solid (cq / build123d Edges or TopoDS_Edges).  Those with
            nothing to round are left out, as OCCT's fillet leaves them out of
            ``shape.edges()``: a seam (an edge bounding one face on both its sides, a
            cylinder's line) or a degenerate edge (a cone's apex), and a smooth edge
            (its faces tangent at its midpoint, a rounded box's line between a side and
            a round); a SelectionError names them where nothing else is selected.  Edges meeting
            at corners end in mitres (set back where their radii differ), on a sphere
            (three at a corner of three faces, one radius), or, where two of three radii
            at such a corner are one, with the odd edge filleted first and the others
            rolling round its blend (:func:`_fillet_first`); three at a corner of convex
            and concave edges likewise, the edge of the odd kind first.
        law: the radius law r(θ).
        kind: "spherical" (cross sections normal to the spine) or "circular" (the
            great circle through the ball centre and its contact points).
        tol: the fitting and blend-surface tolerance, model units; default
            :func:`default_tolerance` of the solid (1e-7, or 1e-10 of its size if larger).
        margin: how far the spine goes past the ends of its faces before the end
            faces trim it; default the radius at the edge's middle.
        records: a list to which a :class:`BlendRecord` per edge is appended.
        **user_options: passed to :func:`cq_vrfillet.march_spine` (``max_turn`` ...;
            ``max_turn`` defaults to :data:`MARCH_TURN` here, and for a closed chain
            between coaxial surfaces of revolution to :data:`RING_TURN` with no step cap).

    Returns:
        The new solid as a ``TopoDS_Shape``.

    Raises:
        SelectionError, CornerError, SpineError, FitError, BlendError, TopologyError:
            each naming the edge (by its index in the solid's edge list); among the
            SpineErrors, BallFitError for a radius the faces cannot hold, and its
            OverlapError, naming both edges, for two fillets that would overlap.

    Example:
        >>> import cadquery as cq
        >>> from cq_vrfillet import laws
        >>> box = cq.Workplane().box(10, 6, 4).val()
        >>> new = vr_fillet(box, [box.Edges()[0]], laws.arc_length(1.0))
        >>> from OCP.BRepCheck import BRepCheck_Analyzer; BRepCheck_Analyzer(new).IsValid()
        True
    """
    return _fillet(shape, edges, law, kind, tol, margin, records, user_options, leave_out=True)


@_forgetting_adjacency
def _fillet(shape: Any, edges: Iterable[Any], law: RadiusLaw, kind: str, tol: Optional[float],
            margin: Optional[float], records: Optional[List[BlendRecord]], user_options: dict,
            leave_out: bool = False) -> TopoDS_Shape:
    """:func:`vr_fillet`; ``leave_out``: the selected edges with nothing to round are left
    out (:func:`_roundable`), else each is a SelectionError (the later calls of
    :func:`_fillet_first`, whose edges the caller's call kept)."""
    if not isinstance(law, RadiusLaw):
        raise SelectionError(f"law must be a cq_vrfillet RadiusLaw, got {type(law).__name__}")
    if kind not in KINDS:
        raise SelectionError(f"kind must be one of {KINDS}, got {kind!r}")
    solid = _single_solid(_topods(shape))
    floor = default_tolerance(solid)  # a box of every face: 5 ms on a STEP part of 1018
    if tol is None:
        tol = floor
    if not (tol > 0.0 and math.isfinite(tol)):
        raise SelectionError(f"tol must be finite and > 0, got {tol!r}")
    topo_edges = [as_topods_edge(e) for e in edges]
    if not topo_edges:
        raise SelectionError("vr_fillet: no edges selected")
    indices = [_edge_index(solid, e) for e in topo_edges]
    for e, i in zip(topo_edges, indices):
        if i < 0:
            p = np.round(edge_point_and_tangent(e)[0], 6).tolist()
            raise SelectionError(f"the edge at {p} is not an edge of the shape")
    # before the corners are judged: a seam beside a rim is no corner, a smooth edge has no kind
    kept, setups = _roundable(solid, topo_edges, indices, leave_out)
    topo_edges, indices = [topo_edges[k] for k in kept], [indices[k] for k in kept]

    def kind_of(k: int) -> Optional[bool]:
        return None if setups[kept[k]] is None else setups[kept[k]].convex

    # edges of one tangent chain go together (the first call's chain would take the other)
    first, mixed = mixed_first(solid, topo_edges, kind_of, lambda: _tangent_links(solid, topo_edges))
    said = _mixed_said(mixed, indices) if first else None
    if not first:
        first, corners = rolled_first(solid, topo_edges, law, tol)
        said = _rolled_said(corners, indices) if first else None
    if first:  # corners of both kinds, or whose radii differ: those edges first, the others rolling round them
        return _fillet_first(solid, topo_edges, indices, first, said, law, kind, tol, margin, records, user_options)
    chains, mitres = _chains(solid, topo_edges, indices)
    chains = _one_chain_a_loop(solid, chains, topo_edges)
    current = solid
    march_options = {"max_turn": MARCH_TURN, **user_options}
    ring_options = {"max_turn": RING_TURN, "max_step": math.inf, **user_options}
    # the blend surface's rows are held to the default tolerance at least: under a loose
    # ``tol`` the fit is loose, but rows that also stray from the linkage curves by it
    # leave edges the insertion cannot close (a ring at tol = 1e-3: an open shell)
    row_tol = min(tol, floor)
    args = (law, kind, tol, margin, march_options, ring_options, row_tol)
    first_record = len(records) if records is not None else 0
    mitred_groups = _mitred(chains, mitres)
    for group, group_mitres in mitred_groups:  # blends that end in mitres go in together, first
        current = _fillet_mitred(current, group, group_mitres, topo_edges, indices, records, args)
    mitred = {i for group, _ in mitred_groups for chain in group for i in chain}
    for group in _groups(solid, [chain for chain in chains if chain[0] not in mitred], topo_edges):
        done = None
        if len(group) > 1:
            done = _fillet_chains_at_once(current, group, topo_edges, indices, records, args)
        if done is None:  # a single chain, or the joint insertion failed: one at a time
            done = _fillet_chains_in_turn(current, group, topo_edges, indices, records, args)
        current = done
    if records is not None:  # in the order of the chains, whatever order they went in
        position = {indices[i]: k for k, chain in enumerate(chains) for i in chain}
        records[first_record:] = sorted(records[first_record:], key=lambda r: position.get(r.edge_index, len(chains)))
    # each insertion checked where it changed the solid it was given (faces, edges and
    # vertices) and its shells whole, closed and coherent (valid_where_changed), or the
    # whole solid; each built on the last one's solid, so the result is checked
    if current.ShapeType() != TopAbs_SOLID:
        raise TopologyError("the filleted result is not one solid")
    # continuity() measures the law's residual on the new blends; a blend of an earlier call
    # that this one rebuilt as a base face (a rounded corner a loop rolls round) keeps its own
    record_law([face for face in _check_blend_continuity(current, tol, solid) if recorded_law(face) is None], law)
    log.debug("vr_fillet: %d chain(s) filleted", len(chains))
    return current


def _roundable(solid: TopoDS_Shape, edges: Sequence[TopoDS_Edge], indices: Sequence[int], leave_out: bool
               ) -> Tuple[List[int], dict]:
    """The selected edges with something to round, by their place in ``edges``, and each
    one's :func:`cq_vrfillet.edges.edge_surfaces` by that place (None where they cannot
    be had: the fillet then names why).  An edge bounding one face (a seam, on both its
    sides; a degenerate edge) and a smooth edge (:func:`_check_sharp` at its midpoint)
    are left out where ``leave_out`` is true, as OCCT's fillet adds neither to a contour,
    and said in the log; SelectionError, naming each, where none is left or ``leave_out``
    is false, and for an edge of three or more faces (no fillet between two of them)."""
    kept: List[int] = []
    setups: dict = {}
    refused: List[str] = []
    for k, edge in enumerate(edges):
        where = _where([k], edges, indices)[1]
        count = len(faces_of_edge(solid, edge))
        if count != 2:
            p = np.round(edge_point_and_tangent(edge)[0], 6).tolist()
            why = f"{where}: edge at {p} bounds {count} face(s) of the shape; a fillet needs exactly two"
            if count != 1 or not leave_out:
                raise SelectionError(why)
            refused.append(why)
            continue
        try:
            setups[k] = edge_surfaces(solid, edge)
        except VRFilletError:  # the fillet names it
            setups[k] = None
        if setups[k] is not None:
            try:
                _check_sharp(_theta_at(setups[k]))
            except SelectionError as exc:
                _prefix(exc, where)
                if not leave_out:
                    raise
                refused.append(str(exc))
                continue
        kept.append(k)
    if not kept:
        raise SelectionError(refused[0] if len(refused) == 1 else
                             "no selected edge has anything to round: " + "; ".join(refused))
    for why in refused:
        log.info("vr_fillet leaves out %s", why)
    return kept, setups


def _tangent_links(solid: TopoDS_Shape, edges: Sequence[TopoDS_Edge]) -> List[Tuple[int, int]]:
    """Pairs of the selected edges that one tangent chain holds (:func:`_complete_chain`)."""
    links = []
    for k, edge in enumerate(edges):
        held = TopTools_IndexedMapOfShape()
        for other in _complete_chain(solid, [edge]):
            held.Add(other)
        links += [(k, j) for j in range(k + 1, len(edges)) if held.Contains(edges[j])]
    return links


def _rolled_said(corners: Sequence[Tuple[np.ndarray, int, float, float]], indices: Sequence[int]) -> str:
    """Why :func:`cq_vrfillet.mitres.rolled_first`'s edges went first, for the errors."""
    point, odd, radius, others = corners[0]
    more = f" (and {len(corners) - 1} more such corners)" if len(corners) > 1 else ""
    many = len({c[1] for c in corners}) > 1
    return (f"at the corner at {np.round(point, 6).tolist()}{more} edge {indices[odd]}'s radius is {radius:.6g} and "
            f"its two neighbours' {others:.6g}, so no sphere closes it: the edge{'s' if many else ''} of the other "
            f"radius went first, for the others to roll round {'their blends' if many else 'its blend'}")


def _mixed_said(corners: Sequence[MixedCorner], indices: Sequence[int]) -> str:
    """Why :func:`cq_vrfillet.mitres.mixed_first`'s edges went first, for the errors."""
    corner = corners[0]
    kind, other = ("convex", "concave") if corner.convex else ("concave", "convex")
    more = f" (and {len(corners) - 1} more such corners)" if len(corners) > 1 else ""
    return (f"at the corner at {np.round(corner.point, 6).tolist()}{more} {kind} edge {indices[corner.odd]} meets "
            f"{other} edges {indices[corner.pair[0]]} and {indices[corner.pair[1]]}: the {kind} edges joined to it "
            f"went first, for the {other} ones to roll round their blends")


def _fillet_first(solid: TopoDS_Shape, topo_edges: Sequence[TopoDS_Edge], indices: Sequence[int],
                  first: Sequence[int], said: str, law: RadiusLaw, kind: str, tol: float, margin: Optional[float],
                  records: Optional[List[BlendRecord]], options: dict) -> TopoDS_Shape:
    """The edges ``first`` filleted, then the others on that solid: each a
    :func:`vr_fillet` call of its own, checked as any is.  Corners put them first: of
    three planes whose radii are two (:func:`cq_vrfillet.mitres.rolled_first`), or of
    convex and concave edges (:func:`cq_vrfillet.mitres.mixed_first`).  The others'
    edges are found again shortened by the first blends (:func:`_shortened_image`), and
    each one's tangent chain completes through the arcs where those blends meet the
    faces (a prism's top loop through its rounded corners, a boss's foot round its
    rounded vertical edges).  ``records`` get the caller's edge indices back where the
    second call's edge is one of the caller's (an arc it added keeps the index it has in
    the first result), and come in the caller's order.  An error of either call is
    prefixed with ``said`` (which corner made the order) and which call it was, keeping
    its type."""
    rest = [i for i in range(len(topo_edges)) if i not in set(first)]
    made: List[BlendRecord] = []
    then: List[BlendRecord] = []
    try:
        current = _fillet(solid, [topo_edges[i] for i in first], law, kind, tol, margin, made, options)
    except VRFilletError as exc:
        _prefix(exc, f"{said}; of those")
        raise
    try:
        images = [_shortened_image(current, topo_edges[i], tol) for i in rest]
        back = {_edge_index(current, image): indices[i] for image, i in zip(images, rest)}
        result = _fillet(current, images, law, kind, tol, margin, then, options)
    except VRFilletError as exc:
        _prefix(exc, f"{said}, and then (edge numbers of the solid that step made)")
        raise
    if records is not None:  # in the caller's order, the arcs the second call added last
        position = {index: k for k, index in enumerate(indices)}
        records += sorted(made + [dataclasses.replace(r, edge_index=back.get(r.edge_index, r.edge_index))
                                  for r in then], key=lambda r: position.get(r.edge_index, len(indices)))
    return result


def _shortened_image(solid: TopoDS_Shape, original: TopoDS_Edge, tol: float) -> TopoDS_Edge:
    """The edge of a solid that is what an earlier blend left of ``original``: the
    original itself, or an edge through its middle whose ends lie on it (shortened at
    one end or both)."""
    table = adjacency(solid)
    if table.edge_index(original) >= 0:
        return original
    mid = point_vertex(edge_point_and_tangent(original, 0.5)[0])
    reach = max(10.0 * tol, 1e-7)
    for candidate in subshapes(solid, TopAbs_EDGE):
        if distance(candidate, mid) < reach and \
                all(distance(original, vertex) < reach for vertex in subshapes(candidate, TopAbs_VERTEX)):
            return TopoDS.Edge_s(candidate)
    raise TopologyError("an edge was consumed by the blends made before it in the same call (of the edges a "
                        "corner put first); fillet it in a call of its own, or with a smaller law")


@dataclass(frozen=True)
class _Prepared:
    """One chain between the same two faces, its blend made and ready to insert."""

    chain: List[TopoDS_Edge]
    face: Any
    inside: np.ndarray
    closed: bool
    convex: bool
    index: int
    where: str
    record: BlendRecord


def _where(chain: Sequence[int], topo_edges: Sequence[TopoDS_Edge], indices: Sequence[int]) -> Tuple[int, str]:
    """The chain's first edge index, and how messages name the chain: as a user finds it,
    by the index in the solid's edge list and the edge's midpoint."""
    index = indices[chain[0]]
    at = np.round(edge_point_and_tangent(topo_edges[chain[0]])[0], 6).tolist()
    where = (f"edge {index} (midpoint {at})" if len(chain) == 1
             else f"edges {[indices[i] for i in chain]} (edge {index} has its midpoint at {at})")
    return index, where


def _prepare(current: TopoDS_Shape, chain_edges: List[TopoDS_Edge], index: int, where: str,
             args: tuple) -> _Prepared:
    """March, fit and sweep the blend of a chain between the same two faces."""
    law, kind, tol, margin, march_options, ring_options, row_tol = args
    _check_chain_ends(current, chain_edges, where)
    edge = chain_edges[0]
    try:
        setup = edge_surfaces(current, edge)
        spine = None
        if not chain_end_vertices(chain_edges) and common_axis(setup.P, setup.Q, tol) is not None:
            march_options = ring_options
            # a ring's spine is one refined point turned about the axis (no march)
            spine = ring_spine(setup.P, setup.Q, law, edge, tol, **march_options)
        elif not chain_end_vertices(chain_edges):
            # and a constant ball's round a cylinder against a plane, a cylinder or a
            # sphere (any law's against a plane) the curve through one refined point
            # where their offsets meet
            spine = cylinder_spine(setup.P, setup.Q, law, edge, **march_options)
        theta_mid = _theta_at(setup)
        _check_sharp(theta_mid)
        r_mid = float(law(theta_mid))
        run_past = margin if margin is not None else r_mid
        if spine is None:
            spine = _march(current, setup, law, edge, run_past, march_options)
        for _ in range(4):  # an end face at a slant needs the spine to run on further
            if spine.closed or _clears_end_faces(current, chain_edges, spine, setup):
                break
            run_past *= 2.0
            spine = _march(current, setup, law, edge, run_past, march_options)
        _check_ball_sides(current, setup, spine)
        _check_ball_fits(current, chain_edges, spine, run_past, setup)
        # the boundary gap adds the fit's error and the surface's: a third of tol each
        face, inside, record = _sweep(setup, law, kind, spine, tol / 3.0, edge, index, row_tol / 3.0)
    except VRFilletError as exc:
        _prefix(exc, where)
        raise
    return _Prepared(chain_edges, face, inside, spine.closed, setup.convex, index, where, record)


def _sweep(setup: Any, law: RadiusLaw, kind: str, spine: Any, tol: float, edge: TopoDS_Edge,
           index: int, row_tol: float, tighter: float = 1.0) -> Tuple[Any, np.ndarray, BlendRecord]:
    """Fit a spine and sweep its blend face: the face, a point of its middle cross
    section, and the record.  ``tol`` is held relative to the radius below r = 1: the
    law residual is relative, so small radii need a finer absolute fit; ``row_tol`` (at
    most ``tol``) likewise holds the surface's rows to the linkage curves.  ``tighter``
    divides both for fitted curves and for the exact ones round a cylinder (the joins of
    a chain across faces: the rows' slopes at their ends are the interpolation's), not
    for a ring's, whose end sections are exact and whose every span is the first one
    turned (``RingCurves.turned_rows``)."""
    scale = min(1.0, float(spine.radius.min()))
    local_tol = tol * scale
    # a ring between coaxial surfaces of revolution has its curves in closed form, as has
    # a constant ball's round a cylinder against a plane, a cylinder or a sphere (where
    # their offsets meet: cylindrical.py; any law's against a plane), and a spine between
    # two planes is a line: no fit
    fit = ring_curves(setup.P, setup.Q, spine, local_tol)
    if fit is None:
        tol, row_tol, local_tol = tol / tighter, row_tol / tighter, local_tol / tighter
        fit = cylinder_curves(setup.P, setup.Q, spine, local_tol, law, kind)
    straight = None if fit is not None else straight_fit(setup.P, setup.Q, spine, kind, local_tol)
    if fit is None:
        fit = straight if straight is not None else fit_spine(setup.P, setup.Q, law, spine, kind=kind, tol=local_tol)
    blend = build_blend_surface(setup.P, setup.Q, fit, spine.closed, tol=min(local_tol, row_tol * scale),
                                affine=straight is not None)
    face = make_blend_face(blend_geom_surface(blend), blend=blend)
    if isinstance(fit, RingCurves):  # its linkage edges are those circles (or arcs), with their own pcurves
        face = dataclasses.replace(face, circles=fit.contact_arcs(local_tol), circle_scale=fit.span)
    partial = isinstance(fit, RingCurves) and not fit.closed
    if partial or not all(face.circles):  # the linkage curves as pcurves on curved base faces
        # a partial ring's arcs may still go in as the blend's rows (where an insertion
        # cannot take the arcs): their exact pcurves along the parallels
        arcs = with_arc_pcurves(face, setup.face_p, setup.face_q) if partial else None
        if arcs is not None:
            face = arcs
        else:
            rows = None
            if not (isinstance(fit, RingCurves) and fit.closed):  # the rows' knots and points, whose feet the pcurves go through
                rows = (blend.knots, lambda alpha, beta: blend.evaluate([alpha], beta)[0])
            face = with_linkage_pcurves(face, fit, setup.face_p, setup.face_q, rows=rows)
    return face, _inside_point(face.surface, fit, edge), BlendRecord(index, law, kind, setup.convex, spine, fit, blend)


def _mitred(chains: Sequence[Sequence[int]], junctions: Sequence[Tuple[Tuple[int, ...], Any]]
            ) -> List[Tuple[List[Sequence[int]], List[Tuple[Tuple[int, ...], Any]]]]:
    """The chains that meet at junctions (mitres, sphere corners), in groups of those
    joined by them (a box's top loop is one group of four, its twelve edges one of
    twelve), each with its junctions."""
    chain_of = {i: k for k, chain in enumerate(chains) for i in chain}
    joined = Groups(len(chains))
    for edges, _ in junctions:
        for i in edges[1:]:
            joined.join(chain_of[i], chain_of[edges[0]])
    groups: dict = {}
    for junction in junctions:
        groups.setdefault(joined.root(chain_of[junction[0][0]]), []).append(junction)
    return [([chains[k] for k in range(len(chains)) if joined.root(k) == key], found)
            for key, found in groups.items()]


def _overlap_named(exc: OverlapError, made: Sequence["_Prepared"]) -> OverlapError:
    """An insertion's OverlapError (the two blends by their positions) naming their edges."""
    a, b = (made[k] for k in sorted(exc.blends))
    return OverlapError(f"{a.where} and {b.where}: their fillets would overlap on a face between them (each reaches "
                        f"into the strip the other removes): the faces there are narrower than the two fillets "
                        f"together — use a smaller law", exc.blends)


def _fillet_mitred(current: TopoDS_Shape, chains: Sequence[Sequence[int]],
                   mitres: Sequence[Tuple[Tuple[int, ...], Any]],
                   topo_edges: Sequence[TopoDS_Edge], indices: Sequence[int], records: Optional[List[BlendRecord]],
                   args: tuple) -> TopoDS_Shape:
    """Chains whose blends meet in mitres, made and put into the solid together
    (:func:`cq_vrfillet.mitres.insert_mitred_blends`)."""
    solid = current
    law, kind, tol, margin, march_options, _, row_tol = args
    made: List[_Prepared] = []
    blend_of = {}  # a selected edge's index: its blend's
    across = False  # a chain across faces among them: its blends join at cross sections
    wheres: List[str] = []
    for chain in chains:
        index, where = _where(chain, topo_edges, indices)
        wheres.append(where)
        images = [_find_image(solid, topo_edges[i], 1e-6) for i in chain]
        completed = _complete_chain(solid, images)
        if all(_same_faces(solid, completed[0], e) for e in completed[1:]):
            blend_of.update({i: len(made) for i in chain})
            made.append(_prepare(solid, completed, index, where, args))
            continue
        across = True
        parts = _prepare_across(solid, completed, law, kind, tol, row_tol, where, index, margin, march_options)
        for i, image in zip(chain, images):
            blend_of[i] = len(made) + next(k for k, part in enumerate(parts) if part.chain[0].IsSame(image))
        made.extend(parts)
    where = " and ".join(wheres) if len(wheres) <= 3 else \
        f"{wheres[0]} and the {len(wheres) - 1} other chains it meets at corners"
    if len({m.convex for m in made}) != 1:
        raise CornerError(f"{where}: convex and concave blends meeting in a mitre are not supported yet (with the "
                          f"corner's third edge selected too, the edge of the odd kind goes first and the others "
                          f"roll round its blend); fillet them in separate calls")
    edges, owners = [], []
    for k, m in enumerate(made):
        edges += m.chain
        owners += [k] * len(m.chain)
    try:
        result, change = insert_mitred_blends(solid, edges, [m.face for m in made], owners, [m.inside for m in made],
                                              [Junction(v, *(blend_of[i] for i in edges)) for edges, v in mitres],
                                              where=where, in_place_only=across)
    except OverlapError as exc:  # name the two blends
        raise _overlap_named(exc, made) from None
    _check_volume_moved(change, made[0].convex, where)
    if records is not None:
        records.extend(m.record for m in made)
    log.debug("%s: %d mitred blends put in, volume change %.9g", where, len(made), change)
    return result


def _fillet_chains_in_turn(current: TopoDS_Shape, chains: Sequence[Sequence[int]], topo_edges: Sequence[TopoDS_Edge],
                           indices: Sequence[int], records: Optional[List[BlendRecord]],
                           args: tuple) -> TopoDS_Shape:
    """Each chain made and put into the solid in turn, each on the solid the last one left."""
    law, kind, tol, margin, march_options, _, row_tol = args
    for chain in chains:
        index, where = _where(chain, topo_edges, indices)
        try:
            chain_edges = _complete_chain(current, [_find_image(current, topo_edges[i], 1e-6) for i in chain])
        except VRFilletError as exc:
            _prefix(exc, where)
            raise
        if not all(_same_faces(current, chain_edges[0], e) for e in chain_edges[1:]):
            current = _fillet_chain_across(current, chain_edges, law, kind, tol, row_tol,
                                                           where, index, records, margin, march_options)
            continue
        made = _prepare(current, chain_edges, index, where, args)
        current, change = insert_blend_chain(current, made.chain, [made.face], [made.inside],
                                             [0] * len(made.chain), made.closed, index, where=where)
        _check_volume_moved(change, made.convex, where)
        if records is not None:
            records.append(made.record)
        log.debug("%s filleted: %d spine samples, volume change %.9g", where, len(made.record.spine), change)
    return current


def _groups(solid: TopoDS_Shape, chains: Sequence[Sequence[int]],
            topo_edges: Sequence[TopoDS_Edge]) -> List[List[Sequence[int]]]:
    """The order in which the chains go into the solid, as groups inserted together.

    Chains between the same two faces go in two groups, the convex ones and the concave
    ones (a joint insertion checks that the volume moved one way).  A chain whose other
    face changes along it goes alone, after the groups; a chain whose faces cannot be
    judged here goes alone before them, so that its error comes first.  The chains do
    not meet (``_chains`` refused those that do), so the order does not change the
    result.
    """
    if len(chains) == 1:
        return [list(chains)]
    convex: List[Sequence[int]] = []
    concave: List[Sequence[int]] = []
    alone: List[List[Sequence[int]]] = []
    refused: List[List[Sequence[int]]] = []
    for chain in chains:
        completed = _complete_chain(solid, [topo_edges[i] for i in chain])
        if not all(_same_faces(solid, completed[0], e) for e in completed[1:]):
            alone.append([chain])
            continue
        try:
            (convex if edge_surfaces(solid, completed[0]).convex else concave).append(chain)
        except VRFilletError:
            refused.append([chain])  # first: its own call says why, before any work on the others
    return refused + [group for group in (convex, concave) if group] + alone


def _fillet_chains_at_once(current: TopoDS_Shape, chains: Sequence[Sequence[int]],
                           topo_edges: Sequence[TopoDS_Edge], indices: Sequence[int],
                           records: Optional[List[BlendRecord]], args: tuple) -> Optional[TopoDS_Shape]:
    """Chains that do not meet, each between the same two faces and all of one convexity,
    put into the solid by one split and one sew: the B-rep work on the whole solid is
    done once instead of once per chain.  The result; None when the joint
    insertion fails (blends that overlap, say), for the caller to insert the chains one
    at a time into ``current``, which this leaves as it was (an insertion does not
    change the solid it is given)."""
    solid = current
    completed = [_complete_chain(solid, [_find_image(current, topo_edges[i], 1e-6) for i in chain])
                 for chain in chains]
    made = [_prepare(solid, c, *_where(chain, topo_edges, indices), args) for chain, c in zip(chains, completed)]
    edges, faces, insides, owners = [], [], [], []
    for k, m in enumerate(made):
        edges += m.chain
        owners += [k] * len(m.chain)
        faces.append(m.face)
        insides.append(m.inside)
    try:
        result, change = insert_blend_chain(solid, edges, faces, insides, owners, all(m.closed for m in made),
                                            made[0].index, where=made[0].where, apart=True)
        _check_volume_moved(change, made[0].convex, made[0].where)
    except OverlapError as exc:  # one at a time would not help: the second ball would roll onto the first blend
        raise _overlap_named(exc, made) from None
    except (TopologyError, CornerError) as exc:
        log.debug("joint insertion of %d chains failed (%s); inserting them in turn", len(made), exc)
        return None
    if records is not None:
        records.extend(m.record for m in made)
    log.debug("%d chains inserted together, volume change %.9g", len(made), change)
    return result


def _check_blend_continuity(solid: TopoDS_Shape, tol: float, before: TopoDS_Shape) -> List[TopoDS_Face]:
    """The blends must meet their neighbours within the continuity limits of issue 3
    (gap 1e-7, normal angle 1e-6 rad at the default tolerance, growing with ``tol``);
    a result that does not is never returned.  The blends are among the faces
    ``before`` did not have; their edges are measured through the result's cached maps.
    Returns the blend faces."""
    table = adjacency(solid)
    old = adjacency(before).faces
    faces = table.faces
    new = [TopoDS.Face_s(face) for face in (faces.FindKey(i) for i in range(1, faces.Extent() + 1))
           if not old.Contains(face)]
    blends = [face for face in new if is_blend_face(face)]
    edges = TopTools_IndexedMapOfShape()
    for face in blends:
        TopExp.MapShapes_s(face, TopAbs_EDGE, edges)
    if not edges.Extent():
        return blends
    # the blends' edges by their place among them (the report stays here, its edge count
    # theirs): the result's edge list (a map of all its edges, 1.5 ms on a part of a
    # thousand faces) only names one in the message
    selection = [(k, TopoDS.Edge_s(edges.FindKey(k + 1))) for k in range(edges.Extent())]
    looser = max(1.0, tol / DEFAULT_TOL)
    around = adjacency(compound(new))  # the blends' edges lie between new faces: their map, not the whole solid's
    report = edges_continuity(selection, lambda edge: [(table.face_index(f), f)
                                                       for f in faces_of_edge_among(solid, around, edge)],
                              len(selection), gap_limit=DEFAULT_GAP_LIMIT * looser,
                              angle_limit=DEFAULT_ANGLE_LIMIT * looser)
    if not report.ok:
        def named(k: Optional[int]) -> Optional[int]:  # the edge's index in the result
            return None if k is None else table.edge_index(selection[k][1])

        raise TopologyError(
            f"a blend meets its neighbour beyond the continuity limits: gap {report.worst_gap:.3g} "
            f"(limit {report.gap_limit:.3g}) at edge {named(report.worst_gap_edge)}, normal angle "
            f"{report.worst_angle:.3g} rad (limit {report.angle_limit:.3g}) at edge {named(report.worst_angle_edge)} "
            f"of the result; nothing is returned"
        )
    return blends


def _fillet_chain_across(current: TopoDS_Shape, chain: Sequence[TopoDS_Edge], law: RadiusLaw,
                         kind: str, tol: float, row_tol: float, where: str, index: int,
                         records: Optional[List[BlendRecord]],
                         margin: Optional[float], march_options: dict) -> TopoDS_Shape:
    """A tangent chain along one face whose other face changes tangent-continuously from
    edge to edge (a rounded box's top loop, or part of it): one spine segment and one
    blend face per edge (:func:`_prepare_across`), put in together."""
    parts = _prepare_across(current, chain, law, kind, tol, row_tol, where, index, margin, march_options)
    convexity = {part.convex for part in parts}
    if len(convexity) != 1:
        raise CornerError(f"{where}: the chain is convex in places and concave in others; not supported yet")
    ends = chain_end_vertices(chain)
    result, change = insert_blend_chain(current, chain, [part.face for part in parts], [part.inside for part in parts],
                                        list(range(len(chain))), not ends, index, where=where)
    _check_volume_moved(change, convexity.pop(), where)
    if records is not None:
        records.extend(part.record for part in parts)
    return result


#: the largest jump of dr/ds (the radius's rate along the spine) at a join of a chain
#: across faces that is let through to the sweep: the spine turns there by about that
#: much, and so do the blends' sections either side, where the continuity check allows
#: 1e-6 rad (the rates come from the R^9 tangent at the spines' end samples)
SLOPE_JUMP_LIMIT = 1e-4


def _end_rates(P: Any, Q: Any, law: RadiusLaw, spine: Any) -> Tuple[Tuple[np.ndarray, float], ...]:
    """Each end of an open spine: its ball centre and dr/ds there, s running towards that
    end, from the spine's tangent in R^9 (the null vector of the Jacobian of eqs. 2–9 at
    the end sample, its spatial part of unit length: Sect. 5.1), as exact as the sample."""
    states = spine.states
    rates = []
    for end, inner in ((0, 1), (-1, -2)):
        _, jacobian = spine_system(P, Q, law, states[end])
        tangent = spine_tangent(jacobian, states[end, :3] - states[inner, :3])
        rates.append((states[end, :3].copy(), float(tangent[7])))
    return tuple(rates)


def _check_radius_slopes(parts: Sequence[_Prepared], rates: Sequence[Tuple[Tuple[np.ndarray, float], ...]],
                         where: str) -> None:
    """At each join of a chain across faces, the radius's rate along the spine must carry
    on: where a law of θ keeps r fixed along one segment (θ stays put between two planes)
    and changes it at once along the next (a cylinder's θ changes from its first point on),
    the rolling ball's blend has a crease at the join, which no blend face can follow.
    ``rates``: each part's :func:`_end_rates`.  Raises a TopologyError that names the join
    and both rates."""
    count = len(parts)
    for k in range(count if count > 1 else 0):
        first, second = parts[k], parts[(k + 1) % count]
        rates_a, rates_b = rates[k], rates[(k + 1) % count]
        scale = max(1.0, float(np.abs(rates_a[0][0]).max()))
        meeting = [(a, b) for a in rates_a for b in rates_b if float(np.linalg.norm(a[0] - b[0])) <= 1e-6 * scale]
        if not meeting:
            continue  # these two do not meet (an open chain's two ends)
        (at, rate_a), (_, rate_b) = meeting[0]
        if abs(rate_a + rate_b) > SLOPE_JUMP_LIMIT:  # each towards the join: along the chain, one reversed
            point = np.round(at, 6).tolist()
            mid_a, mid_b = (np.round(edge_point_and_tangent(part.chain[0])[0], 6).tolist() for part in (first, second))
            raise TopologyError(
                f"{where}: the law's radius changes at a rate along the spine that jumps where the edge "
                f"with its midpoint at {mid_a} meets the one with its midpoint at {mid_b} (the ball's centre "
                f"there at {point}): dr/ds is {rate_a + 0.0:.4g} arriving and {0.0 - rate_b:.4g} leaving, so the "
                f"rolling ball's blend has a crease there that no blend face can follow; use a constant law on "
                f"this chain, or fillet the edges in separate calls"
            )


def _prepare_across(current: TopoDS_Shape, chain: Sequence[TopoDS_Edge], law: RadiusLaw, kind: str, tol: float,
                    row_tol: float, where: str, index: int, margin: Optional[float], march_options: dict
                    ) -> List[_Prepared]:
    """The blends of a chain across faces, one per edge, each running exactly up to where
    its foot crosses onto the next face; at the ends of an open chain the end segments run
    on past the end vertex by ``margin``, for the end faces (or the mitres there) to trim
    them, as for a single edge.  With a law of θ the radius's rate must carry on across
    each join (:func:`_check_radius_slopes`)."""
    from dataclasses import replace

    common = _common_face(current, chain)
    if common is None:
        raise CornerError(f"{where}: the tangent chain has no face in common along it; not supported yet")
    _check_chain_ends(current, chain, where)
    _check_joins(current, chain, where)
    ends = [np.array(BRep_Tool.Pnt_s(v).Coord()) for v in chain_end_vertices(chain)]
    parts, rates = [], []
    for edge in chain:
        vertices = [np.array(BRep_Tool.Pnt_s(v).Coord()) for v in subshapes(edge, TopAbs_VERTEX)]
        outer = [p for p in vertices if any(np.linalg.norm(p - e) < 1e-9 for e in ends)]
        try:
            setup = edge_surfaces(current, edge)
            if not setup.face_p.IsSame(common):  # P is the common face along the chain
                setup = replace(setup, P=setup.Q, Q=setup.P, face_p=setup.face_q, face_q=setup.face_p)
            P, Q = setup.P, setup.Q
            theta_mid = _theta_at(setup)
            _check_sharp(theta_mid)
            run_past = 0.0
            if outer:
                run_past = margin if margin is not None else float(law(theta_mid))
            spine = _march(current, setup, law, edge, run_past, march_options)
            if spine.closed:
                raise BallFitError("a segment of the chain closed on itself", spine)
            if outer:
                inner = [p for p in vertices if not any(np.linalg.norm(p - o) < 1e-9 for o in outer)]
                spine = _trim_past_join(P, Q, spine, outer[0], inner[0] if inner else None)
            _check_ball_sides(current, setup, spine)
            _check_ball_fits(current, [edge], spine, run_past, setup)
            # the segments' ends, where the blend meets the next face, need a tighter fit to
            # keep the normal angle there within 1e-6 rad (measured: 2.8e-6 at tol / 3)
            face, inside, record = _sweep(setup, law, kind, spine, tol / 3.0, edge, index, row_tol / 3.0, tighter=10.0)
        except VRFilletError as exc:
            _prefix(exc, where)
            raise
        parts.append(_Prepared([edge], face, inside, False, setup.convex, index, where, record))
        if not law.is_constant:
            rates.append(_end_rates(P, Q, law, spine))
    if not law.is_constant:
        _check_radius_slopes(parts, rates, where)
    _check_joins_meet(parts, tol, where)
    return parts


def _check_joins_meet(parts: Sequence[_Prepared], tol: float, where: str) -> None:
    """At each join of a chain across faces the two segments' balls must be one: each
    segment's spine ends where its foot crosses onto the next face, and where the two
    faces beside the common one meet tangentially there, both find the same ball.  Where
    they meet at an angle at the ball's contact (a loft's walls, tangent only at the
    circle on top), the balls lie apart and no blend closes the gap: CornerError, naming
    the join and the gap, before the insertion sews an open shell."""
    count = len(parts)
    # each segment with the next, and the last with the first (which share no vertex
    # unless the chain is closed); two segments are one pair, sharing one vertex or two
    for k in range(count if count > 2 else count - 1):
        a, b = parts[k], parts[(k + 1) % count]
        shared = [v for v in subshapes(a.chain[0], TopAbs_VERTEX) if has_vertex(b.chain[0], v)]
        for vertex in shared:
            at = np.array(BRep_Tool.Pnt_s(vertex).Coord())
            ends = []
            for part in (a, b):
                points = part.record.spine.points
                ends.append(min((points[0], points[-1]), key=lambda p: float(np.linalg.norm(p - at))))
            gap = float(np.linalg.norm(ends[0] - ends[1]))
            if gap > JOIN_GAP * tol:
                raise CornerError(
                    f"{where}: at the join at {np.round(at, 6).tolist()} the balls of the two segments lie {gap:.3g} "
                    f"apart: the faces beside the common one meet at an angle where the balls touch them, so a "
                    f"corner patch would be needed there (not supported yet)")


#: the balls of two segments at a join of a chain across faces may lie this many tol apart
JOIN_GAP = 100.0


def _trim_past_join(P: Any, Q: Any, spine: Any, outer: np.ndarray, inner: Optional[np.ndarray]) -> Any:
    """An end segment of a chain across faces, marched with a margin at both ends: drop
    the overshoot at its inner end (the join with the next segment), keeping the sample
    where the foot crosses onto the next face.  The inner end is the spine end nearer the
    segment's inner vertex than its outer one."""
    from dataclasses import replace

    if inner is None or len(spine) < 3:
        return spine
    first, last = spine.points[0], spine.points[-1]
    at_start = np.linalg.norm(first - inner) - np.linalg.norm(first - outer) < \
        np.linalg.norm(last - inner) - np.linalg.norm(last - outer)

    def inside(k: int) -> bool:
        return bool(P.contains(spine.foot_p[k], 1e-8) and Q.contains(spine.foot_q[k], 1e-8))

    order = range(len(spine)) if at_start else range(len(spine) - 1, -1, -1)
    keep = next((k for k in order if inside(k)), None)
    if keep is None:
        return spine
    cut = slice(keep, None) if at_start else slice(0, keep + 1)
    return replace(spine, points=spine.points[cut], foot_p=spine.foot_p[cut], foot_q=spine.foot_q[cut],
                   tangents=spine.tangents[cut], radius=spine.radius[cut], theta=spine.theta[cut],
                   refinement_steps=spine.refinement_steps[cut] if len(spine.refinement_steps) else
                   spine.refinement_steps)


def _prefix(exc: VRFilletError, where: str) -> None:
    """Say which edge an error is about, keeping its type and its other arguments."""
    exc.args = (f"{where}: {exc.args[0] if exc.args else exc}",) + tuple(exc.args[1:])


def _check_volume_moved(change: float, convex: bool, where: str) -> None:
    """A convex blend removes material and a concave one adds it; anything else is a
    defect.  ``change`` comes from the insertion (:func:`insert_blend_chain`)."""
    if (change >= 0.0) if convex else (change <= 0.0):
        raise TopologyError(
            f"{where}: the volume changed by {change:.9g}, the wrong way for a "
            f"{'convex' if convex else 'concave'} edge"
        )


def _march(solid: TopoDS_Shape, setup: Any, law: RadiusLaw, edge: TopoDS_Edge, margin: float,
           march_options: dict) -> Any:
    """:func:`march_spine` between the edge's faces; a march that fails where its balls
    already cut through a face (see :func:`_check_ball_sides`) is reported as that.
    Between two planes the spine is a line and needs no march (:func:`straight_spine`),
    between coaxial surfaces of revolution an arc (:func:`arc_spine`), round a cylinder
    or cone against a plane, a cylinder or a sphere an arc where their offsets meet
    (:func:`cylinder_arc_spine`)."""
    spine = straight_spine(setup.P, setup.Q, law, edge, margin=margin, **march_options)
    if spine is None:
        spine = arc_spine(setup.P, setup.Q, law, edge, margin=margin, **march_options)
    if spine is None:
        spine = cylinder_arc_spine(setup.P, setup.Q, law, edge, margin=margin, **march_options)
    if spine is not None:
        return spine
    if "max_samples" not in march_options:  # a spine longer than its faces could hold is a runaway
        march_options = {**march_options, "max_samples": _sample_budget(setup, law, margin)}
    try:
        return march_spine(setup.P, setup.Q, law, edge, margin=margin, **march_options)
    except SpineError as exc:
        if exc.partial is not None and len(exc.partial):
            _check_ball_sides(solid, setup, exc.partial, cause=exc)
        if isinstance(exc, BudgetExceededError) and exc.partial is not None and len(exc.partial):
            radii = exc.partial.radius
            exc.args = (f"{exc.args[0]}; the ball's radius went from {float(radii[0]):.6g} to "
                        f"{float(radii[-1]):.6g} along it (θ from {float(exc.partial.theta[0]):.4g} to "
                        f"{float(exc.partial.theta[-1]):.4g} rad): a law whose radius grows as θ falls may want "
                        f"an r_max",) + tuple(exc.args[1:])
        if isinstance(exc, (RefinementError, StepTooSmallError)):  # stuck from the start, or soon after
            _check_ball_sides_at_start(solid, setup, law, exc)
        raise


#: the march's budget of samples in vr_fillet: this many, and SAMPLES_PER_RADIUS for each
#: radius (at the edge's middle) along π times the diagonal of the two faces' boxes and the
#: margins, at most march_spine's own budget
BASE_SAMPLES, SAMPLES_PER_RADIUS = 1000, 20


def _sample_budget(setup: Any, law: RadiusLaw, margin: float) -> int:
    """The samples a march between an edge's faces may take in one direction: a thousand,
    and enough to go once round a circle as wide as the faces' box (and the margins) at a
    step of a twentieth of the radius, where a spine turning by :data:`MARCH_TURN` at most
    steps ten times that at least; a spine that runs away, its ball growing as θ falls
    without the spine closing or leaving a face, ends in seconds (a BudgetExceededError)
    rather than after the 20 000 samples of the march's own budget (a minute between two
    cylinders)."""
    rows = face_boxes([setup.face_p, setup.face_q])
    diagonal = float(np.linalg.norm(rows[:, 3:].max(axis=0) - rows[:, :3].min(axis=0)))
    radius = float(law(_theta_at(setup)))
    full = MarchOptions.max_samples
    if not (math.isfinite(radius) and radius > 0.0 and math.isfinite(diagonal)):
        return full
    return int(min(full, BASE_SAMPLES + SAMPLES_PER_RADIUS * (math.pi * diagonal + 2.0 * margin) / radius))


#: r·κ at or above this is a ball cutting through its face (1 is the exact limit)
BALL_SIDE_LIMIT = 1.0 - 1e-9


def _check_ball_sides(solid: TopoDS_Shape, setup: Any, spine: Any, cause: Optional[BaseException] = None) -> None:
    """Each ball of the spine must touch both faces from one side: where a face bends
    into the ball more tightly than the ball (r·κ ≥ 1, :func:`ball_curvature_ratio`),
    the spine equations hold but the ball cuts through the face, as a ball wider than
    a post touches the post's far wall.  Such a blend would pass every check of the
    solid, so it is refused here."""
    for label, surface, feet, face in (("P", setup.P, spine.foot_p, setup.face_p),
                                       ("Q", setup.Q, spine.foot_q, setup.face_q)):
        ratio = ball_curvature_ratio(surface, feet, spine.points)
        bad = np.flatnonzero(ratio >= BALL_SIDE_LIMIT)  # NaN (a degenerate foot) compares False
        if not bad.size:
            continue
        k = int(bad[np.argmax(ratio[bad])])
        r = float(spine.radius[k])
        error = BallFitError(
            f"the ball does not fit: at spine point {np.round(spine.points[k], 6).tolist()} the ball of radius "
            f"{r:.6g} is wider than face {adjacency(solid).face_index(face)} ({type(surface).__name__}, "
            f"face {label} of the edge) curves there (its radius of curvature towards the ball is "
            f"{r / float(ratio[k]):.6g}), so the ball would cut through that face — use a smaller law",
            spine,
        )
        if cause is not None:
            raise error from cause
        raise error


def _check_ball_sides_at_start(solid: TopoDS_Shape, setup: Any, law: RadiusLaw, cause: SpineError) -> None:
    """Why the start point did not refine, or the march's step fell below its floor, when
    it is that the ball cannot touch a face from one side there (a ball wider than a
    blend made first in the call, round which it was to roll): the ball of the radius the edge's angle asks for, touching a
    face at the edge's middle, is wider than that face curves towards it (r·κ ≥ 1, as
    :func:`_check_ball_sides`).  A ring fillet of radius 1 on a cone's top of radius
    0.3 is such a ball: the refinement circles about the axis."""
    point = np.asarray(setup.point, dtype=float)
    feet = [(label, surface, face, surface.project(point).uv)
            for label, surface, face in (("P", setup.P, setup.face_p), ("Q", setup.Q, setup.face_q))]
    normals = [surface.normal(uv) for _, surface, _, uv in feet]
    r = float(law(_angle_between(normals[0], normals[1])))
    if not math.isfinite(r):
        return
    for (label, surface, face, uv), normal in zip(feet, normals):
        centre = surface.value(uv) + r * normal
        ratio = float(ball_curvature_ratio(surface, uv[None], centre[None])[0])
        if ratio >= BALL_SIDE_LIMIT:  # NaN compares False
            raise BallFitError(
                f"the ball does not fit: at the middle of the edge a ball of radius {r:.6g}, as the law gives "
                f"for the faces' angle there, is wider than face "
                f"{adjacency(solid).face_index(face)} ({type(surface).__name__}, face {label} of the edge) "
                f"curves (its radius of curvature towards the ball is {r / ratio:.6g}), and no spine point "
                f"could be found near it — use a smaller law"
            ) from cause


def _check_ball_fits(solid: TopoDS_Shape, chain: Sequence[TopoDS_Edge], spine: Any, margin: float,
                     setup: Any = None) -> None:
    """The spine must close with a closed chain, and end at the chain's end vertices otherwise;
    at the middle of the edge both contact points must lie on their faces."""
    if setup is not None:
        mid = setup.point
        k = int(np.argmin(np.linalg.norm(spine.points - mid, axis=1)))
        if not (setup.P.contains(spine.foot_p[k]) and setup.Q.contains(spine.foot_q[k])):
            raise BallFitError(
                f"the ball does not fit: with radius {float(spine.radius[k]):.6g} at the middle of the edge "
                f"(at {np.round(mid, 6).tolist()}) a contact point already lies outside its face; "
                f"the faces there are narrower than the fillet — use a smaller law",
                spine,
            )

    ends = [np.array(BRep_Tool.Pnt_s(v).Coord()) for v in chain_end_vertices(chain)]
    if spine.closed:
        return
    if not ends:
        raise BallFitError(
            f"the ball does not fit: the edge is a closed loop but a contact point leaves its face "
            f"({', '.join(spine.end_reasons)}) near {np.round(spine.points[-1], 6).tolist()} with radius "
            f"{float(spine.radius[-1]):.6g}; the faces are narrower than the fillet there — use a smaller law",
            spine,
        )
    for k in (0, -1):
        reach = 1.5 * float(spine.radius[k]) + margin + 1e-6
        if min(np.linalg.norm(spine.points[k] - e) for e in ends) > reach * 2.0:
            raise BallFitError(
                f"the ball does not fit: a contact point leaves its face ({spine.end_reasons[0 if k == 0 else -1]}) "
                f"near {np.round(spine.points[k], 6).tolist()} (radius {float(spine.radius[k]):.6g}) before the "
                f"edge ends; the neighbouring face is narrower than the fillet — use a smaller law",
                spine,
            )


def _clears_end_faces(solid: TopoDS_Shape, chain: Sequence[TopoDS_Edge], spine: Any, setup: Any) -> bool:
    """Whether both contact points at each end of an open spine lie beyond the end face
    there (on the far side of its surface from the edge's middle), so the blend crosses
    it whole.  The margin is measured from where the first foot leaves its face; an end
    face at a slant to the edge needs the other foot carried further than that."""
    for vertex in chain_end_vertices(chain):
        _, _, others = chain_end(solid, chain, vertex)
        if len(others) != 1:
            return True  # a corner: refused later, with its own message
        try:
            end = from_face(others[0])
        except VRFilletError:
            return True
        corner = np.array(BRep_Tool.Pnt_s(vertex).Coord())
        k = 0 if np.linalg.norm(spine.points[0] - corner) < np.linalg.norm(spine.points[-1] - corner) else -1

        def side(point: np.ndarray) -> float:
            foot = end.project(point)
            return float(end.normal(foot.uv) @ (point - foot.point))

        inside = side(setup.point)
        for foot in (setup.P.value(spine.foot_p[k]), setup.Q.value(spine.foot_q[k])):
            if side(foot) * inside > 0.0:
                return False
    return True


def _check_sharp(theta: float) -> None:
    """SelectionError for a smooth edge: at its midpoint the faces' normals are less than
    :data:`SMOOTH_THETA` apart (a rounded box's seam between a side and a round)."""
    if theta < SMOOTH_THETA:
        raise SelectionError(f"the edge is smooth: its two faces meet tangentially at its midpoint (their normals "
                             f"{theta:.2g} rad apart), so there is no sharp edge to round; select a sharp one")


def _theta_at(setup: Any) -> float:
    n_p = setup.P.normal(setup.P.project(setup.point).uv)
    n_q = setup.Q.normal(setup.Q.project(setup.point).uv)
    return angle_between(n_p, n_q)


def _inside_point(surface: Any, fit: Any, edge: TopoDS_Edge) -> np.ndarray:
    """A point of the blend's middle cross section nearest the edge's midpoint: at the
    nearest of 129 ball centres along β, then of 33 between that one's neighbours (to
    1/2048 of β, as 2001 samples found it, at a twelfth of the evaluations), on the
    blend's OCCT surface (u = α, v = β)."""
    mid = edge_point_and_tangent(edge, 0.5)[0]
    coarse = np.linspace(0.0, 1.0, 129)
    k = int(np.argmin(np.linalg.norm(fit.centre(coarse) - mid, axis=1)))
    fine = np.linspace(coarse[max(k - 1, 0)], coarse[min(k + 1, coarse.size - 1)], 33)
    best = float(fine[int(np.argmin(np.linalg.norm(fit.centre(fine) - mid, axis=1)))])
    return np.array(surface.Value(0.5, best).Coord())
