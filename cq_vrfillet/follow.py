"""Curve following shared by the R^3 march and the R^9 trace.

Both methods walk the same solution curve of eqs. 2–9: predict along the tangent
(the Jacobian's null vector, Sect. 5.1), refine the prediction onto the spine with
their own corrector, adapt the step from the angle between successive unit tangents
(Barnhill et al.'s rule, as the paper proposes), halve it when a refinement fails,
and stop when a foot point leaves its face (the end located by bisection) or the
spine closes.  An open spine is followed both ways from the start and merged.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any, Callable, List, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from .errors import (BudgetExceededError, RefinementError, SelectionError, SpineError, StepTooSmallError,
                     ThetaSingularityError)
from .laws import RadiusLaw
from .vec import cross
from .spine import Spine, _angle_between, spine_system, spine_tangent
from .surfaces.base import Surface

log = logging.getLogger("cq_vrfillet")

FloatArray = np.ndarray
# refine(predicted_state, tangent or None) -> (state, iterations); raises RefinementError
Refiner = Callable[[FloatArray, Optional[FloatArray]], Tuple[FloatArray, int]]
# tangent(state, previous or None) -> the 9-D tangent as spine_tangent scales it, or None
# where it does not apply (the null vector of the R^9 Jacobian is taken then)
Tangent = Callable[[FloatArray, Optional[FloatArray]], Optional[FloatArray]]


@dataclass(frozen=True)
class MarchOptions:
    """Tolerances and budgets of a spine march or trace (lengths in model units).

    Attributes:
        tol: distance tolerance of the refinement (|R_P − r|, |R_Q − r|, Newton steps).
        step: first step length; default a fifth of the start radius.
        max_step: longest step; default twice the start radius.
        min_step: the floor below which a halved step raises; default 1e-7 · max(1, r0).
        max_turn: largest angle between successive unit tangents, radians.
        max_samples: budget of samples for one direction.
        max_refinements: budget of refinement iterations for one point.
        max_radius: a radius above this means θ ran into a zero of f; default
            100 · r0, or just above the law's r_max when it has one.
        margin: how far past the end of a face the spine goes on, model units.
        boundary_tol: how precisely the end of an open spine is located (step length).
    """

    tol: float = 1e-11
    step: Optional[float] = None
    max_step: Optional[float] = None
    min_step: Optional[float] = None
    max_turn: float = math.radians(4.0)
    max_samples: int = 20000
    max_refinements: int = 100
    max_radius: Optional[float] = None
    margin: float = 0.0
    boundary_tol: float = 1e-10

    def resolved(self, r0: float, law: RadiusLaw) -> "MarchOptions":
        """The options with every default filled in from the start radius."""
        scale = max(1.0, r0)
        max_radius = self.max_radius
        if max_radius is None:
            max_radius = 100.0 * r0 if law.eps == 0.0 else max(100.0 * r0, 1.01 * law.r_max)
        return MarchOptions(
            tol=self.tol * scale,
            step=self.step if self.step is not None else 0.2 * r0,
            max_step=self.max_step if self.max_step is not None else 2.0 * r0,
            min_step=self.min_step if self.min_step is not None else 1e-7 * scale,
            max_turn=self.max_turn,
            max_samples=self.max_samples,
            max_refinements=self.max_refinements,
            max_radius=max_radius,
            margin=self.margin,
            boundary_tol=self.boundary_tol * scale,
        )


def _as_point_and_hint(start: Any) -> Tuple[FloatArray, Optional[FloatArray]]:
    """A 3-D start point and a direction hint from a point or a B-rep edge."""
    if hasattr(start, "wrapped") or type(start).__name__.startswith("TopoDS"):
        from .edges import edge_point_and_tangent

        return edge_point_and_tangent(start)
    point = np.asarray(start, dtype=float)
    if point.shape != (3,) or not np.all(np.isfinite(point)):
        raise SelectionError(f"start must be a finite 3-D point or an edge, got {point.tolist()}")
    return point, None


def seed_state(P: Surface, Q: Surface, law: RadiusLaw, start: Any,
               on_edge_tol: float = 1e-6) -> Tuple[FloatArray, Optional[FloatArray]]:
    """An unrefined state near the spine from a start point, and a direction hint.

    A point on both surfaces (a point of their intersection, e.g. on the B-rep edge)
    is lifted to where the ball would sit if the faces were their tangent planes
    there: S = M + r0 (n_P + n_Q) / (1 + cos θ0).  Any other point is used as it is.
    """
    point, hint = _as_point_and_hint(start)
    pp = P.project(point)
    qq = Q.project(point)
    n_p = P.normal(pp.uv)
    n_q = Q.normal(qq.uv)
    theta0 = _angle_between(n_p, n_q)
    scale = max(1.0, float(np.abs(point).max()))
    if pp.distance < on_edge_tol * scale and qq.distance < on_edge_tol * scale:
        r0 = float(law(theta0))
        if not math.isfinite(r0):
            raise ThetaSingularityError(
                f"at the start point {point.tolist()} θ = {theta0:.3g} rad and law {law.name} "
                f"has no finite radius there; give the law an r_max"
            )
        centre = point + r0 * (n_p + n_q) / (1.0 + math.cos(theta0))
        if hint is None:
            hint = cross(n_p, n_q)
    else:
        centre = point
        if hint is None:
            hint = cross(n_p, n_q)
    pp = P.project(centre, pp.uv)
    qq = Q.project(centre, qq.uv)
    theta = _angle_between(centre - pp.point, centre - qq.point)
    r = float(law(theta))
    if not math.isfinite(r):
        r = pp.distance  # θ at a zero of f: start from the distance, the march will say more
    state = np.concatenate([centre, pp.uv, qq.uv, [r, theta]])
    return state, hint


def _inside(P: Surface, Q: Surface, state: FloatArray) -> Tuple[bool, bool]:
    return P.contains(state[3:5]), Q.contains(state[5:7])


def _exit_on_segment(P: Surface, Q: Surface, feet: Tuple[float, float, float, float],
                     rates: Tuple[float, float, float, float], probe: float) -> Optional[float]:
    """The fraction m ∈ [0, 1] at which the feet on the segment feet + m · rates first leave
    a face, from the faces' boundaries (:meth:`cq_vrfillet.surfaces.occt.FaceTrim.first_exit`:
    a crossing where the classifier finds the foot on its face ``probe`` before it and
    off it ``probe`` after); None where a face cannot say (no face boundary, a
    periodic surface, whose feet run unwrapped, an edge along the segment, a crossing the
    classifier does not confirm) or neither foot leaves within the segment."""
    best: Optional[float] = None
    for surface, uv0, rate in ((P, feet[:2], rates[:2]), (Q, feet[2:], rates[2:])):
        trim = getattr(surface, "trim", None)
        if trim is None or not hasattr(trim, "first_exit") or surface.periods != (None, None):
            return None
        m = trim.first_exit(uv0, rate, -probe, 1.0 + probe, probe)
        if m is None:
            return None
        if m != math.inf:
            m = min(max(m, 0.0), 1.0)
            best = m if best is None else min(best, m)
    return best


# θ below which a failing step looks for a θ = 0 crossing ahead (radians).
_SINGULAR_THETA = 0.2


class _Walker:
    """One direction of one spine."""

    def __init__(self, P: Surface, Q: Surface, law: RadiusLaw, refine: Refiner, opts: MarchOptions,
                 own_tangent: Optional[Tangent] = None) -> None:
        self.P, self.Q, self.law, self.refine, self.opts = P, Q, law, refine, opts
        self.own_tangent = own_tangent

    def tangent(self, state: FloatArray, previous: Optional[FloatArray]) -> FloatArray:
        if self.own_tangent is not None:
            tangent = self.own_tangent(state, previous)
            if tangent is not None:
                return tangent
        _, jac = spine_system(self.P, self.Q, self.law, state)
        if not np.all(np.isfinite(jac)):  # a law's dr/dθ at its singularity (a square root at 0, say)
            raise SpineError(
                f"at spine point {np.round(state[:3], 9).tolist()} (θ = {float(state[8]):.4g} rad, "
                f"r = {float(state[7]):.6g}) the spine system has no finite derivative (law {self.law.name}: "
                f"dr/dθ = {float(self.law.dr(state[8])):.3g}), so there is no direction to march in"
            )
        return spine_tangent(jac, previous)

    def _step_to(self, state: FloatArray, tangent: FloatArray, h: float) -> Tuple[FloatArray, int]:
        new_state, iterations = self.refine(state + h * tangent, tangent)
        radius = float(new_state[7])
        if not math.isfinite(radius) or radius > self.opts.max_radius:
            raise ThetaSingularityError(
                f"the radius ran away to {radius:.6g} near spine point "
                f"{np.round(state[:3], 9).tolist()} (θ = {float(state[8]):.4g} rad, last good "
                f"r = {float(state[7]):.6g}): law {self.law.name} has no finite radius as θ → "
                f"{float(new_state[8]):.3g}; give the law an r_max (eps) to pass through"
            )
        return new_state, iterations

    def walk(self, state0: FloatArray, tangent0: FloatArray, partial: Callable[..., Spine],
             check_closed: bool) -> Tuple[List[FloatArray], List[FloatArray], List[int], str, bool]:
        states, tangents, iterations = [state0], [tangent0], [0]
        try:
            return self._walk(states, tangents, iterations, partial, check_closed)
        except ThetaSingularityError as exc:
            if exc.partial is None:
                exc.partial = partial(states, tangents, iterations)
            raise

    def _walk(self, states: List[FloatArray], tangents: List[FloatArray], iterations: List[int],
              partial: Callable[..., Spine], check_closed: bool
              ) -> Tuple[List[FloatArray], List[FloatArray], List[int], str, bool]:
        opts = self.opts
        h = float(opts.step)
        travelled = 0.0
        while True:
            if len(states) >= opts.max_samples:
                raise BudgetExceededError(
                    f"spine needed more than {opts.max_samples} samples without closing or "
                    f"leaving a face (last point {np.round(states[-1][:3], 6).tolist()})",
                    partial(states, tangents, iterations),
                )
            state, tangent = states[-1], tangents[-1]
            failure: Optional[Exception] = None
            try:
                new_state, n_iter = self._step_to(state, tangent, h)
                new_tangent = self.tangent(new_state, tangent)
                turn = _angle_between(tangent[:3], new_tangent[:3])
                moved = float(np.linalg.norm(new_state[:3] - state[:3]))
                acceptable = turn <= opts.max_turn and 0.3 * h <= moved <= 3.0 * h
            except RefinementError as exc:
                acceptable = False
                failure = exc
            if not acceptable:
                crossed = self._cross_singular_point(states, tangents)
                if crossed is not None:
                    new_state, new_tangent, n_iter = crossed
                    moved = float(np.linalg.norm(new_state[:3] - state[:3]))
                    turn = 0.0
                else:
                    h *= 0.5
                    if h < opts.min_step:
                        raise StepTooSmallError(
                            f"the step fell below its floor {opts.min_step:.3g} at spine point "
                            f"{np.round(state[:3], 9).tolist()} (r = {float(state[7]):.6g}, "
                            f"θ = {float(state[8]):.6g} rad)" + (f": {failure}" if failure else ""),
                            partial(states, tangents, iterations),
                        )
                    continue
            in_p, in_q = _inside(self.P, self.Q, new_state)
            if not (in_p and in_q):
                end_state, end_tangent, n_end = self._locate_end(state, tangent, h, new_state)
                states.append(end_state)
                tangents.append(end_tangent)
                iterations.append(n_end)
                self._overshoot(states, tangents, iterations, h)
                return states, tangents, iterations, "boundary of P" if not in_p else "boundary of Q", False
            if check_closed and travelled > 2.0 * h and self._closes(states, tangents[0], new_state, new_tangent, h):
                if len(states) > 2 and float(np.linalg.norm(states[-1][:3] - states[0][:3])) < 0.3 * h:
                    del states[-1], tangents[-1], iterations[-1]  # no sliver of a last segment
                return states, tangents, iterations, "closed", True
            states.append(new_state)
            tangents.append(new_tangent)
            iterations.append(n_iter)
            travelled += moved
            if turn < opts.max_turn / 3.0:
                h = min(1.5 * h, opts.max_step)

    def _overshoot(self, states: List[FloatArray], tangents: List[FloatArray], iterations: List[int],
                   h: float) -> None:
        """Go on past the end of a face for ``margin``, with the usual step control: the
        step halved where the tangent turns too far and grown again where it turns little
        (a step halved to 1e-6 at a face's end, kept so, made 291 289 samples of a 0.2
        overshoot on 11752.stp), within the samples' budget."""
        remaining = self.opts.margin
        h = min(h, remaining) if remaining > 0.0 else 0.0
        while remaining > 1e-12 * max(1.0, self.opts.margin):
            if len(states) >= self.opts.max_samples:
                log.debug("overshoot past the face end stopped at the samples' budget after %.6g of %.6g",
                          self.opts.margin - remaining, self.opts.margin)
                return
            state, tangent = states[-1], tangents[-1]
            step = min(h, remaining)
            turn = math.inf
            try:
                new_state, n_iter = self._step_to(state, tangent, step)
                new_tangent = self.tangent(new_state, tangent)
                turn = _angle_between(tangent[:3], new_tangent[:3])
                ok = turn <= self.opts.max_turn
            except RefinementError:
                ok = False
            if not ok:
                h *= 0.5
                if h < self.opts.min_step:
                    log.debug("overshoot past the face end stopped after %.6g of %.6g",
                              self.opts.margin - remaining, self.opts.margin)
                    return
                continue
            states.append(new_state)
            tangents.append(new_tangent)
            iterations.append(n_iter)
            remaining -= step
            if turn < self.opts.max_turn / 3.0:
                h = min(1.5 * h, self.opts.max_step)

    def _cross_singular_point(self, states: List[FloatArray], tangents: List[FloatArray]
                              ) -> Optional[Tuple[FloatArray, FloatArray, int]]:
        """Step over a point where the contact normals coincide (θ = 0), if one is just ahead.

        There the spine system loses rank and a regularised law's spine has a corner (θ
        behaves like |σ| through it), so tangent steps cannot pass.  The feet move on
        smoothly, so the jump is predicted on the feet: θ falling linearly to zero within
        two steps puts the crossing at λ0 steps ahead; the prediction lies the same
        distance beyond it, refined by the method's own corrector, and accepted when the
        feet went on forward and θ rose again.
        """
        if len(states) < 3 or self.law.eps <= 0.0:
            return None
        theta1, theta2 = float(states[-1][8]), float(states[-2][8])
        if not (theta1 < theta2 and theta1 < _SINGULAR_THETA):
            return None
        lam0 = theta1 / (theta2 - theta1)
        if lam0 > 2.0:
            return None
        base, before = states[-1], states[-2]
        for lam in (2.0 * lam0 + 0.25, 2.0 * lam0 + 0.5, 2.0 * lam0 + 1.0):
            predicted = base.copy()
            predicted[3:7] = base[3:7] + lam * (base[3:7] - before[3:7])
            foot = self.P.value(predicted[3:5])
            predicted[:3] = foot + float(base[7]) * self.P.normal(predicted[3:5])
            try:
                landed, n_iter = self.refine(predicted, None)
            except RefinementError:
                continue
            forward_p = float((landed[3:5] - base[3:5]) @ (base[3:5] - before[3:5]))
            forward_q = float((landed[5:7] - base[5:7]) @ (base[5:7] - before[5:7]))
            if forward_p > 0.0 and forward_q > 0.0 and float(landed[8]) > theta1:
                _, jac = spine_system(self.P, self.Q, self.law, landed)
                tangent = spine_tangent(jac)
                if float(tangent[3:7] @ (base[3:7] - before[3:7])) < 0.0:
                    tangent = -tangent
                log.debug("crossed a θ = 0 point near %s", np.round(base[:3], 6).tolist())
                return landed, tangent, n_iter
        return None

    def _closes(self, states: List[FloatArray], start_tangent: FloatArray, new_state: FloatArray, new_tangent: FloatArray,
                h: float) -> bool:
        start = states[0][:3]
        a = states[-1][:3]
        b = new_state[:3]
        seg = b - a
        seg_sq = float(seg @ seg)
        lam = min(max(float((start - a) @ seg) / max(seg_sq, 1e-300), 0.0), 1.0)
        to_start = a + lam * seg - start
        gap = math.sqrt(float(to_start @ to_start))
        if gap > 0.05 * max(h, math.sqrt(seg_sq)) or lam >= 1.0:
            return False
        if float(new_tangent[:3] @ start_tangent[:3]) < 0.5:
            return False  # passing the start in another direction: a crossing, not a closure
        return True

    def _locate_end(self, state: FloatArray, tangent: FloatArray, h_out: float,
                    outside: FloatArray) -> Tuple[FloatArray, FloatArray, int]:
        """The last spine point whose feet are still on their faces.

        Between an inside sample and an outside one the feet move almost linearly in
        their parameter planes, so the fraction where the segment joining them leaves a
        face (found by bisection on the cheap ``contains``) predicts the step to the end
        to second order.  Each prediction is refined and replaces the end of the bracket
        on its side; from the second on, the feet's line runs through the last two
        refined predictions (a secant: the predictions tend to land on one side, and a
        line from the bracket's far end would gain only a constant factor a round).
        The search ends when a prediction agrees within ``boundary_tol`` with the last
        one and that landed on the faces (it is the end, not refined again), or when the
        bracket is closed to 2 ``boundary_tol``.  After the first, each bisection starts
        from a window about the last prediction (1e-6 of the step, then ten times the
        square of the last move over the step), if the window brackets the crossing: the
        classifier calls are most of a march's cost near a trimmed face.  Plain
        bisection on the step takes over if that does not settle.
        """
        tol = self.opts.boundary_tol
        lo_h, lo_state, lo_iter = 0.0, state, 0
        hi_h, hi_state = h_out, outside
        spread = 0.0  # how far the next prediction is expected from the last
        landed: List[Tuple[float, FloatArray]] = []  # the refined predictions (step, feet), the last two
        P, Q = self.P, self.Q
        line: Tuple[float, ...] = ()  # the feet over the bracket, (s, t, u, v) + m (ds, dt, du, dv), in floats

        def on_faces(m: float) -> bool:
            s0, t0, u0, v0, ds, dt, du, dv = line
            return P.contains((s0 + m * ds, t0 + m * dt)) and Q.contains((u0 + m * du, v0 + m * dv))

        for _ in range(12):
            a, b = 0.0, 1.0
            span = hi_h - lo_h
            previous = landed[-1][0] if landed else None  # the last prediction's step
            # the segment lo + m (hi − lo), as the arrays would give it, or the secant through
            # the last two predictions where it leaves the faces over the bracket
            line = (*lo_state[3:7].tolist(), *(hi_state[3:7] - lo_state[3:7]).tolist())
            if len(landed) == 2 and landed[0][0] != landed[1][0] and span > 0.0:
                (h1, feet1), (h2, feet2) = landed
                rate = (feet2 - feet1) / (h2 - h1)
                segment, line = line, (*(feet1 + (lo_h - h1) * rate).tolist(), *(span * rate).tolist())
                if not (on_faces(0.0) and not on_faces(1.0)):
                    line = segment
            crossing = None
            if span > 0.0:  # where the faces' boundaries say, when they can
                crossing = _exit_on_segment(P, Q, line[:4], line[4:], self.opts.min_step / span)
            if crossing is not None:
                a = b = crossing
            elif previous is not None and span > 0.0:  # bisect around the last prediction, if it brackets the crossing
                near_a = max(0.0, (previous - lo_h - 4.0 * spread) / span)
                near_b = min(1.0, (previous - lo_h + 4.0 * spread) / span)
                if near_a < near_b and (near_a == 0.0 or on_faces(near_a)) and (near_b == 1.0 or not on_faces(near_b)):
                    a, b = near_a, near_b
            while (b - a) * span > 0.05 * tol:
                m = 0.5 * (a + b)
                if on_faces(m):
                    a = m
                else:
                    b = m
            estimate = lo_h + a * span
            if previous is not None and abs(estimate - previous) <= tol:
                if lo_h == previous:  # the last prediction is on the faces: the end
                    return lo_state, self.tangent(lo_state, tangent), lo_iter
                estimate = max(lo_h, min(estimate, previous) - tol)  # just short of the one that left
            try:
                trial, n_iter = self._step_to(state, tangent, estimate)
            except RefinementError:
                break
            if all(_inside(self.P, self.Q, trial)):
                lo_h, lo_state, lo_iter = estimate, trial, n_iter
            else:
                hi_h, hi_state = estimate, trial
            if hi_h - lo_h <= 2.0 * tol:
                return lo_state, self.tangent(lo_state, tangent), lo_iter
            landed = landed[-1:] + [(estimate, trial[3:7])]
            # the feet's straight-line model errs to second order, so the next prediction
            # moves by about the square of this move over the step (after the first, try
            # 1e-6 of the step); a window that does not bracket the crossing is not used
            if previous is not None and span > 0.0:
                spread = max(10.0 * (estimate - previous) ** 2 / span, 0.05 * tol)
            else:
                spread = max(1e-6 * span, 0.05 * tol)
        while hi_h - lo_h > tol:
            mid = 0.5 * (lo_h + hi_h)
            try:
                trial, n_iter = self._step_to(state, tangent, mid)
            except RefinementError:
                hi_h = mid
                continue
            if all(_inside(self.P, self.Q, trial)):
                lo_h, lo_state, lo_iter = mid, trial, n_iter
            else:
                hi_h = mid
        return lo_state, self.tangent(lo_state, tangent), lo_iter


