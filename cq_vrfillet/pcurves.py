"""Pcurves: an edge's curve in the parameters of a face it lies on.

OCCT's General Fuse and the in-place insertion both need each new edge's pcurve on the
faces it bounds.  Computed by OCCT they are approximate projections whose deviation is
then bounded by a search, which is most of a split's time; here they are given first
where a closed form or a short fit does better:

- on a plane, exactly: a B-spline edge's poles mapped into the plane's parameters, a
  line's ends (``_give_planar_pcurves``, ``_planar_pcurve``);
- on a cylinder, cone, sphere or torus, a cubic fitted to the closed-form projections
  of the edge's points, as few spans as keep it within a target (``_give_pcurves``);
- after a split, the pcurves it left on the base faces for a blend's boundary edges
  are measured against the edge's feet on the face and, where they stray, replaced by
  interpolants through exact closest points (``sharpen_pcurves``).
"""

from __future__ import annotations

import math
from typing import List, Optional, Sequence, Tuple

import numpy as np
from scipy.interpolate import BSpline, make_interp_spline, make_lsq_spline

from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Curve2d, BRepAdaptor_Surface
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepTools import BRepTools
from OCP.Bnd import Bnd_Box
from OCP.Geom import Geom_BSplineCurve, Geom_Circle, Geom_Line, Geom_Plane, Geom_TrimmedCurve
from OCP.Geom2d import Geom2d_BSplineCurve, Geom2d_Circle, Geom2d_Line
from OCP.GeomAbs import GeomAbs_CurveType, GeomAbs_Shape, GeomAbs_SurfaceType
from OCP.GeomConvert import GeomConvert
from OCP.ShapeFix import ShapeFix_Edge
from OCP.TColStd import TColStd_Array1OfReal
from OCP.TColgp import TColgp_Array1OfPnt2d
from OCP.TopAbs import TopAbs_EDGE
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face, TopoDS_Shape
from OCP.gp import gp_Ax2, gp_Ax22d, gp_Dir, gp_Dir2d, gp_Pnt, gp_Pnt2d

from .adjacency import adjacency, boxes_meet, face_boxes
from .blend import piecewise_sites
from .brep import pcurve_adaptor, subshapes
from .occt_geometry import bspline_curve_arrays, geom2d_curve, known_arrays, remember_arrays
from .surfaces.analytic import Cone, Cylinder, Sphere, Torus
from .surfaces.occt import closed_form, from_face

FloatArray = np.ndarray


def _give_pcurves(faces: Sequence[TopoDS_Face], tools: Sequence[TopoDS_Shape], tol: float,
                  target: float = 5e-8, max_spans: int = 256) -> None:
    """Before the split: each tool edge that lies on the surface of a cylinder, cone,
    sphere or torus face among ``faces``, and passes inside that face, gets its pcurve
    there from the closed-form projection.

    The General Fuse would compute it by an approximate projection and then bound its
    deviation by a particle-swarm search (``GeomLib_CheckCurveOnSurface``): 80 % of the
    split of a ring's two faces.  The pcurve is a cubic on 4, 8, ... spans fitted by
    least squares to the projections of the edge's points, as few as keep it within
    ``target`` of them (a pcurve of as many spans as the edge's curve has knots makes
    every later volume and check of the face slow: a ring's contact circle needs 4
    where its curve has 259); the edge's tolerance covers its measured distance from
    the surface through the pcurve.  A tool needing more than ``max_spans`` is left to
    the splitter.
    """
    builder = BRep_Builder()
    curves = []
    for tool in tools:
        if tool.ShapeType() != TopAbs_EDGE or BRep_Tool.Degenerated_s(TopoDS.Edge_s(tool)):
            continue
        edge = TopoDS.Edge_s(tool)
        curve = BRepAdaptor_Curve(edge)
        t0, t1 = curve.FirstParameter(), curve.LastParameter()
        curves.append((edge, curve, t0, t1, np.array([curve.Value(float(t)).Coord() for t in np.linspace(t0, t1, 9)])))
    kinds = GeomAbs_SurfaceType
    curved = (kinds.GeomAbs_Cylinder, kinds.GeomAbs_Cone, kinds.GeomAbs_Sphere, kinds.GeomAbs_Torus)
    for face in faces:
        if BRepAdaptor_Surface(face, False).GetType() not in curved:
            continue  # planes have theirs exactly (_give_planar_pcurves); B-spline faces no closed form
        surface = from_face(face)
        if not isinstance(surface, (Cylinder, Cone, Sphere, Torus)):
            continue
        u_min, u_max, v_min, v_max = BRepTools.UVBounds_s(face)
        for edge, curve, t0, t1, points in curves:
            if BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0) is not None:
                continue  # a linkage edge with its pcurve from the fit
            uv = surface.project_points(points, np.zeros((len(points), 2)), extend=True)
            if np.linalg.norm(surface.value(uv) - points, axis=1).max() > 10.0 * tol or \
                    not any(surface.contains(p) for p in uv):
                continue  # not on this face
            pcurve = _fitted_pcurve(surface, curve, t0, t1, target, max_spans, (u_min + u_max, v_min + v_max))
            if pcurve is not None:
                spline, deviation = pcurve
                builder.UpdateEdge(edge, geom2d_curve(spline.t, spline.c, 3, False), face,
                                   max(deviation, BRep_Tool.Tolerance_s(edge)))


