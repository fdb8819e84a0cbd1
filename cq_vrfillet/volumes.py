"""Volumes of solids and the shares of faces in them (the divergence theorem), for the
volume change of an insertion: OCCT's adaptive rule, and a plane's share in closed form.
"""

from __future__ import annotations

import collections
import functools
import math
from typing import Optional, Sequence, Tuple

import numpy as np

from OCP.BRep import BRep_Tool
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps
from OCP.TopAbs import TopAbs_EDGE
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS, TopoDS_Face, TopoDS_Shape
from OCP.gp import gp_Pnt


FloatArray = np.ndarray


def volume(shape: TopoDS_Shape, eps: float = 1e-9) -> float:
    """The volume by adaptive integration (the default Gauss rule is poor on NURBS faces)."""
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props, eps)
    return float(props.Mass())


def faces_volume(faces: Sequence[TopoDS_Face], near: FloatArray, eps: float = 1e-9) -> float:
    """Σ ∫ (x − x0)·n dA / 3 over faces (oriented as in their solid), x0 = ``near``: by the
    divergence theorem a closed solid's volume for any x0, and for the faces a change
    replaces, that change's share.  A plane's share is closed-form
    (:func:`_planar_share`); the other faces' come from OCCT's adaptive rule (relative
    error ``eps`` a face), as do the planes the closed form leaves (:func:`_signed_area`).
    Raises what OCCT's adaptive rule raises."""
    from OCP.BRepGProp import BRepGProp_Domain, BRepGProp_Face, BRepGProp_Vinert

    # one face at a time about the one point: BRepGProp.VolumeProperties on an open set
    # of faces takes its own reference and is not additive (one face alone gives 0)
    x0 = np.asarray(near, dtype=float)
    point = gp_Pnt(*x0.tolist())
    total = 0.0
    for face in faces:
        share = _planar_share(face, x0)
        if share is None:
            share = BRepGProp_Vinert(BRepGProp_Face(face), BRepGProp_Domain(face), point, eps).Mass()
        total += share
    return float(total)


def _planar_share(face: TopoDS_Face, near: FloatArray) -> Optional[float]:
    """A planar face's ∫ (x − x0)·n dA / 3: on a plane (x − x0)·n is the plane's signed
    distance from x0 along the face's outward normal, so the share is that distance
    times the face's area / 3, the area a 1-D integral over the face's pcurves
    (:func:`_signed_area`).  OCCT's adaptive rule integrates the same plane in 2-D and
    costs 6 ms on a strip bounded by a 512-span B-spline.  None when the face is not a
    plane, its location scales, or an edge's pcurve is of a kind not integrated here.

    The plane's parameters are lengths along its frame's X and Y directions (its frame
    may be left-handed: the parameters' normal is X × Y, not the frame's direction).
    """
    from OCP.Geom import Geom_Plane

    surface = BRep_Tool.Surface_s(face)  # located: in the frame the face is placed in
    if not isinstance(surface, Geom_Plane) or abs(face.Location().Transformation().ScaleFactor() - 1.0) > 1e-15:
        return None
    frame = surface.Position()
    origin = np.array(frame.Location().Coord())
    (xx, xy, xz), (yx, yy, yz) = frame.XDirection().Coord(), frame.YDirection().Coord()
    normal = np.array([xy * yz - xz * yy, xz * yx - xx * yz, xx * yy - xy * yx])  # D1u × D1v
    area = _signed_area(face)
    if area is None:
        return None
    return float((origin - near) @ normal) * area / 3.0


