"""Every edge of a real part, one at a time, against OCCT's fillet: ``python benchmarks/survey.py``.

Imports a STEP part (default ``../shared/parts/11752.stp``), takes every ``--step``-th edge
that bounds two faces, and fillets it alone with ``constant(--radius)`` by ``vr_fillet``
and by OCCT's ``BRepFilletAPI_MakeFillet``.  Each edge's outcome is ours (valid, or the
named error's type) against OCCT's (a solid ``BRepCheck_Analyzer`` passes, an invalid
one, or raised).  Prints one line an edge as it goes, then the table of outcome pairs
and, for each pair where only one side made a solid, the messages of ours, grouped.
``--json FILE`` keeps every edge's record.

A named error where OCCT made a valid solid is a fillet a user could have had: the
table says how often the part meets each of our limits.  Where both made one, the
volumes are compared only through OCCT's offset on parts whose voids OCCT's fillet
drops (11752.stp's two three-face shells: 5177.18 mm³ on every result), so the column
is their difference less its median.
"""

from __future__ import annotations

import argparse
import collections
import json
import re
import statistics
import sys
import time
from pathlib import Path

import cadquery as cq

from everyday import occt_outcome  # beside this script
from cq_vrfillet import laws
from cq_vrfillet.edges import faces_of_edge
from cq_vrfillet.errors import VRFilletError
from cq_vrfillet.fillet import vr_fillet
from cq_vrfillet.topology import volume

PART = Path(__file__).resolve().parents[2] / "shared" / "parts" / "11752.stp"

#: where both made a solid, one whose volume difference is off the median difference by
#: more than this share of it is listed on its own (a result far off the part's volume)
OUTLIER = 0.5


def _occt(solid, edge, radius: float):
    """OCCT's fillet of one edge: ("valid", its volume), ("invalid", None) or ("raised", None)."""
    outcome, shape = occt_outcome(solid, [edge], radius)
    return outcome, (volume(shape) if shape is not None else None)


def _ours(solid, edge, radius: float):
    """Our fillet of one edge: ("valid", its volume, "") or (the error's type, None, its message)."""
    try:
        return "valid", volume(vr_fillet(solid, [edge], laws.constant(radius))), ""
    except VRFilletError as exc:
        return type(exc).__name__, None, str(exc)


def _pattern(message: str) -> str:
    """A message with its points and numbers taken out, to group alike ones."""
    message = re.sub(r"\[[^\]]*\]", "[]", message)
    message = re.sub(r"-?\d+(\.\d+)?(e-?\d+)?", "N", message)
    return message.split(": ", 1)[-1][:160]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("part", nargs="?", default=str(PART))
    parser.add_argument("--radius", type=float, default=0.2)
    parser.add_argument("--step", type=int, default=7, help="every step-th edge (1: all)")
    parser.add_argument("--json", help="write every edge's record to this file")
    args = parser.parse_args(argv)

    part = cq.importers.importStep(args.part).val()
    solid = part.wrapped
    part_volume = volume(solid)
    edges = part.Edges()
    print(f"{args.part}: {len(part.Faces())} faces, {len(edges)} edges; every {args.step}th edge, "
          f"constant({args.radius})", flush=True)
    records = []
    start = time.time()
    for k in range(0, len(edges), args.step):
        edge = edges[k].wrapped
        faces = faces_of_edge(solid, edge)
        if len(faces) != 2:
            continue
        t0 = time.perf_counter()
        ours, ours_volume, message = _ours(solid, edge, args.radius)
        t1 = time.perf_counter()
        occt, occt_volume = _occt(solid, edge, args.radius)
        t2 = time.perf_counter()
        record = {"edge": k, "curve": edges[k].geomType(), "faces": [cq.Face(f).geomType() for f in faces],
                  "ours": ours, "occt": occt, "ours_volume": ours_volume, "occt_volume": occt_volume,
                  "message": message, "ours_s": t1 - t0, "occt_s": t2 - t1}
        records.append(record)
        print(f"  edge {k:5d} {record['curve']:8s} {'/'.join(record['faces']):18s} ours {ours:16s} OCCT {occt}",
              flush=True)
    print(f"{len(records)} edges in {time.time() - start:.0f} s")
    pairs = collections.Counter((r["ours"], r["occt"]) for r in records)
    print("\nours             OCCT      edges")
    for (ours, occt), count in sorted(pairs.items(), key=lambda item: -item[1]):
        print(f"{ours:16s} {occt:9s} {count:5d}")
    valid = [r for r in records if r["ours"] == r["occt"] == "valid"]
    if valid:
        offset = statistics.median(r["occt_volume"] - r["ours_volume"] for r in valid)
        apart = [r for r in valid if abs(r["occt_volume"] - r["ours_volume"] - offset) > OUTLIER * abs(offset)]
        spread = max((abs(r["occt_volume"] - r["ours_volume"] - offset) for r in valid if r not in apart), default=0.0)
        print(f"\nboth valid: {len(valid)}; OCCT's volume less ours: median {offset:.6g}, "
              f"{len(valid) - len(apart)} within {spread:.3g} of it")
        for r in apart:  # a valid solid of a volume far off: say whose it is, against the part's
            print(f"  edge {r['edge']}: ours {r['ours_volume']:.6g}, OCCT's {r['occt_volume']:.6g} "
                  f"(the part {part_volume:.6g})")
        ratio = statistics.median(r["ours_s"] / r["occt_s"] for r in records if r["ours"] == r["occt"] == "valid")
        print(f"time where both are valid: ours/OCCT median {ratio:.2f} (OCCT's includes BRepCheck_Analyzer "
              f"of its result)")
    groups = collections.Counter((r["ours"], r["occt"], _pattern(r["message"])) for r in records
                                 if r["ours"] != "valid" and r["occt"] == "valid")
    if groups:
        print("\nour errors where OCCT made a valid solid:")
        for (ours, _, pattern), count in groups.most_common():
            print(f"  {count:4d}  {ours}: {pattern}")
    if args.json:
        Path(args.json).write_text(json.dumps(records, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
