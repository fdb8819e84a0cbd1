"""The paper's Fig. 12: two cylinders at right angles, filleted along their intersection.

Different radii (the paper's Fig. 12d–f). A cylinder of radius 3 along Z and one of
radius 2 along X, both 14 long, are fused; their intersection is two closed curves
(CadQuery selects them with ``%BSPLINE``: 6 edges, split at the cylinders' seams, which
``vrfillet`` joins into two tangent chains). Both rings are filleted (concave edges,
material added) with the arc-length law, with and without the paper's ε:

    r = 1.0 / (θ + ε), ε = 1/8 (r_max = 8)      arc_length(1.0, r_max=8)
    r = 1.0 / θ                                 arc_length(1.0)

Equal radii (the paper's Fig. 12a–c), both cylinders of radius 3: NOT filleted as a B-rep
by cq_vrfillet yet.  The intersection is two ellipses crossing at the points (0, ±3, 0),
where the cylinders touch tangentially (θ = 0) and four faces meet, so every edge ends
at a 4-face vertex:

- the whole intersection (all six edges) raises ``CornerError`` (a corner patch would
  be needed; corners come in a later issue);
- a single half-ellipse is refused too, each law with its own ``VRFilletError`` — when
  this was written: ``constant(0.5)`` a ``BallFitError`` (the march runs on past the
  seam vertex round the ellipse), ``arc_length(1, r_max=8)`` a ``RefinementError``
  near (0, 11, 0) (the ball of radius r_max = 8 on the tangency point, θ = 0) and
  ``arc_length(1)`` a ``ThetaSingularityError`` (r runs away as θ → 0); the output
  prints whatever the library says now;
- OCCT's own constant fillet (``Workplane.fillet(r)``) of all six edges is tried for
  several r: its result is sometimes valid, sometimes an invalid solid with a wrong
  volume, sometimes "command not done" — the output lists each, measured.  Even its
  valid results fail the continuity check badly: normal angles up to π across most
  of its blend boundaries (its blend faces degenerate at the tangency points).

Writes under ``out/``: ``fig12_r3_r2_<law>.step``, ``fig12_two_cylinders.png`` (R3/R2
with both laws, and OCCT's best equal-radius attempt, its fillet faces orange), and
``fig12_two_cylinders.json`` (measurements, and every error message of the equal case).

Run: ``python examples/fig12_two_cylinders.py`` (``make demo`` does).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import cadquery as cq  # noqa: E402

import cq_vrfillet as vr  # noqa: E402
from cq_vrfillet import laws  # noqa: E402
from cq_vrfillet.check import continuity  # noqa: E402
from cq_vrfillet.topology import volume  # noqa: E402

from _render import render_panels  # noqa: E402
from _report import OUT, measure, summary_line, write_json  # noqa: E402

LAWS = [
    ("arc_length_rmax8", "r = 1.0 / (θ + 1/8)", laws.arc_length(1.0, r_max=8.0)),
    ("arc_length", "r = 1.0 / θ", laws.arc_length(1.0)),
]
OCCT_RADII = (0.2, 0.3, 0.4, 0.5, 0.7, 1.0)


def two_cylinders(r_vertical: float = 3.0, r_horizontal: float = 2.0) -> cq.Workplane:
    """A cylinder along Z (radius r_vertical) fused with one along X (radius r_horizontal)."""
    return (cq.Workplane("XY").circle(r_vertical).extrude(7, both=True)
            .union(cq.Workplane("YZ").circle(r_horizontal).extrude(7, both=True)))


def different_radii(results: dict, panels: list) -> int:
    failures = 0
    part = two_cylinders(3.0, 2.0)
    for key, label, law in LAWS:
        start = time.perf_counter()
        try:
            filleted = two_cylinders(3.0, 2.0).edges("%BSPLINE").vrfillet(law)
        except vr.VRFilletError as exc:
            failures += 1
            results[f"r3_r2_{key}"] = {"label": label, "error": f"{type(exc).__name__}: {exc}"}
            print(f"R3/R2 {label:<28} FAILED: {type(exc).__name__}: {exc}")
            continue
        m = measure(part, filleted, law, step=OUT / f"fig12_r3_r2_{key}.step",
                    seconds=time.perf_counter() - start)
        m["label"] = label
        results[f"r3_r2_{key}"] = m
        print(summary_line(f"R3/R2 {label}", m))
        r_lo = min(r["radius"][0] for r in m["law_residuals"])
        r_hi = max(r["radius"][1] for r in m["law_residuals"])
        panels.append({"shape": filleted.val(), "view": (24.0, -58.0),
                       "title": f"R 3 / R 2, {label}\nr ∈ [{r_lo:.3f}, {r_hi:.3f}]"})
    return failures


def equal_radii(results: dict, panels: list) -> None:
    part = two_cylinders(3.0, 3.0)
    v0 = volume(part.val().wrapped)
    equal: dict = {"volume_before": v0, "ours": {}, "occt_constant_fillet": {}}
    half = cq.selectors.NearestToPointSelector((2.2, 2.2, 2.0))
    attempts = [
        ("all six edges, constant(0.5)", lambda: part.edges("%ELLIPSE"), laws.constant(0.5)),
        ("one half-ellipse, constant(0.5)", lambda: part.edges("%ELLIPSE").edges(half), laws.constant(0.5)),
        ("one half-ellipse, arc_length(1, r_max=8)", lambda: part.edges("%ELLIPSE").edges(half),
         laws.arc_length(1.0, r_max=8.0)),
        ("one half-ellipse, arc_length(1)", lambda: part.edges("%ELLIPSE").edges(half), laws.arc_length(1.0)),
    ]
    for label, select, law in attempts:
        try:
            select().vrfillet(law)
            outcome = "filleted (unexpected: update this example)"
        except vr.VRFilletError as exc:
            outcome = f"{type(exc).__name__}: {exc}"
        equal["ours"][label] = outcome
        print(f"R3/R3 vrfillet {label}: {outcome}")
    best = None
    for r in OCCT_RADII:
        try:
            filleted = part.edges("%ELLIPSE").fillet(r).val()
        except Exception as exc:  # OCCT raises StdFail_NotDone through OCP
            equal["occt_constant_fillet"][str(r)] = {"error": f"{type(exc).__name__}: {exc}"}
            print(f"R3/R3 OCCT fillet({r}): {type(exc).__name__}: {exc}")
            continue
        valid = bool(filleted.isValid())
        entry = {"valid": valid, "volume_after": volume(filleted.wrapped), "faces": len(filleted.Faces())}
        if valid:
            report = continuity(filleted)
            entry.update(worst_gap=report.worst_gap, worst_angle=report.worst_angle)
            if best is None or r == 0.3:
                best = (r, filleted, entry)
        equal["occt_constant_fillet"][str(r)] = entry
        print(f"R3/R3 OCCT fillet({r}): valid={valid} volume {v0:.6f} -> {entry['volume_after']:.6f}"
              + (f" gap={entry['worst_gap']:.1e} angle={entry['worst_angle']:.1e}" if valid else ""))
    results["r3_r3"] = equal
    if best is not None:
        r, filleted, entry = best
        ours_error = equal["ours"]["all six edges, constant(0.5)"].split(":")[0]
        occt_faces = [i for i, f in enumerate(filleted.Faces()) if f.geomType() not in ("PLANE", "CYLINDER")]
        panels.append({"shape": filleted, "view": (24.0, -58.0), "highlight": occt_faces,
                       "title": f"R 3 / R 3: OCCT's constant fillet r = {r}\n(cq_vrfillet: {ours_error})"})


def main() -> int:
    OUT.mkdir(exist_ok=True)
    results: dict = {}
    panels: list = []
    failures = different_radii(results, panels)
    equal_radii(results, panels)
    render_panels(panels, OUT / "fig12_two_cylinders.png",
                  suptitle="Fig. 12: two cylinders at right angles (blend faces orange)")
    write_json(OUT / "fig12_two_cylinders.json", results)
    print(f"wrote {OUT / 'fig12_two_cylinders.png'} and {OUT / 'fig12_two_cylinders.json'}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
