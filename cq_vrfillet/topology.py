"""Putting blend faces into a solid: cut, split, drop, bound, check.

For one tangent chain of filleted edges (or several chains that do not meet):

1. each blend face is made from its rational surface, with its two boundary curves
   α = 0 (on P) and α = 1 (on Q) — the linkage curves — as edges, which carry their
   pcurves on curved base faces from the fit (``with_linkage_pcurves``);
2. where a chain ends on other faces (an open spine), the blend is cut by those end
   faces' surfaces (the exact crossing on a plane, else ``GeomInt_IntSS``; the B-rep
   section as fallback: :mod:`cq_vrfillet.cuts`);
3. the faces the linkage and cut curves reach are split along them
   (``BRepAlgoAPI_Splitter``, OCCT's General Fuse); the other faces stay as they are;
4. the strips of P and Q that held the sharp edge are dropped (told by the split's
   history).  Where an end face covers the corner between the vertex and the cut
   curve that corner goes too; where it does not, the end face grows over it;
5. each blend face is bounded by the very edges the split left (the images of its
   linkage and cut curves), so it shares them with the faces around it and the solid
   is put together as it is.  Where that fails, where a cap's side runs across a base
   face, or where a chain's blends meet each other, the blend is trimmed by its cut
   curves, caps fill the open corners, and the changed faces are sewn
   (:mod:`cq_vrfillet.assembly`).  The solid must pass ``BRepCheck_Analyzer`` where it
   changed or the call raises, saying what fails and where; the volume change is
   measured on the faces that changed.

Closed chains (no ends), and open ones whose end faces cover their corners, first go in
without the split: the faces around them are rebuilt in place along the linkage and cut
curves (:mod:`cq_vrfillet.in_place`); steps 3–5 run only where that declines.  The new
edges' pcurves are given before either and sharpened after it (:mod:`cq_vrfillet.pcurves`).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np
from scipy.interpolate import make_lsq_spline

from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.BRepAlgoAPI import BRepAlgoAPI_Splitter
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepBuilderAPI import (BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeVertex,
                                BRepBuilderAPI_MakeWire)
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepClass import BRepClass_FaceClassifier
from OCP.BRepExtrema import BRepExtrema_DistShapeShape
from OCP.BRepLib import BRepLib
from OCP.BRepTools import BRepTools, BRepTools_WireExplorer
from OCP.Bnd import Bnd_Box
from OCP.BndLib import BndLib_Add3dCurve
from OCP.Geom import Geom_BSplineCurve, Geom_BSplineSurface, Geom_Line, Geom_Plane
from OCP.Geom2d import Geom2d_BSplineCurve, Geom2d_Line
from OCP.Geom2dAPI import Geom2dAPI_InterCurveCurve
from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve, GeomAPI_ProjectPointOnSurf
from OCP.GeomAbs import GeomAbs_SurfaceType
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal
from OCP.TColgp import TColgp_Array1OfPnt2d
from OCP.TopAbs import (TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD, TopAbs_IN, TopAbs_ON, TopAbs_REVERSED, TopAbs_SHELL,
                        TopAbs_VERTEX, TopAbs_WIRE)
from OCP.TopExp import TopExp
from OCP.TopLoc import TopLoc_Location
from OCP.TopTools import TopTools_IndexedMapOfShape, TopTools_ListOfShape
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face, TopoDS_Shape, TopoDS_Vertex, TopoDS_Wire
from OCP.gp import gp_Dir, gp_Dir2d, gp_Pnt, gp_Pnt2d, gp_Vec

from . import in_place
from .adjacency import adjacency, boxes_meet, face_boxes, list_items
from .apart import certainly_apart
from .assembly import _assembled, _copied_together, _sew_solid
from .blend import BlendSurface
from .brep import compound as _compound, subshapes
from .cuts import _cut_edges, _section_edges, _untrimmed_face
from .edges import _evaluator, faces_of_edge
from .errors import CornerError, OverlapError, TopologyError, raised_by_occt
from .occt_geometry import blend_linkage_curve, geom2d_curve, greville, known_arrays
from .pcurves import (PCURVE_TARGET, _give_pcurves, _give_planar_pcurves, _planar_pcurve, _poles, circle_curve,
                      circle_pcurve, sharpen_pcurves)
from .region_check import valid_where_changed
from .surfaces.base import wrap_near
from .surfaces.occt import closed_form, from_face
from .vec import angle_between
from .volumes import faces_volume, shares_about, volume

log = logging.getLogger("cq_vrfillet")

FloatArray = np.ndarray


# -- small OCCT helpers ------------------------------------------------------------------
def distance(a: TopoDS_Shape, b: TopoDS_Shape) -> float:
    """The least distance between two shapes (inf when OCCT cannot say).  The
    constructor given both shapes computes it (a second ``Perform`` did it all again:
    1.3 ms a Bézier face and a point)."""
    tool = BRepExtrema_DistShapeShape(a, b)
    return float(tool.Value()) if tool.IsDone() else float("inf")


def _touches(face: TopoDS_Shape, vertex: TopoDS_Shape, tol: float) -> bool:
    """Whether a vertex lies within tol of a face; a bounding-box test first, since the
    exact distance to a B-spline face costs milliseconds."""
    box = Bnd_Box()
    BRepBndLib.Add_s(face, box, False)
    box.Enlarge(tol)
    if box.IsOut(BRep_Tool.Pnt_s(TopoDS.Vertex_s(vertex))):
        return False
    return distance(face, vertex) < tol


def point_vertex(point: FloatArray) -> TopoDS_Vertex:
    return BRepBuilderAPI_MakeVertex(gp_Pnt(*np.asarray(point, dtype=float).tolist())).Vertex()


def faces_at_vertex(shape: TopoDS_Shape, vertex: TopoDS_Vertex) -> List[TopoDS_Face]:
    return adjacency(shape).faces_at_vertex(vertex)


def edges_at_vertex(shape: TopoDS_Shape, vertex: TopoDS_Vertex) -> List[TopoDS_Edge]:
    return adjacency(shape).edges_at_vertex(vertex)


# -- the blend face ---------------------------------------------------------------------
@dataclass(frozen=True)
class BlendFace:
    """The untrimmed blend face and its linkage edges (α = 0 on P, α = 1 on Q).

    ``pcurves``: for each linkage edge, None or (the base face, the edge's pcurve there,
    the tolerance that covers it), from :func:`with_linkage_pcurves`.  ``circles``: for
    each linkage, None or the circle it is (a ring's contact circle,
    :meth:`cq_vrfillet.revolved.RingCurves.contact_arcs`): (centre, unit axis, unit
    direction to its point at β = 0, radius), its angle about the axis
    ``circle_scale`` · β (2π for a whole ring, the span of a partial one's arc).
    """

    surface: Geom_BSplineSurface
    face: TopoDS_Face
    linkage_p: TopoDS_Edge
    linkage_q: TopoDS_Edge
    pcurves: Tuple[Optional[tuple], Optional[tuple]] = (None, None)
    circles: Tuple[Optional[tuple], Optional[tuple]] = (None, None)
    circle_scale: float = 2.0 * math.pi


def make_blend_face(surface: Geom_BSplineSurface, tol: float = 1e-7, blend: Optional[BlendSurface] = None
                    ) -> BlendFace:
    """The blend face of its OCCT surface, with its linkage edges, the iso-curves α = 0
    and 1; ``blend``: the surface's numpy description, whose rows those curves are (kept
    for reading them back, :func:`cq_vrfillet.occt_geometry.known_arrays`)."""
    v0, v1 = surface.VKnot(1), surface.VKnot(surface.NbVKnots())
    face = BRepBuilderAPI_MakeFace(surface, 0.0, 1.0, v0, v1, tol).Face()
    curves = [surface.UIso(a) if blend is None else blend_linkage_curve(surface, blend, a) for a in (0.0, 1.0)]
    return BlendFace(surface, face, BRepBuilderAPI_MakeEdge(curves[0]).Edge(), BRepBuilderAPI_MakeEdge(curves[1]).Edge())


def with_linkage_pcurves(blend: BlendFace, curves, face_p: TopoDS_Face, face_q: TopoDS_Face,
                         max_spans: int = 4096, rows=None) -> BlendFace:
    """The blend with the pcurves of its linkage edges on curved base faces, from the
    linkage curves l_P(β), l_Q(β) the blend was swept along (:mod:`cq_vrfillet.fit`).

    The blend's boundary rows are P(l_P(β)) and Q(l_Q(β)) at its cross sections, and
    its parameter along is that β, so l_P is a pcurve of the edge α = 0 on P as it
    stands, with no projection: the General Fuse then neither projects the edge itself
    nor bounds that projection's error by a particle-swarm search (half the split of
    two Bézier faces).  It is the fit's own cubic on the fit's own knots, clamped at 0
    and 1 (for a closed spine the periodic spline and its drift together: the same
    polynomial pieces), found by least squares on samples of l_P, so exact to rounding;
    closed-form curves (a ring's) get 8 uniform spans.  Each pcurve is measured through
    OCCT's evaluation of the face at 65 parameters between the blend's cross sections
    against the edge's curve; the largest distance, doubled, is its tolerance (about
    the blend's own boundary error, a few 1e-9).  Planes get exact pcurves before the
    split anyway (:func:`_give_planar_pcurves`): none here; nor past ``max_spans``.

    ``rows``: the blend's boundary rows, (knots of its cubic along β, ``points(α, β)``).
    Given them, on a face with a closed form (a cylinder, a cone, ...) the pcurve is the
    least-squares cubic on the rows' own knots through the feet of the rows' points
    (l_P(β) the projections' guesses): between cross sections a row strays from
    P(l_P(β)) by its interpolation error, along the face as well as off it, and a pcurve
    of l_P then misses the row's feet by 1–3e-9, which the sharpening (its target 1e-9)
    rebuilt from hundreds of projections.  On a face without one (a B-spline's) the
    pcurve of l_P on the rows' knots stays where it misses the feet by at most that
    target along the face (the part along the face of the row's distance from it at the
    probes, to first order that miss: the Bézier pair's), else it goes through the feet
    too, by Newton on the face's patches (a Bézier wall's).
    """
    fitted = getattr(curves, "curve", None)
    if rows is not None:  # the rows' own knots (a C1 break's twice)
        inner = np.asarray(rows[0], dtype=float)
        inner = inner[(inner > 1e-12) & (inner < 1.0 - 1e-12)]
    elif fitted is not None and hasattr(fitted, "knots"):
        inner = np.asarray(fitted.knots, dtype=float)
        inner = inner[(inner > 1e-12) & (inner < 1.0 - 1e-12)]
    else:  # closed-form curves (a ring's): smooth, a few spans
        inner = np.linspace(0.0, 1.0, 9)[1:-1]
    breaks = np.unique(np.r_[0.0, inner, 1.0])
    if len(breaks) - 1 > max_spans:
        return blend
    knots = np.r_[[0.0] * 4, inner, [1.0] * 4]
    a, b = breaks[:-1], breaks[1:]
    ts = np.unique(np.r_[breaks, (a[:, None] + (b - a)[:, None] * np.linspace(0.1, 0.9, 5)).ravel()])
    probes = (np.arange(65) + 0.381966) / 65.0  # off the blend's cross sections, which lie on its rows
    made = []
    for alpha, face, linkage in ((0.0, face_p, curves.linkage_p), (1.0, face_q, curves.linkage_q)):
        on_face = BRepAdaptor_Surface(face, False)
        if on_face.GetType() == GeomAbs_SurfaceType.GeomAbs_Plane:
            made.append(None)
            continue
        uv = np.array(linkage(ts), dtype=float)
        closed = closed_form(face) if rows is not None else None
        if closed is not None:  # the feet of the row itself, on the branch of l_P
            uv = _row_feet(closed, rows[1](alpha, ts), uv)
        spline = _pcurve_through(face, on_face, ts, uv, knots)
        if spline is None:  # samples that do not pin these knots
            made.append(None)
            continue
        deviation, along = _row_misses(blend.surface, alpha, on_face, probes, spline(probes))
        if rows is not None and closed is None and along > PCURVE_TARGET:
            # a B-spline face where l_P's pcurve misses the row's feet by more than the
            # sharpening's target (a Bézier wall's, which the sharpening rebuilt from
            # hundreds of projections; a Bézier pair's stays): through the feet instead
            feet = _row_feet(_evaluator(face, False), rows[1](alpha, ts), uv)
            spline = _pcurve_through(face, on_face, ts, feet, knots)
            if spline is None:
                made.append(None)
                continue
            deviation, _ = _row_misses(blend.surface, alpha, on_face, probes, spline(probes))
        made.append((face, geom2d_curve(spline.t, spline.c, 3, False), 2.0 * deviation))
    return dataclasses.replace(blend, pcurves=(made[0], made[1]))


def with_arc_pcurves(blend: BlendFace, face_p: TopoDS_Face, face_q: TopoDS_Face) -> Optional[BlendFace]:
    """The blend of a partial ring (its contact arcs ``blend.circles``, the angle about
    each ``blend.circle_scale`` β) with the exact pcurves of those arcs on curved base
    faces, or None.

    Each contact curve is an arc of a parallel of its surface of revolution
    (:func:`cq_vrfillet.pcurves.circle_pcurve`): u runs with the angle at constant v, and
    the angle is β times the span, so the pcurve in β is the line from (u0, v0) to
    (u0 ± span, v0), a degree-1 B-spline on [0, 1], moved by whole periods to the face's
    middle.  Its tolerance is twice the largest distance of the blend's row from the face
    along it (:func:`_row_misses`: the rows interpolate the arcs to about 1e-10).  None
    where a curved face does not hold its arc as a parallel (the caller fits instead);
    planes get theirs before the split, as for :func:`with_linkage_pcurves`."""
    probes = (np.arange(65) + 0.381966) / 65.0
    made = []
    for alpha, face, arc in ((0.0, face_p, blend.circles[0]), (1.0, face_q, blend.circles[1])):
        on_face = BRepAdaptor_Surface(face, False)
        if on_face.GetType() == GeomAbs_SurfaceType.GeomAbs_Plane:
            made.append(None)
            continue
        line = circle_pcurve(face, arc) if arc is not None else None
        if not isinstance(line, Geom2d_Line):
            return None
        start = np.array(line.Value(0.0).Coord())
        end = np.array(line.Value(blend.circle_scale).Coord())
        if on_face.IsUPeriodic():
            u_min, u_max, _, _ = BRepTools.UVBounds_s(face)
            period = on_face.UPeriod()
            shift = period * round((0.5 * (u_min + u_max) - 0.5 * (start[0] + end[0])) / period)
            start[0] += shift
            end[0] += shift
        points = TColgp_Array1OfPnt2d(1, 2)
        points.SetValue(1, gp_Pnt2d(*start.tolist()))
        points.SetValue(2, gp_Pnt2d(*end.tolist()))
        knots = TColStd_Array1OfReal(1, 2)
        knots.SetValue(1, 0.0)
        knots.SetValue(2, 1.0)
        multiplicities = TColStd_Array1OfInteger(1, 2)
        multiplicities.SetValue(1, 2)
        multiplicities.SetValue(2, 2)
        pcurve = Geom2d_BSplineCurve(points, knots, multiplicities, 1)
        uv = start + np.outer(probes, end - start)
        deviation, _ = _row_misses(blend.surface, alpha, on_face, probes, uv)
        made.append((face, pcurve, 2.0 * deviation))
    return dataclasses.replace(blend, pcurves=(made[0], made[1]))


def _row_misses(surface, alpha: float, on_face, probes: FloatArray, uv: FloatArray) -> Tuple[float, float]:
    """How far a blend's boundary row (α = ``alpha`` of its surface) lies from the base
    face at the pcurve's parameters ``uv`` at ``probes``: the largest distance, and the
    largest part of it along the face (to first order the distance from the pcurve's point
    to the foot of the row's: the pcurve's own miss, which no pcurve of the row's feet has)."""
    where, d_u, d_v = gp_Pnt(), gp_Vec(), gp_Vec()
    rows, feet, normals = [], [], []
    for t, (u, v) in zip(probes.tolist(), uv.tolist()):
        on_face.D1(u, v, where, d_u, d_v)
        rows.append(surface.Value(alpha, t).Coord())
        feet.append(where.Coord())
        normals.append(d_u.Crossed(d_v).Coord())
    miss = np.array(rows) - np.array(feet)
    normals = np.array(normals)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-300)
    tangential = miss - np.einsum("ij,ij->i", miss, normals)[:, None] * normals
    return float(np.linalg.norm(miss, axis=1).max()), float(np.linalg.norm(tangential, axis=1).max())


def _row_feet(surface, points: FloatArray, uv: FloatArray) -> FloatArray:
    """The feet of a blend row's points on a base surface (its closed form or evaluator)
    from the linkage's parameters ``uv``, on their periodic branch, shape (n, 2)."""
    feet = surface.project_points(points, uv, extend=True)
    for column, period in enumerate(surface.periods):
        feet[:, column] = wrap_near(feet[:, column], uv[:, column], period)
    return feet


def _pcurve_through(face: TopoDS_Face, on_face, ts: FloatArray, uv: FloatArray, knots: FloatArray):
    """The least-squares cubic on ``knots`` through the parameters ``uv`` at ``ts`` (a
    periodic parameter unwrapped along them and moved by whole periods to the face's
    middle), a scipy B-spline; None where the samples do not pin the knots."""
    uv = np.array(uv, dtype=float)
    u_min, u_max, v_min, v_max = BRepTools.UVBounds_s(face)
    for column, (periodic, period, middle) in enumerate(
            ((on_face.IsUPeriodic(), on_face.UPeriod() if on_face.IsUPeriodic() else 0.0, 0.5 * (u_min + u_max)),
             (on_face.IsVPeriodic(), on_face.VPeriod() if on_face.IsVPeriodic() else 0.0, 0.5 * (v_min + v_max)))):
        if periodic:  # unwrapped along β, then moved by whole periods to the face's middle
            uv[:, column] = np.unwrap(uv[:, column], period=period)
            uv[:, column] += period * np.round((middle - uv[:, column].mean()) / period)
    try:
        return make_lsq_spline(ts, uv, knots, k=3, method="norm-eq")  # banded: 10x faster than QR
    except (ValueError, np.linalg.LinAlgError):
        return None


def _splitter(shape: TopoDS_Shape, tools: Sequence[TopoDS_Shape], fuzzy: float) -> BRepAlgoAPI_Splitter:
    """The faces of ``shape`` split along ``tools`` by the General Fuse, with its history
    (the images of the tools among the edges of the result)."""
    args = TopTools_ListOfShape()
    args.Append(shape)
    tool_list = TopTools_ListOfShape()
    for tool in tools:
        tool_list.Append(tool)
    splitter = BRepAlgoAPI_Splitter()
    splitter.SetArguments(args)
    splitter.SetTools(tool_list)
    splitter.SetFuzzyValue(fuzzy)
    splitter.SetNonDestructive(True)  # the faces may be the caller's: OCCT must not update them in place
    splitter.SetRunParallel(True)  # its intersections on OCCT's thread pool (two Bézier faces: 60 → 36 ms)
    splitter.Build()
    if not splitter.IsDone():
        raise TopologyError("splitting the faces along the linkage curves failed (General Fuse not done)")
    return splitter


def _split(shape: TopoDS_Shape, tools: Sequence[TopoDS_Shape], fuzzy: float) -> TopoDS_Shape:
    return _splitter(shape, tools, fuzzy).Shape()


def _give_linkage_pcurves(blends: Sequence[BlendFace], tools: Sequence[TopoDS_Shape],
                          reached: Sequence[TopoDS_Face], tol: float) -> None:
    """Before the split: each blend's linkage tool edges (``tools[2i]``, ``tools[2i + 1]``)
    get the pcurves the blend carries (:func:`with_linkage_pcurves`) on their base faces,
    where those are among the reached faces and the pcurve is within 10 ``tol``."""
    reached_map = TopTools_IndexedMapOfShape()
    for face in reached:
        reached_map.Add(face)
    builder = BRep_Builder()
    for index, blend in enumerate(blends):
        for side, given in enumerate(blend.pcurves):
            if given is None:
                continue
            face, pcurve, tolerance = given
            if tolerance <= 10.0 * tol and reached_map.Contains(face):
                edge = TopoDS.Edge_s(tools[2 * index + side])
                builder.UpdateEdge(edge, pcurve, face, max(tolerance, BRep_Tool.Tolerance_s(edge)))


def _circle_linkages(blends: Sequence[BlendFace], tools: List[TopoDS_Shape], along: List[Tuple[float, float]],
                     reached: Sequence[TopoDS_Face]) -> None:
    """A ring's linkage tools (``blend.circles``) made the circles they are, t = s β with
    s the blend's ``circle_scale`` (``along``), each with its exact pcurves on the reached faces it lies on
    (:func:`cq_vrfillet.pcurves.circle_pcurve`), as the in-place path makes them
    (:func:`cq_vrfillet.in_place.pieces._cut_linkage`): the two give the same solid.  A
    linkage that lies on no reached face that way keeps its B-spline."""
    builder = BRep_Builder()
    for k in range(2 * len(blends)):  # the linkages come first among the tools
        tool = tools[k]
        circle = blends[k // 2].circles[k % 2]
        if circle is None or along[k] != (1.0, 0.0):
            continue
        first, last = BRep_Tool.Range_s(TopoDS.Edge_s(tool))
        scale = blends[k // 2].circle_scale
        found = [(face, circle_pcurve(face, circle, span=(scale * first, scale * last))) for face in reached]
        found = [(face, pcurve) for face, pcurve in found if pcurve is not None]
        if not found:
            continue
        maker = BRepBuilderAPI_MakeEdge(circle_curve(circle), scale * first, scale * last)
        if not maker.IsDone():
            continue
        edge = maker.Edge()
        tolerance = BRep_Tool.Tolerance_s(TopoDS.Edge_s(tool))
        builder.UpdateEdge(edge, tolerance)
        for face, pcurve in found:
            builder.UpdateEdge(edge, pcurve, face, tolerance)
        tools[k], along[k] = edge, (scale, 0.0)


def _tool_boxes(tools: Sequence[TopoDS_Shape], tol: float, pieces: int = 24) -> FloatArray:
    """Boxes around the tools, (n, 6) rows of xmin, ymin, zmin, xmax, ymax, zmax: an edge
    in ``pieces`` boxes along its parameter (each holds its piece of curve, from the
    curve's poles where it has them), any other shape in one box; enlarged by 10 tol."""
    rows = []
    for tool in tools:
        if tool.ShapeType() == TopAbs_EDGE and not BRep_Tool.Degenerated_s(TopoDS.Edge_s(tool)):
            by_poles = _pole_boxes(TopoDS.Edge_s(tool), pieces)
            if by_poles is not None:
                rows.extend(by_poles)
                continue
            curve = BRepAdaptor_Curve(TopoDS.Edge_s(tool))
            ends = np.linspace(curve.FirstParameter(), curve.LastParameter(), pieces + 1)
            for a, b in zip(ends[:-1], ends[1:]):
                box = Bnd_Box()
                BndLib_Add3dCurve.Add_s(curve, float(a), float(b), 0.0, box)
                rows.append(box.Get())
        else:
            box = Bnd_Box()
            BRepBndLib.Add_s(tool, box, False)
            rows.append(box.Get())
    boxes = np.array(rows, dtype=float).reshape(-1, 6)
    return boxes + np.array([-1, -1, -1, 1, 1, 1]) * 10.0 * tol


def _pole_boxes(edge: TopoDS_Edge, pieces: int) -> Optional[FloatArray]:
    """An edge's curve in ``pieces`` boxes along its parameter, from the poles of the
    spans each piece crosses (a B-spline lies in the hull of the poles of its span, a
    rational one's weights being positive): for a B-spline this package made (its arrays
    known: a linkage curve of some 360 poles, whose 24 boxes cost OCCT 1.2 ms), without a
    location, whose range lies within its knots; None otherwise (OCCT boxes the pieces)."""
    location = TopLoc_Location()
    curve = BRep_Tool.Curve_s(edge, location, 0.0, 1.0)
    if not isinstance(curve, Geom_BSplineCurve) or not location.IsIdentity():
        return None
    known = known_arrays(curve)
    if known is None:
        return None
    knots, poles, weights, degree, _ = known
    if weights is not None and not float(weights.min()) > 0.0:
        return None
    first, last = BRep_Tool.Range_s(edge)
    count = poles.shape[0]
    if not (knots[degree] <= first < last <= knots[count]):
        return None
    ends = np.linspace(first, last, pieces + 1)
    # the span each piece starts in (t_i <= a < t_i+1) and the one it ends in (t_j < b <= t_j+1)
    starts = np.clip(np.searchsorted(knots, ends[:-1], side="right") - 1, degree, count - 1)
    stops = np.clip(np.searchsorted(knots, ends[1:], side="left") - 1, degree, count - 1)
    rows = []
    for start, stop in zip(starts.tolist(), stops.tolist()):
        held = poles[start - degree:max(start, stop) + 1]
        rows.append(np.concatenate([held.min(axis=0), held.max(axis=0)]))
    return np.array(rows)


def _reached(shape: TopoDS_Shape, tools: Sequence[TopoDS_Shape], tol: float
             ) -> Tuple[List[TopoDS_Face], List[TopoDS_Face]]:
    """The faces the tools reach (a face's bounding box meets a box around a piece of a
    tool), and the others.

    A face whose box meets none of a tool's boxes cannot be cut by it, and an edge a
    tool splits is reached by it from both its faces (the split point lies in both
    faces' boxes and in one of the tool's), so splitting the reached faces alone keeps
    them consistent with the rest: the General Fuse then works on a few faces of a
    large part instead of all of them.  Boxes along the tools, not one box each, keep a
    hole's rim from reaching every face inside the hole.  The faces' boxes are kept
    from one insertion to the next (:func:`adjacency.face_boxes`): the untouched faces
    come through as themselves.
    """
    pieces = _tool_boxes(tools, tol)
    faces = subshapes(shape, TopAbs_FACE)
    hit = boxes_meet(face_boxes(faces), pieces)
    reached = [f for f, h in zip(faces, hit) if h]
    untouched = [f for f, h in zip(faces, hit) if not h]
    return reached, untouched


# -- inserting one blend ----------------------------------------------------------------
def chain_end_vertices(chain: Sequence[TopoDS_Edge]) -> List[TopoDS_Vertex]:
    """The vertices that bound an edge chain (each used by one edge of it); none for a loop."""
    ends: List[TopoDS_Vertex] = []
    counts: List[int] = []
    for edge in chain:
        for vertex in subshapes(edge, TopAbs_VERTEX):
            for k, known in enumerate(ends):
                if known.IsSame(vertex):
                    counts[k] += 1
                    break
            else:
                ends.append(vertex)
                counts.append(1 if not BRep_Tool.IsClosed_s(edge) else 2)
    return [v for v, c in zip(ends, counts) if c == 1]


def has_vertex(edge: TopoDS_Edge, vertex: TopoDS_Shape) -> bool:
    """Whether ``vertex`` is one of the edge's two end vertices."""
    return TopExp.FirstVertex_s(edge).IsSame(vertex) or TopExp.LastVertex_s(edge).IsSame(vertex)


def chain_end(shape: TopoDS_Shape, chain: Sequence[TopoDS_Edge], vertex: TopoDS_Vertex
              ) -> Tuple[int, List[TopoDS_Face], List[TopoDS_Face]]:
    """At an end vertex of a chain: the index of the chain's edge ending there, that
    edge's two faces, and the other faces at the vertex (one, the end face, unless the
    vertex is a corner)."""
    k = next(i for i, e in enumerate(chain) if has_vertex(e, vertex))
    own = faces_of_edge(shape, chain[k])
    others = [f for f in faces_at_vertex(shape, vertex) if not any(f.IsSame(g) for g in own)]
    return k, own, others


@dataclass(frozen=True)
class _ChainEnd:
    """One end of an open chain: its vertex, the end face there, the blend that owns the
    end edge, the middle of the blend's cut curve, and whether the end face covers the
    corner between the vertex and that curve; where two end faces end it (``faces``,
    :func:`_two_face_end`), the first of them, the cut one piece on each."""

    vertex: TopoDS_Vertex
    face: TopoDS_Face
    blend: int
    arc_mid: TopoDS_Vertex
    covered: bool
    cut: Tuple[TopoDS_Edge, ...]
    faces: Tuple[TopoDS_Face, ...] = ()  # the end faces where two cut the blend (else just ``face``)


def open_end(shape: TopoDS_Shape, at_ends: Sequence, vertex: TopoDS_Vertex, owner: int, blend: BlendFace,
             tol: float, where: str) -> "_ChainEnd":
    """An open chain's end at ``vertex``: the end face there cut by the blend, checked.

    ``at_ends``: every end of the chain as (vertex, :func:`chain_end` there), so that the
    cuts of two ends on one end face are told apart; ``owner``: the index of ``blend``,
    the blend of the edge ending there.  The end face either covers the corner between
    the vertex and the cut curve (a box's side at a convex edge, a pocket's floor at a
    concave one: that corner piece goes) or does not reach it (a plate under a boss's
    convex edge, an L-block's side at its concave edge: a cap on the end face's surface
    fills it), as the end's ``covered`` says.  At a vertex of four faces, two end faces
    may end it together (:func:`_two_face_end`); CornerError where they cannot, or more
    faces meet there; TopologyError where the blend does not reach the end face or the
    end face cannot hold the cut."""
    _, own, others = next(end for v, end in at_ends if v.IsSame(vertex))
    point = np.array(BRep_Tool.Pnt_s(vertex).Coord())
    if len(others) == 2:
        two = _two_face_end(shape, blend, own, others, vertex, owner, tol)
        if two is not None:
            return two
    if len(others) != 1:
        raise CornerError(
            f"{where} ends at the vertex at {np.round(point, 6).tolist()} where {len(others) + 2} faces "
            f"meet; a corner patch would be needed there (not supported yet)"
        )
    sharing = [v for v, (_, _, theirs) in at_ends
               if not v.IsSame(vertex) and any(_one_surface(f, others[0], tol) for f in theirs)]
    cut = _own_cuts(_cut_edges(blend, others[0], shape), vertex, sharing)
    if not cut:
        raise TopologyError(
            f"{where}: the blend does not reach the end face at {np.round(point, 6).tolist()}; "
            f"march the spine with a larger margin"
        )
    off_end = _check_cut_across(shape, blend, cut, others[0], own, point, tol, where)
    arc_mid = _edge_midpoint(min(cut, key=lambda e: distance(e, vertex)))
    end = _ChainEnd(vertex, others[0], owner, arc_mid, _touches(others[0], arc_mid, tol), tuple(cut))
    if end.covered:
        _check_covered_end(shape, end.face, off_end, point, tol, where)
    return end


def _two_face_end(shape: TopoDS_Shape, blend: BlendFace, own: Sequence[TopoDS_Face], others: Sequence[TopoDS_Face],
                  vertex: TopoDS_Vertex, owner: int, tol: float) -> Optional["_ChainEnd"]:
    """An open end at a vertex of four faces where each of the two end faces meets one
    of the blend's base faces along an edge there (a chamfered loop above a side edge:
    each chamfer above one side), both covering the corner: the blend cut by each end
    face's surface from its base face's side to where the two cuts cross, on the edge
    between the end faces.  None where it is not so (the caller names the corner)."""
    table = adjacency(shape)
    pairs = []  # (end face, the index in ``own`` of the base face it meets along an edge at the vertex)
    for end_face in others:
        beside = [k for k, face in enumerate(own)
                  if any(any(f.IsSame(end_face) for f in table.faces_of_edge(e))
                         for e in subshapes(face, TopAbs_EDGE) if has_vertex(e, vertex))]
        if len(beside) != 1:
            return None
        pairs.append((end_face, beside[0]))
    if pairs[0][1] == pairs[1][1]:
        return None
    surface = blend.surface
    cuts = []
    for end_face, k in pairs:
        found = [e for e in _cut_edges(blend, end_face, shape)
                 if BRep_Tool.CurveOnSurface_s(e, surface, TopLoc_Location(), 0.0, 0.0) is not None]
        if len(found) != 1:
            return None
        cuts.append(found[0])
    sides = [in_place.plan._side_of(face, blend, tol) for face in own]  # the blend's side (α) on each base face
    if None in sides or sides[0] == sides[1]:
        return None
    side_of = {k: float(side) for k, side in enumerate(sides)}
    pcurves = [BRep_Tool.CurveOnSurface_s(e, surface, TopLoc_Location(), 0.0, 0.0) for e in cuts]
    meeting = Geom2dAPI_InterCurveCurve(pcurves[0], pcurves[1], 1e-9)
    if meeting.NbPoints() != 1:
        return None
    crossing = meeting.Point(1)
    pieces = []
    builder = BRep_Builder()
    at_x = np.array(surface.Value(crossing.X(), crossing.Y()).Coord())
    middle = point_vertex(at_x)  # the two pieces' shared end, on the edge between the end faces
    params, gap = [], 0.0
    for edge in cuts:
        t0, t1 = BRep_Tool.Range_s(edge)
        curve = BRep_Tool.Curve_s(edge, 0.0, 1.0)
        t = GeomAPI_ProjectPointOnCurve(gp_Pnt(*at_x.tolist()), curve, t0, t1)
        if t.NbPoints() == 0:
            return None
        params.append(t.LowerDistanceParameter())
        gap = max(gap, t.LowerDistance())
    builder.UpdateVertex(middle, max(2.0 * gap, 1e-7))
    for (end_face, k), edge, pcurve, tm in zip(pairs, cuts, pcurves, params):
        t0, t1 = BRep_Tool.Range_s(edge)
        curve = BRep_Tool.Curve_s(edge, 0.0, 1.0)
        ends = (pcurve.Value(t0).X(), pcurve.Value(t1).X())  # α at the edge's two ends
        if abs(ends[0] - side_of[k]) < abs(ends[1] - side_of[k]):  # keep its side's half: to the crossing
            outer = point_vertex(np.array(curve.Value(t0).Coord()))
            maker = BRepBuilderAPI_MakeEdge(curve, outer, middle, t0, tm)
        else:
            outer = point_vertex(np.array(curve.Value(t1).Coord()))
            maker = BRepBuilderAPI_MakeEdge(curve, middle, outer, tm, t1)
        if not maker.IsDone():
            return None
        piece = maker.Edge()
        tolerance = max(BRep_Tool.Tolerance_s(edge), 1e-7)
        builder.UpdateEdge(piece, tolerance)
        builder.UpdateEdge(piece, pcurve, surface, TopLoc_Location(), tolerance)
        pieces.append(piece)
    arc_mid = _edge_midpoint(pieces[0])
    if not all(_touches(face, _edge_midpoint(piece), tol) for (face, _), piece in zip(pairs, pieces)):
        return None  # an end face that does not cover its corner: a cap would be needed
    return _ChainEnd(vertex, pairs[0][0], owner, arc_mid, True, tuple(pieces), (pairs[0][0], pairs[1][0]))


#: chains go in with the faces around them rebuilt in place (:mod:`cq_vrfillet.in_place`)
#: before the General Fuse is tried (which takes what that declines); off, for the tests
#: that compare the two
IN_PLACE = True


def _in_place(shape, chain, blends, owners, inside_points, tol, ends, sides=None):
    return in_place.insert_in_place(shape, chain, blends, owners, np.asarray(inside_points[0], dtype=float), tol, ends,
                                    sides or {}, points=inside_points)


def insert_blend_chain(shape: TopoDS_Shape, chain: Sequence[TopoDS_Edge], blends: Sequence[BlendFace],
                       inside_points: Sequence[FloatArray], owners: Sequence[int], closed: bool,
                       edge_index: int = -1, tol: float = 1e-6, where: str = "",
                       apart: bool = False) -> Tuple[TopoDS_Shape, float]:
    """Replace a tangent chain of edges by blend faces meeting each other at cross sections;
    the new solid and its volume less the old one's.

    ``owners[i]`` is the index of the blend that replaces ``chain[i]``: one blend for a
    chain between the same two faces, one per edge for a chain whose other face changes
    from edge to edge.  An open chain's ends are trimmed by the one further face at each
    end vertex, on the blend that owns the end edge: where the end face covers the corner
    between the vertex and the cut curve that corner goes, and where it does not a cap on
    the end face's surface fills it, whichever way the material moves.  Each blend keeps
    the piece nearest its inside point.  ``apart``: the blends are of chains that do not
    meet, so none may reach into the strip another removes (OverlapError if one does).
    """
    where = where or f"edge {edge_index}"  # how messages name the chain
    if closed and IN_PLACE:
        made = _in_place(shape, chain, blends, owners, inside_points, tol, ())
        if made is not None:
            return made
    tools: List[TopoDS_Shape] = []
    for blend in blends:
        tools += [blend.linkage_p, blend.linkage_q]
    ends: List[_ChainEnd] = []
    sided = False  # a cap's side runs across a base face
    end_sides: dict = {}  # an end vertex's key: those sides
    if not closed:
        at_ends = [(vertex, chain_end(shape, chain, vertex)) for vertex in chain_end_vertices(chain)]
        for vertex, (k, own, _) in at_ends:
            end = open_end(shape, at_ends, vertex, owners[k], blends[owners[k]], tol, where)
            ends.append(end)
            tools.extend(end.cut)
            if not end.covered:
                sides = _missing_cap_sides(shape, end.face, vertex, list(end.cut), own, tol, where)
                tools.extend(sides)
                sided = sided or bool(sides)
                end_sides[hash(vertex)] = sides
    if ends and IN_PLACE and all(len(end.cut) == 1 for end in ends):
        made = _in_place(shape, chain, blends, owners, inside_points, tol, ends, end_sides)
        if made is not None:
            return made
    for index, blend in enumerate(blends):  # between two covered ends, the linkage curves without their overhangs
        mine = [end for end in ends if end.blend == index]
        if mine and all(end.covered for end in mine):
            trimmed = _linkages_between(blend, [end.cut for end in mine])
            if trimmed is not None:
                tools[2 * index:2 * index + 2] = trimmed
    # straight linkage curves as lines, each with its parameter's map from the blend's β
    # (where the blend gives a pcurve from the fit, on a curved face, that is in β: kept)
    along: List[Tuple[float, float]] = [(1.0, 0.0)] * (2 * len(blends))
    for k in range(2 * len(blends)):
        straight = None if blends[k // 2].pcurves[k % 2] is not None else _straight_linkage(TopoDS.Edge_s(tools[k]))
        if straight is not None:
            tools[k], along[k] = straight[0], straight[1:]
    reached, untouched = _reached(shape, tools, tol)
    near = np.asarray(inside_points[0], dtype=float)
    # The volume change.  Without caps it is the blends' share less the dropped pieces'
    # (the kept pieces of the split faces keep their surfaces, boundaries and sides of
    # the matter, so their shares cancel): no large face is integrated.  Caps are merged
    # into their end faces, so with caps it is the new faces' share less the reached
    # faces', this one taken before OCCT's split and sewing (which may update faces in
    # place).  Where OCCT's adaptive rule trips, the two whole volumes.
    capping = any(not end.covered for end in ends)
    old_share = _share(reached, near) if capping else None
    _give_linkage_pcurves(blends, tools, reached, tol)
    _circle_linkages(blends, tools, along, reached)  # a ring's: its blend has no ends
    _give_pcurves(reached, tools, tol)
    _give_planar_pcurves(reached, tools)
    splitter = _splitter(_compound(reached), tools, tol * 0.1)
    split = splitter.Shape()
    mids = [_edge_midpoint(edge) for edge in chain]
    kept: List[TopoDS_Face] = list(untouched)
    dropped: List[TopoDS_Face] = []
    # which pieces go, told by the edges they hold (the split's history, no distances): a
    # strip holds (a piece of) a chain edge; a covered end face's corner holds the chain's
    # end vertex and (a piece of) the cut curve there
    strip_owner = {hash(image): owners[i] for i, edge in enumerate(chain) for image in _pieces(splitter, edge)}
    linkage_boxes: List[Tuple] = []  # each blend's linkages' boxes, when a strip is first checked
    corners = [({hash(v) for v in _pieces(splitter, end.vertex)},
                {hash(image) for cut in end.cut for image in _pieces(splitter, cut)}) for end in ends if end.covered]
    for face in subshapes(split, TopAbs_FACE):
        edge_keys = {hash(edge) for edge in subshapes(face, TopAbs_EDGE)}
        strip_of = [strip_owner[key] for key in edge_keys if key in strip_owner]
        if strip_of:
            dropped.append(face)  # a strip that held the sharp edge
            if apart:
                linkage_boxes = linkage_boxes or _linkage_boxes(blends)
                _check_apart(face, strip_of[0], blends, tol, where, linkage_boxes)
        elif corners and any(cut_keys & edge_keys and vertex_keys & {hash(v) for v in subshapes(face, TopAbs_VERTEX)}
                             for vertex_keys, cut_keys in corners):
            dropped.append(face)  # the corner of an end face, cut away or covered by the blend
        else:
            kept.append(face)
    dropped_share = None if capping else _share(dropped, near)
    capped = False
    # unless the blends meet each other at cross sections, each blend is bounded by the
    # edges the split left, an end face that does not cover its corner grows over it
    # (the face a cap and it would make), and the solid is put together as it is
    stitched = None
    if not sided and (apart or len(blends) == 1):
        stitched = _stitched_solid(shape, untouched, reached, kept[len(untouched):], blends, splitter, tools, ends,
                                   tol, along)
    if stitched is not None:
        solid, blend_faces = stitched  # their pcurves on the base faces already sharpened
    else:
        for index, (blend, inside_point) in enumerate(zip(blends, inside_points)):
            mine = [end for end in ends if end.blend == index]
            piece = blend.face
            if mine:
                piece = _trimmed_blend(blend, [end.cut for end in mine], inside_point)
                if piece is None:  # the cut curves' pcurves do not bound a face: split by the end faces
                    pieces = subshapes(_split(blend.face, [_untrimmed_face(face, shape) for end in mine
                                                           for face in (end.faces or (end.face,))],
                                              tol * 0.1), TopAbs_FACE)
                    inside = point_vertex(inside_point)
                    piece = min(pieces, key=lambda f: distance(f, inside))
                open_ends = [end for end in mine if not end.covered]
                capped = capped or bool(open_ends)
                kept.extend(_caps(split, [end.face for end in open_ends], [end.vertex for end in open_ends], piece,
                                  mids, tol, where))
            kept.append(piece)
        # sewing, unifying and ShapeFix update in place the edges and vertices they touch,
        # and the untouched faces and the split's unsplit edges are the caller's: work on
        # copies made together, which share what the originals share (the result then
        # shares no face with ``shape``)
        before, kept = _copied_together(shape, kept)
        untouched = kept[:len(untouched)]
        # a cap lies on its end face's surface, beside what is left of that face: the two are
        # merged into one face; without caps no two faces of the result share a surface
        untouched_map = TopTools_IndexedMapOfShape()
        for face in untouched:
            untouched_map.Add(face)

        def blends_in(solid: TopoDS_Shape) -> List[Optional[TopoDS_Face]]:
            changed = [f for f in subshapes(solid, TopAbs_FACE) if not untouched_map.Contains(f)]
            return [_blend_face(changed, point_vertex(point), tol, blend.surface)
                    for blend, point in zip(blends, inside_points)]

        def sharpen(solid: TopoDS_Shape) -> None:  # before the check, which then sees them
            for face in blends_in(solid):
                if face is not None:
                    sharpen_pcurves(solid, face)

        solid = _sew_solid(kept, tol, where, len(subshapes(before, TopAbs_SHELL)), unify=capped, before=before,
                           untouched=len(untouched), finish=sharpen)
        blend_faces = blends_in(solid)
    if dropped_share is not None and not capped and all(face is not None for face in blend_faces):
        blends_share = _share(blend_faces, near, inside_points)  # each about its own point, as in place
        if blends_share is not None:
            return solid, blends_share - dropped_share
    return solid, _volume_change(shape, solid, untouched, old_share, near)


def _linkage_boxes(blends: Sequence[BlendFace]) -> List[Tuple]:
    """Each blend's two linkage edges' bounding boxes (``BRepBndLib.Add``, no triangulation)."""
    boxes = []
    for blend in blends:
        pair = (Bnd_Box(), Bnd_Box())
        for linkage, box in zip((blend.linkage_p, blend.linkage_q), pair):
            BRepBndLib.Add_s(linkage, box, False)
        boxes.append(pair)
    return boxes


def _check_apart(strip: TopoDS_Face, owner: int, blends: Sequence[BlendFace], tol: float, where: str,
                 linkage_boxes: Optional[Sequence[Tuple]] = None, allowed: Optional[set] = None) -> None:
    """A strip that held a sharp edge is bounded by that edge and its own blend's
    linkage curve; another blend's linkage curve on it means the two blends overlap (two
    rims closer than their fillets are wide, two edges of a face narrower than both
    fillets): OverlapError, naming the two blends by their positions.  ``linkage_boxes``:
    :func:`_linkage_boxes` of the blends, made once for all strips of an insertion (ten
    rims' strips boxed the other nine's 256-pole linkages 180 times).  ``allowed``: the
    blends whose linkages may lie on the strip (default the owner alone; a corner's strip
    also meets the blends its owners meet in mitres, :mod:`cq_vrfillet.mitres`)."""
    allowed = {owner} if allowed is None else allowed
    box = Bnd_Box()
    BRepBndLib.Add_s(strip, box, False)
    box.Enlarge(tol)
    boxes = linkage_boxes if linkage_boxes is not None else _linkage_boxes(blends)
    for k, blend in enumerate(blends):
        if k in allowed:
            continue
        for linkage, other in zip((blend.linkage_p, blend.linkage_q), boxes[k]):
            if not box.IsOut(other) and not certainly_apart(strip, linkage, tol) and distance(strip, linkage) < tol:
                raise OverlapError(f"{where}: two blends of one call overlap on a face (each reaches into the "
                                   f"strip the other removes)", (owner, k))


#: the relative error OCCT's adaptive rule is held to on each face of an insertion's volume
#: change that has no closed form (a blend): the change is judged by its sign
#: (``fillet._check_volume_moved``); 1e-8 measured 2e-9 to 9e-9 off on the benchmark's
#: blends, at a third to a seventh of 1e-9's time
SHARE_EPS = 1e-8


def _share(faces: Sequence[TopoDS_Face], near: FloatArray, points: Optional[Sequence[FloatArray]] = None,
           closure: float = 1e-12) -> Optional[float]:
    """:func:`faces_volume`, or None where OCCT's adaptive rule trips on a face; with
    ``points`` (one a face), each face's share taken about its own point when far and
    moved to ``near`` (:func:`cq_vrfillet.volumes.shares_about`).  ``closure``: as for
    :func:`cq_vrfillet.volumes.faces_volume`."""
    try:
        if points is not None and len(points) == len(faces):
            return shares_about(faces, points, near, SHARE_EPS)
        return faces_volume(faces, near, SHARE_EPS, closure)
    except Exception as exc:  # noqa: BLE001 - OCCT's own failures only
        if not raised_by_occt(exc):
            raise
        return None


def _volume_change(before: TopoDS_Shape, after: TopoDS_Shape, untouched: Sequence[TopoDS_Face],
                   old_share: Optional[float], near: FloatArray) -> float:
    """The volume of ``after`` less that of ``before``: the share of the faces that are not
    the untouched ones, less the reached faces' share taken before the change.  When an
    untouched face did not come through as itself (sewing rebuilt it) or a share could not
    be integrated, the difference of the two whole volumes."""
    face_map = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(after, TopAbs_FACE, face_map)
    untouched_map = TopTools_IndexedMapOfShape()
    for face in untouched:
        untouched_map.Add(face)
    if old_share is not None and all(face_map.Contains(face) for face in untouched):
        new = [TopoDS.Face_s(face_map.FindKey(i)) for i in range(1, face_map.Extent() + 1)
               if not untouched_map.Contains(face_map.FindKey(i))]
        try:
            return faces_volume(new, near) - old_share
        except Exception as exc:  # noqa: BLE001 - OCCT's own failures only, as above
            if not raised_by_occt(exc):
                raise
    log.debug("volume change from the two whole volumes")
    try:
        return volume(after) - volume(before)
    except Exception as exc:  # noqa: BLE001 - an OCCT failure becomes a named one
        if not raised_by_occt(exc):
            raise
        raise TopologyError(f"the volume of the filleted solid could not be integrated ({exc})") from exc


def _blend_parameters(surface: Geom_BSplineSurface, point: FloatArray, tol: float = 1e-9,
                      ) -> Optional[Tuple[float, float]]:
    """(α, β) of a point that lies on a blend's surface (its inside point, a point of the
    middle cross section α = ½), or None if it does not, within ``tol``.

    Gauss–Newton steps on S(α, β) = point from the nearest of the surface's points at
    α = ½ over its β knots and their midpoints: a few evaluations, where
    ``GeomAPI_ProjectPointOnSurf`` samples the whole surface first (2 ms on a blend of
    64 spans).  A point on the surface has one (α, β) there, so this is the projection.
    """
    target = np.asarray(point, dtype=float)
    x, y, z = target.tolist()
    knots = [surface.VKnot(i) for i in range(1, surface.NbVKnots() + 1)]
    v_first, v_last = knots[0], knots[-1]
    starts = knots + [0.5 * (a + b) for a, b in zip(knots[:-1], knots[1:])]

    def gap(beta: float) -> float:
        p = surface.Value(0.5, beta)
        return (p.X() - x) ** 2 + (p.Y() - y) ** 2 + (p.Z() - z) ** 2

    alpha, beta = 0.5, min(starts, key=gap)
    where, d_alpha, d_beta = gp_Pnt(), gp_Vec(), gp_Vec()
    for _ in range(30):
        surface.D1(alpha, beta, where, d_alpha, d_beta)
        miss = target - np.array(where.Coord())
        if float(np.linalg.norm(miss)) <= tol:
            return alpha, beta
        jacobian = np.array([d_alpha.Coord(), d_beta.Coord()]).T  # (3, 2)
        step = np.linalg.lstsq(jacobian, miss, rcond=None)[0]
        alpha = min(max(alpha + float(step[0]), 0.0), 1.0)
        beta = min(max(beta + float(step[1]), v_first), v_last)
    return None


def _crossing(surface: Geom_BSplineSurface, cut: Sequence[TopoDS_Edge]):
    """Where one end's cut curve crosses a blend's strip: (β at α = 0, β at α = 1, the
    edge, whether its parameter runs from α = 0), from its pcurve on the blend; None
    unless the cut is one edge with a pcurve there running from side to side."""
    if len(cut) != 1:
        return None
    edge = cut[0]
    pcurve = BRep_Tool.CurveOnSurface_s(edge, surface, TopLoc_Location(), 0.0, 0.0)
    if pcurve is None:
        return None
    first, last = BRep_Tool.Range_s(edge)
    a, b = pcurve.Value(first), pcurve.Value(last)
    if min(abs(a.X()), abs(a.X() - 1.0)) > 1e-6 or min(abs(b.X()), abs(b.X() - 1.0)) > 1e-6 \
            or abs(abs(a.X() - b.X()) - 1.0) > 1e-6:
        return None  # it does not cross the strip from side to side
    forward = a.X() < b.X()
    beta_p, beta_q = (a.Y(), b.Y()) if forward else (b.Y(), a.Y())
    return beta_p, beta_q, edge, forward


def _linkages_between(blend: BlendFace, cuts: Sequence[Sequence[TopoDS_Edge]]
                      ) -> Optional[Tuple[TopoDS_Edge, TopoDS_Edge]]:
    """A blend's linkage edges cut back to the β range between its two ends' cut curves,
    or None.  The marched spine runs past the chain's ends, so the whole linkage curves
    overhang the end faces; the splitter would intersect the overhangs with the faces
    around them only to throw them away (a quarter of a box edge's split)."""
    if len(cuts) != 2:
        return None
    crossings = [_crossing(blend.surface, cut) for cut in cuts]
    if any(c is None for c in crossings):
        return None
    (p0, q0, *_), (p1, q1, *_) = sorted(crossings, key=lambda c: c[0] + c[1])
    if not (p0 < p1 and q0 < q1):
        return None
    return (BRepBuilderAPI_MakeEdge(blend.surface.UIso(0.0), p0, p1).Edge(),
            BRepBuilderAPI_MakeEdge(blend.surface.UIso(1.0), q0, q1).Edge())


def _straight_linkage(edge: TopoDS_Edge) -> Optional[Tuple[TopoDS_Edge, float, float]]:
    """A linkage edge whose curve is a straight segment run at constant speed (a
    straight edge's blend between planes), as an edge on a ``Geom_Line``, with the map
    of its parameter t = ``scale`` β + ``shift`` from the blend's β; None for any other.

    The curve is a line run at constant speed exactly when its weights are equal and
    its poles lie at their Greville abscissae mapped affinely onto the chord; here to
    round-off (1e-12 of its size).  The General Fuse intersects a line with the planes,
    and with the cut arcs, in closed form: a box edge's split of its four faces costs
    about a quarter less than with the 9-pole cubic.  The edge keeps the range it had,
    mapped, and its tolerance.
    """
    curve = BRep_Tool.Curve_s(edge, 0.0, 1.0)
    if curve is None or curve.DynamicType().Name() != "Geom_BSplineCurve" or curve.IsPeriodic():
        return None
    k0, k1 = curve.FirstParameter(), curve.LastParameter()
    ends = [np.array(curve.Value(t).Coord()) for t in (k0, 0.5 * (k0 + k1), k1)]
    if np.linalg.norm(ends[1] - 0.5 * (ends[0] + ends[2])) > 1e-9 * max(1.0, float(np.abs(ends[0]).max())):
        return None  # its middle is not halfway (a ring's linkage): no need to read its poles
    n, degree = curve.NbPoles(), curve.Degree()
    weights = np.array([curve.Weight(i) for i in range(1, n + 1)])
    if np.abs(weights - weights[0]).max() > 1e-15 * weights[0]:
        return None
    poles = _poles(curve)
    knots = _knot_vector_of_curve(curve)
    abscissae = greville(knots, degree, n)
    start, end = poles[0], poles[-1]
    length = float(np.linalg.norm(end - start))
    if length <= 0.0 or not (abscissae[0] == k0 and abscissae[-1] == k1):
        return None
    on_chord = start + np.outer((abscissae - k0) / (k1 - k0), end - start)
    if np.linalg.norm(poles - on_chord, axis=1).max() > 1e-12 * max(1.0, float(np.abs(poles).max())):
        return None
    scale = length / (k1 - k0)
    shift = -scale * k0
    first, last = BRep_Tool.Range_s(edge)
    line = Geom_Line(gp_Pnt(*start.tolist()), gp_Dir(*((end - start) / length).tolist()))
    maker = BRepBuilderAPI_MakeEdge(line, scale * first + shift, scale * last + shift)
    if not maker.IsDone():
        return None
    made = maker.Edge()
    BRep_Builder().UpdateEdge(made, BRep_Tool.Tolerance_s(edge))
    return made, scale, shift


def _knot_vector_of_curve(curve) -> FloatArray:
    """A B-spline curve's knots, each repeated by its multiplicity, shape (m,)."""
    count = curve.NbKnots()
    return np.repeat([curve.Knot(i) for i in range(1, count + 1)],
                     [curve.Multiplicity(i) for i in range(1, count + 1)])


def _trimmed_blend(blend: BlendFace, cuts: Sequence[Sequence[TopoDS_Edge]], inside_point: FloatArray,
                   ) -> Optional[TopoDS_Face]:
    """The piece of the blend between its cut curves, built from their pcurves.

    The blend's parameters are α ∈ [0, 1] across and β along; each end's cut curve
    crosses the strip from α = 0 to α = 1.  The piece that holds the inside point is
    bounded by the cut curve on either side of it (or the blend's own end section where
    one side has none) and the two linkage iso-lines between them.  None when a cut
    curve has no pcurve on the blend or does not cross the strip, or the face built is
    not valid: the caller then splits the blend by the end faces instead.
    """
    surface = blend.surface
    found = _blend_parameters(surface, inside_point)
    if found is None:  # not on the surface: the nearest point, found by OCCT's global search
        projector = GeomAPI_ProjectPointOnSurf(gp_Pnt(*np.asarray(inside_point, dtype=float).tolist()), surface)
        if projector.NbPoints() == 0:
            return None
        found = projector.LowerDistanceParameters()
    beta_in = found[1]
    location = TopLoc_Location()
    crossings = []  # (β at α = 0, β at α = 1, edge, whether its parameter runs from α = 0)
    for cut in cuts:
        crossing = _crossing(surface, cut)
        if crossing is None:
            return None
        crossings.append(crossing)
    v_first, v_last = surface.VKnot(1), surface.VKnot(surface.NbVKnots())
    below = [c for c in crossings if max(c[0], c[1]) < beta_in]
    above = [c for c in crossings if min(c[0], c[1]) > beta_in]
    if len(below) + len(above) != len(crossings) or len(below) > 1 or len(above) > 1:
        return None
    builder = BRep_Builder()

    def section(beta: float) -> Tuple[float, float, TopoDS_Edge, bool]:
        """The blend's own cross section at β (its end where no cut curve bounds it)."""
        edge = BRepBuilderAPI_MakeEdge(surface.VIso(beta), 0.0, 1.0).Edge()
        builder.UpdateEdge(edge, Geom2d_Line(gp_Pnt2d(0.0, beta), gp_Dir2d(1.0, 0.0)), surface, location, 1e-7)
        return beta, beta, edge, True

    low = below[0] if below else section(v_first)
    high = above[0] if above else section(v_last)

    def linkage(alpha: float, beta0: float, beta1: float) -> TopoDS_Edge:
        edge = BRepBuilderAPI_MakeEdge(surface.UIso(alpha), beta0, beta1).Edge()
        builder.UpdateEdge(edge, Geom2d_Line(gp_Pnt2d(alpha, 0.0), gp_Dir2d(0.0, 1.0)), surface, location, 1e-7)
        return edge

    if not (low[0] < high[0] and low[1] < high[1]):
        return None
    # counter-clockwise in (α, β): along the low cut to α = 1, up the Q side, back along
    # the high cut to α = 0, down the P side
    right = linkage(1.0, low[1], high[1])
    left = linkage(0.0, low[0], high[0])
    wire = BRepBuilderAPI_MakeWire()
    for edge, reverse in ((low[2], not low[3]), (right, False), (high[2], high[3]), (left, True)):
        wire.Add(TopoDS.Edge_s(edge.Reversed()) if reverse else edge)
    if not wire.IsDone():
        return None
    maker = BRepBuilderAPI_MakeFace(surface, wire.Wire(), True)
    if not maker.IsDone():
        return None
    face = maker.Face()
    BRepLib.SameParameter_s(face, 1e-7)
    if not BRepCheck_Analyzer(face).IsValid():
        return None
    return face


def _stitched_solid(before: TopoDS_Shape, untouched: Sequence[TopoDS_Face], reached: Sequence[TopoDS_Face],
                    kept: Sequence[TopoDS_Face], blends: Sequence[BlendFace], splitter: BRepAlgoAPI_Splitter,
                    tools: Sequence[TopoDS_Shape], ends: Sequence[_ChainEnd], tol: float,
                    along: Optional[Sequence[Tuple[float, float]]] = None
                    ) -> Optional[Tuple[TopoDS_Shape, List[TopoDS_Face]]]:
    """The solid of the untouched faces, the kept pieces of the split (``reached``) faces
    and the blends bounded by the split's own edges (:func:`_stitched_blend`), and those
    blend faces; no sewing.  The blends' pcurves on the base faces are sharpened
    (:func:`sharpen_pcurves`) before the check, so that it sees the solid as returned.
    None unless every blend can be so bounded and the solid passes
    :func:`valid_where_changed`: the caller sews instead.  ``along``: for each linkage
    tool, the map (scale, shift) of its parameter from β (:func:`_straight_linkage`),
    identity when not given."""
    kept = list(kept)
    along = list(along) if along is not None else [(1.0, 0.0)] * len(tools)
    kept_edges = TopTools_IndexedMapOfShape()
    for face in kept:
        TopExp.MapShapes_s(face, TopAbs_EDGE, kept_edges)
    # the General Fuse turns each piece of a face as the face was: the kept pieces stay as
    # they are, in their faces' shells (were one turned, its shell would not be coherent)
    shells = []
    for shell in subshapes(before, TopAbs_SHELL):
        shell_map = TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(shell, TopAbs_FACE, shell_map)
        shells.append(shell_map)
    shell_of = {}
    for face in reached:
        k = next((k for k, shell_map in enumerate(shells) if shell_map.Contains(face)), -1)
        for piece in _pieces(splitter, face):
            shell_of[hash(piece)] = k
    if any(shell_of.get(hash(face), -1) < 0 for face in kept):
        return None
    faces = []
    for index, blend in enumerate(blends):
        made = _stitched_blend(blend, splitter, kept_edges, tools[2 * index:2 * index + 2],
                               [end for end in ends if end.blend == index], tol, along[2 * index:2 * index + 2])
        if made is None:
            return None
        faces.append(made[0])
        for end, arc in made[1]:  # an end face that does not cover the corner grows over it
            pieces = {hash(piece) for piece in _pieces(splitter, end.face)}
            grown = [(k, _end_face_with_arc(face, arc, end.vertex, tol)) for k, face in enumerate(kept)
                     if hash(face) in pieces]
            grown = [(k, face) for k, face in grown if face is not None]
            if len(grown) != 1:
                return None
            k, face = grown[0]
            shell_of[hash(face)] = shell_of[hash(kept[k])]
            kept[k] = face
    solid = _assembled(before, untouched, faces, [(TopoDS.Face_s(face), shell_of[hash(face)]) for face in kept])
    if solid is None:
        log.debug("the blends bounded by the split's edges do not make a closed shell; sewing instead")
        return None
    # the faces as the solid holds them (turned to match their neighbours)
    in_solid = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(solid, TopAbs_FACE, in_solid)
    faces = [TopoDS.Face_s(in_solid.FindKey(in_solid.FindIndex(face))) for face in faces]
    for face in faces:  # before the check, which then sees the pcurves the solid keeps
        sharpen_pcurves(solid, face)
    if not valid_where_changed(solid, before, shells_known=True):
        log.debug("the blends bounded by the split's edges do not make a valid solid; sewing instead")
        return None
    return solid, faces


def _arc_between(cut: TopoDS_Edge, first: TopoDS_Vertex, last: TopoDS_Vertex, surface: Geom_BSplineSurface
                 ) -> Optional[TopoDS_Edge]:
    """A cut curve made an edge from vertex ``first`` (at its first parameter) to ``last``,
    with its pcurve on the blend's ``surface``; None if a vertex is not at its end within
    the vertex's tolerance, or the cut has no pcurve there."""
    t0, t1 = BRep_Tool.Range_s(cut)
    curve = BRep_Tool.Curve_s(cut, 0.0, 1.0)
    if curve is None:
        return None
    for vertex, t in ((first, t0), (last, t1)):
        if BRep_Tool.Pnt_s(vertex).Distance(curve.Value(t)) > BRep_Tool.Tolerance_s(vertex):
            return None
    location = TopLoc_Location()
    pcurve = BRep_Tool.CurveOnSurface_s(cut, surface, location, t0, t1)
    maker = BRepBuilderAPI_MakeEdge(curve, first, last, t0, t1)
    if pcurve is None or not maker.IsDone():
        return None
    arc = maker.Edge()
    builder = BRep_Builder()
    builder.UpdateEdge(arc, BRep_Tool.Tolerance_s(cut))
    builder.UpdateEdge(arc, pcurve, surface, location, BRep_Tool.Tolerance_s(cut))
    return arc


def _end_face_with_arc(face: TopoDS_Face, arc: TopoDS_Edge, corner: TopoDS_Vertex, tol: float
                       ) -> Optional[TopoDS_Face]:
    """An end face grown over the corner a cap would fill: the two edges of its boundary
    that run from the arc's ends to the chain's end vertex (``corner``) replaced by the
    arc, which gets its pcurve on the face's plane.  This is the face the cap and the end
    face make when merged, with every other edge as it was; None when the face is not a
    plane or its boundary does not go so."""
    pcurve = _planar_pcurve(arc, face)
    if pcurve is None:
        return None
    a, b = TopExp.FirstVertex_s(arc), TopExp.LastVertex_s(arc)
    wires, found = [], 0
    for wire in subshapes(face, TopAbs_WIRE):
        explorer = BRepTools_WireExplorer(TopoDS.Wire_s(wire), face)
        edges = []
        while explorer.More():
            edges.append(explorer.Current())
            explorer.Next()
        n = len(edges)
        for k in range(n):
            e1, e2 = edges[k], edges[(k + 1) % n]
            start, middle, end = TopExp.FirstVertex_s(e1, True), TopExp.LastVertex_s(e1, True), \
                TopExp.LastVertex_s(e2, True)
            if n > 2 and {start.IsSame(a), start.IsSame(b)} == {True, False} and \
                    end.IsSame(b if start.IsSame(a) else a) and distance(middle, corner) < tol:
                found += 1
                edge = arc if start.IsSame(a) else TopoDS.Edge_s(arc.Oriented(TopAbs_REVERSED))
                edges = edges[k + 2:] + edges[:k] + [edge] if k + 1 < n else edges[1:k] + [edge]
                break
        else:
            wires.append(wire)
            continue
        wires.append(closed_wire(edges, chained=False))  # as the face's own wire ran, the arc in place
    if found != 1:
        return None
    builder = BRep_Builder()
    builder.UpdateEdge(arc, pcurve, face, BRep_Tool.Tolerance_s(arc))
    grown = TopoDS.Face_s(face.EmptyCopied())
    for wire in wires:
        builder.Add(grown, wire)
    return grown


def _pieces(splitter: BRepAlgoAPI_Splitter, shape: TopoDS_Shape) -> List[TopoDS_Shape]:
    """What the split made of a sub-shape of its input: its images, or itself."""
    return list_items(splitter.Modified(shape)) or [shape]


def _images(splitter: BRepAlgoAPI_Splitter, edge: TopoDS_Edge, result_edges: TopTools_IndexedMapOfShape
            ) -> List[TopoDS_Edge]:
    """The edges of the split's result that a tool edge became (itself when not split),
    each forward along its curve."""
    found = _pieces(splitter, edge)
    return [TopoDS.Edge_s(e.Oriented(TopAbs_FORWARD)) for e in found if result_edges.Contains(e)]


def _stitched_blend(blend: BlendFace, splitter: BRepAlgoAPI_Splitter, result_edges: TopTools_IndexedMapOfShape,
                    linkages: Sequence[TopoDS_Edge], ends: Sequence[_ChainEnd], tol: float,
                    along: Sequence[Tuple[float, float]] = ((1.0, 0.0), (1.0, 0.0))
                    ) -> Optional[Tuple[TopoDS_Face, List[Tuple[_ChainEnd, TopoDS_Edge]]]]:
    """The blend's face bounded by the very edges the split left on the faces around it:
    the images of its linkage curves and of its cut curves, so that it shares them with
    the split faces and nothing needs sewing; and at each end whose face does not cover
    the corner (where a cap goes), the cut curve made an edge between the linkage
    pieces' end vertices (the split drops it: it lies on no face yet), for the end face
    to take (:func:`_end_face_with_arc`).

    In the blend's parameters (α across, β along) the face runs counter-clockwise: along
    the low end (its cut curve, or for a closed chain the blend's own seam at the first
    β) to α = 1, up the Q side (the images of ``linkages[1]``, ordered by β, which is
    their curve's parameter), back along the high end, down the P side.  Each edge gets
    its exact pcurve on the blend (the linkage pieces lie on iso-lines α = 0 and 1);
    a linkage on a line (:func:`_straight_linkage`) has its parameter t = scale β + shift
    (``along``, one map per side), and its pieces' pcurves run β = (t − shift) / scale.
    None when the pieces do not chain up through shared vertices, when the chain has
    other than two ends, or a piece is not where its parameters say it is: the caller
    sews the blend in then.
    """
    surface = blend.surface
    location = TopLoc_Location()
    builder = BRep_Builder()
    sides = []
    for alpha, linkage, (scale, shift) in zip((0.0, 1.0), linkages, along):
        pieces = sorted(_images(splitter, linkage, result_edges), key=lambda e: BRep_Tool.Range_s(e)[0])
        if not pieces:
            return None
        for before, after in zip(pieces[:-1], pieces[1:]):
            if not TopExp.LastVertex_s(before).IsSame(TopExp.FirstVertex_s(after)):
                return None
        for piece in pieces:  # each still on its iso-line, in its parameter (β, or t = scale β + shift)
            b0, b1 = BRep_Tool.Range_s(piece)
            curve = BRep_Tool.Curve_s(piece, 0.0, 1.0)
            middle = 0.5 * (b0 + b1)
            if curve is None or curve.Value(middle).Distance(surface.Value(alpha, (middle - shift) / scale)) > tol:
                return None
        sides.append(pieces)
    ends_made = []  # (edge, whether it runs from α = 0) at the low and the high end
    arcs: List[Tuple[_ChainEnd, TopoDS_Edge]] = []
    if not ends:
        seam_edge = closed_blend_seam(surface, TopExp.FirstVertex_s(sides[0][0]), TopExp.FirstVertex_s(sides[1][0]))
        if seam_edge is None:
            return None
        ends_made = [(seam_edge, True), (seam_edge, True)]
        if not all(TopExp.FirstVertex_s(side[0]).IsSame(TopExp.LastVertex_s(side[-1])) for side in sides):
            return None
    elif len(ends) == 2:
        crossings = [_crossing(surface, end.cut) for end in ends]
        if any(c is None for c in crossings):
            return None
        ordered = sorted(zip(crossings, ends), key=lambda pair: pair[0][0] + pair[0][1])
        for at_low, ((beta_p, beta_q, edge, forward), end) in zip((True, False), ordered):
            if not end.covered:  # the arc between the linkage pieces' vertices there
                at = (lambda side: TopExp.FirstVertex_s(side[0])) if at_low else \
                    (lambda side: TopExp.LastVertex_s(side[-1]))
                ends_at = (at(sides[0]), at(sides[1])) if forward else (at(sides[1]), at(sides[0]))
                arc = _arc_between(edge, *ends_at, surface)
                if arc is None:
                    return None
                arcs.append((end, arc))
                ends_made.append((arc, forward))
                continue
            images = _images(splitter, edge, result_edges)
            if len(images) != 1:
                return None
            image = images[0]
            if BRep_Tool.CurveOnSurface_s(image, surface, location, 0.0, 0.0) is None:
                first, last = BRep_Tool.Range_s(edge)
                if BRep_Tool.Range_s(image) != (first, last):
                    return None
                builder.UpdateEdge(image, BRep_Tool.CurveOnSurface_s(edge, surface, location, first, last),
                                   surface, location, BRep_Tool.Tolerance_s(image))
            ends_made.append((image, forward))
    else:
        return None
    face = bounded_blend_face(surface, sides, ends_made, along)
    return None if face is None else (face, arcs)


def closed_wire(loop: Sequence[TopoDS_Edge], chained: bool = True):
    """The edges as one closed wire; with ``chained``, None unless it closes through
    shared vertices, each edge ending where the next begins."""
    for this, after in zip(loop, list(loop[1:]) + list(loop[:1])):
        if chained and not TopExp.LastVertex_s(this, True).IsSame(TopExp.FirstVertex_s(after, True)):
            return None
    wire = TopoDS_Wire()
    builder = BRep_Builder()
    builder.MakeWire(wire)
    for edge in loop:
        builder.Add(wire, edge)
    wire.Closed(True)
    return wire


def closed_blend_seam(surface: Geom_BSplineSurface, first_p: TopoDS_Vertex, first_q: TopoDS_Vertex
                      ) -> Optional[TopoDS_Edge]:
    """The seam of a blend closed along β: its cross section at the first β, from the
    vertex on the P side to the one on the Q side, with its two pcurves (β first and
    last); None where the surface is not closed along β or the edge cannot be made."""
    if not surface.IsVClosed():
        return None
    v_first, v_last = surface.VKnot(1), surface.VKnot(surface.NbVKnots())
    seam = BRepBuilderAPI_MakeEdge(surface.VIso(v_first), first_p, first_q, 0.0, 1.0)
    if not seam.IsDone():
        return None
    seam_edge = seam.Edge()
    BRep_Builder().UpdateEdge(seam_edge, Geom2d_Line(gp_Pnt2d(0.0, v_first), gp_Dir2d(1.0, 0.0)),
                              Geom2d_Line(gp_Pnt2d(0.0, v_last), gp_Dir2d(1.0, 0.0)), surface, TopLoc_Location(),
                              1e-7)
    return seam_edge


def bounded_blend_face(surface: Geom_BSplineSurface, sides: Sequence[Sequence[TopoDS_Edge]],
                       ends_made: Sequence[Tuple[TopoDS_Edge, bool]],
                       along: Sequence[Tuple[float, float]] = ((1.0, 0.0), (1.0, 0.0))) -> Optional[TopoDS_Face]:
    """The blend face bounded counter-clockwise in (α, β) by its low end, the Q side's
    pieces (``sides[1]``, forward along β), its high end and the P side's pieces
    reversed; each end an (edge, whether it runs from α = 0), or (a tuple of edges
    running one after another across, whether they run from α = 0: a setback mitre and
    the cut beside it).  The pieces get their exact pcurves on the blend (iso-lines
    α = 0 and 1; ``along`` as in :func:`_stitched_blend`).  None when the loop does not
    close through shared vertices."""
    location = TopLoc_Location()
    builder = BRep_Builder()
    for alpha, side, (scale, shift) in zip((0.0, 1.0), sides, along):
        for piece in side:
            if (scale, shift) == (1.0, 0.0):
                pcurve = Geom2d_Line(gp_Pnt2d(alpha, 0.0), gp_Dir2d(0.0, 1.0))
            else:  # β = (t − shift) / scale along the piece: one linear span
                pcurve = _iso_segment(alpha, *BRep_Tool.Range_s(piece), scale, shift)
            builder.UpdateEdge(piece, pcurve, surface, location, BRep_Tool.Tolerance_s(piece))

    def across(end, forward: bool, from_p: bool) -> List[TopoDS_Edge]:  # the end's edges run from P if from_p
        edges = list(end) if isinstance(end, tuple) else [end]
        return edges if forward == from_p else [TopoDS.Edge_s(e.Reversed()) for e in reversed(edges)]

    (low, low_forward), (high, high_forward) = ends_made
    loop = across(low, low_forward, True)
    loop += sides[1]
    loop += across(high, high_forward, False)
    loop += [TopoDS.Edge_s(e.Reversed()) for e in reversed(sides[0])]
    wire = closed_wire(loop)
    if wire is None:
        return None
    face = TopoDS_Face()
    builder.MakeFace(face, surface, location, 1e-7)
    builder.Add(face, wire)
    return face


def _iso_segment(alpha: float, t0: float, t1: float, scale: float, shift: float):
    """The pcurve (α, (t − shift) / scale) for t in [t0, t1] on a blend: a degree-1
    B-spline, exact (an affine map of t)."""
    poles = TColgp_Array1OfPnt2d(1, 2)
    knots = TColStd_Array1OfReal(1, 2)
    mults = TColStd_Array1OfInteger(1, 2)
    for i, t in ((1, t0), (2, t1)):
        poles.SetValue(i, gp_Pnt2d(alpha, (t - shift) / scale))
        knots.SetValue(i, t)
        mults.SetValue(i, 2)
    return Geom2d_BSplineCurve(poles, knots, mults, 1)


def _check_cut_across(shape: TopoDS_Shape, blend: BlendFace, cut: Sequence[TopoDS_Edge], end_face: TopoDS_Face,
                      base_faces: Sequence[TopoDS_Face], corner: FloatArray, tol: float, where: str
                      ) -> List[FloatArray]:
    """TopologyError where the end face's surface does not end the blend at the vertex:

    - no cut curve reaches one of the blend's sides (α = 0, on P, or α = 1, on Q) within
      the reach of its surface: an end face nearly along a base face (a polygon's side
      turned a few degrees from the next) cuts the blend along its length instead of
      across it.  Curves without a pcurve on the blend are not judged;
    - else, a cut curve ends more than 10 ``tol`` from the end face and from both base
      faces: the end face is narrower than the blend (a wedge's narrow top), and the
      blend would run on into the faces beyond it (on the fuzz's valid calls the cut
      curves end within 1e-10 of one of those faces; on these, 0.02 to 5 away).

    Both would otherwise fail later, as an open sewn shell or a cap's side not found.
    Returns the cut curves' ends that lie off the end face (on a base face: where a cap
    will fill the corner, :func:`_check_covered_end` judges them when none does)."""
    reached = _sides_reached(blend.surface, cut)
    if reached is None:
        return []
    table = adjacency(shape)
    at = f"{where}: the end face at {np.round(corner, 6).tolist()} (face {table.face_index(end_face)})"
    if reached != {0, 1}:
        angle, index = _sharpest_meeting(end_face, base_faces, corner, table)
        raise TopologyError(
            f"{at} does not cut the blend from side to side: it meets face {index} at {angle:.2g}°, and within "
            f"the blend's reach its surface crosses {'only one' if reached else 'neither'} of the blend's two "
            f"sides.  At that angle a cut across the blend runs about "
            f"{1.0 / math.tan(math.radians(max(angle, 1e-6))):.3g} times the radius along it: pass a larger margin "
            f"(how far the blend runs past the edge's end; the radius by default) with a law small enough for the "
            f"end face to hold that cut, or fillet the next edge in the same chain (a corner there: not supported "
            f"yet)"
        )
    off_end = []
    for edge in cut:
        curve = BRepAdaptor_Curve(edge)
        for t in (curve.FirstParameter(), curve.LastParameter()):
            at_end = curve.Value(t)
            # the cut lies on the end face's surface, so the classifier's projection onto it
            # is the point itself: on the face, or not (a quarter of a distance's cost)
            if BRepClass_FaceClassifier(end_face, at_end, 10.0 * tol).State() in (TopAbs_IN, TopAbs_ON):
                continue
            point = np.array(at_end.Coord())
            off_end.append(point)
            vertex = point_vertex(point)
            if any(distance(face, vertex) <= 10.0 * tol for face in base_faces):
                continue
            gap = min(distance(face, vertex) for face in (end_face, *base_faces))
            if gap > 10.0 * tol:
                said = _overrun(gap, point, "it and the edge's faces")
                raise TopologyError(f"{at} {said} — use a smaller law")
    return off_end


def _check_covered_end(shape: TopoDS_Shape, end_face: TopoDS_Face, off_end: Sequence[FloatArray],
                       corner: FloatArray, tol: float, where: str) -> None:
    """TopologyError where the end face covers the corner between the vertex and the cut
    curve (that corner goes, no cap fills it) but a cut curve ends off the end face, on a
    base face (``off_end``, from :func:`_check_cut_across`): the end face is narrower than
    the blend, whose side on that base face would run on past the end face's edge there
    (a star prism's short side beside its bottom edge's end: the General Fuse left the
    bottom face unsplit and the sewn shell open)."""
    for point in off_end:
        gap = distance(end_face, point_vertex(point))
        if gap > 10.0 * tol:
            said = _overrun(gap, point, "it, along the face the blend runs on")
            raise TopologyError(f"{where}: the end face at {np.round(corner, 6).tolist()} "
                                f"(face {adjacency(shape).face_index(end_face)}) {said} — use a smaller law")


def _overrun(gap: float, point: FloatArray, beyond: str) -> str:
    """How an end face narrower than the blend is said: its surface cuts the blend ``gap``
    beyond ``beyond``, at ``point``."""
    return (f"is narrower than the blend there: its surface cuts the blend {gap:.3g} beyond {beyond}, at "
            f"{np.round(point, 6).tolist()}, so the blend would run on into the faces beyond (an end across "
            f"several faces is not supported yet)")


def _sides_reached(surface: Geom_BSplineSurface, cut: Sequence[TopoDS_Edge]) -> Optional[set]:
    """The blend's sides (0: α = 0, 1: α = 1) the cut curves' ends lie on, by their
    pcurves on the blend; None when a curve has none."""
    reached = set()
    for edge in cut:
        pcurve = BRep_Tool.CurveOnSurface_s(edge, surface, TopLoc_Location(), 0.0, 0.0)
        if pcurve is None:
            return None
        for t in BRep_Tool.Range_s(edge):
            alpha = pcurve.Value(t).X()
            reached.update(side for side, at in ((0, 0.0), (1, 1.0)) if abs(alpha - at) <= 1e-6)
    return reached


def _sharpest_meeting(end_face: TopoDS_Face, base_faces: Sequence[TopoDS_Face], corner: FloatArray, table
                      ) -> Tuple[float, int]:
    """The smallest angle, in degrees, between the end face and a base face at the corner
    (their normals there, either way round), and that base face's index."""
    end_surface = from_face(end_face)
    end_normal = end_surface.normal(end_surface.project(corner).uv)
    angles = []
    for base in base_faces:
        surface = from_face(base)
        angle = math.degrees(angle_between(end_normal, surface.normal(surface.project(corner).uv)))
        angles.append((min(angle, 180.0 - angle), table.face_index(base)))
    return min(angles)


def _one_surface(a: TopoDS_Face, b: TopoDS_Face, tol: float) -> bool:
    """Whether two faces lie on one surface, so that it cuts a blend wherever either
    does: the same face, or two planes that coincide (a plate's side face cut in two by
    a boss through it)."""
    if a.IsSame(b):
        return True
    first, second = BRep_Tool.Surface_s(a), BRep_Tool.Surface_s(b)
    if not (isinstance(first, Geom_Plane) and isinstance(second, Geom_Plane)):
        return False
    one, other = first.Pln(), second.Pln()
    return one.Axis().IsParallel(other.Axis(), 1e-12) and one.Distance(other.Location()) <= tol


def _own_cuts(cut: Sequence[TopoDS_Edge], vertex: TopoDS_Vertex, sharing: Sequence[TopoDS_Vertex]
              ) -> List[TopoDS_Edge]:
    """The cut curves of an open chain's end at ``vertex``: where the chain's other end
    vertices in ``sharing`` are cut by the same end face or one on its surface (a post
    through an inclined plate, filleted where it meets the plate's underside, ends on
    both sides on its own end plane; a half boss's foot on a plate's two side faces
    either side of it), the surface cuts the blend at each end, and each end keeps the
    curves nearer to it than to those vertices.  Each end then has its one curve, and the insertion can
    rebuild the faces in place instead of splitting them by the General Fuse."""
    if len(cut) < 2 or not sharing:
        return list(cut)
    return [e for e in cut if all(distance(e, vertex) < distance(e, other) for other in sharing)]


def _missing_cap_sides(shape: TopoDS_Shape, end_face: TopoDS_Face, vertex: TopoDS_Vertex,
                       cut: Sequence[TopoDS_Edge], base_faces: Sequence[TopoDS_Face], tol: float,
                       where: str) -> List[TopoDS_Edge]:
    """At a concave edge: the sides of an end cap that are not edges of the solid yet.

    The cap closes the added material on the end face's surface, from the vertex to the
    blend's cut curve.  Where the end face does not reach along a base face that far (a
    rib's toe on a wider plate) the side runs across the base face: it is the section of
    the end face's surface with that face, trimmed to the vertex and the cut curve's end,
    and it must split the base face too.
    """
    corner = np.array(BRep_Tool.Pnt_s(vertex).Coord())
    ends = []
    for edge in cut:
        curve = BRepAdaptor_Curve(edge)
        ends += [np.array(curve.Value(curve.FirstParameter()).Coord()),
                 np.array(curve.Value(curve.LastParameter()).Coord())]
    sides = []
    for base in base_faces:
        # the cut's end on this base face; of several (more than one cut curve at this end),
        # the one nearest to this corner (each end of a chain that one end face cuts at both
        # has its own curve: _own_cuts)
        on_base = [p for p in ends if distance(base, point_vertex(p)) < tol]
        end = (min(on_base, key=lambda p: float(np.linalg.norm(p - corner))) if on_base else
               min(ends, key=lambda p: distance(base, point_vertex(p))))
        end_vertex = point_vertex(end)
        existing = [e for e in edges_at_vertex(base, vertex) if distance(e, end_vertex) < tol]
        if existing:
            continue
        curve = _planes_side(end_face, base, corner, end, tol)
        if curve is None:
            section = [e for e in _section_edges(_untrimmed_face(end_face, shape), base)
                       if distance(e, vertex) < tol and distance(e, end_vertex) < tol]
            if not section:
                raise TopologyError(f"{where}: the end cap's side across a base face could not be found: "
                                    f"{_end_overrun(shape, end_face, corner, ends, base_faces, tol)}")
            curve = BRep_Tool.Curve_s(section[0], 0.0, 1.0)
        params = []
        for p in (corner, end):
            projector = GeomAPI_ProjectPointOnCurve(gp_Pnt(*p.tolist()), curve)
            if projector.NbPoints() == 0:
                raise TopologyError(f"{where}: the end cap's side does not pass the cut curve's end")
            params.append(projector.LowerDistanceParameter())
        maker = BRepBuilderAPI_MakeEdge(curve, min(params), max(params))
        if not maker.IsDone():
            raise TopologyError(f"{where}: the end cap's side could not be made")
        sides.append(maker.Edge())
    return sides


def _planes_side(end_face: TopoDS_Face, base: TopoDS_Face, corner: FloatArray, end: FloatArray, tol: float):
    """The line a cap's side runs along where the end face and the base face are planes:
    their surfaces' line of intersection (``BRepAlgoAPI_Section`` of the two costs a
    millisecond and more), when it passes within ``tol`` of the corner and of the cut's
    end and the segment between them lies in the base face (it meets the face's boundary
    only at its ends, :meth:`~cq_vrfillet.surfaces.occt.FaceTrim.segment_clear`, and its
    middle is on the face: what the section's one edge through both points says).  None
    otherwise: the section decides."""
    planes = [BRep_Tool.Surface_s(face) for face in (end_face, base)]
    if not all(isinstance(plane, Geom_Plane) for plane in planes):
        return None
    normals = [np.array(plane.Position().Direction().Coord()) for plane in planes]
    along = np.cross(*normals)
    length = float(np.linalg.norm(along))
    if length < 1e-9:
        return None  # parallel planes
    along /= length
    for p in (corner, end):  # on both planes, within tol
        if any(abs(float((p - np.array(plane.Location().Coord())) @ n)) > tol for plane, n in zip(planes, normals)):
            return None
    chord = end - corner
    if float(np.linalg.norm(chord - (chord @ along) * along)) > tol:
        return None
    surface = from_face(base)
    uv = surface.project_points(np.array([corner, end]), np.zeros((2, 2)))
    if surface.trim is None or surface.trim.segment_clear(tuple(uv[0]), tuple(uv[1]), tol) is not True:
        return None
    if not surface.contains(0.5 * (uv[0] + uv[1])):
        return None
    return Geom_Line(gp_Pnt(*corner.tolist()), gp_Dir(*along.tolist()))


def _end_overrun(shape: TopoDS_Shape, end_face: TopoDS_Face, corner: FloatArray, ends: Sequence[FloatArray],
                 base_faces: Sequence[TopoDS_Face], tol: float) -> str:
    """Why an end cap's side could not be found, in words: where the end face's surface
    cuts the blend outside the end face (an end face narrower than the blend, such as a
    wedge's narrow top; or one nearly along a base face, such as a polygon's side turned
    a few degrees), and the angle it meets a base face at when that is small."""
    table = adjacency(shape)
    gaps = [distance(end_face, point_vertex(p)) for p in ends]
    k = int(np.argmax(gaps))
    said = []
    if gaps[k] > tol:
        said.append(f"the end face (face {table.face_index(end_face)}) {_overrun(gaps[k], ends[k], 'the face')}")
    angle, index = _sharpest_meeting(end_face, base_faces, corner, table)
    if angle < 15.0:
        said.append(f"it meets face {index} at {angle:.2g}°, nearly along the blend")
    return "; ".join(said or ["the end face's surface does not cross that base face between the vertex and the "
                              "cut curve"]) + " — use a smaller law"


def _edge_midpoint(edge: TopoDS_Edge) -> TopoDS_Vertex:
    curve = BRepAdaptor_Curve(edge)
    mid = curve.Value(0.5 * (curve.FirstParameter() + curve.LastParameter()))
    return point_vertex(np.array(mid.Coord()))


def _caps(split: TopoDS_Shape, end_faces: Sequence[TopoDS_Face], vertices: Sequence[TopoDS_Vertex],
          blend_piece: TopoDS_Face, mids: Sequence[TopoDS_Vertex], tol: float, where: str) -> List[TopoDS_Face]:
    """At a concave edge: the faces filling each end face's corner up to the blend's cut curve.

    Each cap lies on the end face's surface and is bounded by the blend's cut curve and
    the two pieces of the end face's boundary between the cut curve and the vertex.
    """
    caps = []
    blend_edges = subshapes(blend_piece, TopAbs_EDGE)
    for end_face, vertex in zip(end_faces, vertices):
        surface = BRep_Tool.Surface_s(end_face)
        corner = point_vertex(np.array(BRep_Tool.Pnt_s(vertex).Coord()))
        arc = [e for e in blend_edges if _on_surface(e, end_face, tol)]
        if len(arc) > 1:  # both ends of the chain cut by one end face: this corner's cut is the nearer
            arc = [min(arc, key=lambda e: distance(e, corner))]
        arc_ends = subshapes(arc[0], TopAbs_VERTEX) if len(arc) == 1 else []
        sides = [e for e in subshapes(split, TopAbs_EDGE)
                 if _ends_at(e, corner, tol) and any(_ends_at(e, a, tol) for a in arc_ends)
                 and _on_surface(e, end_face, tol) and all(distance(e, mid) > tol for mid in mids)]
        if len(arc) != 1 or len(sides) != 2:
            raise TopologyError(f"{where}: could not close the corner at an end face "
                                f"({len(arc)} cut curves, {len(sides)} sides)")
        wire = BRepBuilderAPI_MakeWire()
        for e in (arc[0], *sides):
            wire.Add(e)
        if not wire.IsDone():
            raise TopologyError(f"{where}: the corner cap's boundary does not close")
        face = BRepBuilderAPI_MakeFace(surface, wire.Wire(), True)
        if not face.IsDone():
            raise TopologyError(f"{where}: the corner cap face could not be made")
        caps.append(face.Face())
    return caps


def _ends_at(edge: TopoDS_Edge, point: TopoDS_Vertex, tol: float) -> bool:
    """Whether one of the edge's vertices lies at ``point`` (the split may have renewed it)."""
    return any(distance(v, point) < tol for v in subshapes(edge, TopAbs_VERTEX))


def _on_surface(edge: TopoDS_Edge, face: TopoDS_Face, tol: float) -> bool:
    curve = BRepAdaptor_Curve(edge)
    surface = BRep_Tool.Surface_s(face)
    for frac in (0.25, 0.5, 0.75):
        p = curve.Value(curve.FirstParameter() + frac * (curve.LastParameter() - curve.FirstParameter()))
        proj = GeomAPI_ProjectPointOnSurf(p, surface)
        if proj.NbPoints() == 0 or proj.LowerDistance() > tol:
            return False
    return True


def _same_spline(a: Geom_BSplineSurface, b: Geom_BSplineSurface) -> bool:
    """Whether two B-spline surfaces are one surface, as far as a cheap look tells: the same
    pole counts, knot counts and corner poles (a blend surface keeps its own through
    sewing, so equality here is exact)."""
    nu, nv = a.NbUPoles(), a.NbVPoles()
    if (nu, nv, a.NbUKnots(), a.NbVKnots()) != (b.NbUPoles(), b.NbVPoles(), b.NbUKnots(), b.NbVKnots()):
        return False
    return all(a.Pole(i, j).IsEqual(b.Pole(i, j), 0.0) for i, j in ((1, 1), (nu, nv), (1, nv), (nu, 1)))


def _blend_face(faces: Sequence[TopoDS_Face], inside: TopoDS_Vertex, tol: float,
                surface: Optional[Geom_BSplineSurface]):
    """The face of a solid that is a given blend: found by its surface when known (exact and
    cheap), else as the B-spline face through the blend's inside point; None if neither."""
    splines = []
    for face in faces:
        geometry = BRep_Tool.Surface_s(face)
        if geometry.DynamicType().Name() == "Geom_BSplineSurface":
            splines.append((face, geometry))
    if surface is not None:
        for face, geometry in splines:
            if _same_spline(geometry, surface):
                return face
    return next((face for face, _ in splines if _touches(face, inside, tol)), None)
