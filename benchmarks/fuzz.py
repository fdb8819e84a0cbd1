"""Large fuzz run of vr_fillet (issue 6): ``make fuzz`` or ``python benchmarks/fuzz.py -n 2000``.

Draws N cases from ``tests/fuzz_cases.py`` (hypothesis, fixed seed), runs them in worker
processes (each case timed in its worker; > 60 s is a hang), and prints the counts by
outcome, one example message of every named error, and the failures.  A failure whose
signatures are not those of an open reproducer is written to ``tests/regressions/``, one
file per new signature; ``--json FILE`` keeps every outcome.  Exit status 1 when any
failure was seen (known or not).
"""

from __future__ import annotations

import argparse
import collections
import json
import multiprocessing
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import fuzz_cases as fc  # noqa: E402


def _run(case):
    return fc.run_case(case)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-n", "--cases", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("-j", "--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--json", help="write every outcome to this file")
    parser.add_argument("--families", choices=("default", "tangent", "corner"), default="default",
                        help="the parts drawn: the default families, those with tangent chains across "
                             "faces (rounded boxes, slots), or those with corners of convex and concave "
                             "edges (bosses, pockets, steps)")
    args = parser.parse_args(argv)

    start = time.time()
    families = {"default": fc.FAMILIES, "tangent": fc.TANGENT_FAMILIES, "corner": fc.CORNER_FAMILIES}[args.families]
    cases = fc.sample_cases(args.cases, seed=args.seed, families=families)
    print(f"{len(cases)} cases drawn (seed {args.seed}) in {time.time() - start:.1f} s; "
          f"{args.workers} worker(s)", flush=True)
    known = fc.open_signatures()
    outcomes = []
    # spawn, never fork: a forked child of a process whose BLAS/OCCT threads hold locks can
    # deadlock (seen here: both workers asleep on a futex, the run hung)
    context = multiprocessing.get_context("spawn")
    with context.Pool(args.workers, maxtasksperchild=50) as pool:
        for k, outcome in enumerate(pool.imap_unordered(fc.run_case, cases, chunksize=1), 1):
            outcomes.append(outcome)
            if k % 100 == 0:
                print(f"  {k}/{len(cases)} cases, {time.time() - start:.0f} s", flush=True)

    counts = collections.Counter(o.label for o in outcomes)
    examples = {}
    failures = [o for o in outcomes if o.kind == "failure"]
    for o in outcomes:
        if o.kind == "named error":
            examples.setdefault(o.detail, o.message)
    written, new_signatures = [], set()
    for o in failures:
        fresh = set(o.signatures) - set(known) - new_signatures
        if fresh:
            new_signatures |= fresh
            written.append(fc.save_reproducer(o))
    by_signature = collections.Counter(s for o in failures for s in o.signatures)

    elapsed = time.time() - start
    seconds = [o.seconds for o in outcomes]
    print(f"\n{len(outcomes)} cases in {elapsed:.0f} s (fillet calls: mean {sum(seconds) / len(seconds):.2f} s, "
          f"max {max(seconds):.1f} s)\n\ncounts by outcome:")
    for label, n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])):
        print(f"  {n:5d}  {label}")
    print(f"  -----\n  {sum(o.kind == 'valid' for o in outcomes):5d}  valid"
          f"\n  {sum(o.kind == 'named error' for o in outcomes):5d}  named errors"
          f"\n  {len(failures):5d}  failures"
          f"\n  {sum(o.kind == 'skipped' for o in outcomes):5d}  skipped (the generator's part was not valid)")
    print("\nnamed errors, one example each:")
    for name, message in sorted(examples.items()):
        print(f"  {name}: {message}")
    if failures:
        print("\nfailures by signature (known: the open reproducer):")
        for sig, n in by_signature.most_common():
            print(f"  {n:5d}  {sig}  [{known.get(sig, 'NEW')}]")
        for path in written:
            print(f"  reproducer written: {path}")
    if args.json:
        Path(args.json).write_text(json.dumps([o.to_dict() for o in outcomes], indent=1, default=str))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
