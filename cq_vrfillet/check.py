"""The continuity check: position gap and normal angle across the tangent edges of a B-rep.

A blend face meets its base faces along *tangent edges*: edges shared by two faces
whose normals agree there.  Along such an edge both faces should reach the same
points (G0) with the same normal (G1).  :func:`continuity` measures both from the
B-rep as it is stored, not from the edge's 3-D curve: at each sample parameter t
of the edge, each face's surface is evaluated *through its own pcurve* of the edge,

    x_F(t) = S_F(c_F(t)),   n_F(t) = ±(∂S_F/∂u × ∂S_F/∂v)/|…|   at c_F(t),

the sign following the face's orientation in the shape (so the two outward normals
of a solid agree across a tangent edge), and reports

    gap(t)   = |x_F1(t) − x_F2(t)|          (model units)
    angle(t) = ∠(n_F1(t), n_F2(t))           (radians, atan2 form: exact near 0)

per edge (its maximum over the samples) and worst over the shape.  It reads any
B-rep, so it judges fillets made by other systems as well as ours::

    import cadquery as cq
    from cq_vrfillet.check import continuity
    report = continuity(cq.importers.importStep("part.step").val())
    report.ok, report.worst_gap, report.worst_angle

An edge is *tangent* when the normals at its parameter midpoint agree within
``tangent_angle``; other two-face edges are sharp and only counted.  Seam edges (one
face on both sides), degenerate edges (a cone's apex, a sphere's pole), free edges
(one face) and non-manifold edges (three faces or more) are skipped and listed.

Edge and face indices are positions in ``TopExp.MapShapes`` order (1-based there,
0-based here), which is the order of CadQuery's ``shape.Edges()`` / ``shape.Faces()``.

The radius-law residual |r − law(θ)| of our own blend faces, measured on cross
sections along the blend, will fill :attr:`ContinuityReport.law_residuals` once blend
faces record their law; for now that section is always empty.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import operator
from dataclasses import dataclass, field
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np

from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.BRepTools import BRepTools
from OCP.Geom import Geom_BSplineSurface
from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
from OCP.GeomAbs import GeomAbs_SurfaceType
from OCP.GeomLProp import GeomLProp_SLProps
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_REVERSED
from OCP.TopExp import TopExp
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_IndexedMapOfShape
from OCP.TopoDS import TopoDS, TopoDS_Shape
from OCP.gp import gp_Pnt, gp_Vec

from .brep import pcurve_adaptor
from .errors import SelectionError
from .records import recorded_law

__all__ = ["EdgeContinuity", "SkippedEdge", "ContinuityReport", "continuity", "edge_index", "BallSide", "ball_sides"]

log = logging.getLogger("cq_vrfillet")

DEFAULT_TANGENT_ANGLE = math.radians(5.0)
DEFAULT_SAMPLES = 32
DEFAULT_GAP_LIMIT = 1e-7
DEFAULT_ANGLE_LIMIT = 1e-6
DEFAULT_LAW_LIMIT = 1e-7
DEFAULT_LAW_SECTIONS = 33

_SURFACE_NAMES = {
    GeomAbs_SurfaceType.GeomAbs_Plane: "plane",
    GeomAbs_SurfaceType.GeomAbs_Cylinder: "cylinder",
    GeomAbs_SurfaceType.GeomAbs_Cone: "cone",
    GeomAbs_SurfaceType.GeomAbs_Sphere: "sphere",
    GeomAbs_SurfaceType.GeomAbs_Torus: "torus",
    GeomAbs_SurfaceType.GeomAbs_BezierSurface: "bezier",
    GeomAbs_SurfaceType.GeomAbs_BSplineSurface: "bspline",
    GeomAbs_SurfaceType.GeomAbs_SurfaceOfRevolution: "revolution",
    GeomAbs_SurfaceType.GeomAbs_SurfaceOfExtrusion: "extrusion",
    GeomAbs_SurfaceType.GeomAbs_OffsetSurface: "offset",
}

# A normal is undefined where |S_u × S_v| falls below this fraction of |S_u|·|S_v|.
_SINGULAR_NORMAL = 1e-12


@dataclass(frozen=True)
class EdgeContinuity:
    """The measured continuity of one tangent edge.

    Attributes:
        index: the edge's position in the shape's edge list (0-based, MapShapes order).
        midpoint: the edge's 3-D curve at its parameter midpoint, shape (3,), model units.
        faces: the positions of its two faces in the shape's face list.
        surface_types: the two faces' surface kinds ("plane", "cylinder", "torus", ...).
        max_gap: the largest |x_F1 − x_F2| over the samples, model units.
        max_angle: the largest angle between the two oriented normals, radians.
        samples: how many parameters were sampled (a sample at a singular normal
            counts for the gap only).
        tolerance: the edge's B-rep tolerance (``BRep_Tool.Tolerance``), model units.
        same_parameter: whether the edge is flagged SameParameter; when it is not, the
            two pcurves are sampled at the same fractions of their own ranges.
    """

    index: int
    midpoint: Tuple[float, float, float]
    faces: Tuple[int, int]
    surface_types: Tuple[str, str]
    max_gap: float
    max_angle: float
    samples: int
    tolerance: float
    same_parameter: bool

    def to_dict(self) -> Dict[str, Any]:
        return {
            "index": self.index,
            "midpoint": list(self.midpoint),
            "faces": list(self.faces),
            "surface_types": list(self.surface_types),
            "max_gap": self.max_gap,
            "max_angle": self.max_angle,
            "samples": self.samples,
            "tolerance": self.tolerance,
            "same_parameter": self.same_parameter,
        }


@dataclass(frozen=True)
class SkippedEdge:
    """An edge the check did not measure, and why.

    ``reason`` is one of "seam", "degenerate", "free" (one face), "non-manifold"
    (three faces or more), or "unevaluable: <message>" when OCCT could not give a
    pcurve or a surface point.
    """

    index: int
    reason: str
    faces: Tuple[int, ...] = ()

    def to_dict(self) -> Dict[str, Any]:
        return {"index": self.index, "reason": self.reason, "faces": list(self.faces)}


@dataclass(frozen=True)
class ContinuityReport:
    """The result of :func:`continuity`.

    Attributes:
        edges: the measured tangent edges, in edge-index order.
        skipped: the edges not measured, with their reasons.
        sharp: how many two-face edges were not tangent (normals apart by more than
            ``tangent_angle`` at the midpoint).
        edges_total: how many edges the shape has.
        edges_considered: how many of them the ``edges`` filter let through.
        worst_gap, worst_gap_edge: the largest gap over all tangent edges and the
            index of its edge (0.0 and None when no edge was measured).
        worst_angle, worst_angle_edge: likewise for the normal angle, radians.
        gap_limit, angle_limit, tangent_angle, samples: the settings used.
        law_residuals: the :class:`LawResidual` of each blend face whose law is
            recorded, in face-index order.
        law_limit: the largest acceptable relative law residual.
    """

    edges: Tuple[EdgeContinuity, ...]
    skipped: Tuple[SkippedEdge, ...]
    sharp: int
    edges_total: int
    edges_considered: int
    worst_gap: float
    worst_gap_edge: Optional[int]
    worst_angle: float
    worst_angle_edge: Optional[int]
    gap_limit: float
    angle_limit: float
    tangent_angle: float
    samples: int
    law_residuals: Tuple[Any, ...] = field(default=())
    law_limit: float = DEFAULT_LAW_LIMIT

    @property
    def ok(self) -> bool:
        """True when the worst gap, the worst angle and every law residual are within
        their limits."""
        return (self.worst_gap <= self.gap_limit and self.worst_angle <= self.angle_limit
                and not self.law_violations)

    @property
    def law_violations(self) -> Tuple[Any, ...]:
        """The blend faces whose recorded law's residual passes ``law_limit``."""
        return tuple(r for r in self.law_residuals if not r.law <= self.law_limit)

    @property
    def violations(self) -> Tuple[EdgeContinuity, ...]:
        """The tangent edges whose gap or angle passes a limit."""
        return tuple(e for e in self.edges if e.max_gap > self.gap_limit or e.max_angle > self.angle_limit)

    def to_dict(self) -> Dict[str, Any]:
        """A JSON-serialisable view (plain dicts, lists, floats, ints, bools, None)."""
        return {
            "ok": self.ok,
            "worst": {
                "gap": self.worst_gap,
                "gap_edge": self.worst_gap_edge,
                "angle": self.worst_angle,
                "angle_edge": self.worst_angle_edge,
            },
            "limits": {"gap": self.gap_limit, "angle": self.angle_limit, "law": self.law_limit},
            "settings": {"tangent_angle": self.tangent_angle, "samples": self.samples},
            "counts": {
                "edges": self.edges_total,
                "considered": self.edges_considered,
                "tangent": len(self.edges),
                "sharp": self.sharp,
                "skipped": len(self.skipped),
                "violations": len(self.violations),
                "law_violations": len(self.law_violations),
            },
            "violations": [e.index for e in self.violations],
            "edges": [e.to_dict() for e in self.edges],
            "skipped": [s.to_dict() for s in self.skipped],
            "law_residuals": [r.to_dict() for r in self.law_residuals],
        }


