"""How the numeric stages scale: march + fit + blend surface against spine length and tolerance.

Two parts, each at three sizes that lengthen the filleted edge while its curvature
and the radius stay the same (so the spine gets longer and nothing else changes):

- box edge: a box 40·k × 6 × 4 filleted along its long top edge (two planes, a
  straight spine), k = 1, 2, 4;
- sector arc: a disc sector of radius 40 and height 4 whose top arc edge (top plane
  against the cylinder) spans 40°·k (a circular spine of fixed curvature).

The smallest size is long enough (about 70 radii) for the per-length work to outweigh
the fixed cost of a call; ``--sizes`` gives other multiples.

The law is ``laws.arc_length(1.0)`` (θ = 90° on both, so r = 2/π).  The stages are called
as ``vr_fillet`` calls them (``edge_surfaces``, ``march_spine`` with a run-past margin of
the radius at the edge's middle, ``fit_spine``, ``build_blend_surface``), but with the
tolerance given here passed straight to the fit and the surface.  Per size: the median
seconds of each stage over repeated runs in this one process, the spine's samples and
length, the fit's control points and the blend surface's cross sections (poles along the
spine).  Then the exponent of time against spine length from a log-log least-squares line
through the three sizes (the target is linear scaling: exponent ≤ 1.1), and a
tolerance series (1e-5, 1e-6, 1e-7) at the middle size.

Run: ``python benchmarks/scaling.py [--repeats N] [--quick]`` (``make bench`` does).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from dataclasses import dataclass
from typing import Callable, Dict, List, Sequence, Tuple

import cadquery as cq
import numpy as np
from OCP.TopoDS import TopoDS_Edge, TopoDS_Shape

from cq_vrfillet import laws
from cq_vrfillet.blend import build_blend_surface
from cq_vrfillet.edges import edge_surfaces
from cq_vrfillet.fit import fit_spine
from cq_vrfillet.laws import RadiusLaw
from cq_vrfillet.march import march_spine
from cq_vrfillet.vec import angle_between

LAW = laws.arc_length(1.0)
LENGTH_TOL = 1e-7
TOLERANCES = (1e-5, 1e-6, 1e-7)
TARGET_EXPONENT = 1.1
STAGES = ("march", "fit", "surface")

Prepared = Tuple[TopoDS_Shape, TopoDS_Edge]


def box_edge(scale: float) -> Prepared:
    """A box 40·scale long in x; its top edge along x at y = 3."""
    part = cq.Workplane().box(40.0 * scale, 6.0, 4.0)
    return part.val().wrapped, part.edges(">Z and >Y").val().wrapped


def sector_arc(scale: float, radius: float = 40.0, height: float = 4.0) -> Prepared:
    """A disc sector of ``radius`` spanning 40°·scale; its top arc edge."""
    angle = math.radians(40.0 * scale)
    half = (radius * math.cos(angle / 2), radius * math.sin(angle / 2))
    end = (radius * math.cos(angle), radius * math.sin(angle))
    part = cq.Workplane().moveTo(0, 0).lineTo(radius, 0).threePointArc(half, end).close().extrude(height)
    return part.val().wrapped, part.edges("%CIRCLE").edges(">Z").val().wrapped


PARTS: Dict[str, Callable[[float], Prepared]] = {"box edge": box_edge, "sector arc": sector_arc}
SIZES = (1.0, 2.0, 4.0)


@dataclass(frozen=True)
class Run:
    """The medians of one size or tolerance, and what the stages made."""

    seconds: Dict[str, float]
    total: float
    samples: int
    spine_length: float
    control_points: int
    sections: int
    fit_error: float


def run_stages(solid: TopoDS_Shape, edge: TopoDS_Edge, law: RadiusLaw, tol: float, repeats: int) -> Run:
    setup = edge_surfaces(solid, edge)
    n_p = setup.P.normal(setup.P.project(setup.point).uv)
    n_q = setup.Q.normal(setup.Q.project(setup.point).uv)
    margin = float(law(angle_between(n_p, n_q)))
    times: Dict[str, List[float]] = {stage: [] for stage in STAGES}
    totals = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        spine = march_spine(setup.P, setup.Q, law, edge, margin=margin)
        t1 = time.perf_counter()
        fit = fit_spine(setup.P, setup.Q, law, spine, tol=tol)
        t2 = time.perf_counter()
        surface = build_blend_surface(setup.P, setup.Q, fit, spine.closed, tol=tol)
        t3 = time.perf_counter()
        for stage, seconds in zip(STAGES, (t1 - t0, t2 - t1, t3 - t2)):
            times[stage].append(seconds)
        totals.append(t3 - t0)
    return Run({s: statistics.median(v) for s, v in times.items()}, statistics.median(totals), len(spine),
               spine.length(), fit.control_point_count, surface.poles.shape[1], fit.error)


def exponent(lengths: Sequence[float], seconds: Sequence[float]) -> float:
    """The slope of the least-squares line through (log length, log seconds)."""
    return float(np.polyfit(np.log(lengths), np.log(seconds), 1)[0])


def length_series(repeats: int, sizes: Sequence[float]) -> bool:
    print(f"spine length series: law {LAW.name}, tol {LENGTH_TOL:g}, medians of {repeats}")
    print(f"{'part':11s} {'size':>5s} {'spine len':>9s} {'samples':>8s} {'ctrl pts':>8s} {'sections':>8s} "
          f"{'march s':>8s} {'fit s':>8s} {'surface s':>9s} {'total s':>8s}")
    fits: Dict[str, Dict[str, float]] = {}
    for name, build in PARTS.items():
        runs = []
        for size in sizes:
            solid, edge = build(size)
            run = run_stages(solid, edge, LAW, LENGTH_TOL, repeats)
            runs.append(run)
            print(f"{name:11s} {size:4g}x {run.spine_length:9.2f} {run.samples:8d} {run.control_points:8d} "
                  f"{run.sections:8d} {run.seconds['march']:8.4f} {run.seconds['fit']:8.4f} "
                  f"{run.seconds['surface']:9.4f} {run.total:8.4f}", flush=True)
        lengths = [r.spine_length for r in runs]
        fits[name] = {stage: exponent(lengths, [r.seconds[stage] for r in runs]) for stage in STAGES}
        fits[name]["total"] = exponent(lengths, [r.total for r in runs])
        fits[name]["samples"] = exponent(lengths, [r.samples for r in runs])
        fits[name]["ctrl pts"] = exponent(lengths, [r.control_points for r in runs])
    print(f"\nexponent of time against spine length (log-log least squares; target ≤ {TARGET_EXPONENT})")
    print(f"{'part':11s} {'march':>7s} {'fit':>7s} {'surface':>7s} {'total':>7s} {'samples':>8s} {'ctrl pts':>8s}  "
          f"target")
    all_met = True
    for name, fit in fits.items():
        met = all(fit[k] <= TARGET_EXPONENT for k in STAGES + ("total",))
        all_met &= met
        worst = max(STAGES + ("total",), key=lambda k: fit[k])
        print(f"{name:11s} {fit['march']:7.2f} {fit['fit']:7.2f} {fit['surface']:7.2f} {fit['total']:7.2f} "
              f"{fit['samples']:8.2f} {fit['ctrl pts']:8.2f}  "
              f"{'met' if met else f'NOT met ({worst} {fit[worst]:.2f})'}")
    return all_met


def tolerance_series(repeats: int, size: float) -> None:
    print(f"\ntolerance series at size {size:g}x: law {LAW.name}, medians of {repeats}")
    print(f"{'part':11s} {'tol':>7s} {'samples':>8s} {'ctrl pts':>8s} {'sections':>8s} {'fit error':>9s} "
          f"{'march s':>8s} {'fit s':>8s} {'surface s':>9s} {'total s':>8s}")
    for name, build in PARTS.items():
        solid, edge = build(size)
        for tol in TOLERANCES:
            run = run_stages(solid, edge, LAW, tol, repeats)
            print(f"{name:11s} {tol:7.0e} {run.samples:8d} {run.control_points:8d} {run.sections:8d} "
                  f"{run.fit_error:9.1e} {run.seconds['march']:8.4f} {run.seconds['fit']:8.4f} "
                  f"{run.seconds['surface']:9.4f} {run.total:8.4f}", flush=True)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9, help="runs per median (default 9)")
    parser.add_argument("--quick", action="store_true", help="one run per median")
    parser.add_argument("--sizes", type=float, nargs="+", default=list(SIZES),
                        help="multiples of the base length (default 1 2 4; the sector's angle must stay below 9)")
    args = parser.parse_args(argv)
    repeats = 1 if args.quick else args.repeats
    start = time.perf_counter()
    met = length_series(repeats, args.sizes)
    tolerance_series(repeats, args.sizes[len(args.sizes) // 2])
    print(f"\nlinear scaling (exponent ≤ {TARGET_EXPONENT}) {'met' if met else 'NOT met'}; "
          f"total {time.perf_counter() - start:.0f} s; medians on a shared machine")
    return 0


if __name__ == "__main__":
    sys.exit(main())
