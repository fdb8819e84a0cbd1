"""Making the solid from its faces, and checking it.

After a split the faces of the part are of two kinds: those nothing changed, which
keep their edges and their orientation in the part, and the changed region (split
pieces, blends, caps).  ``_assembled`` puts the solid together without sewing when the
region's faces already share their edges with each other and with the untouched
faces: each region face is only turned to match its neighbours across shared edges
(``_oriented_like``).  Otherwise the region is sewn among itself and joined to the
untouched faces (``_region_solid``), and failing that everything is sewn
(``_sew_solid``).  The solid must then pass OCCT's checks where it changed
(:func:`cq_vrfillet.region_check.valid_where_changed`), or as a whole when it had to
be fixed, else a ``TopologyError`` says what fails and where (``_what_fails``).
"""

from __future__ import annotations

from typing import List, Optional, Sequence, Tuple

import numpy as np

from OCP.BRep import BRep_Builder
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy, BRepBuilderAPI_MakeSolid, BRepBuilderAPI_Sewing
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepLib import BRepLib
from OCP.ShapeAnalysis import ShapeAnalysis_ShapeTolerance
from OCP.ShapeFix import ShapeFix_Shape, ShapeFix_Solid
from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_SHELL, TopAbs_SOLID
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopTools import TopTools_IndexedMapOfShape
from OCP.TopoDS import TopoDS, TopoDS_Face, TopoDS_Shape, TopoDS_Shell, TopoDS_Solid

from .adjacency import adjacency
from .brep import compound as _compound
from .brep import subshapes
from .errors import TopologyError
from .region_check import shells_closed, shells_closed_where_changed, valid_where_changed


def _sewing(faces: Sequence[TopoDS_Face], tol: float) -> BRepBuilderAPI_Sewing:
    """The faces sewn.  The faces' edges carry their own tolerances, and sewing must
    accept the gaps they already declare: a part read from STEP has edges far looser
    than ours, and OCCT approximates a section curve to a tolerance that grows with the
    part's size."""
    measure = ShapeAnalysis_ShapeTolerance()
    for face in faces:
        measure.AddTolerance(face, TopAbs_EDGE)
    sewing = BRepBuilderAPI_Sewing(max(tol, 1.1 * measure.GlobalTolerance(1)))
    for face in faces:
        sewing.Add(face)
    sewing.Perform()
    return sewing


def _oriented_like(fixed: Sequence[Tuple[TopoDS_Face, int]], loose: Sequence[TopoDS_Face]
                   ) -> Optional[List[Tuple[TopoDS_Face, int]]]:
    """The ``loose`` faces turned so that each shell they make with the ``fixed`` faces
    of a group is coherent (each edge between two faces runs opposite ways in them),
    going out from the fixed faces across shared edges; with each, the group it joins.
    ``fixed`` need only hold the faces that share edges with loose ones.  None where
    that is contradictory (a face agrees with one neighbour and not another, or joins
    two groups) or a loose face is not reached."""
    def edges_of(face: TopoDS_Face) -> dict:
        runs: dict = {}
        explorer = TopExp_Explorer(face, TopAbs_EDGE)
        while explorer.More():
            edge = explorer.Current()
            runs.setdefault(hash(edge), []).append((edge, edge.Orientation()))
            explorer.Next()
        # a seam runs both ways in its face: it orients nothing
        return {k: v[0] for k, v in runs.items() if len(v) == 1}

    settled: dict = {}  # edge hash -> (edge, its orientation in the face that settled it, group)
    for face, group in fixed:
        for key, (edge, sense) in edges_of(face).items():
            settled.setdefault(key, (edge, sense, group))
    pending = {k: (face, edges_of(face)) for k, face in enumerate(loose)}
    done: dict = {}
    while pending:
        progress = False
        for k in list(pending):
            face, runs = pending[k]
            met = [(sense == settled[key][1], settled[key][2]) for key, (edge, sense) in runs.items()
                   if key in settled and edge.IsSame(settled[key][0])]
            if not met:
                continue
            if len(set(met)) > 1:
                return None
            same_way, group = met[0]
            if same_way:  # runs the same way as its neighbour: turn it
                face = TopoDS.Face_s(face.Reversed())
                runs = edges_of(face)
            for key, (edge, sense) in runs.items():
                settled.setdefault(key, (edge, sense, group))
            done[k] = (face, group)
            del pending[k]
            progress = True
        if not progress:
            return None
    return [done[k] for k in range(len(loose))]


