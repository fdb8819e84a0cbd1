"""numpy B-spline descriptions turned into OCCT geometry (Geom / Geom2d), in one place.

scipy's full knot vectors become OCCT's distinct knots and multiplicities; a periodic
scipy spline (whose last ``degree`` coefficients repeat its first) becomes an OCCT
periodic spline on the distinct poles.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Optional, Tuple

import numpy as np

from OCP.Geom import Geom_BSplineCurve, Geom_BSplineSurface
from OCP.Geom2d import Geom2d_BSplineCurve
from OCP.TColgp import TColgp_Array1OfPnt, TColgp_Array1OfPnt2d, TColgp_Array2OfPnt
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal, TColStd_Array2OfReal
from OCP.gp import gp_Pnt, gp_Pnt2d

from .blend import BlendSurface

FloatArray = np.ndarray


#: The arrays of the B-spline curves :func:`geom_curve` and :func:`geom2d_curve` made, as
#: :func:`bspline_curve_arrays` gives them, by the id of the OCP object; the entry holds
#: the object, so OCP hands that same object back for the curve while it lives (and its
#: address is not reused).  Reading a linkage's 256 poles back costs 0.3 ms a curve; the
#: package never changes a curve it made in place.  The newest _KNOWN_KEPT are kept, until
#: :func:`forget_curves` (each ``vr_fillet`` call's start and end).
_known: "OrderedDict[int, Tuple[object, tuple]]" = OrderedDict()
_KNOWN_KEPT = 256


def _remember(curve, knots: FloatArray, coefficients: FloatArray, degree: int, periodic: bool,
              values: FloatArray, mults: FloatArray, n_poles: int, dim: int,
              weights: Optional[FloatArray] = None) -> None:
    """Keep a curve's arrays as OCCT holds them (``weights`` for a rational one).  A
    periodic one only when scipy's are in OCCT's unperiodized form (its poles and one
    wrap of ``degree``, the knots of one period extended by the period at each end):
    otherwise it is read back."""
    coefficients = np.asarray(coefficients, dtype=float)
    if weights is not None:
        weights = np.asarray(weights, dtype=float)[:n_poles + degree if periodic else n_poles]
        if periodic and not np.array_equal(weights[n_poles:], weights[:degree]):
            return
    if periodic:
        flat = np.array(knots, dtype=float)
        poles = coefficients[:n_poles + degree, :dim]
        period = float(values[-1] - values[0])
        n = n_poles
        atol = 1e-14 * max(1.0, float(np.abs(flat).max()))
        if not (poles.shape[0] == n + degree and np.array_equal(poles[n:], poles[:degree])
                and flat.size == n + 2 * degree + 1
                and np.allclose(flat[:degree], flat[n:n + degree] - period, rtol=0.0, atol=atol)
                and np.allclose(flat[n + degree + 1:], flat[degree + 1:2 * degree + 1] + period, rtol=0.0,
                                atol=atol)):
            return
    else:
        flat = np.repeat(np.asarray(values, dtype=float), np.asarray(mults, dtype=int))
        poles = coefficients[:n_poles, :dim]
    remember_arrays(curve, flat, poles, degree, periodic, weights)


def remember_arrays(curve, knots: FloatArray, poles: FloatArray, degree: int, periodic: bool,
                    weights: Optional[FloatArray] = None) -> None:
    """Keep the arrays of a curve made elsewhere, as :func:`known_arrays` gives them (a
    periodic one's poles with their wrap of ``degree``, its knots unperiodized)."""
    arrays = [np.array(a, dtype=float) for a in (knots, poles) + (() if weights is None else (weights,))]
    for a in arrays:
        a.setflags(write=False)
    _known[id(curve)] = (curve, (arrays[0], arrays[1], arrays[2] if weights is not None else None, int(degree),
                                 bool(periodic)))
    while len(_known) > _KNOWN_KEPT:
        _known.popitem(last=False)


#: The poles (nu, nv, 3) and weights (nu, nv) of the blend surfaces
#: :func:`blend_geom_surface` made, by the id of the OCP object, held as ``_known`` holds
#: curves: reading a blend's 3 × 129 poles and weights back cost a millisecond a call.
_known_surfaces: "OrderedDict[int, Tuple[object, Tuple[FloatArray, FloatArray]]]" = OrderedDict()


def forget_curves() -> None:
    """Let go of the curves :func:`known_arrays` holds, and the surfaces
    :func:`surface_poles` does."""
    _known.clear()
    _known_surfaces.clear()


def surface_poles(surface: Geom_BSplineSurface) -> Tuple[FloatArray, FloatArray]:
    """A B-spline surface's poles (nu, nv, 3) and weights (nu, nv) as OCCT holds them
    (a periodic direction's distinct poles): a blend's this module made (read-only
    arrays), else read from OCCT a call per pole."""
    known = known_surface_arrays(surface)
    if known is not None:
        return known
    nu, nv = surface.NbUPoles(), surface.NbVPoles()
    poles = np.array([[surface.Pole(i, j).Coord() for j in range(1, nv + 1)] for i in range(1, nu + 1)])
    weights = np.array([[surface.Weight(i, j) for j in range(1, nv + 1)] for i in range(1, nu + 1)])
    return poles, weights


def known_surface_arrays(surface: Geom_BSplineSurface) -> Optional[Tuple[FloatArray, FloatArray]]:
    """:func:`surface_poles` of a blend surface this module made (read-only arrays), or
    None for any other surface (none is read from OCCT)."""
    entry = _known_surfaces.get(id(surface))
    return entry[1] if entry is not None and entry[0] is surface else None


def known_arrays(spline) -> Optional[Tuple[FloatArray, FloatArray, Optional[FloatArray], int, bool]]:
    """:func:`bspline_curve_arrays` of a curve this module made (read-only arrays), or None."""
    entry = _known.get(id(spline))
    return entry[1] if entry is not None and entry[0] is spline else None


def bspline_curve_arrays(spline) -> Tuple[FloatArray, FloatArray, Optional[FloatArray], int, bool]:
    """An OCCT B-spline curve (``Geom_BSplineCurve`` or ``Geom2d_BSplineCurve``) the other
    way, as numpy arrays for scipy: the full (flat) knot vector, the poles (count, dim),
    the weights (count,) or None when it is not rational, the degree, and whether it is
    periodic.  A periodic curve is given as one period of a non-periodic copy, whose flat
    knots are then scipy's (evaluate it with ``extrapolate="periodic"``).  For a curve
    this module made, the arrays it was made from (:func:`known_arrays`, read-only)."""
    known = known_arrays(spline)
    return known if known is not None else read_curve_arrays(spline)


def read_curve_arrays(spline) -> Tuple[FloatArray, FloatArray, Optional[FloatArray], int, bool]:
    """:func:`bspline_curve_arrays` read from OCCT, a call per knot and pole."""
    periodic = spline.IsPeriodic()
    if periodic:
        spline = spline.Copy()
        spline.SetNotPeriodic()
    degree, count = spline.Degree(), spline.NbPoles()
    flat = spline.KnotSequence()
    knot, pole, weight = flat.Value, spline.Pole, spline.Weight
    knots = np.array([knot(i) for i in range(flat.Lower(), flat.Upper() + 1)])
    poles = np.array([pole(i).Coord() for i in range(1, count + 1)])
    weights = np.array([weight(i) for i in range(1, count + 1)]) if spline.IsRational() else None
    return knots, poles, weights, degree, periodic


def greville(knots: FloatArray, degree: int, count: int) -> FloatArray:
    """The Greville abscissae of a B-spline's ``count`` poles: the means of ``degree``
    successive knots of its full knot vector ``knots``, from the second one on."""
    windows = np.lib.stride_tricks.sliding_window_view(np.asarray(knots, dtype=float)[1:], degree)
    return windows[:count].mean(axis=1)


def occt_knots(knots: FloatArray, degree: int, periodic: bool) -> Tuple[FloatArray, FloatArray, int]:
    """Distinct knots, multiplicities and the number of distinct poles of a scipy spline.

    For a periodic spline the knots are those of one period, [t_k, t_{len-k-1}].
    """
    if periodic:
        period_knots = knots[degree: len(knots) - degree]
        values, mults = _distinct(period_knots)
        n_poles = len(knots) - 2 * degree - 1
        return values, mults, n_poles
    values, mults = _distinct(knots)
    return values, mults, len(knots) - degree - 1


def _distinct(knots: FloatArray) -> Tuple[FloatArray, FloatArray]:
    """The distinct knots and their multiplicities: a knot within 1e-15 (relative, at
    least absolute) of the first of its run repeats it.  Runs are found from each knot's
    step from the one before; where every knot of each run is also within that of the
    run's first (always, unless knots creep by steps below it) that is the answer, else
    the knots are walked one by one."""
    knots = np.asarray(knots, dtype=float)
    starts = np.r_[True, np.abs(np.diff(knots)) > 1e-15 * np.maximum(1.0, np.abs(knots[:-1]))]
    first = np.flatnonzero(starts)
    run_first = knots[first][np.cumsum(starts) - 1]
    if np.all(np.abs(knots - run_first) <= 1e-15 * np.maximum(1.0, np.abs(run_first))) and \
            np.all(np.abs(np.diff(knots[first])) > 1e-15 * np.maximum(1.0, np.abs(knots[first][:-1]))):
        return knots[first].copy(), np.diff(np.r_[first, len(knots)])
    values = [float(knots[0])]
    mults = [1]
    for k in knots[1:].tolist():
        if abs(k - values[-1]) <= 1e-15 * max(1.0, abs(values[-1])):
            mults[-1] += 1
        else:
            values.append(k)
            mults.append(1)
    return np.array(values), np.array(mults)


# The arrays are filled element by element (OCP has no bulk copy from numpy): from Python
# lists, through bound methods, which is about twice as fast as indexing numpy arrays and
# looking the method up for each element.

def _real_array(values: FloatArray) -> TColStd_Array1OfReal:
    arr = TColStd_Array1OfReal(1, len(values))
    set_value = arr.SetValue
    for i, x in enumerate(np.asarray(values, dtype=float).tolist(), 1):
        set_value(i, x)
    return arr


def _int_array(values: FloatArray) -> TColStd_Array1OfInteger:
    """Integers (a knot vector's multiplicities) as an OCCT array: filled with 1 in OCCT's
    own loop, then each other value set (a curve of 870 spans has two, its ends)."""
    values = np.asarray(values).astype(int)
    arr = TColStd_Array1OfInteger(1, len(values))
    arr.Init(1)
    set_value = arr.SetValue
    for i in np.flatnonzero(values != 1).tolist():
        set_value(i + 1, int(values[i]))
    return arr


def blend_geom_surface(blend: BlendSurface) -> Geom_BSplineSurface:
    """The OCCT surface of a blend: u = α ∈ [0, 1] (degree 2), v = β (degree 3)."""
    v_knots, v_mults, n_poles = occt_knots(blend.knots, blend.degree, blend.periodic)
    poles = TColgp_Array2OfPnt(1, 3, 1, n_poles)
    weights = TColStd_Array2OfReal(1, 3, 1, n_poles)
    set_pole, set_weight = poles.SetValue, weights.SetValue
    # one point written over and copied in (SetValue copies): a quarter less than a
    # gp_Pnt made for each pole
    pole = gp_Pnt()
    set_coord = pole.SetCoord
    kept = (np.array(blend.poles[:, :n_poles], dtype=float), np.array(blend.weights[:, :n_poles], dtype=float))
    for i, (pole_row, weight_row) in enumerate(zip(kept[0].tolist(), kept[1].tolist()), 1):
        for j, ((x, y, z), w) in enumerate(zip(pole_row, weight_row), 1):
            set_coord(x, y, z)
            set_pole(i, j, pole)
            set_weight(i, j, w)
    surface = Geom_BSplineSurface(poles, weights, _real_array([0.0, 1.0]), _real_array(v_knots),
                                  _int_array([3, 3]), _int_array(v_mults), 2, blend.degree, False, blend.periodic)
    for arr in kept:
        arr.setflags(write=False)
    _known_surfaces[id(surface)] = (surface, kept)
    while len(_known_surfaces) > _KNOWN_KEPT:
        _known_surfaces.popitem(last=False)
    return surface


def blend_linkage_curve(surface: Geom_BSplineSurface, blend: BlendSurface, alpha: float):
    """The iso-curve α = 0 or 1 of a blend's OCCT surface (:func:`blend_geom_surface`):
    the row of poles and weights of P's or Q's linkage, with its arrays kept
    (:func:`known_arrays`)."""
    curve = surface.UIso(alpha)
    row = 0 if alpha == 0.0 else 2
    values, mults, n_poles = occt_knots(blend.knots, blend.degree, blend.periodic)
    _remember(curve, blend.knots, blend.poles[row], blend.degree, blend.periodic, values, mults, n_poles, 3,
              blend.weights[row] if curve.IsRational() else None)
    return curve


def geom2d_curve(knots: FloatArray, coefficients: FloatArray, degree: int, periodic: bool) -> Geom2d_BSplineCurve:
    """An OCCT 2-D B-spline (a pcurve) from a scipy knot vector and (m, 2) coefficients."""
    values, mults, n_poles = occt_knots(knots, degree, periodic)
    poles = TColgp_Array1OfPnt2d(1, n_poles)
    set_pole = poles.SetValue
    pole = gp_Pnt2d()  # written over and copied in, as in blend_geom_surface
    set_coord = pole.SetCoord
    for j, (x, y) in enumerate(np.asarray(coefficients, dtype=float)[:n_poles, :2].tolist(), 1):
        set_coord(x, y)
        set_pole(j, pole)
    curve = Geom2d_BSplineCurve(poles, _real_array(values), _int_array(mults), degree, periodic)
    _remember(curve, knots, coefficients, degree, periodic, values, mults, n_poles, 2)
    return curve


def geom_curve(knots: FloatArray, coefficients: FloatArray, degree: int, periodic: bool) -> Geom_BSplineCurve:
    """An OCCT 3-D B-spline from a scipy knot vector and (m, 3) coefficients (further
    columns ignored)."""
    values, mults, n_poles = occt_knots(knots, degree, periodic)
    poles = TColgp_Array1OfPnt(1, n_poles)
    set_pole = poles.SetValue
    pole = gp_Pnt()  # written over and copied in, as in blend_geom_surface
    set_coord = pole.SetCoord
    for j, (x, y, z) in enumerate(np.asarray(coefficients, dtype=float)[:n_poles, :3].tolist(), 1):
        set_coord(x, y, z)
        set_pole(j, pole)
    curve = Geom_BSplineCurve(poles, _real_array(values), _int_array(mults), degree, periodic)
    _remember(curve, knots, coefficients, degree, periodic, values, mults, n_poles, 3)
    return curve
