"""Our own straight blends as closed forms: a right circular cylinder in the blend's
parameters.

A blend between two planes along a straight spine (:mod:`cq_vrfillet.blend`) is the
rational quadratic arc of its first cross section moved along one line: every row of
its poles is one pole moved along a direction Z in proportion to the v-knots' Greville
abscissae, its weights the same along it.  So it is a piece of the cylinder about the
line through that arc's centre, and in its own parameters (α across, β along)

    S(α, β) = O + R e(φ(α)) + L (β − β₀) Z,   φ(α) = φ₀ + 2 atan(k (2α − 1)),

with e(φ) = cos φ X + sin φ Y (X towards the arc's start, the arc turning towards Y),
φ₀ half the arc's angle γ (which is θ, the angle between the two planes' normals) and
k = tan(γ / 4): the rational quadratic arc with middle weight cos(γ/2) runs through
the angle in that way, tan((φ − φ₀)/2) = k (2α − 1).

When such a blend is a base face of a later blend (a prism's vertical edge filleted
first, whose top loop then rolls round it), :func:`straight_blend` gives it evaluated,
differentiated and projected in closed form, where the B-spline would take a Newton
iteration of OCCT evaluations for each projection, and with the cylinder's axis, so
that the blends round it are rings (:func:`cq_vrfillet.revolved.common_axis`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Optional, Tuple

import numpy as np
from numpy.typing import ArrayLike

from .analytic import Frame, _ClosedForm, _zeros_like_points
from .base import Domain, PointFloats, SurfaceDerivatives, Vec3

FloatArray = np.ndarray


@dataclass(frozen=True)
class StraightBlend(_ClosedForm):
    """S(α, β) = O + R e(φ(α)) + L (β − β₀) Z (the module docstring): α ∈ [0, 1] across
    the arc, β along its line, as the blend's B-spline has them."""

    frame: Frame
    radius: float
    half_angle: float  # φ₀: half the arc's angle
    length: float  # L: how far the arc moves along Z as β grows by 1
    start: float  # β₀: the β of the arc at the frame's origin
    bounds: Domain = (0.0, 1.0, 0.0, 1.0)
    sense: int = 1
    trim: Any = field(default=None, compare=False, repr=False)

    @property
    def axis(self) -> Tuple[FloatArray, FloatArray]:
        """A point of the cylinder's axis and its direction."""
        return self.frame.origin, self.frame.z_dir

    def _angle(self, alpha: Any) -> Tuple[Any, Any, Any]:
        """φ(α), φ'(α), φ''(α) (floats or arrays)."""
        k = math.tan(0.5 * self.half_angle)
        s = k * (2.0 * np.asarray(alpha, dtype=float) - 1.0)
        q = 1.0 + s * s
        return self.half_angle + 2.0 * np.arctan(s), 4.0 * k / q, -16.0 * k * k * s / (q * q)

    def _derivatives(self, u: np.ndarray, v: np.ndarray) -> SurfaceDerivatives:
        f, r = self.frame, self.radius
        phi, d1, d2 = self._angle(u)
        e, de = f.radial(phi)
        d1, d2 = np.asarray(d1)[..., None], np.asarray(d2)[..., None]
        height = (self.length * (np.asarray(v, dtype=float) - self.start))[..., None]
        zero = _zeros_like_points(u)
        along = np.empty(zero.shape)
        along[...] = self.length * f.z_dir
        # S_α = R e' φ', S_αα = −R e φ'² + R e' φ'', S_β = L Z
        return SurfaceDerivatives(f.origin + r * e + height * f.z_dir, r * d1 * de, along,
                                  -r * d1 * d1 * e + r * d2 * de, zero, zero)

    def _evaluate_point_floats(self, u: float, v: float) -> PointFloats:
        f, r = self.frame, self.radius
        phi, d1, d2 = (float(x) for x in self._angle(u))
        c, s = math.cos(phi), math.sin(phi)
        zero = (0.0, 0.0, 0.0)
        return (f.point(r * c, r * s, self.length * (v - self.start)),
                f.vector(-r * s * d1, r * c * d1, 0.0),
                f.vector(0.0, 0.0, self.length),
                f.vector(-r * c * d1 * d1 - r * s * d2, -r * s * d1 * d1 + r * c * d2, 0.0),
                zero, zero)

    def _alpha(self, phi: Any) -> Any:
        """α of the angle φ (wrapped to within π of the arc's middle)."""
        offset = np.remainder(np.asarray(phi, dtype=float) - self.half_angle + math.pi, 2.0 * math.pi) - math.pi
        return 0.5 * (np.tan(0.5 * offset) / math.tan(0.5 * self.half_angle) + 1.0)

    def _closest_parameters(self, local: Vec3, guess: Optional[Tuple[float, float]]) -> Tuple[float, float]:
        x, y, z = local
        return float(self._alpha(math.atan2(y, x))), self.start + z / self.length

    def project_points(self, points: ArrayLike, guesses: ArrayLike, extend: bool = False) -> np.ndarray:
        d = np.asarray(points, dtype=float) - self.frame.origin
        phi = np.arctan2(d @ self.frame.y_dir, d @ self.frame.x_dir)
        return np.column_stack([self._alpha(phi), self.start + (d @ self.frame.z_dir) / self.length])


