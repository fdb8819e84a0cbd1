"""Errors raised by the planar solver, all under :class:`~cq_vrfillet.errors.VRFilletError`."""

from __future__ import annotations

from cq_vrfillet.errors import VRFilletError


class PlanarError(VRFilletError):
    """Base class of the errors of :mod:`cq_vrfillet.planar`."""


class PlanarInputError(PlanarError, ValueError):
    """An element or a cluster was given invalid data (which one is named in the message)."""


class DegenerateConstructionError(PlanarError, ArithmeticError):
    """A construction has no unique answer for the data given (the message names the case)."""


class ParallelRaysError(DegenerateConstructionError):
    """Two rays are parallel, so no single cycle of a given radius touches both."""
