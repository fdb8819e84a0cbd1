"""Radius laws r(θ) = c / (f(θ) + ε) of the rolling ball (paper eqs. 1 and 12).

θ is the angle between the two contact normals of the ball, i.e. between S − M and
S − N (S the ball centre, M and N the contact points), in radians, 0 < θ < π.  A box
edge of 90° gives θ = π/2; faces meeting almost tangentially give θ → 0.

Every law is an immutable :class:`RadiusLaw`.  The named constructors give the
paper's geometric constraints (Sect. 3): each keeps one quantity of the ball's cross
section constant, whatever the angle between the faces.

Example:
    >>> from cq_vrfillet import laws
    >>> law = laws.arc_length(1.0, r_max=6.0)
    >>> round(float(law(1.0)), 6)
    0.857143
"""

from __future__ import annotations

import math
import re
from typing import Callable, Optional, Union

import numpy as np
from numpy.typing import ArrayLike

from .errors import LawError

__all__ = [
    "RadiusLaw",
    "constant",
    "arc_length",
    "circular_area",
    "area",
    "range_distance",
    "circular_distance",
    "power",
    "chord",
    "from_record",
]

ThetaFunction = Callable[[np.ndarray], np.ndarray]
Real = Union[float, np.ndarray]

# θ samples on which a law's f is validated: the open interval (0, π).
_VALIDATION_THETA = np.linspace(0.0, math.pi, 515)[1:-1]
# Step of the five-point central difference used when no derivative is given.
_DIFF_STEP = 1e-3