def _region_solid(before: TopoDS_Shape, untouched: Sequence[TopoDS_Face], region: Sequence[TopoDS_Face],
                  tol: float) -> Tuple[Optional[TopoDS_Shape], BRepBuilderAPI_Sewing]:
    """The solid whose shells are ``before``'s untouched faces, as they are, and the faces
    of the changed region sewn among themselves and turned to match: sewing a few faces
    instead of a part's thousand.  The General Fuse keeps the edges it does not split,
    so the region meets the untouched faces along edges they already share.  None when
    a shell so made is not closed and coherent (the caller sews everything then)."""
    sewing = _sewing(region, tol)
    sewn = [TopoDS.Face_s(f) for f in subshapes(sewing.SewedShape(), TopAbs_FACE)]
    return _assembled(before, untouched, sewn), sewing


def _assembled(before: TopoDS_Shape, untouched: Optional[Sequence[TopoDS_Face]], region: Sequence[TopoDS_Face],
               settled: Sequence[Tuple[TopoDS_Face, int]] = (),
               removed: Optional[TopTools_IndexedMapOfShape] = None) -> Optional[TopoDS_Shape]:
    """The solid whose shells are ``before``'s untouched faces, as they are, the
    ``settled`` faces, as they are, each in the shell its index names (the k-th shell of
    ``before``), and the ``region`` faces, which share their edges with each other and
    with those, turned to match them (:func:`_oriented_like`); None when that is
    contradictory or a shell so made is not closed and coherent.  The untouched faces are
    ``untouched``, or (``untouched`` None) every face of ``before`` but those of
    ``removed``: a few faces looked up for each of a large part's thousand, where a list
    of the thousand is looked up in every shell."""
    # the untouched faces as oriented in the solid, by shell (all shells are rebuilt
    # forward, so their faces keep the orientation they had in the solid), and the faces
    # each shell loses
    shell_maps = []
    for shell in subshapes(before, TopAbs_SHELL):
        shell_map = TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(shell, TopAbs_FACE, shell_map)
        shell_maps.append(shell_map)
    groups: List[List[TopoDS_Shape]] = [[] for _ in shell_maps]
    gone: List[List[TopoDS_Shape]] = [[] for _ in shell_maps]
    if untouched is None:
        is_removed = removed.Contains
        for shell_map, kept, went in zip(shell_maps, groups, gone):
            for face in (shell_map.FindKey(i) for i in range(1, shell_map.Extent() + 1)):
                (went if is_removed(face) else kept).append(face)

        def shell_of(face: TopoDS_Shape) -> int:  # of an untouched face of before, else -1
            if removed.Contains(face):
                return -1
            return next((k for k, shell_map in enumerate(shell_maps) if shell_map.Contains(face)), -1)
    else:
        group_of = {}
        kept_maps = [TopTools_IndexedMapOfShape() for _ in shell_maps]
        for face in untouched:
            k = next((k for k, shell_map in enumerate(shell_maps) if shell_map.Contains(face)), -1)
            if k < 0:
                return None
            groups[k].append(face)
            kept_maps[k].Add(face)
            group_of[hash(face)] = k
        for shell_map, kept_map, went in zip(shell_maps, kept_maps, gone):
            went.extend(face for face in (shell_map.FindKey(i) for i in range(1, shell_map.Extent() + 1))
                        if not kept_map.Contains(face))

        def shell_of(face: TopoDS_Shape) -> int:
            return group_of.get(hash(face), -1)
    for face, k in settled:
        groups[k].append(face)
    if not all(groups):
        return None
    table = adjacency(before)
    border = TopTools_IndexedMapOfShape()
    for face in region:
        for edge in subshapes(face, TopAbs_EDGE):
            for neighbour in table.faces_of_edge(edge):
                if not border.Contains(neighbour) and shell_of(neighbour) >= 0:
                    border.Add(neighbour)
    fixed = [(TopoDS.Face_s(border.FindKey(i)), shell_of(border.FindKey(i)))
             for i in range(1, border.Extent() + 1)] + list(settled)
    oriented = _oriented_like(fixed, region)
    if oriented is None:
        return None
    builder = BRep_Builder()
    solid = TopoDS_Solid()
    builder.MakeSolid(solid)
    for k, faces in enumerate(groups):
        shell = TopoDS_Shell()
        builder.MakeShell(shell)
        for face in faces + [f for f, group in oriented if group == k]:
            builder.Add(shell, face)
        shell.Closed(True)
        builder.Add(solid, shell)
    # closed and coherent: on a large part, where it changed (before's shells were, away
    # from the new faces)
    if sum(shell_map.Extent() for shell_map in shell_maps) < _LARGE_PART_FACES:
        return solid if shells_closed(solid) else None
    added: List[List[TopoDS_Face]] = [[] for _ in shell_maps]
    for face, k in list(settled) + oriented:
        added[k].append(face)
    return solid if shells_closed_where_changed(solid, shell_maps, gone, added, table.edges) else None