class _FaceEvaluator:
    """A face's surface with the sign of its oriented normal, built once per face."""

    def __init__(self, face) -> None:
        self.face = face
        self.surface = BRepAdaptor_Surface(face, False)
        self.sign = -1.0 if face.Orientation() == TopAbs_REVERSED else 1.0
        self.kind = _SURFACE_NAMES.get(self.surface.GetType(), "other")
        self._d1 = gp_Pnt(), gp_Vec(), gp_Vec()  # D1's outputs, written over at each call

    def point_and_normal(self, u: float, v: float) -> Tuple[Tuple[float, float, float], Optional[Tuple[float, float, float]]]:
        points, normals = self.points_and_normals([(u, v)])
        return points[0], normals[0]

    def along(self, pcurve, lo: float, hi: float, fractions: Sequence[float]
              ) -> Tuple[List[Tuple[float, float, float]], List[Optional[Tuple[float, float, float]]]]:
        """The points and normals at a pcurve's points at these fractions of its range [lo, hi]."""
        value = pcurve.Value
        return self.points_and_normals([value(lo + fraction * (hi - lo)).Coord() for fraction in fractions])

    def points_and_normals(self, uvs: Iterable[Tuple[float, float]]
                           ) -> Tuple[List[Tuple[float, float, float]], List[Optional[Tuple[float, float, float]]]]:
        """The points and oriented unit normals (None where singular) at parameter pairs.

        gp_Vec's Crossed and Magnitude in Python floats, the same operations in the same
        order (a third of the calls into OCCT: 4080 evaluations a box edge's 30 fillets),
        in one loop: an edge's 32 samples on two faces are most of the check, and a
        Python call a sample was a tenth of it."""
        surface_d1 = self.surface.D1
        p, du, dv = self._d1
        sign, singular, sqrt = self.sign, _SINGULAR_NORMAL, math.sqrt
        points: List[Tuple[float, float, float]] = []
        normals: List[Optional[Tuple[float, float, float]]] = []
        for u, v in uvs:
            surface_d1(u, v, p, du, dv)
            (ux, uy, uz), (vx, vy, vz) = du.Coord(), dv.Coord()
            nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
            size = sqrt(nx * nx + ny * ny + nz * nz)
            points.append(p.Coord())
            if size <= singular * sqrt(ux * ux + uy * uy + uz * uz) * sqrt(vx * vx + vy * vy + vz * vz) \
                    or size == 0.0:
                normals.append(None)
            else:
                s = sign / size
                normals.append((nx * s, ny * s, nz * s))
        return points, normals


