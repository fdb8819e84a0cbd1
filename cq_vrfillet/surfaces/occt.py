"""Surfaces of OCCT faces: ``from_face`` and the OCCT-backed evaluator.

Analytic faces (plane, cylinder, cone, sphere, torus) route to the numpy closed
forms of :mod:`.analytic` on the face's own ``gp`` frame, so their raw parameters are
OCCT's; every other face (B-spline, Bézier, revolved, extruded, offset) is evaluated
by OCCT itself, point by point, except that a B-spline or Bézier face evaluates
batches of points through its polynomial patches (:mod:`.patches`).  Either way the face's boundary is honoured by ``contains`` through
a 2-D classifier, and the normal follows the face's orientation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, List, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepTools import BRepTools
from OCP.BRepTopAdaptor import BRepTopAdaptor_FClass2d
from OCP.Bnd import Bnd_Box2d
from OCP.BndLib import BndLib_Add2dCurve
from OCP.Geom import Geom_BSplineSurface
from OCP.Geom2d import Geom2d_Line, Geom2d_TrimmedCurve
from OCP.Geom2dAPI import Geom2dAPI_InterCurveCurve
from OCP.Geom2dAdaptor import Geom2dAdaptor_Curve
from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
from OCP.GeomAbs import GeomAbs_CurveType, GeomAbs_SurfaceType
from OCP.GeomConvert import GeomConvert
from OCP.TopAbs import TopAbs_Orientation, TopAbs_State, TopAbs_WIRE
from OCP.TopoDS import TopoDS, TopoDS_Face, TopoDS_Iterator, TopoDS_Shape
from OCP.gp import gp_Pnt, gp_Pnt2d, gp_Vec

from ..errors import ProjectionError, SurfaceError, raised_by_occt
from .analytic import Cone, Cylinder, Frame, Plane, Sphere, Torus
from .blends import straight_blend
from .base import (Domain, PointFloats, Projection, SurfaceBase, SurfaceDerivatives, Vec3, _newton_from,
                   derivatives_from_floats, flat_parameters, newton_project_batch)
from .patches import PolynomialPatches

_ST = GeomAbs_SurfaceType


def as_topods_face(face: Any) -> TopoDS_Face:
    """The ``TopoDS_Face`` of a cq.Face, a build123d Face or a TopoDS_Face."""
    shape = getattr(face, "wrapped", face)
    if isinstance(shape, TopoDS_Face):
        return shape
    if isinstance(shape, TopoDS_Shape) and not shape.IsNull():
        from OCP.TopAbs import TopAbs_FACE

        if shape.ShapeType() == TopAbs_FACE:
            return TopoDS.Face_s(shape)
    raise SurfaceError(f"expected a face (cq.Face, build123d Face or TopoDS_Face), got {type(face).__name__}")


# the states' values: comparing the enum objects themselves costs a microsecond a test
_ON_FACE = frozenset((TopAbs_State.TopAbs_IN.value, TopAbs_State.TopAbs_ON.value))


#: faces of more wires than this may be classified by the wires near the point
#: (:meth:`FaceTrim._near_classifier`), at most _NEAR_CLASSIFIERS sets of them a face
_FEW_WIRES_CLASSIFIED = 8
_NEAR_CLASSIFIERS = 4


class FaceTrim:
    """The boundary of a face in its parameter plane (OCCT's 2-D classifier, built when
    first asked: most evaluators an insertion makes, for pcurves and projections, never
    test a point, and a classifier of a face with many wires costs a fraction of a ms)."""

    def __init__(self, face: TopoDS_Face, tol: float = 1e-9) -> None:
        self._face = face
        self._tol = tol
        self._built: Optional[BRepTopAdaptor_FClass2d] = None
        self._boundary: Optional[_Boundary] = None
        self._wire_boxes: Optional[tuple] = None  # (wires' 2-D boxes, the outer one's index), or () for none
        self._near: dict = {}  # classifiers of some of the wires, by the wires' indices (_near_classifier)

    @property
    def _classifier(self) -> BRepTopAdaptor_FClass2d:
        if self._built is None:
            self._built = BRepTopAdaptor_FClass2d(self._face, self._tol)
        return self._built

    def _read(self) -> "_Boundary":
        """The face's boundary pieces, read once."""
        if self._boundary is None:
            self._boundary = _boundary_pieces(self._face)
        return self._boundary

    def _pieces(self) -> Optional["_Boundary"]:
        """:meth:`_read`'s pieces, or None where an edge has no pcurve."""
        boundary = self._read()
        return boundary if boundary.complete else None

    @property
    def box(self) -> Tuple[float, float, float, float]:
        """The face's parameter box (u0, u1, v0, v1), from its pcurves."""
        return self._read().box

    def contains(self, u: float, v: float, tol: float = 1e-9) -> bool:
        if self._built is None and self._boundary is not None and self._boundary.complete:
            # the boundary is known (circle_clear, period_line_clear, crossings): a face of
            # many wires is classified by its wires whose boxes hold the point
            classifier = self._near_classifier(float(u), float(v))
            if classifier is not None:
                return classifier is not False and classifier.Perform(gp_Pnt2d(u, v), True).value in _ON_FACE
        return self._classifier.Perform(gp_Pnt2d(u, v), True).value in _ON_FACE

    def _near_classifier(self, u: float, v: float):
        """For a face of more than _FEW_WIRES_CLASSIFIED wires: False when (u, v) lies
        outside the outer wire's box, else the classifier of a face on the same surface
        with only the wires whose boxes hold it (kept by that set of wires); None when
        the face has few wires, no wire's box holds all the others' (no outer wire to
        tell by boxes: a periodic face), or many sets were asked for (the whole face's
        classifier then serves).

        A wire whose box does not hold the point does not hold the point, so the face's
        answer is this smaller face's: the point is on the face when it is inside the
        outer wire and outside every hole (the states agree but for IN against ON on a
        hole's edge, where both are on the face).  The whole classifier of a plate of 90
        hole wires costs 3.5 ms to build, one of a wire or two a tenth of a ms."""
        if self._wire_boxes is None:
            boundary = self._boundary
            count = len(boundary.wires)
            if count <= _FEW_WIRES_CLASSIFIED:
                self._wire_boxes = ()
                return None
            # the wires' boxes (rows u0, v0, u1, v1): their segments' ends and curves' boxes
            ends = np.array(boundary.segments, dtype=float).reshape(-1, 2, 2)
            pieces_low = np.vstack([ends.min(axis=1), boundary.curve_boxes[:, :2]])
            pieces_high = np.vstack([ends.max(axis=1), boundary.curve_boxes[:, 2:]])
            owners = np.array(boundary.wire_of_segment + boundary.wire_of_curve, dtype=int)
            boxes = np.full((count, 4), [np.inf, np.inf, -np.inf, -np.inf])
            np.minimum.at(boxes[:, :2], owners, pieces_low)
            np.maximum.at(boxes[:, 2:], owners, pieces_high)
            u0, u1, v0, v1 = boundary.box
            margin = 1e-9 * max(1.0, abs(u0), abs(u1), abs(v0), abs(v1)) + 10.0 * self._tol
            boxes[:, :2] -= margin
            boxes[:, 2:] += margin
            holds_all = np.flatnonzero(np.all(boxes[:, None, :2] <= boxes[None, :, :2], axis=(1, 2)) &
                                       np.all(boxes[:, None, 2:] >= boxes[None, :, 2:], axis=(1, 2)))
            self._wire_boxes = (boxes, int(holds_all[0])) if holds_all.size == 1 else ()
        if not self._wire_boxes:
            return None
        boxes, outer = self._wire_boxes
        holding = (boxes[:, 0] <= u) & (u <= boxes[:, 2]) & (boxes[:, 1] <= v) & (v <= boxes[:, 3])
        if not holding[outer]:
            return False
        key = tuple(np.flatnonzero(holding).tolist())
        classifier = self._near.get(key)
        if classifier is None:
            if len(self._near) >= _NEAR_CLASSIFIERS:
                return None
            from OCP.BRep import BRep_Builder
            from OCP.TopLoc import TopLoc_Location

            # the classifier reads the face turned forward, and its wires as that face holds them
            forward = self._face.Oriented(TopAbs_Orientation.TopAbs_FORWARD)
            wires, iterator = [], TopoDS_Iterator(forward)
            while iterator.More():
                if iterator.Value().ShapeType() == TopAbs_WIRE:
                    wires.append(iterator.Value())
                iterator.Next()
            location = TopLoc_Location()
            surface = BRep_Tool.Surface_s(self._face, location)
            builder, face = BRep_Builder(), TopoDS_Face()
            builder.MakeFace(face, surface, location, BRep_Tool.Tolerance_s(self._face))
            for k in key:
                builder.Add(face, wires[k])
            classifier = self._near[key] = BRepTopAdaptor_FClass2d(face, self._tol)
        return classifier

    def crossings(self, origin: Tuple[float, float], rate: Tuple[float, float]) -> Optional[List[float]]:
        """Where the line origin + λ rate of the parameter plane meets the face's boundary:
        the λ of every point it has in common with an edge's pcurve, ascending.
        None when that is not known: an edge runs along the line, OCCT's intersector
        fails on a pcurve, or an edge has no pcurve on the face.  A line's pcurve is met
        in closed form, any other by ``Geom2dAPI_InterCurveCurve`` with the line trimmed
        to the face's parameter box.
        Points where the line only touches the boundary are among them: the caller tells
        a crossing by the classifier on either side."""
        boundary = self._pieces()
        if boundary is None:
            return None
        segments, curves, box = boundary.segments, boundary.curves, boundary.box
        ou, ov = float(origin[0]), float(origin[1])
        du, dv = float(rate[0]), float(rate[1])
        dd = du * du + dv * dv
        if dd == 0.0:
            return None
        unit = math.sqrt(dd)
        found = []
        for (au, av), (bu, bv) in segments:  # a few, in floats: numpy's overhead is more
            eu, ev = bu - au, bv - av
            wu, wv = au - ou, av - ov
            length = math.hypot(eu, ev)
            denom = du * ev - dv * eu  # d × e
            if abs(denom) <= 1e-12 * length * unit:
                if abs(du * wv - dv * wu) <= self._tol * unit:
                    return None  # an edge along the line
                continue
            mu = (wu * dv - wv * du) / denom
            slack = self._tol / max(length, 1e-300)
            if -slack <= mu <= 1.0 + slack:
                found.append((wu * ev - wv * eu) / denom)
        if curves:
            from OCP.Geom2d import Geom2d_Line, Geom2d_TrimmedCurve
            from OCP.gp import gp_Dir2d

            u0, u1, v0, v1 = box
            reach = math.hypot(u1 - u0, v1 - v0) + math.hypot(ou - (u0 + u1) / 2, ov - (v0 + v1) / 2)
            line = Geom2d_TrimmedCurve(Geom2d_Line(gp_Pnt2d(ou, ov), gp_Dir2d(du, dv)), -reach, reach)
            met = _meetings(line, curves, self._tol)
            if met is None or met[1]:
                return None  # OCCT's intersector failed, or an edge runs along the line
            found.extend(((pu - ou) * du + (pv - ov) * dv) / dd for pu, pv in met[0])
        return sorted(found)

    def segment_clear(self, start: Tuple[float, float], end: Tuple[float, float], tol: float) -> Optional[bool]:
        """Whether the segment from ``start`` to ``end`` of the parameter plane meets the
        face's boundary nowhere but within ``tol`` of its ends: no edge crosses it, none
        runs along it past its ends (an edge on its line that only touches an end, as a
        straight side it continues, is no meeting).  None when OCCT's intersector fails
        (or an edge has no pcurve on the face)."""
        boundary = self._pieces()
        if boundary is None:
            return None
        segments, curves = boundary.segments, boundary.curves
        su, sv = float(start[0]), float(start[1])
        du, dv = float(end[0]) - su, float(end[1]) - sv
        length = math.hypot(du, dv)
        if length <= 2.0 * tol:
            return None
        inner = (tol / length, 1.0 - tol / length)  # the segment's λ away from its ends
        for (au, av), (bu, bv) in segments:
            eu, ev = bu - au, bv - av
            wu, wv = au - su, av - sv
            edge_length = math.hypot(eu, ev)
            denom = du * ev - dv * eu
            if abs(denom) <= 1e-12 * length * max(edge_length, 1e-300):  # parallel
                if abs(du * wv - dv * wu) > tol * length:
                    continue  # on another line
                a = (wu * du + wv * dv) / (length * length)  # the edge's ends along the segment
                b = ((bu - su) * du + (bv - sv) * dv) / (length * length)
                if min(max(a, b), inner[1]) - max(min(a, b), inner[0]) > 0.0:
                    return False  # an edge along the segment's inside
                continue
            lam = (wu * ev - wv * eu) / denom
            mu = (wu * dv - wv * du) / denom
            slack = tol / max(edge_length, 1e-300)
            if inner[0] < lam < inner[1] and -slack <= mu <= 1.0 + slack:
                return False
        if curves:
            from OCP.GCE2d import GCE2d_MakeSegment

            met = _meetings(GCE2d_MakeSegment(gp_Pnt2d(su, sv), gp_Pnt2d(su + du, sv + dv)).Value(), curves,
                            self._tol)
            if met is None:
                return None
            if met[1] or any(inner[0] < ((pu - su) * du + (pv - sv) * dv) / (length * length) < inner[1]
                             for pu, pv in met[0]):
                return False
        return True

    def circle_clear(self, centre: Tuple[float, float], radius: float, tol: float) -> Optional[bool]:
        """Whether the circle of the parameter plane about ``centre`` meets the face's
        boundary nowhere (no point of an edge within ``tol`` of it): then it lies on the
        face or off it all round, as one of its points does.  Straight edges in closed
        form; curved ones by ``Geom2dAPI_InterCurveCurve``, those whose 2-D boxes (made
        once, kept with the boundary) come within ``tol`` of the circle's box only.  None
        when OCCT's intersector fails (or an edge has no pcurve on the face)."""
        boundary = self._pieces()
        if boundary is None:
            return None
        segments, curves = boundary.segments, boundary.curves
        cu, cv = float(centre[0]), float(centre[1])
        for (au, av), (bu, bv) in segments:
            eu, ev = bu - au, bv - av
            along = max(0.0, min(1.0, ((cu - au) * eu + (cv - av) * ev) / max(eu * eu + ev * ev, 1e-300)))
            nearest = math.hypot(au + along * eu - cu, av + along * ev - cv)
            farthest = max(math.hypot(au - cu, av - cv), math.hypot(bu - cu, bv - cv))
            if nearest <= radius + tol and farthest >= radius - tol:
                return False
        if curves:
            from OCP.Geom2d import Geom2d_Circle
            from OCP.gp import gp_Ax2d, gp_Dir2d

            reach = radius + tol
            boxes = boundary.curve_boxes
            close = np.flatnonzero((boxes[:, 0] <= cu + reach) & (boxes[:, 2] >= cu - reach) &
                                   (boxes[:, 1] <= cv + reach) & (boxes[:, 3] >= cv - reach))
            if close.size:
                circle = Geom2d_Circle(gp_Ax2d(gp_Pnt2d(cu, cv), gp_Dir2d(1.0, 0.0)), radius)
                return _meets_none(circle, [curves[k] for k in close], max(tol, self._tol))
        return True

    def period_line_clear(self, column: int, value: float, period: float, tol: float) -> Optional[bool]:
        """Whether the line where parameter ``column`` (0: u, 1: v) is ``value``, run once
        round the other, periodic parameter, meets none of the face's edges but its
        seams: then it lies on the face or off it all round, as one of its points does (a
        seam is crossed without leaving the face).  A parallel of a surface of revolution
        is such a line.  False when the face's parameter box spans less than ``period``
        in the other parameter (the line leaves it); the edges in closed form where their
        pcurves are straight, the others by ``Geom2dAPI_InterCurveCurve`` where their 2-D
        boxes reach ``value``; None when OCCT's intersector fails (or an edge has no
        pcurve on the face).  ``tol`` is in the
        units of ``column``'s parameter."""
        boundary = self._pieces()
        if boundary is None:
            return None
        segments, curves, box = boundary.segments, boundary.curves, boundary.box
        seam_segments, seam_curves = boundary.seam_segments, boundary.seam_curves
        other = 1 - column
        lo, hi = box[2 * other], box[2 * other + 1]
        if hi - lo < period * (1.0 - 1e-9):
            return False
        x = float(value)
        # the line runs across the whole box: a straight edge meets it where it reaches x
        for ((au, av), (bu, bv)), seam in zip(segments, seam_segments):
            a, b = (au, bu) if column == 0 else (av, bv)
            if not seam and min(a, b) - tol <= x <= max(a, b) + tol:
                return False
        inner = [k for k, seam in enumerate(seam_curves) if not seam]
        if inner:
            from OCP.GCE2d import GCE2d_MakeSegment

            boxes = boundary.curve_boxes  # rows (u0, v0, u1, v1)
            close = [k for k in inner if boxes[k, column] - tol <= x <= boxes[k, column + 2] + tol]
            if close:
                ends = [(x, lo - 1.0), (x, hi + 1.0)] if column == 0 else [(lo - 1.0, x), (hi + 1.0, x)]
                line = GCE2d_MakeSegment(gp_Pnt2d(*ends[0]), gp_Pnt2d(*ends[1])).Value()
                return _meets_none(line, [curves[k] for k in close], max(tol, self._tol))
        return True

    def circle_exit(self, centre: Tuple[float, float], radius: float, start: float, sense: float,
                    probe: float) -> Optional[float]:
        """How far (an angle in (``probe``, 2π]) the point of the parameter plane's circle
        about ``centre`` turns from the angle ``start`` (``sense`` ±1: anticlockwise or
        clockwise) before it leaves the face, as :meth:`first_exit` tells it for a line:
        the circle met with each edge (straight ones in closed form, the others by
        ``Geom2dAPI_InterCurveCurve``), each meeting taken where the classifier finds the
        circle on the face ``probe`` before it and off it ``probe`` after.  ``math.inf``
        when it stays on the face all round; None when that is not known (OCCT's
        intersector fails, an edge runs along the circle, the circle is off the face
        before a meeting)."""
        boundary = self._pieces()
        if boundary is None:
            return None
        cu, cv = float(centre[0]), float(centre[1])
        turns = []  # the angles of the meetings, from start in the sense of turning

        def add(pu: float, pv: float) -> None:
            angle = math.atan2(pv - cv, pu - cu)
            turns.append((sense * (angle - start)) % (2.0 * math.pi))

        for (au, av), (bu, bv) in boundary.segments:
            eu, ev = bu - au, bv - av
            wu, wv = au - cu, av - cv
            aa = eu * eu + ev * ev
            if aa <= 0.0:
                continue
            half_b = wu * eu + wv * ev
            c = wu * wu + wv * wv - radius * radius
            disc = half_b * half_b - aa * c
            if disc < 0.0:
                continue
            root = math.sqrt(disc)
            slack = self._tol / math.sqrt(aa)
            for mu in ((-half_b - root) / aa, (-half_b + root) / aa):
                if -slack <= mu <= 1.0 + slack:
                    add(au + mu * eu, av + mu * ev)
        if boundary.curves:
            from OCP.Geom2d import Geom2d_Circle
            from OCP.gp import gp_Ax2d, gp_Dir2d

            circle = Geom2d_Circle(gp_Ax2d(gp_Pnt2d(cu, cv), gp_Dir2d(1.0, 0.0)), radius)
            met = _meetings(circle, boundary.curves, self._tol)
            if met is None or met[1]:
                return None
            for pu, pv in met[0]:
                add(pu, pv)

        def on(turned: float) -> bool:
            angle = start + sense * turned
            return self.contains(cu + radius * math.cos(angle), cv + radius * math.sin(angle))

        for turned in sorted(turns):
            if turned <= probe:
                continue
            if on(turned + probe):
                continue  # touches the boundary here and goes on on the face
            if not on(turned - probe):
                return None
            return turned
        return math.inf

    def first_exit(self, origin: Tuple[float, float], rate: Tuple[float, float], after: float, until: float,
                   probe: float) -> Optional[float]:
        """The first λ in (after, until] at which the line origin + λ rate leaves the face:
        a boundary crossing (:meth:`crossings`) with the classifier finding the line on the
        face at λ − ``probe`` and off it at λ + ``probe`` (a meeting with the line on the face
        on both sides only touches the boundary).  ``math.inf`` when the line does not
        leave within the range; None when that is not known: :meth:`crossings` cannot
        say, or the line is off the face already before a crossing (one the pcurves did
        not give)."""
        meetings = self.crossings(origin, rate)
        if meetings is None:
            return None
        ou, ov = float(origin[0]), float(origin[1])
        du, dv = float(rate[0]), float(rate[1])
        for lam in meetings:
            if lam <= after:
                continue
            if lam > until:
                break
            if self.contains(ou + (lam + probe) * du, ov + (lam + probe) * dv):
                continue  # the line touches the boundary here and goes on on the face
            if not self.contains(ou + (lam - probe) * du, ov + (lam - probe) * dv):
                return None
            return lam
        return math.inf


