"""The paper's Fig. 10: the spine of a rolling ball between a cylinder and an inclined plate.

Builds the part in CadQuery (a cylinder of radius 3 through a plate tilted by 30°),
takes the concave edge where the cylinder meets the plate's upper face, marches the
spine for the six laws of the paper's Table 1, and writes under ``out/``:

- ``spine_cylinder_plate.png``: the two faces with every law's spine and linkage curves;
- ``spine_cylinder_plate.csv``: the samples of every spine (law, x, y, z, s, t, u, v, r, θ,
  tangent), one row a sample.

Run: ``python examples/spine_cylinder_plate.py`` (``make demo`` does).
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import cadquery as cq
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import cq_vrfillet as vr  # noqa: E402
from cq_vrfillet import laws  # noqa: E402
from cq_vrfillet.edges import edge_surfaces  # noqa: E402

OUT = Path(__file__).resolve().parent.parent / "out"

TABLE_1 = [
    ("r = 1.0 θ", laws.power(1.0, -1.0)),
    ("r = 1.0", laws.constant(1.0)),
    ("r = 1.0 / θ", laws.arc_length(1.0)),
    ("r = 1.0 / tan(θ/2)", laws.range_distance(1.0)),
    ("r = 1.0 / θ^1.4", laws.power(1.0, 1.4)),
    ("r = 1.0 / θ^2", laws.power(1.0, 2.0)),
]


def build_part() -> cq.Workplane:
    """A plate 40 × 40 × 4 tilted by 30° about Y, with a cylinder of radius 3 through it."""
    plate = cq.Workplane().box(40, 40, 4).translate((0, 0, -2)).rotate((0, 0, 0), (0, 1, 0), 30)
    return plate.union(cq.Workplane().circle(3).extrude(20).translate((0, 0, -10)))


def upper_ring_edge(part: cq.Workplane) -> cq.Edge:
    """The edge where the cylinder meets the plate's upper face (the one nearest the origin)."""
    return part.edges("%ELLIPSE").edges(cq.selectors.NearestToPointSelector((0, 0, 0))).val()


def main() -> int:
    OUT.mkdir(exist_ok=True)
    part = build_part()
    edge = upper_ring_edge(part)
    setup = edge_surfaces(part.val(), edge)
    spines = [(label, law, vr.march_spine(setup.P, setup.Q, law, edge)) for label, law in TABLE_1]

    with open(OUT / "spine_cylinder_plate.csv", "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["law", "x", "y", "z", "s", "t", "u", "v", "r", "theta", "tx", "ty", "tz"])
        for _, law, spine in spines:
            for state, tangent in zip(spine.states, spine.tangents):
                writer.writerow([law.name, *(f"{x:.12g}" for x in state), *(f"{x:.12g}" for x in tangent)])

    fig = plt.figure(figsize=(12, 8))
    for k, (label, law, spine) in enumerate(spines):
        ax = fig.add_subplot(2, 3, k + 1, projection="3d")
        _draw_faces(ax, setup)
        closed = np.vstack([spine.points, spine.points[:1]])
        on_p = setup.P.value(np.vstack([spine.foot_p, spine.foot_p[:1]]))
        on_q = setup.Q.value(np.vstack([spine.foot_q, spine.foot_q[:1]]))
        ax.plot(*closed.T, color="crimson", lw=1.6, label="spine")
        ax.plot(*on_p.T, color="navy", lw=1.2, label="linkage on plate")
        ax.plot(*on_q.T, color="darkgreen", lw=1.2, label="linkage on cylinder")
        ax.set_title(f"{label}\nr ∈ [{spine.radius.min():.3f}, {spine.radius.max():.3f}], {len(spine)} samples",
                     fontsize=9)
        ax.set_xlim(-7, 7), ax.set_ylim(-7, 7), ax.set_zlim(-6, 6)
        ax.set_box_aspect((1, 1, 6 / 7))
        ax.view_init(elev=18, azim=-60)
        ax.set_axis_off()
        if k == 0:
            ax.legend(loc="upper left", fontsize=7)
    fig.suptitle("Spines of a rolling ball between a cylinder (R 3) and a plate inclined by 30° (paper Fig. 10)")
    fig.tight_layout()
    fig.savefig(OUT / "spine_cylinder_plate.png", dpi=110)
    for label, law, spine in spines:
        print(f"{label:22s} closed={spine.closed} samples={len(spine):4d} length={spine.length():.6f} "
              f"r=[{spine.radius.min():.4f}, {spine.radius.max():.4f}]")
    print(f"wrote {OUT / 'spine_cylinder_plate.png'} and {OUT / 'spine_cylinder_plate.csv'}")
    return 0


def _draw_faces(ax, setup) -> None:
    angles = np.linspace(0, 2 * math.pi, 49)
    heights = np.linspace(-4, 6, 11)
    cylinder = 3.0 * np.stack([np.cos(angles), np.sin(angles)])
    for h in heights[::2]:
        ax.plot(cylinder[0], cylinder[1], np.full_like(angles, h), color="0.6", lw=0.4)
    for a in angles[::4]:
        ax.plot([3 * math.cos(a)] * 2, [3 * math.sin(a)] * 2, [heights[0], heights[-1]], color="0.6", lw=0.4)
    normal = np.array([math.sin(math.radians(30)), 0.0, math.cos(math.radians(30))])
    xs = np.linspace(-7, 7, 8)
    for x in xs:  # lines of the inclined plane x sin30 + z cos30 = 0
        ys = np.linspace(-7, 7, 2)
        ax.plot([x, x], ys, [-x * normal[0] / normal[2]] * 2, color="0.75", lw=0.4)
        ax.plot(xs, [x] * len(xs), -xs * normal[0] / normal[2], color="0.75", lw=0.4)


if __name__ == "__main__":
    sys.exit(main())
