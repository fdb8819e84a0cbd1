"""vr_fillet on a real part: 11752.stp (1018 faces, 2161 edges, written by another CAD system).

Hole rims (a plane against a perpendicular cylinder) and sharp plane/plane edges are
filleted in the imported solid.  Each result must be a valid solid whose blends meet
their faces within the continuity limits, survive a STEP round trip, and move material
the way the edge's convexity says; for a rim, exactly the ring Pappus's theorem gives.  (OCCT's own fillet of these rims returns a solid
whose volume is 5177 mm³ too large; see docs/performance.md.)
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import pytest

import cadquery as cq
import cq_vrfillet as vr
from cq_vrfillet import laws
from cq_vrfillet.check import blend_faces, continuity
from cq_vrfillet.edges import edge_surfaces, faces_of_edge
from cq_vrfillet.revolved import RingCurves
from cq_vrfillet.topology import faces_volume, subshapes, volume

PART = Path("/work/shared/parts/11752.stp")
GAP, ANGLE = 1e-7, 1e-6


@pytest.fixture(scope="module")
def part():
    if not PART.exists():
        pytest.skip(f"{PART} not present")
    return cq.importers.importStep(str(PART)).val()


def _rims(part, count, apart=True, convex=None):
    """Closed circles between a plane and a cylinder perpendicular to it (hole or boss
    rims), of the given convexity if one is given; with ``apart``, none sharing a face
    with one chosen before (two rims of one narrow annulus are closer than two fillets
    of r = 0.3 are wide)."""
    rims, faces = [], []
    for edge in part.Edges():
        if edge.geomType() != "CIRCLE" or not edge.IsClosed():
            continue
        setup = edge_surfaces(part.wrapped, edge.wrapped)
        kinds = {type(setup.P).__name__, type(setup.Q).__name__}
        if kinds != {"Plane", "Cylinder"} or edge.radius() <= 1.0 or convex not in (None, setup.convex):
            continue
        mine = [setup.face_p, setup.face_q]
        if apart and any(f.IsSame(g) for f in mine for g in faces):
            continue
        rims.append(edge)
        faces += mine
        if len(rims) == count:
            break
    return rims


def pappus_change(rims, records, r: float) -> float:
    """The volume constant-radius ring fillets of plane/cylinder rims move, by Pappus's
    theorem: each section r²(1 − π/4) turned about the axis at its centroid's radius,
    removed at a convex rim and added at a concave one."""
    spandrel = r * r * (1.0 - math.pi / 4.0)
    offset = (10.0 - 3.0 * math.pi) / (3.0 * (4.0 - math.pi)) * r  # the section's centroid from the corner
    expected = 0.0
    for edge, record in zip(rims, records):  # records come in the caller's order
        rel = record.spine.points - record.fit.origin
        spine_radius = float(np.linalg.norm(rel - np.outer(rel @ record.fit.axis, record.fit.axis), axis=1).mean())
        outside = spine_radius > edge.radius()  # the ball outside the cylinder
        centroid = edge.radius() + offset if outside else edge.radius() - offset
        expected += (-1.0 if record.convex else 1.0) * 2.0 * math.pi * centroid * spandrel
    return expected


def _volume_change(before, after, near):
    """Volume of ``after`` less ``before``, each summed face by face about one point near
    the change (``topology.faces_volume``): the faces far away nearly cancel, where the
    difference of two whole adaptive volumes of this 4.6e6 mm³ part is only good to
    about 1e-2 mm³."""
    from OCP.TopAbs import TopAbs_FACE

    return (faces_volume(subshapes(after, TopAbs_FACE), near)
            - faces_volume(subshapes(before, TopAbs_FACE), near))


def test_hole_rims_remove_the_ring_pappus_gives(part, tmp_path):
    """Three rims in one call: a valid solid with three ring blends, each rim removing the
    ring Pappus's theorem gives for the section r²(1 − π/4) about the axis (to 2e-5),
    the blends within the continuity limits, and the same solid after a STEP round trip."""
    rims = _rims(part, 3, convex=True)
    assert len(rims) == 3
    r = 0.3
    records = []
    result = cq.Shape.cast(vr.vr_fillet(part, rims, laws.constant(r), records=records))
    assert result.isValid() and len(result.Faces()) == len(part.Faces()) + 3
    assert len(blend_faces(result)) == 3 and all(isinstance(rec.fit, RingCurves) for rec in records)
    assert all(record.convex for record in records)
    expected = pappus_change(rims, records, r)
    change = _volume_change(part.wrapped, result.wrapped, np.array(rims[0].Center().toTuple()))
    # measured 4e-6: the 1018 faces on either side, summed about one rim, do not cancel to
    # the last digit (each rim alone, about its own centre, meets Pappus to 1e-8)
    assert change == pytest.approx(expected, rel=2e-5)
    faces, edges = result.Faces(), result.Edges()
    report = continuity(result, edges=[edges.index(x) for i in blend_faces(result) for x in faces[i].Edges()])
    assert report.worst_gap <= GAP and report.worst_angle <= ANGLE
    path = tmp_path / "rims.step"
    cq.exporters.export(cq.Workplane().add(result), str(path))
    back = cq.importers.importStep(str(path)).val()
    assert back.isValid() and len(back.Faces()) == len(result.Faces())
    assert volume(back.wrapped) == pytest.approx(volume(result.wrapped), rel=1e-7)


def test_rims_closer_than_their_fillets_are_refused_by_name(part):
    """Two rims of one annulus 0.5 wide (a bore's and its counterbore's, 11752.stp's
    edges 2 and 3) with fillets 0.3 wide each: the blends would overlap on the annulus.
    The call raises OverlapError (a BallFitError) naming both edges, instead of
    returning a solid whose blends cross; each alone fits."""
    edges = part.Edges()
    pair = [edges[2], edges[3]]
    annulus = [f for f in faces_of_edge(part.wrapped, pair[0].wrapped)
               if any(f.IsSame(g) for g in faces_of_edge(part.wrapped, pair[1].wrapped))]
    assert len(annulus) == 1  # the two rims bound one plane face
    assert abs(pair[1].radius() - pair[0].radius()) < 2 * 0.3  # narrower than two fillets
    with pytest.raises(vr.OverlapError, match=r"edge 2 .* and edge 3 "):
        vr.vr_fillet(part, pair, laws.constant(0.3))
    for edge in pair:
        assert cq.Shape.cast(vr.vr_fillet(part, [edge], laws.constant(0.3))).isValid()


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


def test_a_rim_round_a_turned_hexagon_is_refused_at_its_corners(part):
    """11752.stp's edge 750: a 60° arc of a turned hexagon's rim, between its cylinder
    (radius 7.33, the hexagon's corners lying on it) and the circular segment beyond one
    flat.  Its tangent chain runs round the six arcs, each against another segment face,
    and at each join two of the hexagon's sides meet the rim too: five faces at the
    vertex, whose corners the blend would cut.  CornerError names the vertex and the
    count (the call used to sew the result into one shell too many, a TopologyError
    saying only that); the part is untouched."""
    before = volume(part.wrapped)
    edge = part.Edges()[750]
    assert edge.geomType() == "CIRCLE" and abs(edge.radius() - 7.332348) < 1e-5
    with pytest.raises(vr.CornerError, match=r"edge 750 .* passes the vertex at \[-587\.6925, -6\.35, -55\.071326\], "
                                             r"where 5 faces meet"):
        vr.vr_fillet(part, [edge], laws.constant(0.2))
    assert volume(part.wrapped) == before


def test_a_march_past_a_face_end_grows_its_step_again(part):
    """11752.stp's edge 1141 (1.0 long, between a cylinder and a B-spline face): the
    march reaches the face's end with its step halved to about 1e-6 and goes on past it
    for the margin (0.2).  That overshoot used to keep the small step, 291 289 samples
    and a minute of march before a fit of them all; it grows its step again where the
    tangent turns little, as the march does, and stays within the samples' budget.  The
    spine still runs the margin past both ends: longer than the edge by about 0.4."""
    edge = part.Edges()[1141]
    setup = edge_surfaces(part, edge)
    spine = vr.march_spine(setup.P, setup.Q, laws.constant(0.2), edge.wrapped, margin=0.2, max_turn=math.radians(10))
    length = float(np.linalg.norm(np.diff(spine.points, axis=0), axis=1).sum())
    assert len(spine) < 1000
    assert length > edge.Length() + 0.3