def _curve_boxes(curves: list) -> np.ndarray:
    """The 2-D boxes of trimmed pcurves (``BndLib_Add2dCurve``), rows (u0, v0, u1, v1)."""
    rows = []
    for curve in curves:
        box = Bnd_Box2d()
        BndLib_Add2dCurve.Add_s(Geom2dAdaptor_Curve(curve), 0.0, box)
        rows.append(box.Get())
    return np.array(rows, dtype=float).reshape(-1, 4)


def _meetings(line, curves: list, tol: float) -> Optional[Tuple[List[Tuple[float, float]], bool]]:
    """Where a 2-D line (or segment) meets each of the pcurves ``curves``
    (``Geom2dAPI_InterCurveCurve`` at ``tol``): the points, and whether some curve runs
    along it (a segment in common); None when OCCT's intersector fails."""
    points: List[Tuple[float, float]] = []
    along = False
    for curve in curves:
        try:
            meeting = Geom2dAPI_InterCurveCurve(line, curve, tol)
        except Exception as exc:  # noqa: BLE001 - OCCT's own failures only
            if not raised_by_occt(exc):
                raise
            return None
        along = along or meeting.NbSegments() > 0
        points.extend(meeting.Point(i).Coord() for i in range(1, meeting.NbPoints() + 1))
    return points, along


