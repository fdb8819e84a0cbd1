"""A practical part: an L-bracket with a rib, convex and concave edges filleted with a chord law.

The bracket: a base plate 40 × 30 × 5 with two holes of radius 3, an upright 5 × 30 × 30
at one end, and a triangular rib (4 thick) between them in the middle.  Eight edges are
filleted in one ``vrfillet`` call with ``chord(2.0)``: the distance between the ball's two
contact points (the width of the blend) is 2 mm whatever the angle of the edge,
r = W / (2 sin(θ/2)).

- concave: the edge between the plate and the upright, in two pieces (the rib splits it);
- convex: the two long top edges of the upright, the two short vertical edges at the
  plate's free end, and the two holes' upper rims (closed edges: ring blends).

The edges were chosen so that no two share a vertex (edges meeting at corners end in
mitres or on spheres: ``examples/corners.py``).  Every one of them has θ = 90°, so r = √2 on all
and OCCT's own constant fillet of the same edges with r = √2 is the reference volume.
The result is exported to STEP and read back; validity, face count, volume and
continuity are checked again on the re-imported solid.

One more edge is tried and reported: the rib's toe (the 4 mm concave edge where the
rib's sloping face meets the plate, θ = 45°), on the filleted part.  Its blend has to
run past the rib's side faces, whose caps lie outside those faces' boundaries; the
example prints whether ``vrfillet`` fillets it (it does now; it once raised
``TopologyError``) and whether OCCT's constant fillet of it is valid.

Writes ``out/bracket.step``, ``out/bracket.png`` and ``out/bracket.json``.

Run: ``python examples/bracket.py`` (``make demo`` does).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import cadquery as cq  # noqa: E402

import cq_vrfillet as vr  # noqa: E402
from cq_vrfillet import laws  # noqa: E402
from cq_vrfillet.topology import volume  # noqa: E402

from _render import render_panels  # noqa: E402
from _report import OUT, measure, summary_line, write_json  # noqa: E402

WIDTH = 2.0  # the chord law's constant contact-to-contact distance, mm
Near = cq.selectors.NearestToPointSelector

# a point near each edge to fillet, and whether the edge is convex
EDGES = {
    "concave plate/upright, front piece": (5.0, 6.0, 5.0),
    "concave plate/upright, back piece": (5.0, 24.0, 5.0),
    "convex upright top, inner": (5.0, 15.0, 30.0),
    "convex upright top, outer": (0.0, 15.0, 30.0),
    "convex plate end, front": (40.0, 0.0, 2.5),
    "convex plate end, back": (40.0, 30.0, 2.5),
    "convex hole rim, front": (32.0, 4.0, 5.0),
    "convex hole rim, back": (32.0, 20.0, 5.0),
}
RIB_TOE = (25.0, 15.0, 5.0)


def bracket() -> cq.Workplane:
    """Plate 40 × 30 × 5 (x from 0, y from 0, z from 0), upright x ∈ [0, 5] up to z = 30,
    rib in y ∈ [13, 17] with its sloping face from (5, 25) to (25, 5) in (x, z), holes R 3."""
    plate = cq.Workplane().box(40, 30, 5, centered=False)
    upright = cq.Workplane().box(5, 30, 30, centered=False)
    rib = cq.Workplane("XZ").polyline([(5, 5), (25, 5), (5, 25)]).close().extrude(-4).translate((0, 13, 0))
    holes = cq.Workplane().pushPoints([(32, 7), (32, 23)]).circle(3).extrude(5)
    return plate.union(upright).union(rib).cut(holes)


def select(part: cq.Workplane, points) -> cq.Workplane:
    """The edges of ``part`` nearest to each point, on one Workplane stack."""
    edges = [part.edges(Near(p)).val() for p in points]
    return part.newObject(edges)


def main() -> int:
    OUT.mkdir(exist_ok=True)
    law = laws.chord(WIDTH)
    part = bracket()
    r_90 = float(law(math.pi / 2))
    start = time.perf_counter()
    filleted = select(part, EDGES.values()).vrfillet(law)
    seconds = time.perf_counter() - start
    m = measure(part, filleted, law, step=OUT / "bracket.step", seconds=seconds)
    m["edges"] = list(EDGES)
    m["law"] = f"chord(W={WIDTH}): r(90°) = {r_90:.9f}"
    print(summary_line("bracket, chord(2.0), 8 edges", m))
    step = m["step"]
    print(f"STEP round trip {step['path']}: valid={step['valid']} faces={step['faces']} "
          f"volume={step['volume']:.9f} (rel. change {step['volume_rel_change']:.1e}) gap={step['worst_gap']:.1e}")

    # the reference: OCCT's constant fillet of the same edges with r = law(90°)
    try:
        occt = select(bracket(), EDGES.values()).fillet(r_90).val()
        v_occt = volume(occt.wrapped)
        m["occt_constant_fillet"] = {"radius": r_90, "valid": bool(occt.isValid()), "volume": v_occt,
                                     "volume_rel_diff": abs(m["volume_after"] - v_occt) / v_occt}
        print(f"OCCT fillet(r = {r_90:.6f}) of the same edges: volume {v_occt:.9f}, "
              f"relative difference {m['occt_constant_fillet']['volume_rel_diff']:.1e}")
    except Exception as exc:  # OCCT raises StdFail_NotDone through OCP
        m["occt_constant_fillet"] = {"error": f"{type(exc).__name__}: {exc}"}
        print(f"OCCT fillet failed: {exc}")

    # the rib's toe: tried on the filleted part, reported either way
    try:
        toe = filleted.edges(Near(RIB_TOE)).vrfillet(law)
        m["rib_toe"] = {"outcome": "filleted", "valid": bool(toe.val().isValid()),
                        "volume_change": volume(toe.val().wrapped) - m["volume_after"]}
    except vr.VRFilletError as exc:
        m["rib_toe"] = {"outcome": f"{type(exc).__name__}: {exc}"}
    try:
        occt_toe = bracket().edges(Near(RIB_TOE)).fillet(float(law(math.pi / 4))).val()
        m["rib_toe"]["occt_constant_fillet_valid"] = bool(occt_toe.isValid())
    except Exception as exc:
        m["rib_toe"]["occt_constant_fillet_valid"] = f"{type(exc).__name__}: {exc}"
    print(f"rib toe (θ = 45°): vrfillet -> {m['rib_toe']['outcome']}; "
          f"OCCT fillet(r = {float(law(math.pi / 4)):.4f}) valid: {m['rib_toe']['occt_constant_fillet_valid']}")

    render_panels([
        {"shape": filleted.val(), "view": (28.0, -50.0), "title": "from the front", "zoom": 0.95},
        {"shape": filleted.val(), "view": (32.0, 130.0), "title": "from the back", "zoom": 0.95},
    ], OUT / "bracket.png", columns=2, panel_size=(4.6, 4.0),
        suptitle=f"L-bracket, chord law W = {WIDTH} (r = {r_90:.3f} on 90° edges), blends orange")
    write_json(OUT / "bracket.json", m)
    print(f"wrote {OUT / 'bracket.png'} and {OUT / 'bracket.json'}")
    ok = m["valid"] and step["valid"] and step["faces"] == m["faces_after"]
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
