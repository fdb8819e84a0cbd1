"""Plot the radius laws r(θ) and the arc length r·θ against θ (like Fig. 4 of the paper).

Top: the radius r(θ); bottom: the length r·θ of the cross-section arc from one contact
point to the other; both over 0.4 < θ < π/2.  Solid lines are the paper's laws
(c/θ^p for p = −1, 0, 1, 1.4, 2 and c/tan(θ/2)); dashed lines are the further laws of
:mod:`cq_vrfillet.laws` (chord, circular_area, area, circular_distance).

Every law is scaled so that r(π/2) = 1, the radius it would give on a right-angled box
edge, so the curves compare how each law reacts to the angle, not its constant.

Run:  .venv/bin/python examples/law_plots.py
Writes docs/img/laws_radius.png and out/laws_radius.png.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from cq_vrfillet import laws  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
THETA_MIN, THETA_MAX = 0.4, math.pi / 2


def law_set():
    """(label, law, dashed) for every curve, each constant chosen so that r(π/2) = 1."""
    half_pi = math.pi / 2
    paper = [
        ("c θ  (p = −1)", laws.power(1.0 / half_pi, -1.0)),
        ("c  (p = 0, constant)", laws.power(1.0, 0.0)),
        ("c / θ  (p = 1, arc length)", laws.power(half_pi, 1.0)),
        ("c / θ^1.4", laws.power(half_pi ** 1.4, 1.4)),
        ("c / θ²", laws.power(half_pi ** 2, 2.0)),
        ("c / tan(θ/2)  (range distance)", laws.range_distance(math.tan(half_pi / 2))),
    ]
    ours = [
        ("chord W", laws.chord(2.0 * math.sin(half_pi / 2))),
        ("circular area", laws.circular_area(half_pi / 2)),
        ("area", laws.area(math.tan(half_pi / 2) - half_pi / 2)),
        ("circular distance", laws.circular_distance(1.0 / math.cos(half_pi / 2))),
    ]
    return [(label, law, False) for label, law in paper] + [(label, law, True) for label, law in ours]


def main() -> Path:
    theta = np.linspace(THETA_MIN, THETA_MAX, 400)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 8.5), sharex=True)
    for label, law, dashed in law_set():
        if abs(law(math.pi / 2) - 1.0) > 1e-12:
            raise RuntimeError(f"{label}: r(pi/2) = {law(math.pi / 2)!r}, expected 1")
        radius = law(theta)
        style = "--" if dashed else "-"
        top.plot(theta, radius, style, label=label)
        bottom.plot(theta, radius * theta, style, label=label)
    top.set_yscale("log")
    top.set_ylabel("radius r(θ)   [r(π/2) = 1]")
    top.set_title("Radius laws r(θ) = c / f(θ)")
    bottom.set_ylabel("arc length r(θ)·θ")
    bottom.set_xlabel("θ, angle between the contact normals [rad]")
    bottom.set_xlim(THETA_MIN, THETA_MAX)
    for ax in (top, bottom):
        ax.grid(True, which="both", alpha=0.3)
    top.legend(fontsize=8, ncol=2)
    fig.tight_layout()

    target = ROOT / "docs" / "img" / "laws_radius.png"
    target.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(target, dpi=110)
    plt.close(fig)
    copy = ROOT / "out" / "laws_radius.png"
    copy.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(target, copy)
    print(f"wrote {target.relative_to(ROOT)} and {copy.relative_to(ROOT)}")
    return target


if __name__ == "__main__":
    main()
