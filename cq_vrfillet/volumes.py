"""Volumes of solids and the shares of faces in them (the divergence theorem), for the
volume change of an insertion: OCCT's adaptive rule, and a plane's share in closed form.
"""

from __future__ import annotations

import collections
import functools
import math
from typing import List, Optional, Sequence, Tuple

import numpy as np
from scipy.interpolate import BSpline

from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.BRepGProp import BRepGProp, BRepGProp_Domain, BRepGProp_Face, BRepGProp_Vinert
from OCP.BRepTools import BRepTools
from OCP.GProp import GProp_GProps
from OCP.Geom import (Geom_BSplineSurface, Geom_CylindricalSurface, Geom_Plane, Geom_RectangularTrimmedSurface,
                      Geom_SphericalSurface)
from OCP.Geom2d import Geom2d_BSplineCurve, Geom2d_Line
from OCP.GeomAbs import GeomAbs_BSplKnotDistribution, GeomAbs_CurveType
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FORWARD, TopAbs_REVERSED
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS, TopoDS_Face, TopoDS_Shape
from OCP.gp import gp_Pnt, gp_Pnt2d, gp_Vec, gp_Vec2d

from .adjacency import face_boxes
from .brep import pcurve_adaptor
from .occt_geometry import bspline_curve_arrays, greville, known_surface_arrays
from .vec import turned


FloatArray = np.ndarray


def volume(shape: TopoDS_Shape, eps: float = 1e-9) -> float:
    """The volume by adaptive integration (the default Gauss rule is poor on NURBS faces)."""
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props, eps)
    return float(props.Mass())


def faces_volume(faces: Sequence[TopoDS_Face], near: FloatArray, eps: float = 1e-9, closure: float = 1e-12
                 ) -> float:
    """Σ ∫ (x − x0)·n dA / 3 over faces (oriented as in their solid), x0 = ``near``: by the
    divergence theorem a closed solid's volume for any x0, and for the faces a change
    replaces, that change's share.  A plane's share is closed-form
    (:func:`_planar_share`), a cylinder's a 1-D rule on its pcurves refined until it
    holds (:func:`_curved_share`); the other faces' come from OCCT's adaptive rule
    (relative error ``eps`` a face), as do the planes and cylinders those leave.
    ``closure``: how far a plane's pcurves may miss each other at a vertex
    (:func:`_signed_area`).  Raises what OCCT's adaptive rule raises."""
    # one face at a time about the one point: BRepGProp.VolumeProperties on an open set
    # of faces takes its own reference and is not additive (one face alone gives 0)
    x0 = np.asarray(near, dtype=float)
    point = gp_Pnt(*x0.tolist())
    total = 0.0
    for face in faces:
        share = _planar_share(face, x0, closure)
        if share is None:
            share = _curved_share(face, x0)
        if share is None:
            share = _sphere_share(face, x0)
        if share is None:
            share = _symmetric_share(face, x0)
        if share is None:
            share = BRepGProp_Vinert(BRepGProp_Face(face), BRepGProp_Domain(face), point, eps).Mass()
        total += share
    return float(total)


def _untrimmed(face: TopoDS_Face):
    """The face's surface, located (in the frame the face is placed in), and the surface a
    rectangular trim restricts if it is one (a boolean leaves a cylinder so): the same
    parameters, which the pcurves bound anyway."""
    surface = BRep_Tool.Surface_s(face)
    while isinstance(surface, Geom_RectangularTrimmedSurface):
        surface = surface.BasisSurface()
    return surface


