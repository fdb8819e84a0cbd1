"""Spines round a cylinder or a cone found without a march: the curve of
:mod:`cq_vrfillet.cylindrical` through one refined point, once round
(:func:`cylinder_spine`) or along the arc over which both feet stay on their faces
(:func:`cylinder_arc_spine`).

The march's first point is refined onto the spine by Sect. 5.2
(:func:`cq_vrfillet.march.refined_start`); its radius fixes the curve through it: the
centre's distance from the cylinder or cone, the other surface moved through it, and
the root of the height it is on (for a law of θ against a plane, the radius at each
angle, :func:`cq_vrfillet.cylindrical.theta_round_plane`).  The samples are that
curve's points, checked against both surfaces and the law; where a check fails the
march decides.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, List, Optional, Sequence, Tuple

import numpy as np

from .cylindrical import Offset, Round, branch_of, offset_of, round_points, rounds_of
from .laws import RadiusLaw
from .march import refined_start
from .revolved import sample_angles
from .spine import Spine
from .surfaces.analytic import Cylinder, Plane, Sphere
from .surfaces.base import Surface
from .vec import angles_between

FloatArray = np.ndarray


def cylinder_spine(P: Surface, Q: Surface, law: RadiusLaw, start: Any, *, max_turn: float,
                   **march_options: Any) -> Optional[Spine]:
    """The closed spine round a cylinder or a cone against a plane, a cylinder or a
    sphere, without a march.

    The start is seeded and refined onto the spine by Sect. 5.2, as the march's first
    point (:func:`cq_vrfillet.march.refined_start`).  Its radius r fixes the curve
    through it: the centre's distance from the cylinder or cone, the other surface moved
    through it, and the root of the height it is on.  The samples are the
    curve's points at n = ⌈2π / max_turn⌉ (at least 8) equal steps of the angle, running
    the way the start's direction hint points.  It is the spine when the height has a
    root all round (at four times the samples), the ball of radius r touches both
    surfaces at its feet there, each foot lies on its face, and the law gives r at each
    sample's angle θ between the normals: a constant law, or against a plane any law,
    whose r(t) = law(θ(t)) at each angle t is known before the curve is
    (:func:`cq_vrfillet.cylindrical.theta_round_plane`); against a cylinder or a sphere θ moves with the
    radius, another law's spine is not this curve, and the march follows it.  Where
    both surfaces could be gone round, the one the curve goes round is taken.

    Args:
        P, Q: the base surfaces, normals towards the ball.
        law: the radius law.
        start: the B-rep edge (or a point of it), as :func:`cq_vrfillet.march_spine` takes.
        max_turn: the largest step of the angle between samples, radians.
        **march_options: :class:`cq_vrfillet.follow.MarchOptions` fields (``tol`` ...).

    Returns:
        The spine (closed, ``method`` "cylinder"), or None where no such curve holds:
        the march then decides.
    """
    started = _started(P, Q, law, start, march_options)
    if started is None:
        return None
    candidates, state, steps, hint, options, limit = started
    n = max(8, int(math.ceil(2.0 * math.pi / max_turn - 1e-9)))
    for on_p, around, other in candidates:
        through = _Through.of(P, Q, law, state, hint, on_p, around, other, limit)
        if through is None:
            continue
        t = through.t0 + through.turn * 2.0 * math.pi * np.arange(4 * n) / (4 * n)
        points, heights, disc, radii = through.at(t)
        if not (np.all(disc > 0.0) and np.all(np.isfinite(heights)) and abs(float(heights[0]) - through.v0) <= limit):
            continue  # the lines leave the other surface: the curve does not go round this one
        feet_p, feet_q = through.feet(t, points, heights, 0)
        offsets = []
        for face, uv in ((P, feet_p), (Q, feet_q)):
            to_centre = points - face.value(uv)
            if float(np.abs(np.linalg.norm(to_centre, axis=1) - radii).max()) > 10.0 * limit:
                break
            if not all(face.contains(pair) for pair in uv):
                return None  # a foot leaves its face: the march finds where
            offsets.append(to_centre[::4])
        else:
            theta = angles_between(offsets[0], offsets[1])
            if float(np.abs(np.asarray(law(theta), dtype=float) - radii[::4]).max()) > limit:
                return None  # the law's radius changes round the curve: the march follows it
            tangents = np.roll(points, -1, axis=0) - np.roll(points, 1, axis=0)  # central differences
            tangents = tangents[::4] / np.linalg.norm(tangents[::4], axis=1, keepdims=True)
            steps_taken = np.zeros(n)
            steps_taken[0] = steps
            return Spine(points[::4], feet_p[::4], feet_q[::4], tangents, np.array(radii[::4]), theta, True,
                         steps_taken, ("closed",), "cylinder")
    return None


def _started(P: Surface, Q: Surface, law: RadiusLaw, start: Any, march_options: dict):
    """The cylinders or cones of the pair with another surface their curves are known
    against, and the march's first point refined onto the spine: (candidates, state,
    refinement steps, the direction hint, the options, the distance tolerance), or None."""
    candidates = [(on_p, around, other) for on_p, around, other in rounds_of(P, Q)
                  if isinstance(other, (Plane, Cylinder, Sphere))]
    if not candidates:
        return None
    started = refined_start(P, Q, law, start, march_options)
    if started is None:
        return None
    state, steps, hint, options = started
    limit = options.tol * max(1.0, float(np.abs(state[:3]).max()))
    return candidates, state, steps, hint, options, limit


@dataclass(frozen=True)
class _Through:
    """The curve round a cylinder or cone through a refined spine point ``state``: the
    other surface moved through its centre, the centre's distance, the root of the height
    it is on, a plane's side for a law of θ (None: one radius), the foot's angle t0 and
    the sense ``turn`` (±1) in which t runs the way the start's direction hint points."""

    P: Surface
    Q: Surface
    law: RadiusLaw
    on_p: bool
    around: Round
    offset: Offset
    distance: float
    branch: float
    side: Optional[float]
    t0: float
    v0: float
    turn: float
    guess: FloatArray

    @staticmethod
    def of(P: Surface, Q: Surface, law: RadiusLaw, state: FloatArray, hint: Optional[FloatArray], on_p: bool,
           around: Round, other: Surface, limit: float) -> Optional["_Through"]:
        centre = state[:3]
        offset = offset_of(other, centre, around.axis)
        if offset is None:
            return None
        _, (v0,), (distance,) = around.local(centre[None])
        distance = float(distance)
        if around.radius + distance * around.cosine <= limit and around.sine == 0.0:
            return None  # the centre on a cylinder's axis
        t0 = float(state[3] if on_p else state[5])  # the foot's angle, on the march's branch
        base0, along0 = around.lines(np.array([t0]), distance)
        branch = branch_of(offset, base0, along0, float(v0))
        guess = np.array(state[5:7] if on_p else state[3:5], dtype=float)
        side = None  # against a plane, a law of θ's radius by the angle (θ is the angle's alone)
        if isinstance(other, Plane) and not law.is_constant:
            foot = other.value(guess[None])[0]
            side = 1.0 if float((centre - foot) @ offset.direction) >= 0.0 else -1.0
        through = _Through(P, Q, law, on_p, around, offset, distance, branch, side, t0, float(v0), 1.0, guess)
        # the way the hint points: the curve's tangent at t0 by a central difference
        ahead = through.at(np.array([t0 + 1e-6, t0 - 1e-6]))[0]
        turn = -1.0 if hint is not None and float((ahead[0] - ahead[1]) @ hint) < 0.0 else 1.0
        return dataclasses.replace(through, turn=turn)

    def at(self, t: FloatArray) -> Tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """:func:`round_points` at the angles t."""
        return round_points(self.around, self.offset, self.branch, t, self.distance, self.law, self.side)

    def feet(self, t: FloatArray, points: FloatArray, heights: FloatArray, anchor: int
             ) -> Tuple[FloatArray, FloatArray]:
        """The feet on P and on Q of the centres ``points`` at the angles t (their heights on
        the cylinder or cone given), each shape (n, 2): the other surface's projected, its
        periodic parameters unwrapped along t and taken on the start's branch at index
        ``anchor``."""
        own = np.column_stack([t, heights])
        surface = self.Q if self.on_p else self.P
        found = np.array(surface.project_points(points, np.tile(self.guess, (len(t), 1)), extend=True), dtype=float)
        for column, period in enumerate(surface.periods):
            if period is not None:  # unwrapped from the start's branch, as the march gives them
                found[:, column] = np.unwrap(found[:, column], period=period)
                shift = float(self.guess[column] - found[anchor, column]) / period
                if math.isfinite(shift):
                    found[:, column] += period * round(shift)
        return (own, found) if self.on_p else (found, own)

    def on_faces(self, angles: FloatArray, first: Sequence[Optional[str]] = (), until_off: bool = False
                 ) -> Tuple[List[Optional[str]], FloatArray]:
        """At the angles turned from t0 (in the ``turn``'s sense), which foot is off its
        face ("boundary of P" or "boundary of Q", None on both; "curve" where the height
        has no root), and the centres, shape (n, 3).  ``first``: a face to ask first at
        each angle (the one a bisection last found off); ``until_off``: the states up to
        the first that is not None only."""
        t = self.t0 + self.turn * np.concatenate([[0.0], angles])  # the start first: the feet's branch
        points, heights, disc, _ = self.at(t)
        good = (disc > 0.0) & np.isfinite(heights) & np.all(np.isfinite(points), axis=1)
        feet_p, feet_q = self.feet(t, np.where(good[:, None], points, points[:1]), np.where(good, heights, self.v0),
                                   0)
        t, points, good, feet_p, feet_q = t[1:], points[1:], good[1:], feet_p[1:], feet_q[1:]
        states: List[Optional[str]] = []
        for k in range(len(t)):
            if not good[k]:
                states.append("curve")
                if until_off:
                    break
                continue
            faces = ((self.P, feet_p[k], "boundary of P"), (self.Q, feet_q[k], "boundary of Q"))
            if k < len(first) and first[k] == "boundary of Q":
                faces = faces[::-1]
            states.append(next((name for surface, uv, name in faces if not surface.contains(uv)), None))
            if until_off and states[-1] is not None:
                break
        return states, points

    def turn_for(self, sense: float, angle: float, length: float, speed: float) -> float:
        """The angle past ``angle`` (``sense`` ±1, with the spine or against it) over
        which the centre runs ``length``: its arc length by 64 chords of twice the guess
        from ``speed``, interpolated (an error of the order of the chords' turn squared
        over 24, 1e-6)."""
        if length <= 0.0:
            return 0.0
        if not speed > 0.0:
            return math.nan
        guess = 2.0 * length / speed
        fine = np.linspace(0.0, guess, 65)
        points = self.at(self.t0 + self.turn * sense * (angle + fine))[0]
        run = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
        if not np.all(np.isfinite(run)) or run[-1] < length:
            return guess
        return float(np.interp(length, run, fine))

    def exits(self, max_turn: float, boundary_tol: float) -> Optional[List[Tuple[float, str, float]]]:
        """With the spine and against it: the angle (≥ 0) the curve turns by from t0 before
        a foot leaves its face, probed at steps of max_turn / 4 (as the march's steps
        would see it), then bisected, both ends together, until the centre moves by at
        most ``boundary_tol``; with which face's boundary it is and the centre's speed
        there (model units a radian).  None where the height loses its root first, or
        the feet stay on their faces once round (the march decides)."""
        step = 0.25 * max_turn
        probes = step * np.arange(1, int(math.ceil(2.0 * math.pi / step)) + 1)
        probes = probes[probes < 2.0 * math.pi]
        brackets = []  # [low, high, reason, sense]
        for sense in (1.0, -1.0):
            found = None
            for k in range(0, len(probes), 16):  # a few at a time: most arcs leave early
                states, _ = self.on_faces(sense * probes[k:k + 16], until_off=True)
                j = next((j for j, state in enumerate(states) if state is not None), None)
                if j is not None:
                    if states[j] == "curve":
                        return None
                    found = [probes[k + j - 1] if k + j else 0.0, probes[k + j], states[j], sense]
                    break
            if found is None:
                return None
            brackets.append(found)
        ends = self.on_faces(np.array([sense * value for low, high, _, sense in brackets for value in (low, high)]))[1]
        speeds = [float(np.linalg.norm(ends[2 * k + 1] - ends[2 * k])) / (high - low)
                  for k, (low, high, _, _) in enumerate(brackets)]
        while True:
            open_ = [k for k, (low, high, _, _) in enumerate(brackets) if (high - low) * speeds[k] > boundary_tol]
            if not open_:
                break
            middles = [0.5 * (brackets[k][0] + brackets[k][1]) for k in open_]
            states, _ = self.on_faces(np.array([brackets[k][3] * m for k, m in zip(open_, middles)]),
                                      [brackets[k][2] for k in open_])
            for k, middle, state in zip(open_, middles, states):
                if state == "curve":
                    return None
                if state is None:
                    brackets[k][0] = middle
                else:
                    brackets[k][1], brackets[k][2] = middle, state
        return [(low, reason, speed) for (low, _, reason, _), speed in zip(brackets, speeds)]


