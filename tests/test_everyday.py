"""Everyday CadQuery parts with the selections their users fillet, against OCCT's fillet.

The whole catalogue runs in ``benchmarks/everyday.py``; here the parts whose selection
holds seams and smooth edges (``edges()`` of parts with holes, rounds and cylinders),
which were refused before session 26 (the loft whose mitres killed the process is
``tests/test_fillet.py``'s).  Each result is valid, meets its faces within the continuity limits, and removes (or
adds) OCCT's volume to 1e-7 of the change.  Where OCCT's own blends are the looser ones
(a countersink, crossing holes, pipes, a drafted block: its boundaries open by 1e-5 to
5e-4) the benchmark prints both.
"""

from __future__ import annotations

import pytest
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet

from everyday_parts import PARTS

import cq_vrfillet as vr
from cq_vrfillet import laws
from cq_vrfillet.check import continuity
from cq_vrfillet.topology import volume

CHECKED = ["plate with a hole, every edge", "rounded plate with holes, every edge", "slotted plate, every edge",
           "round boss, every edge", "tube, every edge", "flange, every edge", "cylinder, every edge",
           "hex nut, every edge", "revolved step, every edge", "shelled box, every edge",
           "counterbore grid, every edge", "cup, every edge", "row of slots, every edge",
           "boss with a hole, every edge", "partial revolution, every edge", "bracket with holes, every edge",
           "T-slot extrusion, every edge", "flanged tube, every edge"]


@pytest.mark.parametrize("name", CHECKED)
def test_an_everyday_selection_is_occts_fillet(name):
    part = next(p for p in PARTS if p.name == name)
    picked = part.pick(part.part())
    solid = picked.findSolid().wrapped
    edges = [e.wrapped for e in picked.vals()]
    before = volume(solid)
    ours = vr.vr_fillet(solid, edges, laws.constant(part.radius))
    occt = BRepFilletAPI_MakeFillet(solid)
    for edge in edges:
        occt.Add(part.radius, edge)
    theirs = occt.Shape()
    assert BRepCheck_Analyzer(ours).IsValid() and BRepCheck_Analyzer(theirs).IsValid()
    change = before - volume(theirs)
    assert abs(volume(ours) - volume(theirs)) <= 1e-7 * abs(change)
    assert continuity(ours).ok
    assert volume(solid) == before
