"""Corners: blends that meet in mitres and on spheres, against OCCT's fillet of the same edges.

Nine parts, each filleted in one ``vrfillet`` call:

- a box's top loop (``box.edges(">Z")``) with ``chord(3.0)``: at each corner the two top
  edges' blends cross along a mitre, the vertical edge there stays sharp;
- every edge of a box (``box.edges()``) with ``arc_length(1.0)``: at each corner the three
  blends end on the ball that touches the three faces, and a piece of its sphere closes
  the corner;
- every edge of a pentagonal prism with ``constant(0.6)``: mitres nowhere, spheres at its
  ten corners, whose edges meet at 108° and 90°;
- the top loop of a shaft with a flat (a D-shaft) with ``chord(1.2)``: an arc and a line
  that share both their vertices, so their blends meet in two mitres;
- the top loop of a box with its two right vertical edges rounded, with
  ``arc_length(1.2)``: a chain across faces (line, arc, line, arc, line), one blend an
  edge, joined at cross sections, whose ends meet the left edge's blend in mitres;
- a wedge's top loop with ``constant(0.8)``: the top face meets the slanted sides and the
  ends at different angles, so at each corner the two balls' contacts reach the vertical
  edge apart and the mitre is set back (the blend whose contact reaches that edge nearer
  the corner ends at it, the other there and along its cut by the first one's far face);
- a pentagonal prism's vertical edge and the bottom edge beside it with
  ``arc_length(1.5)``: 108° and 90°, so two radii (1.19 and 0.95) at one corner, again a
  setback;
- every edge of that prism with ``chord(1.5)``: at each corner the vertical edge's radius
  (1.28) is not the top and bottom edges' (1.06), so no sphere closes it; the vertical
  edges go first and the top and bottom loops roll round their blends (tori, as OCCT's);
- every edge of a plate with a boss and a pocket with ``chord(1.2)``: at the boss's foot
  a convex vertical edge meets two concave ones, at the pocket's rim a concave vertical
  edge two convex ones; the edges of the odd kind go first (the boss's sides with its
  top, the pocket's sides with its floor, whose corners are concave spheres) and the
  others roll round their blends.

Every selected edge of the first six and the last is at 90°, or the law is constant, so
OCCT's fillet of the same edges with the radius law(π/2) is the reference volume; for the
setback and the rolled prism, OCCT's fillet with each edge's own radius law(θ).  The results are written to STEP
with each blend face named by its law (``vr.export_step``) and read back
(``vr.import_step``), and the continuity check measures the laws on the faces read back.

Writes ``out/corners_lid.step``, ``out/corners_box.step``, ``out/corners_prism.step``,
``out/corners_shaft.step``, ``out/corners_rounded.step``, ``out/corners_wedge.step``,
``out/corners_setback.step``, ``out/corners_rolled.step``, ``out/corners_mixed.step``,
``out/corners.png`` and
``out/corners.json``.

Run: ``python examples/corners.py`` (``make demo`` does).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import cadquery as cq  # noqa: E402

from cq_vrfillet import laws  # noqa: E402

from _render import render_panels  # noqa: E402
from _report import OUT, fillet_against_occt, summary_line, write_json  # noqa: E402

# (name, file stem, the part, its edges, the law)
PARTS = [
    ("box top loop, 4 mitres", "corners_lid", lambda: cq.Workplane().box(20, 14, 6), lambda wp: wp.edges(">Z"),
     laws.chord(3.0)),
    ("box, 12 edges, 8 spheres", "corners_box", lambda: cq.Workplane().box(20, 14, 6), lambda wp: wp.edges(),
     laws.arc_length(1.0)),
    ("pentagonal prism, 15 edges", "corners_prism", lambda: cq.Workplane().polygon(5, 16).extrude(5),
     lambda wp: wp.edges(), laws.constant(0.6)),
    ("D-shaft top loop, 2 mitres", "corners_shaft",
     lambda: cq.Workplane().circle(8).extrude(12).cut(cq.Workplane().center(7, 0).rect(4, 20).extrude(12)),
     lambda wp: wp.edges(">Z"), laws.chord(1.2)),
    ("rounded box top, across + mitres", "corners_rounded",
     lambda: cq.Workplane().box(20, 14, 6).edges("|Z and >X").fillet(3.0), lambda wp: wp.edges(">Z"),
     laws.arc_length(1.2)),
    ("wedge top loop, 4 setback mitres", "corners_wedge",
     lambda: cq.Workplane("XZ").polyline([(0, 0), (16, 0), (12, 6), (2, 6)]).close().extrude(-10),
     lambda wp: wp.faces(">Z").edges(), laws.constant(0.8)),
    ("prism corner, 108° and 90°, setback", "corners_setback", lambda: cq.Workplane().polygon(5, 16).extrude(5),
     lambda wp: wp.edges(cq.selectors.BoxSelector((7.0, -0.1, 0.1), (8.1, 0.1, 4.9))).add(
         wp.edges(cq.selectors.BoxSelector((4.0, 0.1, -0.1), (8.1, 8.0, 0.1)))), laws.arc_length(1.5)),
    ("prism, 15 edges, two radii: rolled", "corners_rolled", lambda: cq.Workplane().polygon(5, 16).extrude(5),
     lambda wp: wp.edges(), laws.chord(1.5)),
    ("boss and pocket: convex and concave", "corners_mixed",
     lambda: (cq.Workplane().box(30, 20, 5).faces(">Z").workplane().center(-7, 0).rect(8, 6).extrude(5)
              .faces(">Z[-2]").workplane().center(14, 0).rect(8, 6).cutBlind(-3)),
     lambda wp: wp.edges(), laws.chord(1.2)),
]
#: the parts whose reference is OCCT's fillet with each edge's own radius law(θ)
PER_EDGE = {"corners_setback", "corners_rolled"}
#: (elevation, azimuth) of the parts not seen from above at (30, -55): the prism's corner from below
VIEWS = {"corners_setback": (-35.0, 20.0)}


def main() -> int:
    OUT.mkdir(exist_ok=True)
    report, panels, ok = {}, [], True
    for name, stem, make, pick, law in PARTS:
        filleted, m, occt = fillet_against_occt(make, pick, law, OUT / f"{stem}.step", per_edge=stem in PER_EDGE)
        report[name] = m
        print(summary_line(name, m))
        radii = m["occt_constant_fillet"]["radii"]
        said = ", ".join(f"{r:.6f}" for r in radii) if isinstance(radii, list) else f"{radii:.6f}"
        print(f"  OCCT fillet(r = {said}): {len(occt.Faces())} faces, volume relative difference "
              f"{m['occt_constant_fillet']['volume_rel_diff']:.1e}; STEP read back: {m['step']['faces_named_by_law']} "
              f"faces named by their law, worst law residual {m['step']['worst_law_residual']:.1e}")
        ok = ok and m["valid"] and m["within_limits"] and m["step"]["valid"] and \
            m["faces_after"] == len(occt.Faces())
        panels.append({"shape": filleted.val(), "view": VIEWS.get(stem, (30.0, -55.0)), "title": name, "zoom": 0.95})
    render_panels(panels, OUT / "corners.png", columns=3, panel_size=(4.0, 3.4),
                  suptitle="Corners: mitres, spheres, a D-shaft's two mitres, a chain across faces ending in mitres,\n"
                           "setback mitres, rolled corners, convex and concave corners; blends orange, corner "
                           "spheres grey")
    write_json(OUT / "corners.json", report)
    print(f"wrote {OUT / 'corners.png'} and {OUT / 'corners.json'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
