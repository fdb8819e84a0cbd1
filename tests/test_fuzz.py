"""Fixed-seed fuzz sample (issue 6): every case ends as a valid solid or a named error.

The cases come from ``tests/fuzz_cases.py`` (hypothesis, seed 0, no database, no
shrinking), 200 of them, run two at a time on the machine's cores.  A failure is saved
as a reproducer under ``tests/regressions/``.  A failure whose every signature is
that of an *open* reproducer (a known library bug, reported, not yet fixed) is counted
and printed as "known bug" but does not fail this test; any other failure does.
``make fuzz`` (``benchmarks/fuzz.py``) runs 2000+ cases with the same classification.
"""

from __future__ import annotations

import collections
import math
import multiprocessing
import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import fuzz_cases as fc  # noqa: E402

CI_CASES = 200
CI_SEED = 0


def _run(case):
    return fc.run_case(case)


def run_many(cases, workers=None):
    """Run cases in worker processes (each case in one process, timed there)."""
    workers = workers or min(2, os.cpu_count() or 1)
    if workers <= 1:
        return [_run(c) for c in cases]
    # spawn, never fork: a forked child of a process whose BLAS/OCCT threads hold locks can
    # deadlock (seen here: both workers asleep on a futex, the run hung)
    context = multiprocessing.get_context("spawn")
    with context.Pool(workers, maxtasksperchild=50) as pool:
        return pool.map(fc.run_case, cases, chunksize=1)


def summarise(outcomes, known):
    counts = collections.Counter()
    unknown = []
    for o in outcomes:
        if o.kind == "failure" and set(o.signatures) <= set(known):
            counts[f"known bug: {', '.join(o.signatures)}"] += 1
        else:
            counts[o.label] += 1
            if o.kind == "failure":
                unknown.append(o)
    return counts, unknown


def test_fixed_seed_fuzz_sample():
    cases = fc.sample_cases(CI_CASES, seed=CI_SEED)
    assert len(cases) >= CI_CASES
    outcomes = run_many(cases)
    counts, unknown = summarise(outcomes, fc.open_signatures())
    for o in unknown:
        print("reproducer written:", fc.save_reproducer(o))
    total = sum(o.seconds for o in outcomes)
    print(f"\nfuzz sample: {len(outcomes)} cases, {total:.0f} s of fillet calls, slowest "
          f"{max(o.seconds for o in outcomes):.1f} s")
    for label, n in sorted(counts.items()):
        print(f"  {n:4d}  {label}")
    # the calls that made a solid (valid, or valid but for a known input-change bug)
    made = sum(o.kind == "valid" or o.call == "valid" for o in outcomes)
    print(f"  ({made} calls made a valid solid)")
    assert made >= len(outcomes) // 5, "the sample must exercise real fillets, not only errors"
    assert not unknown, "\n".join(f"{o.label}: {o.message[:300]} case={o.case}" for o in unknown)


CORNER_CASES = 40


def test_fixed_seed_corner_sample_meets_occts_volumes():
    """40 cases of the corner families (a plate with a boss or a pocket, an L-block;
    some edges, every edge, or the three at one vertex): each a valid solid or a named
    error, as above.  Where OCCT's fillet of the same edges with the law's radius at 90°
    (every edge of these parts is at 90°) makes a valid solid, the volume of ours is
    within 1e-6 of the change of OCCT's (6.3e-8 at most measured on 400 such cases)."""
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet
    from cq_vrfillet.topology import volume

    cases = fc.sample_cases(CORNER_CASES, seed=CI_SEED, families=fc.CORNER_FAMILIES)
    outcomes = run_many(cases)
    counts, unknown = summarise(outcomes, fc.open_signatures())
    for o in unknown:
        print("reproducer written:", fc.save_reproducer(o))
    print("\ncorner sample:", dict(counts))
    assert not unknown, "\n".join(f"{o.label}: {o.message[:300]} case={o.case}" for o in unknown)
    compared = 0
    for o in outcomes:
        if o.kind != "valid":
            continue
        solid = fc.build_part(o.case)
        occt = BRepFilletAPI_MakeFillet(solid.wrapped)
        for edge in fc.select_edges(o.case, solid):
            occt.Add(float(fc.make_law(o.case["law"])(math.pi / 2)), edge.wrapped)
        occt.Build()
        if not occt.IsDone() or not BRepCheck_Analyzer(occt.Shape()).IsValid():
            continue
        compared += 1
        change = o.volume_after - o.volume_before
        assert abs(o.volume_after - volume(occt.Shape())) <= 1e-6 * abs(change), o.case
    assert compared >= CORNER_CASES // 4, "the sample must compare real fillets with OCCT's"


REPRODUCERS = sorted(fc.REGRESSIONS.glob("*.json"))


def test_regression_directory_replays_with_zero_files():
    """The replay test below is parametrised over the files; this one runs when there are none."""
    assert fc.REGRESSIONS.is_dir() or not REPRODUCERS


@pytest.mark.parametrize("path", REPRODUCERS, ids=[p.stem for p in REPRODUCERS])
def test_reproducer_replays(path):
    record = fc.load_reproducer(path)
    outcome = fc.run_case(record["case"])
    if outcome.kind == "failure" and record.get("status") == "open":
        pytest.xfail(f"open library bug ({path.name}): {outcome.label}: {outcome.message[:200]}")
    assert outcome.kind in ("valid", "named error"), f"{outcome.label}: {outcome.message}"
