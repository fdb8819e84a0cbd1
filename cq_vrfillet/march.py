"""The spine marched in R^3 with the paper's geometric refinement (Sect. 5).

Each predicted centre S' is refined without the R^9 system (Sect. 5.2):

1. make S' equidistant from P and Q: project it onto both (1a), compare the signed
   distances R_P, R_Q (1b) and move it along the nearer surface's normal by
   (R_P − R_Q) / (1 − cos θ), which equalises the distances to the two tangent
   planes, and project it again onto the farther one only (1c, Fig. 7), until
   |R_P − R_Q| < tol (1d);
2. take the law's radius r(θ) at the angle θ between the contact normals (2a); stop
   when both distances equal it (2b); otherwise put S' at the centre of the circle of
   radius r(θ) in the plane E = (S', P*, Q*) touching the lines where E cuts the two
   tangent planes (2c, 2d: the cyclographic construction of :mod:`cq_vrfillet.planar`)
   and go back to 1 (2e).

Step 2 is a fixed-point iteration on the radius, ρ ↦ r(θ(ρ)), which converges
linearly (the paper saw 4 to 47 rounds).  From the second round on, the radius of 2c
is the fixed point of the map's secant through the last two rounds' (R_P, r(θ)), which
makes the convergence superlinear; the march hands each point's last secant slope to
the next point's first round (:class:`RadiusSecant`).  The stopping test of 2b is the
paper's: a point is only returned where both distances equal r(θ).

The step direction is the spatial part of the R^9 tangent (Sect. 5.1); for a law
whose radius does not depend on θ it is n_P × n_Q, as the paper takes it there
(:func:`constant_radius_tangent`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Callable, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from .errors import ProjectionError, RefinementError, VRFilletError
from .follow import MarchOptions, Refiner, follow_spine, seed_state
from .laws import RadiusLaw
from .planar import Ray, cycle_tangent_to_rays
from .planar.errors import PlanarError
from .spine import Spine, _angle_between
from .surfaces.base import Surface

FloatArray = np.ndarray


@dataclass
class RadiusSecant:
    """The slope dr(θ(ρ))/dρ of step 2's radius map, as the last refinement measured it.

    The map changes slowly along a spine, so one refinement's slope extrapolates the
    next refinement's first round too.  None: no slope yet (the first round takes
    r(θ) as the paper does).
    """

    slope: Optional[float] = None

    def radius(self, distance: float, law_radius: float) -> float:
        """The radius of step 2c for an equidistant point at ``distance`` whose θ gives
        ``law_radius``: the fixed point of the map's secant, or r(θ) without a slope."""
        if self.slope is None:
            return law_radius
        return distance + (law_radius - distance) / (1.0 - self.slope)

    def measure(self, before: Optional[Tuple[float, float]], distance: float, law_radius: float) -> None:
        """Take the slope through the round ``before`` (distance, r(θ)) and this one; a
        slope of 0.9 or more in size is not extrapolated from (then no slope)."""
        if before is None or distance == before[0]:
            return
        slope = (law_radius - before[1]) / (distance - before[0])
        self.slope = slope if abs(slope) < _SECANT_SLOPE else None


_SECANT_SLOPE = 0.9  # beyond this the map is too steep for its secant's fixed point to be trusted


