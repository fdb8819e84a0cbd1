"""Blends that meet at a corner of three faces: each trimmed by the other (a mitre), or
three ended on a sphere (four, at a corner of four faces that one ball touches).

Two selected edges that meet at a vertex of three faces, sharing one of them (the top
face of a box at one of its corners, the two top edges there), and whose third edge (the
box's vertical edge) is not selected, need no corner patch: their blends cross each
other along a curve, the *mitre*, from where their contact curves cross on the shared
face to where their contact curves on the two other faces reach the third edge.  Each
blend ends at the mitre, the shared face loses its corner to the two contact curves, the
two other faces lose their strips down to the point on the third edge, and the third
edge is shortened to it.  OCCT's fillet of a box's top loop is made so too (its mitres
are ellipses).

That topology holds when the two blends' contact curves on the other faces reach the
third edge at one point: at a box's corner, when the two radii are equal there (every
law gives the same radius at the same angle, so a prism's top loop qualifies).  Where
they reach it apart (a law of θ at a corner of 108° and 90°, a wedge's top loop), the
mitre is set back (:class:`Setback`): it runs across the blend that reaches the third
edge nearer the vertex to that blend's far contact curve, and the other blend ends there
and along its cut by that curve's face, down to the third edge.  Where neither way
closes the corner, a corner patch would be needed, and
:class:`~cq_vrfillet.errors.CornerError` says so, naming the vertex.

The three edges of a vertex of three faces (a box's corner, all its edges selected; a
D-shaft's, of a cylinder and two planes) end on the ball that touches the three faces
there, where the three balls are one, inside the solid or, at a concave corner (a
pocket's floor), outside it: each
blend ends at its cross section through that ball's centre (an iso-line of its surface),
and the piece of the sphere the three arcs bound closes the corner, as OCCT's fillet's
sphere faces do.  That holds when the three radii are one there (a constant law at any
such corner, any law at a box's right angles); where they differ, CornerError gives them.
Where the three edges are of both kinds (one convex among two concave, or the reverse),
:func:`mixed_first` picks the odd one to go first instead, for the others to roll round
its blend.

The blends go into the solid together, with the faces around them rebuilt in place
(:mod:`cq_vrfillet.in_place`: the mitres, setbacks and spheres as joins); where that
declines, by the General Fuse of the faces their linkage curves and cuts reach (as
:func:`cq_vrfillet.topology.insert_blend_chain` does on its split path): each strip
along a chain edge goes, each blend is bounded by (or split by) its mitres and end cuts,
and the faces are sewn and checked.
"""

from __future__ import annotations

import logging
import math
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np
from scipy.interpolate import make_interp_spline
from scipy.optimize import brentq

from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepAlgoAPI import BRepAlgoAPI_Section
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
from OCP.BRepPrimAPI import BRepPrimAPI_MakeSphere
from OCP.Geom import Geom_Plane, Geom_SphericalSurface
from OCP.Geom2d import Geom2d_Line
from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve, GeomAPI_ProjectPointOnSurf
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_REVERSED, TopAbs_SHELL, TopAbs_VERTEX
from OCP.TopExp import TopExp
from OCP.TopLoc import TopLoc_Location
from OCP.TopTools import TopTools_IndexedMapOfShape
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face, TopoDS_Shape, TopoDS_Vertex
from OCP.gp import gp_Ax2, gp_Ax3, gp_Dir, gp_Dir2d, gp_Pnt, gp_Pnt2d, gp_Vec

from . import in_place
from . import topology as T
from .brep import compound, subshapes
from .check import DEFAULT_TANGENT_ANGLE
from .cuts import _cut_edges, surface_crossings
from .errors import CornerError, VRFilletError
from .groups import Groups
from .occt_geometry import geom2d_curve, geom_curve
from .surfaces.occt import from_face
from .volumes import volume

__all__ = ["Junction", "SphereCorner", "TracedMitre", "Setback", "mitre_possible", "sphere_corner_possible",
           "rolled_first", "MixedCorner", "mixed_first", "insert_mitred_blends"]

log = logging.getLogger("cq_vrfillet")


class Junction:
    """Blends (their indices) meeting at a vertex of the solid: two in a mitre, three on
    the sphere of a corner of three faces."""

    __slots__ = ("vertex", "blends")

    def __init__(self, vertex: TopoDS_Vertex, *blends: int) -> None:
        self.vertex, self.blends = vertex, tuple(blends)

    @property
    def first(self) -> int:
        return self.blends[0]

    @property
    def second(self) -> int:
        return self.blends[1]


def _edges_at(solid: TopoDS_Shape, vertex: TopoDS_Vertex) -> List[TopoDS_Edge]:
    """The edges at ``vertex`` but a degenerate one: a sphere's pole at a corner (a box
    less a sphere centred on its corner, whose vertical edge ends at the pole) is a
    corner of three edges and three faces."""
    return [e for e in T.edges_at_vertex(solid, vertex) if not BRep_Tool.Degenerated_s(e)]


def sphere_corner_possible(solid: TopoDS_Shape, vertex: TopoDS_Vertex) -> bool:
    """Whether the edges of ``vertex`` can end on one sphere there: the vertex has three
    edges and three faces (a box's corner, a D-shaped boss's top corners, whose faces are
    two planes and a cylinder), or four and four (where a chamfered loop meets a side
    edge: two sides and two chamfers); the ball that touches them all is found when the
    blends are made (:func:`_sphere_corner`), where four faces have one."""
    count = len(_edges_at(solid, vertex))
    return count in (3, 4) and len(T.faces_at_vertex(solid, vertex)) == count


def _three_planes(solid: TopoDS_Shape, vertex: TopoDS_Vertex) -> bool:
    """Whether ``vertex`` is a corner of three planes, of three edges."""
    return sphere_corner_possible(solid, vertex) and len(_edges_at(solid, vertex)) == 3 and \
        all(isinstance(BRep_Tool.Surface_s(face), Geom_Plane) for face in T.faces_at_vertex(solid, vertex))


def _selected_at_vertices(edges: Sequence[TopoDS_Edge]) -> dict:
    """By vertex key: (the vertex, the indices of the selected edges that end there)."""
    at_vertex: dict = {}
    for k, edge in enumerate(edges):
        for vertex in subshapes(edge, TopAbs_VERTEX):
            at_vertex.setdefault(hash(vertex), (vertex, set()))[1].add(k)
    return at_vertex


def rolled_first(solid: TopoDS_Shape, edges: Sequence[TopoDS_Edge], law, tol: float
                 ) -> Tuple[List[int], List[Tuple[np.ndarray, int, float, float]]]:
    """The selected edges to fillet before the others, so that the others' blends roll
    round theirs: at a corner of three planes whose three selected edges' radii are not
    one (:func:`_three_planes`, the radius law(θ) of each edge, θ the angle
    between its two planes' normals) but two of them are, the edge of the other radius
    (a pentagonal prism's vertical edge, at 108°, among its top and bottom ones at 90°).
    Its blend made first, the two others at the corner are a chain across faces round
    it (a line, the arc where the blend meets their common face, a line), as OCCT's
    fillet of the three edges with those radii makes them (tori round the first blend).
    Where all three radii differ, none: the sphere corner names them.  Returns those
    edges' indices, and each such corner as (its point, the odd edge's index, its radius,
    the two others')."""
    at_vertex = _selected_at_vertices(edges)
    first, corners = set(), []
    normals: dict = {}  # by face key: its plane's unit normal, out of the solid

    def normal(face: TopoDS_Face) -> np.ndarray:
        if hash(face) not in normals:
            direction = np.array(BRep_Tool.Surface_s(face).Position().Direction().Coord())
            normals[hash(face)] = -direction if face.Orientation() == TopAbs_REVERSED else direction
        return normals[hash(face)]

    for vertex, there in at_vertex.values():
        if len(there) != 3 or not _three_planes(solid, vertex):
            continue
        radii = {}
        for k in there:
            n1, n2 = (normal(face) for face in T.faces_of_edge(solid, edges[k]))
            theta = math.acos(max(-1.0, min(1.0, float(n1 @ n2))))
            try:
                radii[k] = float(law(theta))
            except VRFilletError:
                break
        else:
            apart = max(10.0 * tol, 1e-6) * max(1.0, max(radii.values()))
            odd = [k for k in there if all(abs(radii[k] - radii[j]) > apart for j in there if j != k)]
            if len(odd) == 1 and max(radii.values()) - min(radii.values()) > apart:
                pair = [radii[k] for k in there if k != odd[0]]
                if abs(pair[0] - pair[1]) <= apart:
                    first.add(odd[0])
                    corners.append((np.array(BRep_Tool.Pnt_s(vertex).Coord()), odd[0], radii[odd[0]], pair[0]))
    return sorted(first), corners


