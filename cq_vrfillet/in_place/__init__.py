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

Blends that meet in a mitre at a corner of three faces (:mod:`cq_vrfillet.mitres`) are
joined the same way: on the shared face their linkage pieces share the vertex where the
linkages cross, on the two other faces the vertex where they meet on the third edge
(which is shortened to it), and the join's edge is the traced mitre, with its pcurves on
both blends; each blend meets it at its own β on each side.  A setback mitre (the two
blends' contact curves reach the third edge apart, :class:`cq_vrfillet.mitres.Setback`)
is such a join whose far sides do not meet: the short blend's ends where the mitre does,
the long blend's on the third edge (shortened to it), and the long blend's cut between
the two goes into the short blend's far face after the third edge, and ends the long
blend beside the mitre.  Three blends ending on a
corner's sphere make a join of three: on each of the corner's faces two linkage pieces
share the vertex where the ball touches it (the sphere's arcs' own), each blend ends at
its arc, and the sphere's piece is a new face.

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

The package: :func:`insert_in_place` here puts the parts together; :mod:`.plan` finds the
runs, crossings, corners, joins and caps' sides; :mod:`.pieces` makes the new edges (the
linkage pieces, the shortened edges, the joins' vertices and cross sections, the caps'
sides); :mod:`.faces` rebuilds each face with the strip the change takes from it.
"""

from __future__ import annotations

import logging
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from OCP.BRep import BRep_Tool
from OCP.Geom import Geom_Plane
from OCP.TopAbs import TopAbs_FORWARD, TopAbs_SHELL
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face, TopoDS_Shape
from OCP.TopTools import TopTools_IndexedMapOfShape

from ..adjacency import adjacency
from ..brep import compound as _compound
from ..brep import subshapes
from .. import topology as T
from ..volumes import volume
from .faces import _face_map, _rebuilt_face
from ..pcurves import circle_pcurve
from .pieces import (_Pieces, _cut_linkage, _cut_open_linkage, _give_pcurve_on, _join_edge, _join_vertices,
                     _mitre_edge, _shortened, _side_edge)
from .plan import (Side, _joins, _meeting_sides, _plan, _plan_corners, _side_of, _strips_apart)

log = logging.getLogger("cq_vrfillet")


def insert_in_place(shape: TopoDS_Shape, chain: Sequence[TopoDS_Edge], blends: Sequence, owners: Sequence[int],
                    near: np.ndarray, tol: float, ends: Sequence = (), sides: Optional[dict] = None,
                    points: Optional[Sequence[np.ndarray]] = None, mitres: Sequence = (), corners: Sequence = (),
                    setbacks: Sequence = ()) -> Optional[Tuple[TopoDS_Shape, float]]:
    """Chains replaced by their blends with the faces around them rebuilt in place (the
    module docstring); the new solid and its volume less the old one's, or None for the
    General Fuse path.  ``blends`` are :class:`topology.BlendFace`; ``owners[i]`` the blend
    of ``chain[i]``; ``near`` a point near the change (for the volume shares); ``ends``
    the open chains' ends (``topology._ChainEnd``), each cut by one curve.  Each blend
    has two ends, of those and of joins with the blends beside it (a chain across faces),
    or none and its own seam (a closed chain of one blend).  ``sides``: by end vertex key,
    the cap's sides across a base face where the end face stops short of the blend (a
    rib's toe: ``topology._missing_cap_sides``), each joining the vertex to the linkage's
    end there.  ``points``: a point of each blend (its inside point), about which its
    share of the volume change is taken (``near`` for all when not given).  ``mitres``:
    where two blends meet in a mitre (:mod:`cq_vrfillet.mitres`), as (vertex, first
    blend, second blend, :class:`cq_vrfillet.mitres.TracedMitre`): a join whose edge is
    the traced mitre, its sides meeting as it says.  ``corners``: where three blends end
    on a sphere (:class:`cq_vrfillet.mitres.SphereCorner`): a join of three whose edges
    are the sphere's arcs, through their own vertices, the sphere's piece a new face.
    ``setbacks``: the mitres among ``mitres`` whose radii differ
    (:class:`cq_vrfillet.mitres.Setback`): the short blend's far side ends at the
    mitre's end, the long one's on the third edge (shortened to it), and the long
    blend's cut goes between the two, in the short one's far face and at the long
    one's end beside the mitre."""
    table = adjacency(shape)
    # at a setback: the short blend's far side, its β at the mitre's end, the setback
    set_back = {}
    for setback in setbacks:
        far = 1 - setback.mitre.touching[0]
        set_back[hash(setback.vertex)] = ((setback.short, far), setback.mitre.betas[0][far], setback)
    # an open chain's ends: where its cut curve crosses the blend's two sides, by vertex
    # (the end, its cut's β on P and Q, the cut, whether it runs from P, the cap's sides there)
    end_at: Dict[int, Tuple[object, Tuple[float, float], TopoDS_Edge, bool, List[TopoDS_Edge]]] = {}
    for end in ends:
        crossing = T._crossing(blends[end.blend].surface, end.cut)
        if crossing is None:
            return None
        beta_p, beta_q, cut, forward = crossing
        end_at[hash(end.vertex)] = (end, (beta_p, beta_q), cut, forward, list((sides or {}).get(hash(end.vertex), ())))
    joins = _joins(chain, owners, blends, mitres, corners)
    if joins is None:
        return None
    join_at = {key: dict(pair) for key, pair in joins.items()}  # a join's vertex key: {blend: its end's β on P, Q}
    meets = _meeting_sides(joins, mitres, corners, set_back)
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
    if not _strips_apart(chain, owners, blends, sides_of, tol, joins, faces, end_at):
        return None
    if any((end.blend, side) in sides_of.get(hash(end.face), ()) for end in ends for side in (0, 1)):
        return None  # an end face that is also a base face of its own blend
    base = list(faces.values())
    # a ring's linkage on the faces it runs on: the circle it is, if each takes its pcurve
    circled: Dict[Side, Dict[int, object]] = {}
    for b, blend in enumerate(blends):
        for side, circle in enumerate(blend.circles):
            if circle is not None:
                on = [faces[key] for key, found in sides_of.items() if (b, side) in found]
                span = (blend.circle_scale * blend.surface.VKnot(1),
                        blend.circle_scale * blend.surface.VKnot(blend.surface.NbVKnots()))
                made = {hash(face): circle_pcurve(face, circle, span=span) for face in on}
                if on and all(pcurve is not None for pcurve in made.values()):
                    circled[(b, side)] = made
    # the other linkages' pcurves on the base faces, from which their pieces take theirs
    T._give_linkage_pcurves(blends, [edge for blend in blends for edge in (blend.linkage_p, blend.linkage_q)],
                            base, tol)
    tools = [edge for b, blend in enumerate(blends) for side, edge in enumerate((blend.linkage_p, blend.linkage_q))
             if (b, side) not in circled]
    T._give_pcurves(base, tools, tol)
    T._give_planar_pcurves(base, tools)

    inserts: Dict[Tuple[int, int], tuple] = {}  # (edge key, vertex key): a cap's side to put in there
    planned = _plan(base, owner_of, sides_of, blends, end_at, join_at, tol, inserts, set_back)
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
    given = {(hash(corner.vertex), side): vertex for corner in corners for side, _, vertex in corner.meets}
    shared = _join_vertices(joins, meets, blends, shorten, tol, given)  # (blend, side): {β: the vertex it shares there}
    if shared is None:
        return None
    for b, blend in enumerate(blends):
        for side in (0, 1):
            on_planes = all(isinstance(BRep_Tool.Surface_s(faces[key]), Geom_Plane)
                            for key, found in sides_of.items() if (b, side) in found)
            mine = breaks.get((b, side), [])
            made = (_cut_linkage(blend, side, mine, tol, circled.get((b, side))) if not ended[b] else
                    _cut_open_linkage(blend, side, mine, tol, on_planes, shared.get((b, side), {}),
                                      circled.get((b, side))))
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
    # the same for a setback's cut, from the foot: the face it goes into (the short blend's far one), the edge
    setback_edges: Dict[Tuple[int, int], Tuple[int, TopoDS_Edge]] = {}
    setback_cuts: Dict[int, Tuple[int, TopoDS_Edge]] = {}  # by vertex key: the long blend, its cut there
    for (edge_key, vertex_key), (side, beta, template) in inserts.items():
        if vertex_key in set_back:
            setback = set_back[vertex_key][2]
            far = 1 - setback.mitre.touching[1]
            made = _side_edge(setback.cut, pieces[(setback.long, far)].vertex_at(setback.mitre.betas[1][far]),
                              pieces[side].vertex_at(beta), tol)
            if made is None or not _give_pcurve_on(made, setback.cut, blends[setback.long].face):
                return None
            into = next((key for key, found in sides_of.items() if side in found), None)
            if into is None:
                return None
            setback_edges[(edge_key, vertex_key)] = (into, made)
            setback_cuts[vertex_key] = (setback.long, made)
            continue
        end = end_at[vertex_key][0]
        made = _side_edge(template, TopoDS.Vertex_s(end.vertex.Oriented(TopAbs_FORWARD)),
                          pieces[side].vertex_at(beta), tol)
        if made is None:
            return None
        side_edges[(edge_key, vertex_key)] = made
    # a cap's side across a curved base face (a half boss's cylinder, up from the plate's
    # top to the blend) needs its pcurve there, as the linkages got theirs
    T._give_pcurves(base, list(side_edges.values()) + [edge for _, edge in setback_edges.values()], tol)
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
        rebuilt = _rebuilt_face(face, wires, pieces, shortened, cut_off, side_edges,
                                {key: edge for key, (into, edge) in setback_edges.items() if into == hash(face)})
        if rebuilt is None:
            return None
        new_faces.append((face, rebuilt[0]))
        strips.append(rebuilt[1])
    made = _bounded_blends(blends, pieces, ends, end_at, arcs_of, joins, join_at, ended, tol,
                           {hash(vertex): traced for vertex, _, _, traced in mitres},
                           {hash(corner.vertex): corner for corner in corners}, setback_cuts)
    if made is None:
        return None
    blend_faces, join_edges = made

    base_map = TopTools_IndexedMapOfShape()
    for face in base + [end.face for end in ends]:
        base_map.Add(face)
    shells = [_face_map(shell) for shell in subshapes(shape, TopAbs_SHELL)]
    settled = []
    for old, new in new_faces:
        k = next((k for k, shell in enumerate(shells) if shell.Contains(old)), -1)
        if k < 0:
            return None
        settled.append((new, k))
    patches = [corner.patch for corner in corners]
    solid = T._assembled(shape, None, blend_faces + patches, settled, removed=base_map)
    if solid is None:
        log.debug("in place: the rebuilt faces do not make a closed shell; splitting instead")
        return None
    in_solid = _face_map(solid)
    blend_faces = [TopoDS.Face_s(in_solid.FindKey(in_solid.FindIndex(face))) for face in blend_faces]
    rebuilt = [TopoDS.Face_s(in_solid.FindKey(in_solid.FindIndex(new))) for _, new in new_faces]
    patches = [TopoDS.Face_s(in_solid.FindKey(in_solid.FindIndex(patch))) for patch in patches]
    # the blends' edges lie between the new faces: their map, not the whole solid's
    around = adjacency(_compound(blend_faces + rebuilt + patches))
    for face in blend_faces:
        T.sharpen_pcurves(solid, face, joins=join_edges, around=around)
    # before's edges and vertices are as they were: every piece, shortened edge and face is
    # new, and the new faces are the blends and the rebuilt faces
    if not T.valid_where_changed(solid, shape, shells_known=True, edges_kept=True,  # through topology, where spies look
                                 new_faces=blend_faces + rebuilt + patches):
        log.debug("in place: the rebuilt faces do not make a valid solid; splitting instead")
        return None
    # the change: the blends' and spheres' shares less the strips' (the faces' other wires
    # cancel); each blend's share about its own point when far (a joint insertion's blends
    # may lie apart)
    blends_share = T._share(blend_faces, near, points)
    strips_share = T._share(strips, near)
    patches_share = T._share(patches, near) if patches else 0.0
    if blends_share is None or strips_share is None or patches_share is None:
        return solid, volume(solid) - volume(shape)
    return solid, blends_share + patches_share - strips_share


