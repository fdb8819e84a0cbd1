"""The exact curves of a ball of constant radius rolling between a plane and a cylinder.

A ball of radius r that touches a plane and a cylinder of radius R has its centre on
the plane moved by r along its normal and on the coaxial cylinder of radius R' = R ± r.
Where the plane is oblique to the axis the two meet in an ellipse, the spine: a
cylinder standing on a sloping plate, a hole drilled through one at an angle.  Square
to the axis it is a circle (a ring, :mod:`cq_vrfillet.revolved`), and parallel to it a
pair of lines.

With n the plane's unit normal and z the axis, the ellipse lies in the moved plane
about the point C where the axis crosses it:

    S(φ) = C + a cos φ e1 + b sin φ e2,    e2 = (z × n) / |z × n|,  e1 = e2 × n,
    b = R',  a = R' / |n · z|.

Its point's offset from the axis is R' (cos φ ê1 + sin φ e2), ê1 the unit part of e1
square to the axis (of length |n · z|, so a times it is R'), so φ is also the angle about
the axis, from ê1: the foot on the cylinder turns with φ at the same rate, and its
angle parameter is linear in φ.  The ball touches each surface at the centre's foot on
it, its nearest point: the orthogonal projection onto the plane, and onto the cylinder
the radial one, each in closed form.

So such a spine needs no fit (Sect. 6.2 fits spines that have no closed form): the
centre curve is the ellipse and the linkage curves the feet of its points, exact to
rounding.  β runs with φ, uniformly, φ = φ_0 ± span · β, once round for a closed spine
(span = 2π) and along the arc of an open one from its first sample to its last.  The
blend is swept along these curves as along a fit's (:func:`cq_vrfillet.blend.build_blend_surface`
and :func:`cq_vrfillet.topology.with_linkage_pcurves` need only the three curves).
The curves apply to a spine whose samples lie on that ellipse, which a radius law that
is constant along it gives (the angle between the normals changes around an oblique
cylinder, so a law of that angle gives a varying radius and a spine that is no conic).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from .laws import RadiusLaw
from .march import refined_start
from .spine import Spine
from .surfaces.analytic import Cylinder, Plane
from .surfaces.base import Surface
from .vec import angles_between

FloatArray = np.ndarray

#: the smallest |n · z| (cosine of the plane's normal against the axis) for which the spine
#: is taken as an ellipse: nearer parallel the ellipse runs out to a pair of lines, and a
#: = R' / |n · z| grows without bound
_OBLIQUE = 1e-3


@dataclass(frozen=True)
class EllipseCurves:
    """The exact centre and linkage curves of a spine on the ellipse where a plane moved
    by r meets a coaxial cylinder of radius R': β ∈ [0, 1) once round, or along an arc.

    Attributes:
        P, Q: the base surfaces (a plane and a cylinder, in either order).
        middle: the ellipse's centre C, where the cylinder's axis crosses its plane.
        major, minor: the unit directions e1, e2 of its axes.
        a, b: its semi-axes (b = R', the moved cylinder's radius).
        start: the angle φ of the spine's first sample.
        turn: +1 or −1, the sense in which φ grows with β (the marched spine's).
        span: the angle φ turns from β = 0 to β = 1: 2π once round, less along an arc.
        first_p, first_q: the feet's parameters at β = 0, shape (2,).
        drift_p, drift_q: how much each parameter changes from β = 0 to β = 1 on the
            branch the march unwrapped (a closed spine's whole periods, an arc's own
            change), shape (2,): the projections' guesses keep that branch.
    """

    P: Surface
    Q: Surface
    middle: FloatArray
    major: FloatArray
    minor: FloatArray
    a: float
    b: float
    start: float
    turn: float
    span: float
    first_p: FloatArray
    first_q: FloatArray
    drift_p: FloatArray
    drift_q: FloatArray

    @property
    def closed(self) -> bool:
        """Whether the curves go once round (β = 1 is β = 0), not along an arc."""
        return self.span == 2.0 * math.pi

    def angle(self, beta: ArrayLike) -> FloatArray:
        """φ at β, shape (n,)."""
        return self.start + self.turn * self.span * np.atleast_1d(np.asarray(beta, dtype=float))

    def centre(self, beta: ArrayLike) -> FloatArray:
        """The ball's centre S(β) on the ellipse, shape (n, 3)."""
        phi = self.angle(beta)[:, None]
        return self.middle + self.a * np.cos(phi) * self.major + self.b * np.sin(phi) * self.minor

    def _feet(self, surface: Surface, first: FloatArray, drift: FloatArray, beta: ArrayLike) -> FloatArray:
        beta = np.atleast_1d(np.asarray(beta, dtype=float))
        guesses = first + beta[:, None] * drift  # on the march's branch: exact for the angle
        return surface.project_points(self.centre(beta), guesses, extend=True)

    def linkage_p(self, beta: ArrayLike) -> FloatArray:
        """The contact curve on P in its parameters, shape (n, 2): the centre's feet."""
        return self._feet(self.P, self.first_p, self.drift_p, beta)

    def linkage_q(self, beta: ArrayLike) -> FloatArray:
        """The contact curve on Q in its parameters, shape (n, 2)."""
        return self._feet(self.Q, self.first_q, self.drift_q, beta)


def _plane_and_cylinder(P: Surface, Q: Surface) -> Optional[Tuple[Plane, Cylinder]]:
    if isinstance(P, Plane) and isinstance(Q, Cylinder):
        return P, Q
    if isinstance(Q, Plane) and isinstance(P, Cylinder):
        return Q, P
    return None


def _ellipse_through(plane: Plane, cylinder: Cylinder, point: FloatArray, b: float
                     ) -> Tuple[FloatArray, FloatArray, FloatArray, float, float]:
    """The ellipse through ``point`` where the plane parallel to ``plane`` meets the
    cylinder of radius ``b`` about ``cylinder``'s axis: its centre C, unit axes e1, e2 and
    semi-axes a, b (the module's formulas)."""
    normal, axis, origin = plane.frame.z_dir, cylinder.frame.z_dir, cylinder.frame.origin
    cosine = float(normal @ axis)
    middle = origin + float((point - origin) @ normal) / cosine * axis
    minor = np.cross(axis, normal)
    minor = minor / np.linalg.norm(minor)
    return middle, np.cross(minor, normal), minor, b / abs(cosine), b


def _oblique(plane: Plane, cylinder: Cylinder) -> bool:
    """Whether the plane is oblique to the cylinder's axis: neither square to it (a
    ring's circle) nor within _OBLIQUE of parallel (lines)."""
    cosine = abs(float(plane.frame.z_dir @ cylinder.frame.z_dir))
    return _OBLIQUE <= cosine <= 1.0 - 1e-12


def _drift(feet: FloatArray, periods, closed: bool) -> FloatArray:
    """The change of each foot parameter from β = 0 to β = 1 on the march's branch: the
    whole periods a closed spine's periodic parameter gains (the rest go back to where
    they began), or an open spine's change from its first sample to its last."""
    change = feet[-1] - feet[0]
    if not closed:
        return change
    drift = np.zeros(2)
    for column, period in enumerate(periods):
        if period is not None:
            drift[column] = period * round(float(change[column]) / period)
    return drift


def ellipse_curves(P: Surface, Q: Surface, spine: Spine, tol: float) -> Optional[EllipseCurves]:
    """The exact curves of a spine between a plane and an oblique cylinder, or None.

    The spine must lie on the ellipse: its ball's radius constant, its centres in one
    plane parallel to the base plane and at one distance from the axis, each within
    ``tol`` of the ellipse's point at its own angle, the angle turning one way (by less
    than once round on an open spine); and the ball must touch both surfaces at its
    centre's feet, at distance r, at 17 points along it.

    Args:
        P, Q: the base surfaces, normals towards the ball.
        spine: the marched spine.
        tol: how far a sample may lie from the ellipse, model units.

    Returns:
        The curves, or None when the surfaces are not a plane and a cylinder oblique to
        it, or the spine is not that ellipse or an arc of it.
    """
    pair = _plane_and_cylinder(P, Q)
    if pair is None or len(spine) < (4 if spine.closed else 3):
        return None
    plane, cylinder = pair
    if not _oblique(plane, cylinder):  # lines, or a circle (a ring's)
        return None
    normal, axis, origin = plane.frame.z_dir, cylinder.frame.z_dir, cylinder.frame.origin
    points, radius = spine.points, spine.radius
    heights = (points - points[0]) @ normal
    offsets = points - origin
    radial = offsets - (offsets @ axis)[:, None] * axis
    distances = np.linalg.norm(radial, axis=1)
    if np.ptp(radius) > tol or np.ptp(heights) > tol or np.ptp(distances) > tol or distances[0] <= tol:
        return None
    middle, major, minor, a, b = _ellipse_through(plane, cylinder, points[0], float(distances.mean()))
    local = points - middle
    phi = np.unwrap(np.arctan2((local @ minor) / b, (local @ major) / a))
    if float(np.max(np.linalg.norm(middle + a * np.cos(phi)[:, None] * major + b * np.sin(phi)[:, None] * minor
                                   - points, axis=1))) > tol:
        return None
    steps = np.diff(phi)
    turn = 1.0 if steps[0] > 0.0 else -1.0
    if not np.all(turn * steps > 0.0):
        return None
    span = 2.0 * math.pi
    if not spine.closed:
        span = float(turn * (phi[-1] - phi[0]))
        if not 0.0 < span < 2.0 * math.pi:
            return None
    foot_p, foot_q = np.asarray(spine.foot_p, dtype=float), np.asarray(spine.foot_q, dtype=float)
    curves = EllipseCurves(P, Q, middle, major, minor, a, b, float(phi[0]), turn, span, foot_p[0], foot_q[0],
                           _drift(foot_p, P.periods, spine.closed), _drift(foot_q, Q.periods, spine.closed))
    # the ball touches both surfaces at its centre's feet, r away, all along
    beta = np.linspace(0.0, 1.0, 17)
    centres = curves.centre(beta)
    r = float(radius.mean())
    for surface, uv in ((P, curves.linkage_p(beta)), (Q, curves.linkage_q(beta))):
        reach = np.linalg.norm(surface.value(uv) - centres, axis=1)
        if float(np.max(np.abs(reach - r))) > tol:
            return None
    ends = ((P, foot_p), (Q, foot_q))
    if not spine.closed:  # the arc's ends are the spine's
        for (surface, feet), uv in zip(ends, (curves.linkage_p([0.0, 1.0]), curves.linkage_q([0.0, 1.0]))):
            if float(np.max(np.linalg.norm(surface.value(uv) - surface.value(feet[[0, -1]]), axis=1))) > tol:
                return None
    return curves


def ellipse_spine(P: Surface, Q: Surface, law: RadiusLaw, start: Any, *, max_turn: float,
                  **march_options: Any) -> Optional[Spine]:
    """The closed spine between a plane and an oblique cylinder, without a march.

    The start is seeded and refined onto the spine by Sect. 5.2, as the march's first
    point (:func:`cq_vrfillet.march.refined_start`).  Its radius r fixes the ellipse
    through it (the plane moved by r, the cylinder of the point's distance from the
    axis); the samples are its points at n = ⌈2π / max_turn⌉ (at least 8) equal steps of
    φ, running the way the start's direction hint points, their feet found on P and Q
    by projection.  It is the spine when the ball of radius r touches both surfaces there
    and the law gives r at each sample's angle θ between the normals (a constant law; the
    angle changes around the ellipse, so another law's spine is no ellipse), and every
    foot lies on its face at four times the samples (the march classifies its own).

    Args:
        P, Q: the base surfaces, normals towards the ball.
        law: the radius law.
        start: the B-rep edge (or a point of it), as :func:`cq_vrfillet.march_spine` takes.
        max_turn: the largest turn of φ between samples, radians.
        **march_options: :class:`cq_vrfillet.follow.MarchOptions` fields (``tol`` ...).

    Returns:
        The spine (closed, ``method`` "ellipse"), or None where the surfaces are not a
        plane and an oblique cylinder, the refinement fails, or any of the above does not
        hold: the march then decides.
    """
    pair = _plane_and_cylinder(P, Q)
    if pair is None or not _oblique(*pair):
        return None
    plane, cylinder = pair
    started = refined_start(P, Q, law, start, march_options)
    if started is None:
        return None
    state, steps, hint, options = started
    centre0, r = state[:3], float(state[7])
    axis, origin = cylinder.frame.z_dir, cylinder.frame.origin
    offset = centre0 - origin
    b = float(np.linalg.norm(offset - (offset @ axis) * axis))
    scale = max(1.0, float(np.abs(centre0).max()))
    if b <= options.tol * scale:
        return None
    middle, major, minor, a, b = _ellipse_through(plane, cylinder, centre0, b)
    local = centre0 - middle
    phi0 = math.atan2(float(local @ minor) / b, float(local @ major) / a)
    forward = -a * math.sin(phi0) * major + b * math.cos(phi0) * minor
    turn = -1.0 if hint is not None and float(forward @ hint) < 0.0 else 1.0
    n = max(8, int(math.ceil(2.0 * math.pi / max_turn - 1e-9)))
    phi = phi0 + turn * 2.0 * math.pi * np.arange(4 * n) / (4 * n)
    points = middle + a * np.cos(phi)[:, None] * major + b * np.sin(phi)[:, None] * minor
    feet, offsets = [], []
    for surface, uv0 in ((P, state[3:5]), (Q, state[5:7])):
        uv = np.array(surface.project_points(points, np.tile(uv0, (len(phi), 1)), extend=True), dtype=float)
        for column, period in enumerate(surface.periods):
            if period is not None:  # unwrapped from the start's branch, as the march gives them
                uv[:, column] = np.unwrap(uv[:, column], period=period)
        to_centre = points - surface.value(uv)
        if float(np.abs(np.linalg.norm(to_centre, axis=1) - r).max()) > 10.0 * options.tol * scale:
            return None
        if not all(surface.contains(pair_) for pair_ in uv):
            return None
        feet.append(uv[::4])
        offsets.append(to_centre[::4])
    theta = angles_between(offsets[0], offsets[1])
    radius = np.asarray(law(theta), dtype=float)
    if float(np.abs(radius - r).max()) > options.tol * scale:
        return None  # the law's radius changes around the ellipse: the march follows it
    tangents = turn * (-a * np.sin(phi[::4])[:, None] * major + b * np.cos(phi[::4])[:, None] * minor)
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    steps_taken = np.zeros(n)
    steps_taken[0] = steps
    return Spine(points[::4], feet[0], feet[1], tangents, np.full(n, r), theta, True, steps_taken, ("closed",),
                 "ellipse")
