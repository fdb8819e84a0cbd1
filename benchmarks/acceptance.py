"""The blend acceptance measures of issue 3 on the reference parts, as one markdown table.

Per case: validity, volume before and after (adaptive integration), the relative
difference from OCCT's constant-radius fillet of the same edge where one exists, the
largest distance from our blend faces to OCCT's, the worst position gap and normal
angle over every tangent edge, the worst relative radius-law residual, the STEP round
trip and the run time of the fillet.

Run: ``python benchmarks/acceptance.py`` (it prints the table recorded in docs/blending.md).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import cadquery as cq

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import cq_vrfillet as vr  # noqa: E402
from cq_vrfillet import laws  # noqa: E402
from cq_vrfillet.check import continuity, law_residuals  # noqa: E402
from cq_vrfillet.topology import volume  # noqa: E402
from test_fillet import (_occt_blend_distance, boss_corner, boss_foot_chain, box_edge,  # noqa: E402
                         cylinder_on_plate_ring, half_rounded_top_chain, l_block_inner_edge, pocket_corner,
                         rib_toe, rounded_box_top_loop, top_ring, two_cylinder_rings)

CASES = [
    ("box edge", box_edge, laws.constant(1.0)),
    ("box edge", box_edge, laws.arc_length(1.0)),
    ("box edge", box_edge, laws.chord(1.5)),
    ("cylinder top ring", top_ring, laws.constant(1.0)),
    ("concave L edge", l_block_inner_edge, laws.constant(1.0)),
    ("concave L edge", l_block_inner_edge, laws.chord(1.5)),
    ("cylinder on 30° plate", cylinder_on_plate_ring, laws.constant(1.0)),
    ("cylinder on 30° plate", cylinder_on_plate_ring, laws.power(1.0, -1.0)),
    ("cylinder on 30° plate", cylinder_on_plate_ring, laws.arc_length(1.0)),
    ("cylinder on 30° plate", cylinder_on_plate_ring, laws.range_distance(1.0)),
    ("cylinder on 30° plate", cylinder_on_plate_ring, laws.power(1.0, 1.4)),
    ("cylinder on 30° plate", cylinder_on_plate_ring, laws.power(1.0, 2.0)),
    ("two cylinders R3 ∪ R2", two_cylinder_rings, laws.constant(0.5)),
    ("two cylinders R3 ∪ R2", two_cylinder_rings, laws.arc_length(1.0, r_max=8.0)),
    ("rib toe (concave)", rib_toe, laws.constant(1.0)),
    ("rib toe (concave)", rib_toe, laws.chord(1.5)),
    ("boss corner (convex, capped)", boss_corner, laws.constant(1.0)),
    ("pocket corner (concave, cut)", pocket_corner, laws.constant(1.0)),
    ("rounded box top loop", rounded_box_top_loop, laws.constant(0.5)),
    ("open chain across faces (convex)", half_rounded_top_chain, laws.constant(1.0)),
    ("open chain across faces (convex)", half_rounded_top_chain, laws.arc_length(1.2)),
    ("open chain across faces (concave)", boss_foot_chain, laws.constant(1.0)),
    ("open chain across faces (concave)", boss_foot_chain, laws.chord(1.5)),
]


def main() -> int:
    print("| part | law | valid | volume before → after | vs OCCT volume | blend distance to OCCT "
          "| worst gap | worst angle (rad) | law residual | STEP round trip | time (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, make, law in CASES:
        before = volume(make().findSolid().wrapped)
        t0 = time.perf_counter()
        result = make().vrfillet(law)
        elapsed = time.perf_counter() - t0
        shape = result.val()
        after = volume(shape.wrapped)
        report = continuity(shape)
        residual = max(r.law for r in law_residuals(shape, law))
        vs_occt = distance = "—"
        if law.name.startswith("constant"):
            try:
                theirs = make().fillet(law.c).val()
                vs_occt = f"{(after - volume(theirs.wrapped)) / volume(theirs.wrapped):+.1e}"
                distance = f"{_occt_blend_distance(shape, theirs):.1e}"
            except Exception as exc:  # OCCT's fillet may fail: say so
                vs_occt = f"OCCT failed ({type(exc).__name__})"
        with tempfile.TemporaryDirectory() as folder:
            path = str(Path(folder) / "part.step")
            cq.exporters.export(result, path)
            back = cq.importers.importStep(path).val()
            round_trip = (back.isValid() and len(back.Faces()) == len(shape.Faces())
                          and abs(volume(back.wrapped) - after) <= 1e-6 * after)
        print(f"| {name} | {law.name} | {shape.isValid()} | {before:.6f} → {after:.6f} | {vs_occt} | {distance} "
              f"| {report.worst_gap:.1e} | {report.worst_angle:.1e} | {residual:.1e} | {round_trip} | {elapsed:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