def _angle(a: Sequence[float], b: Sequence[float]) -> float:
    """The angle between two unit vectors, atan2(|a×b|, a·b): accurate near 0 and π."""
    cx = a[1] * b[2] - a[2] * b[1]
    cy = a[2] * b[0] - a[0] * b[2]
    cz = a[0] * b[1] - a[1] * b[0]
    return math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz), a[0] * b[0] + a[1] * b[1] + a[2] * b[2])


def _topods(shape: Any) -> TopoDS_Shape:
    topo = getattr(shape, "wrapped", shape)
    if not isinstance(topo, TopoDS_Shape) or topo.IsNull():
        raise SelectionError(f"expected a shape (cq Shape, build123d Shape or TopoDS_Shape), got {type(shape).__name__}")
    return topo


def edge_index(shape: Any, edge: Any) -> int:
    """The 0-based position of ``edge`` in ``shape``'s edge list (``shape.Edges()`` order).

    Raises:
        SelectionError: when the edge is not an edge of the shape.
    """
    edge_map = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(_topods(shape), TopAbs_EDGE, edge_map)
    index = edge_map.FindIndex(_topods(edge))
    if index == 0:
        raise SelectionError("the edge is not an edge of the shape")
    return index - 1


def _selected(edges: Optional[Iterable[Any]], edge_map: TopTools_IndexedMapOfShape) -> List[int]:
    """The 1-based map indices chosen by the ``edges`` filter (all when None)."""
    count = edge_map.Extent()
    if edges is None:
        return list(range(1, count + 1))
    chosen = set()
    for item in edges:
        if hasattr(item, "__index__") and not isinstance(item, bool):   # int, numpy integer
            position = operator.index(item)
            if not 0 <= position < count:
                raise SelectionError(f"edge index {position} out of range: the shape has {count} edges")
            chosen.add(position + 1)
        else:
            index = edge_map.FindIndex(_topods(item))
            if index == 0:
                raise SelectionError(f"edge {item!r} is not an edge of the shape")
            chosen.add(index)
    return sorted(chosen)