def _meets_none(curve, curves: list, tol: float) -> Optional[bool]:
    """Whether a 2-D curve meets none of ``curves`` (:func:`_meetings`): no point in
    common, no segment along; None when OCCT's intersector fails."""
    met = _meetings(curve, curves, tol)
    if met is None:
        return None
    return not (met[0] or met[1])


@dataclass(frozen=True)
class _Boundary:
    """A face's edges in its parameter plane (:func:`_boundary_pieces`): the straight ones
    as ``segments`` ((u, v) of each end), the others as trimmed pcurves (``curves``);
    for each, whether it is a seam (an edge closed on the face: its two pcurves are both
    listed) and the index in ``wires`` of the wire that holds it; the curves' 2-D boxes;
    and the face's parameter ``box`` (u0, u1, v0, v1), the union of the pieces' boxes
    (it holds ``BRepTools.UVBounds``' box, and on faces bounded by B-spline pcurves may
    pass it by their poles' hull: by up to 2e-3 of the box on 16 of 11752.stp's 1018
    faces, equal to 1e-9 on the others)."""

    segments: list
    curves: list
    curve_boxes: np.ndarray  # the curves' 2-D boxes, rows (u0, v0, u1, v1)
    box: Tuple[float, float, float, float]
    seam_segments: list
    seam_curves: list
    wire_of_segment: list
    wire_of_curve: list
    wires: list
    complete: bool  # every edge had a pcurve on the face (else the boundary answers nothing)


