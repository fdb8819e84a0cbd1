"""The ``vrfillet`` command: laws listing, spine of a STEP part's edge, law parsing."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import cadquery as cq
import numpy as np
import pytest

import cq_vrfillet as vr
from cq_vrfillet.cli import main, parse_law
from cq_vrfillet.errors import LawError


def test_parse_law_builds_each_family():
    assert parse_law("arc_length:2.0")(math.pi / 2) == pytest.approx(2.0 / (math.pi / 2))
    assert parse_law("power:1.0:1.4")(0.5) == pytest.approx(1.0 / 0.5 ** 1.4)
    assert parse_law("chord:3", r_max=10).r_max == pytest.approx(10.0)


@pytest.mark.parametrize("spec, message", [("bogus:1", "unknown law"), ("power:1", "power:C:P"),
                                            ("constant:x", "constant:x"), ("arc_length:-1", "L must be")])
def test_parse_law_names_what_is_wrong(spec, message):
    with pytest.raises(LawError, match=message):
        parse_law(spec)


def test_spine_of_a_step_box_edge(tmp_path, capsys):
    """A box 10 x 6 x 4 written to STEP: the spine of a 90° edge with r = L/θ sits at
    offset r from both faces, r = 2L/π, over the edge's whole length."""
    path = tmp_path / "box.step"
    box = cq.Workplane().box(10, 6, 4)
    cq.exporters.export(box, str(path))
    shape = cq.importers.importStep(str(path)).val()
    index = next(i for i, e in enumerate(shape.Edges()) if abs(e.Length() - 6.0) < 1e-9)
    csv_path = tmp_path / "spine.csv"
    assert main(["spine", str(path), "--edge", str(index), "--law", "arc_length:1.0", "--csv", str(csv_path)]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["convex"] is True
    assert summary["closed"] is False
    assert summary["length"] == pytest.approx(6.0, abs=1e-6)
    assert summary["radius"] == pytest.approx([2 / math.pi] * 2, abs=1e-12)
    samples = np.loadtxt(csv_path, delimiter=",", skiprows=1)
    assert samples.shape[0] == summary["samples"] and samples.shape[1] == 9


def test_spine_reports_bad_edge_index(tmp_path, capsys):
    path = tmp_path / "box.step"
    cq.exporters.export(cq.Workplane().box(1, 1, 1), str(path))
    assert main(["spine", str(path), "--edge", "99", "--law", "constant:0.1"]) == 2
    assert "out of range" in capsys.readouterr().err


def test_console_script_laws_runs():
    out = subprocess.run([sys.executable, "-m", "cq_vrfillet.cli", "laws", "--theta", "1.0"],
                         capture_output=True, text=True, check=True).stdout
    rows = json.loads(out)
    assert {row["law"] for row in rows} >= {"arc_length(L=1)", "chord(W=1)"}
    arc = next(row for row in rows if row["law"] == "arc_length(L=1)")
    assert arc["r"]["1"] == pytest.approx(1.0)


def test_fillet_then_check_a_step_box(tmp_path, capsys):
    """`vrfillet fillet` on a STEP box's four vertical edges with a chord law, then
    `vrfillet check --law` on the result: valid, the removed volume of four 90° blends
    (r = W / (2 sin(π/4))), tangent boundaries, and the law kept on every blend face."""
    source, target = tmp_path / "box.step", tmp_path / "filleted.step"
    cq.exporters.export(cq.Workplane().box(20, 20, 5), str(source))
    assert main(["fillet", str(source), "--edges", "|Z", "--law", "chord:3", "-o", str(target)]) == 0
    summary = json.loads(capsys.readouterr().out)
    r = 3 / (2 * math.sin(math.pi / 4))
    assert summary["valid"] and summary["edges"] == 4
    assert summary["volume"]["after"] == pytest.approx(2000 - 4 * (1 - math.pi / 4) * r * r * 5, rel=1e-8)
    assert main(["check", str(target), "--law", "chord:3"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] and report["law"]["blend_faces"] == 4
    assert report["law"]["worst"] < 1e-7
    # the same part judged against a law it does not follow fails the check
    assert main(["check", str(target), "--law", "chord:3.1"]) == 1
    capsys.readouterr()


def test_check_measures_the_laws_the_file_names(tmp_path, capsys):
    """`vrfillet fillet` names each blend face of its output by its law, so `vrfillet
    check` measures the law without being told it: four residuals against chord(W=3),
    within 1e-7.  The same file with its faces' names changed to chord(W=3.3) fails the
    check (exit 1) on the law alone: residual 0.3 / 3 on each face, edges tangent."""
    source, target = tmp_path / "box.step", tmp_path / "filleted.step"
    cq.exporters.export(cq.Workplane().box(20, 20, 5), str(source))
    assert main(["fillet", str(source), "--edges", "|Z", "--law", "chord:3", "-o", str(target)]) == 0
    capsys.readouterr()
    assert main(["check", str(target)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert [r["law_name"] for r in report["law_residuals"]] == ["chord(W=3)"] * 4
    assert report["ok"] and max(r["law"] for r in report["law_residuals"]) <= 1e-7
    renamed = tmp_path / "renamed.step"
    renamed.write_text(target.read_text().replace("chord(W=3.0)", "chord(W=3.3)"))
    assert main(["check", str(renamed)]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["counts"]["law_violations"] == 4 and report["counts"]["violations"] == 0
    assert [r["law"] for r in report["law_residuals"]] == pytest.approx([0.1] * 4, rel=1e-9)


def test_check_reads_a_step_file_of_another_system(capsys):
    """`vrfillet check` on 11752.stp, written by another system with colours on its faces'
    labels: it reads the part (it crashed in OCP's attribute lookup before), finds the
    part's own boundaries beyond the limits (a gap of 4.2e-3, exit 1) and no law named."""
    from pathlib import Path

    part = Path("/work/shared/parts/11752.stp")
    if not part.exists():
        pytest.skip(f"{part} not present")
    assert main(["check", str(part)]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["worst"]["gap"] == pytest.approx(4.2e-3, rel=0.05)
    assert report["law_residuals"] == [] and report["counts"]["edges"] > 2000


def test_fillet_reports_an_empty_selection(tmp_path, capsys):
    source = tmp_path / "box.step"
    cq.exporters.export(cq.Workplane().box(2, 2, 2), str(source))
    assert main(["fillet", str(source), "--edges", "%CIRCLE", "--law", "constant:0.2", "-o",
                 str(tmp_path / "x.step")]) == 2
    assert "selects no edge" in capsys.readouterr().err


def test_check_measures_each_blends_ball_against_its_base_faces(tmp_path, capsys, monkeypatch):
    """`vrfillet check` reports r·κ for every blend face: 0.5 on a post's rim of radius 2
    with a ball of radius 1 (ok), and 1/0.6 on the far-wall ring of test_ball_sides.py,
    written to STEP with the library's refusal switched off (exit 1: the ball cuts
    through the post, though every edge is tangent)."""
    from test_ball_sides import _far_wall_ring

    from cq_vrfillet import fillet as fillet_module
    from cq_vrfillet import laws
    from cq_vrfillet.edges import edge_surfaces

    good = tmp_path / "good.step"
    post = cq.Workplane().box(10, 10, 2).faces(">Z").workplane().circle(2).extrude(3)
    rim = [e for e in post.findSolid().Edges() if e.geomType() == "CIRCLE" and abs(e.Center().z - 4) < 1e-6]
    cq.exporters.export(cq.Workplane().add(cq.Shape.cast(vr.vr_fillet(post.findSolid(), rim, laws.constant(1.0)))),
                        str(good))
    assert main(["check", str(good)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] and report["ball_sides"]["worst"] == pytest.approx(0.5, abs=1e-8)
    assert [b["measured"] for b in report["ball_sides"]["blend_faces"]] == [14]

    selection = cq.Workplane().circle(0.6).extrude(3).edges(">Z")
    solid, edge = selection.findSolid().wrapped, selection.val().wrapped
    wrong = _far_wall_ring(edge_surfaces(solid, edge), 0.6, 1.0, 3.0)
    monkeypatch.setattr(fillet_module, "ring_spine", lambda *args, **kwargs: wrong)
    monkeypatch.setattr(fillet_module, "_check_ball_sides", lambda *args, **kwargs: None)
    bad = tmp_path / "bad.step"
    cq.exporters.export(cq.Workplane().add(cq.Shape.cast(vr.vr_fillet(solid, [edge], laws.constant(1.0)))), str(bad))
    assert main(["check", str(bad)]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["worst"]["gap"] <= 1e-7 and report["worst"]["angle"] <= 1e-6  # tangent all the same
    assert not report["ok"] and report["ball_sides"]["worst"] == pytest.approx(1.0 / 0.6, rel=1e-6)