class RadiusLaw:
    """A radius law r(θ) = c / (f(θ) + ε).

    Args:
        c: the law's constant (a length, or a length times f's unit), c > 0.
        f: a non-negative function of θ on (0, π), vectorised over numpy arrays.
        df: the derivative f'(θ); when omitted a five-point central difference is used.
        eps: the regularisation ε ≥ 0 of the paper's eq. 12 (default 0).
        r_max: the largest radius the law may give; sets ε = c / r_max.
            Give at most one of ``eps`` and ``r_max``.
        name: a short description used in messages and reports.

    Raises:
        LawError: when c ≤ 0, ε < 0, r_max ≤ 0, both eps and r_max are given, or f is
            negative or non-finite somewhere on (0, π).
    """

    __slots__ = ("_c", "_f", "_df", "_eps", "_name", "_constant", "_record")

    def __init__(
        self,
        c: float,
        f: ThetaFunction,
        df: Optional[ThetaFunction] = None,
        eps: Optional[float] = None,
        r_max: Optional[float] = None,
        name: str = "custom",
    ) -> None:
        c = float(c)
        if not math.isfinite(c) or c <= 0.0:
            raise LawError(f"radius law {name}: the constant c must be finite and > 0, got {c!r}")
        if eps is not None and r_max is not None:
            raise LawError(f"radius law {name}: give eps or r_max, not both (eps={eps!r}, r_max={r_max!r})")
        if r_max is not None:
            r_max = float(r_max)
            if not math.isfinite(r_max) or r_max <= 0.0:
                raise LawError(f"radius law {name}: r_max must be finite and > 0, got {r_max!r}")
            eps = c / r_max
        eps = 0.0 if eps is None else float(eps)
        if not math.isfinite(eps) or eps < 0.0:
            raise LawError(f"radius law {name}: eps must be finite and >= 0, got {eps!r}")
        if not callable(f):
            raise LawError(f"radius law {name}: f must be callable, got {type(f).__name__}")
        if df is not None and not callable(df):
            raise LawError(f"radius law {name}: df must be callable, got {type(df).__name__}")
        with np.errstate(all="ignore"):
            values = np.asarray(f(_VALIDATION_THETA), dtype=float)
        if values.shape != _VALIDATION_THETA.shape:
            values = np.broadcast_to(values, _VALIDATION_THETA.shape)
        bad = ~np.isfinite(values) | (values < 0.0)
        if bad.any():
            where = float(_VALIDATION_THETA[np.argmax(bad)])
            raise LawError(
                f"radius law {name}: f must be finite and >= 0 on (0, pi); "
                f"f({where:.6g}) = {float(values[np.argmax(bad)])!r}"
            )
        # constant: f takes one value on (0, π), as sampled (and df, when given, is 0 there)
        constant = bool(np.all(values == values[0]))
        if constant and df is not None:
            with np.errstate(all="ignore"):
                slopes = np.asarray(df(_VALIDATION_THETA), dtype=float)
            constant = bool(np.all(slopes == 0.0))
        if eps > 0.0 and name.endswith(")") and "r_max" not in name:
            name = f"{name[:-1]}, r_max={c / eps:g})"  # say the regularisation in every message
        object.__setattr__(self, "_c", c)
        object.__setattr__(self, "_f", f)
        object.__setattr__(self, "_df", df)
        object.__setattr__(self, "_eps", eps)
        object.__setattr__(self, "_name", name)
        object.__setattr__(self, "_constant", constant)
        object.__setattr__(self, "_record", None)

    def __setattr__(self, key: str, value: object) -> None:
        raise AttributeError("RadiusLaw is immutable")

    # -- properties ---------------------------------------------------------------
    @property
    def c(self) -> float:
        """The law's constant c."""
        return self._c

    @property
    def eps(self) -> float:
        """The regularisation ε of eq. 12 (0 when none)."""
        return self._eps

    @property
    def r_max(self) -> float:
        """The largest radius the law gives, c / ε (inf when ε = 0)."""
        return self._c / self._eps if self._eps > 0.0 else math.inf

    @property
    def is_constant(self) -> bool:
        """Whether the radius does not depend on θ: f takes one value at the 513 angles of
        (0, π) it is validated on (and f' is 0 there when given), as ``constant(R)``'s.
        The march then steps along Sect. 5.1's constant-radius tangent, n_P × n_Q."""
        return self._constant

    @property
    def record(self) -> Optional[str]:
        """The law as text naming its constructor and exact parameters, e.g.
        ``arc_length(L=1.0, eps=0.16666666666666666)``, from which :func:`from_record`
        makes the same law again (the floats written as ``repr`` writes them); None for a
        law given by its own f (``RadiusLaw(c, f)``), which no text holds."""
        return self._record

    @property
    def name(self) -> str:
        """A short description of the law, e.g. ``arc_length(L=1)``."""
        return self._name

    # -- evaluation -----------------------------------------------------------------
    def f(self, theta: ArrayLike) -> Real:
        """The law's f(θ), θ in radians."""
        theta_arr = np.asarray(theta, dtype=float)
        value = np.asarray(self._f(theta_arr), dtype=float)
        value = np.broadcast_to(value, theta_arr.shape) if value.shape != theta_arr.shape else value
        return float(value) if value.ndim == 0 else value

    def df(self, theta: ArrayLike) -> Real:
        """The derivative f'(θ), analytic when given, else a five-point difference."""
        theta_arr = np.asarray(theta, dtype=float)
        if self._df is not None:
            value = np.asarray(self._df(theta_arr), dtype=float)
            value = np.broadcast_to(value, theta_arr.shape) if value.shape != theta_arr.shape else value
        else:
            h = _DIFF_STEP * np.minimum(1.0, np.minimum(theta_arr, math.pi - theta_arr) * 0.5 + 1e-12)
            f = self._f
            value = (
                -np.asarray(f(theta_arr + 2 * h), dtype=float)
                + 8 * np.asarray(f(theta_arr + h), dtype=float)
                - 8 * np.asarray(f(theta_arr - h), dtype=float)
                + np.asarray(f(theta_arr - 2 * h), dtype=float)
            ) / (12 * h)
        return float(value) if value.ndim == 0 else value

    def __call__(self, theta: ArrayLike) -> Real:
        """The radius r(θ) = c / (f(θ) + ε); inf where f(θ) + ε = 0."""
        if type(theta) is float:  # the march's one angle at a time: no array machinery (a third of the cost)
            denom = self.f(theta) + self._eps
            return self._c / denom if denom > 0.0 else math.inf
        denom = np.asarray(self.f(theta)) + self._eps
        with np.errstate(divide="ignore", invalid="ignore"):
            radius = np.where(denom > 0.0, self._c / denom, math.inf)
        return float(radius) if radius.ndim == 0 else radius

    def dr(self, theta: ArrayLike) -> Real:
        """dr/dθ = −c f'(θ) / (f(θ) + ε)²."""
        with np.errstate(divide="ignore", invalid="ignore"):
            denom = np.asarray(self.f(theta)) + self._eps
            value = -self._c * np.asarray(self.df(theta)) / (denom * denom)
        return float(value) if np.ndim(value) == 0 else value

    def __repr__(self) -> str:
        extra = f", eps={self._eps:.6g}" if self._eps > 0.0 else ""
        return f"RadiusLaw({self._name}{extra})"


