"""The stage profile of ``benchmarks/stages.py`` measures what it says: its stages are
functions vr_fillet reaches, disjoint (their times add up to at most the call's), the
insertion's parts lie inside the insertion, and the timers leave vr_fillet's result and
its modules as they were."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pytest

from cq_vrfillet import laws
from cq_vrfillet.fillet import vr_fillet
from cq_vrfillet.volumes import volume

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import stages  # noqa: E402
import vs_occt  # noqa: E402


@pytest.mark.parametrize("name", ["box edge", "cylinder top ring", "cylinder on 30° plate"])
def test_the_stages_are_disjoint_parts_of_the_call(name):
    case = next(c for c in vs_occt.CASES if c.name == name)
    solid, edges = case.prepare()
    law = laws.constant(case.radius)
    plain = vr_fillet(solid, edges, law)
    every = stages.STAGES + stages.INSERTION_PARTS
    originals = {(module, fn): getattr(importlib.import_module(module), fn) for _, module, names in every
                 for fn in names}
    profile = stages.profile_case(case, repeats=2)
    for (module, fn), original in originals.items():  # put back as they were
        assert getattr(importlib.import_module(module), fn) is original
    assert set(stages.VERIFY) <= set(stages.COLUMNS)  # the result's checks are columns of the table
    top = [stage for stage, _, _ in stages.STAGES]
    assert profile["other"] >= 0.0  # no stage counted inside another's time
    assert sum(profile[stage] for stage in top) <= profile["total"] * (1 + 1e-9)
    assert sum(profile[part] for part, _, _ in stages.INSERTION_PARTS) <= profile["insertion"]
    for stage in ("spine", "surface", "insertion", "continuity", "tolerance"):
        assert profile[stage] > 0.0, stage  # reached on every case
    assert profile["fit"] > 0.0  # a straight fit, a ring's curves or the 7-D fit
    assert profile["py_calls"] > 1000 and profile["c_calls"] > 1000
    with stages.StageTimers(every):
        timed = vr_fillet(solid, edges, law)
    assert volume(timed) == pytest.approx(volume(plain), rel=1e-12)
