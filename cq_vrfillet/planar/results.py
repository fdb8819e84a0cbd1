"""Degeneracy reports shared by the planar solvers."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

__all__ = ["DegeneracyKind", "Degeneracy"]


class DegeneracyKind(str, Enum):
    """What made one orientation of a problem degenerate (the paper's Sects. 3.1-3.3, 4)."""

    NO_REAL_SOLUTION = "no_real_solution"
    """The polynomial (or the line/cone intersection) has no real root."""
    UNDERCONSTRAINED = "underconstrained"
    """The planes coincide (rank <= 1): a two-parameter set, not enumerated."""
    ONE_PARAMETER_FAMILY = "one_parameter_family"
    """Three planes share a line lying on the cone (or the polynomial vanishes
    identically): returned as a family, with its parametrisation."""
    REPEATED_ROOT = "repeated_root"
    """A double root of the polynomial; its solutions (both, when they differ) are kept."""
    INTERSECTION_AT_INFINITY = "intersection_at_infinity"
    """A root whose planes meet only at infinity (Δ = 0): no finite cycle."""


@dataclass(frozen=True)
class Degeneracy:
    """One degenerate situation met while solving.

    Attributes:
        kind: what happened.
        signs: the orientation signs (+1 as given, -1 reversed) of the elements, in the
            caller's order, for which it happened.
        message: a sentence naming the case, the elements and the parameter value.
        d: the translation at which it happened, when there is one.
    """

    kind: DegeneracyKind
    signs: tuple[int, ...]
    message: str
    d: float | None = None