class MixedCorner:
    """A vertex whose three edges are all selected, one convex and two concave or one
    concave and two convex: ``odd`` (an index into the selected edges) is the one of the
    other kind, ``pair`` the two others, ``convex`` says which kind ``odd`` is."""

    __slots__ = ("point", "odd", "pair", "convex")

    def __init__(self, point: np.ndarray, odd: int, pair: Tuple[int, int], convex: bool) -> None:
        self.point, self.odd, self.pair, self.convex = point, odd, pair, convex


def mixed_first(solid: TopoDS_Shape, edges: Sequence[TopoDS_Edge], kind_of: Callable[[int], Optional[bool]],
                linked: Callable[[], Sequence[Tuple[int, int]]] = tuple
                ) -> Tuple[List[int], List[MixedCorner]]:
    """The selected edges to fillet before the others where convex and concave blends
    meet at corners.  At a vertex whose three edges are selected, one of one kind and two
    of the other (a boss's vertical edge at its foot, between the two concave edges
    round the foot; an L-block's inner edge at its end, between the two convex edges of
    the end face), the odd edge's blend is made first and the two others roll round it:
    they and the arc where it meets their common face are then one chain across faces,
    of their kind, as OCCT's fillet of the three edges makes them.

    The odd edge goes with every edge joined to it by corners of one kind (a boss's
    vertical edges with its top loop, whose corners are then spheres, not blends rolled
    round blends of their own radius).  Those groups are made in the order the corners
    ask; the first ones are returned, the caller fillets the rest on their result (where
    the rest still meet at such corners, the same rule orders them again).

    ``kind_of(k)``: whether edge ``k`` is convex, or None where that cannot be judged
    (its own error comes from the fillet; the edges are sharp, as the fillet keeps
    them); ``linked()``, asked where such a corner is: pairs of edges of one tangent
    chain (apart in the selection, joined by edges that continue them, as a boss's foot
    is round its rounded vertical edges), which go together as the fillet of either
    makes both.  Returns those edges' indices and the corners that put them first; none
    where no such corner is.  Where the corners ask for an order round a loop (a group
    first at one corner and after at another), CornerError names both corners."""
    at_vertex = _selected_at_vertices(edges)
    if all(len(there) < 3 for _, there in at_vertex.values()):
        return [], []  # no vertex of three selected edges: no such corner
    kinds = [kind_of(k) for k in range(len(edges))]
    groups = Groups(len(edges))
    root = groups.root
    corners: List[MixedCorner] = []
    for vertex, there in at_vertex.values():
        known = [k for k in there if kinds[k] is not None]
        for k in known[1:]:  # a group: edges joined by corners of one kind
            for j in known:
                if j != k and kinds[j] == kinds[k]:
                    groups.join(k, j)
        if len(there) != 3 or len(known) != 3 or len(_edges_at(solid, vertex)) != 3:
            continue
        odd = [k for k in there if sum(kinds[j] == kinds[k] for j in there) == 1]
        if len(odd) == 1:
            pair = tuple(sorted(there - {odd[0]}))
            corners.append(MixedCorner(np.array(BRep_Tool.Pnt_s(vertex).Coord()), odd[0], pair, bool(kinds[odd[0]])))
    if not corners:
        return [], []
    for a, b in linked():
        groups.join(a, b)
    before = {root(corner.odd) for corner in corners}  # groups that go before others
    after = {root(corner.pair[0]) for corner in corners}  # and those that go after others
    sources = before - after
    if not sources:  # every group that goes before another goes after one too: a loop
        corner = next(c for c in corners if root(c.odd) in after)
        other = next(c for c in corners if root(c.pair[0]) == root(corner.odd))
        raise CornerError(f"at the corner at {np.round(corner.point, 6).tolist()} the {_kind(corner.convex)} edge "
                          f"between two {_kind(not corner.convex)} ones would be filleted first, for them to roll "
                          f"round its blend, but at the corner at {np.round(other.point, 6).tolist()} the "
                          f"{_kind(other.convex)} edge between two {_kind(not other.convex)} ones, joined to those "
                          f"by corners of one kind, would go before it: no order closes both corners (a patch of "
                          f"another kind would be needed, not supported yet); fillet the edges in separate calls")
    first = sorted(k for k in range(len(edges)) if kinds[k] is not None and root(k) in sources)
    return first, [c for c in corners if root(c.odd) in sources]


def _kind(convex: bool) -> str:
    return "convex" if convex else "concave"


def mitre_possible(solid: TopoDS_Shape, a: TopoDS_Edge, b: TopoDS_Edge, vertex: TopoDS_Vertex) -> bool:
    """Whether two edges meeting at ``vertex`` can end in a mitre there: the vertex has
    three edges and three faces, and the two edges share exactly one face."""
    if len(_edges_at(solid, vertex)) != 3 or len(T.faces_at_vertex(solid, vertex)) != 3:
        return False
    faces_a, faces_b = T.faces_of_edge(solid, a), T.faces_of_edge(solid, b)
    return sum(1 for f in faces_a if any(f.IsSame(g) for g in faces_b)) == 1


def _third_edge(solid: TopoDS_Shape, a: TopoDS_Edge, b: TopoDS_Edge, vertex: TopoDS_Vertex) -> TopoDS_Edge:
    return next(e for e in _edges_at(solid, vertex) if not e.IsSame(a) and not e.IsSame(b))


def _mitre_edges(solid: TopoDS_Shape, blends: Sequence, chain: Sequence[TopoDS_Edge], owners: Sequence[int],
                 mitre: Junction, tol: float, where: str
                 ) -> Tuple[List[TopoDS_Edge], Optional[TracedMitre], Optional[Setback]]:
    """The mitre's edges: the crossing of the two blend faces, with pcurves on both; the
    traced mitre where it was traced; and the setback where the radii differ there.

    It must run from the shared face to the third edge at the vertex, or, where the two
    blends' contact curves reach that edge apart (the radii differ at the corner), to
    the nearer one's far contact curve (:func:`_setback_mitre`).  Traced by
    :func:`_traced_mitre` (a millisecond or two); where that does not settle,
    intersected as geometry (``GeomInt_IntSS``, 9 ms) or as faces, and judged."""
    first, second = blends[mitre.first], blends[mitre.second]
    a = next(e for i, e in enumerate(chain) if owners[i] == mitre.first
             and any(v.IsSame(mitre.vertex) for v in subshapes(e, TopAbs_VERTEX)))
    b = next(e for i, e in enumerate(chain) if owners[i] == mitre.second
             and any(v.IsSame(mitre.vertex) for v in subshapes(e, TopAbs_VERTEX)))
    third = _third_edge(solid, a, b, mitre.vertex)
    limit = max(10.0 * tol, 1e-6)
    point = np.round(BRep_Tool.Pnt_s(mitre.vertex).Coord(), 6).tolist()
    traced = _traced_mitre(first.surface, second.surface, np.array(BRep_Tool.Pnt_s(mitre.vertex).Coord()), limit)
    if traced is not None and T.distance(third, T.point_vertex(traced.end)) <= limit:
        _check_crease(traced.edge, first.surface, second.surface, f"{where}: the blends meeting at the vertex at "
                      f"{point} cross")
        return [traced.edge], traced, None
    if _feet_apart(third, first, second) > limit:
        setback = _setback_mitre(solid, blends, (mitre.first, mitre.second), (a, b), mitre.vertex, third, limit)
        if setback is not None:
            _check_crease(setback.mitre.edge, *setback.mitre.surfaces, f"{where}: the blends meeting at the vertex "
                          f"at {point} cross")
            _check_crease(setback.cut, blends[setback.long].surface, setback.face_surface,
                          f"{where}: at the vertex at {point} one blend's cut by the other's far face crosses the "
                          f"blend")
            return [setback.mitre.edge], None, setback
    edges = surface_crossings(first.surface, second.surface, on_both=True)
    if not edges:
        section = BRepAlgoAPI_Section(first.face, second.face, False)
        section.ComputePCurveOn1(True)
        section.ComputePCurveOn2(True)
        section.Approximation(True)
        section.Build()
        edges = subshapes(section.Shape(), TopAbs_EDGE) if section.IsDone() else []
    if not edges:
        raise CornerError(f"{where}: the blends meeting at the vertex at {point} do not cross each other there; "
                          f"a corner patch would be needed (not supported yet)")
    ends = [v for e in edges for v in subshapes(e, TopAbs_VERTEX)]
    reach = min((T.distance(third, v) for v in ends), default=float("inf"))
    apart = _feet_apart(third, first, second)
    if reach > limit or apart > limit:
        why = (f"their contact curves reach that edge {apart:.3g} apart (the radii or the faces' angles differ at "
               f"the corner)" if apart > limit else
               f"their contact curves meet on that edge (within {apart:.3g}), but OCCT's crossing of the two blends "
               f"ends short of it")
        raise CornerError(
            f"{where}: the blends meeting at the vertex at {point} cross each other, but not down to the edge between "
            f"their other faces ({reach:.3g} short of it): {why}, and a corner patch would be needed there (not "
            f"supported yet); fillet the edges in separate calls"
        )
    return edges, None, None