def continuity(
    shape: Any,
    *,
    tangent_angle: float = DEFAULT_TANGENT_ANGLE,
    samples: int = DEFAULT_SAMPLES,
    gap_limit: float = DEFAULT_GAP_LIMIT,
    angle_limit: float = DEFAULT_ANGLE_LIMIT,
    edges: Optional[Iterable[Any]] = None,
    law_limit: float = DEFAULT_LAW_LIMIT,
) -> ContinuityReport:
    """Measure G0 and G1 continuity across every tangent edge of a shape, and the radius
    law of every blend face whose law is recorded.

    Args:
        shape: a cq Shape, a build123d Shape or a ``TopoDS_Shape`` (solid, shell,
            compound, ...), e.g. ``cq.importers.importStep(path).val()``.
        tangent_angle: edges whose two oriented face normals, at the edge's parameter
            midpoint, are within this angle (radians) are tangent edges and measured.
        samples: parameters sampled per edge, evenly over its range, ends included (≥ 2).
        gap_limit: the largest acceptable position gap, model units.
        angle_limit: the largest acceptable normal angle, radians.
        edges: optionally restrict the check to these edges: indices into
            ``shape.Edges()`` and/or edge objects of the shape.
        law_limit: the largest acceptable relative law residual |r − law(θ)| / r of a
            blend face whose law is recorded (:mod:`cq_vrfillet.records`).

    Returns:
        A :class:`ContinuityReport`; ``report.ok`` when no limit is passed.

    Example:
        >>> part = cq.Workplane().box(20, 20, 5).edges("|Z").vrfillet(vr.laws.chord(3.0))  # doctest: +SKIP
        >>> continuity(part.val()).law_residuals[0].law < 1e-7  # doctest: +SKIP
        True

    Raises:
        SelectionError: for a non-shape input, a bad edge index or a foreign edge.
        ValueError: for ``samples`` < 2 or a negative angle or limit.
    """
    if int(samples) != samples or samples < 2:
        raise ValueError(f"samples must be an integer ≥ 2, got {samples!r}")
    samples = int(samples)
    for name, value in (("tangent_angle", tangent_angle), ("gap_limit", gap_limit), ("angle_limit", angle_limit),
                        ("law_limit", law_limit)):
        if not value >= 0.0:
            raise ValueError(f"{name} must be ≥ 0, got {value!r}")

    topo = _topods(shape)
    edge_map = TopTools_IndexedMapOfShape()
    face_map = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(topo, TopAbs_EDGE, edge_map)
    TopExp.MapShapes_s(topo, TopAbs_FACE, face_map)
    ancestors = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(topo, TopAbs_EDGE, TopAbs_FACE, ancestors)

    def faces_of(edge) -> List[Tuple[int, Any]]:
        indices: List[int] = []
        for face in (ancestors.FindFromKey(edge) if ancestors.Contains(edge) else []):
            fi = face_map.FindIndex(face) - 1
            if fi not in indices:
                indices.append(fi)
        return [(fi, TopoDS.Face_s(face_map.FindKey(fi + 1))) for fi in indices]

    selection = [(m - 1, TopoDS.Edge_s(edge_map.FindKey(m))) for m in _selected(edges, edge_map)]
    report = _report(selection, faces_of, edge_map.Extent(), tangent_angle, samples, gap_limit, angle_limit)
    residuals = []
    for index in range(face_map.Extent()):
        face = TopoDS.Face_s(face_map.FindKey(index + 1))
        law = recorded_law(face) if is_blend_face(face) else None
        if law is not None:
            residuals.append(_law_residual(index, face, law, DEFAULT_LAW_SECTIONS))
    return dataclasses.replace(report, law_residuals=tuple(residuals), law_limit=float(law_limit))


