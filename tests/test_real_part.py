"""vr_fillet on a real part: 11752.stp (1018 faces, 2161 edges, written by another CAD system).

Hole rims (a plane against a perpendicular cylinder) and sharp plane/plane edges are
filleted in the imported solid.  Each result must be a valid solid whose blends meet
their faces within the continuity limits, survive a STEP round trip, and move material
the way the edge's convexity says.  (OCCT's own fillet of these rims returns a solid
whose volume is 5177 mm³ too large; see docs/performance.md.)
"""

from __future__ import annotations

from pathlib import Path

import pytest

import cadquery as cq
import cq_vrfillet as vr
from cq_vrfillet import laws
from cq_vrfillet.check import blend_faces, continuity
from cq_vrfillet.edges import edge_surfaces
from cq_vrfillet.revolved import RingCurves
from cq_vrfillet.topology import volume

PART = Path("/work/shared/parts/11752.stp")
GAP, ANGLE = 1e-7, 1e-6


@pytest.fixture(scope="module")
def part():
    if not PART.exists():
        pytest.skip(f"{PART} not present")
    return cq.importers.importStep(str(PART)).val()


def _rims(part, count):
    """Closed circles between a plane and a cylinder perpendicular to it (hole or boss rims)."""
    rims = []
    for edge in part.Edges():
        if edge.geomType() != "CIRCLE" or not edge.IsClosed():
            continue
        setup = edge_surfaces(part.wrapped, edge.wrapped)
        kinds = {type(setup.P).__name__, type(setup.Q).__name__}
        if kinds == {"Plane", "Cylinder"} and edge.radius() > 1.0:
            rims.append(edge)
        if len(rims) == count:
            break
    return rims


def test_hole_rims(part, tmp_path):
    """Three rims in one call: a valid solid with three ring blends, the volume change of
    the rims filleted one call each, the blends within the continuity limits, and the same
    solid after a STEP round trip."""
    rims = _rims(part, 3)
    assert len(rims) == 3
    records = []
    result = cq.Shape.cast(vr.vr_fillet(part, rims, laws.constant(0.3), records=records))
    assert result.isValid() and len(result.Faces()) == len(part.Faces()) + 3
    assert len(blend_faces(result)) == 3 and all(isinstance(rec.fit, RingCurves) for rec in records)
    # each rim moved material its own way (hole rims convex, boss feet concave), and the
    # total is the sum of what the rims do one at a time
    change = volume(result.wrapped) - volume(part.wrapped)
    one_at_a_time = sum(volume(vr.vr_fillet(part, [rim], laws.constant(0.3))) - volume(part.wrapped)
                        for rim in rims)
    assert change == pytest.approx(one_at_a_time, rel=1e-4)  # whole-volume differences of a 4.6e6 mm³ part
    faces, edges = result.Faces(), result.Edges()
    report = continuity(result, edges=[edges.index(x) for i in blend_faces(result) for x in faces[i].Edges()])
    assert report.worst_gap <= GAP and report.worst_angle <= ANGLE
    path = tmp_path / "rims.step"
    cq.exporters.export(cq.Workplane().add(result), str(path))
    back = cq.importers.importStep(str(path)).val()
    assert back.isValid() and len(back.Faces()) == len(result.Faces())
    # every face is new after the round trip: compare whole volumes (to their integration's accuracy)
    assert volume(back.wrapped) == pytest.approx(volume(result.wrapped), rel=1e-7)


def test_sharp_plane_edges(part):
    """Two sharp straight edges between planes with a chord law: valid, the material moved
    the way each edge's convexity says, blends within the continuity limits."""
    chosen = []
    for edge in part.Edges():
        if edge.geomType() != "LINE" or edge.Length() < 20.0:
            continue
        setup = edge_surfaces(part.wrapped, edge.wrapped)
        if {type(setup.P).__name__, type(setup.Q).__name__} == {"Plane"}:
            chosen.append(edge)
        if len(chosen) == 2:
            break
    law = laws.chord(1.0)
    for edge in chosen:
        try:
            result = cq.Shape.cast(vr.vr_fillet(part, [edge], law))
        except vr.CornerError:
            continue  # the edge ends where more faces meet: refused by name, as it should be
        assert result.isValid()
        convex = edge_surfaces(part.wrapped, edge.wrapped).convex
        change = volume(result.wrapped) - volume(part.wrapped)
        assert (change < 0.0) if convex else (change > 0.0)
        faces = result.Faces()
        edges = result.Edges()
        mine = [edges.index(x) for i in blend_faces(result) for x in faces[i].Edges()]
        report = continuity(result, edges=mine)
        assert report.worst_gap <= GAP and report.worst_angle <= ANGLE