def _boundary_pieces(face: TopoDS_Face) -> _Boundary:
    """The face's edges in its parameter plane, wire by wire, for :class:`FaceTrim`.

    Each pcurve is read once (``BRep_Tool.CurveOnSurface`` and its range, without an
    adaptor), and the face's box is that of its pieces: ``BRepTools.UVBounds`` walked
    the edges again, 3 ms of a plate of 90 hole wires' 6.7."""
    segments, curves, seam_segments, seam_curves, wire_of_segment, wire_of_curve, wires = [], [], [], [], [], [], []
    complete = True
    # the wires as the face holds them, each edge as its wire holds it (orientation and
    # location composed), which is how TopExp_Explorer would give them
    outer = TopoDS_Iterator(face)
    while outer.More():
        wire = outer.Value()
        outer.Next()
        if wire.ShapeType() != TopAbs_WIRE:
            continue
        k = len(wires)
        wires.append(wire)
        inner = TopoDS_Iterator(wire)
        while inner.More():
            edge = TopoDS.Edge_s(inner.Value())
            inner.Next()
            pcurve = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0)
            if pcurve is None:
                complete = False
                continue
            first, last = BRep_Tool.Range_s(edge, face)
            seam = BRep_Tool.IsClosed_s(edge, face)
            basis = pcurve.BasisCurve() if isinstance(pcurve, Geom2d_TrimmedCurve) else pcurve
            if isinstance(basis, Geom2d_Line):
                segments.append((pcurve.Value(first).Coord(), pcurve.Value(last).Coord()))
                seam_segments.append(seam)
                wire_of_segment.append(k)
            else:
                curves.append(Geom2d_TrimmedCurve(pcurve, first, last))
                seam_curves.append(seam)
                wire_of_curve.append(k)
    curve_boxes = _curve_boxes(curves)
    ends = np.array([end for segment in segments for end in segment], dtype=float).reshape(-1, 2)
    low = np.vstack([ends, curve_boxes[:, :2]])
    high = np.vstack([ends, curve_boxes[:, 2:]])
    if low.shape[0]:
        box = (float(low[:, 0].min()), float(high[:, 0].max()), float(low[:, 1].min()), float(high[:, 1].max()))
    else:
        box = tuple(float(x) for x in BRepTools.UVBounds_s(face))
    return _Boundary(segments, curves, curve_boxes, box, seam_segments, seam_curves, wire_of_segment,
                     wire_of_curve, wires, complete)


