"""Where an open chain's blend ends: its cut by an end face.

The blend is made to run past the chain's ends; each end face's surface cuts it along a
curve from its P side (α = 0) to its Q side (α = 1), which bounds the blend there and
becomes an edge of the end face.  On a plane the cut is found directly: the blend's
cross section itself where the plane holds one (``_cross_section_on_plane``), else the
plane's crossings at Chebyshev–Lobatto values of α, interpolated by one B-spline with
its pcurve on the blend (``_plane_cut_edges``).  On other surfaces ``GeomInt_IntSS``
intersects the two surfaces, with the B-rep section of the two faces as the fallback
(``_cut_edges``).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, List, Optional, Tuple

import numpy as np
from scipy.interpolate import BSpline, make_interp_spline

from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAlgoAPI import BRepAlgoAPI_Section
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace
from OCP.Bnd import Bnd_Box
from OCP.Geom import Geom_BSplineSurface, Geom_Plane
from OCP.Geom2d import Geom2d_Line
from OCP.GeomInt import GeomInt_IntSS
from OCP.TopAbs import TopAbs_EDGE
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS_Edge, TopoDS_Face, TopoDS_Shape
from OCP.gp import gp_Dir2d, gp_Pnt2d

from .brep import subshapes
from .errors import TopologyError
from .occt_geometry import geom2d_curve, geom_curve, read_curve_arrays, remember_arrays, surface_poles

if TYPE_CHECKING:
    from .topology import BlendFace

FloatArray = np.ndarray


def _section_edges(face_a: TopoDS_Shape, face_b: TopoDS_Shape) -> List[TopoDS_Edge]:
    # approximated: without it OCCT returns the walked polyline (a degree-1 curve of a
    # thousand poles), which makes every later sewing, projection and volume slow
    section = BRepAlgoAPI_Section(face_a, face_b, False)
    section.Approximation(True)
    section.SetNonDestructive(True)  # the faces may be the caller's
    section.Build()
    if not section.IsDone():
        return []
    return subshapes(section.Shape(), TopAbs_EDGE)


def _knot_vector(surface: Geom_BSplineSurface, along_u: bool) -> FloatArray:
    """A B-spline surface's knots in one direction, each repeated by its multiplicity, shape (m,)."""
    count, knot, multiplicity = ((surface.NbUKnots(), surface.UKnot, surface.UMultiplicity) if along_u else
                                 (surface.NbVKnots(), surface.VKnot, surface.VMultiplicity))
    return np.repeat([knot(i) for i in range(1, count + 1)], [multiplicity(i) for i in range(1, count + 1)])


def _plane_crossings(surface: Geom_BSplineSurface, plane) -> Optional[Tuple[FloatArray, List[Tuple[float, float, float]]]]:
    """Where a blend's surface crosses a plane, each crossing one graph β(α) over the
    whole strip, if it provably is.

    The signed distance to the plane is g(α, β) / w(α, β) with w > 0 the surface's
    weight and g the B-spline of the coefficients h_ij = w_ij (P_ij − O)·n.  A β span
    whose coefficients (all α rows) are of one sign holds no zero (convex hull).  The
    spans that are not make runs of neighbouring spans, one per crossing (an arc's blend
    whose two ends lie on one plane, a half ring's on the meridian plane it ends on,
    crosses it twice).  Where a run's coefficients' differences along β are of one
    sign, ∂g/∂β keeps that sign there, and where g takes the opposite signs at the
    run's two ends, for every α, each α has exactly one β on the plane in the run.

    Returns h, shape (nu, nv), and for each crossing the sign of ∂g/∂β (±1) and the β
    range [β_lo, β_hi] that holds it.  None when the test fails for any of them or
    nothing crosses (the caller intersects in general).
    """
    if surface.IsUPeriodic() or surface.IsVPeriodic():
        return None
    poles, weights = surface_poles(surface)
    nv = weights.shape[1]
    frame = plane.Position()
    origin, normal = np.array(frame.Location().Coord()), np.array(frame.Direction().Coord())
    heights = weights * ((poles - origin) @ normal)  # (nu, nv)
    degree = surface.VDegree()
    margin = 1e-12 * float(np.abs(heights).max())
    spans = heights[:, np.arange(nv - degree)[:, None] + np.arange(degree + 1)[None, :]]  # (nu, spans, degree + 1)
    one_sign = (spans > margin).all(axis=(0, 2)) | (spans < -margin).all(axis=(0, 2))
    crossed = np.flatnonzero(~one_sign)
    if not crossed.size:
        return None
    v_knots = _knot_vector(surface, False)
    found = []
    for run in np.split(crossed, np.flatnonzero(np.diff(crossed) > 1) + 1):
        lo, hi = int(run[0]), int(run[-1])
        rises = np.diff(heights[:, lo:hi + degree + 1], axis=1)
        sense = 1.0 if (rises > margin).all() else -1.0 if (rises < -margin).all() else 0.0
        # the first coefficient of span lo and the last of span hi are the values at the
        # run's ends (the surface's clamped ends) or lie in a span of one sign there
        if not sense or not ((sense * heights[:, lo] < -margin).all() and
                             (sense * heights[:, hi + degree] > margin).all()):
            return None
        found.append((sense, float(v_knots[lo + degree]), float(v_knots[hi + degree + 1])))
    return heights, found