def edges_continuity(edges: Sequence[Tuple[int, Any]], faces_of, edges_total: int, *,
                     tangent_angle: float = DEFAULT_TANGENT_ANGLE, samples: int = DEFAULT_SAMPLES,
                     gap_limit: float = DEFAULT_GAP_LIMIT, angle_limit: float = DEFAULT_ANGLE_LIMIT
                     ) -> ContinuityReport:
    """:func:`continuity` of some edges of a shape whose maps the caller has: ``edges``
    as (index in the shape's edge list, TopoDS_Edge) pairs, ``faces_of(edge)`` its
    faces in the shape as (index in the face list, TopoDS_Face) pairs, each face once.
    For a filleted part of a thousand faces, the few edges of its blends are measured
    without mapping the whole part again."""
    return _report(edges, faces_of, edges_total, tangent_angle, int(samples), gap_limit, angle_limit)


def _report(selection: Sequence[Tuple[int, Any]], faces_of, edges_total: int, tangent_angle: float,
            samples: int, gap_limit: float, angle_limit: float) -> ContinuityReport:
    """The report over the selected (index, edge) pairs; ``faces_of`` as in :func:`edges_continuity`."""
    evaluators: Dict[int, _FaceEvaluator] = {}
    measured: List[EdgeContinuity] = []
    skipped: List[SkippedEdge] = []
    sharp = 0
    for index, edge in selection:
        if BRep_Tool.Degenerated_s(edge):
            skipped.append(SkippedEdge(index, "degenerate"))
            continue
        faces = faces_of(edge)
        for fi, face in faces:
            if fi not in evaluators:
                evaluators[fi] = _FaceEvaluator(face)
        faces0 = tuple(fi for fi, _ in faces)
        if any(BRep_Tool.IsClosed_s(edge, face) for _, face in faces):
            skipped.append(SkippedEdge(index, "seam", faces0))
            continue
        if len(faces) < 2:
            skipped.append(SkippedEdge(index, "free", faces0))
            continue
        if len(faces) > 2:
            skipped.append(SkippedEdge(index, "non-manifold", faces0))
            continue
        try:
            result = _measure_edge(edge, index, faces0, evaluators.__getitem__, tangent_angle, samples)
        except Exception as exc:  # OCCT raises Standard_Failure subclasses on broken geometry
            log.warning("continuity: edge %d could not be evaluated: %s", index, exc)
            skipped.append(SkippedEdge(index, f"unevaluable: {type(exc).__name__}: {exc}", faces0))
            continue
        if result is None:
            sharp += 1
        else:
            measured.append(result)

    worst_gap_edge = max(measured, key=lambda e: e.max_gap, default=None)
    worst_angle_edge = max(measured, key=lambda e: e.max_angle, default=None)
    return ContinuityReport(
        edges=tuple(measured),
        skipped=tuple(skipped),
        sharp=sharp,
        edges_total=edges_total,
        edges_considered=len(selection),
        worst_gap=worst_gap_edge.max_gap if worst_gap_edge else 0.0,
        worst_gap_edge=worst_gap_edge.index if worst_gap_edge else None,
        worst_angle=worst_angle_edge.max_angle if worst_angle_edge else 0.0,
        worst_angle_edge=worst_angle_edge.index if worst_angle_edge else None,
        gap_limit=float(gap_limit),
        angle_limit=float(angle_limit),
        tangent_angle=float(tangent_angle),
        samples=samples,
    )


