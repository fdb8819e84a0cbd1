"""The paper's Fig. 10: a cylinder (R 3) on a 30°-inclined plate, filleted with the six laws of Table 1.

The plate (16 × 16 × 4, tilted by 30° about Y) and a cylinder of radius 3 through it are
fused in CadQuery; the concave ring where the cylinder meets the plate's upper face is
filleted with ``Workplane.vrfillet`` (spherical blends) for each law of the paper's
Table 1:

    r = 1.0·θ           power(1, -1)
    r = 1.0             constant(1)
    r = 1.0/θ           arc_length(1)
    r = 1.0/tan(θ/2)    range_distance(1)
    r = 1.0/θ^1.4       power(1, 1.4)
    r = 1.0/θ^2         power(1, 2)

θ runs from 60° to 120° round the ring (the plate meets the cylinder at 120° on one
side and 60° on the other), so each law gives its own radius profile.  Writes under
``out/``:

- ``fig10_<law>.step``: each filleted solid (exported, read back and checked);
- ``fig10_cylinder_plate.png``: six shaded panels, blend faces orange;
- ``fig10_cylinder_plate.json``: per law, validity, volumes before and after, the
  continuity report across every tangent edge, the law residuals, the STEP round trip.

Run: ``python examples/fig10_cylinder_plate.py`` (``make demo`` does).
"""

from __future__ import annotations

import re
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import cadquery as cq  # noqa: E402

import cq_vrfillet as vr  # noqa: E402,F401  (registers Workplane.vrfillet)

from _render import render_panels  # noqa: E402
from _report import OUT, measure, summary_line, write_json  # noqa: E402

from spine_cylinder_plate import TABLE_1  # noqa: E402  (the paper's Table 1 laws, shared)


def build_part() -> cq.Workplane:
    """A plate 16 × 16 × 4 tilted by 30° about Y, its upper face through the origin, and a
    cylinder of radius 3 from z = −7 to z = 9 through it."""
    plate = cq.Workplane().box(16, 16, 4).translate((0, 0, -2)).rotate((0, 0, 0), (0, 1, 0), 30)
    return plate.union(cq.Workplane().circle(3).extrude(16).translate((0, 0, -7)))


def upper_ring(part: cq.Workplane) -> cq.Workplane:
    """The concave edge where the cylinder meets the plate's upper face."""
    return part.edges("%ELLIPSE").edges(cq.selectors.NearestToPointSelector((0, 0, 0)))


def slug(law) -> str:
    return re.sub(r"[^a-z0-9]+", "_", law.name.lower().replace("-", "m").replace(".", "p")).strip("_")


def main() -> int:
    OUT.mkdir(exist_ok=True)
    part = build_part()
    results, panels, failures = {}, [], 0
    for label, law in TABLE_1:
        start = time.perf_counter()
        try:
            filleted = upper_ring(build_part()).vrfillet(law, kind="spherical")
        except vr.VRFilletError as exc:
            failures += 1
            results[law.name] = {"label": label, "error": f"{type(exc).__name__}: {exc}"}
            print(f"{label:<34} FAILED: {type(exc).__name__}: {exc}")
            continue
        seconds = time.perf_counter() - start
        m = measure(part, filleted, law, step=OUT / f"fig10_{slug(law)}.step", seconds=seconds)
        m["label"] = label
        results[law.name] = m
        print(summary_line(label, m))
        (res,) = m["law_residuals"]
        panels.append({"shape": filleted.val(), "view": (28.0, -65.0),
                       "title": f"{label}\nr ∈ [{res['radius'][0]:.3f}, {res['radius'][1]:.3f}]"})
    render_panels(panels, OUT / "fig10_cylinder_plate.png",
                  suptitle="Fig. 10: cylinder R 3 on a 30° plate, the laws of Table 1 (blend orange)")
    write_json(OUT / "fig10_cylinder_plate.json", results)
    print(f"wrote {OUT / 'fig10_cylinder_plate.png'} and {OUT / 'fig10_cylinder_plate.json'}")
    bad = [name for name, m in results.items() if not m.get("within_limits")]
    if bad:
        print(f"outside the acceptance limits or failed: {bad}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