def refine_to_spine(P: Surface, Q: Surface, law: RadiusLaw, guess: FloatArray, tol: float,
                    max_iterations: int = 100, max_equidistance_moves: int = 60,
                    secant: Optional[RadiusSecant] = None) -> Tuple[FloatArray, int]:
    """Refine a predicted state onto the spine by Sect. 5.2, steps 1a–2e.

    Args:
        P, Q: base surfaces, their normals pointing to the side the ball lies on.
        law: the radius law.
        guess: predicted state (x, y, z, s, t, u, v, r, θ), shape (9,); the foot
            parameters seed the projections.
        tol: the distance tolerance of steps 1b and 2b.
        max_iterations: budget of outer iterations (step 2 rounds).
        max_equidistance_moves: budget of step-1c moves within one round.
        secant: the slope of step 2's radius map from an earlier refinement nearby,
            updated in place; default a fresh one (the first round takes r(θ)).

    Returns:
        The refined state, shape (9,), with r = law(θ) exactly, and the number of
        outer iterations spent.

    Raises:
        RefinementError: when the budget runs out, a projection fails, or the
            normals become parallel (θ = 0, no plane E).
    """
    # In floats throughout: numpy's calls on 3-vectors cost more than this arithmetic.
    x, y, z, s, t, u, v = np.asarray(guess, dtype=float)[:7].tolist()
    centre = (x, y, z)
    uv_p, uv_q = (s, t), (u, v)
    project_onto_p, project_onto_q = _foot_and_normal_of(P), _foot_and_normal_of(Q)
    secant = RadiusSecant() if secant is None else secant
    before: Optional[Tuple[float, float]] = None  # the last round's (R_P, r(θ))
    try:
        for outer in range(1, max_iterations + 1):
            # Step 1: equidistance.  1a projects S' onto both surfaces; after a 1c move
            # along one surface's normal only onto the other: S' stayed on the normal
            # line of its foot on the first, which is still the closest point there.
            project_p = project_q = True
            for _ in range(max_equidistance_moves):
                if project_p:
                    uv_p, foot_p, n_p = project_onto_p(centre, uv_p)
                if project_q:
                    uv_q, foot_q, n_q = project_onto_q(centre, uv_q)
                dist_p = _dot3(_minus3(centre, foot_p), n_p)
                dist_q = _dot3(_minus3(centre, foot_q), n_q)
                cos_theta = _dot3(n_p, n_q)
                if abs(dist_p - dist_q) < tol:
                    break
                if 1.0 - cos_theta < 1e-15:
                    raise RefinementError(
                        f"contact normals are parallel at {np.round(centre, 9).tolist()}: "
                        f"θ = 0, no plane E for the refinement"
                    )
                project_p = dist_p > dist_q  # then S' moves along n_q, and P* with it
                project_q = not project_p
                if project_p:
                    centre = _along3(centre, (dist_p - dist_q) / (1.0 - cos_theta), n_q)
                else:
                    centre = _along3(centre, (dist_q - dist_p) / (1.0 - cos_theta), n_p)
            else:
                raise RefinementError(
                    f"no equidistant point found near {np.round(centre, 9).tolist()} "
                    f"within {max_equidistance_moves} moves (|R_P − R_Q| = {abs(dist_p - dist_q):.3g})"
                )
            # Step 2: the constrained radius.
            theta = _angle_between(n_p, n_q)
            radius = float(law(theta))
            if not math.isfinite(radius):
                raise RefinementError(f"law {law.name} has no finite radius at θ = {theta:.6g} rad")
            if abs(dist_p - radius) < tol and abs(dist_q - radius) < tol:
                return np.array([*centre, *uv_p, *uv_q, radius, theta]), outer
            secant.measure(before, dist_p, radius)
            before = (dist_p, radius)
            centre = _circle_centre_in_plane_e(centre, n_p, n_q, dist_p, dist_q, secant.radius(dist_p, radius))
    except (ProjectionError, PlanarError) as exc:
        raise RefinementError(f"refinement near {np.round(centre, 9).tolist()} failed: {exc}") from exc
    raise RefinementError(
        f"refinement near {np.round(centre, 9).tolist()} did not converge in {max_iterations} "
        f"iterations (|R_P − r| = {abs(dist_p - radius):.3g})"
    )


Vec3 = Tuple[float, float, float]