# -- the paper's constraints (Sect. 3) --------------------------------------------------
def _positive(value: float, what: str, law: str) -> float:
    value = float(value)
    if not math.isfinite(value) or value <= 0.0:
        raise LawError(f"radius law {law}: {what} must be finite and > 0, got {value!r}")
    return value


def constant(R: float, *, eps: Optional[float] = None, r_max: Optional[float] = None) -> RadiusLaw:
    """Constant radius, r = R."""
    R = _positive(R, "R", "constant")
    law = RadiusLaw(R, lambda th: np.ones_like(th), lambda th: np.zeros_like(th), eps, r_max, f"constant(R={R:g})")
    return _recorded(law, "constant", R=R)


def arc_length(L: float, *, eps: Optional[float] = None, r_max: Optional[float] = None) -> RadiusLaw:
    """Constant arc length L of the cross-section arc from M to N: r = L / θ."""
    L = _positive(L, "L", "arc_length")
    law = RadiusLaw(L, lambda th: th, lambda th: np.ones_like(th), eps, r_max, f"arc_length(L={L:g})")
    return _recorded(law, "arc_length", L=L)


def circular_area(A: float, *, eps: Optional[float] = None, r_max: Optional[float] = None) -> RadiusLaw:
    """Constant area A of the circular sector M S N: r = sqrt(2 A / θ)."""
    A = _positive(A, "A", "circular_area")
    law = RadiusLaw(
        math.sqrt(2.0 * A), np.sqrt, lambda th: 0.5 / np.sqrt(th), eps, r_max, f"circular_area(A={A:g})"
    )
    return _recorded(law, "circular_area", A=A)


def area(A: float, *, eps: Optional[float] = None, r_max: Optional[float] = None) -> RadiusLaw:
    """Constant area A between the two tangent lines and the arc: r = sqrt(A / (tan(θ/2) − θ/2))."""
    A = _positive(A, "A", "area")

    def f(th: np.ndarray) -> np.ndarray:
        return np.sqrt(np.maximum(np.tan(0.5 * th) - 0.5 * th, 0.0))

    def df(th: np.ndarray) -> np.ndarray:
        g = np.tan(0.5 * th) - 0.5 * th
        dg = 0.5 / np.cos(0.5 * th) ** 2 - 0.5
        return dg / (2.0 * np.sqrt(g))

    law = RadiusLaw(math.sqrt(A), f, df, eps, r_max, f"area(A={A:g})")
    return _recorded(law, "area", A=A)


def range_distance(D: float, *, eps: Optional[float] = None, r_max: Optional[float] = None) -> RadiusLaw:
    """Constant distance D from the tangent lines' intersection O to a contact point: r = D / tan(θ/2)."""
    D = _positive(D, "D", "range_distance")
    law = RadiusLaw(
        D, lambda th: np.tan(0.5 * th), lambda th: 0.5 / np.cos(0.5 * th) ** 2, eps, r_max,
        f"range_distance(D={D:g})",
    )
    return _recorded(law, "range_distance", D=D)


