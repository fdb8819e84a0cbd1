"""The radius law recorded on blend faces: in memory, in a STEP file's face names, and
measured by the continuity check (records.py, laws.from_record)."""

from __future__ import annotations

import math
import re

import cadquery as cq
import numpy as np
import pytest
from OCP.Interface import Interface_Static
from test_fillet import cylinder_on_plate_ring

import cq_vrfillet as vr
from cq_vrfillet import laws, records
from cq_vrfillet.check import continuity
from cq_vrfillet.errors import LawError, StepFileError

NAMED = [
    laws.constant(0.5), laws.constant(2.0, r_max=3.0), laws.arc_length(1.0), laws.arc_length(1.0, r_max=6.0),
    laws.circular_area(2.0), laws.circular_area(0.7, eps=0.05), laws.area(0.3), laws.range_distance(1.1),
    laws.circular_distance(0.7, r_max=4.0), laws.power(1.0, 1.4), laws.power(3.0, -1.0, eps=0.05),
    laws.power(0.1 + 0.2, 1.0 / 3.0), laws.chord(1.5), laws.chord(3.0, r_max=9.0),
]


@pytest.mark.parametrize("law", NAMED, ids=lambda law: law.name)
def test_each_named_law_is_made_again_from_its_record(law):
    """The record names the constructor and its exact parameters (a float such as
    0.1 + 0.2 too): the law made from it has the same record, name, c and ε, and the
    same r(θ) and dr/dθ, bit for bit, at 97 angles over (0, π)."""
    again = laws.from_record(law.record)
    assert again.record == law.record and again.name == law.name
    assert (again.c, again.eps) == (law.c, law.eps)
    theta = np.linspace(0.0, math.pi, 99)[1:-1]
    assert np.array_equal(again(theta), law(theta))
    assert np.array_equal(again.dr(theta), law.dr(theta))


def test_a_law_of_its_own_f_has_no_record():
    assert laws.RadiusLaw(1.0, lambda theta: theta ** 2).record is None


@pytest.mark.parametrize("text, message", [
    ("spiral(L=1.0)", "not a radius law record"), ("arc_length(W=1.0)", "arc_length takes L="),
    ("power(c=1.0)", "power takes c=, p="), ("chord(W=one)", "no number"), ("chord W=1", "not a radius law record"),
    ("chord(W=1.0, eps=0.1, r_max=2)", "chord takes W="), ("arc_length(L=-1.0)", "L must be finite and > 0"),
])
def test_a_bad_record_is_refused_by_name(text, message):
    with pytest.raises(LawError, match=re.escape(message)):
        laws.from_record(text)


def _box(law=laws.chord(3.0)):
    return cq.Workplane().box(20, 20, 5).edges("|Z").vrfillet(law).val()


def test_vr_fillet_records_its_law_and_the_check_measures_it():
    """The four blends of a box's vertical edges with chord(W=3) carry their law: the
    check measures |r − law(θ)| / r on each (a few 1e-15 here, θ = π/2 all along), and
    the 30° plate's ring with arc_length(L=1, r_max=6) over θ from about 1.0 to 2.1
    within the law limit; faces made otherwise (OCCT's fillet) record nothing."""
    report = continuity(_box())
    assert [r.law_name for r in report.law_residuals] == ["chord(W=3)"] * 4
    assert max(r.law for r in report.law_residuals) <= 1e-12 and report.ok
    assert all(r.theta[0] == pytest.approx(math.pi / 2, abs=1e-9) for r in report.law_residuals)

    law = laws.arc_length(1.0, r_max=6.0)
    wp = cylinder_on_plate_ring()
    ring = continuity(vr.vr_fillet(wp.findSolid(), wp.vals(), law))
    (residual,) = ring.law_residuals
    assert residual.law <= 1e-7 and ring.ok
    assert residual.theta[1] - residual.theta[0] > 0.5  # a law really varying along the blend
    assert residual.radius == pytest.approx((float(law(residual.theta[1])), float(law(residual.theta[0]))),
                                            rel=1e-7)
    assert continuity(cq.Workplane().box(20, 20, 5).edges("|Z").fillet(2.0).val()).law_residuals == ()


def test_a_recorded_law_the_blends_do_not_keep_fails_the_check():
    """Recording chord(W=3.3) on blends made with chord(W=3): each residual is the radii's
    relative difference |r − law(θ)| / r = 0.3 / 3 (r = W / (2 sin(θ/2)) at θ = π/2);
    the report is not ok, the four faces are its law violations, and recording the true
    law mends it."""
    box = _box()
    blends = [box.Faces()[r.face] for r in continuity(box).law_residuals]
    records.record_law(blends, laws.chord(3.3))
    wrong = continuity(box)
    assert [r.law for r in wrong.law_residuals] == pytest.approx([0.3 / 3.0] * 4, rel=1e-12)
    assert not wrong.ok and len(wrong.law_violations) == 4
    assert wrong.worst_gap <= 1e-7 and wrong.worst_angle <= 1e-6  # tangent all the same
    assert wrong.to_dict()["counts"]["law_violations"] == 4
    records.record_law(blends, laws.chord(3.0))
    assert continuity(box).ok


