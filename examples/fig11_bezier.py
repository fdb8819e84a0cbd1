"""The paper's Fig. 11: spherical blends between two intersecting bicubic Bézier surfaces, c = 3.0.

The solid: a box 12 × 12 × 14 split by two bicubic Bézier patches (OCCT
``Geom_BezierSurface`` faces, 4 × 4 poles each, built straight from the poles below),

- B1, a gently bumped "floor" z ≈ 4…6.5 over the whole box,
- B2, a wavy "wall" x ≈ 5.5…7 across the whole box,

both overhanging the box by 4 on every side,

keeping every piece except the one above the floor and in front of the wall.  The fused
result is a valid solid of 8 faces (B1 and B2 trimmed, six planes) whose edge B1 ∩ B2 is
the two patches' intersection curve: a concave edge from the plane y = 0 to the plane
y = 12 along which θ varies (about 86°–91° at the blends' contact points).  It is filleted
(spherical blends, material added) with the laws of the paper's Fig. 11:

    r = 3.0 θ          power(3, -1)
    r = 3.0            constant(3)
    r = 3.0 / θ^1.4    power(3, 1.4)
    r = 3.0 / θ^2      power(3, 2)

A limit found on the way, reproduced by the example (``also_tried`` in the JSON): with
patches overhanging the box by only 1, r = 3.0 θ fails with ``RefinementError`` far
outside the patches (near (−2.5, −7.3, 8.2)): past the edge's ends the spine is
marched a margin of 2 r ≈ 9.4 beyond the end faces, on the Bézier surfaces extended
beyond their [0, 1]² domain, where they are wild.  ``vrfillet(..., margin=3.0)`` or a
larger overhang (as here) avoids it.

If a law fails, its panel shows the unfilleted part with the marched spine (when the
march got that far) and the error is printed and written to the JSON; it is never
hidden.  Writes under ``out/``: ``fig11_bezier_<law>.step``, ``fig11_bezier.png``,
``fig11_bezier.json``.

Run: ``python examples/fig11_bezier.py`` (``make demo`` does).
"""

from __future__ import annotations

import re
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import cadquery as cq  # noqa: E402
import numpy as np  # noqa: E402
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace  # noqa: E402
from OCP.Geom import Geom_BezierSurface  # noqa: E402
from OCP.TColgp import TColgp_Array2OfPnt  # noqa: E402
from OCP.gp import gp_Pnt  # noqa: E402

import cq_vrfillet as vr  # noqa: E402
from cq_vrfillet import laws  # noqa: E402

from _render import render_panels  # noqa: E402
from _report import OUT, measure, summary_line, write_json  # noqa: E402

FIG_11 = [
    ("r = 3.0 θ", laws.power(3.0, -1.0)),
    ("r = 3.0", laws.constant(3.0)),
    ("r = 3.0 / θ^1.4", laws.power(3.0, 1.4)),
    ("r = 3.0 / θ^2", laws.power(3.0, 2.0)),
]
SIZE = 12.0  # the box is SIZE × SIZE × HEIGHT
HEIGHT = 14.0
EDGE_NEAR = (6.2, 6.0, 5.1)  # a point near the intersection curve B1 ∩ B2

# pole heights of the floor B1 (rows along x, columns along y) and x of the wall B2
# (rows along y, columns along z)
FLOOR_Z = np.array([[4.0, 5.0, 4.5, 4.0], [5.0, 6.5, 5.5, 4.5], [4.5, 5.0, 6.0, 5.0], [4.0, 4.5, 5.0, 4.0]])
WALL_X = np.array([[6.0, 6.8, 5.6, 6.0], [5.5, 6.5, 7.0, 6.2], [6.4, 5.6, 6.2, 5.8], [6.0, 6.5, 6.0, 6.3]])


def bezier_face(poles) -> cq.Face:
    """A face on the Bézier surface with poles ``poles``, shape (n, m, 3), untrimmed."""
    poles = np.asarray(poles, dtype=float)
    n, m, _ = poles.shape
    grid = TColgp_Array2OfPnt(1, n, 1, m)
    for i in range(n):
        for j in range(m):
            grid.SetValue(i + 1, j + 1, gp_Pnt(*poles[i, j]))
    return cq.Face(BRepBuilderAPI_MakeFace(Geom_BezierSurface(grid), 1e-7).Face())