class TracedMitre:
    """A mitre traced by :func:`_traced_mitre`: its ``edge`` (from the shared face to the
    third edge, its pcurves on both blend ``surfaces``), its ``end`` on the third edge; for
    each of the two blends the β where it meets the blend's P side and its Q side
    (``betas``), the blend's side on the shared face (``touching``: 0 for P, 1 for Q),
    and whether the edge runs from the blend's P side (``from_p``)."""

    __slots__ = ("edge", "end", "surfaces", "betas", "touching", "from_p")

    def __init__(self, edge: TopoDS_Edge, end: np.ndarray, surfaces: Tuple, betas: Tuple, touching: Tuple[int, int]
                 ) -> None:
        self.edge, self.end, self.surfaces, self.betas, self.touching = edge, end, surfaces, betas, touching
        self.from_p = (touching[0] == 0, touching[1] == 0)


class SphereCorner:
    """Three blends ended on a corner's sphere (:func:`_sphere_corner`): the corner's
    ``vertex``, its three ``blends`` (indices), each one's ``arcs`` edge (by blend) and
    section β (``betas``, as (on P, on Q): the same), the sphere's piece (``patch``); where
    the arcs were made with their pcurves on the sphere (``exact``), ``meets``: at each
    of the arcs' three shared vertices, the two blends' sides ((blend, side) twice) and
    the vertex."""

    __slots__ = ("vertex", "blends", "arcs", "betas", "patch", "exact", "meets")

    def __init__(self, vertex: TopoDS_Vertex, blends: Tuple[int, ...], arcs: dict, betas: dict,
                 patch: TopoDS_Face, exact: bool, meets: Sequence = ()) -> None:
        self.vertex, self.blends, self.arcs, self.betas = vertex, blends, arcs, betas
        self.patch, self.exact, self.meets = patch, exact, list(meets)


