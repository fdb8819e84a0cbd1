"""Exact planar solver for variable-radius circles (cyclographic maps).

Pure numpy/scipy: oriented points, rays and cycles (:mod:`.elements`), their
cyclographic images in 3-space (:mod:`.cyclographic`), every cycle tangent to three
elements (:mod:`.apollonius`), and every cycle tangent to four elements of two clusters
sliding along a shared line (:mod:`.clusters`). :func:`to_sketch` (:mod:`.sketch`)
imports CadQuery / build123d lazily.
"""

from __future__ import annotations

from cq_vrfillet.planar.apollonius import (
    ApolloniusFamily,
    ApolloniusResult,
    ApolloniusSolution,
    apollonius,
)
from cq_vrfillet.planar.clusters import (
    PAPER_DEGREE,
    TranslationalFamily,
    TranslationalResult,
    TranslationalSolution,
    case_name,
    merge_translational,
)
from cq_vrfillet.planar.cyclographic import (
    cone_plane,
    cone_value,
    cycle_point,
    cycle_tangent_to_rays,
    intersect_three_planes,
    intersect_two_planes,
    ray_plane,
    rotate_plane,
    translate_plane,
)
from cq_vrfillet.planar.elements import (
    Cycle,
    Element,
    Point,
    Ray,
    RigidMotion,
    as_cycle,
    tangency_residual,
)
from cq_vrfillet.planar.results import Degeneracy, DegeneracyKind
from cq_vrfillet.planar.sketch import solution_edges, to_sketch
from cq_vrfillet.planar.errors import (
    DegenerateConstructionError,
    ParallelRaysError,
    PlanarError,
    PlanarInputError,
)

__all__ = [
    "apollonius",
    "ApolloniusSolution",
    "ApolloniusFamily",
    "ApolloniusResult",
    "merge_translational",
    "TranslationalSolution",
    "TranslationalFamily",
    "TranslationalResult",
    "case_name",
    "PAPER_DEGREE",
    "Degeneracy",
    "DegeneracyKind",
    "to_sketch",
    "solution_edges",
    "Point",
    "Ray",
    "Cycle",
    "Element",
    "RigidMotion",
    "as_cycle",
    "tangency_residual",
    "cycle_point",
    "ray_plane",
    "cone_value",
    "cone_plane",
    "translate_plane",
    "rotate_plane",
    "intersect_three_planes",
    "intersect_two_planes",
    "cycle_tangent_to_rays",
    "PlanarError",
    "PlanarInputError",
    "DegenerateConstructionError",
    "ParallelRaysError",
]