def _give_planar_pcurves(faces: Sequence[TopoDS_Face], tools: Sequence[TopoDS_Shape], target: float = 1e-9,
                         near: float = 0.01) -> None:
    """Before the split: each B-spline tool edge that lies on the plane of a face among
    ``faces`` (every pole within ``target`` of it) and comes near that face gets its
    exact pcurve there (:func:`_planar_pcurve`), which the General Fuse then uses
    instead of projecting the edge itself: 6 % of the split of a box edge's four faces,
    and the pcurves sharpen_pcurves would otherwise check.  So does a straight linkage
    made a line (:func:`_straight_linkage`, :func:`_line_on_plane`).

    Near: the face's box meets the edge's, enlarged by ``near`` times its diagonal.  The
    General Fuse pairs an edge only with the faces whose boxes its own meets (within
    tolerances and the fuzzy value, far below that margin), so a face the edge does not
    come near needs no pcurve of it: coplanar faces (11752.stp's end faces at
    x = ±573.88) took 24 of the 36 pcurves given on its 10 hole rims, which they never
    use.  The edge's poles are read once for all its planes (a rim's linkage has 256).
    """
    planes = [face for face in faces if isinstance(BRep_Tool.Surface_s(face), Geom_Plane)]
    if not planes:
        return
    plane_boxes = face_boxes(planes)
    builder = BRep_Builder()
    for tool in tools:
        if tool.ShapeType() != TopAbs_EDGE or BRep_Tool.Degenerated_s(TopoDS.Edge_s(tool)):
            continue
        edge = TopoDS.Edge_s(tool)
        spline = _edge_spline(edge, whole=True)
        line = None if spline is not None else BRep_Tool.Curve_s(edge, 0.0, 1.0)
        if spline is None and (line is None or not isinstance(line, Geom_Line)):
            continue
        box = Bnd_Box()
        BRepBndLib.Add_s(edge, box, False)
        box.Enlarge(near * box.SquareExtent() ** 0.5)
        close = np.flatnonzero(boxes_meet(plane_boxes, np.array([box.Get()])))
        if not close.size:
            continue
        poles = _poles(spline) if spline is not None else None
        for k in close:
            plane = BRep_Tool.Surface_s(planes[k])
            pcurve = (_pcurve_on_plane(spline, poles, plane, target) if spline is not None else
                      _line_on_plane(line, BRep_Tool.Range_s(edge), plane, target))
            if pcurve is not None:
                builder.UpdateEdge(edge, pcurve, planes[k], BRep_Tool.Tolerance_s(edge))