def _measure_edge(edge, index: int, face_indices: Sequence[int], evaluator, tangent_angle: float,
                  samples: int) -> Optional[EdgeContinuity]:
    """Sample one two-face edge; None when it is sharp (not tangent at its midpoint)."""
    first_face, second_face = evaluator(face_indices[0]), evaluator(face_indices[1])
    pcurves = [pcurve_adaptor(edge, f.face) for f in (first_face, second_face)]
    ranges = [(c.FirstParameter(), c.LastParameter()) for c in pcurves]
    same_parameter = bool(BRep_Tool.SameParameter_s(edge))
    if same_parameter:
        t0, t1 = BRep_Tool.Range_s(edge)
        ranges = [(t0, t1), (t0, t1)]

    sides = list(zip((first_face, second_face), pcurves, ranges))

    def at(fraction: float):
        values = []
        for face, pcurve, (lo, hi) in sides:
            u, v = pcurve.Value(lo + fraction * (hi - lo)).Coord()
            values.append(face.point_and_normal(u, v))
        return values

    # Classify at the midpoint; a singular normal there gets a nearby look.
    (_, n1), (_, n2) = at(0.5)
    if n1 is None or n2 is None:
        (_, n1), (_, n2) = at(0.5 + 1.0 / (4 * samples))
    if n1 is None or n2 is None or _angle(n1, n2) > tangent_angle:
        return None

    fractions = [k / (samples - 1) for k in range(samples)]
    (points_1, normals_1), (points_2, normals_2) = (face.along(pcurve, lo, hi, fractions)
                                                    for face, pcurve, (lo, hi) in sides)
    max_gap = 0.0
    max_angle = 0.0
    sqrt, atan2 = math.sqrt, math.atan2
    for x1, n1, x2, n2 in zip(points_1, normals_1, points_2, normals_2):
        # the distance, and _angle written out (the same operations in the same order)
        gap = sqrt((x1[0] - x2[0]) ** 2 + (x1[1] - x2[1]) ** 2 + (x1[2] - x2[2]) ** 2)
        if gap > max_gap:
            max_gap = gap
        if n1 is not None and n2 is not None:
            cx = n1[1] * n2[2] - n1[2] * n2[1]
            cy = n1[2] * n2[0] - n1[0] * n2[2]
            cz = n1[0] * n2[1] - n1[1] * n2[0]
            angle = atan2(sqrt(cx * cx + cy * cy + cz * cz), n1[0] * n2[0] + n1[1] * n2[1] + n1[2] * n2[2])
            if angle > max_angle:
                max_angle = angle

    curve = BRepAdaptor_Curve(edge)
    mid = curve.Value(0.5 * (curve.FirstParameter() + curve.LastParameter()))
    return EdgeContinuity(
        index=index,
        midpoint=tuple(float(c) for c in mid.Coord()),
        faces=(face_indices[0], face_indices[1]),
        surface_types=(first_face.kind, second_face.kind),
        max_gap=float(max_gap),
        max_angle=float(max_angle),
        samples=samples,
        tolerance=float(BRep_Tool.Tolerance_s(edge)),
        same_parameter=same_parameter,
    )


# -- the radius law on blend faces ------------------------------------------------------
@dataclass(frozen=True)
class LawResidual:
    """How well one blend face keeps a radius law, measured from its geometry alone.

    At each sampled cross section β the arc's end points M = B(0, β) and N = B(1, β)
    carry the face's normals; the ball centre S is where the two normal lines meet,
    r = |S − M| and θ the angle between the normals.  ``law`` is the worst
    |r − law(θ)| / r; ``skew`` the worst distance between the two normal
    lines (zero when they meet), model units.
    """

    face: int
    sections: int
    law: float
    skew: float
    radius: Tuple[float, float]
    theta: Tuple[float, float]
    law_name: str = ""

    def to_dict(self) -> Dict[str, Any]:
        return {"face": self.face, "sections": self.sections, "law": self.law, "skew": self.skew,
                "radius": list(self.radius), "theta": list(self.theta), "law_name": self.law_name}