def _plane_cut_edges(blend: BlendFace, plane, samples: int = 13, degree: int = 7, target: float = 5e-8,
                     max_samples: int = 193) -> Optional[List[TopoDS_Edge]]:
    """The curves where the untrimmed blend crosses a plane, each in the blend's
    parameter α (one per crossing of :func:`_plane_crossings`).

    Where the plane holds a whole cross section (:func:`_cross_section_on_plane`), that
    one, through the crossing at α = ½: one Newton solve.  Else at ``samples``
    Chebyshev–Lobatto values of α ∈ [0, 1] the β on the plane is found by safeguarded
    Newton steps on g(α, β), all α at once; the 3-D points (exact surface points on
    the plane) and the (α, β) pairs are interpolated by one B-spline of ``degree`` in
    α, which gives the edge's 3-D curve (its poles are affine combinations of points on
    the plane, so it lies on the plane) and its pcurve on the blend in the same
    parameter.  The sample count doubles until the curve and the surface along the
    pcurve agree within ``target`` halfway between samples; the edge's tolerance is
    twice that deviation (at least 1e-7), as for :func:`_cut_edges`'s curves.  Few
    spans of a high degree, not many of a low one: OCCT's General Fuse works span by
    span (arc lengths, boxes), and 13 samples of degree 7 (6 spans) come within 1.1e-8
    on the test suite's blends, where 33 of degree 5 on evenly spaced α (28 spans) cost
    the split ~10 % more.  None when a crossing is not one graph over the strip, Newton
    does not settle, or the target is not met: the caller intersects in general.
    """
    surface = blend.surface
    crossings = _plane_crossings(surface, plane)
    if crossings is None:
        return None
    heights, found = crossings
    u_knots = _knot_vector(surface, True)
    v_knots = _knot_vector(surface, False)
    frame = plane.Position()
    origin, normal = np.array(frame.Location().Coord()), np.array(frame.Direction().Coord())
    edges = []
    for sense, beta_lo, beta_hi in found:
        edge = _crossing_edge(surface, heights, sense, beta_lo, beta_hi, u_knots, v_knots, origin, normal,
                              samples, degree, target, max_samples)
        if edge is None:
            return None
        edges.append(edge)
    return edges