def _fitted_pcurve(surface, curve, t0: float, t1: float, target: float, max_spans: int, twice_middle):
    """The least-squares cubic pcurve of :func:`_give_pcurves` and the edge's distance
    from the surface through it; None past ``max_spans``.  Its knots are spread as the
    edge's own are (a contact curve turns fast where its spine does); periodic
    parameters are unwrapped along the edge and moved by whole periods to the face's
    middle."""
    ends = np.r_[t0, _c1_breaks(curve, t0, t1), t1]  # the edge curve's knots, ends included
    spans = 4
    while spans <= max_spans:
        inner = np.interp(np.linspace(0.0, 1.0, spans + 1)[1:-1], np.linspace(0.0, 1.0, len(ends)), ends)
        knots = np.r_[[t0] * 4, inner, [t1] * 4]
        breaks = knots[3:-3]  # t0, the inner knots, t1
        a, b = breaks[:-1], breaks[1:]
        ts = np.sort(np.r_[breaks, (a[:, None] + (b - a)[:, None] * np.array([0.125, 0.375, 0.625, 0.875])).ravel()])
        points = np.array([curve.Value(float(t)).Coord() for t in ts])
        uv = surface.project_points(points, np.zeros((len(ts), 2)), extend=True)
        for k, period in enumerate(surface.periods):
            if period:
                uv[:, k] = np.unwrap(uv[:, k], period=period)
                uv[:, k] += period * np.round((0.5 * twice_middle[k] - uv[:, k].mean()) / period)
        try:
            spline = make_lsq_spline(ts, uv, knots, k=3, method="norm-eq")  # banded: 10x faster than QR
        except (ValueError, np.linalg.LinAlgError):  # the samples do not satisfy Schoenberg-Whitney for these knots
            return None
        mids = 0.5 * (ts[1:] + ts[:-1])
        mid_points = np.array([curve.Value(float(t)).Coord() for t in mids])
        on_surface = surface.value(surface.project_points(mid_points, np.zeros((len(mids), 2)), extend=True))
        through = surface.value(spline(mids))
        if np.linalg.norm(through - on_surface, axis=1).max() <= target:
            deviation = max(float(np.linalg.norm(through - mid_points, axis=1).max()),
                            float(np.linalg.norm(surface.value(spline(ts)) - points, axis=1).max()))
            return spline, deviation
        spans *= 2
    return None


def _planar_pcurve(edge: TopoDS_Edge, face: TopoDS_Face, target: float = 1e-9, whole: bool = False):
    """The exact pcurve of a B-spline edge lying on a plane, or None.

    A plane is an affine map of its parameters, so the pcurve of a (rational) B-spline
    curve on it is the same B-spline with its poles expressed in the plane's frame:
    same knots, weights and parameter, no sampling.  None when the face is not a plane
    or the curve strays from it by more than ``target``.  ``whole``: of the edge's
    whole curve (valid on the edge's range too), not of the segment the edge uses.
    """
    surface = BRep_Tool.Surface_s(face)
    if not isinstance(surface, Geom_Plane):
        return None
    spline = _edge_spline(edge, whole)
    return None if spline is None else _pcurve_on_plane(spline, _poles(spline), surface, target)


def _edge_spline(edge: TopoDS_Edge, whole: bool):
    """The edge's B-spline curve, located (in the frame of the faces' surfaces): its whole
    curve, or (not ``whole``) the segment it uses, converted with the same parameter;
    None for a curve of another kind or a segment whose parameter moved."""
    curve = BRep_Tool.Curve_s(edge, 0.0, 1.0)  # located: in the frame of the face's surface
    if curve is None or curve.DynamicType().Name() != "Geom_BSplineCurve":
        return None
    if whole:  # the edge's whole curve (a tool cut back to a range of it): no segment to convert
        return curve
    first, last = BRep_Tool.Range_s(edge)
    spline = GeomConvert.CurveToBSplineCurve_s(Geom_TrimmedCurve(curve, first, last))
    if abs(spline.FirstParameter() - first) > 1e-12 or abs(spline.LastParameter() - last) > 1e-12:
        return None
    return spline


def _poles(spline) -> FloatArray:
    """A B-spline curve's poles, shape (n, 3)."""
    known = known_arrays(spline)
    if known is not None and known[1].shape[1] == 3:  # a periodic one's wrap left out
        return known[1][:known[1].shape[0] - known[3]] if known[4] else known[1]
    return np.array([spline.Pole(i).Coord() for i in range(1, spline.NbPoles() + 1)], dtype=float).reshape(-1, 3)