def cylinder_arc_spine(P: Surface, Q: Surface, law: RadiusLaw, start: Any, *, max_turn: float, margin: float = 0.0,
                       **march_options: Any) -> Optional[Spine]:
    """The open spine round a cylinder or a cone against a plane, a cylinder or a sphere,
    without a march: the arc of the curve through the refined start (as
    :func:`cylinder_spine` takes it) over which both feet stay on their faces, and
    ``margin`` (the centre's arc length, model units) on past each end, as the march's
    would run.

    Each end is where a foot leaves its face: probed along the curve at a quarter of
    ``max_turn`` and bisected until the centre moves by the march's ``boundary_tol``.
    The samples are the curve's points at most ``max_turn`` apart, the ends among them.
    It is the spine when the ball touches both surfaces at its feet at every sample, r
    away, and the law gives r at each sample's θ, as for :func:`cylinder_spine`.

    Returns:
        The spine (open, ``method`` "cylinder"), or None where no such arc holds: no
        cylinder or cone of the pair with a plane, a cylinder or a sphere, a curve whose
        height loses its root before the feet leave their faces, feet that stay on them
        once round, or a law the curve does not keep.  The march then decides.
    """
    started = _started(P, Q, law, start, march_options)
    if started is None:
        return None
    candidates, state, steps, hint, options, limit = started
    for on_p, around, other in candidates:
        through = _Through.of(P, Q, law, state, hint, on_p, around, other, limit)
        if through is None or abs(float(through.at(np.array([through.t0]))[1][0]) - through.v0) > limit:
            continue
        ends = through.exits(max_turn, options.boundary_tol)
        if ends is None:
            return None
        (ahead, ahead_end, ahead_speed), (behind, behind_end, behind_speed) = ends
        if ahead + behind >= 2.0 * math.pi - max_turn:
            return None
        past_ahead = through.turn_for(1.0, ahead, margin, ahead_speed)
        past_behind = through.turn_for(-1.0, behind, margin, behind_speed)
        if not math.isfinite(past_ahead + past_behind) or \
                ahead + behind + past_ahead + past_behind >= 2.0 * math.pi - max_turn:
            return None  # the margin runs on round the axis (or the centre hardly moves)
        angles = np.concatenate([-sample_angles(behind, past_behind, max_turn)[:0:-1],
                                 sample_angles(ahead, past_ahead, max_turn)])
        t = through.t0 + through.turn * angles
        points, heights, disc, radii = through.at(t)
        if not (np.all(disc > 0.0) and np.all(np.isfinite(heights))):
            return None
        start_index = int(np.argmin(np.abs(angles)))
        feet_p, feet_q = through.feet(t, points, heights, start_index)
        offsets = []
        for face, uv in ((P, feet_p), (Q, feet_q)):
            to_centre = points - face.value(uv)
            if float(np.abs(np.linalg.norm(to_centre, axis=1) - radii).max()) > 10.0 * limit:
                return None
            offsets.append(to_centre)
        theta = angles_between(offsets[0], offsets[1])
        if float(np.abs(np.asarray(law(theta), dtype=float) - radii).max()) > limit:
            return None
        h = 1e-6
        ahead_points = through.at(through.t0 + through.turn * (angles + h))[0]
        behind_points = through.at(through.t0 + through.turn * (angles - h))[0]
        tangents = ahead_points - behind_points
        tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
        steps_taken = np.zeros(len(t))
        steps_taken[start_index] = steps
        return Spine(points, feet_p, feet_q, tangents, np.array(radii), theta, False, steps_taken,
                     (behind_end, ahead_end), "cylinder")
    return None