#: from this many faces on, a solid's shells are checked where they changed
#: (:func:`cq_vrfillet.region_check.shells_closed_where_changed`): BRepCheck_Shell costs
#: about 7 µs a face (7 ms on 11752.stp's 1018, against 1.3 ms), the count of runs
#: about 0.3 ms for the dozen faces a fillet changes (on a box it made the assembly
#: 0.27 → 0.53 ms)
_LARGE_PART_FACES = 100


def _solid_of(sewing: BRepBuilderAPI_Sewing, what: str, shells_expected: int) -> Tuple[TopoDS_Shape, bool]:
    """The solid of the sewn shells, the outer one first (most faces), turned so that the
    matter is inside; and whether the shells were coherent (else ShapeFix_Solid made it)."""
    shells = subshapes(sewing.SewedShape(), TopAbs_SHELL)
    if len(shells) != shells_expected:
        raise TopologyError(f"{what}: sewing gave {len(shells)} shells where the solid had {shells_expected}")
    shells.sort(key=lambda shell: -len(subshapes(shell, TopAbs_FACE)))
    maker = BRepBuilderAPI_MakeSolid(TopoDS.Shell_s(shells[0]))
    for void in shells[1:]:
        maker.Add(TopoDS.Shell_s(void))
    if not maker.IsDone():
        raise TopologyError(f"{what}: the sewn shell does not make a solid")
    solid = maker.Solid()
    # a sewn shell is coherent, so only its sense can be wrong: turn it so that the matter
    # is inside (cheap), and leave the general ShapeFix_Solid to shells that are not
    coherent = BRepLib.OrientClosedSolid_s(solid)
    if not coherent:
        fixer = ShapeFix_Solid(solid)
        fixer.Perform()
        solid = fixer.Solid()
    return solid, coherent


def _copied_together(shape: TopoDS_Shape, faces: Sequence[TopoDS_Face]) -> Tuple[TopoDS_Shape, List[TopoDS_Face]]:
    """Deep copies of ``shape`` and of ``faces``, made by one ``BRepBuilderAPI_Copy``, so
    that the copies share the sub-shapes the originals share (a face of ``shape`` among
    ``faces`` is the copy's own face, an edge the split left is shared with its pieces)."""
    copier = BRepBuilderAPI_Copy(_compound([shape, *faces]), True, False)
    return copier.ModifiedShape(shape), [TopoDS.Face_s(copier.ModifiedShape(face)) for face in faces]