def _pcurve_on_plane(spline, poles: FloatArray, plane, target: float):
    """:func:`_planar_pcurve` of a B-spline with poles ``poles`` (n, 3) on a Geom_Plane, or
    None when a pole lies farther than ``target`` from it."""
    frame = plane.Position()
    x_axis, y_axis, normal = (np.array(d.Coord()) for d in (frame.XDirection(), frame.YDirection(), frame.Direction()))
    offsets = poles - np.array(frame.Location().Coord())
    if np.abs(offsets @ normal).max() > target:
        return None
    poles2d = TColgp_Array1OfPnt2d(1, len(poles))
    set_pole, pole = poles2d.SetValue, gp_Pnt2d()  # one point written over and copied in
    set_coord = pole.SetCoord
    for i, (u, v) in enumerate(zip((offsets @ x_axis).tolist(), (offsets @ y_axis).tolist()), 1):
        set_coord(u, v)
        set_pole(i, pole)
    if spline.IsRational():
        planar = Geom2d_BSplineCurve(poles2d, spline.Weights(), spline.Knots(), spline.Multiplicities(),
                                     spline.Degree(), spline.IsPeriodic())
    else:
        planar = Geom2d_BSplineCurve(poles2d, spline.Knots(), spline.Multiplicities(), spline.Degree(),
                                     spline.IsPeriodic())
    known = known_arrays(spline)
    if known is not None:  # the same knots and weights, the poles (a periodic one's wrap too) in the plane
        knots, poles3d, weights, degree, periodic = known
        offsets = poles3d - np.array(frame.Location().Coord())
        remember_arrays(planar, knots, np.c_[offsets @ x_axis, offsets @ y_axis], degree, periodic, weights)
    return planar


def _line_on_plane(line, ends: Tuple[float, float], plane, target: float):
    """The pcurve of a ``Geom_Line`` on a ``Geom_Plane`` it lies in (its points at the
    parameters ``ends`` within ``target`` of the plane): the 2-D line through its origin's
    (u, v) along its direction's, in the same parameter (the plane's parameters are
    lengths along orthonormal axes); else None."""
    frame = plane.Position()
    x_axis, y_axis, normal = (np.array(d.Coord()) for d in (frame.XDirection(), frame.YDirection(), frame.Direction()))
    position = line.Position()
    origin = np.array(position.Location().Coord()) - np.array(frame.Location().Coord())
    direction = np.array(position.Direction().Coord())
    if max(abs(float((origin + t * direction) @ normal)) for t in ends) > target:
        return None
    return Geom2d_Line(gp_Pnt2d(float(origin @ x_axis), float(origin @ y_axis)),
                       gp_Dir2d(float(direction @ x_axis), float(direction @ y_axis)))


_OFF_GRID = ((np.arange(65) + 0.381966) / 65.0).tolist()  # probe fractions off any dyadic grid


def faces_of_edge_among(solid: TopoDS_Shape, around, edge: TopoDS_Edge) -> List[TopoDS_Face]:
    """The solid's faces at ``edge``: from ``around`` (the adjacency of some of its faces,
    a change's new faces, or None) where it has the edge between two of them (or as a
    seam of one), else from the solid's own map.  A blend's edges lie between new faces;
    on a part of a thousand faces mapping every edge's faces costs about 2 ms."""
    if around is not None:
        found = around.faces_of_edge(edge)
        if len(found) == 2 or (len(found) == 1 and BRep_Tool.IsClosed_s(edge, found[0])):  # or a seam's one face
            return found
    return adjacency(solid).faces_of_edge(edge)


#: how far a blend boundary's pcurve on a base face may miss the feet of its 3-D curve
#: (:func:`sharpen_pcurves`), model units
PCURVE_TARGET = 1e-9