def straight_blend(spline: Any, bounds: Domain, sense: int, trim: Any, tol: float = 1e-12
                   ) -> Optional[StraightBlend]:
    """A ``Geom_BSplineSurface`` that is one of our straight blends (the module
    docstring) as a :class:`StraightBlend` with the face's ``bounds``, ``sense`` and
    ``trim``; None for any other surface.  It must be degree 2 in u with three rational
    rows, not periodic in v, every row one pole moved along one direction in proportion
    to the v-knots' Greville abscissae with its weights unchanged, and its first
    section a circular arc whose middle weight is the cosine of half its angle, in the
    plane normal to that direction; all within ``tol`` of the poles' size."""
    from ..occt_geometry import greville, surface_poles  # numpy-only evaluators import no B-rep module at load

    if spline.UDegree() != 2 or spline.NbUPoles() != 3 or not spline.IsURational() or spline.IsVPeriodic() or \
            spline.UKnot(1) != 0.0 or spline.UKnot(spline.NbUKnots()) != 1.0:
        return None
    poles, weights = surface_poles(spline)
    size = max(1.0, float(np.abs(poles).max()))
    moves = poles - poles[:, :1]  # (3, m, 3)
    far = moves[0, -1]
    if float(np.linalg.norm(far)) <= tol * size:
        return None
    direction = far / np.linalg.norm(far)
    knots = np.repeat([spline.VKnot(i) for i in range(1, spline.NbVKnots() + 1)],
                      [spline.VMultiplicity(i) for i in range(1, spline.NbVKnots() + 1)])
    abscissae = greville(knots, spline.VDegree(), poles.shape[1])
    spread = abscissae - abscissae[0]
    if spread[-1] <= 0.0:
        return None
    length = float(np.linalg.norm(far)) / spread[-1]
    expected = spread[None, :, None] * (length * direction)[None, None, :]
    if float(np.abs(moves - expected).max()) > tol * size or float(np.abs(weights - weights[:, :1]).max()) > tol:
        return None
    p0, p1, p2 = poles[:, 0]
    towards = 0.5 * (p0 + p2) - p1  # from the end tangents' meeting towards the chord's middle
    if float(towards @ towards) <= (tol * size) ** 2:
        return None
    centre = p1 + towards * (float((p0 - p1) @ (p0 - p1)) / float(towards @ towards))
    radius = float(np.linalg.norm(p0 - centre))
    if radius <= tol * size:
        return None
    x = (p0 - centre) / radius
    across = (p2 - centre) - float((p2 - centre) @ x) * x
    if float(np.linalg.norm(across)) <= tol * size:
        return None
    y = across / np.linalg.norm(across)
    angle = math.atan2(float((p2 - centre) @ y), float((p2 - centre) @ x))
    if abs(float(np.linalg.norm(p2 - centre)) - radius) > tol * size or \
            abs(float(weights[1, 0]) - math.cos(0.5 * angle)) > 1e-12 or \
            max(abs(float((p0 - centre) @ direction)), abs(float((p2 - centre) @ direction))) > tol * size:
        return None
    return StraightBlend(Frame(centre, x, y, direction), radius, 0.5 * angle, length, float(abscissae[0]), bounds,
                         sense, trim)
