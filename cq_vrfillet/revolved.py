"""Rings between coaxial surfaces of revolution: the spine's curves in closed form.

When P and Q are both surfaces of revolution about one axis — planes perpendicular to
it, cylinders, cones, spheres and tori on it — the whole configuration is invariant
under rotation about the axis.  A closed spine is then a circle about the axis, the
contact normals make the same angle θ everywhere, so r = r(θ) is constant whatever the
law, and the contact curves are the circles through one sample's contact points.  The
centre and linkage curves are then known exactly, and the blend surface is swept along
them directly (Sect. 6.3) instead of along curves fitted to marched samples (Sect. 6.2):
the fit, most of the cost of a ring, is not needed.

The spine itself needs no march either (:func:`ring_spine`): one point refined onto it
by the march's own procedure (Sect. 5.2), turned about the axis, gives every sample,
each exact to rounding, as OCCT's fillet makes a ring's torus from one section.  The
samples then decide: the exact curves are used only if every sample lies on the
circle through the first one (to ``tol``), so a pair that merely looks coaxial falls
back to the fit of the general case.  (The blend stays the usual cubic-along rational
surface rather than an exact rational torus: OCCT's plain Gauss volume rule, behind
CadQuery's ``Volume()``, is off by 1e-4 relative on rational quadratic circles.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from .blend import CrossSections, cross_sections
from .follow import _as_point_and_hint
from .laws import RadiusLaw
from .march import refined_start
from .spine import Spine
from .surfaces.analytic import Cone, Cylinder, Plane, Sphere, Torus
from .surfaces.blends import StraightBlend
from .surfaces.base import Surface
from .vec import cross, turned

FloatArray = np.ndarray


@dataclass(frozen=True)
class RingCurves:
    """The exact centre and linkage curves of a ring about an axis: β ∈ [0, 1) once round,
    or along an arc of the ring, β ∈ [0, 1] turning by ``span``.

    Attributes:
        P, Q: the base surfaces.
        origin, axis: a point of the axis and its unit direction, shape (3,) each.
        centre0, foot_p0, foot_q0: the ball centre and contact points at β = 0.
        turn: +1 or −1, the sense of rotation about ``axis`` in which β grows (that of
            the marched spine).
        radius: the ball's radius (constant), model units.
        span: the angle turned from β = 0 to β = 1, radians: 2π once round, less along
            an arc (an open spine's, from its first sample to its last).
    """

    P: Surface
    Q: Surface
    origin: FloatArray
    axis: FloatArray
    centre0: FloatArray
    foot_p0: FloatArray
    foot_q0: FloatArray
    guess_p: FloatArray
    guess_q: FloatArray
    turn: float
    radius: float
    span: float = 2.0 * math.pi

    @property
    def closed(self) -> bool:
        """Whether the curves go once round (β = 1 is β = 0), not along an arc of them."""
        return self.span == 2.0 * math.pi

    def _rotated(self, point: FloatArray, beta: ArrayLike) -> FloatArray:
        """``point`` turned about the axis by β times the span (Rodrigues), shape (len(beta), 3)."""
        angle = self.turn * self.span * np.atleast_1d(np.asarray(beta, dtype=float))
        return turned(point, self.origin, self.axis, angle)

    def _first_section(self):
        """The cross section at β = 0, found from the surfaces once and kept on the frozen
        instance (the curves do not change)."""
        first = self.__dict__.get("_first")
        if first is None:
            first = cross_sections(self.P, self.Q, _AtZero(self), np.zeros(1))
            object.__setattr__(self, "_first", first)
        return first

    def sections(self, beta: ArrayLike):
        """The blend's cross sections at β (:func:`cq_vrfillet.blend.cross_sections`): the
        one at β = 0, found once, turned about the axis (the configuration is invariant
        under that rotation), its weight the same all round."""
        first = self._first_section()
        beta = np.atleast_1d(np.asarray(beta, dtype=float))
        angle = self.turn * self.span * beta
        # the four points and two directions turned together (Rodrigues), shape (n, 6, 3)
        vectors = np.array([first.p0[0], first.p1[0], first.p2[0], first.centre[0], first.normal_p[0],
                            first.normal_q[0]])
        origins = np.zeros((6, 3))
        origins[:4] = self.origin
        offset = vectors - origins
        along = (offset @ self.axis)[:, None] * self.axis
        radial = offset - along
        ortho = cross(np.broadcast_to(self.axis, radial.shape), radial)
        moved = (origins + along)[None] + np.cos(angle)[:, None, None] * radial + np.sin(angle)[:, None, None] * ortho
        p0, p1, p2, centre, normal_p, normal_q = (moved[:, k] for k in range(6))
        return CrossSections(beta, p0, p1, p2, np.full(beta.size, first.weight[0]), centre, normal_p, normal_q)

    def turned_rows(self, n: int) -> Tuple[FloatArray, FloatArray]:
        """The blend's rows along an arc as one cubic on n uniform spans whose every span is
        the first one turned: (clamped knots, coefficients (n + 3, 12) of the homogeneous
        rows (P0, 1), (w1·P1, w1), (P2, 1)).

        A uniform cubic whose poles are one pole turned k times, Q_k = M^k Q_0 (M the
        turn by span / n about the axis, on homogeneous points), is carried into itself
        by M, a span at a time; at its knots it is (Q_{k−1} + 4 Q_k + Q_{k+1}) / 6, so
        with Q_0 = 6 (M⁻¹ + 4 + M)⁻¹ H_0 it passes through every section turned from the
        first one, H_0, as the periodic rows of a whole ring do.  The spline runs a span
        past each end (knots spaced evenly beyond [0, 1]); inserting 0 and 1 three times
        each (Boehm) clamps it to [0, 1] without changing it there, and changes only the
        three poles at each end."""
        first = self._first_section()
        weight = float(first.weight[0])
        rows = np.array([[*first.p0[0], 1.0], [*(weight * first.p1[0]), weight], [*first.p2[0], 1.0]])  # (3, 4)
        angle = self.turn * self.span / n
        turn = _homogeneous_turn(self.origin, self.axis, angle)
        inverse = _homogeneous_turn(self.origin, self.axis, -angle)
        start = 6.0 * np.linalg.solve(inverse + 4.0 * np.eye(4) + turn, rows.T).T  # (3, 4): Q_0 of each row
        # Q_k = M^k Q_0 for k = −2 … n + 2 (a span beyond each end): each row's point turned
        # k times, its weight kept
        angles = angle * np.arange(-2, n + 3, dtype=float)
        poles = np.empty((n + 5, 3, 4))
        for row in range(3):
            w = start[row, 3]
            poles[:, row, :3] = w * turned(start[row, :3] / w, self.origin, self.axis, angles)
            poles[:, row, 3] = w
        h = 1.0 / n
        knots = h * np.arange(-4, n + 5, dtype=float)
        knots[4], knots[n + 4] = 0.0, 1.0
        coefficients = poles.reshape(n + 5, 12)
        for x in (0.0, 1.0):
            for _ in range(3):
                knots, coefficients = _inserted(knots, coefficients, x)
        return knots[4:n + 11], coefficients[4:n + 7]

    def contact_arcs(self, tol: float) -> Tuple[Optional[tuple], Optional[tuple]]:
        """The circles the contact curves run on, P's and Q's, as (centre, unit axis, unit
        direction to the point at β = 0, radius), the axis turned so that the angle about
        it is β times the span (2πβ once round); None for a contact point within ``tol``
        of the axis (a sphere's pole)."""
        axis = self.turn * self.axis
        made = []
        for foot in (self.foot_p0, self.foot_q0):
            offset = foot - self.origin
            centre = self.origin + (offset @ self.axis) * self.axis
            radial = foot - centre
            radius = float(np.linalg.norm(radial))
            made.append(None if radius <= tol else (centre, axis.copy(), radial / radius, radius))
        return made[0], made[1]

    def centre(self, beta: ArrayLike) -> FloatArray:
        return self._rotated(self.centre0, beta)

    def linkage_p(self, beta: ArrayLike) -> FloatArray:
        points = self._rotated(self.foot_p0, beta)
        return self.P.project_points(points, np.tile(self.guess_p, (len(points), 1)), extend=True)

    def linkage_q(self, beta: ArrayLike) -> FloatArray:
        points = self._rotated(self.foot_q0, beta)
        return self.Q.project_points(points, np.tile(self.guess_q, (len(points), 1)), extend=True)


@dataclass(frozen=True)
class _AtZero:
    """A ring's curves without their own sections, for the one section they turn."""

    ring: RingCurves

    def centre(self, beta: ArrayLike) -> FloatArray:
        return self.ring.centre(beta)

    def linkage_p(self, beta: ArrayLike) -> FloatArray:
        return self.ring.linkage_p(beta)

    def linkage_q(self, beta: ArrayLike) -> FloatArray:
        return self.ring.linkage_q(beta)


def _homogeneous_turn(origin: FloatArray, axis: FloatArray, angle: float) -> FloatArray:
    """The turn by ``angle`` about the axis through ``origin`` along the unit ``axis``, as
    a 4 × 4 matrix on homogeneous points (w x, w): w x' = R (w x) + w (o − R o)."""
    x, y, z = axis
    cross_matrix = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    rotation = np.eye(3) + math.sin(angle) * cross_matrix + (1.0 - math.cos(angle)) * (cross_matrix @ cross_matrix)
    matrix = np.eye(4)
    matrix[:3, :3] = rotation
    matrix[:3, 3] = origin - rotation @ origin
    return matrix


def _inserted(knots: FloatArray, coefficients: FloatArray, x: float, degree: int = 3
              ) -> Tuple[FloatArray, FloatArray]:
    """The spline with the knot ``x`` inserted once more (Boehm): the same curve, one more
    coefficient.  ``x`` must lie inside the knots' span.  Only the ``degree`` coefficients
    i = span − degree + 1 … span change, each a blend of coefficients i − 1 and i."""
    span = int(np.searchsorted(knots, x, side="right")) - 1
    i = np.arange(span - degree + 1, span + 1)
    alpha = ((x - knots[i]) / (knots[i + degree] - knots[i]))[:, None]
    blended = (1.0 - alpha) * coefficients[i - 1] + alpha * coefficients[i]
    made = np.concatenate([coefficients[:span - degree + 1], blended, coefficients[span:]])
    return np.insert(knots, span + 1, x), made


def _axis_of(surface: Surface) -> Tuple[Optional[FloatArray], Optional[FloatArray]]:
    """A point of the surface's axis of revolution and its direction (either None when
    any will do: a plane fixes only the direction, a sphere only a point); (None, None)
    when the surface is not one of the analytic surfaces of revolution (or one of our
    straight blends, a cylinder)."""
    if isinstance(surface, Plane):
        return None, surface.frame.z_dir
    if isinstance(surface, (Cylinder, Cone, Torus)):
        return surface.frame.origin, surface.frame.z_dir
    if isinstance(surface, Sphere):
        return surface.frame.origin, None
    if isinstance(surface, StraightBlend):  # our own blend between two planes: a cylinder
        return surface.axis
    return None, None


def common_axis(P: Surface, Q: Surface, tol: float) -> Optional[Tuple[FloatArray, FloatArray]]:
    """The axis (a point, a unit direction) about which both surfaces are surfaces of
    revolution, or None."""
    (point_p, dir_p), (point_q, dir_q) = _axis_of(P), _axis_of(Q)
    known_p = point_p is not None or dir_p is not None
    known_q = point_q is not None or dir_q is not None
    if not (known_p and known_q):
        return None
    directions = [d for d in (dir_p, dir_q) if d is not None]
    points = [p for p in (point_p, point_q) if p is not None]
    if not points:
        return None  # two planes
    if len(directions) == 2 and float(np.linalg.norm(np.cross(directions[0], directions[1]))) > 1e-12:
        return None
    if directions:
        axis = np.asarray(directions[0], dtype=float)
    elif float(np.linalg.norm(points[0] - points[1])) > tol:
        axis = points[1] - points[0]  # two spheres: the line through their centres
    else:
        return None  # concentric spheres do not meet
    axis = axis / np.linalg.norm(axis)
    origin = np.asarray(points[0], dtype=float)
    for p in points[1:]:
        offset = p - origin
        if float(np.linalg.norm(offset - (offset @ axis) * axis)) > tol:
            return None
    return origin, axis


def ring_curves(P: Surface, Q: Surface, spine: Spine, tol: float) -> Optional[RingCurves]:
    """The exact curves of a spine between coaxial surfaces of revolution, or None.

    A closed spine is the whole circle; an open one (a partial ring: an arc edge between
    a plane and a cylinder, a rounded corner's segment of a chain across faces) is the
    arc of it from its first sample to its last, which must turn one way about the
    axis by less than once round.

    Args:
        P, Q: the base surfaces, normals towards the ball.
        spine: the marched spine.
        tol: how far any sample may lie from the circle through the first, model units.

    Returns:
        The curves, or None when the surfaces are not coaxial surfaces of revolution or
        the spine is not that circle or an arc of it.
    """
    if len(spine) < (4 if spine.closed else 3):
        return None
    axis = common_axis(P, Q, tol)
    if axis is None:
        return None
    origin, direction = axis
    offsets = spine.points - origin
    heights = offsets @ direction
    radial = offsets - heights[:, None] * direction
    distances = np.linalg.norm(radial, axis=1)
    if distances[0] <= tol or np.ptp(heights) > tol or np.ptp(distances) > tol or np.ptp(spine.radius) > tol:
        return None
    on_p, on_q = P.value(spine.foot_p[0]), Q.value(spine.foot_q[0])
    meridian = np.cross(direction, radial[0] / distances[0])  # normal of the meridian plane
    if max(abs(float((x - origin) @ meridian)) for x in (on_p, on_q)) > tol:
        return None  # the contact points are not in the centre's meridian plane
    turn = 1.0 if float((spine.points[1] - spine.points[0]) @ meridian) >= 0.0 else -1.0
    span = 2.0 * math.pi
    if not spine.closed:
        span = _swept_angle(radial / distances[:, None], direction, turn)
        if span is None:
            return None
    curves = RingCurves(P, Q, origin, direction, spine.points[0], on_p, on_q,
                        np.asarray(spine.foot_p[0], dtype=float), np.asarray(spine.foot_q[0], dtype=float),
                        turn, float(spine.radius[0]), span)
    # the contact circles must lie on their surfaces (they do on a surface of revolution)
    beta = np.linspace(0.0, 1.0, 17)
    for surface, uv, foot in ((P, curves.linkage_p(beta), on_p), (Q, curves.linkage_q(beta), on_q)):
        if float(np.linalg.norm(surface.value(uv) - curves._rotated(foot, beta), axis=1).max()) > tol:
            return None
    return curves


def _swept_angle(radial: FloatArray, axis: FloatArray, turn: float) -> Optional[float]:
    """The angle from the first of the unit radial directions (n, 3) to the last, turning
    by ``turn`` about the unit ``axis``; None unless each turns on from the one before
    it, by less than once round in all."""
    first = radial[0]
    angles = np.arctan2(turn * (np.cross(first, radial) @ axis), radial @ first)
    swept = np.unwrap(angles)
    if not (np.all(np.diff(swept) > 0.0) and 0.0 < swept[-1] < 2.0 * math.pi):
        return None
    return float(swept[-1])


def _circle_on_plane(surface: Plane, foot: FloatArray, origin: FloatArray, direction: FloatArray
                     ) -> Tuple[FloatArray, FloatArray]:
    """The circle a foot on a plane square to the axis runs on, in the plane's parameters:
    its centre and the foot, each (2,)."""
    centre = origin + float((foot - origin) @ direction) * direction
    found = surface.project_points(np.array([centre, foot]), np.zeros((2, 2)))
    return found[0], found[1]


def _on_face_all_round(surface: Surface, uv: FloatArray, origin: FloatArray, direction: FloatArray,
                       foot: FloatArray, tol: float) -> bool:
    """Whether a foot circle about the axis lies on the face: on a plane (square to the
    axis), when the circle meets none of the face's edges and one of its points is on
    it (``FaceTrim.circle_clear``: a plate of 90 hole wires took 144 classifications a
    rim); on a surface whose parameter along the circle is periodic and the other one
    constant on it (a parallel: a cylinder's, cone's or torus's about their axis), when
    that line meets none of the face's edges but its seams and its middle is on it
    (``FaceTrim.period_line_clear``: 73 classifications a rim's wall before); else, and
    where that cannot be said, each of its samples ``uv`` on the face."""
    trim = getattr(surface, "trim", None)
    if isinstance(surface, Plane) and hasattr(trim, "circle_clear"):
        centre, on_circle = _circle_on_plane(surface, foot, origin, direction)
        clear = trim.circle_clear(tuple(centre), float(np.linalg.norm(on_circle - centre)), tol)
        if clear is not None:
            return clear and surface.contains(uv[0])
    if hasattr(trim, "period_line_clear"):
        for column in (0, 1):
            period = surface.periods[1 - column]
            values = uv[:, column]
            if period is None or np.ptp(values) > 1e-12 * max(1.0, float(np.abs(values).max())):
                continue
            value = float(values[0])
            # the parameter along the line in its own units: tol over the speed across it
            partials = surface.derivatives(uv[:1])
            speed = float(np.linalg.norm((partials.du if column == 0 else partials.dv)[0]))
            clear = trim.period_line_clear(column, value, period, tol / max(speed, 1e-300))
            if clear is not None:
                u0, u1, v0, v1 = trim.box
                middle = (value, 0.5 * (v0 + v1)) if column == 0 else (0.5 * (u0 + u1), value)
                return clear and surface.contains(middle)
    return all(surface.contains(pair) for pair in uv)


def _turned_start(P: Surface, Q: Surface, law: RadiusLaw, start: Any, axis_tol: float, march_options: dict
                  ) -> Optional[Tuple[FloatArray, FloatArray, FloatArray, int, Any, FloatArray, float]]:
    """The refined point a ring's or an arc's spine is turned from: (a point of the
    common axis, its direction, the refined state, its refinement's iterations, the
    march's options, axis × the centre's radial offset, and the sense ±1 the spine turns
    in about the axis: the way the start's direction hint points, as the march would go).
    None where there is no common axis, the refinement fails, the centre lies on the axis,
    both feet lie on the edge (faces that meet tangentially, θ = 0: no ring to roll), or
    the ball lies across the axis from the edge: a radius wider than a convex rim puts
    the refined point there, touching the far wall (the equations hold there too), and
    the march then stops with its own error."""
    axis = common_axis(P, Q, axis_tol)
    if axis is None:
        return None
    origin, direction = axis
    started = refined_start(P, Q, law, start, march_options)
    if started is None:
        return None
    state, steps, hint, options = started

    def radial(point: FloatArray) -> FloatArray:
        offset = np.asarray(point, dtype=float) - origin
        return offset - (offset @ direction) * direction

    centre = state[:3]
    foot_p, foot_q = P.value(state[3:5]), Q.value(state[5:7])
    if float(np.linalg.norm(radial(centre))) <= axis_tol or float(np.linalg.norm(foot_p - foot_q)) <= axis_tol:
        return None
    seed = radial(_as_point_and_hint(start)[0])
    if any(float(radial(point) @ seed) <= 0.0 for point in (centre, foot_p, foot_q)):
        return None
    forward = np.cross(direction, radial(centre))
    turn = -1.0 if hint is not None and float(forward @ hint) < 0.0 else 1.0
    return origin, direction, state, steps, options, forward, turn


def ring_spine(P: Surface, Q: Surface, law: RadiusLaw, start: Any, axis_tol: float, *, max_turn: float,
               **march_options: Any) -> Optional[Spine]:
    """The closed spine of a ring between coaxial surfaces of revolution, without a march.

    The configuration is invariant under rotation about the common axis, so the spine
    is the circle of one of its points.  That point is the march's: the start seeded
    and refined onto the spine by Sect. 5.2 (:func:`cq_vrfillet.march.refine_to_spine`)
    with the march's tolerance; the samples are it and its contact points turned by
    2πk/n, n = ⌈2π / max_turn⌉ (at least 8), the feet found on P and Q by projection
    and checked to lie on them.  The spine runs the way the start's direction hint
    (the edge's tangent) points, as the march would.

    Args:
        P, Q: the base surfaces, normals towards the ball.
        law: the radius law.
        start: the B-rep edge (or a point of it), as :func:`cq_vrfillet.march_spine` takes.
        axis_tol: the tolerance of :func:`common_axis`.
        max_turn: the largest angle between successive samples, radians.
        **march_options: :class:`cq_vrfillet.follow.MarchOptions` fields (``tol`` ...).

    Returns:
        The spine (closed, ``method`` "ring"), or None when the surfaces have no common
        axis, the refined point lies on it, a turned foot leaves its face or its
        surface, or the refinement fails: the march then decides.
    """
    started = _turned_start(P, Q, law, start, axis_tol, march_options)
    if started is None:
        return None
    origin, direction, state, steps, options, forward, turn = started
    centre = state[:3]
    foot_p, foot_q = P.value(state[3:5]), Q.value(state[5:7])
    n = max(8, int(math.ceil(2.0 * math.pi / max_turn - 1e-9)))
    # the feet are found all round at four times the samples, each on its surface and on
    # its face (on a plane the whole foot circle: _on_face_all_round): a face that ends
    # there (a hole, a notch) sends the spine back to the march, which finds where
    fine = turn * 2.0 * math.pi * np.arange(4 * n) / (4 * n)
    scale = max(1.0, float(np.abs(centre).max()))
    feet = []
    for surface, uv0, foot in ((P, state[3:5], foot_p), (Q, state[5:7], foot_q)):
        on_surface = turned(foot, origin, direction, fine)
        uv = np.array(surface.project_points(on_surface, np.tile(uv0, (len(fine), 1)), extend=True), dtype=float)
        if float(np.linalg.norm(surface.value(uv) - on_surface, axis=1).max()) > 10.0 * options.tol * scale:
            return None
        if not _on_face_all_round(surface, uv, origin, direction, foot, options.tol * scale):
            return None
        for column, period in enumerate(surface.periods):
            if period is not None:  # unwrapped, as the march gives them
                uv[:, column] = np.unwrap(uv[:, column], period=period)
        feet.append(uv[::4])
    angle = fine[::4]
    points = turned(centre, origin, direction, angle)
    tangents = turned(turn * forward / np.linalg.norm(forward), np.zeros(3), direction, angle)
    steps_taken = np.zeros(n)
    steps_taken[0] = steps
    return Spine(points, feet[0], feet[1], tangents, np.full(n, state[7]), np.full(n, state[8]), True,
                 steps_taken, ("closed",), "ring")


def arc_spine(P: Surface, Q: Surface, law: RadiusLaw, start: Any, axis_tol: float = 1e-9,
              **march_options: Any) -> Optional[Spine]:
    """The open spine of a partial ring between coaxial surfaces of revolution, without a
    march: the arc of the ring's circle over which both feet stay on their faces, and
    the margin past each end, as the march's would run.

    As for :func:`ring_spine`, one point is refined onto the spine by the march's own
    procedure and every sample is it turned about the axis.  The ends are where a foot
    leaves its face, found as :func:`cq_vrfillet.straight.straight_spine` finds them: on
    a surface whose parameter u runs with the angle about the axis at constant v (a
    cylinder's, a cone's or a torus's parallels) the foot's path is the line
    (u0 ± λ, v0) of the parameter plane, met with the face's boundary
    (:meth:`cq_vrfillet.surfaces.occt.FaceTrim.first_exit`, each meeting confirmed by the
    classifier either side); on a plane the foot's circle in the plane's parameters is
    met with the face's boundary likewise (``FaceTrim.circle_exit``).  The samples are at most
    ``max_turn`` apart, the ends exact, and the margin (``margin``, model units along
    the spine) is turned past each end.

    Returns:
        The spine (open, ``method`` "ring"), or None where this does not apply or cannot
        tell: no common axis, the refinement fails, the refined point lies on the axis or
        both feet on the edge, a foot whose face this cannot trace (a surface whose
        parameters do not run with the angle), an exit the classifier does not confirm,
        or no exit at all (a whole ring).  The march then decides.
    """
    started = _turned_start(P, Q, law, start, axis_tol, march_options)
    if started is None:
        return None
    origin, direction, state, steps, options, forward, turn = started
    centre = state[:3]
    feet_uv = (np.asarray(state[3:5], dtype=float), np.asarray(state[5:7], dtype=float))
    foot_p, foot_q = P.value(feet_uv[0]), Q.value(feet_uv[1])
    rho = float(np.linalg.norm(forward))  # forward = axis × the centre's radial offset
    scale = max(1.0, float(np.abs(centre).max()))
    ends = []
    for sense in (1.0, -1.0):  # along the spine's direction, then against it
        end: Tuple[float, str] = (math.inf, "")
        for surface, uv0, foot, name in ((P, feet_uv[0], foot_p, "boundary of P"),
                                         (Q, feet_uv[1], foot_q, "boundary of Q")):
            exit_at = _foot_exit(surface, uv0, foot, origin, direction, sense * turn, options, scale)
            if exit_at is None:
                return None
            if exit_at < end[0]:
                end = (exit_at, name)
        if end[0] == math.inf:
            return None  # never leaves: a whole ring
        ends.append(end)
    (forward_angle, forward_end), (backward_angle, backward_end) = ends
    if forward_angle + backward_angle >= 2.0 * math.pi - options.max_turn:
        return None
    beyond = options.margin / rho  # the margin, as an angle about the axis
    angles = np.concatenate([-sample_angles(backward_angle, beyond, options.max_turn)[:0:-1],
                             sample_angles(forward_angle, beyond, options.max_turn)])
    signed = turn * angles
    points = turned(centre, origin, direction, signed)
    feet = []
    for surface, uv0, foot in ((P, feet_uv[0], foot_p), (Q, feet_uv[1], foot_q)):
        on_surface = turned(foot, origin, direction, signed)
        uv = np.array(surface.project_points(on_surface, np.tile(uv0, (len(signed), 1)), extend=True), dtype=float)
        if float(np.linalg.norm(surface.value(uv) - on_surface, axis=1).max()) > 10.0 * options.tol * scale:
            return None
        for column, period in enumerate(surface.periods):
            if period is not None:  # unwrapped, as the march gives them
                uv[:, column] = np.unwrap(uv[:, column], period=period)
        feet.append(uv)
    tangents = turned(turn * forward / np.linalg.norm(forward), np.zeros(3), direction, signed)
    n = len(angles)
    iterations = np.zeros(n)
    iterations[int(np.argmin(np.abs(angles)))] = steps
    return Spine(points, feet[0], feet[1], tangents, np.full(n, state[7]), np.full(n, state[8]), False,
                 iterations, (backward_end, forward_end), "ring")


def sample_angles(end: float, beyond: float, max_turn: float) -> FloatArray:
    """The angles of the samples one way from the start: 0 to ``end`` in equal turns of
    at most ``max_turn``, then on ``beyond`` past it likewise."""
    to_end = np.linspace(0.0, end, max(1, int(math.ceil(end / max_turn - 1e-9))) + 1)
    if beyond <= 0.0:
        return to_end
    past = np.linspace(end, end + beyond, max(1, int(math.ceil(beyond / max_turn - 1e-9))) + 1)
    return np.concatenate([to_end, past[1:]])


def _foot_exit(surface: Surface, uv0: FloatArray, foot: FloatArray, origin: FloatArray, direction: FloatArray,
               sense: float, options: Any, scale: float) -> Optional[float]:
    """The angle the foot turns by (``sense``: ±1 about ``direction``) before it leaves its
    face; ``math.inf`` if it never does; None where that cannot be told here."""
    trim = getattr(surface, "trim", None)
    if trim is None:
        return None
    if isinstance(surface, Plane):
        if not hasattr(trim, "circle_exit"):
            return None
        # the foot circle in the plane's parameters (orthonormal), anticlockwise there when
        # the plane's normal runs with the axis
        centre, on_circle = _circle_on_plane(surface, foot, origin, direction)
        radius = float(np.linalg.norm(on_circle - centre))
        start = math.atan2(float(on_circle[1] - centre[1]), float(on_circle[0] - centre[0]))
        along = 1.0 if float(surface.frame.z_dir @ direction) > 0.0 else -1.0
        return trim.circle_exit(tuple(centre), radius, start, sense * along, options.min_step / max(radius, 1e-300))
    if isinstance(surface, StraightBlend) and hasattr(trim, "first_exit"):
        return _straight_blend_exit(surface, trim, uv0, foot, origin, direction, sense, options)
    if not hasattr(trim, "first_exit") or surface.periods[0] is None or surface.periods[1] is not None:
        return None
    # the foot's parameters half a radian on: u runs with the angle (±1 a radian), v stays
    ahead = turned(foot, origin, direction, np.array([0.5 * sense]))
    uv = np.array(surface.project_points(ahead, uv0[None, :], extend=True), dtype=float)[0]
    period = surface.periods[0]
    du = (float(uv[0]) - float(uv0[0]) + 0.5 * period) % period - 0.5 * period
    rate = du / 0.5
    if abs(abs(rate) - 1.0) > 1e-9 or abs(float(uv[1]) - float(uv0[1])) > 1e-9 * max(1.0, abs(float(uv0[1]))):
        return None
    u_min, u_max = trim.box[0], trim.box[1]
    start_u = float(uv0[0]) + period * math.floor((0.5 * (u_min + u_max) - float(uv0[0])) / period + 0.5)
    if not surface.contains((start_u, float(uv0[1]))):
        return None
    return trim.first_exit((start_u, float(uv0[1])), (rate, 0.0), options.min_step, 2.0 * math.pi, options.min_step)


def _straight_blend_exit(surface: StraightBlend, trim: Any, uv0: FloatArray, foot: FloatArray, origin: FloatArray,
                         direction: FloatArray, sense: float, options: Any) -> Optional[float]:
    """:func:`_foot_exit` on one of our straight blends, a cylinder about the axis whose
    α runs with the angle at constant β, but not in proportion: the foot's path is the
    line (α0 ± λ, β0) of the parameter plane, met with the face's boundary in α, and the
    angle turned is φ(α) − φ(α0) there (:class:`StraightBlend`)."""
    ahead = turned(foot, origin, direction, np.array([0.5 * sense]))
    uv = np.array(surface.project_points(ahead, uv0[None, :]), dtype=float)[0]
    if abs(float(uv[1]) - float(uv0[1])) > 1e-9 * max(1.0, abs(float(uv0[1]))) or uv[0] == uv0[0]:
        return None
    rate = 1.0 if uv[0] > uv0[0] else -1.0
    if not surface.contains((float(uv0[0]), float(uv0[1]))):
        return None
    # α runs from −∞ to ∞ as the angle runs half a turn either side of the arc's middle
    exit_at = trim.first_exit((float(uv0[0]), float(uv0[1])), (rate, 0.0), options.min_step, 1e6, options.min_step)
    if exit_at is None or exit_at == math.inf:
        return exit_at
    phi = surface._angle(np.array([float(uv0[0]), float(uv0[0]) + rate * exit_at]))[0]
    return abs(float(phi[1] - phi[0]))