def sharpen_pcurves(solid: TopoDS_Shape, blend_face: TopoDS_Face, samples: int = 65,
                    max_samples: int = 1025, target: float = PCURVE_TARGET, joins: Sequence[TopoDS_Edge] = (),
                    around=None) -> None:
    """Give the base faces exact pcurves of the blend's boundary edges.

    The splitter computes the pcurves of the linkage edges on the base faces by an
    approximate projection (errors near 1e-7).  ``target`` stays at 1e-9: pcurves
    with thousands of spans make OCCT's adaptive area and volume integration
    (``BRepGProp`` with an ``eps``) wrong by 1e-5 relative, while the plain rule and
    a mesh still agree.  Each is replaced by an interpolating
    2-D B-spline through exact closest-point projections of the edge's 3-D curve, in
    the edge's own parameter, with as many points as it takes to stay within
    ``target`` of those feet; the old pcurve picks the right periodic branch.
    ``blend_face`` is the blend's face as ``solid`` holds it; ``joins``: edges whose
    pcurves are exact already (the cross section two blends share at a join, an iso-line
    on each: the gap between their rows is no pcurve's error, and its tolerance covers it).
    ``around``: the new faces' adjacency (:func:`faces_of_edge_among`), where the blend's
    edges are looked up before the whole solid's.

    A pcurve is measured against the feet of the curve on the face, not against the
    curve: a blend's boundary row on a curved face is an interpolation that leaves the
    face by a little (a ring's by 3.6e-9 on its cylinder), which no pcurve mends, and
    measured against the curve a sharp pcurve would be redone with 65, 129, 257 and
    513 points in vain.  The edge's tolerance covers the curve's distance from the face.
    """
    blend_surface = BRep_Tool.Surface_s(blend_face)
    c1_knots = not blend_surface.IsCNv(2)  # an interior knot of multiplicity degree − 1 or more
    if c1_knots:  # long boundaries over a wavy B-spline wall need more points, piece by piece
        max_samples = max(max_samples, 4097)
    builder = BRep_Builder()
    samplers: dict = {}
    closed_forms: dict = {}  # by face: its surface in closed form, or None (a face bounds several edges)
    for edge in subshapes(blend_face, TopAbs_EDGE):
        if BRep_Tool.IsClosed_s(edge, blend_face) or any(edge.IsSame(e) for e in joins):
            continue  # the blend's own seam, or a join
        for face in faces_of_edge_among(solid, around, edge):
            if face.IsSame(blend_face):
                continue
            curve = BRepAdaptor_Curve(edge)
            old = _ensured_pcurve(edge, face)
            t0, t1 = curve.FirstParameter(), curve.LastParameter()
            o0, o1 = old.FirstParameter(), old.LastParameter()
            fractions = np.array(_OFF_GRID)  # between the blend's cross sections, where its rows are exact
            probes = _conic_points(curve, t0 + fractions * (t1 - t0))
            probe_uv = _conic_points(old, o0 + fractions * (o1 - o0))
            if hash(face) not in closed_forms:
                closed_forms[hash(face)] = closed_form(face)
            closed = closed_forms[hash(face)]
            if closed is not None:  # a plane's, a cylinder's ... points in closed form
                old_error = float(np.linalg.norm(closed.value(probe_uv) - probes, axis=1).max())
            else:
                on_face = BRepAdaptor_Surface(face, False)  # OCCT evaluates the 65 probes fast
                old_error = max(math.dist(p, on_face.Value(u, v).Coord())
                                for p, (u, v) in zip(probes.tolist(), probe_uv.tolist()))
            # only a blend fitted with C1 knots (a foot crossing a B-spline face's knot
            # lines) has boundary curves that are C1 there; elsewhere a curve's C2
            # intervals come from approximations, and piecewise pcurves on them trip
            # OCCT's volume integration
            breaks = _c1_breaks(curve, t0, t1) if c1_knots else np.zeros(0)
            if old_error <= target and not breaks.size:  # the probes miss the splitter's misses at C1 knots
                continue
            planar = _planar_pcurve(edge, face)
            if planar is not None:
                builder.UpdateEdge(edge, planar, face, BRep_Tool.Tolerance_s(edge))
                continue
            base = from_face(face)
            if not breaks.size:  # the old pcurve may hit the feet of a curve that leaves the face
                feet = base.value(base.project_points(probes, probe_uv, extend=True))
                if float(np.linalg.norm(base.value(probe_uv) - feet, axis=1).max()) <= target:
                    continue
            # vectorised where they are B-splines (a linkage's pieces share one curve: made once)
            at_t, old_at = _sampler(curve, edge, None, samplers), _sampler(old, edge, face, samplers)
            n = samples
            while True:
                knots = None
                if breaks.size:  # the edge's curve is C1 there: sample and interpolate piece by piece
                    fractions, knots = piecewise_sites((breaks - t0) / (t1 - t0), n - 1, False)
                    ts, knots = t0 + fractions * (t1 - t0), t0 + knots * (t1 - t0)
                else:
                    ts = np.linspace(t0, t1, n)
                guesses = old_at(o0 + (o1 - o0) * (ts - t0) / (t1 - t0))
                points = at_t(ts)
                uv = base.project_points(points, guesses, extend=True)
                spline = make_interp_spline(ts, uv, k=3, t=knots)
                mids = 0.5 * (ts[:-1] + ts[1:])
                exact = at_t(mids)
                given = spline(mids)
                at = base.value(given)
                feet = base.value(base.project_points(exact, given, extend=True))
                error = float(np.linalg.norm(at - feet, axis=1).max())  # the pcurve's own miss
                if error <= target or 2 * n > max_samples:
                    break
                # the interpolant's miss falls as h^4: straight to the first count of the
                # doubling sequence (65, 129, 257, ...) where that law meets the target
                wanted = (n - 1) * (error / target) ** 0.25
                n = 2 * n - 1
                while n - 1 < wanted and 2 * n <= max_samples:
                    n = 2 * n - 1
            pcurve = geom2d_curve(spline.t, spline.c, 3, False)
            gap = float(np.linalg.norm(at - exact, axis=1).max())  # and the curve's distance from the face
            builder.UpdateEdge(edge, pcurve, face, max(gap, BRep_Tool.Tolerance_s(edge)))


