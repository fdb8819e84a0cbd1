"""The spine of a rolling ball: its exact system in R^9 and the traced result.

The unknowns are X = (x, y, z, s, t, u, v, r, θ): the ball centre S, the foot
parameters (s, t) on P and (u, v) on Q, the radius and the contact angle.  The eight
equations are the paper's eqs. 2–9 (Sect. 4):

    F1 = |S − P(s,t)|² − r²          F4 = |S − Q(u,v)|² − r²
    F2 = (S − P)·P_s                 F5 = (S − Q)·Q_u
    F3 = (S − P)·P_t                 F6 = (S − Q)·Q_v
    F7 = r (f(θ) + ε) − c            F8 = θ − ∠(S − P, S − Q)

(F2, F3, F5, F6 are the paper's ∂S_P/∂s = 0 … up to the factor −2.)  The spine is the
solution curve; its tangent is the null vector of the 8 × 9 Jacobian (Sect. 5.1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Tuple

import numpy as np
from scipy.linalg.lapack import dgesv as _dgesv

from .laws import RadiusLaw
from .surfaces.base import Surface
from .vec import angle_between, cross as cross3

FloatArray = np.ndarray

# Gauss–Legendre nodes on [0, 1] for the spine length quadrature.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W


_angle_between = angle_between


def _dot3(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _offset_rows(S: Tuple[float, float, float], d, col: int, r: float) -> Tuple[list, list, Tuple[float, ...]]:
    """Residuals and Jacobian rows of one r-offset: |S − X|² − r², (S − X)·X_u, (S − X)·X_v.

    ``d`` is the surface's point and partials (X, X_u, X_v, X_uu, X_uv, X_vv) at the
    foot, as floats (:func:`_point_floats`); ``col`` the column of its first parameter in the state (x, y, z, s, t, u, v,
    r, θ).  Returns the three residuals, the three rows (lists of 9) and a = S − X, in
    floats: a few dozen scalar products, where numpy's calls on 3-vectors cost
    microseconds each.
    """
    # The rows, a = S − X, over the columns (x, y, z), (u, v) at col and r:
    #   row      2a    −2 a·X_u             −2 a·X_v             −2r
    #   row + 1  X_u   a·X_uu − X_u·X_u     a·X_uv − X_u·X_v
    #   row + 2  X_v   a·X_uv − X_u·X_v     a·X_vv − X_v·X_v
    point, x_u, x_v, x_uu, x_uv, x_vv = d
    a = (S[0] - point[0], S[1] - point[1], S[2] - point[2])
    a_u, a_v = _dot3(x_u, a), _dot3(x_v, a)
    a_uu, a_uv, a_vv = _dot3(x_uu, a), _dot3(x_uv, a), _dot3(x_vv, a)
    e, f, g = _dot3(x_u, x_u), _dot3(x_u, x_v), _dot3(x_v, x_v)
    rows = [[0.0] * 9 for _ in range(3)]
    rows[0][0:3] = 2 * a[0], 2 * a[1], 2 * a[2]
    rows[1][0:3] = x_u
    rows[2][0:3] = x_v
    rows[0][col:col + 2] = -2 * a_u, -2 * a_v
    rows[1][col:col + 2] = -e + a_uu, -f + a_uv
    rows[2][col:col + 2] = -f + a_uv, -g + a_vv
    rows[0][7] = -2 * r
    return [_dot3(a, a) - r * r, a_u, a_v], rows, a


def _point_floats(surface: Surface, u: float, v: float) -> tuple:
    """A surface's point and partials at (u, v) as six float triples: the evaluators'
    own scalar form when they have one, else :meth:`derivatives` converted."""
    fast = getattr(surface, "_point_derivative_floats", None)
    if fast is not None:
        return fast(u, v)
    return tuple(part.tolist() for part in surface.derivatives(np.array([u, v])))


def spine_system(P: Surface, Q: Surface, law: RadiusLaw, state: FloatArray) -> Tuple[FloatArray, FloatArray]:
    """Residuals of eqs. 2–9 and their 8 × 9 Jacobian at a state.

    Args:
        P, Q: the two base surfaces.
        law: the radius law.
        state: (x, y, z, s, t, u, v, r, θ), shape (9,).

    Returns:
        residuals, shape (8,), and jacobian, shape (8, 9).
    """
    x, y, z, s, t, u, v, r, theta = np.asarray(state, dtype=float).tolist()
    S = (x, y, z)
    dp = _point_floats(P, s, t)
    dq = _point_floats(Q, u, v)
    F_p, J_p, a = _offset_rows(S, dp, 3, r)  # eqs. 2–4: the r-offset of P, unknowns s, t
    F_q, J_q, b = _offset_rows(S, dq, 5, r)  # eqs. 5–7: the r-offset of Q, unknowns u, v
    f_val = float(law.f(theta))
    len_a = math.sqrt(_dot3(a, a))
    len_b = math.sqrt(_dot3(b, b))
    a_hat = (a[0] / len_a, a[1] / len_a, a[2] / len_a)
    b_hat = (b[0] / len_b, b[1] / len_b, b[2] / len_b)
    c0 = a_hat[1] * b_hat[2] - a_hat[2] * b_hat[1]
    c1 = a_hat[2] * b_hat[0] - a_hat[0] * b_hat[2]
    c2 = a_hat[0] * b_hat[1] - a_hat[1] * b_hat[0]
    sin_phi = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
    w = _dot3(a_hat, b_hat)
    law_row = [0.0] * 9
    law_row[7] = f_val + law.eps
    law_row[8] = r * float(law.df(theta))
    # F8 = θ − arccos(w): dF8 = dθ + dw / sin φ.
    angle_row = [0.0] * 9
    if sin_phi > 1e-300:
        dw_da = [(b_hat[k] - w * a_hat[k]) / len_a for k in range(3)]
        dw_db = [(a_hat[k] - w * b_hat[k]) / len_b for k in range(3)]
        angle_row[0:3] = [(dw_da[k] + dw_db[k]) / sin_phi for k in range(3)]
        angle_row[3:5] = [_dot3(J_p[1], dw_da) / -sin_phi, _dot3(J_p[2], dw_da) / -sin_phi]
        angle_row[5:7] = [_dot3(J_q[1], dw_db) / -sin_phi, _dot3(J_q[2], dw_db) / -sin_phi]
    angle_row[8] = 1.0
    F = np.array(F_p + F_q + [r * (f_val + law.eps) - law.c, theta - math.atan2(sin_phi, w)])
    J = np.array(J_p + J_q + [law_row, angle_row])
    return F, J


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.einsum("ij,ij->i", a, b)


def _offset_rows_batch(F: FloatArray, J: FloatArray, row: int, a: FloatArray, d, col: int, r: FloatArray) -> None:
    """:func:`_offset_rows` for n states at once: F (n, 8), J (n, 8, 9), a (n, 3)."""
    F[:, row] = _dot(a, a) - r * r
    F[:, row + 1] = _dot(a, d.du)
    F[:, row + 2] = _dot(a, d.dv)
    J[:, row, 0:3] = 2 * a
    J[:, row, col] = -2 * F[:, row + 1]
    J[:, row, col + 1] = -2 * F[:, row + 2]
    J[:, row, 7] = -2 * r
    J[:, row + 1, 0:3] = d.du
    J[:, row + 1, col] = -_dot(d.du, d.du) + _dot(a, d.duu)
    J[:, row + 1, col + 1] = -_dot(d.dv, d.du) + _dot(a, d.duv)
    J[:, row + 2, 0:3] = d.dv
    J[:, row + 2, col] = -_dot(d.du, d.dv) + _dot(a, d.duv)
    J[:, row + 2, col + 1] = -_dot(d.dv, d.dv) + _dot(a, d.dvv)


def spine_system_batch(P: Surface, Q: Surface, law: RadiusLaw, states: FloatArray) -> Tuple[FloatArray, FloatArray]:
    """:func:`spine_system` at n states at once (one vectorised surface evaluation each).

    Args:
        states: shape (n, 9).

    Returns:
        residuals, shape (n, 8), and jacobians, shape (n, 8, 9).
    """
    states = np.asarray(states, dtype=float)
    n = states.shape[0]
    S = states[:, 0:3]
    r, theta = states[:, 7], states[:, 8]
    dp = P.derivatives(states[:, 3:5])
    dq = Q.derivatives(states[:, 5:7])
    a = S - dp.point
    b = S - dq.point
    F = np.empty((n, 8))
    J = np.zeros((n, 8, 9))
    f_val = np.asarray(law.f(theta), dtype=float)
    F[:, 6] = r * (f_val + law.eps) - law.c
    len_a = np.linalg.norm(a, axis=1)
    len_b = np.linalg.norm(b, axis=1)
    a_hat = a / len_a[:, None]
    b_hat = b / len_b[:, None]
    sin_phi = np.linalg.norm(cross3(a_hat, b_hat), axis=1)
    w = _dot(a_hat, b_hat)
    F[:, 7] = theta - np.arctan2(sin_phi, w)
    _offset_rows_batch(F, J, 0, a, dp, 3, r)
    _offset_rows_batch(F, J, 3, b, dq, 5, r)
    J[:, 6, 7] = f_val + law.eps
    J[:, 6, 8] = r * np.asarray(law.df(theta), dtype=float)
    safe = np.where(sin_phi > 1e-300, sin_phi, np.inf)
    dw_da = (b_hat - w[:, None] * a_hat) / len_a[:, None] / safe[:, None]
    dw_db = (a_hat - w[:, None] * b_hat) / len_b[:, None] / safe[:, None]
    J[:, 7, 0:3] = dw_da + dw_db
    J[:, 7, 3] = -_dot(dw_da, dp.du)
    J[:, 7, 4] = -_dot(dw_da, dp.dv)
    J[:, 7, 5] = -_dot(dw_db, dq.du)
    J[:, 7, 6] = -_dot(dw_db, dq.dv)
    J[:, 7, 8] = 1.0
    return F, J


# The null vector by a 9 × 9 solve is kept when its residual |J t| is below this, relative
# to |J| |t|, and the orientation row is not nearly orthogonal to it; else the SVD's.
_NULL_RESIDUAL = 1e-13
_ORIENTATION_COSINE = 1e-3


_E9 = np.zeros(9)
_E9[8] = 1.0
_E9.setflags(write=False)


def _scaled_tangents(t: FloatArray) -> FloatArray:
    """Null vectors (n, 9) scaled so their spatial parts have unit length (whole vector
    unit length where the spatial part vanishes), as :func:`spine_tangent` gives them."""
    t = t / np.linalg.norm(t, axis=1, keepdims=True)
    spatial = np.linalg.norm(t[:, :3], axis=1)
    return t / np.where(spatial < 1e-14, 1.0, spatial)[:, None]


def _svd_tangents(jacobians: FloatArray, previous: FloatArray) -> FloatArray:
    """The tangents from the batched SVD (the last right singular vectors)."""
    _, _, vt = np.linalg.svd(jacobians)
    t = vt[:, -1, :]
    spatial = np.linalg.norm(t[:, :3], axis=1)
    t = t / np.where(spatial < 1e-14, np.linalg.norm(t, axis=1), spatial)[:, None]
    k = previous.shape[1]
    flip = _dot(t[:, :k], previous) < 0.0
    t[flip] *= -1.0
    return t


def spine_tangents_batch(jacobians: FloatArray, previous: FloatArray) -> FloatArray:
    """:func:`spine_tangent` of n Jacobians (n, 8, 9), oriented along ``previous`` (n, k).

    The null vector t solves the square system [J; pᵀ] t = e_9, p the orientation
    padded to 9: J t = 0 and p · t = 1 > 0, so it comes oriented (one batched 9 × 9
    solve, a fraction of the batched SVD's cost).  Where J's null space is not one
    line, or p is nearly orthogonal to it, that system is ill-conditioned: its residual
    or its angle to p says so, and those rows take the SVD.
    """
    jacobians = np.asarray(jacobians, dtype=float)
    previous = np.asarray(previous, dtype=float)
    n, k = jacobians.shape[0], previous.shape[1]
    system = np.zeros((n, 9, 9))
    system[:, :8] = jacobians
    system[:, 8, :k] = previous
    rhs = np.zeros((n, 9))
    rhs[:, 8] = 1.0
    try:
        t = np.linalg.solve(system, rhs[..., None])[..., 0]
    except np.linalg.LinAlgError:
        return _svd_tangents(jacobians, previous)
    with np.errstate(all="ignore"):
        size = np.linalg.norm(t, axis=1)
        residual = np.linalg.norm(np.einsum("nij,nj->ni", jacobians, t), axis=1)
        scale = np.linalg.norm(jacobians.reshape(n, -1), axis=1) * size
        cosine = 1.0 / (np.linalg.norm(previous, axis=1) * size)  # p · t = 1
        good = np.isfinite(size) & (residual <= _NULL_RESIDUAL * scale) & (cosine >= _ORIENTATION_COSINE)
    out = np.empty((n, 9))
    if np.any(good):
        out[good] = _scaled_tangents(t[good])
    if not np.all(good):
        out[~good] = _svd_tangents(jacobians[~good], previous[~good])
    return out


def spine_tangent(jacobian: FloatArray, previous: FloatArray | None = None) -> FloatArray:
    """The null vector of the 8 × 9 Jacobian, scaled so its spatial part has unit length.

    Oriented to agree with ``previous`` (a 9-vector or a 3-vector) when given.  Then it
    is the solution of the square system [J; pᵀ] t = e_9 (p the orientation padded to
    9), as :func:`spine_tangents_batch` takes it: one 9 × 9 solve, a fifth of the SVD's
    cost, kept when its residual and its angle to p show a well-posed system; else, and
    without ``previous``, the SVD's last right singular vector.
    """
    if previous is not None:
        prev = np.asarray(previous, dtype=float)
        t = _solved_null_vector(jacobian, prev)
        if t is not None:
            return t
    _, _, vt = np.linalg.svd(jacobian)
    t = vt[-1]
    spatial = math.sqrt(float(t[:3] @ t[:3]))
    if spatial < 1e-14:
        t = t / math.sqrt(float(t @ t))
    else:
        t = t / spatial
    if previous is not None:
        if float(t[: prev.size] @ prev) < 0.0:
            t = -t
    return t


def _solved_null_vector(jacobian: FloatArray, previous: FloatArray) -> FloatArray | None:
    """The null vector t of J with p · t = 1 from one 9 × 9 solve, scaled as
    :func:`spine_tangent` gives it; None where the system is ill-posed (J's null space
    not one line, or p nearly orthogonal to it: the tests of :func:`spine_tangents_batch`)."""
    system = np.zeros((9, 9))
    system[:8] = jacobian
    system[8, :previous.size] = previous
    # LAPACK's dgesv directly: numpy's solve is the same routine behind ~5 µs of set-up
    _, _, t, info = _dgesv(system, _E9)
    if info != 0:
        return None
    size = math.sqrt(float(t @ t))
    if not math.isfinite(size):
        return None
    residual = jacobian @ t
    entries = jacobian.ravel()
    if float(residual @ residual) > (_NULL_RESIDUAL * size) ** 2 * float(entries @ entries):
        return None
    if 1.0 / (math.sqrt(float(previous @ previous)) * size) < _ORIENTATION_COSINE:
        return None
    t = t / size
    spatial = math.sqrt(float(t[:3] @ t[:3]))
    return t / spatial if spatial >= 1e-14 else t


@dataclass(frozen=True)
class Spine:
    """A traced spine: samples of the ball centre with its feet, tangent, radius and angle.

    Attributes:
        points: ball centres S_i, shape (n, 3).
        foot_p: foot parameters (s_i, t_i) on P, shape (n, 2); periodic ones unwrapped.
        foot_q: foot parameters (u_i, v_i) on Q, shape (n, 2).
        tangents: unit spine tangents T_i, shape (n, 3).
        radius: r_i, shape (n,).
        theta: θ_i in radians, shape (n,).
        closed: whether the spine is a closed curve (sample n−1 joins sample 0).
        refinement_steps: refinement iterations spent on each sample, shape (n,).
        end_reasons: why each end stopped ("closed", "boundary of P", "boundary of Q").
        method: "march" (R^3, Sect. 5), "trace" (R^9, Sect. 4), "ring" (one marched
            point turned about the axis of coaxial surfaces: :func:`cq_vrfillet.revolved.ring_spine`),
            "cylinder" (the curve through one marched point where the ball's offsets
            of a cylinder and a plane, cylinder or sphere meet, round once or along an
            arc: :func:`cq_vrfillet.cylindrical_spines.cylinder_spine`,
            :func:`cq_vrfillet.cylindrical_spines.cylinder_arc_spine`), or "straight"
            (one marched point moved along the line between two planes:
            :func:`cq_vrfillet.straight.straight_spine`).
    """

    points: FloatArray
    foot_p: FloatArray
    foot_q: FloatArray
    tangents: FloatArray
    radius: FloatArray
    theta: FloatArray
    closed: bool
    refinement_steps: FloatArray = field(default_factory=lambda: np.zeros(0))
    end_reasons: Tuple[str, ...] = ()
    method: str = "march"

    def __post_init__(self) -> None:
        for name in ("points", "foot_p", "foot_q", "tangents", "radius", "theta", "refinement_steps"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    def __len__(self) -> int:
        return int(self.points.shape[0])

    @property
    def states(self) -> FloatArray:
        """The samples as points of R^9: (x, y, z, s, t, u, v, r, θ), shape (n, 9)."""
        return np.column_stack([self.points, self.foot_p, self.foot_q, self.radius, self.theta])

    def length(self) -> float:
        """Arc length of the spine from Hermite cubics through the samples and their tangents.

        Accurate to O(h^4) in the sample spacing h: two samplings of one curve agree
        far below their spacing, which is how march and trace are compared.
        """
        pts = self.points
        tan = self.tangents
        if self.closed:
            pts = np.vstack([pts, pts[:1]])
            tan = np.vstack([tan, tan[:1]])
        chord = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        p0, p1 = pts[:-1], pts[1:]
        m0 = tan[:-1] * chord[:, None]
        m1 = tan[1:] * chord[:, None]
        x = _GL_X[None, :, None]
        # derivative of the cubic Hermite segment at the Gauss nodes
        d = ((6 * x * x - 6 * x) * p0[:, None] + (3 * x * x - 4 * x + 1) * m0[:, None]
             + (-6 * x * x + 6 * x) * p1[:, None] + (3 * x * x - 2 * x) * m1[:, None])
        return float(np.sum(np.linalg.norm(d, axis=2) @ _GL_W))


def contact_angle(P: Surface, Q: Surface, state: FloatArray) -> float:
    """θ from a state's geometry: the angle between S − P(s,t) and S − Q(u,v)."""
    S = state[0:3]
    return _angle_between(S - P.value(state[3:5]), S - Q.value(state[5:7]))


def ball_curvature_ratio(surface: Surface, feet: FloatArray, centres: FloatArray) -> FloatArray:
    """r·κ at each foot: the ball's radius times the face's largest normal curvature
    towards the ball centre, shape (n,).

    The squared distance from a centre S to the face, |S − P(s,t)|²/2, has at a foot
    (where S − P is normal to the face) the Hessian I − r·II, with I and II the first
    and second fundamental forms, II taken along the unit normal towards S.  The foot
    is a closest point, the ball touching the face from one side, only while that is
    positive definite, i.e. while r·κ < 1 for both principal curvatures κ (roots of
    det(II − κ I) = 0).  At a ratio ≥ 1 the face bends into the ball more tightly than
    the ball itself: the spine equations still hold, but the ball cuts through the face
    (the far wall of a post narrower than the ball, say).  A degenerate foot (a cone's
    apex, a sphere's pole) gives NaN.
    """
    d = surface.derivatives(np.asarray(feet, dtype=float).reshape(-1, 2))
    offset = np.asarray(centres, dtype=float).reshape(-1, 3) - d.point
    r = np.linalg.norm(offset, axis=1)
    towards = offset / np.where(r > 0.0, r, 1.0)[:, None]
    e, f, g = _dot(d.du, d.du), _dot(d.du, d.dv), _dot(d.dv, d.dv)
    l, m, n = _dot(d.duu, towards), _dot(d.duv, towards), _dot(d.dvv, towards)
    a = e * g - f * f
    b = e * n - 2.0 * f * m + g * l
    c = l * n - m * m
    with np.errstate(invalid="ignore", divide="ignore"):
        root = np.sqrt(np.maximum(b * b - 4.0 * a * c, 0.0))
        kappa = (b + root) / (2.0 * a)  # a > 0: the larger root
    return np.where((a > 1e-12 * e * g) & (e * g > 0.0), r * kappa, np.nan)