def _crossing_edge(surface: Geom_BSplineSurface, heights: FloatArray, sense: float, beta_lo: float, beta_hi: float,
                   u_knots: FloatArray, v_knots: FloatArray, origin: FloatArray, normal: FloatArray,
                   samples: int, degree: int, target: float, max_samples: int) -> Optional[TopoDS_Edge]:
    """One crossing of :func:`_plane_cut_edges`, in the β range [beta_lo, beta_hi] where
    g rises with ``sense``."""

    def on_plane(alpha: FloatArray) -> Optional[FloatArray]:
        """The β on the plane at each α, by safeguarded Newton steps; None if they do not settle."""
        rows = BSpline(u_knots, heights, surface.UDegree())(alpha)  # (n, nv): g(α_k, ·)'s coefficients
        height = BSpline(v_knots, rows.T, surface.VDegree())
        slope = height.derivative()
        low, high = np.full(alpha.size, beta_lo), np.full(alpha.size, beta_hi)
        beta = 0.5 * (low + high)
        for _ in range(100):
            value = sense * np.diagonal(height(beta))
            low, high = np.where(value < 0.0, beta, low), np.where(value > 0.0, beta, high)
            step = beta - value / (sense * np.diagonal(slope(beta)))
            step = np.where((step >= low) & (step <= high), step, 0.5 * (low + high))
            moved = float(np.abs(step - beta).max())
            beta = step
            if moved <= 1e-14 * (beta_hi - beta_lo):
                return beta
        return None

    # a plane that holds a whole cross section holds the one through its crossing at α = ½
    middle = on_plane(np.array([0.5]))
    if middle is None:
        return None
    section = _cross_section_on_plane(surface, float(middle[0]), origin, normal)
    if section is not None:
        return section
    n = samples
    while True:
        alpha = 0.5 - 0.5 * np.cos(np.linspace(0.0, np.pi, n))  # Chebyshev–Lobatto: no end ripple
        beta = on_plane(alpha)
        if beta is None:
            return None
        points = np.array([surface.Value(float(a), float(b)).Coord() for a, b in zip(alpha, beta)])
        spline = make_interp_spline(alpha, np.column_stack([points, alpha, beta]), k=degree)
        halfway = spline(0.5 * (alpha[:-1] + alpha[1:]))
        on_blend = np.array([surface.Value(float(a), float(b)).Coord() for a, b in halfway[:, 3:]])
        deviation = max(float(np.linalg.norm(on_blend - halfway[:, :3], axis=1).max()),
                        float(np.abs((halfway[:, :3] - origin) @ normal).max()))
        if deviation <= target:
            break
        if 2 * n - 1 > max_samples:
            return None
        n = 2 * n - 1
    curve = geom_curve(spline.t, spline.c, degree, False)
    tolerance = max(2.0 * deviation, 1e-7)
    edge = BRepBuilderAPI_MakeEdge(curve).Edge()
    builder = BRep_Builder()
    builder.UpdateEdge(edge, tolerance)
    builder.UpdateEdge(edge, geom2d_curve(spline.t, spline.c[:, 3:], degree, False), surface, TopLoc_Location(),
                       tolerance)
    return edge


def _cross_section_on_plane(surface: Geom_BSplineSurface, beta: float, origin: FloatArray, normal: FloatArray,
                            tolerance: float = 1e-7) -> Optional[TopoDS_Edge]:
    """The blend's cross section at ``beta`` as an edge, if it lies on the plane through
    ``origin`` with unit ``normal`` (every pole of the iso-line within round-off of it); else None.

    Where a plane holds a whole cross section (a box's end face across a straight edge,
    the ball's rolling plane there) that iso-line is the crossing, and exactly: a
    rational quadratic arc on the blend in its parameter α, so its pcurve there is the
    line β = ``beta``.  (It is the one crossing when :func:`_plane_crossings` has shown
    that every α has one β on the plane.)  The interpolated curve of
    :func:`_plane_cut_edges` comes within ~1e-8 of it with 13 poles of degree 7; the
    General Fuse splits faces by 3 poles of degree 2 faster.  The edge's tolerance is
    the 1e-7 the interpolated curve gets at least.
    """
    section = surface.VIso(beta)
    knots, poles, weights, degree, periodic = read_curve_arrays(section)
    if np.abs((poles - origin) @ normal).max() > 1e-12 * max(1.0, float(np.abs(poles).max())):
        return None
    remember_arrays(section, knots, poles, degree, periodic, weights)  # for its planar pcurve and the sharpening
    edge = BRepBuilderAPI_MakeEdge(section, 0.0, 1.0).Edge()
    builder = BRep_Builder()
    builder.UpdateEdge(edge, tolerance)
    builder.UpdateEdge(edge, Geom2d_Line(gp_Pnt2d(0.0, beta), gp_Dir2d(1.0, 0.0)), surface, TopLoc_Location(),
                       tolerance)
    return edge