def _ensured_pcurve(edge: TopoDS_Edge, face: TopoDS_Face) -> BRepAdaptor_Curve2d:
    """The adaptor of an edge's pcurve on a face, the pcurve projected by ``ShapeFix_Edge``
    where the edge has none there (a mitre's edge on a B-spline wall can come out of the
    split without one: OCCT makes a plane's on the fly, no other's); TopologyError, naming
    the edge, where none could be made (:func:`cq_vrfillet.brep.pcurve_adaptor`)."""
    if BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 1.0) is None:
        ShapeFix_Edge().FixAddPCurve(edge, face, False, BRep_Tool.Tolerance_s(edge))
    return pcurve_adaptor(edge, face)


def _sampler(adaptor, edge: TopoDS_Edge, face: Optional[TopoDS_Face], made: dict):
    """Points of an edge's curve (``face`` None) or of its pcurve on ``face`` at an array of
    parameters, shape (n, 3) or (n, 2), through its adaptor ``adaptor``: by scipy's
    B-spline evaluation where the curve is a B-spline without a location (a blend's
    boundary row, a fitted pcurve), else point by point through OCCT.  The evaluators
    are kept in ``made`` by curve (the pieces of one linkage share theirs)."""
    location = TopLoc_Location()
    if face is None:
        spline = BRep_Tool.Curve_s(edge, location, 0.0, 1.0)
    else:
        spline = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 1.0)
        location = TopLoc_Location()  # a pcurve has none of its own
    if not isinstance(spline, (Geom_BSplineCurve, Geom2d_BSplineCurve)) or not location.IsIdentity():
        return lambda ts: _each(adaptor, ts)
    found = made.get(id(spline))
    if found is not None and found[0] is spline:
        return found[1]
    vectorised = _scipy_points(spline)
    made[id(spline)] = (spline, vectorised)  # the curve held: its address is not reused meanwhile
    return vectorised


def _scipy_points(spline):
    """An OCCT B-spline curve (3-D or 2-D) as a function of an array of parameters giving
    its points, by scipy's evaluation (a rational one's homogeneous poles divided out)."""
    knots, poles, weights, degree, periodic = bspline_curve_arrays(spline)
    rational = weights is not None
    if rational:
        poles = np.c_[poles * weights[:, None], weights]
    # the arrays are an OCCT curve's, which holds them valid: scipy's checks are skipped
    curve = BSpline.construct_fast(np.ascontiguousarray(knots, dtype=float), np.ascontiguousarray(poles, dtype=float),
                                   int(degree), extrapolate="periodic" if periodic else True)

    def points(ts: FloatArray) -> FloatArray:
        value = curve(np.asarray(ts, dtype=float))
        return value[:, :-1] / value[:, -1:] if rational else value

    return points