def follow_spine(P: Surface, Q: Surface, law: RadiusLaw, start: Any, refine_factory: Callable[[MarchOptions], Refiner],
                 options: MarchOptions, method: str, direction: Optional[ArrayLike] = None,
                 tangent: Optional[Tangent] = None) -> Spine:
    """Seed, refine and follow a spine both ways; the driver of march_spine and trace_spine_hd.
    ``tangent``: the method's own step direction where it has one (the march's for a
    constant radius), else the null vector of the R^9 Jacobian (Sect. 5.1)."""
    guess, hint = seed_state(P, Q, law, start)
    if direction is not None:
        hint = np.asarray(direction, dtype=float)
    r_guess = float(guess[7]) if math.isfinite(float(guess[7])) else 1.0
    opts = options.resolved(r_guess, law)
    refine = refine_factory(opts)
    state0, n0 = refine(guess, None)
    walker = _Walker(P, Q, law, refine, opts, tangent)
    tangent0 = walker.tangent(state0, hint)

    def partial(states: List[FloatArray], tangents: List[FloatArray], iterations: List[int]) -> Spine:
        arr = np.array(states)
        return Spine(arr[:, :3], arr[:, 3:5], arr[:, 5:7], np.array(tangents)[:, :3], arr[:, 7], arr[:, 8],
                     False, np.array(iterations, dtype=float), ("failed",), method)

    fwd_states, fwd_tangents, fwd_iters, fwd_end, closed = walker.walk(state0, tangent0, partial, True)
    fwd_iters[0] = n0
    if closed:
        states, tangents, iters, ends = fwd_states, fwd_tangents, fwd_iters, ("closed",)
    else:
        back_states, back_tangents, back_iters, back_end, _ = walker.walk(state0, -tangent0, partial, False)
        states = back_states[:0:-1] + fwd_states
        tangents = [-t for t in back_tangents[:0:-1]] + fwd_tangents
        iters = back_iters[:0:-1] + fwd_iters
        ends = (back_end, fwd_end)
    arr = np.array(states)
    tan = np.array(tangents)[:, :3]
    tan = tan / np.linalg.norm(tan, axis=1, keepdims=True)
    log.debug("%s spine: %d samples, ends %s", method, len(arr), ends)
    return Spine(arr[:, :3], arr[:, 3:5], arr[:, 5:7], tan, arr[:, 7], arr[:, 8], closed,
                 np.array(iters, dtype=float), ends, method)