def _frame(ax3: Any) -> Frame:
    o = ax3.Location()
    x = ax3.XDirection()
    y = ax3.YDirection()
    z = ax3.Direction()
    return Frame(np.array(o.Coord()), np.array(x.Coord()), np.array(y.Coord()), np.array(z.Coord()))


@dataclass(frozen=True)
class OCCTSurface(SurfaceBase):
    """A face's surface evaluated by OCCT (``BRepAdaptor_Surface.D2``), point by point."""

    adaptor: Any = field(repr=False, compare=False)
    bounds: Domain = (0.0, 1.0, 0.0, 1.0)
    period_u: Optional[float] = None
    period_v: Optional[float] = None
    sense: int = 1
    trim: Any = field(default=None, compare=False, repr=False)
    patches: Any = field(default=None, compare=False, repr=False)

    @property
    def domain(self) -> Domain:
        return self.bounds

    @property
    def periods(self) -> Tuple[Optional[float], Optional[float]]:
        return (self.period_u, self.period_v)

    def _derivatives(self, u: np.ndarray, v: np.ndarray) -> SurfaceDerivatives:
        shape, uf, vf = flat_parameters(u, v)
        s = shape + (3,)
        if self.patches is not None and uf.size >= _BATCH:
            uf, vf = self.patches.wrap(uf, vf)
            return SurfaceDerivatives(*(x.reshape(s) for x in self.patches.surface.derivatives(uf, vf)))
        out = np.empty((6, uf.size, 3))
        p = gp_Pnt()
        d1u, d1v, d2u, d2v, d2uv = gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec()
        adaptor = self.adaptor
        for k in range(uf.size):
            adaptor.D2(float(uf[k]), float(vf[k]), p, d1u, d1v, d2u, d2v, d2uv)
            out[0, k] = p.X(), p.Y(), p.Z()
            out[1, k] = d1u.X(), d1u.Y(), d1u.Z()
            out[2, k] = d1v.X(), d1v.Y(), d1v.Z()
            out[3, k] = d2u.X(), d2u.Y(), d2u.Z()
            out[4, k] = d2uv.X(), d2uv.Y(), d2uv.Z()
            out[5, k] = d2v.X(), d2v.Y(), d2v.Z()
        return SurfaceDerivatives(out[0].reshape(s), out[1].reshape(s), out[2].reshape(s),
                                  out[3].reshape(s), out[4].reshape(s), out[5].reshape(s))

    def _evaluate_point(self, u: float, v: float) -> SurfaceDerivatives:
        """One ``D2`` at (u, v) (:meth:`_evaluate_point_floats`) as arrays: the loop of
        :meth:`_derivatives` without its array set-up, the same numbers."""
        return derivatives_from_floats(self._point_derivative_floats(u, v))

    def _evaluate_point_floats(self, u: float, v: float) -> PointFloats:
        """One ``D2`` at (u, v), its point and partials read as tuples of floats."""
        p = gp_Pnt()
        d1u, d1v, d2u, d2v, d2uv = gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec(), gp_Vec()
        self.adaptor.D2(u, v, p, d1u, d1v, d2u, d2v, d2uv)
        return p.Coord(), d1u.Coord(), d1v.Coord(), d2u.Coord(), d2uv.Coord(), d2v.Coord()

    def _foot_and_normal(self, point: Vec3, guess: Tuple[float, float],
                         extend: bool = False) -> Tuple[Tuple[float, float], Vec3, Vec3]:
        """:meth:`project` from ``guess`` and the normal there, in floats (Newton's answer
        when it converges, else :meth:`project`'s fallback)."""
        result = _newton_from(self, np.array(point), guess[0], guess[1], extend=extend)
        if result is None:
            return super()._foot_and_normal(point, guess, extend)
        u, v = result
        return (u, v), self._point_derivative_floats(u, v)[0], self._normal_floats(u, v)

    def project_points(self, points: ArrayLike, guesses: ArrayLike, extend: bool = False) -> np.ndarray:
        """:meth:`project` of many points, each from its guess, shape (n, 2).  On a face
        with polynomial patches, Newton for all of them at once
        (:func:`~cq_vrfillet.surfaces.base.newton_project_batch`: 1353 projections onto a
        Bézier wall took 25 ms one by one), and :meth:`project` for those it leaves."""
        points = np.asarray(points, dtype=float)
        guesses = np.asarray(guesses, dtype=float)
        if self.patches is None or len(points) < _BATCH:
            return super().project_points(points, guesses, extend)
        uv, done = newton_project_batch(self, points, guesses, extend)
        for k in np.flatnonzero(~done):
            uv[k] = self.project(points[k], guesses[k], extend=extend).uv
        return uv

    def project(self, point: ArrayLike, guess: Optional[ArrayLike] = None, extend: bool = False) -> Projection:
        """Newton from ``guess``; without one (or on failure) OCCT's projection, polished by Newton."""
        point = np.asarray(point, dtype=float)
        start = None if guess is None else tuple(float(x) for x in np.asarray(guess, dtype=float)[:2])
        result = _newton_from(self, point, *start, extend=extend) if start is not None else None
        if result is None:
            surface = BRep_Tool.Surface_s(self.adaptor.Face())
            umin, umax, vmin, vmax = self.bounds
            proj = GeomAPI_ProjectPointOnSurf(gp_Pnt(*point.tolist()), surface, umin, umax, vmin, vmax, 1e-9)
            if proj.NbPoints() == 0:
                raise ProjectionError(f"OCCT face: projection of point {point.tolist()} found no foot point")
            u0, v0 = proj.LowerDistanceParameters()
            result = _newton_from(self, point, u0, v0) or (u0, v0)
        uv = np.array(result)
        foot = self._point_derivatives(float(uv[0]), float(uv[1])).point
        return Projection(uv, foot, float(np.linalg.norm(point - foot)))