def build_part(overhang: float = 4.0) -> cq.Workplane:
    """The box split by the floor B1 and the wall B2, minus the piece above B1 in front of B2;
    the patches overhang the box by ``overhang`` on every side."""
    across = np.linspace(-overhang, SIZE + overhang, 4)
    up = np.linspace(-overhang, HEIGHT + overhang, 4)
    floor = bezier_face([[(x, y, FLOOR_Z[i, j]) for j, y in enumerate(across)] for i, x in enumerate(across)])
    wall = bezier_face([[(WALL_X[i, j], y, z) for j, z in enumerate(up)] for i, y in enumerate(across)])
    pieces = cq.Solid.makeBox(SIZE, SIZE, HEIGHT).split(floor, wall).Solids()
    keep = [s for s in pieces if not s.isInside(cq.Vector(1.0, SIZE / 2, HEIGHT - 1.0))]
    solid = keep[0].fuse(*keep[1:]).clean()
    if not (solid.isValid() and len(solid.Faces()) == 8):
        raise RuntimeError(f"the Bézier solid came out wrong: valid={solid.isValid()}, {len(solid.Faces())} faces")
    return cq.Workplane().add(solid)


def slug(law) -> str:
    return re.sub(r"[^a-z0-9]+", "_", law.name.lower().replace("-", "m").replace(".", "p")).strip("_")


def spine_points(part: cq.Workplane, law):
    """The marched spine for ``law`` (for a failure's picture), or None if the march fails too."""
    from cq_vrfillet.edges import edge_surfaces

    edge = part.edges(cq.selectors.NearestToPointSelector(EDGE_NEAR)).val()
    try:
        setup = edge_surfaces(part.val(), edge)
        return vr.march_spine(setup.P, setup.Q, law, edge).points
    except vr.VRFilletError:
        return None


def main() -> int:
    OUT.mkdir(exist_ok=True)
    part = build_part()
    results, panels, failures = {}, [], 0
    for label, law in FIG_11:
        start = time.perf_counter()
        try:
            filleted = part.edges(cq.selectors.NearestToPointSelector(EDGE_NEAR)).vrfillet(law, kind="spherical")
        except vr.VRFilletError as exc:
            failures += 1
            message = f"{type(exc).__name__}: {exc}"
            results[law.name] = {"label": label, "error": message}
            print(f"{label:<34} FAILED: {message}")
            spine = spine_points(part, law)
            panels.append({"shape": part.val(), "view": (24.0, -125.0), "lines": [] if spine is None else [spine],
                           "title": f"{label}: {type(exc).__name__}\n(spine {'shown' if spine is not None else 'failed too'})"})
            continue
        m = measure(part, filleted, law, step=OUT / f"fig11_bezier_{slug(law)}.step",
                    seconds=time.perf_counter() - start)
        m["label"] = label
        results[law.name] = m
        print(summary_line(label, m))
        (res,) = m["law_residuals"]
        results[law.name]["theta_degrees"] = [float(np.degrees(t)) for t in res["theta"]]
        panels.append({"shape": filleted.val(), "view": (24.0, -125.0),
                       "title": f"{label}\nr ∈ [{res['radius'][0]:.3f}, {res['radius'][1]:.3f}]"})
    # the limit described in the docstring, measured again
    law = FIG_11[0][1]
    try:
        build_part(overhang=1.0).edges(cq.selectors.NearestToPointSelector(EDGE_NEAR)).vrfillet(law)
        outcome = "filleted (the limit is gone: update this example's docstring)"
    except vr.VRFilletError as exc:
        outcome = f"{type(exc).__name__}: {exc}"
    results["also_tried"] = {"overhang 1, r = 3.0 θ, default margin": outcome}
    print(f"also tried: patches overhanging by 1, r = 3.0 θ -> {outcome}")
    render_panels(panels, OUT / "fig11_bezier.png", columns=2, panel_size=(4.2, 3.6),
                  suptitle="Fig. 11: blends between two bicubic Bézier patches, c = 3.0 (blend orange)")
    write_json(OUT / "fig11_bezier.json", results)
    print(f"wrote {OUT / 'fig11_bezier.png'} and {OUT / 'fig11_bezier.json'}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
