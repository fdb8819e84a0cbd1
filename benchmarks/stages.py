"""Where vr_fillet's time goes, case by case, beside OCCT's whole fillet of the same edges.

For each case of ``vs_occt.py`` with a constant law: the median milliseconds of the whole
call and of each of its stages over repeated runs in this one process, OCCT's fillet
(``BRepFilletAPI_MakeFillet``) timed alike, each stage's share of OCCT's time, and the
Python function calls one call of ours makes (``sys.setprofile`` on one more run).

The stages are the functions ``vr_fillet`` reaches, wrapped by timers while the timed
runs go (the names are looked up in their modules at run time, so wrapping them there
times every call; a stage that calls itself is counted once):

========== =================================================================================
spine      the march, or the straight, ring or cylinder spine (``fillet._march``,
           ``ring_spine``, ``cylinder_spine``)
fit        the 7-D fit of centre and linkage curves (``fit_spine``, ``straight_fit``,
           ``ring_curves``, ``cylinder_curves``)
surface    the blend surface, its OCCT B-spline and face (``build_blend_surface``,
           ``blend_geom_surface``, ``make_blend_face``)
pcurves    the linkage curves' pcurves on curved base faces (``with_linkage_pcurves``)
checks     the spine's checks before the sweep: ends, ball sides, ball fits, end faces
insertion  the blends put into the solid (``insert_blend_chain``, ``insert_mitred_blends``); of it:
valid      OCCT's checks where the solid changed (``topology.valid_where_changed``)
shares     the volume change's shares of the new faces (``topology._share``)
assembly   the shell and solid made of the faces (``topology._assembled``)
continuity the result's blends against their neighbours (``_check_blend_continuity``)
tolerance  the default tolerance's bounding box (``default_tolerance``)
other      the rest of the call: selection, chains, setups, inside points, bookkeeping
verify     (second table) valid + shares + continuity: the checks of the result that
           OCCT's fillet does not make, against its whole fillet
========== =================================================================================

Run: ``python benchmarks/stages.py [--repeats N] [--case SUBSTRING]`` (``make bench`` does).
Times are medians on a shared machine: read the ratios to OCCT's time in the same run.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Callable, Dict, List, Tuple

sys.path.insert(0, str(Path(__file__).resolve().parent))

import vs_occt  # noqa: E402
from cq_vrfillet import laws  # noqa: E402
from cq_vrfillet.fillet import vr_fillet  # noqa: E402
from vs_occt import StageTimers  # noqa: E402

#: (stage, module, function names): the top-level stages, whose sum with "other" is the call
STAGES: Tuple[Tuple[str, str, Tuple[str, ...]], ...] = (
    ("spine", "cq_vrfillet.fillet", ("_march", "ring_spine", "cylinder_spine")),
    ("fit", "cq_vrfillet.fillet", ("fit_spine", "straight_fit", "ring_curves", "cylinder_curves")),
    ("surface", "cq_vrfillet.fillet", ("build_blend_surface", "blend_geom_surface", "make_blend_face")),
    ("pcurves", "cq_vrfillet.fillet", ("with_linkage_pcurves",)),
    ("checks", "cq_vrfillet.fillet", ("_check_chain_ends", "_check_ball_sides", "_check_ball_fits",
                                      "_clears_end_faces")),
    ("insertion", "cq_vrfillet.fillet", ("insert_blend_chain", "insert_mitred_blends")),
    ("continuity", "cq_vrfillet.fillet", ("_check_blend_continuity",)),
    ("tolerance", "cq_vrfillet.fillet", ("default_tolerance",)),
)
#: stages inside the insertion, shown after it
INSERTION_PARTS: Tuple[Tuple[str, str, Tuple[str, ...]], ...] = (
    ("valid", "cq_vrfillet.topology", ("valid_where_changed",)),
    ("shares", "cq_vrfillet.topology", ("_share",)),
    ("assembly", "cq_vrfillet.topology", ("_assembled",)),
)


def python_calls(fn: Callable[[], object]) -> Tuple[int, int]:
    """(Python function calls, calls of C functions: numpy, OCP) made by one run of ``fn``."""
    counts = {"call": 0, "c_call": 0}

    def profile(frame, event, arg):
        if event in counts:
            counts[event] += 1

    sys.setprofile(profile)
    try:
        fn()
    finally:
        sys.setprofile(None)
    return counts["call"], counts["c_call"]


def profile_case(case: "vs_occt.Case", repeats: int) -> Dict[str, float]:
    """Median milliseconds of the call, OCCT's fillet and each stage, and the call counts."""
    solid, edges = case.prepare()
    law = laws.constant(case.radius)
    stages = STAGES + INSERTION_PARTS
    runs: List[Dict[str, float]] = []
    for _ in range(vs_occt.WARM_UP):
        vr_fillet(solid, edges, law)
    for _ in range(repeats):
        with StageTimers(stages) as timers:
            t0 = time.perf_counter()
            vr_fillet(solid, edges, law)
            total = time.perf_counter() - t0
        row = dict(timers.seconds)
        row["other"] = total - sum(row[stage] for stage, _, _ in STAGES)
        row["total"] = total
        runs.append(row)
    medians = {key: 1e3 * statistics.median(run[key] for run in runs) for key in runs[0]}
    t_occt, theirs = vs_occt.time_occt(lambda: vs_occt.occt_constant(solid, edges, case.radius), repeats)
    medians["occt"] = 1e3 * t_occt
    medians["py_calls"], medians["c_calls"] = python_calls(lambda: vr_fillet(solid, edges, law))
    return medians