def circular_distance(Dc: float, *, eps: Optional[float] = None, r_max: Optional[float] = None) -> RadiusLaw:
    """Constant distance Dc from O to the ball centre S: r = Dc cos(θ/2)."""
    Dc = _positive(Dc, "Dc", "circular_distance")
    law = RadiusLaw(
        Dc, lambda th: 1.0 / np.cos(0.5 * th), lambda th: 0.5 * np.sin(0.5 * th) / np.cos(0.5 * th) ** 2,
        eps, r_max, f"circular_distance(Dc={Dc:g})",
    )
    return _recorded(law, "circular_distance", Dc=Dc)


def power(c: float, p: float, *, eps: Optional[float] = None, r_max: Optional[float] = None) -> RadiusLaw:
    """The paper's family r = c / θ^p for any real p (p = 0 constant, p = 1 arc length, p = −1 r = c θ)."""
    c = _positive(c, "c", "power")
    p = float(p)
    if not math.isfinite(p):
        raise LawError(f"radius law power: the exponent p must be finite, got {p!r}")
    law = RadiusLaw(
        c, lambda th: th ** p, lambda th: p * th ** (p - 1.0), eps, r_max, f"power(c={c:g}, p={p:g})"
    )
    return _recorded(law, "power", c=c, p=p)


def chord(W: float, *, eps: Optional[float] = None, r_max: Optional[float] = None) -> RadiusLaw:
    """Constant distance W between the two contact points (constant width): r = W / (2 sin(θ/2))."""
    W = _positive(W, "W", "chord")
    law = RadiusLaw(
        W, lambda th: 2.0 * np.sin(0.5 * th), lambda th: np.cos(0.5 * th), eps, r_max, f"chord(W={W:g})"
    )
    return _recorded(law, "chord", W=W)


# -- records: a law as text, and back (a STEP file's blend faces carry theirs) ---------
def _recorded(law: RadiusLaw, constructor: str, **params: float) -> RadiusLaw:
    """``law`` with its :attr:`RadiusLaw.record`: the constructor's name and parameters."""
    values = [f"{key}={float(value)!r}" for key, value in params.items()]
    if law.eps > 0.0:
        values.append(f"eps={law.eps!r}")
    object.__setattr__(law, "_record", f"{constructor}({', '.join(values)})")
    return law


#: the named constructors a record may name, and their parameters in order
_CONSTRUCTORS = {
    "constant": (constant, ("R",)),
    "arc_length": (arc_length, ("L",)),
    "circular_area": (circular_area, ("A",)),
    "area": (area, ("A",)),
    "range_distance": (range_distance, ("D",)),
    "circular_distance": (circular_distance, ("Dc",)),
    "power": (power, ("c", "p")),
    "chord": (chord, ("W",)),
}
_RECORD = re.compile(r"(\w+)\((.*)\)")


def from_record(text: str) -> RadiusLaw:
    """The law a :attr:`RadiusLaw.record` names, e.g. ``from_record("chord(W=1.5)")``.

    Raises:
        LawError: when ``text`` names no constructor of this module, its parameters are
            not that constructor's (and an optional ``eps``), or a value is no number
            the constructor takes.
    """
    found = _RECORD.fullmatch(text.strip()) if isinstance(text, str) else None
    if found is None or found.group(1) not in _CONSTRUCTORS:
        raise LawError(f"not a radius law record: {text!r} (expected e.g. 'arc_length(L=1.0)', one of "
                       f"{', '.join(_CONSTRUCTORS)})")
    make, names = _CONSTRUCTORS[found.group(1)]
    pairs = [item.split("=", 1) for item in found.group(2).split(",") if item.strip()]
    keys = [pair[0].strip() for pair in pairs]
    if any(len(pair) != 2 for pair in pairs) or keys not in (list(names), list(names) + ["eps"]):
        raise LawError(f"not a radius law record: {text!r} ({found.group(1)} takes "
                       f"{', '.join(f'{n}=' for n in names)} and optionally eps=)")
    try:
        values = [float(pair[1]) for pair in pairs]
    except ValueError:
        raise LawError(f"not a radius law record: {text!r} (a value is no number)") from None
    eps = values[len(names)] if len(values) > len(names) else None
    return make(*values[:len(names)], eps=eps)
