"""Spines between two planes (or a plane and a cylinder, or two cylinders, along the
cylinders' axes): a line, found without a march.

Between two planes the contact normals are the planes' normals everywhere, so θ is
the same at every ball and r = r(θ) is constant whatever the law: the spine is the
line where the two planes offset by r meet, along n_P × n_Q, and each foot runs along
a line of its plane in step with the centre.  So it is where a cylinder's axis runs
along n_P × n_Q (a D-shaft's flat, a keyway's side walls: the plane parallel to the
axis): along its generators the cylinder's normal does not turn either, and its foot
runs along one, u fixed and v (its height) in step with the centre.  The march (Sect.
5) would step along that line under its step control, refine each prediction onto it,
and bisect its face classifiers for each end.  Here (:func:`straight_spine`) one point is refined onto the
spine by the march's own procedure (Sect. 5.2); the samples lie where the march's steps
would put them; and each end is where the first foot leaves its face, the foot's line
met with the face's boundary in its parameter plane
(:meth:`cq_vrfillet.surfaces.occt.FaceTrim.crossings`), each meeting taken as the end
only where the classifier finds the foot on the face just before it and off the face
just after.  Past each end the spine runs on for the margin, as the march's does.
"""

from __future__ import annotations

import math
from typing import Any, List, Optional, Tuple

import numpy as np

from .follow import MarchOptions
from .laws import RadiusLaw
from .march import refined_start
from .spine import Spine
from .surfaces.analytic import Cylinder, Plane
from .surfaces.base import Surface
from .vec import cross

FloatArray = np.ndarray


def straight_spine(P: Surface, Q: Surface, law: RadiusLaw, start: Any, **march_options: Any) -> Optional[Spine]:
    """The spine between two trimmed planes, a line, without a march.

    Args:
        P, Q: the base surfaces, normals towards the ball; both must be planes or
            cylinders of faces (:func:`cq_vrfillet.surfaces.from_face`), each
            cylinder's axis along the spine, for this to apply.
        law: the radius law.
        start: the B-rep edge (or a point of it), as :func:`cq_vrfillet.march_spine` takes.
        **march_options: :class:`cq_vrfillet.follow.MarchOptions` fields (``tol``,
            ``margin``, ``max_step`` ...), as the march would take them.

    Returns:
        The spine (open, ``method`` "straight"): the start refined as the march refines
        it, the samples at the march's steps (the first ``step``, each next one half as
        long again up to ``max_step``: the march's tangents never turn on a line), the
        ends where a foot leaves its face, and the margin beyond.  None where this does
        not apply or cannot tell: a surface is not a plane or a cylinder along the
        spine of a face, the refinement
        fails, the planes are parallel, a foot's line runs along an edge of its face or
        meets the boundary where the classifier disagrees, or the samples would exceed
        the march's budget.  The march then decides, and says what is wrong.
    """
    if not (isinstance(P, (Plane, Cylinder)) and isinstance(Q, (Plane, Cylinder))) or not _along_axes(P, Q):
        return None
    trims = (P.trim, Q.trim)
    if not all(hasattr(trim, "first_exit") for trim in trims):
        return None
    started = refined_start(P, Q, law, start, march_options)
    if started is None:
        return None
    state, steps, hint, opts = started
    radius = float(state[7])
    if not (math.isfinite(radius) and radius <= opts.max_radius):
        return None
    direction = cross(P.normal(state[3:5]), Q.normal(state[5:7]))
    length = float(np.linalg.norm(direction))
    if length < 1e-9:
        return None
    direction = direction / length
    if hint is not None and float(direction @ hint) < 0.0:
        direction = -direction
    # each foot's parameters run linearly with the centre (a plane's frame is orthonormal;
    # on a cylinder along the spine the foot runs along its generator, v its height)
    feet = []
    for surface, uv in ((P, state[3:5]), (Q, state[5:7])):
        frame = surface.frame
        if isinstance(surface, Cylinder):  # its axis along the spine (_along_axes)
            rate = np.array([0.0, direction @ frame.z_dir])
            u0, u1 = surface.bounds[0], surface.bounds[1]  # the foot's angle in the face's range, as
            uv = np.array([u0 + (float(uv[0]) - u0) % (2.0 * math.pi), float(uv[1])])  # its boundary has it
            if uv[0] > u1 + 1e-9:
                return None
        else:
            rate = np.array([direction @ frame.x_dir, direction @ frame.y_dir])
        feet.append((np.asarray(uv, dtype=float), rate))
    if not (P.contains(state[3:5]) and Q.contains(state[5:7])):
        return None
    runs = []
    for sense in (1.0, -1.0):
        end = _first_exit(trims, feet, sense, opts.min_step)
        if end is None:
            return None
        along = _march_steps(opts, end[0])
        if along is None:
            return None
        runs.append((along, end[1]))
    (forward, forward_end), (backward, backward_end) = runs
    lam = np.concatenate([-np.asarray(backward[:0:-1]), forward])
    n = len(lam)
    points = state[:3] + lam[:, None] * direction
    foot_p = feet[0][0] + lam[:, None] * feet[0][1]
    foot_q = feet[1][0] + lam[:, None] * feet[1][1]
    iterations = np.zeros(n)
    iterations[len(backward) - 1] = steps
    return Spine(points, foot_p, foot_q, np.tile(direction, (n, 1)), np.full(n, radius), np.full(n, float(state[8])),
                 False, iterations, (backward_end, forward_end), "straight")