# from this many points on, a B-spline face is evaluated by its polynomial patches in
# numpy (one call: ~0.2 ms for 200 points, where OCCT point by point takes ~2 ms);
# a single point is cheaper through OCCT
_BATCH = 3


@dataclass(frozen=True)
class _Patches:
    """The polynomial patches of a face's B-spline (or Bézier) surface, and how raw
    parameters wrap into the patches' domain on a periodic surface."""

    surface: PolynomialPatches
    start_u: float
    start_v: float
    period_u: Optional[float]
    period_v: Optional[float]

    def wrap(self, u: np.ndarray, v: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        if self.period_u is not None:
            u = self.start_u + np.mod(u - self.start_u, self.period_u)
        if self.period_v is not None:
            v = self.start_v + np.mod(v - self.start_v, self.period_v)
        return u, v


def _patches_of(topo: TopoDS_Face, adaptor: Any) -> Optional[_Patches]:
    """The polynomial patches of a B-spline or Bézier face, checked against OCCT's own
    evaluation at a few points; None for other faces or when they do not agree."""
    kind = adaptor.GetType()
    if kind not in (_ST.GeomAbs_BSplineSurface, _ST.GeomAbs_BezierSurface, _ST.GeomAbs_SurfaceOfExtrusion):
        return None
    geometry = BRep_Tool.Surface_s(topo)  # with the face's location applied
    if kind == _ST.GeomAbs_SurfaceOfExtrusion:
        # an extruded B-spline (or Bézier) curve is a B-spline surface of degree 1 along the
        # extrusion; it is infinite there, so convert the piece over the face (the patch
        # is linear in v, and so is its polynomial extension)
        from OCP.Geom import Geom_RectangularTrimmedSurface

        if adaptor.BasisCurve().GetType() not in (GeomAbs_CurveType.GeomAbs_BSplineCurve,
                                                  GeomAbs_CurveType.GeomAbs_BezierCurve):
            return None
        umin, umax, vmin, vmax = BRepTools.UVBounds_s(topo)
        geometry = Geom_RectangularTrimmedSurface(geometry, vmin, vmax, False)
    try:
        spline = GeomConvert.SurfaceToBSplineSurface_s(geometry)
    except Exception as exc:  # noqa: BLE001 - OCCT refuses some surfaces: evaluate them point by point
        if not raised_by_occt(exc):
            raise
        return None
    if not isinstance(spline, Geom_BSplineSurface):
        return None
    spline = spline.Copy()
    periods = [None, None]
    starts = [spline.UKnot(1), spline.VKnot(1)]
    if spline.IsUPeriodic():
        periods[0] = spline.UPeriod()
        spline.SetUNotPeriodic()
    if spline.IsVPeriodic():
        periods[1] = spline.VPeriod()
        spline.SetVNotPeriodic()
    nu, nv = spline.NbUPoles(), spline.NbVPoles()
    poles = np.array([[spline.Pole(i, j).Coord() for j in range(1, nv + 1)] for i in range(1, nu + 1)])
    weights = None
    if spline.IsURational() or spline.IsVRational():
        weights = np.array([[spline.Weight(i, j) for j in range(1, nv + 1)] for i in range(1, nu + 1)])
    knots_u, knots_v = spline.UKnotSequence(), spline.VKnotSequence()
    patches = _Patches(
        PolynomialPatches(poles, [knots_u.Value(i) for i in range(1, knots_u.Length() + 1)],
                          [knots_v.Value(i) for i in range(1, knots_v.Length() + 1)],
                          spline.UDegree(), spline.VDegree(), weights),
        starts[0], starts[1], periods[0], periods[1])
    # the same surface as OCCT evaluates, at the raw parameters, or not used at all
    umin, umax, vmin, vmax = BRepTools.UVBounds_s(topo)
    grid = np.linspace(0.0, 1.0, 5)
    uu, vv = np.meshgrid(umin + grid * (umax - umin), vmin + grid * (vmax - vmin))
    mine = patches.surface.derivatives(*patches.wrap(uu.ravel(), vv.ravel()))
    p, d1u, d1v = gp_Pnt(), gp_Vec(), gp_Vec()
    scale = max(1.0, float(np.abs(poles).max()))
    for k, (a, b) in enumerate(zip(uu.ravel(), vv.ravel())):
        adaptor.D1(float(a), float(b), p, d1u, d1v)
        error = max(np.abs(np.array(p.Coord()) - mine[0][k]).max(),
                    np.abs(np.array(d1u.Coord()) - mine[1][k]).max() / max(1.0, np.abs(mine[1][k]).max()),
                    np.abs(np.array(d1v.Coord()) - mine[2][k]).max() / max(1.0, np.abs(mine[2][k]).max()))
        if error > 1e-10 * scale:
            return None
    return patches


def _closed_form(adaptor: BRepAdaptor_Surface, kind, *tail: Any) -> Optional[SurfaceBase]:
    """The numpy closed form of the adaptor's plane, cylinder, cone, sphere or torus, with
    ``tail`` (bounds, sense, trim) or the defaults; None for any other surface."""
    made = _CLOSED_FORMS.get(kind)
    if made is None:
        return None
    kind_class, reader = made
    geometry = reader(adaptor)  # gp_Pln, gp_Cylinder, ...: its frame, then its sizes
    sizes = [getattr(geometry, name)() for name in _SIZES[kind_class]]
    return kind_class(_frame(geometry.Position()), *sizes, *tail)


# each analytic surface kind: its class and the adaptor's reader of its gp_ geometry
_CLOSED_FORMS = {
    _ST.GeomAbs_Plane: (Plane, BRepAdaptor_Surface.Plane),
    _ST.GeomAbs_Cylinder: (Cylinder, BRepAdaptor_Surface.Cylinder),
    _ST.GeomAbs_Cone: (Cone, BRepAdaptor_Surface.Cone),
    _ST.GeomAbs_Sphere: (Sphere, BRepAdaptor_Surface.Sphere),
    _ST.GeomAbs_Torus: (Torus, BRepAdaptor_Surface.Torus),
}
# the gp_ geometry's sizes, in the order each class takes them after its frame
_SIZES = {Plane: (), Cylinder: ("Radius",), Cone: ("RefRadius", "SemiAngle"), Sphere: ("Radius",),
          Torus: ("MajorRadius", "MinorRadius")}


def closed_form(face: Any) -> Optional[SurfaceBase]:
    """A plane's, cylinder's, cone's, sphere's or torus's face as its numpy closed form,
    located, unbounded and untrimmed (the surface, not the face: no parameter box and no
    classifier, which cost milliseconds on a face of a hundred wires); None for a face
    of another surface."""
    adaptor = BRepAdaptor_Surface(as_topods_face(face), True)
    return _closed_form(adaptor, adaptor.GetType())


def from_face(face: Any, *, exact_occt: bool = False, trim_tol: float = 1e-9) -> SurfaceBase:
    """The surface evaluator of a face, its normal following the face's orientation.

    Args:
        face: a ``cq.Face``, a build123d ``Face`` or a ``TopoDS_Face``.
        exact_occt: evaluate through OCCT even for analytic faces.
        trim_tol: the 2-D tolerance of the face-boundary classifier.

    Returns:
        A numpy closed form for planes, cylinders, cones, spheres and tori, and for our
        own straight blends (:class:`cq_vrfillet.surfaces.blends.StraightBlend`), else an
        :class:`OCCTSurface`; ``contains`` tests the face's trimmed boundary.

    Example:
        >>> import cadquery as cq
        >>> top = from_face(cq.Workplane().box(2, 2, 2).faces(">Z").val())
        >>> top.normal([0.0, 0.0]).round(12).tolist()
        [0.0, 0.0, 1.0]
    """
    topo = as_topods_face(face)
    adaptor = BRepAdaptor_Surface(topo, True)
    sense = -1 if topo.Orientation() == TopAbs_Orientation.TopAbs_REVERSED else 1
    bounds = tuple(float(x) for x in BRepTools.UVBounds_s(topo))
    trim = FaceTrim(topo, trim_tol)
    kind = adaptor.GetType()
    if not exact_occt:
        closed = _closed_form(adaptor, kind, bounds, sense, trim)
        if closed is None and kind == _ST.GeomAbs_BSplineSurface:  # one of our straight blends: a cylinder
            closed = straight_blend(adaptor.BSpline(), bounds, sense, trim)
        if closed is not None:
            return closed
    period_u = adaptor.UPeriod() if adaptor.IsUPeriodic() else None
    period_v = adaptor.VPeriod() if adaptor.IsVPeriodic() else None
    patches = None if exact_occt else _patches_of(topo, adaptor)
    return OCCTSurface(adaptor, bounds, period_u, period_v, sense, trim, patches)