def _signed_area(face: TopoDS_Face, closure: float = 1e-12) -> Optional[float]:
    """The area of a face's parameter domain by Green's theorem, ½ ∮ (u dv − v du) over
    its edges' pcurves as the face orients them: positive where the face's normal is
    D1u × D1v, negative on a face turned the other way (so the area times the signed
    distance along D1u × D1v is the share along the outward normal).  Lines, circles and
    ellipses in closed form, B-splines by Gauss–Legendre on each span
    (:func:`_bspline_swept`), about a point of the boundary so that far-away parameters
    do not cancel.

    None for an edge of another kind, an internal, external or degenerated edge, a face
    without edges, or a boundary that does not close: where the pcurves' ends at a
    vertex lie a gap g apart (a STEP part has faces whose pcurves miss by 5e-4 mm with
    edges of tolerance 1e-7), the loop's area depends on how the gap is bridged, and
    OCCT's rule bridges it its own way (its result then differs by up to 6e-6); the
    boundary counts as closed when g times the face's size is at most ``closure`` of its
    area (432 of the part's 452 planes are, and there the two agree to 1e-13).
    """
    from OCP.BRepAdaptor import BRepAdaptor_Curve2d
    from OCP.GeomAbs import GeomAbs_CurveType
    from OCP.TopAbs import TopAbs_FORWARD, TopAbs_REVERSED
    from OCP.TopExp import TopExp_Explorer

    kinds = GeomAbs_CurveType
    pieces = []  # (pcurve, sense along the face's boundary, its first and last points)
    ends = {}  # a vertex's hash: the pcurves' ends at it
    balance = collections.Counter()  # a vertex's hash: boundary pieces leaving it less those arriving
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        edge = TopoDS.Edge_s(explorer.Current())
        explorer.Next()
        orientation = edge.Orientation()
        if orientation not in (TopAbs_FORWARD, TopAbs_REVERSED) or BRep_Tool.Degenerated_s(edge):
            return None
        curve = BRepAdaptor_Curve2d(edge, face)
        sense = 1.0 if orientation == TopAbs_FORWARD else -1.0
        first, last = (curve.Value(t).Coord() for t in (curve.FirstParameter(), curve.LastParameter()))
        start, end = (first, last) if sense > 0 else (last, first)
        for vertex, point, leaving in ((TopExp.FirstVertex_s(edge, True), start, 1),
                                       (TopExp.LastVertex_s(edge, True), end, -1)):
            if vertex.IsNull():
                return None
            ends.setdefault(hash(vertex), []).append(point)
            balance[hash(vertex)] += leaving
        pieces.append((curve, sense, first, last))
    if not pieces or any(balance.values()):
        return None  # no boundary, or one that does not close
    cu, cv = next(iter(ends.values()))[0]  # the centre: a point of the boundary
    twice = 0.0  # ∮ (p − centre) × dp
    for curve, sense, (u0, v0), (u1, v1) in pieces:
        kind, t0, t1 = curve.GetType(), curve.FirstParameter(), curve.LastParameter()
        if kind == kinds.GeomAbs_Line:
            swept = (u0 - cu) * (v1 - cv) - (v0 - cv) * (u1 - cu)
        elif kind in (kinds.GeomAbs_Circle, kinds.GeomAbs_Ellipse):
            # p = o + a cos t X + b sin t Y: (p − centre) × p' integrates to
            # a (o×X)(cos t1 − cos t0) + b (o×Y)(sin t1 − sin t0) + a b (X×Y)(t1 − t0), o about the centre
            conic = curve.Circle() if kind == kinds.GeomAbs_Circle else curve.Ellipse()
            a, b = (conic.Radius(),) * 2 if kind == kinds.GeomAbs_Circle else (conic.MajorRadius(), conic.MinorRadius())
            ou, ov = conic.Location().Coord()
            ou, ov = ou - cu, ov - cv
            (xu, xv), (yu, yv) = conic.XAxis().Direction().Coord(), conic.YAxis().Direction().Coord()
            swept = (a * (ou * xv - ov * xu) * (math.cos(t1) - math.cos(t0))
                     + b * (ou * yv - ov * yu) * (math.sin(t1) - math.sin(t0))
                     + a * b * (xu * yv - xv * yu) * (t1 - t0))
        elif kind == kinds.GeomAbs_BSplineCurve:
            swept = _bspline_swept(curve.BSpline(), t0, t1, np.array([cu, cv]))
            if swept is None:
                return None
        else:
            return None
        twice += sense * swept
    area = 0.5 * twice
    if not area:
        return None
    corners = np.array([point for points in ends.values() for point in points])
    gap = max(math.dist(points[0], point) for points in ends.values() for point in points[1:])
    size = max(float(np.ptp(corners, axis=0).max()), math.sqrt(abs(area)))
    return area if gap * size <= closure * abs(area) else None