def _along_axes(P: Surface, Q: Surface) -> bool:
    """Whether a spine between two planes or cylinders can be a line along the cylinders'
    axes: each plane's normal square to each axis, the axes parallel (before the start
    is refined: a rim's cylinder and plane fail here at once)."""
    axes = [s.frame.z_dir for s in (P, Q) if isinstance(s, Cylinder)]
    normals = [s.frame.z_dir for s in (P, Q) if isinstance(s, Plane)]
    return all(abs(float(n @ a)) <= 1e-12 for n in normals for a in axes) and \
        all(float(np.linalg.norm(cross(a, b))) <= 1e-12 for a in axes for b in axes)


def _first_exit(trims: Tuple[Any, Any], feet: List[Tuple[FloatArray, FloatArray]], sense: float,
                probe: float) -> Optional[Tuple[float, str]]:
    """How far the centre goes (sense +1 along the spine's direction, −1 against it)
    before the first foot leaves its face, and which face ("boundary of P" or "of Q");
    None where a face's boundary meets the foot's line only where the classifier cannot
    confirm an exit ``probe`` either side of it."""
    best: Optional[Tuple[float, str]] = None
    for trim, (uv0, rate), name in zip(trims, feet, ("boundary of P", "boundary of Q")):
        exit_at = trim.first_exit(uv0.tolist(), (sense * rate).tolist(), probe, math.inf, probe)
        if exit_at is None or exit_at == math.inf:
            return None
        if best is None or exit_at < best[0]:
            best = (exit_at, name)
    return best


def _march_steps(opts: MarchOptions, end: float) -> Optional[List[float]]:
    """The distances from the start of the samples the march takes one way on a line:
    0, then steps from ``opts.step`` growing by half up to ``opts.max_step`` while they
    stay short of ``end`` (by more than the boundary tolerance), ``end`` itself, and the
    march's run past it for ``opts.margin`` at the step it had reached.  None beyond the
    march's sample budget."""
    along = [0.0]
    h = float(opts.step)
    while along[-1] + h < end - opts.boundary_tol:
        along.append(along[-1] + h)
        h = min(1.5 * h, opts.max_step)
        if len(along) >= opts.max_samples:
            return None
    along.append(end)
    remaining = opts.margin
    h = min(h, remaining) if remaining > 0.0 else 0.0
    while remaining > 1e-12 * max(1.0, opts.margin):
        step = min(h, remaining)
        along.append(along[-1] + step)
        remaining -= step
    return along