def constant_radius_tangent(P: Surface, Q: Surface, state: FloatArray,
                            previous: Optional[FloatArray] = None) -> Optional[FloatArray]:
    """Sect. 5.1's step vector of a constant-radius spine: along n_P × n_Q at the feet.

    The spine of a constant radius r is where the offsets of P and Q by r meet, and an
    offset's normal is its base surface's, so the spine runs along n_P × n_Q, without
    the R^9 system.  The rest of the 9-D tangent follows from the offsets too: the
    centre is S = P(s, t) + r n_P(s, t), so the foot moves with (ṡ, ṫ) solving
    (P_s + r n_s) ṡ + (P_t + r n_t) ṫ = T, the normal's derivatives by Weingarten's
    equations (the second fundamental form along n_P); likewise on Q; ṙ = 0 and θ̇ from
    the normals' rates.

    Args:
        P, Q: the base surfaces, normals towards the ball.
        state: a spine point (x, y, z, s, t, u, v, r, θ), shape (9,).
        previous: a tangent (9,) or direction (3,) to agree with, or None.

    Returns:
        The tangent, shape (9,), scaled as :func:`cq_vrfillet.spine.spine_tangent`
        scales the null vector (unit spatial part), or None where the normals are
        parallel or a foot's offset map is singular (the ball as curved as its face):
        the caller takes the null vector there.
    """
    radius = float(state[7])
    feet = []
    for surface, u, v in ((P, float(state[3]), float(state[4])), (Q, float(state[5]), float(state[6]))):
        _, s_u, s_v, s_uu, s_uv, s_vv = surface._point_derivative_floats(u, v)
        feet.append((s_u, s_v, s_uu, s_uv, s_vv, surface._normal_floats(u, v)))
    n_p, n_q = feet[0][5], feet[1][5]
    t0, t1, t2 = n_p[1] * n_q[2] - n_p[2] * n_q[1], n_p[2] * n_q[0] - n_p[0] * n_q[2], n_p[0] * n_q[1] - n_p[1] * n_q[0]
    size = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    if size < 1e-12:
        return None
    if previous is not None and t0 * previous[0] + t1 * previous[1] + t2 * previous[2] < 0.0:
        size = -size
    along = (t0 / size, t1 / size, t2 / size)
    rates: list = []
    normal_rates = []
    for s_u, s_v, s_uu, s_uv, s_vv, n in feet:
        e, f, g = _dot3(s_u, s_u), _dot3(s_u, s_v), _dot3(s_v, s_v)
        l, m, k = _dot3(s_uu, n), _dot3(s_uv, n), _dot3(s_vv, n)
        det = e * g - f * f
        if not det > 0.0:
            return None
        # Weingarten: n_u = a S_u + b S_v, n_v = c S_u + d S_v
        a, b = (f * m - g * l) / det, (f * l - e * m) / det
        c, d = (f * k - g * m) / det, (f * m - e * k) / det
        tu, tv = _dot3(along, s_u), _dot3(along, s_v)
        alpha, beta = (g * tu - f * tv) / det, (e * tv - f * tu) / det  # T = α S_u + β S_v
        # the offset's partials in the basis (S_u, S_v): columns (1 + r a, r b), (r c, 1 + r d)
        m11, m12, m21, m22 = 1.0 + radius * a, radius * c, radius * b, 1.0 + radius * d
        offset_det = m11 * m22 - m12 * m21
        if abs(offset_det) < 1e-9:
            return None
        du, dv = (alpha * m22 - m12 * beta) / offset_det, (m11 * beta - m21 * alpha) / offset_det
        rates += [du, dv]
        cu, cv = a * du + c * dv, b * du + d * dv  # ṅ = cu S_u + cv S_v
        normal_rates.append(tuple(cu * s_u[i] + cv * s_v[i] for i in range(3)))
    sin_theta = math.sin(float(state[8]))
    d_cos = _dot3(normal_rates[0], n_q) + _dot3(n_p, normal_rates[1])
    theta_rate = -d_cos / sin_theta if sin_theta > 0.0 else 0.0
    return np.array([*along, *rates, 0.0, theta_rate])


