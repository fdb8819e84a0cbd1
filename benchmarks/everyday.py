"""Everyday CadQuery parts, each with the selection its user fillets, against OCCT's fillet.

``python benchmarks/everyday.py [--repeats N] [--part SUBSTRING]``.  For each part of
``tests/everyday_parts.py`` (``edges()`` of parts with holes and rounds, a face's edges,
lofts, shells, revolutions): our outcome with a constant law (valid, or the named
error's type) and OCCT's (``BRepFilletAPI_MakeFillet`` with the same radius and edges:
a solid ``BRepCheck_Analyzer`` passes, an invalid one, or raised), where both made a
solid their volume changes' difference as a share of OCCT's change, the worst gap and
normal angle of each across the blends' boundaries (``check.continuity``), and the ratio
of the median times.  Then the messages of our errors where OCCT made a solid.  Times
are medians on a shared machine: read the ratios.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from everyday_parts import PARTS  # noqa: E402
from cq_vrfillet import laws  # noqa: E402
from cq_vrfillet.check import continuity  # noqa: E402
from cq_vrfillet.errors import VRFilletError  # noqa: E402
from cq_vrfillet.fillet import vr_fillet  # noqa: E402
from cq_vrfillet.topology import volume  # noqa: E402


def occt_outcome(solid, edges, radius: float):
    """OCCT's fillet of the edges with one radius: ("valid", its shape), ("invalid",
    None) or ("raised", None)."""
    maker = BRepFilletAPI_MakeFillet(solid)
    for edge in edges:
        maker.Add(radius, edge)
    try:
        maker.Build()
        if not maker.IsDone():
            return "raised", None
        shape = maker.Shape()
    except Exception:  # noqa: BLE001 - OCCT's StdFail_NotDone and kin, through OCP
        return "raised", None
    return ("valid", shape) if BRepCheck_Analyzer(shape).IsValid() else ("invalid", None)


def _ours(solid, edges, radius: float):
    """Our fillet: ("valid", its shape, "") or (the error's type, None, its message)."""
    try:
        return "valid", vr_fillet(solid, edges, laws.constant(radius)), ""
    except VRFilletError as exc:
        return type(exc).__name__, None, str(exc)


def _median_seconds(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--part", default="", help="only parts whose name holds this")
    args = parser.parse_args(argv)
    print(f"constant law, medians of {args.repeats}; OCCT = BRepFilletAPI_MakeFillet(r) on the same edges")
    print(f"{'part, selection':40s} {'edges':>5s} {'r':>5s} {'ours':>16s} {'OCCT':>8s} {'dV/change':>10s} "
          f"{'gap':>8s} {'angle':>8s} {'OCCT gap':>8s} {'OCCT ang':>8s} {'ours/OCCT':>9s}")
    refused = []
    counts = {"both valid": 0, "only ours": 0, "only OCCT": 0, "neither": 0}
    for part in PARTS:
        if args.part not in part.name:
            continue
        picked = part.pick(part.part())
        solid = picked.findSolid().wrapped
        edges = [e.wrapped for e in picked.vals()]
        ours, ours_shape, message = _ours(solid, edges, part.radius)
        occt, occt_shape = occt_outcome(solid, edges, part.radius)
        row = f"{part.name:40s} {len(edges):5d} {part.radius:5.2f} {ours:>16s} {occt:>8s}"
        if ours == "valid" and occt == "valid":
            counts["both valid"] += 1
            change = volume(solid) - volume(occt_shape)
            ours_report, occt_report = continuity(ours_shape), continuity(occt_shape)
            t_ours = _median_seconds(lambda: vr_fillet(solid, edges, laws.constant(part.radius)), args.repeats)
            t_occt = _median_seconds(lambda: occt_outcome(solid, edges, part.radius), args.repeats)
            row += (f" {(volume(ours_shape) - volume(occt_shape)) / change:10.1e} {ours_report.worst_gap:8.1e} "
                    f"{ours_report.worst_angle:8.1e} {occt_report.worst_gap:8.1e} {occt_report.worst_angle:8.1e} "
                    f"{t_ours / t_occt:9.1f}")
        else:
            counts["only ours" if ours == "valid" else "only OCCT" if occt == "valid" else "neither"] += 1
            if occt == "valid":
                refused.append((part.name, ours, message))
        print(row, flush=True)
    print("\n" + ", ".join(f"{key}: {value}" for key, value in counts.items()))
    if refused:
        print("\nour errors where OCCT made a valid solid:")
        for name, kind, message in refused:
            print(f"  {name}: {kind}: {message[:300]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
