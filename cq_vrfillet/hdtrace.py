"""The exact spine traced in R^9 (Sect. 4): predictor along the null vector, Newton corrector.

The corrector solves the eight equations of :func:`cq_vrfillet.spine.spine_system`
together with the hyperplane t · (X − X_pred) = 0 through the prediction, normal to
the tangent (pseudo-arclength continuation): a square 9 × 9 Newton system.  The
start point is brought onto the curve by Gauss–Newton (minimum-norm steps).
"""

from __future__ import annotations

from typing import Any, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from .errors import RefinementError
from .follow import MarchOptions, Refiner, follow_spine
from .laws import RadiusLaw
from .spine import Spine, spine_system, spine_system_batch
from .surfaces.base import Surface

FloatArray = np.ndarray


def newton_to_spine(P: Surface, Q: Surface, law: RadiusLaw, predicted: FloatArray,
                    tangent: Optional[FloatArray], tol: float, max_iterations: int = 30) -> Tuple[FloatArray, int]:
    """Newton's method on eqs. 2–9, in the hyperplane normal to ``tangent`` when given.

    Returns:
        The state on the spine, shape (9,), and the iterations spent.

    Raises:
        RefinementError: no convergence within ``max_iterations``.
    """
    state = np.array(predicted, dtype=float)
    residual = np.inf
    for iteration in range(1, max_iterations + 1):
        F, J = spine_system(P, Q, law, state)
        if not np.all(np.isfinite(F)) or not np.all(np.isfinite(J)):
            break
        if tangent is None:
            delta = -np.linalg.lstsq(J, F, rcond=None)[0]
        else:
            A = np.vstack([J, tangent])
            b = np.append(F, tangent @ (state - predicted))
            try:
                delta = -np.linalg.solve(A, b)
            except np.linalg.LinAlgError:
                break
        state = state + delta
        residual = float(np.abs(delta).max())
        if residual < tol and float(np.abs(F).max()) < 1e3 * tol * max(1.0, abs(float(state[7]))):
            return state, iteration
    raise RefinementError(
        f"Newton on the R^9 spine system did not converge near {np.round(state[:3], 9).tolist()} "
        f"(last step {residual:.3g})"
    )


def newton_to_spine_batch(P: Surface, Q: Surface, law: RadiusLaw, predicted: FloatArray, normals: FloatArray,
                          tol: float, max_iterations: int = 8, jacobians: bool = False) -> tuple:
    """:func:`newton_to_spine` for n predictions at once, each in the hyperplane through it
    normal to its row of ``normals`` (n, 9); the Newton steps of all n are one batched solve.

    Returns:
        The states, shape (n, 9), and which of them converged, shape (n,) bool; the
        others are left at their last iterate for the caller to refine another way.
        With ``jacobians``, also the Jacobian of eqs. 2–9 at each state's last iterate
        but one, shape (n, 8, 9): at a converged state's within its last step (below
        ``tol``), for its tangent without evaluating the system again.
    """
    predicted = np.asarray(predicted, dtype=float)
    state = predicted.copy()
    done = np.zeros(len(state), dtype=bool)
    active = np.arange(len(state))
    last_J = np.full((len(state), 8, 9), np.nan) if jacobians else None
    for _ in range(max_iterations):
        if active.size == 0:
            break
        F, J = spine_system_batch(P, Q, law, state[active])
        if jacobians:
            last_J[active] = J
        A = np.concatenate([J, normals[active, None, :]], axis=1)
        b = np.column_stack([F, np.einsum("ij,ij->i", normals[active], state[active] - predicted[active])])
        finite = np.all(np.isfinite(A), axis=(1, 2)) & np.all(np.isfinite(b), axis=1)
        regular = finite
        delta = np.zeros_like(b)
        try:  # one batched solve; a singular system among them (rare) has each judged by its determinant
            if regular.any():
                delta[regular] = -np.linalg.solve(A[regular], b[regular][:, :, None])[:, :, 0]
        except np.linalg.LinAlgError:
            regular = finite & (np.abs(np.linalg.det(np.where(finite[:, None, None], A, np.eye(9)))) > 1e-300)
            if regular.any():
                delta[regular] = -np.linalg.solve(A[regular], b[regular][:, :, None])[:, :, 0]
        state[active] += delta
        step = np.abs(delta).max(axis=1)
        size = np.maximum(1.0, np.abs(state[active, 7]))
        converged = regular & (step < tol) & (np.abs(F).max(axis=1) < 1e3 * tol * size)
        done[active[converged]] = True
        active = active[regular & ~converged]
    return (state, done, last_J) if jacobians else (state, done)


def trace_spine_hd(P: Surface, Q: Surface, law: RadiusLaw, start: Any, *, direction: Optional[ArrayLike] = None,
                   options: Optional[MarchOptions] = None, **option_values: Any) -> Spine:
    """Trace the exact spine system of eqs. 2–9 in R^9 by predictor–corrector (Sect. 4).

    Same arguments, stopping rules and result as :func:`cq_vrfillet.march.march_spine`;
    the corrector is Newton's method on the full system instead of the geometric
    refinement.

    Example:
        >>> from cq_vrfillet import laws, surfaces
        >>> floor = surfaces.Plane.through((0, 0, 0), (0, 0, 1), bounds=(-5, 5, -5, 5))
        >>> wall = surfaces.Plane.through((0, 0, 0), (1, 0, 0), x_dir=(0, 1, 0), bounds=(-5, 5, 0, 5))
        >>> len(trace_spine_hd(floor, wall, laws.constant(1.0), (0, 0, 0))) > 2
        True
    """
    opts = options if options is not None else MarchOptions(**option_values)

    def factory(resolved: MarchOptions) -> Refiner:
        def refine(predicted: FloatArray, tangent: Optional[FloatArray]) -> Tuple[FloatArray, int]:
            return newton_to_spine(P, Q, law, predicted, tangent, resolved.tol, resolved.max_refinements)

        return refine

    return follow_spine(P, Q, law, start, factory, opts, "trace", direction)