def _dot3(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _minus3(a: Vec3, b: Vec3) -> Vec3:
    return a[0] - b[0], a[1] - b[1], a[2] - b[2]


def _along3(a: Vec3, length: float, direction: Vec3) -> Vec3:
    """a + length · direction."""
    return a[0] + length * direction[0], a[1] + length * direction[1], a[2] + length * direction[2]


FootAndNormal = Callable[[Vec3, Tuple[float, float]], Tuple[Tuple[float, float], Vec3, Vec3]]


def _foot_and_normal_of(surface: Surface) -> FootAndNormal:
    """Step 1a for one surface: S' ↦ (foot parameters, foot point, unit normal there), in
    floats, from the foot's last parameters.  The evaluators' own scalar path
    (``SurfaceBase._foot_and_normal``) where they have one, else ``project`` and ``normal``."""
    fast = getattr(surface, "_foot_and_normal", None)
    if fast is not None:
        return lambda centre, guess: fast(centre, guess, True)

    def foot_and_normal(centre: Vec3, guess: Tuple[float, float]) -> Tuple[Tuple[float, float], Vec3, Vec3]:
        foot = surface.project(np.array(centre), np.array(guess), extend=True)
        u, v = foot.uv.tolist()
        n0, n1, n2 = surface.normal(foot.uv).tolist()
        p0, p1, p2 = foot.point.tolist()
        return (u, v), (p0, p1, p2), (n0, n1, n2)

    return foot_and_normal


def _circle_centre_in_plane_e(centre: Vec3, n_p: Vec3, n_q: Vec3,
                              dist_p: float, dist_q: float, radius: float) -> Vec3:
    """Step 2d: the centre of the circle of radius r in E touching L_P and L_Q.

    E is spanned at S' by the contact normals; in its frame (e1 = n_P, e2 ⟂ e1) the
    line L_P = E ∩ T_P is the ray x + R_P = 0 and L_Q the ray (n_Q · e) · X + R_Q = 0,
    both with the ball on their left, so the circle is the positive cycle tangent to
    both rays.
    """
    e1 = n_p
    cos_theta = _dot3(n_q, e1)
    e2 = _along3(n_q, -cos_theta, e1)
    sin_theta = math.sqrt(_dot3(e2, e2))
    if sin_theta < 1e-15:
        raise RefinementError("contact normals are parallel: θ = 0, no plane E")
    e2 = (e2[0] / sin_theta, e2[1] / sin_theta, e2[2] / sin_theta)
    x, y = _centre_tangent_to_rays(cos_theta, sin_theta, dist_p, dist_q, radius)
    return _along3(_along3(centre, x, e1), y, e2)


def _centre_tangent_to_rays(cos_theta: float, sin_theta: float, dist_p: float, dist_q: float,
                            radius: float) -> Tuple[float, float]:
    """The centre of ``cycle_tangent_to_rays(Ray(1, 0, R_P), Ray(cos θ, sin θ, R_Q), r)``.

    The same float operations in the same order (the second ray normalised by
    hypot(cos θ, sin θ), the 2 × 2 solve by Cramer's rule), so the same bits, without
    building the two rays and the cycle (a few microseconds each, once a round).
    """
    norm = math.hypot(cos_theta, sin_theta)
    a1, b1, c1 = 1.0, 0.0, dist_p
    a2, b2, c2 = cos_theta / norm, sin_theta / norm, dist_q / norm
    det = a1 * b2 - a2 * b1
    if abs(det) > 1e-14:
        rhs1 = radius - c1
        rhs2 = radius - c2
        x, y = (rhs1 * b2 - rhs2 * b1) / det, (a1 * rhs2 - a2 * rhs1) / det
        if math.isfinite(x) and math.isfinite(y) and math.isfinite(radius):
            return x, y
    # parallel rays or a non-finite value: the planar module raises its error
    cycle = cycle_tangent_to_rays(Ray(1.0, 0.0, dist_p), Ray(cos_theta, sin_theta, dist_q), radius)
    return cycle.x, cycle.y


def refined_start(P: Surface, Q: Surface, law: RadiusLaw, start: Any, march_options: dict
                  ) -> Optional[Tuple[FloatArray, int, Optional[FloatArray], MarchOptions]]:
    """The march's first point without its walk: ``start`` seeded
    (:func:`cq_vrfillet.follow.seed_state`) and refined onto the spine by Sect. 5.2 at the
    march's tolerance, for the spines in closed form (a ring's, a line between planes).

    Returns:
        The refined state, the refinement's iterations, the seed's direction hint, and the
        options (``march_options``' :class:`MarchOptions` fields, others ignored) resolved
        from the seed's radius; None where seeding or refining fails (the march then says why).
    """
    fields = MarchOptions.__dataclass_fields__
    try:
        guess, hint = seed_state(P, Q, law, start)
        r_guess = float(guess[7]) if math.isfinite(float(guess[7])) else 1.0
        options = MarchOptions(**{k: v for k, v in march_options.items() if k in fields}).resolved(r_guess, law)
        state, steps = refine_to_spine(P, Q, law, guess, options.tol, options.max_refinements)
    except VRFilletError:
        return None
    return state, steps, hint, options


def march_spine(P: Surface, Q: Surface, law: RadiusLaw, start: Any, *, direction: Optional[ArrayLike] = None,
                options: Optional[MarchOptions] = None, **option_values: Any) -> Spine:
    """March the spine of a rolling ball between two surfaces in R^3 (Sect. 5).

    Args:
        P, Q: base surfaces whose normals point to the side the ball lies on
            (``surface.reversed()`` flips one; :func:`cq_vrfillet.edges.edge_surfaces`
            orients the two faces of a B-rep edge for a convex or concave fillet).
        law: the radius law r(θ).
        start: a 3-D point near the spine, or a point of P ∩ Q (e.g. on the shared
            B-rep edge), or the edge itself (cq/build123d Edge or TopoDS_Edge).
        direction: a 3-vector choosing which way the march goes first.
        options: a :class:`MarchOptions`; or give its fields as keywords
            (``tol=1e-11, max_turn=0.05, margin=0.5`` ...).

    Returns:
        The spine, both directions merged (or closed).

    Raises:
        ThetaSingularityError: θ ran into a zero of f (the law needs an r_max).
        StepTooSmallError: refinement kept failing below the step floor.
        BudgetExceededError: more samples than the budget allows.

    Example:
        >>> from cq_vrfillet import laws, surfaces
        >>> floor = surfaces.Plane.through((0, 0, 0), (0, 0, 1), bounds=(-5, 5, -5, 5))
        >>> wall = surfaces.Plane.through((0, 0, 0), (1, 0, 0), x_dir=(0, 1, 0), bounds=(-5, 5, 0, 5))
        >>> spine = march_spine(floor, wall, laws.constant(1.0), (0, 0, 0))
        >>> bool(abs(spine.points[:, [0, 2]] - 1.0).max() < 1e-9)
        True
    """
    opts = options if options is not None else MarchOptions(**option_values)

    def factory(resolved: MarchOptions) -> Refiner:
        secant = RadiusSecant()  # one per march: the radius map's slope changes slowly along the spine

        def refine(predicted: FloatArray, tangent: Optional[FloatArray]) -> Tuple[FloatArray, int]:
            return refine_to_spine(P, Q, law, predicted, resolved.tol, resolved.max_refinements, secant=secant)

        return refine

    # Sect. 5.1: a constant radius's spine runs along n_P × n_Q, without the R^9 system
    tangent = functools.partial(constant_radius_tangent, P, Q) if law.is_constant else None
    return follow_spine(P, Q, law, start, factory, opts, "march", direction, tangent)
