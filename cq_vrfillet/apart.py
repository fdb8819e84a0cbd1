"""Whether a curve keeps clear of a face, by samples and bounds, before OCCT's exact distance.

An insertion asks whether another blend's linkage curve comes within ``tol`` of a strip
that a blend removes (:func:`cq_vrfillet.topology._check_apart`).  Coaxial rims (a
tube's four, a flange's) have boxes that hold each other, and OCCT's distance from a
face to a linkage of some 360 poles costs 20 to 30 ms.  :func:`certainly_apart` answers
"apart" from lower bounds of that distance, or "don't know" (then the exact distance
decides):

- every point of the face lies on its surface, so the distance from the curve to the
  untrimmed surface (a plane, cylinder, sphere or torus: closed forms) bounds it from
  below;
- on a plane, a curve whose projection stays clear of the face's boundary lies all
  inside or all outside the face; outside, its distance to the face is its distance to
  the boundary, and one projected point classified says which.

The curves are sampled at least once a knot span, and the arc between two samples is
taken as at most 1.5 times their chord (a smooth curve between close samples).  A
distance is 1-Lipschitz along the curve, so on the arc between samples at distances
d1 and d2 with chord c it is at least (d1 + d2 − 1.5 c) / 2; the least of those over the
curve is the bound, which is taken only where it is over tol and over a quarter of the
least distance sampled (samples too sparse for the curve's distance say nothing).
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Optional, Tuple

import numpy as np
from scipy.spatial import cKDTree

from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.BRepClass import BRepClass_FaceClassifier
from OCP.GeomAbs import GeomAbs_CurveType, GeomAbs_SurfaceType
from OCP.TopAbs import TopAbs_EDGE, TopAbs_OUT
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face
from OCP.gp import gp_Pnt

from .brep import subshapes
from .vec import radial_and_height

FloatArray = np.ndarray

#: samples of a curve at least, and per knot span of a B-spline
MIN_SAMPLES = 128
PER_SPAN = 1

#: the arc between two samples is at most this many times their chord
ARC_PER_CHORD = 1.5


#: the edges' samples, by the edge (which the entry holds, so that its address is not
#: reused while the entry lives), until :func:`forget_samples`: an insertion asks about
#: each linkage curve for several strips
_samples: "OrderedDict[int, Tuple[TopoDS_Edge, FloatArray]]" = OrderedDict()
_SAMPLES_KEPT = 512


def curve_samples(edge: TopoDS_Edge) -> FloatArray:
    """Points along an edge's curve, parameter-uniform, shape (n, 3) (read-only, kept)."""
    key = hash(edge)
    found = _samples.get(key)
    if found is not None and found[0].IsSame(edge):
        return found[1]
    curve = BRepAdaptor_Curve(edge)
    spans = curve.NbKnots() - 1 if curve.GetType() == GeomAbs_CurveType.GeomAbs_BSplineCurve else 1
    count = max(MIN_SAMPLES, PER_SPAN * spans) + 1
    points = np.array([curve.Value(t).Coord() for t in np.linspace(curve.FirstParameter(), curve.LastParameter(),
                                                                    count)])
    points.flags.writeable = False
    _samples[key] = (edge, points)
    while len(_samples) > _SAMPLES_KEPT:
        _samples.popitem(last=False)
    return points


def forget_samples() -> None:
    """Let go of the samples :func:`curve_samples` keeps (and their edges)."""
    _samples.clear()


def _chords(points: FloatArray) -> FloatArray:
    return np.linalg.norm(np.diff(points, axis=0), axis=1)


def gap(points: FloatArray) -> float:
    """How far a point of the sampled curve may lie from the nearest sample: half the
    longest arc between samples."""
    return 0.5 * ARC_PER_CHORD * float(_chords(points).max())


def _clear(distances: FloatArray, points: FloatArray, tol: float) -> bool:
    """Whether the curve through ``points``, whose samples lie ``distances`` from a set
    (a 1-Lipschitz distance), keeps farther than tol from it by the module's bound."""
    bound = 0.5 * float((distances[:-1] + distances[1:] - ARC_PER_CHORD * _chords(points)).min())
    return bound > tol and bound > 0.25 * float(distances.min())


def _surface_distances(surface: BRepAdaptor_Surface, points: FloatArray) -> Optional[FloatArray]:
    """The distances of points to a face's untrimmed surface in closed form, or None for a
    surface without one here."""
    kind = surface.GetType()
    if kind == GeomAbs_SurfaceType.GeomAbs_Plane:
        origin, normal = _plane_frame(surface)
        return np.abs((points - origin) @ normal)
    if kind == GeomAbs_SurfaceType.GeomAbs_Sphere:
        sphere = surface.Sphere()
        return np.abs(np.linalg.norm(points - np.array(sphere.Location().Coord()), axis=1) - sphere.Radius())
    if kind in (GeomAbs_SurfaceType.GeomAbs_Cylinder, GeomAbs_SurfaceType.GeomAbs_Torus):
        shape = surface.Cylinder() if kind == GeomAbs_SurfaceType.GeomAbs_Cylinder else surface.Torus()
        radial, height = radial_and_height(points, np.array(shape.Location().Coord()),
                                           np.array(shape.Axis().Direction().Coord()))
        if kind == GeomAbs_SurfaceType.GeomAbs_Cylinder:
            return np.abs(radial - shape.Radius())
        # the torus's meridian circle and its mirror across the axis (a spindle torus's
        # reaches past the axis): the nearer of the two bounds the distance from below
        minor, major = shape.MinorRadius(), shape.MajorRadius()
        return np.minimum(np.abs(np.hypot(radial - major, height) - minor),
                          np.abs(np.hypot(radial + major, height) - minor))
    return None


def _plane_frame(surface: BRepAdaptor_Surface) -> "tuple[FloatArray, FloatArray]":
    """A plane's point and unit normal, located."""
    plane = surface.Plane()
    return np.array(plane.Location().Coord()), np.array(plane.Axis().Direction().Coord())


def certainly_apart(face: TopoDS_Face, edge: TopoDS_Edge, tol: float) -> bool:
    """True where the edge's curve is shown farther than ``tol`` from the face by the
    bounds of the module's docstring; False where they cannot show it (it may still be)."""
    points = curve_samples(edge)
    surface = BRepAdaptor_Surface(face, False)
    distances = _surface_distances(surface, points)
    if distances is None:
        return False
    if _clear(distances, points, tol):
        return True
    if surface.GetType() != GeomAbs_SurfaceType.GeomAbs_Plane:
        return False
    # on the plane: the curve's projection against the face's boundary, sampled alike
    origin, normal = _plane_frame(surface)
    projected = points - np.outer((points - origin) @ normal, normal)
    boundary = [curve_samples(TopoDS.Edge_s(e)) for e in subshapes(face, TopAbs_EDGE)]
    if not boundary:
        return False
    near = np.min([cKDTree(b).query(projected)[0] - gap(b) for b in boundary], axis=0)
    if not _clear(near, projected, tol):
        return False
    state = BRepClass_FaceClassifier(face, gp_Pnt(*projected[0]), tol).State()
    return state == TopAbs_OUT