@functools.lru_cache(maxsize=None)
def _gauss_legendre(count: int) -> Tuple[FloatArray, FloatArray]:
    """Gauss–Legendre nodes and weights on [-1, 1] (read-only arrays, kept: numpy's
    eigenvalue solve costs 0.3 ms)."""
    nodes, weights = np.polynomial.legendre.leggauss(count)
    nodes.flags.writeable = weights.flags.writeable = False
    return nodes, weights


def _bspline_swept(spline, t0: float, t1: float, centre: FloatArray, rel: float = 1e-14,
                   max_nodes: int = 64) -> Optional[float]:
    """∫ (p − centre) × p' dt over [t0, t1] of a 2-D B-spline, Gauss–Legendre on each span
    between its knots.  A polynomial spline of degree k makes the integrand a polynomial
    of degree 2k − 1, which k + 1 nodes a span integrate exactly (so does a rational one
    whose weights are equal to 1e-14).  A rational one's is
    not: from 2k + 2 nodes a span, doubled until two rules agree to ``rel`` of the
    integral of its magnitude (a circle's three 120° spans need 24), the finer rule's
    value; None past ``max_nodes`` or where the range leaves a non-periodic spline's."""
    from scipy.interpolate import BSpline

    periodic = spline.IsPeriodic()
    if periodic:
        spline = spline.Copy()  # one period, not periodic: OCCT's flat knots are then scipy's
        spline.SetNotPeriodic()
    degree, count = spline.Degree(), spline.NbPoles()
    flat = spline.KnotSequence()
    knots = np.array([flat.Value(i) for i in range(flat.Lower(), flat.Upper() + 1)])
    low, high = knots[degree], knots[count]
    if not periodic:
        span = 1e-12 * max(1.0, high - low)
        if t0 < low - span or t1 > high + span:
            return None
        t0, t1 = max(t0, low), min(t1, high)
    poles = np.array([spline.Pole(i).Coord() for i in range(1, count + 1)]) - centre
    rational = spline.IsRational()
    if rational:
        weights = np.array([spline.Weight(i) for i in range(1, count + 1)])
        # weights equal but for rounding (a box edge's linkage: 1 ± 4e-16) make the
        # polynomial spline of the same poles, within 2 × that spread of the curve's size
        rational = bool(np.ptp(weights) > 1e-14 * weights.max())
        if rational:
            poles = np.c_[poles * weights[:, None], weights]
    curve = BSpline(knots, poles, degree, extrapolate="periodic" if periodic else False)
    breaks = np.unique(knots[degree:count + 1])
    if periodic:  # the knots of every period the range meets
        period = high - low
        shifts = np.arange(np.floor((t0 - low) / period), np.ceil((t1 - low) / period) + 1)
        breaks = (breaks[None, :] + period * shifts[:, None]).ravel()
    breaks = np.unique(np.r_[t0, breaks[(breaks > t0) & (breaks < t1)], t1])

    def rule(nodes_per_span: int) -> Tuple[float, float]:
        nodes, weights_ = _gauss_legendre(nodes_per_span)
        half = 0.5 * np.diff(breaks)[:, None]
        t = ((0.5 * (breaks[1:] + breaks[:-1]))[:, None] + half * nodes).ravel()
        value, slope = curve(t), curve(t, nu=1)
        if rational:  # p = h / w, p' = (h' w − h w') / w²
            w, dw = value[:, 2:], slope[:, 2:]
            value, slope = value[:, :2] / w, (slope[:, :2] * w - value[:, :2] * dw) / w ** 2
        integrand = (value[:, 0] * slope[:, 1] - value[:, 1] * slope[:, 0]) * (half * weights_).ravel()
        return float(integrand.sum()), float(np.abs(integrand).sum())

    if not rational:
        return rule(degree + 1)[0]
    nodes = 2 * degree + 2
    coarse, _ = rule(nodes)
    while nodes < max_nodes:  # the nodes doubled until two rules agree
        nodes *= 2
        fine, magnitude = rule(nodes)
        if abs(fine - coarse) <= rel * magnitude:
            return fine
        coarse = fine
    return None