def _planar_share(face: TopoDS_Face, near: FloatArray, closure: float = 1e-12) -> Optional[float]:
    """A planar face's ∫ (x − x0)·n dA / 3: on a plane (x − x0)·n is the plane's signed
    distance from x0 along the face's outward normal, so the share is that distance
    times the face's area / 3, the area a 1-D integral over the face's pcurves
    (:func:`_signed_area`).  OCCT's adaptive rule integrates the same plane in 2-D and
    costs 6 ms on a strip bounded by a 512-span B-spline.  None when the face is not a
    plane, its location scales, an edge's pcurve is of a kind not integrated here, or
    the boundary does not close to ``closure`` (:func:`_signed_area`).

    The plane's parameters are lengths along its frame's X and Y directions (its frame
    may be left-handed: the parameters' normal is X × Y, not the frame's direction).
    """
    surface = _untrimmed(face)
    if not isinstance(surface, Geom_Plane) or abs(face.Location().Transformation().ScaleFactor() - 1.0) > 1e-15:
        return None
    frame = surface.Position()
    origin = np.array(frame.Location().Coord())
    (xx, xy, xz), (yx, yy, yz) = frame.XDirection().Coord(), frame.YDirection().Coord()
    normal = np.array([xy * yz - xz * yy, xz * yx - xx * yz, xx * yy - xy * yx])  # D1u × D1v
    area = _signed_area(face, closure)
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

    Where the pcurves' ends at a vertex miss each other, the loop is closed by the
    segment from the end that arrives there to the end that leaves (:func:`_bridges`):
    the area is then that of a closed loop, whatever the point it is taken about, and
    any other way round the gap g changes it by a sliver of the order of g².  (Without
    the segments the area moved by g times the distance to that point: a blend's cut
    vertices, where its linkage pcurve meets the next edge's within 4e-9 of the
    tolerance, left the face to OCCT's 2-D rule, 21 ms on a plate round a rounded post.)

    None for an edge of another kind, an internal, external or degenerated edge, a face
    without edges, or a boundary that does not close: the squares of its gaps summed
    more than ``closure`` of its area.  A STEP part has faces whose pcurves miss by 5e-4
    mm with edges of tolerance 1e-7; OCCT's rule bridges those gaps its own way (its
    result differs by up to 6e-6), and they stay with it.
    """
    boundary = _boundary(face)
    if boundary is None:
        return None
    pieces, ends = boundary
    bridges = _bridges(ends)
    area = _swept_area(pieces, ends, bridges)
    return area if area is not None and _closes(bridges, area, closure) else None


def _boundary(face: TopoDS_Face) -> Optional[Tuple[list, dict]]:
    """A face's edges' pcurves as the face orients them: (pcurve adaptor, sense along the
    face's boundary, its first and last points) for each, and for each vertex (by hash)
    the pcurves' ends at it, each with 1 where the boundary leaves the vertex there and
    -1 where it arrives.  None for an internal, external or degenerated edge, a face
    without edges, or a boundary whose pieces do not leave each vertex as often as they
    arrive at it."""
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
        curve = pcurve_adaptor(edge, face)
        sense = 1.0 if orientation == TopAbs_FORWARD else -1.0
        first, last = (curve.Value(t).Coord() for t in (curve.FirstParameter(), curve.LastParameter()))
        start, end = (first, last) if sense > 0 else (last, first)
        for vertex, point, leaving in ((TopExp.FirstVertex_s(edge, True), start, 1),
                                       (TopExp.LastVertex_s(edge, True), end, -1)):
            if vertex.IsNull():
                return None
            ends.setdefault(hash(vertex), []).append((point, leaving))
            balance[hash(vertex)] += leaving
        pieces.append((curve, sense, first, last))
    if not pieces or any(balance.values()):
        return None  # no boundary, or one that does not close
    return pieces, ends


def _bridges(ends: dict) -> List[Tuple[Tuple[float, float], Tuple[float, float]]]:
    """The segments that close :func:`_boundary`'s loop where its pcurves miss: at each
    vertex, each end where the boundary arrives to the nearest end where it leaves (any
    other pairing of the ends at a vertex changes an integral over the loop by the
    order of the gaps squared), as ((u, v) arriving, (u, v) leaving)."""
    bridges = []
    for points in ends.values():
        leaving = [point for point, sense in points if sense > 0]
        for arriving in (point for point, sense in points if sense < 0):
            k = min(range(len(leaving)), key=lambda i: math.dist(arriving, leaving[i]))
            bridges.append((arriving, leaving.pop(k)))
    return bridges


def _swept_area(pieces: list, ends: dict, bridges: Sequence = ()) -> Optional[float]:
    """½ ∮ (u dv − v du) over :func:`_boundary`'s pieces and the ``bridges`` across its
    gaps (:func:`_bridges`), about a point of the boundary; None for a pcurve of a kind
    not integrated here, or a zero area."""
    kinds = GeomAbs_CurveType
    cu, cv = next(iter(ends.values()))[0][0]  # the centre: a point of the boundary
    twice = 0.0  # ∮ (p − centre) × dp
    for (u0, v0), (u1, v1) in bridges:
        twice += (u0 - cu) * (v1 - cv) - (v0 - cv) * (u1 - cu)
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
            spline = curve.BSpline()
            swept = _arc_swept(spline, t0, t1, np.array([cu, cv]))
            if swept is None:
                swept = _bspline_swept(spline, t0, t1, np.array([cu, cv]))
            if swept is None:
                return None
        else:
            return None
        twice += sense * swept
    area = 0.5 * twice
    return area if area else None


def _arc_swept(spline, t0: float, t1: float, centre: FloatArray, rel: float = 1e-12) -> Optional[float]:
    """∫ (p − centre) × p' dt over [t0, t1] of a 2-D B-spline that is one circular arc, in
    closed form: about the circle's centre o it is (o − centre) × (p(t1) − p(t0)) + R² Δφ,
    Δφ the angle swept from p(t0) to p(t1).  A blend's cross sections are such arcs, and
    so are their pcurves on an end plane: one rational quadratic span whose legs are
    equally long and whose middle weight, over the ends', is the cosine of the angle
    between the chord and a leg (half the arc's angle, under π/2), each to ``rel``.
    :func:`_bspline_swept` doubles a Gauss rule until it settles there (24 nodes for a
    third of a circle).  None for any other spline."""
    if spline.IsPeriodic() or spline.Degree() != 2 or spline.NbPoles() != 3 or spline.NbKnots() != 2 \
            or not spline.IsRational():
        return None
    p0, p1, p2 = (np.array(spline.Pole(i).Coord()) for i in (1, 2, 3))
    w0, w1, w2 = (spline.Weight(i) for i in (1, 2, 3))
    leg_a, leg_b, chord = p1 - p0, p2 - p1, p2 - p0
    la, lb, lc = (float(np.hypot(*v)) for v in (leg_a, leg_b, chord))
    turn = float(leg_a[0] * leg_b[1] - leg_a[1] * leg_b[0])
    if abs(w0 - w2) > rel * w0 or abs(la - lb) > rel * max(la, lb) or turn == 0.0 or lc == 0.0:
        return None
    cos_half = float(leg_a @ chord) / (la * lc)
    if abs(w1 / w0 - cos_half) > rel or not 0.0 < cos_half < 1.0:
        return None
    radius = la * cos_half / math.sqrt(1.0 - cos_half * cos_half)  # the leg is R tan(half)
    inward = math.copysign(1.0, turn) * np.array([-leg_a[1], leg_a[0]]) / la  # towards the centre
    o = p0 + radius * inward
    q0, q1 = (np.array(spline.Value(t).Coord()) - o for t in (t0, t1))
    angle = math.atan2(float(q0[0] * q1[1] - q0[1] * q1[0]), float(q0 @ q1))  # |Δφ| < π on one span
    c = o - np.asarray(centre, dtype=float)
    step = q1 - q0
    return float(c[0] * step[1] - c[1] * step[0]) + radius * radius * angle


def _closes(bridges: Sequence, area: float, closure: float) -> bool:
    """Whether the squares of the gaps the ``bridges`` close sum to at most ``closure`` of
    the loop's ``area``: the order of what another way round them could change."""
    return sum(math.dist(a, b) ** 2 for a, b in bridges) <= closure * abs(area)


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
    spans = _bspline_spans(spline, t0, t1, centre)
    if spans is None:
        return None
    points, degree, rational, _ = spans

    def rule(nodes_per_span: int) -> Tuple[float, float]:
        value, slope, weights_ = points(nodes_per_span)
        integrand = (value[:, 0] * slope[:, 1] - value[:, 1] * slope[:, 0]) * weights_
        return float(integrand.sum()), float(np.abs(integrand).sum())

    if not rational:
        return rule(degree + 1)[0]
    return _refined(rule, 2 * degree + 2, rel, max_nodes)


def _refined(rule, nodes: int, rel: float, max_nodes: int, floor: float = 0.0) -> Optional[float]:
    """``rule(nodes)`` → (integral, integral of its magnitude) from ``nodes``, the nodes
    doubled until two rules agree to ``rel`` of the magnitude, or of ``floor`` where that
    is larger (a piece whose integrand is round-off, such as F dv along a line of nearly
    constant v): the finer rule's value; None past ``max_nodes``."""
    coarse, _ = rule(nodes)
    while nodes < max_nodes:  # the nodes doubled until two rules agree
        nodes *= 2
        fine, magnitude = rule(nodes)
        if abs(fine - coarse) <= rel * max(magnitude, floor):
            return fine
        coarse = fine
    return None


def _bspline_spans(spline, t0: float, t1: float, centre: FloatArray):
    """A 2-D B-spline's points about ``centre`` and its first derivatives at Gauss–Legendre
    nodes on each span between its knots in [t0, t1]: ``points(n)`` gives (p − centre,
    p', weights), shapes (m, 2), (m, 2), (m,), for n nodes a span; with the spline's
    degree, whether it is rational (weights equal to 1e-14 are not) and its poles about
    ``centre`` (of one period), shape (count, 2).  None where the range leaves a
    non-periodic spline's."""
    if not spline.IsPeriodic() and spline.NbPoles() <= _FEW_POLES:
        return _few_pole_spans(spline, t0, t1, centre)
    knots, raw_poles, weights, degree, periodic = bspline_curve_arrays(spline)  # one period when periodic
    count = raw_poles.shape[0]
    low, high = knots[degree], knots[count]
    if not periodic:
        inside = _within(t0, t1, low, high)
        if inside is None:
            return None
        t0, t1 = inside
    poles = cartesian = raw_poles - centre
    rational = weights is not None and _unequal(weights)
    if rational:
        poles = np.c_[poles * weights[:, None], weights]
    # the arrays are an OCCT curve's, which holds them valid: scipy's checks are skipped
    curve = BSpline.construct_fast(np.ascontiguousarray(knots, dtype=float), np.ascontiguousarray(poles, dtype=float),
                                   int(degree), extrapolate="periodic" if periodic else False)
    inner_knots = knots[degree:count + 1]  # non-decreasing: the distinct ones start each run
    breaks = inner_knots[np.r_[True, np.diff(inner_knots) > 0.0]]
    if periodic:  # the knots of every period the range meets
        period = high - low
        shifts = np.arange(np.floor((t0 - low) / period), np.ceil((t1 - low) / period) + 1)
        breaks = (breaks[None, :] + period * shifts[:, None]).ravel()
    breaks = np.unique(np.r_[t0, breaks[(breaks > t0) & (breaks < t1)], t1])

    def points(nodes_per_span: int) -> Tuple[FloatArray, FloatArray, FloatArray]:
        nodes, weights_ = _gauss_legendre(nodes_per_span)
        half = 0.5 * np.diff(breaks)[:, None]
        t = ((0.5 * (breaks[1:] + breaks[:-1]))[:, None] + half * nodes).ravel()
        value, slope = curve(t), curve(t, nu=1)
        if rational:  # p = h / w, p' = (h' w − h w') / w²
            w, dw = value[:, 2:], slope[:, 2:]
            value, slope = value[:, :2] / w, (slope[:, :2] * w - value[:, :2] * dw) / w ** 2
        return value, slope, (half * weights_).ravel()

    return points, degree, rational, cartesian


def _within(t0: float, t1: float, low: float, high: float) -> Optional[Tuple[float, float]]:
    """[t0, t1] held to a non-periodic spline's range [low, high] (within 1e-12 of its
    length, rounded onto it), or None where it leaves the range."""
    span = 1e-12 * max(1.0, high - low)
    if t0 < low - span or t1 > high + span:
        return None
    return max(t0, low), min(t1, high)


def _unequal(weights: FloatArray) -> bool:
    """Whether a rational spline's weights differ: weights equal but for rounding (a box
    edge's linkage: 1 ± 4e-16) make the polynomial spline of the same poles, within 2 ×
    that spread of the curve's size."""
    return bool(np.ptp(weights) > 1e-14 * weights.max())


#: a B-spline of at most this many poles is evaluated by OCCT node by node
#: (:func:`_few_pole_spans`): reading it into scipy costs more than its few nodes
_FEW_POLES = 16


def _few_pole_spans(spline, t0: float, t1: float, centre: FloatArray):
    """:func:`_bspline_spans` for a non-periodic B-spline of few poles (a straight
    blend's linkage pcurve has four), evaluated by OCCT's ``D1`` at each node."""
    degree, count = spline.Degree(), spline.NbPoles()
    inside = _within(t0, t1, spline.FirstParameter(), spline.LastParameter())
    if inside is None:
        return None
    t0, t1 = inside
    pole = spline.Pole
    cartesian = np.array([pole(i).Coord() for i in range(1, count + 1)]) - centre
    rational = spline.IsRational() and _unequal(np.array([spline.Weight(i) for i in range(1, count + 1)]))
    knots = np.array([spline.Knot(i) for i in range(1, spline.NbKnots() + 1)])
    breaks = np.unique(np.r_[t0, knots[(knots > t0) & (knots < t1)], t1])
    cu, cv = np.asarray(centre, dtype=float).tolist()
    at, slope_at = gp_Pnt2d(), gp_Vec2d()

    def points(nodes_per_span: int) -> Tuple[FloatArray, FloatArray, FloatArray]:
        t, weights_ = _nodes_on(breaks, nodes_per_span)
        value, slope = np.empty((t.size, 2)), np.empty((t.size, 2))
        for k, x in enumerate(t.tolist()):
            spline.D1(x, at, slope_at)
            value[k] = at.X() - cu, at.Y() - cv
            slope[k] = slope_at.X(), slope_at.Y()
        return value, slope, weights_

    return points, degree, rational, cartesian


# -- curved faces ---------------------------------------------------------------------------
def _closed_boundary(face: TopoDS_Face, closure: float
                     ) -> Optional[Tuple[list, Tuple[float, float, float, float], list]]:
    """:func:`_boundary`'s pieces of a face, its parameter box (u0, u1, v0, v1) and the
    :func:`_bridges` that close its gaps (a seam's vertex is met at both ends of the
    period: each end is bridged to the nearest end where the boundary goes the other
    way), or None where the squares of the gaps sum to more than ``closure`` of the box's
    area (an integral over the boundary then depends on more than a sliver of the order
    of g² at each gap g: see :func:`_signed_area`)."""
    boundary = _boundary(face)
    if boundary is None:
        return None
    pieces, ends = boundary
    bridges = _bridges(ends)
    bounds = BRepTools.UVBounds_s(face)  # the domain's size (a loop of one edge has one corner)
    u0, u1, v0, v1 = bounds
    if sum(math.dist(a, b) ** 2 for a, b in bridges) > closure * (u1 - u0) * (v1 - v0):
        return None
    return pieces, bounds, bridges


def _curved_share(face: TopoDS_Face, near: FloatArray, closure: float = 1e-12, rel: float = 1e-14,
                  many: int = 128) -> Optional[float]:
    """A cylinder's ∫ (x − x0)·n dA / 3 by Green's theorem in its parameter plane: with
    f(u, v) = (S − x0)·(S_u × S_v) and F = ∫ f du, the integral of f over the face's domain
    is ∮ F dv over its pcurves as the face orients them (so, as for :func:`_signed_area`,
    a face turned the other way gives the opposite sign).

    On S = C + R (cos u X + sin u Y) + v Z, f = R (−(c·X×Z) sin u + (c·Y×Z) cos u + s R)
    with c = C − x0 and s = (X × Y)·Z (±1: the frame may be left-handed), so F is
    closed-form; along a line F dv is closed-form or zero where it runs along v or u, and
    a B-spline whose bound on |∫ F dv| (max |F| times its poles' variation in v) is at
    most ``closure`` of the integral of |F dv| over the face is left out (a cut at one
    height, but for rounding); along the other pcurves (lines, circles, ellipses,
    B-splines) a Gauss–Legendre rule on each span doubled until two rules agree to
    ``rel`` of the integral of |F dv| over the face.  OCCT's adaptive rule (BRepGProp_Vinert at eps 1e-9)
    costs 23 ms on the cylinder a 30° plate cuts (two pcurves of 510 spans).

    Only where a pcurve is a B-spline of at least ``many`` poles (a blend's linkage), or
    on any cylinder for ``many`` 0: OCCT's rule takes 0.2 ms on a cylinder bounded by
    lines and a 65-pole cut, no more than this.  None there, and for another surface, a location that scales, a pcurve
    of another kind, a rule that does not settle, or a boundary that does not close:
    where the pcurves' ends at a vertex lie more than ``closure`` of the domain's size
    apart (F dv then depends on how the gap is bridged).
    """
    surface = _untrimmed(face)
    if not isinstance(surface, Geom_CylindricalSurface) or \
            abs(face.Location().Transformation().ScaleFactor() - 1.0) > 1e-15 or \
            not (many <= 0 or _long_pcurve(face, many)):
        return None
    closed = _closed_boundary(face, closure)
    if closed is None:
        return None
    pieces, bounds, bridges = closed
    twice = _cylinder_green(surface, pieces, bounds, near, rel, closure, bridges)
    return None if twice is None else twice / 3.0


def _sphere_share(face: TopoDS_Face, near: FloatArray, closure: float = 1e-12, rel: float = 1e-14
                  ) -> Optional[float]:
    """A sphere's ∫ (x − x0)·n dA / 3 by Green's theorem in its parameter plane, as
    :func:`_curved_share` takes a cylinder's: ∮ F dv over the face's pcurves, F = ∫ f du.

    On S = C + R d, d = cos v (cos u X + sin u Y) + sin v Z, S_u × S_v = s R² cos v d with
    s = (X × Y)·Z, so with c = C − x0 and c_X = c·X (and so on)
    f = s R² (R cos v + cos² v (c_X cos u + c_Y sin u) + c_Z sin v cos v) and
    F = s R² (R u cos v + cos² v (c_X sin u − c_Y cos u) + c_Z u sin v cos v), in closed
    form; along each pcurve (line, circle, ellipse, B-spline) a Gauss–Legendre rule on
    each span, doubled until two rules agree to ``rel`` of the integral of |F dv| over
    the face.  A corner's sphere (:mod:`cq_vrfillet.mitres`) is bounded by three
    pcurves of degree 7, where OCCT's adaptive rule at eps 1e-8 costs about 3 ms.  None
    for another surface, a location that scales, a pcurve of another kind, a rule that
    does not settle, or a boundary that does not close (as for :func:`_curved_share`)."""
    surface = _untrimmed(face)
    if not isinstance(surface, Geom_SphericalSurface) or \
            abs(face.Location().Transformation().ScaleFactor() - 1.0) > 1e-15:
        return None
    closed = _closed_boundary(face, closure)
    if closed is None:
        return None
    pieces, (u0, u1, v0, v1), bridges = closed
    frame = surface.Position()
    radius = surface.Radius()
    x, y, z = (np.array(d.Coord()) for d in (frame.XDirection(), frame.YDirection(), frame.Direction()))
    c = np.array(frame.Location().Coord()) - near
    cx, cy, cz = float(c @ x), float(c @ y), float(c @ z)
    scale = float(np.cross(x, y) @ z) * radius * radius

    def inner(u: FloatArray, v: FloatArray) -> FloatArray:  # F(u, v) = ∫ f du
        cos_v, sin_v = np.cos(v), np.sin(v)
        return scale * (radius * u * cos_v + cos_v * cos_v * (cx * np.sin(u) - cy * np.cos(u)) + cz * u * sin_v * cos_v)

    floor = radius * radius * (radius * max(abs(u0), abs(u1)) + abs(cx) + abs(cy) + abs(cz) * max(abs(u0), abs(u1))
                               ) * (v1 - v0)
    total = _boundary_integral(pieces, lambda value, slope: inner(value[:, 0], value[:, 1]) * slope[:, 1], floor, rel,
                               bridges=bridges)
    return None if total is None else total / 3.0


def _boundary_integral(pieces: list, integrand, floor: float, rel: float, closed_form=None,
                       bridges: Sequence = ()) -> Optional[float]:
    """∮ over :func:`_boundary`'s pieces (each with the sense the face gives it) of
    ``integrand(p, p')`` dt, p the pcurve's points (m, 2) and p' its slopes: a
    Gauss–Legendre rule on each span of each pcurve (line, circle, ellipse, B-spline),
    doubled until two rules agree to ``rel`` of ``floor`` and the integral of its
    magnitude; None for a pcurve of another kind or a rule that does not settle.
    ``closed_form(curve, kind, t0, t1, spans)``, when given, may give a piece's integral
    instead (``spans``: a B-spline's :func:`_bspline_spans`, else None), or None.  The
    ``bridges`` across the boundary's gaps (:func:`_bridges`) add their segments' own,
    by a rule of 4 nodes (they are as short as the gaps)."""
    kinds = GeomAbs_CurveType
    total = 0.0
    if bridges:
        nodes, weights = _gauss_legendre(4)
        t, w = 0.5 * (nodes + 1.0), 0.5 * weights
        for a, b in bridges:
            a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
            step = b - a
            if step.any():
                total += float((integrand(a + t[:, None] * step, np.broadcast_to(step, (t.size, 2))) * w).sum())
    for curve, sense, _, _ in pieces:
        kind, t0, t1 = curve.GetType(), curve.FirstParameter(), curve.LastParameter()
        spans = None
        if kind == kinds.GeomAbs_Line:
            line = curve.Line()
            (ou, ov), (du, dv) = line.Location().Coord(), line.Direction().Coord()
            points, start = _line_points(ou, ov, du, dv, t0, t1), 4
        elif kind in (kinds.GeomAbs_Circle, kinds.GeomAbs_Ellipse):
            points, start = _conic_points(curve, kind == kinds.GeomAbs_Circle, t0, t1), 6
        elif kind == kinds.GeomAbs_BSplineCurve:
            spans = _bspline_spans(curve.BSpline(), t0, t1, np.zeros(2))
            if spans is None:
                return None
            points, degree, _, _ = spans
            start = degree + 1  # its spans are short (a linkage's hundreds): half the nodes agree already
        else:
            return None
        known = None if closed_form is None else closed_form(curve, kind, t0, t1, spans)
        if known is not None:
            total += sense * known
            continue

        def rule(nodes_per_span: int, points=points) -> Tuple[float, float]:
            value, slope, weights = points(nodes_per_span)
            weighted = integrand(value, slope) * weights
            return float(weighted.sum()), float(np.abs(weighted).sum())

        along = _refined(rule, start, rel, 256, floor)
        if along is None:
            return None
        total += sense * along
    return total


# -- blends that are one span turned, or one section moved ----------------------------------
def _symmetric_share(face: TopoDS_Face, near: FloatArray) -> Optional[float]:
    """:func:`turned_share` of a ring's blend, :func:`arc_turned_share` of a partial ring's,
    or :func:`straight_share` of a straight one, or None."""
    for rule in (turned_share, arc_turned_share, straight_share):
        share = rule(face, near)
        if share is not None:
            return share
    return None



def _our_blend(face: TopoDS_Face) -> Optional[Tuple[object, FloatArray, FloatArray]]:
    """A blend face's surface as this package made it, with its poles (3, n, 3) and
    weights (3, n) (:func:`cq_vrfillet.occt_geometry.known_surface_arrays`): an unplaced
    rational B-spline, quadratic across (u ∈ [0, 1], three rows of poles, not periodic);
    None for any other face."""
    location = TopLoc_Location()
    surface = BRep_Tool.Surface_s(face, location)
    if not (location.IsIdentity() and isinstance(surface, Geom_BSplineSurface)) or surface.IsUPeriodic() \
            or surface.UDegree() != 2 or surface.NbUPoles() != 3:
        return None
    arrays = known_surface_arrays(surface)
    return None if arrays is None else (surface, *arrays)


def turned_share(face: TopoDS_Face, near: FloatArray, rel: float = 1e-13, tol: float = 1e-12) -> Optional[float]:
    """The share ∫ (x − x0)·n dA / 3 of a whole ring blend, from one of its spans.

    A blend between coaxial surfaces of revolution (:mod:`cq_vrfillet.revolved`) is a
    rational B-spline, quadratic across (u ∈ [0, 1], three rows of poles) and periodic
    cubic along v on uniform simple knots, whose m poles along each row are one pole
    turned about the axis by 2π/m, with one weight a row: each of its m spans is the
    first one turned (:func:`turned_axis` measures that on the poles).  About a point c of
    the axis the integrand is the same on every span, so the share about c is m times
    one span's, and the vector area ∫ n dA is m times the span's component along the axis;
    the share about x0 is then share(c) + (c − x0)·A/3.  On the span, with τ ∈ [0, 1] its
    parameter, the weights do not change along v, so S is a cubic in τ and the integrand
    (S − c)·(S_u × S_τ) of degree 8: 6 Gauss–Legendre nodes along are exact, and across
    (the rational arc) rules of 16 and 32 nodes must agree to ``rel``.  OCCT's adaptive
    rule takes about 1 ms on a ring's blend of 245 spans, this about a tenth of that.

    Only for a face that is the whole surface: unplaced, every edge a seam or a line on
    u = 0 or u = 1 (as a ring blend's are), both present; and only for a surface whose
    arrays this package made (:func:`cq_vrfillet.occt_geometry.known_surface_arrays`).
    None otherwise, and where the poles are not turned to ``tol`` of the surface's size.

    Args:
        face: the face, oriented as in its solid.
        near: the point x0, shape (3,).
        rel: the agreement of the two rules across, relative to the span's ∫ |f|.
        tol: how closely the poles must repeat under the turn, relative to their extent.
    """
    found = _our_blend(face)
    if found is None:
        return None
    surface, poles, weights = found
    if not (surface.IsVPeriodic() and surface.VDegree() == 3 and surface.IsCNv(2)
            and surface.VKnotDistribution() == GeomAbs_BSplKnotDistribution.GeomAbs_Uniform
            and _whole_strip(face, tol)):
        return None
    axis = turned_axis(poles, weights, tol)
    if axis is None:
        return None
    centre, direction = axis
    m = poles.shape[1]
    twice, twice_coarse, size, normal_sum = _first_span(poles[:, :4], weights[:, :4], centre)
    if not abs(twice - twice_coarse) <= rel * max(size, 1e-300):
        return None
    sign = -1.0 if face.Orientation() == TopAbs_REVERSED else 1.0
    x0 = np.asarray(near, dtype=float)
    # Σ over the m turned spans of ∫ n: the component along the axis, m times
    axial_area = m * float(normal_sum @ direction)
    return sign * (m * twice + axial_area * float((centre - x0) @ direction)) / 3.0


def arc_turned_share(face: TopoDS_Face, near: FloatArray, rel: float = 1e-13, tol: float = 1e-12
                     ) -> Optional[float]:
    """The share ∫ (x − x0)·n dA / 3 of a partial ring's blend, whole, from one of its spans.

    A partial ring's rows (:meth:`cq_vrfillet.revolved.RingCurves.turned_rows`) are a
    cubic along v on n uniform spans, clamped, each span the one before it turned about
    the axis by one angle a: the poles away from the three at each end are one pole
    turned, with one weight a row.  :func:`_turn_of_poles` measures that on the poles,
    and the end spans are compared with an inner one turned, at 5 × 4 points, to ``tol``
    of the surface's size.  About a point c of the axis each span's share is then the
    same, so the face's is n times an inner span's (by :func:`_first_span`'s rule), and
    its vector area is the span's turned by each multiple of a; the share about x0 is
    share(c) + (c − x0)·A / 3.

    Only for a face that is its whole surface (unplaced, its edges on the sides of
    [0, 1] × [0, 1]: a chain across faces' arc, cut at cross sections), of a surface
    this package made (:func:`cq_vrfillet.occt_geometry.known_surface_arrays`) with at
    least 8 spans; None otherwise.
    """
    found = _our_blend(face)
    if found is None:
        return None
    surface, poles, weights = found
    if surface.IsVPeriodic() or surface.VDegree() != 3 or surface.NbVKnots() < 9:
        return None
    n = surface.NbVKnots() - 1
    knots = np.array([surface.VKnot(i) for i in range(1, n + 2)])
    inner = [surface.VMultiplicity(i) for i in range(2, n + 1)]
    if abs(knots[0]) > tol or abs(knots[-1] - 1.0) > tol or any(k != 1 for k in inner) or \
            np.abs(np.diff(knots) - 1.0 / n).max() > tol or poles.shape[1] != n + 3:
        return None
    if not _on_rectangle(face, (0.0, 1.0, 0.0, 1.0), tol):
        return None
    turn = _turn_of_poles(poles[:, 3:n], weights[:, 3:n], tol)
    if turn is None:
        return None
    centre, direction, angle = turn
    extent = float(np.ptp(poles.reshape(-1, 3), axis=0).max())
    # the end spans are the inner ones turned too (the clamping changed their poles only)
    u = np.linspace(0.0, 1.0, 4)
    tau = np.linspace(0.0, 1.0, 5)
    h = 1.0 / n
    for end, inner_span in ((0, 3), (n - 1, n - 4)):
        ends = np.array([[surface.Value(a, (end + t) * h).Coord() for t in tau] for a in u])
        inner_points = np.array([[surface.Value(a, (inner_span + t) * h).Coord() for t in tau] for a in u])
        back = turned(inner_points.reshape(-1, 3), centre, direction, (end - inner_span) * angle)
        if np.abs(back - ends.reshape(-1, 3)).max() > tol * max(extent, 1e-300):
            return None
    twice, twice_coarse, size, normal_sum = _first_span(poles[:, 3:7], weights[:, 3:7], centre)
    if not abs(twice - twice_coarse) <= rel * max(size, 1e-300):
        return None
    # the n spans' vector areas: the inner span's (span 3) turned by (k − 3) a
    area = turned(normal_sum, np.zeros(3), direction, (np.arange(n) - 3) * angle).sum(axis=0)
    sign = -1.0 if face.Orientation() == TopAbs_REVERSED else 1.0
    x0 = np.asarray(near, dtype=float)
    return sign * (n * twice + float(area @ (centre - x0))) / 3.0


def _turn_of_poles(poles: FloatArray, weights: FloatArray, tol: float
                   ) -> Optional[Tuple[FloatArray, FloatArray, float]]:
    """(a point of the axis, its unit direction, the angle) of the turn that takes each pole
    (rows, k, 3) along each row to the next, each row with one weight; None when there is
    none to ``tol`` of the poles' extent (at least 4 poles a row)."""
    k = poles.shape[1]
    if k < 4 or np.abs(weights - weights[:, :1]).max() > 1e-13 * np.abs(weights).max():
        return None
    extent = float(np.ptp(poles.reshape(-1, 3), axis=0).max())
    limit = tol * max(extent, 1e-300)
    row = poles[int(np.argmax(np.linalg.norm(poles[:, 1] - poles[:, 0], axis=1)))]  # the widest-turning row
    a, b, c = row[0], row[1], row[2]
    normal = np.cross(b - a, c - b)
    length = float(np.linalg.norm(normal))
    if length <= limit * max(float(np.linalg.norm(b - a)), 1e-300):
        return None
    direction = normal / length
    # the circle through a, b, c: its centre in their plane
    ab, ac = b - a, c - a
    cross_ab_ac = np.cross(ab, ac)
    centre = a + (np.cross(cross_ab_ac, ab) * (ac @ ac) + np.cross(ac, cross_ab_ac) * (ab @ ab)) / \
        (2.0 * float(cross_ab_ac @ cross_ab_ac))
    ra, rb = a - centre, b - centre
    angle = math.atan2(float(np.cross(ra, rb) @ direction), float(ra @ rb))
    moved = turned(poles[:, :-1].reshape(-1, 3), centre, direction, angle)
    if np.abs(moved - poles[:, 1:].reshape(-1, 3)).max() > limit:
        return None
    return centre, direction, angle


def _first_span(poles: FloatArray, weights: FloatArray, centre: FloatArray
                ) -> Tuple[float, float, float, FloatArray]:
    """On the span of the uniform cubic B-spline along v whose poles are ``poles`` (3, 4, 3)
    and weights (3, 4), quadratic Bézier across: ∫ (S − c)·(S_u × S_τ) by 32 and by 16
    Gauss–Legendre nodes across (6 along, exact: see :func:`turned_share`), ∫ |that|, and
    ∫ S_u × S_τ, shape (3,)."""
    homogeneous = np.concatenate([poles * weights[..., None], weights[..., None]], axis=2)  # (3, 4, 4)
    along, along_slopes = _SPAN_BASIS[0] @ homogeneous, _SPAN_BASIS[1] @ homogeneous  # (3, nτ, 4)
    bern, bern_u, cell, fine_nodes = _ACROSS  # both rules' nodes across, the fine one's first
    h = np.tensordot(bern, along, 1)  # (nu, nτ, 4)
    h_u = np.tensordot(bern_u, along, 1)
    h_t = np.tensordot(bern, along_slopes, 1)
    point, d_u, d_t = _cartesian(h, h_u, h_t)
    normal = np.stack([d_u[..., 1] * d_t[..., 2] - d_u[..., 2] * d_t[..., 1],
                       d_u[..., 2] * d_t[..., 0] - d_u[..., 0] * d_t[..., 2],
                       d_u[..., 0] * d_t[..., 1] - d_u[..., 1] * d_t[..., 0]], axis=-1)
    weighted = cell * ((point - centre) * normal).sum(axis=-1)
    fine, coarse = float(weighted[:fine_nodes].sum()), float(weighted[fine_nodes:].sum())
    size = float(np.abs(weighted[:fine_nodes]).sum())
    return fine, coarse, size, (cell[:fine_nodes, :, None] * normal[:fine_nodes]).sum(axis=(0, 1))


def _cartesian(h: FloatArray, *slopes: FloatArray) -> Tuple[FloatArray, ...]:
    """Points and first derivatives from homogeneous ones (..., 4): p = h / w and
    p' = (h' − p w') / w for each of ``slopes``."""
    w = h[..., 3:]
    point = h[..., :3] / w
    return (point, *((slope[..., :3] - point * slope[..., 3:]) / w for slope in slopes))


def _span_basis(count: int) -> Tuple[FloatArray, FloatArray, FloatArray]:
    """The uniform cubic B-spline basis on one span and its slopes at ``count``
    Gauss–Legendre nodes of [0, 1], shapes (count, 4), and the nodes' weights."""
    tau, weights = _gauss_legendre(count)
    tau, weights = 0.5 * (tau + 1.0), 0.5 * weights
    basis = np.stack([(1 - tau) ** 3, 3 * tau ** 3 - 6 * tau ** 2 + 4, -3 * tau ** 3 + 3 * tau ** 2 + 3 * tau + 1,
                      tau ** 3], axis=1) / 6.0
    slopes = np.stack([-3 * (1 - tau) ** 2, 9 * tau ** 2 - 12 * tau, -9 * tau ** 2 + 6 * tau + 3,
                       3 * tau ** 2], axis=1) / 6.0
    return basis, slopes, weights


def _across(counts: Tuple[int, ...], along_weights: FloatArray) -> Tuple[FloatArray, FloatArray, FloatArray, int]:
    """The quadratic Bernstein basis and its slopes at the Gauss–Legendre nodes of [0, 1]
    of each count in turn, stacked (shapes (Σ counts, 3)), the tensor rules' cell weights
    (Σ counts, len(along_weights)), and the first count."""
    rows = []
    for count in counts:
        u, weights = _gauss_legendre(count)
        u, weights = 0.5 * (u + 1.0), 0.5 * weights
        rows.append((np.stack([(1 - u) ** 2, 2 * u * (1 - u), u ** 2], axis=1),
                     np.stack([-2 * (1 - u), 2 - 4 * u, 2 * u], axis=1), weights[:, None] * along_weights[None, :]))
    bern, bern_u, cell = (np.concatenate(parts) for parts in zip(*rows))
    return bern, bern_u, cell, counts[0]


_SPAN_BASIS = _span_basis(6)
_ARC = _across((32, 16), np.ones(1))
_ACROSS = _across((32, 16), _SPAN_BASIS[2])


def turned_axis(poles: FloatArray, weights: FloatArray, tol: float = 1e-12
                ) -> Optional[Tuple[FloatArray, FloatArray]]:
    """(a point of the axis, its unit direction), shapes (3,), about which the poles
    (rows, m, 3) along each row are one pole turned by 2π/m, one way or the other, each
    row with one weight (rows, m); None when they are not, to ``tol`` of their extent."""
    m = poles.shape[1]
    if m < 4 or np.abs(weights - weights[:, :1]).max() > 1e-13 * np.abs(weights).max():
        return None
    extent = float(np.ptp(poles.reshape(-1, 3), axis=0).max())
    limit = tol * max(extent, 1e-300)
    centre = poles[0].mean(axis=0)  # the centroid of m points equally spaced on a circle: its centre
    spread = poles[0] - centre
    direction = np.linalg.eigh(spread.T @ spread)[1][:, 0]  # the normal of the row's plane
    following = np.roll(poles, -1, axis=1)
    offsets = poles - centre
    axial = (offsets @ direction)[..., None] * direction
    radial = offsets - axial
    ortho = np.stack([direction[1] * radial[..., 2] - direction[2] * radial[..., 1],
                      direction[2] * radial[..., 0] - direction[0] * radial[..., 2],
                      direction[0] * radial[..., 1] - direction[1] * radial[..., 0]], axis=-1)
    angle = 2.0 * math.pi / m
    for turn in (angle, -angle):
        turned = centre + axial + math.cos(turn) * radial + math.sin(turn) * ortho
        if np.abs(turned - following).max() <= limit:
            return centre, direction
    return None


def _whole_strip(face: TopoDS_Face, tol: float) -> bool:
    """Whether a face is its V-periodic surface whole: its edges seams (or degenerate)
    and lines on u = 0 or u = 1, with both of those and a seam among them."""
    return _sides_taken(face, ((0, 0.0), (0, 1.0)), tol) == {0, 1, "seam"}


def _sides_taken(face: TopoDS_Face, sides: Sequence[Tuple[int, float]], tol: float) -> Optional[set]:
    """The sides of the face's parameter plane its edges lie on: each side (coordinate 0
    for u, 1 for v; its value) by its index, and "seam" for a seam; degenerate edges left
    out.  An edge lies on a side when its pcurve is a line along it, or a B-spline with
    every pole on it (the curve lies in the poles' hull).  None when an edge lies on none."""
    found: set = set()
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        edge = TopoDS.Edge_s(explorer.Current())
        explorer.Next()
        if BRep_Tool.Degenerated_s(edge):
            continue
        if BRep_Tool.IsClosed_s(edge, face):
            found.add("seam")
            continue
        pcurve = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 1.0)
        if isinstance(pcurve, Geom2d_Line):
            line = pcurve.Lin2d()
            location, along = line.Location().Coord(), line.Direction().Coord()
            points = [location]
            runs_along = [abs(along[1]) <= tol, abs(along[0]) <= tol]  # along u (v fixed), along v (u fixed)
        elif isinstance(pcurve, Geom2d_BSplineCurve):
            points = [pcurve.Pole(i).Coord() for i in range(1, pcurve.NbPoles() + 1)]
            runs_along = [True, True]
        else:
            return None
        side = next((k for k, (c, value) in enumerate(sides)
                     if runs_along[1 - c] and all(abs(p[c] - value) <= tol * max(1.0, abs(value)) for p in points)),
                    None)
        if side is None:
            return None
        found.add(side)
    return found


# -- a straight blend ------------------------------------------------------------------------
def straight_share(face: TopoDS_Face, near: FloatArray, rel: float = 1e-13, tol: float = 1e-12) -> Optional[float]:
    """The share ∫ (x − x0)·n dA / 3 of a straight blend trimmed square, from its first
    cross section.

    A blend between two planes (:func:`cq_vrfillet.fit.straight_fit`) is a rational
    B-spline, quadratic across (u ∈ [0, 1], three rows of poles) and cubic along v, whose
    poles along each row are the first one moved along one direction D in proportion to
    the knots' Greville abscissae γ_j, with one weight a row (:func:`straight_direction`
    measures that on the poles).  A B-spline reproduces a linear function from its values
    at the Greville abscissae, so the surface is S(u, v) = A(u) + (v − γ_0) D, A the
    rational arc of the first poles: an extrusion.  Its normal A'(u) × D is square to D,
    so over the rectangle [0, 1] × [v0, v1] the share is (v1 − v0) ∫ (A − x0)·(A' × D) du / 3,
    by Gauss–Legendre rules of 16 and 32 nodes that must agree to ``rel``.  OCCT's
    adaptive rule takes about 0.3 ms on a box edge's blend, this a tenth of that.

    Only for a face whose edges all lie on the sides of one such rectangle of its surface
    (lines or B-splines with every pole there), unplaced, of a surface whose arrays this
    package made (:func:`cq_vrfillet.occt_geometry.known_surface_arrays`); None otherwise,
    and where the poles are not so moved to ``tol`` of their extent.
    """
    found = _our_blend(face)
    if found is None or found[0].IsVPeriodic():
        return None
    surface, poles, weights = found
    flat = surface.VKnotSequence()
    knots = np.array([flat.Value(i) for i in range(flat.Lower(), flat.Upper() + 1)])
    direction = straight_direction(poles, weights, knots, surface.VDegree(), tol)
    if direction is None:
        return None
    u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
    if abs(u0) > tol or abs(u1 - 1.0) > tol or not _on_rectangle(face, (0.0, 1.0, v0, v1), tol):
        return _straight_green(face, poles, weights, direction, near, rel)
    bern, bern_u, cells, fine_nodes = _ARC
    cell = cells[:, 0]
    homogeneous = np.c_[poles[:, 0] * weights[:, :1], weights[:, :1]]  # (3, 4): the first cross section
    point, slope = _cartesian(bern @ homogeneous, bern_u @ homogeneous)
    normal = np.cross(slope, direction)
    weighted = cell * ((point - np.asarray(near, dtype=float)) * normal).sum(axis=1)
    fine, coarse = float(weighted[:fine_nodes].sum()), float(weighted[fine_nodes:].sum())
    if not abs(fine - coarse) <= rel * max(float(np.abs(weighted[:fine_nodes]).sum()), 1e-300):
        return None
    sign = -1.0 if face.Orientation() == TopAbs_REVERSED else 1.0
    return sign * (v1 - v0) * fine / 3.0


def _straight_green(face: TopoDS_Face, poles: FloatArray, weights: FloatArray, direction: FloatArray,
                    near: FloatArray, rel: float) -> Optional[float]:
    """:func:`straight_share` of a straight blend trimmed otherwise (a mitre, a slanted end
    cut): on the extrusion S = A(u) + (v − γ_0) D the integrand f = (S − x0)·(S_u × S_v)
    = (A − x0)·(A' × D) does not depend on v, so by Green's theorem its integral over
    the face's domain is ∮ −v f(u) du over the face's pcurves (:func:`_boundary_integral`),
    the arc A in closed form (one rational quadratic span).  None where the boundary is
    not of the kinds integrated or does not close."""
    closed = _closed_boundary(face, 1e-12)
    if closed is None:
        return None
    pieces, (u0, u1, v0, v1), bridges = closed
    homogeneous = np.c_[poles[:, 0] * weights[:, :1], weights[:, :1]]  # (3, 4): the first cross section
    x0 = np.asarray(near, dtype=float)

    h0, h1, h2 = homogeneous
    dx, dy, dz = direction.tolist()

    def f(u: FloatArray) -> FloatArray:  # (A − x0)·(A' × D), the cross product by components
        w = 1.0 - u
        h = np.outer(w * w, h0) + np.outer(2.0 * u * w, h1) + np.outer(u * u, h2)
        dh = np.outer(-2.0 * w, h0) + np.outer(2.0 - 4.0 * u, h1) + np.outer(2.0 * u, h2)
        point = h[:, :3] / h[:, 3:]
        slope = (dh[:, :3] - point * dh[:, 3:]) / h[:, 3:]
        sx, sy, sz = slope[:, 0], slope[:, 1], slope[:, 2]
        px, py, pz = point[:, 0] - x0[0], point[:, 1] - x0[1], point[:, 2] - x0[2]
        return px * (sy * dz - sz * dy) + py * (sz * dx - sx * dz) + pz * (sx * dy - sy * dx)

    size = float(np.abs(f(np.linspace(0.0, 1.0, 9))).max()) * max(abs(v0), abs(v1), v1 - v0)
    total = _boundary_integral(pieces, lambda value, slope: -value[:, 1] * f(value[:, 0]) * slope[:, 0], size, rel,
                               bridges=bridges)
    return None if total is None else total / 3.0


def straight_direction(poles: FloatArray, weights: FloatArray, knots: FloatArray, degree: int,
                       tol: float = 1e-12) -> Optional[FloatArray]:
    """D, shape (3,), such that the poles (rows, n, 3) along each row are its first pole
    moved by (γ_j − γ_0) D, γ the Greville abscissae of the full knot vector ``knots``
    of the given degree, each row with one weight (rows, n); None when they are not, to
    ``tol`` of their extent."""
    n = poles.shape[1]
    if n < 2 or knots.size != n + degree + 1 or \
            np.abs(weights - weights[:, :1]).max() > 1e-13 * np.abs(weights).max():
        return None
    abscissae = greville(knots, degree, n)
    run = abscissae - abscissae[0]
    if run[-1] <= 0.0:
        return None
    direction = (poles[0, -1] - poles[0, 0]) / run[-1]
    extent = float(np.ptp(poles.reshape(-1, 3), axis=0).max())
    moved = poles[:, :1] + run[None, :, None] * direction
    if np.abs(moved - poles).max() > tol * max(extent, 1e-300):
        return None
    return direction


def _on_rectangle(face: TopoDS_Face, box: Tuple[float, float, float, float], tol: float) -> bool:
    """Whether every edge of a face lies on a side of the parameter rectangle ``box``
    (u0, u1, v0, v1), each side taken (so the boundary is the rectangle's)."""
    u0, u1, v0, v1 = box
    return _sides_taken(face, ((0, u0), (0, u1), (1, v0), (1, v1)), tol) == {0, 1, 2, 3}


def _long_pcurve(face: TopoDS_Face, many: int) -> bool:
    """Whether one of the face's pcurves is a B-spline of at least ``many`` poles."""
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        pcurve = BRep_Tool.CurveOnSurface_s(TopoDS.Edge_s(explorer.Current()), face, 0.0, 1.0)
        explorer.Next()
        if isinstance(pcurve, Geom2d_BSplineCurve) and pcurve.NbPoles() >= many:
            return True
    return False


def _cylinder_green(surface, pieces: list, bounds: Tuple[float, float, float, float], near: FloatArray,
                    rel: float, closure: float, bridges: Sequence = ()) -> Optional[float]:
    """∮ F dv on a cylinder (:func:`_curved_share`) over :func:`_boundary`'s pieces and
    the ``bridges`` across its gaps, in the domain ``bounds`` (u0, u1, v0, v1)."""
    kinds = GeomAbs_CurveType
    frame = surface.Position()
    radius = surface.Radius()
    x, y, z = (np.array(d.Coord()) for d in (frame.XDirection(), frame.YDirection(), frame.Direction()))
    c = np.array(frame.Location().Coord()) - near
    ca, cb = float(c @ np.cross(x, z)), float(c @ np.cross(y, z))
    s = float(np.cross(x, y) @ z)

    def inner(u: FloatArray) -> FloatArray:  # F(u) = ∫ f du
        return radius * (ca * np.cos(u) + cb * np.sin(u) + s * radius * u)

    # the size of ∮ |F dv| over the face: the floor of each piece's rule
    u0, u1, v0, v1 = bounds
    floor = radius * (abs(ca) + abs(cb) + radius * max(abs(u0), abs(u1))) * (v1 - v0)

    def closed_form(curve, kind, t0: float, t1: float, spans) -> Optional[float]:
        if kind == kinds.GeomAbs_Line:
            line = curve.Line()
            (ou, _), (du, dv) = line.Location().Coord(), line.Direction().Coord()
            if dv == 0.0:
                return 0.0  # along u: dv = 0
            if du == 0.0:  # along v: F is constant there
                return float(inner(np.array([ou]))[0]) * dv * (t1 - t0)
        elif kind == kinds.GeomAbs_BSplineCurve:
            # along u at one v but for rounding: |∫ F dv| ≤ max |F| times the curve's
            # variation in v, at most its poles' (positive weights), and the curve lies in
            # its poles' hull; left out when that is as small a part of the whole as a gap
            # let through (a periodic one's range may run through parts of several periods)
            spline, poles = curve.BSpline(), spans[3]
            periods = math.ceil((t1 - t0) / spline.Period()) + 1 if spline.IsPeriodic() else 1
            most_F = radius * (abs(ca) + abs(cb) + radius * float(np.abs(poles[:, 0]).max()))
            if most_F * periods * float(np.abs(np.diff(poles[:, 1])).sum()) <= closure * floor:
                return 0.0
        return None

    return _boundary_integral(pieces, lambda value, slope: inner(value[:, 0]) * slope[:, 1], floor, rel, closed_form,
                              bridges)


def _line_points(ou: float, ov: float, du: float, dv: float, t0: float, t1: float):
    """A 2-D line's points and slopes at Gauss–Legendre nodes on [t0, t1] (cut in four):
    ``points(n)`` as for :func:`_bspline_spans`."""
    breaks = np.linspace(t0, t1, 5)

    def points(nodes_per_span: int) -> Tuple[FloatArray, FloatArray, FloatArray]:
        t, weights = _nodes_on(breaks, nodes_per_span)
        value = np.c_[ou + t * du, ov + t * dv]
        return value, np.broadcast_to(np.array([du, dv]), value.shape), weights

    return points


def _conic_points(curve, circle: bool, t0: float, t1: float):
    """A 2-D circle's or ellipse's points and slopes at Gauss–Legendre nodes on [t0, t1]
    (cut in pieces of at most a quarter turn): ``points(n)`` as for :func:`_bspline_spans`."""
    conic = curve.Circle() if circle else curve.Ellipse()
    a, b = (conic.Radius(),) * 2 if circle else (conic.MajorRadius(), conic.MinorRadius())
    o = np.array(conic.Location().Coord())
    x, y = np.array(conic.XAxis().Direction().Coord()), np.array(conic.YAxis().Direction().Coord())
    breaks = np.linspace(t0, t1, max(2, int(math.ceil(abs(t1 - t0) / (0.5 * math.pi))) + 1))

    def points(nodes_per_span: int) -> Tuple[FloatArray, FloatArray, FloatArray]:
        t, weights = _nodes_on(breaks, nodes_per_span)
        cos, sin = np.cos(t)[:, None], np.sin(t)[:, None]
        return o + a * cos * x + b * sin * y, -a * sin * x + b * cos * y, weights

    return points


def _nodes_on(breaks: FloatArray, nodes_per_span: int) -> Tuple[FloatArray, FloatArray]:
    """Gauss–Legendre nodes and weights, ``nodes_per_span`` on each interval between ``breaks``."""
    nodes, weights = _gauss_legendre(nodes_per_span)
    half = 0.5 * np.diff(breaks)[:, None]
    return ((0.5 * (breaks[1:] + breaks[:-1]))[:, None] + half * nodes).ravel(), (half * weights).ravel()


def vector_area(face: TopoDS_Face, rel: float = 1e-12) -> Optional[FloatArray]:
    """∫ n dA over a face (as oriented in its solid), shape (3,): by Stokes ½ ∮ x × dx
    along its boundary as the face's wires run: in closed form along lines, circles and
    ellipses, by Gauss–Legendre rules on each span of a B-spline (doubled until two agree
    to ``rel`` of the magnitude where it is rational), and along other curves by rules
    through their adaptor; a seam's two runs cancel and are left out.  None where a rule
    does not settle.

    With it a face's share about one point follows from its share about another,
    ∫ (x − x0)·n dA = ∫ (x − x1)·n dA + (x1 − x0)·∫ n dA: a blend far from the point a
    joint insertion takes its shares about has its share taken about its own point.
    """
    kinds = GeomAbs_CurveType
    total = np.zeros(3)
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        edge = TopoDS.Edge_s(explorer.Current())
        explorer.Next()
        if BRep_Tool.IsClosed_s(edge, face) or BRep_Tool.Degenerated_s(edge):
            continue  # a seam's two runs cancel; a degenerate edge sweeps nothing
        sign = -1.0 if edge.Orientation() == TopAbs_REVERSED else 1.0
        curve = BRepAdaptor_Curve(edge)
        kind, t0, t1 = curve.GetType(), curve.FirstParameter(), curve.LastParameter()
        if kind == kinds.GeomAbs_Line:
            line = curve.Line()
            origin, direction = np.array(line.Location().Coord()), np.array(line.Direction().Coord())
            piece = np.cross(origin, direction) * (t1 - t0)  # ∫ (o + t d) × d dt
        elif kind in (kinds.GeomAbs_Circle, kinds.GeomAbs_Ellipse):
            conic = curve.Circle() if kind == kinds.GeomAbs_Circle else curve.Ellipse()
            frame = conic.Position()
            c, x, y = (np.array(v.Coord()) for v in (frame.Location(), frame.XDirection(), frame.YDirection()))
            a, b = ((conic.Radius(),) * 2 if kind == kinds.GeomAbs_Circle else (conic.MajorRadius(), conic.MinorRadius()))

            def e(t: float) -> FloatArray:
                return a * math.cos(t) * x + b * math.sin(t) * y

            # x = c + e(t): x × x' = c × e' + a b (x_dir × y_dir)
            piece = np.cross(c, e(t1) - e(t0)) + a * b * np.cross(x, y) * (t1 - t0)
        elif kind == kinds.GeomAbs_BSplineCurve:  # (placed by the edge's location)
            piece = _bspline_sweep_vector(bspline_curve_arrays(curve.BSpline()), t0, t1, rel)
        else:
            piece = _adaptor_sweep_vector(curve, t0, t1, rel)
        if piece is None:
            return None
        total += sign * piece
    return 0.5 * total


def _adaptor_sweep_vector(curve, t0: float, t1: float, rel: float, max_nodes: int = 256) -> Optional[FloatArray]:
    """∫ x × x' dt along any curve through its adaptor, point by point: Gauss–Legendre on
    eight pieces, the nodes doubled until two rules agree to ``rel`` of the magnitude."""
    point, tangent = gp_Pnt(), gp_Vec()
    breaks = np.linspace(t0, t1, 9)

    def rule(nodes_per_piece: int) -> Tuple[FloatArray, float]:
        nodes, weights = _gauss_legendre(nodes_per_piece)
        half = 0.5 * np.diff(breaks)[:, None]
        ts = ((0.5 * (breaks[1:] + breaks[:-1]))[:, None] + half * nodes).ravel()
        values, slopes = np.empty((ts.size, 3)), np.empty((ts.size, 3))
        for k, t in enumerate(ts.tolist()):
            curve.D1(t, point, tangent)
            values[k], slopes[k] = point.Coord(), tangent.Coord()
        integrand = np.cross(values, slopes) * (half * weights).ravel()[:, None]
        return integrand.sum(axis=0), float(np.linalg.norm(integrand, axis=1).sum())

    return _refined_vector(rule, 8, rel, max_nodes)


def _refined_vector(rule, nodes: int, rel: float, max_nodes: int) -> Optional[FloatArray]:
    """:func:`_refined` for a vector integral: ``rule(nodes)`` → (integral, integral of
    its magnitude), the nodes doubled until two rules agree to ``rel`` of the magnitude
    in every component; None past ``max_nodes``."""
    coarse, _ = rule(nodes)
    while nodes < max_nodes:
        nodes *= 2
        fine, magnitude = rule(nodes)
        if float(np.abs(fine - coarse).max()) <= rel * magnitude:
            return fine
        coarse = fine
    return None


def _bspline_sweep_vector(arrays, t0: float, t1: float, rel: float, max_nodes: int = 64) -> Optional[FloatArray]:
    """∫ x × x' dt of a 3-D B-spline (``bspline_curve_arrays``) over [t0, t1]: Gauss–
    Legendre on each span, from degree + 1 nodes (exact for a polynomial one) doubled
    until two rules agree to ``rel`` of the integral of |x × x'| (a rational one)."""
    knots, poles, weights, degree, periodic = arrays
    rational = weights is not None and _unequal(weights)
    coefficients = np.c_[poles * weights[:, None], weights] if rational else poles
    curve = BSpline(knots, coefficients, degree, extrapolate="periodic" if periodic else False)
    count = poles.shape[0]
    low, high = knots[degree], knots[count]
    breaks = np.unique(knots[degree:count + 1])
    if periodic:
        period = high - low
        shifts = np.arange(np.floor((t0 - low) / period), np.ceil((t1 - low) / period) + 1)
        breaks = (breaks[None, :] + period * shifts[:, None]).ravel()
    elif t0 < low - 1e-12 * max(1.0, abs(low)) or t1 > high + 1e-12 * max(1.0, abs(high)):
        return None
    breaks = np.unique(np.r_[t0, breaks[(breaks > t0) & (breaks < t1)], t1])

    def rule(nodes_per_span: int) -> Tuple[FloatArray, float]:
        nodes, node_weights = _gauss_legendre(nodes_per_span)
        half = 0.5 * np.diff(breaks)[:, None]
        t = ((0.5 * (breaks[1:] + breaks[:-1]))[:, None] + half * nodes).ravel()
        w = (half * node_weights).ravel()
        value, slope = curve(t), curve(t, nu=1)
        if rational:  # x = h / w, x' = (h' w − h w') / w²
            h, hw, dh, dw = value[:, :3], value[:, 3:], slope[:, :3], slope[:, 3:]
            value, slope = h / hw, (dh * hw - h * dw) / hw ** 2
        integrand = np.cross(value, slope) * w[:, None]
        return integrand.sum(axis=0), float(np.linalg.norm(integrand, axis=1).sum())

    if not rational:
        return rule(degree + 1)[0]
    return _refined_vector(rule, degree + 1, rel, max_nodes)


#: a face whose own point lies farther from the common one than this many times its box's
#: diagonal has its share taken about its own point (:func:`shares_about`)
FAR = 6.0


def shares_about(faces: Sequence[TopoDS_Face], points: Sequence[FloatArray], near: FloatArray,
                 eps: float = 1e-9) -> float:
    """Σ of the faces' shares about ``near`` (:func:`faces_volume`); a face far from it
    (``FAR``) has its share taken about its own point of ``points`` and moved to ``near``
    by its :func:`vector_area` (about ``near`` itself where that cannot be found).
    OCCT's adaptive rule works ten times as hard on a blend a metre from the point (ten
    hole rims of 11752.stp in one insertion: 45 ms of shares against 20).  The vector
    area runs along the edges' curves, which lie within their tolerance of the face (a
    ring's circles 4e-9 from its rows), so the moved share misses a tensor Gauss rule's
    by about as much as OCCT's rule about the far point does (1e-6 against 5e-7 mm³ on a
    share of 1038 mm³, half a metre away): the volume change is judged by its sign."""
    x0 = np.asarray(near, dtype=float)
    total = 0.0
    for face, point in zip(faces, points):
        symmetric = _symmetric_share(face, x0)  # exact about any point
        if symmetric is not None:
            total += symmetric
            continue
        x1 = np.asarray(point, dtype=float)
        box = face_boxes([face])[0]
        far = float(np.linalg.norm(x1 - x0)) > FAR * float(np.linalg.norm(box[3:] - box[:3]))
        area = vector_area(face) if far else None
        if area is None:
            total += faces_volume([face], x0, eps)
        else:
            total += faces_volume([face], x1, eps) + float((x1 - x0) @ area) / 3.0
    return float(total)
