"""Drawing a planar solution as a CadQuery or build123d sketch (imports them lazily)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from cq_vrfillet.planar.elements import Element, Ray, as_cycle, check_element
from cq_vrfillet.planar.errors import PlanarInputError

__all__ = ["to_sketch", "solution_edges"]


def _segment(ray: Ray, near: tuple[float, float], half_length: float) -> tuple[tuple, tuple]:
    """The piece of ``ray`` of length ``2 half_length`` centred on the foot of ``near``."""
    distance = ray.signed_distance(*near)
    fx, fy = near[0] - distance * ray.a, near[1] - distance * ray.b
    ux, uy = ray.direction
    return (fx - half_length * ux, fy - half_length * uy), (fx + half_length * ux, fy + half_length * uy)


def solution_edges(
    solution: Any,
    elements: Sequence[Element],
    *,
    shared: Ray | None = None,
    moving: Sequence[bool] | None = None,
    ray_length: float | None = None,
) -> list[tuple[str, tuple]]:
    """Plain 2-D primitives of a solution: ``("line", (p, q))`` and ``("circle", (x, y, r))``.

    Args:
        solution: an object with ``.center`` and ``.radius`` (and ``.d`` for a
            translational solution).
        elements: the elements the circle touches, as the caller gave them.
        shared: the shared ray of a cluster merge (drawn too, and giving the slide
            direction).
        moving: which elements slide by ``solution.d`` along ``shared``.
        ray_length: length of the drawn pieces of rays; default four times the
            picture's size.

    Returns:
        The primitives, elements first (points as circles of radius 0), the solution last.
    """
    d = float(getattr(solution, "d", 0.0))
    moving = list(moving) if moving is not None else [False] * len(elements)
    ux, uy = shared.direction if shared is not None else (1.0, 0.0)
    placed = [
        check_element(e, f"element {k}").translated(d * ux, d * uy) if m else e
        for k, (e, m) in enumerate(zip(elements, moving))
    ]
    center = (float(solution.center[0]), float(solution.center[1]))
    size = abs(float(solution.radius))
    for e in placed:
        if not isinstance(e, Ray):
            c = as_cycle(e)
            size = max(size, math.hypot(c.x - center[0], c.y - center[1]) + abs(c.r))
    half = 0.5 * (ray_length if ray_length is not None else 4.0 * max(size, 1.0))
    out: list[tuple[str, tuple]] = []
    for e in ([shared] if shared is not None else []) + placed:
        if isinstance(e, Ray):
            out.append(("line", _segment(e, center, half)))
        else:
            c = as_cycle(e)
            out.append(("circle", (c.x, c.y, c.r)))
    out.append(("circle", (center[0], center[1], float(solution.radius))))
    return out


def to_sketch(
    solution: Any,
    shared: Ray | None = None,
    cluster1: Sequence[Element] = (),
    cluster2: Sequence[Element] = (),
    *,
    kind: str = "cadquery",
    ray_length: float | None = None,
) -> Any:
    """A sketch of a solution: both clusters' elements placed, and the tangent circle.

    Cluster 2 is drawn translated by ``solution.d`` along ``shared``. Rays become
    segments of ``ray_length`` centred near the circle; cycles become full circles;
    points (radius 0) are not drawn (a sketch holds no bare vertex). For an
    :func:`~cq_vrfillet.planar.apollonius` solution pass its three elements as
    ``cluster1`` and no ``shared``.

    Example:
        >>> sk = to_sketch(result.solutions[0], shared, cluster1, cluster2)

    Args:
        solution: a :class:`TranslationalSolution` or :class:`ApolloniusSolution`.
        shared: the shared ray (None for Apollonius).
        cluster1: the fixed cluster's elements.
        cluster2: the sliding cluster's elements.
        kind: ``"cadquery"`` for a ``cq.Sketch`` (edges, the circle tagged
            ``"solution"``), ``"build123d"`` for a ``build123d.Sketch`` of edges.
        ray_length: length of the drawn ray segments (model units).

    Returns:
        ``cq.Sketch`` or ``build123d.Sketch``.

    Raises:
        PlanarInputError: for an unknown ``kind``.
    """
    if kind not in ("cadquery", "build123d"):
        raise PlanarInputError(f"to_sketch: kind must be 'cadquery' or 'build123d', got {kind!r}")
    elements = list(cluster1) + list(cluster2)
    moving = [False] * len(cluster1) + [True] * len(cluster2)
    prims = solution_edges(solution, elements, shared=shared, moving=moving, ray_length=ray_length)
    last = len(prims) - 1
    if kind == "cadquery":
        import cadquery as cq

        sketch = cq.Sketch()
        for k, (what, data) in enumerate(prims):
            if what == "line":
                (x1, y1), (x2, y2) = data
                edge = cq.Edge.makeLine(cq.Vector(x1, y1, 0.0), cq.Vector(x2, y2, 0.0))
            elif data[2] == 0.0:
                continue
            else:
                edge = cq.Edge.makeCircle(abs(data[2]), cq.Vector(data[0], data[1], 0.0))
            sketch = sketch.edge(edge, tag="solution" if k == last else None)
        return sketch
    import build123d as bd

    edges = []
    for what, data in prims:
        if what == "line":
            edges.append(bd.Edge.make_line(data[0], data[1]))
        elif data[2] != 0.0:
            plane = bd.Plane(origin=(data[0], data[1], 0.0), z_dir=(0.0, 0.0, 1.0))
            edges.append(bd.Edge.make_circle(abs(data[2]), plane))
    return bd.Sketch(edges)
