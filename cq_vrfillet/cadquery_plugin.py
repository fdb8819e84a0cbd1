"""``Workplane.vrfillet``: the CadQuery front end, registered once on import.

Follows CadQuery's plugin convention: a function taking the workplane first,
attached with ``cq.Workplane.vrfillet = vrfillet``, acting on the edges on the stack
and returning ``self.newObject([...])`` as ``Workplane.fillet`` does.
"""

from __future__ import annotations

from typing import Any, Callable, Optional

import cadquery as cq

from .errors import SelectionError
from .fillet import vr_fillet
from .laws import RadiusLaw


def vrfillet(self: cq.Workplane, law: RadiusLaw, kind: str = "spherical", tol: Optional[float] = None,
             **options: Any) -> cq.Workplane:
    """Variable-radius fillet of the selected edges of the solid on the stack.

    Args:
        law: the radius law, e.g. ``cq_vrfillet.laws.arc_length(1.0)``.
        kind: "spherical" or "circular".
        tol: the blend's fitting tolerance (model units); default
            :func:`cq_vrfillet.fillet.default_tolerance` of the solid.
        **options: passed to :func:`cq_vrfillet.fillet.vr_fillet`.

    Returns:
        A new workplane holding the filleted solid.

    Raises:
        SelectionError: when no edges are selected.

    Example:
        >>> part = cq.Workplane().box(20, 20, 5).edges("|Z").vrfillet(laws.chord(2.0))  # doctest: +SKIP
    """
    edges = [obj for obj in self.objects if isinstance(obj, cq.Edge)]
    if not edges:
        raise SelectionError("vrfillet: no edges selected; select some first, e.g. .edges('|Z').vrfillet(law)")
    solid = self.findSolid()
    result = vr_fillet(solid, edges, law, kind=kind, tol=tol, **options)
    return self.newObject([cq.Shape.cast(result)])


def vrfillet_op(law: RadiusLaw, kind: str = "spherical", tol: Optional[float] = None, **options: Any) -> Callable[[cq.Workplane], cq.Workplane]:
    """The functional form for ``Workplane.invoke``: ``wp.edges("|Z").invoke(vrfillet_op(law))``."""

    def apply(workplane: cq.Workplane) -> cq.Workplane:
        return vrfillet(workplane, law, kind=kind, tol=tol, **options)

    return apply


def register() -> None:
    """Attach ``vrfillet`` to ``cq.Workplane`` (idempotent)."""
    cq.Workplane.vrfillet = vrfillet