def _blend_faces_of(shape: Any, faces: Optional[Iterable[int]]):
    """(index, face, surface, its parameter box) of the given face indices, or of every
    face :func:`blend_faces` finds."""
    face_map = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(_topods(shape), TopAbs_FACE, face_map)
    for index in (list(faces) if faces is not None else blend_faces(shape)):
        face = TopoDS.Face_s(face_map.FindKey(index + 1))
        yield index, face, BRep_Tool.Surface_s(face), BRepTools.UVBounds_s(face)


def _section_ends(surface: Any, v: float) -> Tuple[Tuple[np.ndarray, np.ndarray, float], ...]:
    """A blend's cross section at β = v: for each end M = B(0, v), N = B(1, v) its point,
    its unit normal and how far along that normal the two normal lines come closest
    (least squares: where they meet, at the ball centre)."""
    ends = []
    for u in (0.0, 1.0):
        props = GeomLProp_SLProps(surface, u, v, 1, 1e-12)
        n = props.Normal()
        ends.append((np.array(props.Value().Coord()), np.array([n.X(), n.Y(), n.Z()])))
    (m, n_m), (p, n_n) = ends
    (a, b), *_ = np.linalg.lstsq(np.column_stack([n_m, -n_n]), p - m, rcond=None)
    return (m, n_m, float(a)), (p, n_n, float(b))


def blend_faces(shape: Any) -> List[int]:
    """Indices (in ``shape.Faces()`` order) of faces made by cq_vrfillet: rational B-spline
    surfaces of degree 2 with three poles across (the arc of eq. 10) and u in [0, 1]."""
    topo = _topods(shape)
    face_map = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(topo, TopAbs_FACE, face_map)
    return [i - 1 for i in range(1, face_map.Extent() + 1) if is_blend_face(TopoDS.Face_s(face_map.FindKey(i)))]


def is_blend_face(face: Any) -> bool:
    """Whether a face is one :func:`blend_faces` counts as ours."""
    surface = BRep_Tool.Surface_s(TopoDS.Face_s(_topods(face)))
    if isinstance(surface, Geom_BSplineSurface) or surface.DynamicType().Name() == "Geom_BSplineSurface":
        bs = surface if isinstance(surface, Geom_BSplineSurface) else Geom_BSplineSurface.DownCast(surface)
        return bs.UDegree() == 2 and bs.NbUPoles() == 3 and abs(bs.UKnot(1)) < 1e-12 and abs(bs.UKnot(2) - 1) < 1e-12
    return False


def law_residuals(shape: Any, law: Any, faces: Optional[Iterable[int]] = None,
                  sections: int = DEFAULT_LAW_SECTIONS) -> List[LawResidual]:
    """The residual of the radius law ``law`` on blend faces (default: every face
    :func:`blend_faces` finds), whatever law they record."""
    return [_law_residual(index, face, law, sections) for index, face, _, _ in _blend_faces_of(shape, faces)]


def _law_residual(index: int, face: Any, law: Any, sections: int) -> LawResidual:
    """One blend face's :class:`LawResidual` against ``law``, over ``sections`` cross
    sections evenly over its β range, ends included."""
    surface = BRep_Tool.Surface_s(face)
    _, _, v0, v1 = BRepTools.UVBounds_s(face)
    worst_law = worst_skew = 0.0
    radii, thetas = [], []
    for v in np.linspace(v0, v1, sections):
        (m, n_m, a), (p, n_n, b) = _section_ends(surface, float(v))
        s_m, s_n = m + a * n_m, p + b * n_n
        radius = 0.5 * (abs(a) + abs(b))
        theta = float(np.arctan2(np.linalg.norm(np.cross(n_m, n_n)), float(n_m @ n_n)))
        worst_skew = max(worst_skew, float(np.linalg.norm(s_m - s_n)))
        worst_law = max(worst_law, abs(radius - float(law(theta))) / radius)
        radii.append(radius)
        thetas.append(theta)
    return LawResidual(index, sections, worst_law, worst_skew, (min(radii), max(radii)), (min(thetas), max(thetas)),
                       getattr(law, "name", ""))