def _cut_edges(blend: BlendFace, end_face: TopoDS_Face, shape: TopoDS_Shape) -> List[TopoDS_Edge]:
    """The curves where the untrimmed blend crosses the surface of an end face.

    On a plane that the blend provably crosses from side to side (once, or at each end of
    an arc), the curves computed directly (:func:`_plane_cut_edges`, a fraction of a
    millisecond).  Else
    intersected as geometry (``GeomInt_IntSS``: a few milliseconds, where the B-rep
    section of the two faces costs a hundred), each curve made an edge whose tolerance
    bounds its distance to both surfaces, measured through the intersection's own
    pcurves; the B-rep section remains the fallback.
    """
    end_surface = BRep_Tool.Surface_s(end_face)
    if isinstance(end_surface, Geom_Plane):
        edges = _plane_cut_edges(blend, end_surface)
        if edges is not None:
            return edges
    edges = surface_crossings(blend.surface, end_surface)
    return edges or _section_edges(blend.face, _untrimmed_face(end_face, shape))


def surface_crossings(first, second, on_both: bool = False) -> List[TopoDS_Edge]:
    """The curves where two surfaces cross (``GeomInt_IntSS``), each an edge whose
    tolerance bounds its distance to both surfaces (measured at 33 points through the
    intersection's own pcurves), with its pcurve on ``first`` (and on ``second`` too,
    ``on_both``); empty when the intersection fails or a curve is unbounded or lacks a
    pcurve."""
    intersection = GeomInt_IntSS(first, second, 1e-7, True, True, True)
    edges: List[TopoDS_Edge] = []
    if not intersection.IsDone():
        return edges
    builder = BRep_Builder()
    for i in range(1, intersection.NbLines() + 1):
        curve = intersection.Line(i)
        t0, t1 = curve.FirstParameter(), curve.LastParameter()
        if not (math.isfinite(t0) and math.isfinite(t1)) or not \
                (intersection.HasLineOnS1(i) and intersection.HasLineOnS2(i)):
            return []
        deviation = 0.0
        for t in np.linspace(t0, t1, 33):
            point = curve.Value(float(t))
            for surface, pcurve in ((first, intersection.LineOnS1(i)), (second, intersection.LineOnS2(i))):
                uv = pcurve.Value(float(t))
                deviation = max(deviation, point.Distance(surface.Value(uv.X(), uv.Y())))
        tolerance = max(2.0 * deviation, 1e-7)
        edge = BRepBuilderAPI_MakeEdge(curve).Edge()
        builder.UpdateEdge(edge, tolerance)
        # its pcurve on the blend's surface, for trimming the blend without a split
        builder.UpdateEdge(edge, intersection.LineOnS1(i), first, TopLoc_Location(), tolerance)
        if on_both:
            builder.UpdateEdge(edge, intersection.LineOnS2(i), second, TopLoc_Location(), tolerance)
        edges.append(edge)
    return edges


def _untrimmed_face(face: TopoDS_Face, shape: TopoDS_Shape) -> TopoDS_Face:
    """A face on the whole surface of ``face`` (bounded to a few times the part's size)."""
    box = Bnd_Box()
    BRepBndLib.Add_s(shape, box)
    xmin, ymin, zmin, xmax, ymax, zmax = box.Get()
    size = 4.0 * max(xmax - xmin, ymax - ymin, zmax - zmin, 1e-3)
    surface = BRep_Tool.Surface_s(face)
    u0, u1, v0, v1 = surface.Bounds()
    clip = lambda lo, hi: (max(lo, -size), min(hi, size))  # noqa: E731
    (u0, u1), (v0, v1) = clip(u0, u1), clip(v0, v1)
    maker = BRepBuilderAPI_MakeFace(surface, u0, u1, v0, v1, 1e-7)
    if not maker.IsDone():
        raise TopologyError("could not extend an end face to its whole surface")
    return maker.Face()
