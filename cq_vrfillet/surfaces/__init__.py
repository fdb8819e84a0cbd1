"""Surface evaluators: one Protocol, numpy closed forms and B-splines, OCCT faces.

``from_face`` (which imports OCP) is loaded on first use, so the numeric core can
use the numpy evaluators without OCCT.
"""

from __future__ import annotations

from typing import Any

from .analytic import Cone, Cylinder, Frame, Plane, Sphere, Torus
from .base import Projection, Surface, SurfaceBase, SurfaceDerivatives, TrimRegion, wrap_near
from .bspline import BSplineSurface, basis_derivatives, bezier_surface

__all__ = [
    "Surface", "SurfaceBase", "SurfaceDerivatives", "Projection", "TrimRegion", "Frame",
    "Plane", "Cylinder", "Cone", "Sphere", "Torus", "BSplineSurface", "bezier_surface",
    "basis_derivatives", "wrap_near", "from_face",
]


def from_face(face: Any, **kwargs: Any) -> SurfaceBase:
    """The evaluator of a cq.Face, build123d Face or TopoDS_Face (see :func:`.occt.from_face`)."""
    from .occt import from_face as _from_face

    return _from_face(face, **kwargs)
