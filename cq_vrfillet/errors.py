"""The exception tree of cq_vrfillet: every failure is a :class:`VRFilletError`."""

from __future__ import annotations

from typing import Any, Tuple


class VRFilletError(Exception):
    """Base class of every error raised by cq_vrfillet."""


class LawError(VRFilletError, ValueError):
    """A radius law was given invalid parameters or produced an invalid value."""


class SurfaceError(VRFilletError, ValueError):
    """A surface evaluator was built from invalid data, or could not be evaluated."""


class ProjectionError(SurfaceError):
    """The closest-point projection onto a surface did not converge."""


class SelectionError(VRFilletError, ValueError):
    """The edges or faces given do not make a valid blending configuration."""


class SpineError(VRFilletError):
    """The spine could not be traced.

    Attributes:
        partial: the part of the spine traced before the failure (a ``Spine``), or None.
    """

    def __init__(self, message: str, partial: Any = None) -> None:
        super().__init__(message)
        self.partial = partial


class RefinementError(SpineError):
    """A predicted spine point could not be refined onto the spine (Sect. 5.2)."""


class StepTooSmallError(SpineError):
    """The march halved its step below the floor without a successful refinement."""


class ThetaSingularityError(SpineError):
    """θ approached a value where the law has no finite radius (f(θ) → 0 without ε)."""


class BudgetExceededError(SpineError):
    """A loop ran out of its budget (samples or iterations)."""


class FitError(VRFilletError):
    """The spine and linkage curves could not be fitted within the tolerance (Sect. 6.2).

    Attributes:
        achieved_error: the smallest worst-case error reached, model units.
        control_points: the number of control points of that best attempt.
    """

    def __init__(self, message: str, achieved_error: float = float("nan"), control_points: int = 0) -> None:
        super().__init__(message)
        self.achieved_error = achieved_error
        self.control_points = control_points


class BallFitError(SpineError):
    """The ball does not fit: a contact point leaves its face before the edge ends."""


class OverlapError(BallFitError):
    """Two fillets of one call would overlap: a face between their edges is narrower
    than the two together (each blend reaches into the strip the other removes).

    Attributes:
        blends: the positions, among the call's blends inserted together, of the two.
    """

    def __init__(self, message: str, blends: Tuple[int, int] = (-1, -1)) -> None:
        super().__init__(message)
        self.blends = blends


class BlendError(VRFilletError):
    """The blend surface could not be built within its tolerance or budget."""


class TopologyError(VRFilletError):
    """The blend could not be put into the solid (splitting, sewing or validity failed)."""


class StepFileError(VRFilletError):
    """A STEP file could not be written or read, or names a blend face's law that is none."""


class CornerError(VRFilletError):
    """The edge ends at a vertex where a corner patch would be needed (not supported yet)."""


def raised_by_occt(exc: BaseException) -> bool:
    """Whether an exception is OCCT's own (``Standard_Failure`` and kin, as OCP raises them),
    as opposed to a defect of ours that must not be taken for one."""
    return type(exc).__module__.startswith("OCP")
