"""Planar solver benchmark: cq_vrfillet.planar versus CadQuery's Sketch constraint solver.

Run: ``python benchmarks/planar.py [--instances N] [--seed S]``.

For every translational case, random instances (shared line = x-axis) are solved
(1) by :func:`merge_translational`, all solutions at once, and (2) by CadQuery's Sketch
constraint solver (``cadquery.occ_impl.sketch_solver.SketchConstraintSolver``, the
engine behind ``cq.Sketch.solve``) on the same four tangencies, once per orientation
class from the default start a user would draw: d = 0, the circle centred at the
centroid of the elements with radius the mean distance to them. The table gives, per
case, the median number of our solutions, our median time per problem, CadQuery's
median time per problem (all orientation classes, both circle directions), the ratio,
how many of our solutions CadQuery's solver reached, and how many of its solves converged.

Modelling in the CadQuery sketch (it has no point-on-line or equal-radius constraint):
the slide is a segment from a fixed point along +x whose end carries a fixed-length
horizontal segment A; cluster-2 elements are pinned to both ends of A by distances;
rays are segments of fixed orientation whose end is the contact point; cycles are arcs
of fixed radius whose end is the contact point; the unknown circle is a chain of four
arcs with a common centre, tangent-continuous, each starting at one contact with an
oriented tangency (``Coincident`` + ``Angle 0``). Started at one of our exact solutions,
this model stays there with zero cost (checked), so it encodes the same equations.
Pinning a cluster-2 element by two distances to the sliding segment is ambiguous up to
a reflection in the shared line: "converged" solves may have mirrored an element; they
are then not among our solutions and are not counted as found.
"""

from __future__ import annotations

import argparse
import itertools
import math
import statistics
import time

import numpy as np

from cq_vrfillet.planar import Cycle, Point, Ray, merge_translational

CASES = [("LL", "LL"), ("CL", "LL"), ("CL", "CL"), ("CC", "LL"), ("CC", "CL"), ("CC", "CC")]


def random_element(kind: str, rng: np.random.Generator):
    if kind == "L":
        t = rng.uniform(0.0, 2.0 * np.pi)
        return Ray(math.cos(t), math.sin(t), rng.normal(scale=3.0))
    return Cycle(*rng.normal(scale=3.0, size=2), rng.choice([-1, 1]) * rng.uniform(0.5, 2.5))


def cadquery_solve(elements, signs, start_center, start_radius, start_d=0.0, circle_sign=1):
    """One CadQuery constraint solve; returns (d, cx, cy, |r|, seconds) or None on failure."""
    from cadquery.occ_impl.sketch_solver import SketchConstraintSolver

    entities, geoms, cons = [], [], []

    def add(kind, dof):
        entities.append(tuple(float(v) for v in dof))
        geoms.append(kind)
        return len(entities) - 1

    cx, cy = start_center
    far = 50.0
    slide = add("LINE", (-1e4, 0.0, start_d, 0.0))  # its end slides along +x
    cons += [((slide, None), "FixedPoint", 0), ((slide, None), "Orientation", (1.0, 0.0))]
    anchor = add("LINE", (start_d, 0.0, start_d + 10.0, 0.0))
    cons += [((slide, anchor), "Coincident", None), ((anchor, None), "Orientation", (1.0, 0.0)),
             ((anchor, None), "Length", 10.0)]
    contacts = []
    for k, (e, s) in enumerate(zip(elements, signs)):
        e = e if s > 0 else e.reversed()
        moving = k >= 2
        if moving:
            e = e.translated(start_d)
        if isinstance(e, Ray):
            dist = e.signed_distance(cx, cy)
            fx, fy = cx - dist * e.a, cy - dist * e.b
            ux, uy = e.direction
            seg = add("LINE", (fx - far * ux, fy - far * uy, fx, fy))
            cons.append(((seg, None), "Orientation", (ux, uy)))
            if moving:
                p = (fx - far * ux - start_d, fy - far * uy)
                cons += [((anchor, seg), "Distance", (0.0, 0.0, math.hypot(p[0], p[1]))),
                         ((anchor, seg), "Distance", (1.0, 0.0, math.hypot(p[0] - 10.0, p[1])))]
            else:
                cons.append(((seg, None), "FixedPoint", 0))
            contacts.append(seg)
        else:
            c = e.as_cycle() if isinstance(e, Point) else e
            # cadquery arcs: angle from +y, clockwise for a positive span
            # Drawn ending where it would touch the start circle (on the line of centres).
            span = -math.copysign(math.pi, c.r or 1.0)
            signed_start = circle_sign * start_radius
            lever = c.r / (signed_start - c.r) if signed_start != c.r else 1.0
            px, py = c.x + lever * (c.x - cx), c.y + lever * (c.y - cy)
            end_angle = math.atan2(px - c.x, py - c.y) if (px, py) != (c.x, c.y) else 0.0
            arc = add("CIRCLE", (c.x, c.y, max(abs(c.r), 1e-6), end_angle - span, span))
            cons.append(((arc, None), "Radius", max(abs(c.r), 1e-6)))
            if moving:
                cons += [((anchor, arc), "Distance", (0.0, None, math.hypot(c.x - start_d, c.y))),
                         ((anchor, arc), "Distance", (1.0, None, math.hypot(c.x - start_d - 10.0, c.y)))]
            else:
                cons.append(((arc, None), "FixedPoint", None))
            contacts.append(arc)
    # The circle as drawn: four arcs, each starting where it faces its element.
    angles = []
    for k, e in enumerate(elements):
        e = e.translated(start_d) if k >= 2 else e
        if isinstance(e, Ray):
            dist = e.signed_distance(cx, cy)
            tx, ty = -dist * e.a, -dist * e.b
        else:
            tx, ty = e.x - cx, e.y - cy
        angles.append(math.atan2(tx, ty))
    pieces = []
    for k in range(4):
        if k < 3:
            gap = (angles[k + 1] - angles[k]) % (2 * math.pi) if circle_sign < 0 else -((angles[k] - angles[k + 1]) % (2 * math.pi))
            span = -gap if circle_sign < 0 else gap
            span = math.copysign(max(abs(span), 1e-3), -circle_sign)
        else:
            span = -0.3 * circle_sign
        pieces.append(add("CIRCLE", (cx, cy, start_radius, angles[k], span)))
    for k in range(4):
        cons += [((contacts[k], pieces[k]), "Coincident", None), ((contacts[k], pieces[k]), "Angle", 0.0)]
        if k < 3:
            cons += [((pieces[k], pieces[k + 1]), "Coincident", None),
                     ((pieces[k], pieces[k + 1]), "Distance", (None, None, 0.0))]
    start = time.perf_counter()
    try:
        res, status = SketchConstraintSolver(entities, cons, geoms).solve()
    except Exception:  # noqa: BLE001 - a failed numerical solve counts as "not found"
        return None, time.perf_counter() - start
    seconds = time.perf_counter() - start
    d = float(res[anchor][0])
    circle = res[pieces[0]]
    return (d, float(circle[0]), float(circle[1]), abs(float(circle[2])), float(status.get("cost", 0.0))), seconds