def test_a_step_file_keeps_each_blends_law(tmp_path):
    """export_step names each blend face by its law in the file (plain STEP: other
    readers see the same solid); import_step reads the solid back, valid, with the
    same volume, and the check measures the same residuals on the same faces."""
    box = _box()
    path = tmp_path / "box.step"
    assert vr.export_step(cq.Workplane().add(box), path) == 4
    names = re.findall(r"ADVANCED_FACE\('([^']*)'", path.read_text())
    assert sorted(names)[-4:] == ["cq_vrfillet law: chord(W=3.0)"] * 4 and names.count("") == len(names) - 4
    back = vr.import_step(path)
    assert back.isValid() and len(back.Faces()) == len(box.Faces())
    assert back.Volume() == pytest.approx(box.Volume(), rel=1e-12)
    assert cq.importers.importStep(str(path)).val().Volume() == pytest.approx(box.Volume(), rel=1e-12)
    before, after = continuity(box), continuity(back)
    assert [r.face for r in after.law_residuals] == [r.face for r in before.law_residuals]
    assert [r.law for r in after.law_residuals] == pytest.approx([r.law for r in before.law_residuals], abs=1e-12)
    assert after.ok


def test_a_law_without_a_record_is_kept_in_memory_only(tmp_path):
    """A law of its own f is measured on the faces vr_fillet made, but a STEP file names
    none of them (it has no text), and the faces read back record no law."""
    own = laws.RadiusLaw(1.5, lambda theta: np.ones_like(theta), name="own")
    box = cq.Workplane().box(20, 20, 5).edges("|Z").vrfillet(own).val()
    assert [r.law_name for r in continuity(box).law_residuals] == ["own"] * 4
    path = tmp_path / "own.step"
    assert vr.export_step(box, path) == 0
    assert continuity(vr.import_step(path)).law_residuals == ()


def test_step_files_leave_occts_settings_as_they_were(tmp_path):
    """Writing and reading turn OCCT's sub-shape names on for themselves and put the
    global settings back, also when the write fails (StepFileError, the path named)."""
    keys = ("write.stepcaf.subshapes.name", "read.stepcaf.subshapes.name")
    vr.export_step(_box(), tmp_path / "first.step")  # the settings exist from here on
    before = [Interface_Static.IVal_s(key) for key in keys]
    vr.import_step(tmp_path / "first.step")
    missing = tmp_path / "no such folder" / "box.step"
    with pytest.raises(StepFileError, match="no such folder"):
        vr.export_step(_box(), missing)
    assert [Interface_Static.IVal_s(key) for key in keys] == before == [0, 0]


def test_bad_step_input_is_named(tmp_path):
    broken = tmp_path / "broken.step"
    broken.write_text("ISO-10303-21;\nnot a step file\n")
    with pytest.raises(StepFileError, match="broken.step"):
        vr.import_step(broken)
    with pytest.raises(StepFileError, match="expected a shape"):
        vr.export_step("box", tmp_path / "x.step")
    good = tmp_path / "box.step"
    vr.export_step(_box(), good)
    good.write_text(good.read_text().replace("cq_vrfillet law: chord(W=3.0)", "cq_vrfillet law: chord(W=x)"))
    with pytest.raises(StepFileError, match=r"names no law .*chord\(W=x\)"):
        vr.import_step(good)


def test_build123d_parts_keep_their_laws_too(tmp_path):
    """A build123d Part filleted in algebra mode: its four blends record chord(W=3), and
    export_step names the four."""
    import build123d as bd

    from cq_vrfillet.build123d import vr_fillet

    part = vr_fillet(bd.Box(20, 20, 5).edges().filter_by(bd.Axis.Z), laws.chord(3.0))
    report = continuity(part)
    assert [r.law_name for r in report.law_residuals] == ["chord(W=3)"] * 4 and report.ok
    assert vr.export_step(part, tmp_path / "part.step") == 4


def test_a_step_file_of_another_system_reads_as_cadquery_reads_it():
    """11752.stp, written by another CAD system with colours on its faces' labels (OCP's
    FindAttribute crashed on those before it was asked whether they hold a name): the
    same solid as CadQuery's reader gives, 1018 faces, the same volume, no law named."""
    from pathlib import Path

    part = Path("/work/shared/parts/11752.stp")
    if not part.exists():
        pytest.skip(f"{part} not present")
    ours, theirs = vr.import_step(part), cq.importers.importStep(str(part)).val()
    assert len(ours.Faces()) == len(theirs.Faces()) == 1018
    assert ours.Volume() == pytest.approx(theirs.Volume(), rel=1e-12)
    assert not any(records.recorded_law(face) for face in ours.Faces())
