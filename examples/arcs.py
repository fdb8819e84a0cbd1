"""Arcs: partial rings, against OCCT's fillet of the same edges.

Four parts whose fillets run along arcs between coaxial surfaces of revolution (a plane
and a cylinder about its normal), each filleted in one ``vrfillet`` call:

- a slot's top loop with ``chord(1.4)``: two lines and two semicircles, a chain across
  faces joined at cross sections;
- a rounded rectangle's top loop with ``arc_length(1.2)``: four lines and four quarter
  arcs, with a ball nearly as wide as the corners (0.76 of their radius 1);
- a D-shaft's top arc alone with ``chord(1.2)``: an open edge whose blend ends on the
  flat at both ends;
- a half boss's foot with ``constant(0.8)``: a concave half circle on a plate's top,
  capped at both ends on the plate's side, which the cylinder passes through.

Each arc's blend is swept along the ring's exact curves over the angle its spine turns,
the spine turned from one refined point, not marched, and its linkage edges are arcs of
the contact circles (``docs/blending.md``, "Partial rings").  Every edge is at 90°, so
each θ law is OCCT's constant radius law(π/2) there: OCCT's fillet of the same edges is
the reference volume.  The results are written to STEP with each blend face named by its
law (``vr.export_step``) and read back (``vr.import_step``); the circles among the
edges are counted on both sides of the round trip.

Writes ``out/arcs_slot.step``, ``out/arcs_rounded.step``, ``out/arcs_shaft.step``,
``out/arcs_boss.step``, ``out/arcs.png`` and ``out/arcs.json``.

Run: ``python examples/arcs.py`` (``make demo`` does).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import cadquery as cq  # noqa: E402

from cq_vrfillet import laws  # noqa: E402

from _render import render_panels  # noqa: E402
from _report import OUT, fillet_against_occt, summary_line, write_json  # noqa: E402


def _half_boss() -> cq.Workplane:
    plate = cq.Workplane().box(40, 30, 6)
    return plate.union(cq.Workplane().center(20, 0).circle(5).extrude(14).translate((0, 0, -3)))


# (name, file stem, the part, its edges, the law)
PARTS = [
    ("slot top loop", "arcs_slot", lambda: cq.Workplane().slot2D(24, 10).extrude(5), lambda wp: wp.edges(">Z"),
     laws.chord(1.4)),
    ("rounded rectangle top loop", "arcs_rounded",
     lambda: cq.Workplane().rect(24, 14).extrude(5).edges("|Z").fillet(1.0), lambda wp: wp.edges(">Z"),
     laws.arc_length(1.2)),
    ("D-shaft top arc", "arcs_shaft",
     lambda: cq.Workplane().circle(8).extrude(12).cut(cq.Workplane().center(7, 0).rect(4, 20).extrude(12)),
     lambda wp: wp.edges(">Z").edges("%CIRCLE"), laws.chord(1.2)),
    ("half boss foot", "arcs_boss", _half_boss, lambda wp: wp.edges(cq.selectors.NearestToPointSelector((15, 0, 3))),
     laws.constant(0.8)),
]


def _circles(shape) -> int:
    return sum(1 for e in cq.Shape.cast(shape.wrapped if hasattr(shape, "wrapped") else shape).Edges()
               if e.geomType() == "CIRCLE")


def main() -> int:
    OUT.mkdir(exist_ok=True)
    report, panels, ok = {}, [], True
    for name, stem, make, pick, law in PARTS:
        filleted, m, occt = fillet_against_occt(make, pick, law, OUT / f"{stem}.step")
        back = cq.importers.importStep(str(OUT / f"{stem}.step")).val()
        m["circle_edges"] = {"before": _circles(make().val()), "after": _circles(filleted.val()),
                             "read_back": _circles(back)}
        report[name] = m
        print(summary_line(name, m))
        print(f"  OCCT fillet(r = {m['occt_constant_fillet']['radius']:.6f}): {len(occt.Faces())} faces, volume relative difference "
              f"{m['occt_constant_fillet']['volume_rel_diff']:.1e}; circles among the edges "
              f"{m['circle_edges']['before']} -> {m['circle_edges']['after']} "
              f"({m['circle_edges']['read_back']} read back from STEP)")
        ok = ok and m["valid"] and m["within_limits"] and m["step"]["valid"] and \
            m["faces_after"] == len(occt.Faces()) and m["circle_edges"]["read_back"] == m["circle_edges"]["after"]
        panels.append({"shape": filleted.val(), "view": (30.0, -55.0), "title": name, "zoom": 0.95})
    render_panels(panels, OUT / "arcs.png", columns=2, panel_size=(4.0, 3.4),
                  suptitle="Arcs: partial rings in chains across faces and alone; blends orange")
    write_json(OUT / "arcs.json", report)
    print(f"wrote {OUT / 'arcs.png'} and {OUT / 'arcs.json'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
