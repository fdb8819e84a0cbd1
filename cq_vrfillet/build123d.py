"""The build123d front end: ``vr_fillet(objects, law, ...)`` like build123d's ``fillet``.

In a ``BuildPart`` context it fillets the context's part and writes the result back;
in algebra mode it fillets the part the edges belong to and returns the new Part.
"""

from __future__ import annotations

from typing import Any, Iterable, Optional, Union

import build123d as bd

from .errors import SelectionError
from .fillet import vr_fillet as _core_vr_fillet
from .laws import RadiusLaw


def vr_fillet(objects: Union[bd.Edge, Iterable[bd.Edge]], law: RadiusLaw, kind: str = "spherical",
              tol: Optional[float] = None, **options: Any) -> bd.Part:
    """Variable-radius fillet of edges, in BuildPart or algebra mode.

    Example:
        >>> with bd.BuildPart() as p:  # doctest: +SKIP
        ...     bd.Box(20, 20, 5)
        ...     vr_fillet(p.edges().filter_by(bd.Axis.Z), laws.chord(2.0))
    """
    context = bd.Builder._get_context("vr_fillet")
    edges = list(objects) if not isinstance(objects, bd.Edge) else [objects]
    if not edges:
        raise SelectionError("vr_fillet: no edges given")
    if not all(isinstance(e, bd.Edge) for e in edges):
        raise SelectionError("vr_fillet takes only Edges")
    target = context._obj if context is not None else edges[0].topo_parent
    if target is None:
        raise SelectionError("vr_fillet: nothing to fillet (the edges belong to no part)")
    solid = bd.Solid(_core_vr_fillet(target, edges, law, kind=kind, tol=tol, **options))
    if context is not None:
        context._add_to_context(solid, mode=bd.Mode.REPLACE)
    return bd.Part(bd.Compound([solid]).wrapped)
