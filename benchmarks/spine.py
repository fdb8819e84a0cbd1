"""R^3 march against R^9 trace, laid out like the paper's Tables 1 and 2.

For the cylinder (R 3) on a plate inclined by 30° (c = 1.0) and the pair of bicubic
Bézier patches (c = 3.0), per law: the median wall time of ``march_spine`` and of
``trace_spine_hd`` over repeated runs in this one process, their ratio, the samples,
and the mean refinement iterations per sample (geometric rounds for the march, Newton
iterations for the trace).  Times are medians on a shared machine: read the ratios.

Run: ``python benchmarks/spine.py [--repeats N]`` (``make bench`` does).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import cq_vrfillet as vr  # noqa: E402
from cq_vrfillet import laws, surfaces  # noqa: E402
from conftest import BEZIER_FLOOR, BEZIER_WALL, INCLINE, intersection_point  # noqa: E402

LAWS = [
    ("c θ", lambda c: laws.power(c, -1.0)),
    ("c", lambda c: laws.constant(c)),
    ("c/θ", lambda c: laws.arc_length(c)),
    ("c/tan(θ/2)", lambda c: laws.range_distance(c)),
    ("c/θ^1.4", lambda c: laws.power(c, 1.4)),
    ("c/θ^2", lambda c: laws.power(c, 2.0)),
]


def cases():
    plate = surfaces.Plane.through((0, 0, 0), (math.sin(INCLINE), 0, math.cos(INCLINE)), bounds=(-20, 20, -20, 20))
    cylinder = surfaces.Cylinder(surfaces.Frame.make((0, 0, -10), (0, 0, 1)), 3.0, bounds=(0, 2 * math.pi, 0, 30))
    yield "cylinder on 30° plate (Table 1, c = 1.0)", plate, cylinder, np.array([3.0, 0.0, -3.0 * math.tan(INCLINE)]), 1.0
    floor = surfaces.bezier_surface(BEZIER_FLOOR)
    wall = surfaces.bezier_surface(BEZIER_WALL)
    yield "two bicubic Bézier patches (Table 2, c = 3.0)", floor, wall, intersection_point(floor, wall, (1, 0, 0.5)), 3.0


def median_time(fn, repeats: int):
    times = []
    result = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    worst = math.inf
    for title, P, Q, start, c in cases():
        print(f"\n{title}")
        print(f"{'law':12s} {'R^3 march s':>12s} {'R^9 trace s':>12s} {'trace/march':>12s} "
              f"{'samples':>9s} {'march it.':>10s} {'trace it.':>10s}")
        for label, make in LAWS:
            law = make(c)
            t_march, march = median_time(lambda: vr.march_spine(P, Q, law, start), args.repeats)
            t_trace, trace = median_time(lambda: vr.trace_spine_hd(P, Q, law, start), args.repeats)
            ratio = t_trace / t_march
            worst = min(worst, ratio)
            print(f"{label:12s} {t_march:12.4f} {t_trace:12.4f} {ratio:12.2f} "
                  f"{len(march):4d}/{len(trace):<4d} {march.refinement_steps.mean():10.2f} "
                  f"{trace.refinement_steps.mean():10.2f}")
    print(f"\nsmallest trace/march ratio: {worst:.2f} (target: march at least 20x faster)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