def _sew_solid(faces: Sequence[TopoDS_Face], tol: float, what: str, shells_expected: int = 1,
               unify: bool = True, before: Optional[TopoDS_Shape] = None,
               untouched: int = 0, finish=None) -> TopoDS_Shape:
    """The faces made one solid and checked.  When the first ``untouched`` faces are faces
    of ``before`` that nothing changed, only the others are sewn, and joined to those as
    they are; failing that, all are sewn together.  ``finish(solid)``, when given, runs on
    the solid before the check (so that the check sees what it changes).

    Sewing, unifying and ShapeFix update the edges and vertices they touch in place, so
    ``faces`` and ``before`` must not share sub-shapes with the caller's part: the
    insertion hands copies made together (:func:`_copied_together`)."""
    solid = None
    coherent = True
    if untouched and before is not None:
        solid, sewing = _region_solid(before, faces[:untouched], faces[untouched:], tol)
    # the region's solid has passed shells_closed as it is; unifying faces makes another
    shells_known = solid is not None and not unify
    if solid is None:
        sewing = _sewing(faces, tol)
        solid, coherent = _solid_of(sewing, what, shells_expected)
    if unify:
        unifier = ShapeUpgrade_UnifySameDomain(solid, True, True, False)
        unifier.Build()
        solid = unifier.Shape()
    if solid.ShapeType() != TopAbs_SOLID:
        solids = subshapes(solid, TopAbs_SOLID)
        if len(solids) != 1:
            raise TopologyError(f"{what}: the result is not one solid")
        solid = solids[0]
    if finish is not None:
        finish(solid)
    # a coherent closed shell is checked where it changed; else as a whole
    local = coherent and before is not None
    if not (valid_where_changed(solid, before, shells_known) if local else
            BRepCheck_Analyzer(solid, True, True).IsValid()):
        fix = ShapeFix_Shape(solid)
        fix.Perform()
        solid = fix.Shape()
        if solid.ShapeType() != TopAbs_SOLID or not BRepCheck_Analyzer(solid, True, True).IsValid():
            raise TopologyError(f"{what}: the filleted solid fails BRepCheck_Analyzer "
                                f"({_what_fails(solid, sewing)})")
    return solid


def _what_fails(shape: TopoDS_Shape, sewing: BRepBuilderAPI_Sewing) -> str:
    """Which sub-shapes of an invalid result fail, and where: for the error message."""
    def where(edge: TopoDS_Shape) -> str:
        curve = BRepAdaptor_Curve(TopoDS.Edge_s(edge))
        a = np.round(curve.Value(curve.FirstParameter()).Coord(), 4).tolist()
        b = np.round(curve.Value(curve.LastParameter()).Coord(), 4).tolist()
        return f"from {a} to {b}"

    if sewing.NbFreeEdges():
        return (f"the sewn shell is open: {sewing.NbFreeEdges()} free edge(s), the first "
                f"{where(sewing.FreeEdge(1))}")
    analyzer = BRepCheck_Analyzer(shape)
    problems = []
    for kind, name in ((TopAbs_EDGE, "edge"), (TopAbs_FACE, "face"), (TopAbs_SHELL, "shell")):
        for k, sub in enumerate(subshapes(shape, kind)):
            result = analyzer.Result(sub)
            if result is None:
                continue
            statuses = {str(x).split(".")[-1].replace("BRepCheck_", "") for x in result.Status()}
            result.InitContextIterator()
            while result.MoreShapeInContext():
                statuses |= {str(x).split(".")[-1].replace("BRepCheck_", "") for x in result.StatusOnShape()}
                result.NextShapeInContext()
            statuses.discard("NoError")
            if statuses:
                at = f" {where(sub)}" if kind == TopAbs_EDGE else ""
                problems.append(f"{name} {k}{at}: {', '.join(sorted(statuses))}")
    if not problems:
        return "no sub-shape names its fault"
    return "; ".join(problems[:3]) + (f"; and {len(problems) - 3} more" if len(problems) > 3 else "")
