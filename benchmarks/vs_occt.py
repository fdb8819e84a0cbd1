"""vr_fillet with a constant law against OCCT's BRepFilletAPI_MakeFillet on the same edges.

Per case: the median wall time of each over repeated runs in this one process, their
ratio, and the largest distance from our blend faces to OCCT's (OCCT's own surfaces
stray from the rolling-ball envelope on the curved cases: see docs/blending.md).
Then where our time goes: march + fit + blend surface (numeric) against the B-rep
work (split, section, sew, check), from a profile of one run.

Run: ``python benchmarks/vs_occt.py [--repeats N]``.  Issue 5 carries the target
(ratio ≤ 1); this is the measurement it starts from.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import cq_vrfillet as vr  # noqa: E402,F401
from cq_vrfillet import laws  # noqa: E402
from test_fillet import (_occt_blend_distance, box_edge, cylinder_on_plate_ring, l_block_inner_edge,  # noqa: E402
                         rib_toe, top_ring, two_cylinder_rings)

CASES = [
    ("box edge", box_edge, 1.0),
    ("cylinder top ring", top_ring, 1.0),
    ("concave L edge", l_block_inner_edge, 1.0),
    ("rib toe (concave)", rib_toe, 1.0),
    ("cylinder on 30° plate", cylinder_on_plate_ring, 1.0),
    ("two cylinders R3 ∪ R2", two_cylinder_rings, 0.5),
]

NUMERIC = ("march.py", "fit.py", "blend.py", "follow.py", "hdtrace.py", "spine.py")


def median_time(fn, repeats):
    times, result = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def numeric_share(make, radius) -> float:
    profile = cProfile.Profile()
    profile.enable()
    make().vrfillet(laws.constant(radius))
    profile.disable()
    stats = pstats.Stats(profile)
    total = sum(v[3] for k, v in stats.stats.items() if k[2] == "vr_fillet")
    numeric = sum(v[3] for k, v in stats.stats.items()
                  if k[0].endswith(NUMERIC) and k[2] in ("march_spine", "fit_spine", "build_blend_surface"))
    return numeric / total if total else float("nan")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    print(f"{'case':24s} {'ours s':>8s} {'OCCT s':>8s} {'ours/OCCT':>10s} {'numeric share':>14s} {'blend distance':>15s}")
    for name, make, radius in CASES:
        t_ours, ours = median_time(lambda: make().vrfillet(laws.constant(radius)).val(), args.repeats)
        t_occt, theirs = median_time(lambda: make().fillet(radius).val(), args.repeats)
        share = numeric_share(make, radius)
        print(f"{name:24s} {t_ours:8.3f} {t_occt:8.4f} {t_ours / t_occt:10.1f} {share:14.0%} "
              f"{_occt_blend_distance(ours, theirs):15.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