def _conic_points(adaptor, ts: FloatArray) -> FloatArray:
    """A curve adaptor's points (3-D or 2-D) at the parameters ``ts``: a line's and a
    circle's in closed form (numpy), a B-spline's of few poles (a cut arc's three) by
    scipy (and so a B-spline this package made, whose arrays it keeps: a blend's boundary
    row), any other's point by point through OCCT."""
    kind = adaptor.GetType()
    ts = np.asarray(ts, dtype=float)[:, None]
    if kind == GeomAbs_CurveType.GeomAbs_Line:
        line = adaptor.Line()
        return np.array(line.Location().Coord()) + ts * np.array(line.Direction().Coord())
    if kind == GeomAbs_CurveType.GeomAbs_Circle:
        circle = adaptor.Circle()
        x_axis, y_axis = (np.array(axis.Direction().Coord()) for axis in (circle.XAxis(), circle.YAxis()))
        return np.array(circle.Location().Coord()) + circle.Radius() * (np.cos(ts) * x_axis + np.sin(ts) * y_axis)
    if kind == GeomAbs_CurveType.GeomAbs_BSplineCurve:
        spline = adaptor.BSpline()
        if adaptor.NbPoles() <= _FEW_POLES or known_arrays(spline) is not None:
            return _scipy_points(spline)(ts[:, 0])
    return _each(adaptor, ts[:, 0])


_FEW_POLES = 16  # below this, reading the poles costs less than OCCT's 65 points (ours are not read)


def _each(adaptor, ts: FloatArray) -> FloatArray:
    """A curve adaptor's points at the parameters ``ts``, point by point through OCCT."""
    return np.array([adaptor.Value(t).Coord() for t in np.asarray(ts, dtype=float).tolist()])


def _c1_breaks(curve, t0: float, t1: float) -> FloatArray:
    """The parameters inside (t0, t1) where an edge's 3-D curve is less than C2 (a blend
    boundary has double knots where the fit has them), shape (K,)."""
    n = curve.NbIntervals(GeomAbs_Shape.GeomAbs_C2)
    if n <= 1:
        return np.zeros(0)
    ends = TColStd_Array1OfReal(1, n + 1)
    curve.Intervals(ends, GeomAbs_Shape.GeomAbs_C2)
    x = np.array([ends.Value(i) for i in range(2, n + 1)])
    margin = 1e-9 * (t1 - t0)
    return x[(x > t0 + margin) & (x < t1 - margin)]


def circle_curve(circle: tuple):
    """The ``Geom_Circle`` of a circle (centre, unit axis, unit direction to its point at
    t = 0, radius), its parameter t the angle about the axis."""
    centre, axis, x_dir, radius = circle
    return Geom_Circle(gp_Ax2(gp_Pnt(*np.asarray(centre, dtype=float).tolist()), gp_Dir(*np.asarray(axis).tolist()),
                              gp_Dir(*np.asarray(x_dir).tolist())), float(radius))