class _Evaluator:
    """A surface's point and first partials at (u, v), into arrays (``D1`` into gp objects
    kept for the purpose)."""

    __slots__ = ("d1", "point", "du", "dv")

    def __init__(self, surface) -> None:
        self.d1, self.point, self.du, self.dv = surface.D1, gp_Pnt(), gp_Vec(), gp_Vec()

    def __call__(self, u: float, v: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        self.d1(u, v, self.point, self.du, self.dv)
        return np.array(self.point.Coord()), np.array(self.du.Coord()), np.array(self.dv.Coord())


def _linkages_crossing(first: _Evaluator, a: float, second: _Evaluator, b: float, beta_a: float, beta_b: float
                       ) -> Tuple[float, float, float]:
    """Where the iso-lines α = ``a`` of one blend and α = ``b`` of the other come nearest
    (Gauss–Newton from the given β's): (β on the first, β on the second, their distance)."""
    for _ in range(40):
        pa, _, va = first(a, beta_a)
        pb, _, vb = second(b, beta_b)
        step = np.linalg.lstsq(np.column_stack([va, -vb]), pb - pa, rcond=None)[0]
        beta_a, beta_b = beta_a + float(step[0]), beta_b + float(step[1])
        if abs(step).max() <= 1e-14 * (1.0 + abs(beta_a) + abs(beta_b)):
            break
    return beta_a, beta_b, float(np.linalg.norm(first(a, beta_a)[0] - second(b, beta_b)[0]))


def _on_both(first: _Evaluator, alpha_a: float, second: _Evaluator, guess: np.ndarray) -> Optional[np.ndarray]:
    """Newton on first(α_a, β_a) = second(α_b, β_b) for (β_a, α_b, β_b), from ``guess``,
    until the step is below 1e-13 or the two points are within 1e-13 of each other (near
    the point where the surfaces touch the Jacobian is nearly singular, and the steps
    stall at rounding's size over its conditioning); None when neither settles."""
    y = guess
    for _ in range(20):
        pa, _, va = first(alpha_a, float(y[0]))
        pb, ub, vb = second(float(y[1]), float(y[2]))
        if float(np.abs(pb - pa).max()) <= 1e-13 * (1.0 + float(np.abs(pa).max())):
            return y
        try:
            step = np.linalg.solve(np.column_stack([va, -ub, -vb]), pb - pa)
        except np.linalg.LinAlgError:
            return None
        y = y + step
        if abs(step).max() <= 1e-13:
            return y
    return None


def _traced_mitre(first, second, vertex: np.ndarray, limit: float, samples: int = 17, degree: int = 7,
                  target: float = 1e-9, max_samples: int = 97, setback: bool = False) -> Optional[TracedMitre]:
    """The mitre of two blend surfaces meeting at a corner near ``vertex``, traced: the
    edge, with its pcurves on both, its end on the third edge, and where it meets each
    blend's sides (:class:`TracedMitre`).

    The two blends' linkage curves on the shared face cross at a point X, where the two
    surfaces touch (both are tangent to that face); their linkages on the two other
    faces meet at a point F (on the third edge, where the corner is a mitre).  Of the
    four pairs of linkage curves, X's is the one whose surfaces' normals agree where
    they cross, and F's the other two sides.  The mitre runs across the first blend
    from X (α = a) to F (α = 1 − a): at Chebyshev–Lobatto values s of α = a + (1 − 2a)s
    the point on both is found by Newton in (β_a, α_b, β_b), from F towards X, each from
    the quadratic through the three before (the surfaces touch at X, where the Jacobian
    is singular and the other branch of their crossing starts: X itself is the
    linkages' crossing).  The 3-D points and both (α, β) pairs are interpolated by one
    B-spline of ``degree`` in s; the count doubles until the curve and both surfaces
    along its pcurves agree within ``target`` (times the mitre's chord, where that is
    over 1: the same samples at 1000 times the size) halfway between samples, as the end
    cuts' curves do (:func:`cq_vrfillet.cuts._plane_cut_edges`).  A box's mitres agree within
    1e-8 at 13 samples, 4.7e-10 at 17 and 1.3e-11 at 25; at 5e-8 (13 samples) a
    pentagonal prism's mitred top moved its volume by 3.8e-8 (1.7e-8 of the change).  None when the linkages do not
    meet so (within ``limit``), Newton does not settle, or the target is not met: the
    caller intersects in general and names what is wrong.

    ``setback``: the mitre of a corner whose two radii differ (:func:`_setback_mitre`):
    the first blend reaches the third edge nearer the vertex than the second, so the
    linkages on the two other faces do not meet, and the mitre ends where the first
    blend's far linkage (α = 1 − a) crosses the second blend, inside it (0 < α_b < 1):
    Newton from where the two far linkages come nearest.  None where that point is not
    inside the second blend (the blends the other way round)."""
    evaluate = (_Evaluator(first), _Evaluator(second))
    nearest = {}
    for k, surface in enumerate((first, second)):
        v0, v1 = surface.VKnot(1), surface.VKnot(surface.NbVKnots())
        betas = np.linspace(v0, v1, 33)
        for alpha in (0.0, 1.0):
            points = np.array([surface.Value(alpha, float(beta)).Coord() for beta in betas])
            nearest[k, alpha] = float(betas[int(np.argmin(np.linalg.norm(points - vertex, axis=1)))])
    touching, meeting, nearest_pair = [], {}, {}
    for a in (0.0, 1.0):
        for b in (0.0, 1.0):
            beta_a, beta_b, apart = _linkages_crossing(evaluate[0], a, evaluate[1], b, nearest[0, a], nearest[1, b])
            nearest_pair[a, b] = np.array([beta_a, b, beta_b])
            if apart > limit:
                continue
            _, ua, va = evaluate[0](a, beta_a)
            _, ub, vb = evaluate[1](b, beta_b)
            normal_a, normal_b = np.cross(ua, va), np.cross(ub, vb)
            sine = np.linalg.norm(np.cross(normal_a, normal_b)) / (np.linalg.norm(normal_a) * np.linalg.norm(normal_b))
            meeting[a, b] = np.array([beta_a, b, beta_b])
            if sine < 1e-6:
                touching.append((a, b))
    if len(touching) != 1 or ((1.0 - touching[0][0], 1.0 - touching[0][1]) in meeting) == setback:
        return None
    a, b = touching[0]
    at_x, towards_f = meeting[a, b], (nearest_pair if setback else meeting)[1.0 - a, 1.0 - b]
    # the target holds at unit size and grows with the mitre's (its chord X to F): the
    # interpolation's error scales with the part, the samples it takes do not
    reach = float(np.linalg.norm(evaluate[0](a, float(at_x[0]))[0] - evaluate[0](1.0 - a, float(towards_f[0]))[0]))
    target *= max(1.0, reach)
    n, miss = samples, 0.0
    while True:
        s = 0.5 - 0.5 * np.cos(np.linspace(0.0, np.pi, n))
        alpha = a + (1.0 - 2.0 * a) * s
        found: List[Optional[np.ndarray]] = [None] * n
        found[0] = at_x
        found[-1] = _on_both(evaluate[0], float(alpha[-1]), evaluate[1], towards_f)
        for k in range(n - 2, 0, -1):
            if found[k + 1] is None:
                return None
            if k >= n - 3:  # along the line to X
                guess = found[k + 1] + (at_x - found[k + 1]) * (s[k + 1] - s[k]) / s[k + 1]
            else:  # the quadratic through the three before
                (s0, s1, s2), (y0, y1, y2), t = s[k + 1:k + 4], found[k + 1:k + 4], s[k]
                guess = (y0 * ((t - s1) * (t - s2) / ((s0 - s1) * (s0 - s2))) +
                         y1 * ((t - s0) * (t - s2) / ((s1 - s0) * (s1 - s2))) +
                         y2 * ((t - s0) * (t - s1) / ((s2 - s0) * (s2 - s1))))
            found[k] = _on_both(evaluate[0], float(alpha[k]), evaluate[1], guess)
        if found[1] is None:
            return None
        pairs = np.array(found)
        if setback:  # inside the second blend all along, its end well away from its far side
            if not (pairs[:, 1].min() >= -1e-9 and pairs[:, 1].max() <= 1.0 + 1e-9 and
                    min(found[-1][1], 1.0 - found[-1][1]) > 1e-6):
                return None
        elif abs(found[-1][1] - (1.0 - b)) > 1e-9:  # F off the second blend's far side: by how much?
            end_alpha, end_beta = float(found[-1][1]), float(found[-1][2])
            miss = second.Value(end_alpha, end_beta).Distance(second.Value(1.0 - b, end_beta))
            if miss > limit:
                return None
        points = np.array([evaluate[0](float(al), float(y[0]))[0] for al, y in zip(alpha, pairs)])
        spline = make_interp_spline(s, np.column_stack([points, alpha, pairs]), k=degree)
        halfway = spline(0.5 * (s[:-1] + s[1:]))
        deviation = 0.0
        for row in halfway.tolist():
            for point in (first.Value(row[3], row[4]), second.Value(row[5], row[6])):
                deviation = max(deviation, point.Distance(gp_Pnt(*row[:3])))
        if deviation <= target:
            break
        if 2 * n - 1 > max_samples:
            return None
        n = 2 * n - 1
    tolerance = max(2.0 * deviation, 1e-7, 2.0 * miss)
    edge = BRepBuilderAPI_MakeEdge(geom_curve(spline.t, spline.c, degree, False)).Edge()
    builder = BRep_Builder()
    builder.UpdateEdge(edge, tolerance)
    for surface, columns in ((first, slice(3, 5)), (second, slice(5, 7))):
        builder.UpdateEdge(edge, geom2d_curve(spline.t, spline.c[:, columns], degree, False), surface,
                           TopLoc_Location(), tolerance)
    # each blend's β on its shared-face side (at X) and on its other side (at F), as (on P, on Q)
    at_f = found[-1]
    first_betas = (float(at_x[0]), float(at_f[0])) if a == 0.0 else (float(at_f[0]), float(at_x[0]))
    second_betas = (float(at_x[2]), float(at_f[2])) if b == 0.0 else (float(at_f[2]), float(at_x[2]))
    return TracedMitre(edge, points[-1], (first, second), (first_betas, second_betas), (int(a), int(b)))


def _feet_apart(third: TopoDS_Edge, first, second) -> float:
    """How far apart the two blends' contact curves reach the third edge: each blend's
    linkage nearest that edge (the one on the face beside it) meets it at a point."""
    feet = []
    for blend in (first, second):
        nearest = min((BRepExtrema_DistShapeShape(linkage, third) for linkage in (blend.linkage_p, blend.linkage_q)),
                      key=lambda found: found.Value())
        feet.append(np.array(nearest.PointOnShape1(1).Coord()))
    return float(np.linalg.norm(feet[0] - feet[1]))


def _check_crease(edge: TopoDS_Edge, first, second, what: str) -> None:
    """Raise CornerError where two surfaces cross along ``edge`` at less than the
    continuity check's tangent angle at its parameter midpoint (a mitre at a corner
    whose faces are nearly flush): that check would take the crease for a tangent edge
    and hold it to 1e-6 rad along its length, and refuse the whole fillet after it."""
    t0, t1 = BRep_Tool.Range_s(edge)
    t = 0.5 * (t0 + t1)
    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    normals = []
    for surface in (first, second):
        pcurve = BRep_Tool.CurveOnSurface_s(edge, surface, TopLoc_Location(), 0.0, 0.0)
        if pcurve is not None:
            uv = pcurve.Value(t)
            u, v = uv.X(), uv.Y()
        else:
            projection = GeomAPI_ProjectPointOnSurf(curve.Value(t), surface)
            if projection.NbPoints() < 1:
                return
            u, v = projection.LowerDistanceParameters()
        _, du, dv = _Evaluator(surface)(u, v)
        normals.append(np.cross(du, dv))
    cosine = abs(float(normals[0] @ normals[1])) / float(np.linalg.norm(normals[0]) * np.linalg.norm(normals[1]))
    angle = math.acos(min(1.0, cosine))
    if angle < DEFAULT_TANGENT_ANGLE:
        raise CornerError(f"{what} at only {math.degrees(angle):.3g}° in the middle (the corner's faces are nearly "
                          f"flush there): the continuity check cannot tell a crease that shallow from a tangent "
                          f"edge (below {math.degrees(DEFAULT_TANGENT_ANGLE):.3g}°): such a corner is not "
                          f"supported yet")


class Setback:
    """A mitre at a corner whose two radii differ (:func:`_setback_mitre`): the corner's
    ``vertex`` and ``third`` edge; the blend that reaches that edge nearer the vertex
    (``short``, an index) and the other (``long``); the traced ``mitre`` across the short
    one; the long one's ``cut`` by the short one's other face (whose surface is
    ``face_surface``), from the mitre's end to the long one's far side; and that side's
    ``foot`` on the third edge."""

    __slots__ = ("vertex", "third", "short", "long", "mitre", "cut", "foot", "face_surface")

    def __init__(self, vertex: TopoDS_Vertex, third: TopoDS_Edge, short: int, long: int, mitre: TracedMitre,
                 cut: TopoDS_Edge, foot: np.ndarray, face_surface) -> None:
        self.vertex, self.third, self.short, self.long = vertex, third, short, long
        self.mitre, self.cut, self.foot, self.face_surface = mitre, cut, foot, face_surface


def _setback_mitre(solid: TopoDS_Shape, blends: Sequence, pair: Tuple[int, int], edges: Tuple[TopoDS_Edge, TopoDS_Edge],
                   vertex: TopoDS_Vertex, third: TopoDS_Edge, limit: float) -> Optional[Setback]:
    """Two blends meeting at a corner whose contact curves on the two other faces reach
    the third edge apart (a law of θ where the faces' angles differ, or two radii).

    The one that reaches it nearer the vertex (the short one) ends at the mitre, which
    runs across it from the shared face to its contact curve on its other face F: there
    that curve crosses the long blend, inside it.  The long blend ends at the mitre as
    far as that point and then at its cut by F, down to its own far side, whose contact
    curve meets the third edge there (the foot).  F keeps what lies beyond the short
    blend's contact curve and the long one's cut; the third edge is shortened to the
    foot.  OCCT's fillet of two box edges of different radii at a corner is made so.
    None where neither blend's far contact curve crosses the other inside it, or the
    cut does not run from the mitre's end to the third edge."""
    point = np.array(BRep_Tool.Pnt_s(vertex).Coord())
    shared = [f for f in T.faces_of_edge(solid, edges[0]) if any(f.IsSame(g) for g in T.faces_of_edge(solid, edges[1]))]
    for k in (0, 1):
        short, long = pair[k], pair[1 - k]
        traced = _traced_mitre(blends[short].surface, blends[long].surface, point, limit, setback=True)
        if traced is None:
            continue
        face = next(f for f in T.faces_of_edge(solid, edges[k]) if not f.IsSame(shared[0]))
        end = T.point_vertex(traced.end)
        cuts = [e for e in _cut_edges(blends[long], face, solid) if T.distance(e, end) <= limit]
        if len(cuts) != 1:
            return None
        cut = _cut_part(cuts[0], blends[long].surface, traced, limit)
        if cut is None:
            return None
        edge, foot, beta_foot = cut
        if T.distance(third, T.point_vertex(foot)) > limit:
            return None
        # the long blend's end β on its far side is the foot's (the mitre ends inside it)
        far = 1 - traced.touching[1]
        long_betas = list(traced.betas[1])
        long_betas[far] = beta_foot
        traced.betas = (traced.betas[0], tuple(long_betas))
        return Setback(vertex, third, short, long, traced, edge, foot, BRep_Tool.Surface_s(face))
    return None


def _cut_part(cut: TopoDS_Edge, surface, traced: TracedMitre, limit: float
              ) -> Optional[Tuple[TopoDS_Edge, np.ndarray, float]]:
    """The part of the long blend's cut ``cut`` from the setback mitre's end to the long
    blend's far side (α = 1 − the side the mitre starts from), starting at the mitre
    edge's own end vertex, with the cut's pcurve on the blend; its far end point and
    the blend's β there."""
    curve = BRep_Tool.Curve_s(cut, 0.0, 0.0)
    location = TopLoc_Location()
    pcurve = BRep_Tool.CurveOnSurface_s(cut, surface, location, 0.0, 0.0)
    if curve is None or pcurve is None:
        return None
    t0, t1 = BRep_Tool.Range_s(cut)
    projection = GeomAPI_ProjectPointOnCurve(gp_Pnt(*traced.end.tolist()), curve, t0, t1)
    if projection.NbPoints() < 1 or projection.LowerDistance() > limit:
        return None
    t_end = float(projection.LowerDistanceParameter())
    far_side = 1.0 - traced.touching[1]
    t_far = min((t0, t1), key=lambda t: abs(pcurve.Value(t).X() - far_side))
    if abs(pcurve.Value(t_far).X() - far_side) > 1e-9 or abs(t_far - t_end) <= 1e-9 * max(1.0, abs(t1 - t0)):
        return None
    at_mitre = TopExp.LastVertex_s(traced.edge, True)
    foot = np.array(curve.Value(t_far).Coord())
    at_foot = T.point_vertex(foot)
    tolerance = max(BRep_Tool.Tolerance_s(cut), float(projection.LowerDistance()) * 2.0)
    builder = BRep_Builder()
    builder.UpdateVertex(at_mitre, max(BRep_Tool.Tolerance_s(at_mitre), tolerance))
    builder.UpdateVertex(at_foot, tolerance)
    maker = (BRepBuilderAPI_MakeEdge(curve, at_mitre, at_foot, t_end, t_far) if t_end < t_far else
             BRepBuilderAPI_MakeEdge(curve, at_foot, at_mitre, t_far, t_end))
    if not maker.IsDone():
        return None
    edge = maker.Edge()
    builder.UpdateEdge(edge, tolerance)
    builder.UpdateEdge(edge, pcurve, surface, TopLoc_Location(), tolerance)
    return edge, foot, float(pcurve.Value(t_far).Y())


def insert_mitred_blends(shape: TopoDS_Shape, chain: Sequence[TopoDS_Edge], blends: Sequence, owners: Sequence[int],
                         inside_points: Sequence[np.ndarray], mitres: Sequence[Junction], tol: float = 1e-6,
                         where: str = "", in_place_only: bool = False) -> Tuple[TopoDS_Shape, float]:
    """Put blends that meet in mitres into the solid: the new solid and its volume less
    the old one's.

    ``chain``: the edges the blends replace, ``owners[i]`` the blend of ``chain[i]``
    (:class:`cq_vrfillet.topology.BlendFace`, each untrimmed past its edge's ends);
    ``mitres``: where two of them meet in a mitre, or three on a corner's sphere
    (:func:`_sphere_corner`, whose sphere piece joins the new faces).  The chain's other
    ends are cut by their end faces as an open chain's are
    (:func:`cq_vrfillet.topology.insert_blend_chain`), where the end face covers the
    corner between the vertex and the cut; an end face that does not (a cap would be
    needed beside a mitre) raises CornerError.

    The blends go in with the faces around them rebuilt in place
    (:func:`cq_vrfillet.in_place.insert_in_place`, the mitres and corners as joins) where
    every mitre was traced and every sphere made with its arcs' pcurves; else, or where
    that declines, by the General Fuse of the faces the linkage curves and end cuts
    reach, each blend bounded by its cuts (:func:`_bounded_blend`), and sewing.  The
    volume change is the new faces' shares less the reached faces'."""
    cuts: List[List[List[TopoDS_Edge]]] = [[] for _ in blends]  # each blend's cut curves, end by end
    patches: List[TopoDS_Face] = []  # the corners' spheres
    exact_arcs = True  # every sphere's arcs with their pcurves on it (else the split's, sharpened)
    mitred = []  # each mitre as (vertex, first blend, second blend, its TracedMitre or None)
    setbacks: List[Setback] = []  # the mitres set back (their contact curves reach the third edge apart)
    spheres: List[SphereCorner] = []
    for mitre in mitres:
        if len(mitre.blends) >= 3:
            corner = _sphere_corner(shape, blends, mitre, tol, where)
            exact_arcs = exact_arcs and corner.exact
            for k in mitre.blends:
                cuts[k].append([corner.arcs[k]])
            patches.append(corner.patch)
            spheres.append(corner)
            continue
        edges, traced, setback = _mitre_edges(shape, blends, chain, owners, mitre, tol, where)
        if setback is None:
            mitred.append((mitre.vertex, mitre.first, mitre.second, traced))
            cuts[mitre.first].append(edges)
            cuts[mitre.second].append(edges)
        else:  # traced across the short blend (that one first), which ends at the mitre; the long
            # one ends at the mitre and its cut on from there
            mitred.append((mitre.vertex, setback.short, setback.long, setback.mitre))
            cuts[setback.short].append(edges)
            cuts[setback.long].append(edges + [setback.cut])
            setbacks.append(setback)
    tools: List[TopoDS_Shape] = []
    for blend in blends:
        tools += [blend.linkage_p, blend.linkage_q]
    tools += [setback.cut for setback in setbacks]
    corners = []  # an open end's vertex and cut: the end face's corner between them goes
    ends = []
    uncovered = []  # the ends whose end face does not cover the corner: a cap fills it, in place only
    end_sides: dict = {}  # there, by vertex key: the cap's sides across a base face, if any
    at_ends = [(vertex, T.chain_end(shape, chain, vertex)) for vertex in T.chain_end_vertices(chain)]
    for vertex, (k, own, _) in at_ends:
        end = T.open_end(shape, at_ends, vertex, owners[k], blends[owners[k]], tol, where)
        ends.append(end)
        if not end.covered:
            uncovered.append(vertex)
            end_sides[hash(vertex)] = T._missing_cap_sides(shape, end.face, vertex, list(end.cut), own, tol, where)
        tools += end.cut
        cuts[owners[k]].append(list(end.cut))
        corners.append((vertex, end.cut))
    if T.IN_PLACE and exact_arcs and all(traced is not None for *_, traced in mitred) and \
            all(len(cut) == 1 for _, cut in corners):
        made = in_place.insert_in_place(shape, chain, blends, owners, np.asarray(inside_points[0], dtype=float), tol,
                                        ends, end_sides, points=inside_points, mitres=mitred, corners=spheres,
                                        setbacks=setbacks)
        if made is not None:
            log.debug("%s: %d blends in %d mitres put in place", where, len(blends), len(mitres))
            return made
    if uncovered:
        point = np.round(BRep_Tool.Pnt_s(uncovered[0]).Coord(), 6).tolist()
        raise CornerError(f"{where}: the end face at {point} does not cover the blend's corner there, and a cap "
                          f"beside a mitre could not be put in with the faces around it rebuilt (no other way is "
                          f"supported yet); fillet the edges in separate calls")
    if in_place_only:
        raise CornerError(f"{where}: the blends of a chain across faces that ends in a mitre could not be put in "
                          f"with the faces around them rebuilt, and no other way is supported yet; fillet the "
                          f"chain and the edges it meets in separate calls")
    reached, untouched = T._reached(shape, tools, tol)
    T._give_linkage_pcurves(blends, tools, reached, tol)
    T._give_pcurves(reached, tools, tol)
    T._give_planar_pcurves(reached, tools)
    splitter = T._splitter(compound(reached), tools, tol * 0.1)
    split = splitter.Shape()
    # the split's history tells the pieces that go: a strip holds (a piece of) a chain
    # edge, an end face's corner its end vertex and (a piece of) the cut there
    strip_owner = {hash(image): owners[i] for i, edge in enumerate(chain) for image in T._pieces(splitter, edge)}
    corner_keys = [({hash(v) for v in T._pieces(splitter, vertex)},
                    {hash(image) for edge in cut for image in T._pieces(splitter, edge)}) for vertex, cut in corners]
    # at a setback the third edge goes from the vertex to the foot, and with it the
    # pieces of the short blend's other face beside it (beyond its contact curve and the
    # long blend's cut)
    setback_keys = set()
    for setback in setbacks:
        origin = np.array(BRep_Tool.Pnt_s(setback.vertex).Coord())
        reach = float(np.linalg.norm(setback.foot - origin))
        for image in T._pieces(splitter, setback.third):
            middle = np.array(BRep_Tool.Pnt_s(T._edge_midpoint(TopoDS.Edge_s(image))).Coord())
            if np.linalg.norm(middle - origin) < reach:
                setback_keys.add(hash(image))
    partners = {k: {k} for k in range(len(blends))}  # a blend, and those it meets in mitres
    for mitre in mitres:
        for k in mitre.blends:
            partners[k].update(mitre.blends)
    linkage_boxes = T._linkage_boxes(blends)
    kept = list(untouched)
    for face in subshapes(split, TopAbs_FACE):
        edge_keys = {hash(edge) for edge in subshapes(face, TopAbs_EDGE)}
        vertex_keys = {hash(v) for v in subshapes(face, TopAbs_VERTEX)}
        strip_of = {strip_owner[key] for key in edge_keys if key in strip_owner}
        if strip_of:  # a strip that held a chain edge goes: no other blend's linkage but a mitre partner's on it
            T._check_apart(face, min(strip_of), blends, tol, where, linkage_boxes,
                           allowed=set().union(*(partners[k] for k in strip_of)))
        elif not any(ck & edge_keys and vk & vertex_keys for vk, ck in corner_keys) and \
                not setback_keys & edge_keys:  # (an end face's corner goes, and a setback's)
            kept.append(face)
    for blend, inside_point, blend_cuts in zip(blends, inside_points, cuts):
        bounded = _bounded_blend(blend, blend_cuts)
        if bounded is None:  # split by its cut curves
            pieces = subshapes(T._split(blend.face, [e for cut in blend_cuts for e in cut], tol * 0.1), TopAbs_FACE)
            inside = T.point_vertex(inside_point)
            bounded = min(pieces, key=lambda f: T.distance(f, inside))
        kept.append(bounded)
    kept += patches
    before, kept = T._copied_together(shape, kept)  # sewing changes what it touches in place
    untouched_map = TopTools_IndexedMapOfShape()
    for face in kept[:len(untouched)]:
        untouched_map.Add(face)

    def changed_faces(solid: TopoDS_Shape) -> List[TopoDS_Face]:
        return [f for f in subshapes(solid, TopAbs_FACE) if not untouched_map.Contains(f)]

    def blends_in(changed: Sequence[TopoDS_Face]) -> List:
        return [T._blend_face(changed, T.point_vertex(point), tol, blend.surface)
                for blend, point in zip(blends, inside_points)]

    def sharpen(solid: TopoDS_Shape) -> None:  # the blends' pcurves on their base faces, before the check
        changed = changed_faces(solid)
        faces = [face for face in blends_in(changed) if face is not None]
        # a mitre lies between two blends, on each by its traced (or the intersection's)
        # pcurve, and a sphere's arc made by _sphere_patch has its pcurve on the sphere:
        # no base face's
        spheres = [f for f in changed if isinstance(BRep_Tool.Surface_s(f), Geom_SphericalSurface)]
        between = faces + (spheres if exact_arcs else [])
        joins = [edge for face in faces for edge in subshapes(face, TopAbs_EDGE)
                 if sum(1 for other in between if any(edge.IsSame(e) for e in subshapes(other, TopAbs_EDGE))) > 1]
        for face in faces:
            T.sharpen_pcurves(solid, face, joins=joins)

    solid = T._sew_solid(kept, tol, where, len(subshapes(before, TopAbs_SHELL)), unify=False, before=before,
                         untouched=len(untouched), finish=sharpen)
    log.debug("%s: %d blends in %d mitres put in", where, len(blends), len(mitres))
    # the change: the new faces' shares (the blends', each about its own point, the
    # spheres' and the kept pieces' of the split faces) less the reached faces'.  (The
    # dropped pieces' shares instead of the reached and kept faces' assume the split's
    # pieces tile their faces: on a pentagonal prism's top they do to 1.1e-8 of the
    # share, and the change was 1.8e-8 off the solids' difference.)
    near = np.asarray(inside_points[0], dtype=float)
    changed = changed_faces(solid)
    blend_faces = blends_in(changed)
    if all(face is not None for face in blend_faces):
        blend_set = TopTools_IndexedMapOfShape()
        for face in blend_faces:
            blend_set.Add(face)
        others = [face for face in changed if not blend_set.Contains(face)]
        blends_share = T._share(blend_faces, near, inside_points)
        others_share, reached_share = T._share(others, near), T._share(reached, near)
        if blends_share is not None and others_share is not None and reached_share is not None:
            return solid, blends_share + others_share - reached_share
    return solid, volume(solid) - volume(shape)


def _bounded_blend(blend, cuts: Sequence[Sequence[TopoDS_Edge]]) -> Optional[TopoDS_Face]:
    """The blend face between its two cut curves, each one edge across it whose pcurve on
    the blend runs from one side to the other (a mitre, a sphere corner's arc, an end
    face's cut): the sides are its linkage curves between the cuts' ends, through the
    cuts' own vertices (:func:`cq_vrfillet.topology.bounded_blend_face`).  None for
    other cuts (the caller splits the blend by them)."""
    if len(cuts) != 2 or any(len(cut) != 1 for cut in cuts):
        return None
    surface = blend.surface
    ends = []
    for (edge,) in cuts:
        location = TopLoc_Location()
        pcurve, t0, t1 = BRep_Tool.CurveOnSurface_s(edge, surface, location, 0.0, 0.0), *BRep_Tool.Range_s(edge)
        if pcurve is None:
            return None
        first, last = pcurve.Value(t0), pcurve.Value(t1)
        if abs(first.X()) > 1e-9 and abs(first.X() - 1.0) > 1e-9 or abs(first.X() + last.X() - 1.0) > 1e-9:
            return None  # not across: from α = 0 to 1 or back
        from_p = abs(first.X()) <= 1e-9
        vertices = (TopExp.FirstVertex_s(edge, True), TopExp.LastVertex_s(edge, True))
        at_p, at_q = (first, last) if from_p else (last, first)
        v_p, v_q = vertices if from_p else vertices[::-1]
        ends.append(((at_p.Y(), v_p), (at_q.Y(), v_q), edge, from_p))
    low, high = sorted(ends, key=lambda end: end[0][0])
    sides = []
    for linkage, k in ((blend.linkage_p, 0), (blend.linkage_q, 1)):
        (beta_low, vertex_low), (beta_high, vertex_high) = low[k], high[k]
        if not beta_low < beta_high:
            return None
        maker = BRepBuilderAPI_MakeEdge(BRep_Tool.Curve_s(linkage, 0.0, 0.0), vertex_low, vertex_high, beta_low,
                                        beta_high)
        if not maker.IsDone():
            return None
        sides.append([maker.Edge()])
    return T.bounded_blend_face(surface, sides, [(low[2], low[3]), (high[2], high[3])])


def _sphere_corner(solid: TopoDS_Shape, blends: Sequence, corner: Junction, tol: float, where: str
                   ) -> SphereCorner:
    """Three blends ending at a corner of three faces on the ball that touches all three:
    each blend's cross section through that ball's centre (an iso-line of its surface,
    its pcurve exact), and the piece of the sphere the three arcs bound.

    The ball's centre S lies r inside each plane at a convex corner (the planes' normals
    n_i point out of the solid: n_i · S = n_i · p_i − r), r outside at a concave one (a
    pocket's floor: + r); each blend's section there is the one whose two ends lie r
    from S.  The three radii must be one (any law on a box's edges, all at
    90°): where they differ, or a section does not lie on that sphere, a corner patch of
    another kind would be needed and CornerError says so."""
    point = np.round(BRep_Tool.Pnt_s(corner.vertex).Coord(), 6).tolist()
    corner_point = np.array(BRep_Tool.Pnt_s(corner.vertex).Coord())
    surfaces = [from_face(face) for face in T.faces_at_vertex(solid, corner.vertex)]
    feet = [surface.project(corner_point).uv for surface in surfaces]
    # the faces' tangent planes at the vertex (the planes themselves at a box's corner)
    normals = [surface.normal(uv) for surface, uv in zip(surfaces, feet)]
    offsets = [float(n @ surface.value(uv)) for n, surface, uv in zip(normals, surfaces, feet)]
    middles = [_middle_section(blends[k].surface) for k in corner.blends]
    arcs_radius = [radius for _, radius in middles]
    if max(arcs_radius) - min(arcs_radius) > max(10.0 * tol, 1e-6) * max(1.0, max(arcs_radius)):
        raise CornerError(f"{where}: the three blends at the vertex at {point} have radii "
                          f"{', '.join(f'{r:.6g}' for r in arcs_radius)} there; one sphere cannot end them (a corner "
                          f"patch of another kind would be needed, not supported yet)")
    radius = float(np.mean(arcs_radius))
    # a convex corner's ball is inside the solid (the section's centre r inside the
    # planes the blend touches), a concave one's (a pocket's floor) outside
    middle = middles[0][0]
    heights = []
    for surface in surfaces:
        uv = surface.project(middle).uv
        heights.append(float(surface.normal(uv) @ (middle - surface.value(uv))))
    heights = np.array(heights)
    side = 1.0 if heights[np.argmin(np.abs(np.abs(heights) - radius))] > 0.0 else -1.0
    start = np.linalg.lstsq(np.array(normals), np.array(offsets) + side * radius, rcond=None)[0]
    centre = _ball_touching(surfaces, feet, start, side * radius)
    if centre is None:
        raise CornerError(f"{where}: no ball of radius {radius:.6g} touches the {len(surfaces)} faces at the vertex "
                          f"at {point}; a corner patch of another kind would be needed (not supported yet)")
    sections = [(blends[k].surface, _section_through(blends[k].surface, centre)) for k in corner.blends]
    # the sphere through the arcs (least squares, from the planes' ball): its centre within
    # the fits' error of S, so that the arcs lie on it to that error
    samples = np.array([surface.Value(alpha, beta).Coord() for surface, beta in sections
                        for alpha in np.linspace(0.0, 1.0, 9)])
    for _ in range(5):
        offsets_ = samples - centre
        lengths = np.linalg.norm(offsets_, axis=1)
        step, *_ = np.linalg.lstsq(-offsets_ / lengths[:, None], radius - lengths, rcond=None)
        centre = centre - step
    miss = float(np.abs(np.linalg.norm(samples - centre, axis=1) - radius).max())
    if miss > max(10.0 * tol, 1e-6) * max(1.0, radius):
        raise CornerError(f"{where}: the blends' sections at the vertex at {point} do not lie on one sphere "
                          f"({miss:.3g} off); a corner patch of another kind would be needed (not supported yet)")
    away = corner_point - centre
    away /= np.linalg.norm(away)
    # the sphere's seam and poles turned away from the patch: its X axis from the corner
    # through the centre, its axis across
    across = np.cross(away, normals[0])
    if np.linalg.norm(across) < 1e-6:
        across = np.cross(away, normals[1])
    across /= np.linalg.norm(across)
    frame = gp_Ax2(gp_Pnt(*centre.tolist()), gp_Dir(*across.tolist()), gp_Dir(*(-away).tolist()))
    betas = {k: (beta, beta) for k, (_, beta) in zip(corner.blends, sections)}
    made = _sphere_patch(sections, Geom_SphericalSurface(gp_Ax3(frame), radius), centre, radius)
    if made is not None:
        arcs, patch, shared = made
        meets = [((corner.blends[k], j), (corner.blends[m], i), vertex) for (k, j), (m, i), vertex in shared]
        return SphereCorner(corner.vertex, corner.blends, dict(zip(corner.blends, arcs)), betas, patch, True, meets)
    builder = BRep_Builder()
    arcs = []
    for surface, beta in sections:
        arc = BRepBuilderAPI_MakeEdge(surface.VIso(beta), 0.0, 1.0).Edge()
        builder.UpdateEdge(arc, Geom2d_Line(gp_Pnt2d(0.0, beta), gp_Dir2d(1.0, 0.0)), surface, TopLoc_Location(), 1e-7)
        arcs.append(arc)
    sphere = BRepPrimAPI_MakeSphere(frame, radius).Shape()
    pieces = subshapes(T._split(subshapes(sphere, TopAbs_FACE)[0], arcs, tol * 0.1), TopAbs_FACE)
    towards = T.point_vertex(centre + radius * away)
    return SphereCorner(corner.vertex, corner.blends, dict(zip(corner.blends, arcs)), betas,
                        min(pieces, key=lambda face: T.distance(face, towards)), False)


def _ball_touching(surfaces: Sequence, feet: Sequence[np.ndarray], start: np.ndarray, height: float
                   ) -> Optional[np.ndarray]:
    """The centre of the ball whose distance from each surface along its normal is
    ``height`` (−r inside a convex corner, + r outside a concave one), by Newton from
    ``start`` (the answer between the faces' tangent planes at the vertex, exact between
    planes), each surface's foot projected from the last (by least squares for four
    faces); None where it does not settle or, of four, misses one by over 1e-9."""
    centre = np.array(start, dtype=float)
    feet = [np.asarray(uv, dtype=float) for uv in feet]
    scale = max(1.0, float(np.abs(centre).max()), abs(height))
    for _ in range(30):
        rows, misses = [], []
        for k, surface in enumerate(surfaces):
            feet[k] = surface.project(centre, feet[k], extend=True).uv
            normal = surface.normal(feet[k])
            rows.append(normal)
            misses.append(float(normal @ (centre - surface.value(feet[k]))) - height)
        try:
            step = np.linalg.lstsq(np.array(rows), np.array(misses), rcond=None)[0]
        except np.linalg.LinAlgError:
            return None
        centre = centre - step
        if float(np.abs(step).max()) <= 1e-14 * scale:
            break
    else:
        if float(np.abs(step).max()) > 1e-10 * scale:
            return None
    # four faces: the ball must touch each (least squares settles where none touches all)
    worst = max(abs(float(surface.normal(uv) @ (centre - surface.value(uv))) - height)
                for surface, uv in ((s, s.project(centre, f, extend=True).uv) for s, f in zip(surfaces, feet)))
    return centre if worst <= 1e-9 * scale else None


def _sphere_patch(sections: Sequence[Tuple], sphere: "Geom_SphericalSurface", centre: np.ndarray, radius: float,
                  samples: int = 21, degree: int = 7, target: float = 1e-9, max_samples: int = 161
                  ) -> Optional[Tuple[List[TopoDS_Edge], TopoDS_Face, List[Tuple]]]:
    """The sphere's piece bounded by the blends' cross sections (blend surface, β) at a
    corner (three, or four), and the arcs as edges: each with its exact pcurve on its
    blend (the line β) and on the sphere the interpolation of its points' radial feet in
    (u, v), at Chebyshev–Lobatto values of α, doubling until within ``target`` of the feet halfway
    (the 1e-9 the base faces' pcurves are held to, ``pcurves.PCURVE_TARGET``: 21 samples
    meet it on a box's and a pentagonal prism's corners, where 13 needed 25 for 1e-10);
    the arcs' ends meeting on a face share one vertex.  The edges' tolerance covers the
    arcs' distance from the sphere (at least 1e-7).  Returns the arcs, the piece, and at
    each shared vertex the two arcs' ends ((arc, 0 or 1 for α), twice) and the vertex;
    None where the arcs do not close one loop (the caller splits the whole sphere by
    them)."""
    target *= max(1.0, radius)  # the interpolation's error scales with the part, its samples do not
    frame = sphere.Position()
    axes = np.array([frame.XDirection().Coord(), frame.YDirection().Coord(), frame.Direction().Coord()])
    curves = [surface.VIso(beta) for surface, beta in sections]
    ends = [[np.array(curve.Value(alpha).Coord()) for alpha in (0.0, 1.0)] for curve in curves]
    # each arc's end and the end of another arc it meets: one vertex
    vertex_of: dict = {}
    builder = BRep_Builder()
    count = len(sections)
    for k in range(count):
        for j in range(2):
            if (k, j) in vertex_of:
                continue
            gap, other = min((float(np.linalg.norm(ends[k][j] - ends[m][i])), (m, i))
                             for m in range(count) if m != k for i in range(2))
            if other in vertex_of or gap > 1e-6 * max(1.0, radius):
                return None
            vertex = T.point_vertex(0.5 * (ends[k][j] + ends[other[0]][other[1]]))
            builder.UpdateVertex(vertex, max(gap, 1e-7))
            vertex_of[k, j] = vertex_of[other] = vertex
    arcs, loops = [], []
    for k, (curve, (surface, beta)) in enumerate(zip(curves, sections)):
        n = samples
        while True:
            alpha = 0.5 - 0.5 * np.cos(np.linspace(0.0, np.pi, n))
            points = np.array([curve.Value(float(a)).Coord() for a in alpha])
            directions = (points - centre) @ axes.T
            directions /= np.linalg.norm(directions, axis=1)[:, None]
            uv = np.column_stack([np.arctan2(directions[:, 1], directions[:, 0]) % (2.0 * math.pi),
                                  np.arcsin(np.clip(directions[:, 2], -1.0, 1.0))])
            spline = make_interp_spline(alpha, uv, k=degree)
            halfway = 0.5 * (alpha[:-1] + alpha[1:])
            feet = np.array([curve.Value(float(a)).Coord() for a in halfway]) - centre
            feet = centre + radius * feet / np.linalg.norm(feet, axis=1)[:, None]
            on_sphere = np.array([sphere.Value(u, v).Coord() for u, v in spline(halfway).tolist()])
            deviation = float(np.linalg.norm(on_sphere - feet, axis=1).max())
            if deviation <= target:
                break
            if 2 * n - 1 > max_samples:
                return None
            n = 2 * n - 1
        off = float(np.abs(np.linalg.norm(points - centre, axis=1) - radius).max())
        tolerance = max(2.0 * (off + deviation), 1e-7)
        maker = BRepBuilderAPI_MakeEdge(curve, vertex_of[k, 0], vertex_of[k, 1], 0.0, 1.0)
        if not maker.IsDone():
            return None
        arc = maker.Edge()
        builder.UpdateEdge(arc, tolerance)
        builder.UpdateEdge(arc, Geom2d_Line(gp_Pnt2d(0.0, beta), gp_Dir2d(1.0, 0.0)), surface, TopLoc_Location(),
                           tolerance)
        builder.UpdateEdge(arc, geom2d_curve(spline.t, spline.c, degree, False), sphere, TopLoc_Location(),
                           tolerance)
        arcs.append(arc)
        loops.append(spline(np.linspace(0.0, 1.0, 17)))
    # the loop: each arc from the vertex the one before ends at; counter-clockwise in (u, v)
    order, forward = [0], [True]
    while len(order) < count:
        k, last = order[-1], vertex_of[order[-1], 1 if forward[-1] else 0]
        found = next(((m, j) for m in range(count) if m not in order for j in range(2)
                      if vertex_of[m, j].IsSame(last)), None)
        if found is None:
            return None
        m, j = found
        order.append(m)
        forward.append(j == 0)
    if not vertex_of[order[-1], 1 if forward[-1] else 0].IsSame(vertex_of[order[0], 0]):
        return None
    polygon = np.vstack([loops[k] if ahead else loops[k][::-1] for k, ahead in zip(order, forward)])
    area = 0.5 * float(np.sum(polygon[:, 0] * np.roll(polygon[:, 1], -1) - np.roll(polygon[:, 0], -1) * polygon[:, 1]))
    loop = [arcs[k] if ahead else TopoDS.Edge_s(arcs[k].Reversed()) for k, ahead in zip(order, forward)]
    if area < 0.0:
        loop = [TopoDS.Edge_s(edge.Reversed()) for edge in reversed(loop)]
    wire = T.closed_wire(loop)
    if wire is None:
        return None
    face = TopoDS_Face()
    builder.MakeFace(face, sphere, TopLoc_Location(), 1e-7)
    builder.Add(face, wire)
    shared = []
    for (k, j), vertex in vertex_of.items():
        other = next(end for end, found in vertex_of.items() if end[0] != k and found.IsSame(vertex))
        if k < other[0]:
            shared.append(((k, j), other, vertex))
    return arcs, face, shared


def _middle_section(surface) -> Tuple[np.ndarray, float]:
    """The centre and radius of the circle through the ends and middle of a blend's
    cross section in the middle of its surface (its radius constant between planes)."""
    beta = 0.5 * (surface.VKnot(1) + surface.VKnot(surface.NbVKnots()))
    a, b, c = (np.array(surface.Value(alpha, beta).Coord()) for alpha in (0.0, 0.5, 1.0))
    ab, ac = b - a, c - a
    cross = np.cross(ab, ac)
    squared = float(cross @ cross)
    centre = a + (float(ac @ ac) * np.cross(cross, ab) + float(ab @ ab) * np.cross(ac, cross)) / (2.0 * squared)
    return centre, float(np.linalg.norm(ab) * np.linalg.norm(ac) * np.linalg.norm(c - b) / (2.0 * math.sqrt(squared)))


def _section_through(surface, centre: np.ndarray) -> float:
    """The β whose cross section's two ends come nearest ``centre`` (the ball's centre S).

    Each linkage curve lies on a face the ball touches, so it passes through the foot
    of S on that face, its point nearest S (|B(α, β) − S| ≥ r along it, equal there):
    β is the root of g(β) = Σ (B(α, β) − S) · ∂B/∂β(α, β) over α = 0 and 1, the
    derivative of half the two squared distances, by Brent's method between the
    neighbours of the least of 33 samples.  (A golden-section search of the distances'
    miss from r found β only to the square root of the rounding: 2.6e-8 of the sphere's
    share at a pentagonal prism's corners.)"""
    v0, v1 = surface.VKnot(1), surface.VKnot(surface.NbVKnots())
    evaluate = _Evaluator(surface)

    def slope(beta: float) -> float:
        total = 0.0
        for alpha in (0.0, 1.0):
            point, _, along = evaluate(alpha, beta)
            total += float((point - centre) @ along)
        return total

    betas = np.linspace(v0, v1, 33)
    cx, cy, cz = (float(c) for c in centre)

    def squared(alpha: float, beta: float) -> float:  # |B(α, β) − S|², in floats
        x, y, z = surface.Value(alpha, beta).Coord()
        return (x - cx) ** 2 + (y - cy) ** 2 + (z - cz) ** 2

    sums = [squared(0.0, b) + squared(1.0, b) for b in betas.tolist()]
    k = int(np.argmin(sums))
    lo, hi = float(betas[max(k - 1, 0)]), float(betas[min(k + 1, len(betas) - 1)])
    if slope(lo) * slope(hi) > 0.0:
        return float(betas[k])  # no crossing there: the caller finds the sections off the sphere
    return float(brentq(slope, lo, hi, xtol=1e-15 * max(1.0, abs(v0), abs(v1)), rtol=1e-15))
