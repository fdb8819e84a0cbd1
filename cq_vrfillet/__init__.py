"""cq_vrfillet: variable-radius rolling-ball fillets for CadQuery and build123d.

The radius follows a geometric law r(θ) = c / (f(θ) + ε) of the angle θ between the
ball's two contact normals.  The numeric core (laws, spine march and trace, planar
solver) uses numpy and scipy only; OCCT enters through the surface evaluators of
B-rep faces and the front ends.
"""

from __future__ import annotations

import logging

from . import laws, planar, surfaces
from .errors import (BallFitError, BlendError, BudgetExceededError, CornerError, FitError, LawError, OverlapError,
                     ProjectionError, RefinementError, SelectionError, SpineError, StepFileError, StepTooSmallError,
                     SurfaceError, ThetaSingularityError, TopologyError, VRFilletError)
from .follow import MarchOptions
from .hdtrace import trace_spine_hd
from .laws import RadiusLaw
from .march import march_spine
from .spine import Spine, spine_system

try:  # the OCCT side: the fillet, its check and the CadQuery method
    from . import check
    from .cadquery_plugin import register as _register_cadquery, vrfillet_op
    from .fillet import vr_fillet
    from .records import export_step, import_step
except ImportError as _missing:  # pragma: no cover - without OCP/cadquery the numeric core still works
    logging.getLogger("cq_vrfillet").debug("OCCT front ends unavailable: %s", _missing)
else:
    _register_cadquery()

logging.getLogger("cq_vrfillet").addHandler(logging.NullHandler())

__version__ = "0.1.0"

__all__ = [
    "laws", "planar", "surfaces", "check", "vr_fillet", "vrfillet_op", "RadiusLaw", "Spine", "MarchOptions", "march_spine", "trace_spine_hd",
    "spine_system", "VRFilletError", "LawError", "SurfaceError", "ProjectionError", "SelectionError",
    "SpineError", "BallFitError", "OverlapError", "RefinementError", "StepTooSmallError", "ThetaSingularityError", "BudgetExceededError",
    "FitError", "BlendError", "TopologyError", "CornerError", "StepFileError", "export_step", "import_step",
]