def circle_pcurve(face: TopoDS_Face, circle: tuple, target: float = 1e-9, span: Optional[Tuple[float, float]] = None):
    """The exact pcurve on ``face`` of a circle (centre, unit axis, unit direction to its
    point at t = 0, radius; its parameter t the angle about the axis), or None.

    A circle in a plane is a circle of the plane's parameters (``Geom2d_Circle``, its axes
    the images of the circle's, so the parameter is the same).  On a surface of
    revolution about the circle's axis (cylinder, cone, sphere, torus) it is a parallel:
    u runs with the angle, ±1 a radian, at constant v (``Geom2d_Line``).  Either is
    checked at 16 points against the circle, to ``target`` times max(1, radius); None
    when it misses (another surface, another axis).

    Given ``span`` (the range of t the pcurve must cover), a circle on such a surface
    about another axis (a rim's contact circle on a sphere, whose axis is the rim's
    plane's normal) gets a fitted one instead (:func:`_fitted_circle_pcurve`): OCCT's
    projection of it misses by 1.2e-7 whatever tolerance it is asked for."""
    centre, axis, x_dir, radius = circle
    y_dir = np.cross(axis, x_dir)

    def points(t: FloatArray) -> FloatArray:
        t = np.asarray(t, dtype=float)[:, None]
        return centre + radius * (np.cos(t) * x_dir + np.sin(t) * y_dir)

    surface = closed_form(face)
    if surface is None:
        return None
    ts = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False) + 0.1
    if isinstance(BRep_Tool.Surface_s(face), Geom_Plane):
        uv = surface.project_points(np.array([centre, centre + x_dir, centre + y_dir]), np.zeros((3, 2)), extend=True)
        du, dv = uv[1] - uv[0], uv[2] - uv[0]
        if abs(np.hypot(*du) - 1.0) > 1e-12 or abs(np.hypot(*dv) - 1.0) > 1e-12 or abs(float(du @ dv)) > 1e-12:
            return None  # the circle's plane is not the face's
        pcurve = Geom2d_Circle(gp_Ax22d(gp_Pnt2d(*uv[0].tolist()), gp_Dir2d(*du.tolist()), gp_Dir2d(*dv.tolist())),
                               float(radius))
    else:
        start = surface.project_points(points(np.array([0.0, 0.5])), np.zeros((2, 2)), extend=True)
        period = surface.periods[0]
        if period is None:
            return None
        turn = (float(np.unwrap(start[:, 0], period=period)[1]) - float(start[0, 0])) / 0.5
        if abs(abs(turn) - 1.0) > 1e-9:  # u does not run with the circle's angle
            return None if span is None else _fitted_circle_pcurve(surface, points, span, target * max(1.0, radius))
        pcurve = Geom2d_Line(gp_Pnt2d(float(start[0, 0]), float(start[0, 1])), gp_Dir2d(math.copysign(1.0, turn), 0.0))
    uv = np.array([pcurve.Value(float(t)).Coord() for t in ts])
    if float(np.linalg.norm(surface.value(uv) - points(ts), axis=1).max()) > target * max(1.0, radius):
        return None if span is None else _fitted_circle_pcurve(surface, points, span, target * max(1.0, radius))
    return pcurve


#: the most samples a fitted circle pcurve takes (:func:`_fitted_circle_pcurve`)
FITTED_CIRCLE_SAMPLES = 1025


def _fitted_circle_pcurve(surface, points, span: Tuple[float, float], target: float):
    """A circle's pcurve on a surface with closed-form parameters (``surface``:
    :func:`cq_vrfillet.surfaces.occt.closed_form`), over ``span`` of its angle t: the
    cubic interpolating its points' parameters (periodic ones unwrapped along t) at 17,
    33, ... equal steps, until the surface along it meets the circle within ``target``
    halfway between samples and at a third of the way; None where the circle's points do
    not lie on the surface, or past ``FITTED_CIRCLE_SAMPLES`` (a circle through a
    sphere's pole, where u jumps)."""
    t0, t1 = float(span[0]), float(span[1])
    count = 17
    while count <= FITTED_CIRCLE_SAMPLES:
        ts = np.linspace(t0, t1, count)
        uv = surface.project_points(points(ts), np.zeros((count, 2)), extend=True)
        if float(np.linalg.norm(surface.value(uv) - points(ts), axis=1).max()) > target:
            return None  # the circle does not lie on the surface
        for k, period in enumerate(surface.periods):
            if period:
                uv[:, k] = np.unwrap(uv[:, k], period=period)
        spline = make_interp_spline(ts, uv, k=3)
        between = np.r_[0.5 * (ts[:-1] + ts[1:]), ts[:-1] + (ts[1:] - ts[:-1]) / 3.0]
        if float(np.linalg.norm(surface.value(spline(between)) - points(between), axis=1).max()) <= target:
            return geom2d_curve(spline.t, spline.c, 3, False)
        count = 2 * count - 1
    return None
