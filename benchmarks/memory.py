"""Peak memory of filleting many edges in one vr_fillet call.

The part: a bar 102 × 10 × 6 with 25 slots 2 wide and 3 deep cut across its top at a
pitch of 4.  The filleted edges are the two top rims of every slot (50 for the 25
slots): each runs across the bar and ends on its two side faces at vertices where
exactly three faces meet (the land's top, the slot's wall and the side face), no two
share a vertex, and the lands between slots (2 wide) hold two blends side by side.  So
each edge is filletable by vr_fillet alone.  The law is ``laws.chord(1.0)`` (θ = 90°:
r = 1/√2).  (A plate with rectangular bosses, the other obvious 50-edge part, cannot be
used yet: vr_fillet refuses a boss's vertical edge, see the end of this docstring.)

Measured: the wall time of the call; the process's maximum resident set size
(``resource.getrusage``, ``ru_maxrss``) and its current resident set (``VmRSS``) before
and after it; then the same call again under ``tracemalloc`` for the peak of the Python
allocations (OCCT's own C++ allocations are outside tracemalloc and show only in the
resident set).  Checked: the result is a valid solid with one blend face per edge, and
its volume fell by exactly the edges' share: each blend removes (1 − π/4) r² per unit
length along its 10-long edge.

Known limit (at the time of writing): the vertical edge of a rectangular boss standing
on a plate fails with ``TopologyError: sewing gave 2 shells where the solid had 1``
(the blend's lower end meets the plate's top face at a concave corner), while OCCT's
fillet of it succeeds.

Run: ``python benchmarks/memory.py [--edges N]`` (``make bench`` does; N ≤ 50).
"""

from __future__ import annotations

import argparse
import math
import resource
import sys
import time
import tracemalloc
from pathlib import Path
from typing import List, Optional, Tuple

import cadquery as cq
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.TopoDS import TopoDS_Edge, TopoDS_Shape

from cq_vrfillet import laws
from cq_vrfillet.check import blend_faces
from cq_vrfillet.fillet import vr_fillet
from cq_vrfillet.topology import volume

LAW = laws.chord(1.0)
SLOTS = 25
PITCH = 4.0
SLOT = (2.0, 3.0)  # width, depth
BAR = (SLOTS * PITCH + 2.0, 10.0, 6.0)  # length x, width y (the edges' length), height z
COMPARE_EDGES = 5


def part(edge_count: int) -> Tuple[TopoDS_Shape, List[TopoDS_Edge]]:
    """The slotted bar, and the first ``edge_count`` of its slots' top rim edges (along y)."""
    length, width, height = BAR
    centres = [(-length / 2 + 1.0 + PITCH / 2 + i * PITCH, 0.0) for i in range(SLOTS)]
    bar = cq.Workplane().box(length, width, height, centered=(True, True, False))
    slots = (cq.Workplane().workplane(offset=height - SLOT[1]).pushPoints(centres)
             .rect(SLOT[0], width + 2.0).extrude(SLOT[1] + 1.0))
    solid = bar.cut(slots)
    edges = []
    for x, _ in centres:
        for side in (-1.0, 1.0):
            near = (x + side * SLOT[0] / 2, 0.0, height)
            edges.append(solid.edges("|Y").edges(cq.selectors.NearestToPointSelector(near)).val().wrapped)
    return solid.val().wrapped, edges[:edge_count]


def resident_mib() -> Optional[float]:
    """The current resident set size (Linux ``VmRSS``), MiB; None where /proc is missing."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


def max_resident_mib() -> float:
    """The process's maximum resident set so far (``ru_maxrss``: KiB on Linux, bytes on macOS), MiB."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1024.0 * 1024.0) if sys.platform == "darwin" else peak / 1024.0


def _mib(value: Optional[float]) -> str:
    return "n/a" if value is None else f"{value:.1f} MiB"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--edges", type=int, default=2 * SLOTS,
                        help=f"edges to fillet, at most {2 * SLOTS} (default {2 * SLOTS})")
    args = parser.parse_args(argv)
    if not 1 <= args.edges <= 2 * SLOTS:
        parser.error(f"--edges must be between 1 and {2 * SLOTS}")
    solid, edges = part(args.edges)
    before_volume = volume(solid)
    r = float(LAW(math.pi / 2))
    expected_change = -len(edges) * (1.0 - math.pi / 4.0) * r * r * BAR[1]

    rss_before, max_before = resident_mib(), max_resident_mib()
    start = time.perf_counter()
    result = vr_fillet(solid, edges, LAW)
    seconds = time.perf_counter() - start
    rss_after, max_after = resident_mib(), max_resident_mib()

    valid = bool(BRepCheck_Analyzer(result).IsValid())
    blends = len(blend_faces(result))
    change = volume(result) - before_volume
    volume_ok = change < 0.0 and math.isclose(change, expected_change, rel_tol=1e-6)

    del result
    tracemalloc.start()
    start = time.perf_counter()
    vr_fillet(solid, edges, LAW)
    traced_seconds = time.perf_counter() - start
    _, python_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    python_peak_mib = python_peak / (1024.0 * 1024.0)

    # the same part with few edges, for the time per edge when the solid changes less
    few = min(COMPARE_EDGES, len(edges))
    start = time.perf_counter()
    vr_fillet(solid, edges[:few], LAW)
    few_seconds = time.perf_counter() - start

    print(f"bar with {SLOTS} slots, {len(edges)} slot rim edges, law {LAW.name} (r = {r:.6f}), one vr_fillet call")
    relative = abs(change - expected_change) / abs(expected_change)
    print(f"result: valid {valid}, {blends} blend faces (expected {len(edges)}), volume change {change:.9g} "
          f"(expected {expected_change:.9g}, relative error {relative:.1e})")
    print(f"{'edges':>5s} {'time s':>8s} {'s/edge':>7s} {'py peak MiB':>11s} {'py MiB/edge':>11s} "
          f"{'maxRSS before':>13s} {'maxRSS after':>12s} {'RSS before':>10s} {'RSS after':>10s} {'RSS MiB/edge':>12s}")
    grown = (max_after - max_before) / len(edges)
    print(f"{len(edges):5d} {seconds:8.2f} {seconds / len(edges):7.3f} {python_peak_mib:11.1f} "
          f"{python_peak_mib / len(edges):11.3f} {max_before:13.1f} {max_after:12.1f} "
          f"{(rss_before or math.nan):10.1f} {(rss_after or math.nan):10.1f} {grown:12.3f}")
    print(f"for comparison, {few} of the edges in one call: {few_seconds:.2f} s, {few_seconds / few:.3f} s/edge")
    print(f"(the tracemalloc run took {traced_seconds:.2f} s; RSS MiB/edge is the growth of the maximum resident "
          f"set over the call, per edge; current RSS after the call {_mib(rss_after)})")
    ok = valid and blends == len(edges) and volume_ok
    if not ok:
        print("CHECK FAILED: the result is not what it should be")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