def _bounded_blends(blends, pieces: Dict[Side, "_Pieces"], ends, end_at: dict, arcs_of: dict, joins: dict,
                    join_at: dict, ended: List[int], tol: float, mitred: Optional[dict] = None,
                    cornered: Optional[dict] = None, setback_cuts: Optional[dict] = None
                    ) -> Optional[Tuple[List[TopoDS_Face], List[TopoDS_Edge]]]:
    """Each blend's face, bounded by its linkage pieces and, at each end, its cut curve or
    its edge at a join (the cross section it shares with the next blend, the traced mitre
    of ``mitred``, or its arc on a sphere of ``cornered``, by vertex key; the lower β
    first), or its own seam; with the joins' edges (their pcurves exact).  At a setback
    (``setback_cuts``: by vertex key, the long blend and its cut there, from the foot)
    the long blend's end is the mitre and then its cut.  None where an edge or a face
    cannot be made."""
    mitred, cornered, setback_cuts = mitred or {}, cornered or {}, setback_cuts or {}
    edge_of = {}  # (a join's vertex key, blend): the blend's edge there
    from_p = {}  # (a join's vertex key, blend): whether that edge runs from the blend's P side
    for key, entries in joins.items():
        if key in cornered:
            for k, _ in entries:
                edge_of[key, k], from_p[key, k] = cornered[key].arcs[k], True
            continue
        (a, betas_a), (b, betas_b) = entries
        if key in mitred:
            traced = mitred[key]
            start = traced.touching[0]  # the first blend's side on the shared face, where the mitre starts
            made = _mitre_edge(traced, pieces[(a, start)].vertex_at(betas_a[start]),
                               pieces[(a, 1 - start)].vertex_at(betas_a[1 - start]))
            from_p[key, a], from_p[key, b] = traced.from_p
        else:
            made = _join_edge(blends[a], betas_a[0], blends[b], betas_b[0], pieces[(a, 0)].vertex_at(betas_a[0]),
                              pieces[(a, 1)].vertex_at(betas_a[1]), tol)
            from_p[key, a] = from_p[key, b] = True
        if made is None:
            return None
        edge_of[key, a] = edge_of[key, b] = made
        if key in setback_cuts:  # the long blend: from the shared face along the mitre, then its cut to its far side
            long, cut = setback_cuts[key]
            edge_of[key, long] = (made, TopoDS.Edge_s(cut.Reversed()))
    blend_faces = []
    for b, blend in enumerate(blends):
        p_side, q_side = pieces[(b, 0)], pieces[(b, 1)]
        if ended[b]:
            mine = [(sum(end_at[hash(end.vertex)][1]) / 2.0, arcs_of[hash(end.vertex)].arc, end_at[hash(end.vertex)][3])
                    for end in ends if end.blend == b]
            mine += [(sum(join_at[key][b]) / 2.0, edge_of[key, b], from_p[key, b])
                     for key in joins if b in join_at[key]]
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
    joins_made = [edge for edge in edge_of.values() if not isinstance(edge, tuple)]
    return blend_faces, list({hash(edge): edge for edge in joins_made}.values())
