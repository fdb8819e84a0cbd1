"""Draw every solution of the three worked examples of the cluster-merging paper.

Run: ``python examples/planar_examples.py``. Writes ``docs/img/planar_example{1,2,3}.png``
and copies to ``out/``. Each panel shows cluster 1 (blue), cluster 2 translated by the
solution's d (green), the shared line (grey) and the tangent circle (red), titled with
the orientation signs, d and the signed radius.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from cq_vrfillet.planar import (  # noqa: E402
    Cycle,
    ParallelRaysError,
    Ray,
    cycle_tangent_to_rays,
    merge_translational,
    solution_edges,
)

ROOT = Path(__file__).resolve().parent.parent
SQRT2, SQRT3 = math.sqrt(2.0), math.sqrt(3.0)


def prop8_ray(theta_deg: float, x0: float, y0: float) -> Ray:
    """The paper's Proposition 8: the ray at angle theta (degrees) through (x0, y0)."""
    t = math.radians(theta_deg)
    return Ray(-math.sin(t), -math.cos(t), x0 * math.sin(t) + y0 * math.cos(t))


def example1() -> tuple[Ray, list, list]:
    """L(LL,LL): angles 120 and 60 through (0, -10); 70 and 40 through (0, -5)."""
    return (
        Ray(0.0, 1.0, 0.0),
        [prop8_ray(120.0, 0.0, -10.0), prop8_ray(60.0, 0.0, -10.0)],
        [prop8_ray(70.0, 0.0, -5.0), prop8_ray(40.0, 0.0, -5.0)],
    )


def example2() -> tuple[Ray, list, list]:
    """L(CL,CL) built from the text's description (docs/planar.md explains the choice)."""
    c1 = Cycle(0.0, 7.5 - 40.0 * SQRT3, 15.0)
    c3 = Cycle(0.0, 22.5 * SQRT2, 20.0)
    l2 = Ray(SQRT3 / 2.0, 0.5, -c1.r - 0.5 * c1.y)  # tangent to C1, C1 on its right
    l4 = Ray(-1.0 / SQRT2, 1.0 / SQRT2, -c3.r - c3.y / SQRT2)  # tangent to C3
    return Ray(0.0, 1.0, 0.0), [c1, l2.offset(-25.0)], [c3, l4.offset(-30.0)]


def example3() -> tuple[Ray, list, list]:
    """L(CC,CC): C2 and C4 enlarged by 3."""
    return (
        Ray(0.0, 1.0, 0.0),
        [Cycle(0.0, 110.0, 10.0), Cycle(-8.0, 75.0, 18.0)],
        [Cycle(0.0, 22.0, 10.0), Cycle(35.0, 30.0, 18.0)],
    )


def draw(name: str, title: str, shared: Ray, cluster1: list, cluster2: list, columns: int) -> Path:
    """One panel per solution; returns the PNG path under docs/img."""
    result = merge_translational(shared, cluster1, cluster2)
    solutions = result.solutions
    rows = max(1, math.ceil(len(solutions) / columns))
    fig, axes = plt.subplots(rows, columns, figsize=(3.2 * columns, 3.2 * rows), squeeze=False)
    colours = ["0.6", "tab:blue", "tab:blue", "tab:green", "tab:green", "tab:red"]
    for ax, sol in zip(axes.flat, solutions):
        prims = solution_edges(sol, cluster1 + cluster2, shared=shared, moving=[False, False, True, True])
        xs, ys = [sol.center[0]], [sol.center[1]]
        for (what, data), colour in zip(prims, colours):
            if what == "line":
                (x1, y1), (x2, y2) = data
                ax.plot([x1, x2], [y1, y2], color=colour, lw=1.0)
            else:
                x, y, r = data
                if r == 0.0:
                    ax.plot([x], [y], "o", color=colour, ms=3)
                else:
                    ax.add_patch(plt.Circle((x, y), abs(r), fill=False, color=colour, lw=1.4 if colour == "tab:red" else 1.0))
                xs += [x - abs(r), x + abs(r)]
                ys += [y - abs(r), y + abs(r)]
        ux, uy = shared.direction
        placed = cluster1 + [e.translated(sol.d * ux, sol.d * uy) for e in cluster2]
        for first, second in (placed[:2], placed[2:]):
            if isinstance(first, Ray) and isinstance(second, Ray):
                try:  # a cycle of radius 0 tangent to both rays is their common point
                    corner = cycle_tangent_to_rays(first, second, 0.0)
                except ParallelRaysError:
                    continue
                if math.hypot(corner.x - sol.center[0], corner.y - sol.center[1]) < 20 * abs(sol.radius) + 50:
                    xs.append(corner.x)
                    ys.append(corner.y)
        pad = 0.08 * max(max(xs) - min(xs), max(ys) - min(ys), 1.0)
        ax.set_xlim(min(xs) - pad, max(xs) + pad)
        ax.set_ylim(min(ys) - pad, max(ys) + pad)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=6)
        signs = "".join("+" if s > 0 else "-" for s in sol.signs)
        ax.set_title(f"{signs}  d={sol.d:.3f}  r={sol.radius:.3f}", fontsize=7)
    for ax in list(axes.flat)[len(solutions):]:
        ax.axis("off")
    fig.suptitle(f"{title}: {len(solutions)} solutions ({result.case})", fontsize=10)
    fig.tight_layout()
    path = ROOT / "docs" / "img" / f"planar_{name}.png"
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def main() -> None:
    out = ROOT / "out"
    out.mkdir(exist_ok=True)
    paths = [
        draw("example1", "Example 1, L(LL,LL)", *example1(), columns=4),
        draw("example2", "Example 2, L(CL,CL), from the description", *example2(), columns=5),
        draw("example3", "Example 3, L(CC,CC)", *example3(), columns=8),
    ]
    for path in paths:
        shutil.copy(path, out / path.name)
        print(path.relative_to(ROOT))


if __name__ == "__main__":
    main()
