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

The step direction is the spatial part of the R^9 tangent (Sect. 5.1).
"""

from __future__ import annotations

import math
from typing import Any, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from .errors import ProjectionError, RefinementError
from .follow import MarchOptions, Refiner, follow_spine
from .laws import RadiusLaw
from .planar import Ray, cycle_tangent_to_rays
from .planar.errors import PlanarError
from .spine import Spine, _angle_between
from .surfaces.base import Surface

FloatArray = np.ndarray


def refine_to_spine(P: Surface, Q: Surface, law: RadiusLaw, guess: FloatArray, tol: float,
                    max_iterations: int = 100, max_equidistance_moves: int = 60) -> Tuple[FloatArray, int]:
    """Refine a predicted state onto the spine by Sect. 5.2, steps 1a–2e.

    Args:
        P, Q: base surfaces, their normals pointing to the side the ball lies on.
        law: the radius law.
        guess: predicted state (x, y, z, s, t, u, v, r, θ), shape (9,); the foot
            parameters seed the projections.
        tol: the distance tolerance of steps 1b and 2b.
        max_iterations: budget of outer iterations (step 2 rounds).
        max_equidistance_moves: budget of step-1c moves within one round.

    Returns:
        The refined state, shape (9,), with r = law(θ) exactly, and the number of
        outer iterations spent.

    Raises:
        RefinementError: when the budget runs out, a projection fails, or the
            normals become parallel (θ = 0, no plane E).
    """
    centre = np.array(guess[:3], dtype=float)
    uv_p = guess[3:5]
    uv_q = guess[5:7]
    try:
        for outer in range(1, max_iterations + 1):
            # Step 1: equidistance.  1a projects S' onto both surfaces; after a 1c move
            # along one surface's normal only onto the other: S' stayed on the normal
            # line of its foot on the first, which is still the closest point there.
            project_p = project_q = True
            for _ in range(max_equidistance_moves):
                if project_p:
                    foot_p = P.project(centre, uv_p, extend=True)
                    uv_p = foot_p.uv
                    n_p = P.normal(uv_p)
                if project_q:
                    foot_q = Q.project(centre, uv_q, extend=True)
                    uv_q = foot_q.uv
                    n_q = Q.normal(uv_q)
                dist_p = float((centre - foot_p.point) @ n_p)
                dist_q = float((centre - foot_q.point) @ n_q)
                cos_theta = float(n_p @ n_q)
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
                    centre = centre + (dist_p - dist_q) / (1.0 - cos_theta) * n_q
                else:
                    centre = centre + (dist_q - dist_p) / (1.0 - cos_theta) * n_p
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
                return np.concatenate([centre, uv_p, uv_q, [radius, theta]]), outer
            centre = _circle_centre_in_plane_e(centre, n_p, n_q, dist_p, dist_q, radius)
    except (ProjectionError, PlanarError) as exc:
        raise RefinementError(f"refinement near {np.round(centre, 9).tolist()} failed: {exc}") from exc
    raise RefinementError(
        f"refinement near {np.round(centre, 9).tolist()} did not converge in {max_iterations} "
        f"iterations (|R_P − r| = {abs(dist_p - radius):.3g})"
    )


def _circle_centre_in_plane_e(centre: FloatArray, n_p: FloatArray, n_q: FloatArray,
                              dist_p: float, dist_q: float, radius: float) -> FloatArray:
    """Step 2d: the centre of the circle of radius r in E touching L_P and L_Q.

    E is spanned at S' by the contact normals; in its frame (e1 = n_P, e2 ⟂ e1) the
    line L_P = E ∩ T_P is the ray x + R_P = 0 and L_Q the ray (n_Q · e) · X + R_Q = 0,
    both with the ball on their left, so the circle is the positive cycle tangent to
    both rays.
    """
    e1 = n_p
    cos_theta = float(n_q @ e1)
    e2 = n_q - cos_theta * e1
    sin_theta = float(np.linalg.norm(e2))
    if sin_theta < 1e-15:
        raise RefinementError("contact normals are parallel: θ = 0, no plane E")
    e2 = e2 / sin_theta
    cycle = cycle_tangent_to_rays(Ray(1.0, 0.0, dist_p), Ray(cos_theta, sin_theta, dist_q), radius)
    return centre + cycle.x * e1 + cycle.y * e2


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
        def refine(predicted: FloatArray, tangent: Optional[FloatArray]) -> Tuple[FloatArray, int]:
            return refine_to_spine(P, Q, law, predicted, resolved.tol, resolved.max_refinements)

        return refine

    return follow_spine(P, Q, law, start, factory, opts, "march", direction)