def orientation_classes():
    for rest in itertools.product((1, -1), repeat=3):
        yield (1, *rest)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--instances", type=int, default=3)
    parser.add_argument("--seed", type=int, default=2001)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    print(f"{'case':10s} {'ours: sols':>10s} {'ours ms':>9s} {'cq ms':>9s} {'cq/ours':>8s} {'cq found':>12s} {'cq converged':>13s}")
    for kinds in CASES:
        ours_t, cq_t, n_ours, n_found, n_conv = [], [], [], [], []
        for _ in range(args.instances):
            shared = Ray(0.0, 1.0, 0.0)
            c1 = [random_element(k, rng) for k in kinds[0]]
            c2 = [random_element(k, rng) for k in kinds[1]]
            start = time.perf_counter()
            repeats = 5
            for _ in range(repeats):
                result = merge_translational(shared, c1, c2)
            ours_t.append((time.perf_counter() - start) / repeats)
            n_ours.append(len(result.solutions))
            elements = c1 + c2
            anchors = [e.center if not isinstance(e, Ray) else e.foot for e in elements]
            centre = tuple(np.mean(anchors, axis=0))
            radius = float(np.mean([abs(e.signed_distance(*centre)) if isinstance(e, Ray) else
                                    math.hypot(e.x - centre[0], e.y - centre[1]) for e in elements])) or 1.0
            total, found, converged = 0.0, set(), 0
            for signs, circle_sign in itertools.product(orientation_classes(), (1, -1)):
                answer, seconds = cadquery_solve(elements, signs, centre, radius, 0.0, circle_sign)
                total += seconds
                if answer is None:
                    continue
                d, x, y, r, cost = answer
                converged += cost < 1e-10
                for k, sol in enumerate(result.solutions):
                    key = np.array([sol.d, *sol.center, abs(sol.radius)])
                    if np.max(np.abs(key - [d, x, y, r])) <= 1e-4 * (1 + np.max(np.abs(key))):
                        found.add(k)
            cq_t.append(total)
            n_found.append(len(found))
            n_conv.append(converged)
        med_ours, med_cq = statistics.median(ours_t), statistics.median(cq_t)
        print(f"L({kinds[0]},{kinds[1]}) {statistics.median(n_ours):10.1f} {1e3 * med_ours:9.2f} "
              f"{1e3 * med_cq:9.1f} {med_cq / med_ours:8.1f} {sum(n_found):5d} / {sum(n_ours):<5d} "
              f"{sum(n_conv):6d} / {16 * args.instances:<5d}")
    print("medians over instances. ours: all solutions of a problem, one call;")
    print("cq: one solve per orientation class (8) and circle direction (2), default start;")
    print("'cq found': our solutions matched (1e-4 relative) by some CadQuery solve;")
    print("'cq converged': CadQuery solves ending with zero cost (any root).")


if __name__ == "__main__":
    main()