@dataclass(frozen=True)
class BallSide:
    """Whether the balls of one blend face touch its base faces from one side.

    At each interior cross section β the ball centre S and radius r come from the arc's
    ends M = B(0, β), N = B(1, β) and their normals (as in :class:`LawResidual`); the
    base face across each contact edge gives, at M (or N), OCCT's principal curvatures
    (``GeomLProp_SLProps``) taken towards S.  ``worst`` is the largest r·κ: below 1 the
    ball touches the face from one side, at 1 or more the face bends into the ball and
    the ball cuts through it (a blend on the wrong branch of the spine equations).
    ``measured`` counts the (section, contact) pairs that found their base face.
    """

    face: int
    worst: float
    measured: int

    def to_dict(self) -> Dict[str, Any]:
        return {"face": self.face, "worst": self.worst, "measured": self.measured}


#: r·κ at which a ball counts as cutting through its base face (1 is the exact limit)
BALL_SIDE_LIMIT = 1.0 - 1e-6


def ball_sides(shape: Any, faces: Optional[Iterable[int]] = None, sections: int = 7) -> List[BallSide]:
    """The :class:`BallSide` of blend faces (default: every face :func:`blend_faces` finds)."""
    ancestors = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(_topods(shape), TopAbs_EDGE, TopAbs_FACE, ancestors)
    results = []
    for index, face, surface, (u0, u1, v0, v1) in _blend_faces_of(shape, faces):
        bases = _contact_faces(face, ancestors)
        worst, measured = -math.inf, 0
        for v in np.linspace(v0, v1, sections + 2)[1:-1]:
            (m, n_m, a), (p, n_n, b) = _section_ends(surface, float(v))
            centre = 0.5 * (m + a * n_m + p + b * n_n)
            for side, contact in ((0, m), (1, p)):
                r = float(np.linalg.norm(centre - contact))
                towards = (centre - contact) / r
                for base in bases[side]:
                    base_surface = BRep_Tool.Surface_s(base)
                    projection = GeomAPI_ProjectPointOnSurf(gp_Pnt(*contact), base_surface)
                    if projection.NbPoints() == 0 or projection.LowerDistance() > 1e-6 * max(1.0, r):
                        continue
                    s, t = projection.LowerDistanceParameters()
                    curvature = GeomLProp_SLProps(base_surface, s, t, 2, 1e-9)
                    if not curvature.IsCurvatureDefined():
                        continue
                    normal = curvature.Normal()
                    sign = float(np.dot([normal.X(), normal.Y(), normal.Z()], towards))
                    kappa = max(sign * curvature.MaxCurvature(), sign * curvature.MinCurvature())
                    worst = max(worst, r * kappa)
                    measured += 1
                    break
        results.append(BallSide(index, worst, measured))
    return results


def _contact_faces(blend: Any, ancestors: Any) -> Tuple[List[Any], List[Any]]:
    """The faces across a blend face's contact edges (its pcurves at u = 0 and u = 1)."""
    found: Tuple[List[Any], List[Any]] = ([], [])
    edges = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(blend, TopAbs_EDGE, edges)
    for i in range(1, edges.Extent() + 1):
        edge = TopoDS.Edge_s(edges.FindKey(i))
        pcurve = pcurve_adaptor(edge, blend)
        u = pcurve.Value(0.5 * (pcurve.FirstParameter() + pcurve.LastParameter())).X()
        side = 0 if abs(u) < 1e-7 else 1 if abs(u - 1.0) < 1e-7 else None
        if side is None or not ancestors.Contains(edge):
            continue
        for other in ancestors.FindFromKey(edge):
            if not other.IsSame(blend) and not any(other.IsSame(f) for f in found[side]):
                found[side].append(TopoDS.Face_s(other))
    return found