#: the checks of the result that OCCT's fillet does not make: its validity where it
#: changed, the sign of its volume change, every blend's continuity
VERIFY = ("valid", "shares", "continuity")
COLUMNS = [stage for stage, _, _ in STAGES[:-3]] + ["insertion"] + [p for p, _, _ in INSERTION_PARTS] + \
    ["continuity", "tolerance", "other"]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="runs per median (default 5)")
    parser.add_argument("--case", action="append", help="only the cases whose names contain this (repeatable)")
    args = parser.parse_args(argv)
    cases = [c for c in vs_occt.CASES if not args.case or any(part in c.name for part in args.case)]
    start = time.perf_counter()
    print(f"vr_fillet(laws.constant(R)) by stage, medians of {args.repeats} after {vs_occt.WARM_UP} untimed, ms; "
          f"OCCT = BRepFilletAPI_MakeFillet(R), its whole fillet")
    print(f"{'case':24s} {'ours':>6s} {'OCCT':>6s} {'ratio':>6s} " + " ".join(f"{c[:9]:>9s}" for c in COLUMNS)
          + f" {'py calls':>9s} {'C calls':>8s}")
    profiles = []
    for case in cases:
        m = profile_case(case, args.repeats)
        profiles.append((case.name, m))
        print(f"{case.name:24s} {m['total']:6.1f} {m['occt']:6.2f} {m['total'] / m['occt']:6.1f} "
              + " ".join(f"{m[c]:9.2f}" for c in COLUMNS) + f" {m['py_calls']:9.0f} {m['c_calls']:8.0f}", flush=True)
    print("\neach stage against OCCT's whole fillet (stage ms / OCCT ms); 'verify': the result's checks together "
          "(valid + shares + continuity); and microseconds a call (Python and C)")
    print(f"{'case':24s} " + " ".join(f"{c[:9]:>9s}" for c in COLUMNS) + f" {'verify':>8s} {'µs/call':>8s}")
    for name, m in profiles:
        verify = sum(m[c] for c in VERIFY) / m["occt"]
        print(f"{name:24s} " + " ".join(f"{m[c] / m['occt']:9.2f}" for c in COLUMNS)
              + f" {verify:8.2f} {1e3 * m['total'] / (m['py_calls'] + m['c_calls']):8.2f}")
    print(f"\n(total {time.perf_counter() - start:.0f} s; medians on a shared machine: read the ratios)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
