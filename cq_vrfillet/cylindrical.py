"""The exact curves of a ball of constant radius rolling round a cylinder or a cone.

A ball of radius r that touches a cylinder of radius R has its centre on the coaxial
cylinder of radius b = R ± r.  In the cylinder's own frame (O, X, Y, Z) that centre is

    S(t, h) = O + b e(t) + h Z,    e(t) = cos t X + sin t Y,

and its foot on the cylinder, the point nearest it, is O + R e(t) + h Z: the face's
parameters (u, v) = (t, h) themselves.  A cone, P(u, v) = O + (R + v sin a) e(u) +
v cos a Z, likewise: the centre at distance d = ±r along its normal cos a e − sin a Z
is O + (R + d cos a) e(t) − d sin a Z + v (sin a e(t) + cos a Z), its foot at (t, v),
and v takes the part of h below.  Where the ball also touches a plane, another
cylinder or a sphere, its centre lies on that surface moved by r as well (a plane, a
cylinder of radius R' ± r about the same axis, a sphere of radius R' ± r about the same
centre), and at each angle t the height h is a root of

- a plane n · x = c:                    n · (O + b e(t)) + h n · Z = c,  linear in h;
- a cylinder about O', Z' of radius b':  |⊥(O + b e(t) + h Z − O')|² = b'², ⊥ square
  to Z', quadratic in h;
- a sphere about c of radius b':         |O + b e(t) + h Z − c|² = b'², quadratic in h,

the quadratic's root being the one the spine is on (:attr:`CylinderCurves.branch`).  So
a spine that goes round the cylinder once, or along an arc of it, turning one way about
its axis, is S(t, h(t)) with t linear in β, and its contact curves are (t, h(t)) on the
cylinder and the centre's feet on the other surface (a projection in closed form): no
fit (Sect. 6.2 fits spines that have no closed form).  A cylinder standing on a sloping
plate meets it in an ellipse, S(t) = C + a cos φ e1 + b sin φ e2 with a = b / |n · Z|,
and two cylinders whose axes cross at right angles in the curve (±√(b'² − b² sin² t),
b sin t, b cos t) about the thinner one.

These curves apply to a spine whose samples lie on that curve, which a radius law that
is constant along it gives.  The angle θ between the normals changes round a cylinder
that is not coaxial with the other surface (coaxial ones make rings:
:mod:`cq_vrfillet.revolved`), so a law of that angle gives a varying radius.  Against a
plane θ is still known at each angle t before the radius is: the direction from the
foot on the cylinder or cone to the centre is ±N(t), the normal along its generator at
t, and from the foot on the plane ± its normal n, whatever the radius, so θ(t) is the
angle between those two and r(t) = law(θ(t)) (:func:`theta_round_plane`).  The centre
is then at distance ±r(t) from the cylinder or cone, on the plane moved by r(t): still
a line along the generator cut by a plane, linear in h, and the curves stay exact.
Against another cylinder or a sphere the other normal turns with the centre's place on
it, and such a spine is marched and fitted.  The blend is swept along these curves as
along a fit's (:func:`cq_vrfillet.blend.build_blend_surface` and
:func:`cq_vrfillet.topology.with_linkage_pcurves` need only the three curves), about
the centres of the cross sections its kind takes (:meth:`CylinderCurves.centre`).
The spines along these curves, found without a march, are in
:mod:`cq_vrfillet.cylindrical_spines`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from .laws import RadiusLaw
from .spine import Spine
from .surfaces.analytic import Cone, Cylinder, Plane, Sphere
from .surfaces.base import Surface
from .vec import angles_between

FloatArray = np.ndarray

#: the smallest |n · Z| of a plane's normal against a cylinder's axis, and the smallest
#: sine of the angle between two cylinders' axes, for which the height is solved for:
#: nearer parallel, the curve runs out to lines and the height grows without bound
_OBLIQUE = 1e-3


@dataclass(frozen=True)
class Offset:
    """The other surface moved by r: a plane n · x = c (``kind`` "plane", ``point`` a
    point of it), a cylinder of radius ``radius`` about the axis through ``point`` along
    ``direction``, or a sphere of that radius about ``point``."""

    kind: str
    point: FloatArray
    direction: FloatArray
    radius: float

    def coefficients(self, base: FloatArray, axis: FloatArray) -> Tuple[FloatArray, FloatArray, FloatArray]:
        """(C, B, D) of C h² + 2 B h + D = 0 for the heights h at which base + h · axis
        lies on this surface, each shape (n,): ``axis`` one direction (3,) or one a row
        (n, 3), a cone's generators; a plane's C is 0 (then B h = −D / 2)."""
        d = base - self.point
        axis = np.broadcast_to(axis, base.shape)
        if self.kind == "plane":
            normal = self.direction
            return np.zeros(base.shape[0]), 0.5 * (axis @ normal), d @ normal
        if self.kind == "cylinder":
            along = self.direction
            d = d - np.outer(d @ along, along)
            axis = axis - np.outer(axis @ along, along)
        return (np.einsum("ij,ij->i", axis, axis), np.einsum("ij,ij->i", d, axis),
                np.einsum("ij,ij->i", d, d) - self.radius ** 2)

    def heights(self, base: FloatArray, axis: FloatArray, branch: float, lift: Optional[FloatArray] = None
                ) -> Tuple[FloatArray, FloatArray]:
        """The heights on the root ``branch`` (±1; the plane's one root whatever it is),
        and the discriminant B² − C D (where it is negative the line misses the surface:
        NaN heights), each shape (n,).  ``lift``: a plane moved on along its normal by
        that much at each line (a radius that changes along the curves), shape (n,)."""
        C, B, D = self.coefficients(base, axis)
        with np.errstate(invalid="ignore", divide="ignore"):  # no root: NaN or inf, which the callers refuse
            if self.kind == "plane":
                return -0.5 * (D if lift is None else D - lift) / B, np.ones_like(B)
            disc = B * B - C * D
            return (-B + branch * np.sqrt(disc)) / C, disc


def offset_of(surface: Surface, centre: FloatArray, axis: Optional[FloatArray]) -> Optional[Offset]:
    """The surface moved to pass through the ball's centre ``centre`` (by r along its
    normal), if it is a plane, a cylinder or a sphere whose equation a line along a
    cylinder's ``axis`` cuts well (not parallel to the plane or to the other axis; a
    cone's generators turn, None: the curves' checks find where they do not)."""
    frame = getattr(surface, "frame", None)
    if isinstance(surface, Plane):
        if axis is not None and abs(float(frame.z_dir @ axis)) < _OBLIQUE:
            return None
        return Offset("plane", np.asarray(centre, dtype=float), frame.z_dir, 0.0)
    if isinstance(surface, Cylinder):
        along = frame.z_dir
        if axis is not None and 1.0 - float(along @ axis) ** 2 < _OBLIQUE ** 2:
            return None
        d = centre - frame.origin
        return Offset("cylinder", frame.origin, along, float(np.linalg.norm(d - (d @ along) * along)))
    if isinstance(surface, Sphere):
        return Offset("sphere", frame.origin, frame.z_dir, float(np.linalg.norm(centre - frame.origin)))
    return None


@dataclass(frozen=True)
class Round:
    """A cylinder or a cone, P(u, v) = O + (R + v sin a) e(u) + v cos a Z (a = 0 for a
    cylinder, whose v is the height), and the points at signed distance d from it along
    its normal N(u) = cos a e(u) − sin a Z: O + (R + d cos a) e(u) − d sin a Z + v g(u),
    g(u) = sin a e(u) + cos a Z, whose foot on it is at (u, v)."""

    surface: Surface
    radius: float
    sine: float
    cosine: float

    @staticmethod
    def of(surface: Surface) -> Optional["Round"]:
        if isinstance(surface, Cylinder):
            return Round(surface, float(surface.radius), 0.0, 1.0)
        if isinstance(surface, Cone):
            return Round(surface, float(surface.radius), math.sin(surface.semi_angle), math.cos(surface.semi_angle))
        return None

    @property
    def axis(self) -> Optional[FloatArray]:
        """The fixed direction of a cylinder's lines (a cone's turn: None)."""
        return self.surface.frame.z_dir if self.sine == 0.0 else None

    def local(self, points: FloatArray) -> Tuple[FloatArray, FloatArray, FloatArray]:
        """The points' angle about the axis (−π, π], parameter v along the generator and
        signed distance d from the surface, each shape (n,)."""
        frame = self.surface.frame
        offset = points - frame.origin
        x, y, z = offset @ frame.x_dir, offset @ frame.y_dir, offset @ frame.z_dir
        out = np.hypot(x, y) - self.radius
        return np.arctan2(y, x), out * self.sine + z * self.cosine, out * self.cosine - z * self.sine

    def lines(self, t: FloatArray, distance) -> Tuple[FloatArray, FloatArray]:
        """The points at v = 0 and the unit directions g of the lines at distance d (one,
        or one an angle) at the angles t, each shape (n, 3)."""
        frame = self.surface.frame
        e = np.cos(t)[:, None] * frame.x_dir + np.sin(t)[:, None] * frame.y_dir
        d = np.asarray(distance, dtype=float)[..., None]
        base = frame.origin + (self.radius + d * self.cosine) * e - d * self.sine * frame.z_dir
        return base, self.sine * e + self.cosine * frame.z_dir

    def normals(self, t: FloatArray) -> FloatArray:
        """The unit normals N(t) = cos a e(t) − sin a Z along its generators at the angles t,
        shape (n, 3)."""
        frame = self.surface.frame
        e = np.cos(t)[:, None] * frame.x_dir + np.sin(t)[:, None] * frame.y_dir
        return self.cosine * e - self.sine * frame.z_dir


@dataclass(frozen=True)
class CylinderCurves:
    """The exact centre and linkage curves of a spine round a cylinder or a cone: β ∈ [0, 1) once
    round, or along an arc; the angle t = start + turn · span · β about its axis.

    Attributes:
        P, Q: the base surfaces; ``on_p``: whether the cylinder (or cone) is P (else Q).
        around: that cylinder or cone (:class:`Round`); its frame is the curves' (O, X, Y, Z).
        offset: the other surface moved by r (:class:`Offset`).
        distance: the ball centre's signed distance from the cylinder or cone, ±r.
        branch: the root of the height's quadratic the spine is on, ±1.
        start, turn, span: t at β = 0; the sense, ±1, in which t grows with β (the
            marched spine's); the angle it turns from β = 0 to 1 (2π once round).
        first, drift: the other surface's foot parameters at β = 0 and their change to
            β = 1 on the branch the march unwrapped, shape (2,) each: the projections'
            guesses keep that branch.
        law: None for a ball of one radius, r = |distance|; or the radius law of θ, where
            the other surface is a plane: θ(t), the angle between the directions to the
            centre from the cylinder's foot, ±N(t), and from the plane's, ``side`` · n, is
            the angle between those two fixed directions at t, and r(t) = law(θ(t)); the
            centre lies r(t) from both, on the plane ``offset`` moved on by side · (r(t) −
            |distance|) (``distance`` is then the one at β = 0).
        side: with a law, the side of the plane the ball is on, ±1 along its normal n.
        kind: with a law, the blend's cross sections (Sect. 6.1): "spherical", each in
            the plane through the feet normal to the spine, about O = S + ((M − S)·T̂) T̂;
            "circular", the ball's great circle through the feet, about O = S.  A ball of
            one radius has its feet in the plane normal to the spine: O = S either way.
    """

    P: Surface
    Q: Surface
    on_p: bool
    around: Round
    offset: Offset
    distance: float
    branch: float
    start: float
    turn: float
    span: float
    first: FloatArray
    drift: FloatArray
    law: Optional[RadiusLaw] = None
    side: float = 1.0
    kind: str = "spherical"

    @property
    def closed(self) -> bool:
        """Whether the curves go once round (β = 1 is β = 0), not along an arc."""
        return self.span == 2.0 * math.pi

    def angle(self, beta: ArrayLike) -> FloatArray:
        """t at β, shape (n,)."""
        return self.start + self.turn * self.span * np.atleast_1d(np.asarray(beta, dtype=float))

    @property
    def surface_around(self) -> Surface:
        """The cylinder or cone the curves go round."""
        return self.around.surface

    @property
    def b(self) -> float:
        """A cylinder's: the radius of the cylinder the centre runs on, R ± r."""
        return self.around.radius + self.distance * self.around.cosine

    def radius(self, beta: ArrayLike) -> FloatArray:
        """The ball's radius r(β), shape (n,)."""
        return self._radii(self.angle(beta))

    def _radii(self, t: FloatArray) -> FloatArray:
        return radii_at(self.around, self.distance, self.law, None if self.law is None else self.side,
                        self.offset.direction, t)

    def _on_cylinder(self, beta: ArrayLike) -> Tuple[FloatArray, FloatArray]:
        """(t, v) at β, shape (n, 2), and the centres S, shape (n, 3)."""
        t = self.angle(beta)
        points, v, _, _ = round_points(self.around, self.offset, self.branch, t, self.distance, self.law,
                                        None if self.law is None else self.side)
        return np.column_stack([t, v]), points

    def ball_centre(self, beta: ArrayLike) -> FloatArray:
        """The ball's centre S(β), the spine's point, shape (n, 3)."""
        return self._on_cylinder(beta)[1]

    def centre(self, beta: ArrayLike) -> FloatArray:
        """The centre O(β) of the blend's cross section (:attr:`kind`), shape (n, 3): the
        ball's centre S(β), or, for a spherical blend whose radius changes, S moved
        along the spine's unit tangent T̂ by (M − S)·T̂, M the foot on the cylinder or cone
        (S − d N), T̂ by a five-point difference of S in the angle (its error h⁴, h = 1e-3
        radians, and its rounding's 1e-16 |S| / h, each about 1e-12 of the part)."""
        beta = np.atleast_1d(np.asarray(beta, dtype=float))
        centres = self.ball_centre(beta)
        if self.law is None or self.kind == "circular":
            return centres
        h = 1e-3 / (self.span * self.turn)  # β's step for 1e-3 radians of t
        near = [self.ball_centre(beta + k * h) for k in (-2.0, -1.0, 1.0, 2.0)]
        tangent = (near[0] - 8.0 * near[1] + 8.0 * near[2] - near[3])
        tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
        t = self.angle(beta)
        to_foot = -math.copysign(1.0, self.distance) * self._radii(t)[:, None] * self.around.normals(t)
        return centres + np.einsum("ij,ij->i", to_foot, tangent)[:, None] * tangent

    def _other(self, beta: ArrayLike) -> FloatArray:
        beta = np.atleast_1d(np.asarray(beta, dtype=float))
        surface = self.Q if self.on_p else self.P
        guesses = self.first + beta[:, None] * self.drift  # on the march's branch
        return surface.project_points(self.ball_centre(beta), guesses, extend=True)

    def linkage_p(self, beta: ArrayLike) -> FloatArray:
        """The contact curve on P in its parameters, shape (n, 2)."""
        return self._on_cylinder(beta)[0] if self.on_p else self._other(beta)

    def linkage_q(self, beta: ArrayLike) -> FloatArray:
        """The contact curve on Q in its parameters, shape (n, 2)."""
        return self._other(beta) if self.on_p else self._on_cylinder(beta)[0]


def theta_round_plane(around: Round, distance: float, side: float, normal: FloatArray, t: FloatArray
                      ) -> FloatArray:
    """θ at the angles t of a ball touching a cylinder or cone (its centre on the side of
    ``distance``'s sign) and a plane of unit normal ``normal`` (on its ``side``, ±1): the
    angle between ±N(t), the direction from the foot on the cylinder to the centre, and
    side · n, the one from the foot on the plane, whatever the radius, shape (n,)."""
    towards_round = math.copysign(1.0, distance) * around.normals(np.atleast_1d(t))
    return angles_between(towards_round, np.broadcast_to(side * np.asarray(normal, dtype=float),
                                                         towards_round.shape))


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


def rounds_of(P: Surface, Q: Surface) -> List[Tuple[bool, Round, Surface]]:
    """(it is P, the cylinder or cone, the other surface) for each cylinder or cone of the pair."""
    found = []
    for on_p, surface, other in ((True, P, Q), (False, Q, P)):
        made = Round.of(surface)
        if made is not None:
            found.append((on_p, made, other))
    return found


def branch_of(offset: Offset, base: FloatArray, axis: FloatArray, height: float) -> float:
    """The root (±1) whose height at ``base`` (1, 3) along ``axis`` (1, 3) is nearer ``height``."""
    plus, _ = offset.heights(base, axis, 1.0)
    minus, _ = offset.heights(base, axis, -1.0)
    return 1.0 if abs(float(plus[0]) - height) <= abs(float(minus[0]) - height) else -1.0


def cylinder_curves(P: Surface, Q: Surface, spine: Spine, tol: float, law: Optional[RadiusLaw] = None,
                    kind: str = "spherical") -> Optional[CylinderCurves]:
    """The exact curves of a spine round a cylinder or a cone against a plane, a
    cylinder or a sphere, or None.

    The spine's ball must keep one radius, its centres lie at one distance from the
    cylinder or cone, their angles about its axis turn one way (by less than once round
    on an open spine), and each centre must be the curve's point at its own angle within
    ``tol``, on one root of the height; and the ball must touch both surfaces at its
    centre's feet, r away, at 17 points along the curves.  Where both surfaces could be
    gone round, the one the spine goes round is taken.  A ball whose radius changes
    along the spine, by ``law``, likewise, where the other surface is a plane: each
    sample's distance from the cylinder or cone is then law(θ(t)) at its own angle t
    (:func:`theta_round_plane`), within ``tol``.

    Args:
        P, Q: the base surfaces, normals towards the ball.
        spine: the marched spine.
        tol: how far a sample may lie from the curve, model units.
        law: the spine's radius law (needed only where the radius changes).
        kind: the blend's cross sections where it does (:attr:`CylinderCurves.kind`).

    Returns:
        The curves, or None when no cylinder or cone of the pair and moved other surface
        meet in such a curve through the spine's samples.
    """
    varying = bool(np.ptp(spine.radius) > tol)
    if len(spine) < (4 if spine.closed else 3) or (varying and law is None):
        return None
    points = spine.points
    for on_p, around, other in rounds_of(P, Q):
        if varying and not isinstance(other, Plane):
            continue  # θ round the cylinder changes with the centre's place on the other surface
        offset = offset_of(other, points[0], around.axis)
        if offset is None:
            continue
        t, v, d = around.local(points)
        t = np.unwrap(t)
        steps = np.diff(t)
        turn = 1.0 if steps[0] > 0.0 else -1.0
        if not np.all(turn * steps > 0.0):
            continue  # not round this one (two cylinders: the spine goes round the other)
        side = 1.0
        if varying:
            foot = other.value(np.asarray(spine.foot_q if on_p else spine.foot_p, dtype=float)[:1])[0]
            side = 1.0 if float((points[0] - foot) @ offset.direction) >= 0.0 else -1.0
            distance = float(d[0])
            radii = np.asarray(law(theta_round_plane(around, distance, side, offset.direction, t)), dtype=float)
            if not float(np.max(np.abs(math.copysign(1.0, distance) * radii - d))) <= tol:
                continue
            base, along = around.lines(t, math.copysign(1.0, distance) * radii)
            lift = side * (radii - abs(distance))
        else:
            if np.ptp(d) > tol:
                continue
            distance = float(d.mean())
            base, along = around.lines(t, distance)
            lift = None
        branch = branch_of(offset, base[:1], along[:1], float(v[0]))
        heights, _ = offset.heights(base, along, branch, lift)
        if not float(np.max(np.abs(heights - v), initial=0.0)) <= tol:  # NaN: off the root
            continue
        span = 2.0 * math.pi
        if not spine.closed:
            span = float(turn * (t[-1] - t[0]))
            if not 0.0 < span < 2.0 * math.pi:
                continue
        feet = np.asarray(spine.foot_q if on_p else spine.foot_p, dtype=float)
        own = np.asarray(spine.foot_p if on_p else spine.foot_q, dtype=float)
        curves = CylinderCurves(P, Q, on_p, around, offset, distance, branch, float(own[0, 0]), turn, span,
                                feet[0], _drift(feet, other.periods, spine.closed), law if varying else None, side,
                                kind)
        if _touches(curves, tol) and (spine.closed or _ends_kept(curves, spine, tol)):
            return curves
    return None


def _touches(curves: CylinderCurves, tol: float) -> bool:
    """Whether the ball touches both surfaces at its centre's feet, r(β) away, at 17
    points, and the height has its root at 257 (a cone's generator may turn parallel to
    a plane)."""
    if not np.all(np.isfinite(curves.ball_centre(np.linspace(0.0, 1.0, 257)))):
        return False
    beta = np.linspace(0.0, 1.0, 17)
    centres, r = curves.ball_centre(beta), curves.radius(beta)
    for surface, uv in ((curves.P, curves.linkage_p(beta)), (curves.Q, curves.linkage_q(beta))):
        if not float(np.max(np.abs(np.linalg.norm(surface.value(uv) - centres, axis=1) - r))) <= tol:
            return False
    return True


def _ends_kept(curves: CylinderCurves, spine: Spine, tol: float) -> bool:
    """Whether an arc's ends are the spine's first and last feet."""
    for surface, feet, uv in ((curves.P, spine.foot_p, curves.linkage_p([0.0, 1.0])),
                              (curves.Q, spine.foot_q, curves.linkage_q([0.0, 1.0]))):
        ends = surface.value(np.asarray(feet, dtype=float)[[0, -1]])
        if float(np.max(np.linalg.norm(surface.value(uv) - ends, axis=1))) > tol:
            return False
    return True


def radii_at(around: Round, distance: float, law: Optional[RadiusLaw], side: Optional[float],
             normal: FloatArray, t: FloatArray) -> FloatArray:
    """The ball's radius at the angles t, shape (n,): |distance| for one radius (``side``
    None), else law(θ(t)) against the plane of unit ``normal`` (:func:`theta_round_plane`)."""
    if side is None:
        return np.full(t.shape, abs(distance))
    return np.broadcast_to(np.asarray(law(theta_round_plane(around, distance, side, normal, t)), dtype=float),
                           t.shape)


def round_points(around: Round, offset: Offset, branch: float, t: FloatArray, distance: float,
                  law: RadiusLaw, side: Optional[float]) -> Tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The centres round a cylinder or cone at the angles t, shape (n, 3), their heights
    on it, the discriminants (:meth:`Offset.heights`) and the radii, each (n,): of the
    ball at signed ``distance`` from it, or, with the plane's ``side``, of law(θ(t)) (the
    plane ``offset``, through the centre at |distance|, moved on by the change)."""
    radii = radii_at(around, distance, law, side, offset.direction, t)
    if side is None:
        base, along = around.lines(t, distance)
        heights, disc = offset.heights(base, along, branch)
    else:
        base, along = around.lines(t, math.copysign(1.0, distance) * radii)
        heights, disc = offset.heights(base, along, branch, side * (radii - abs(distance)))
    return base + heights[:, None] * along, heights, disc, radii
