"""The continuity check on OCCT's own fillets, on constructed defects and on a real STEP part.

Every number asserted here is measured from the B-rep: the check evaluates each face
through its pcurve of the edge, so a gap it reports is a gap between the two faces'
surfaces, not between a face and the edge curve.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import cadquery as cq
import pytest
from OCP.BRepAdaptor import BRepAdaptor_Curve
from OCP.BRepBuilderAPI import BRepBuilderAPI_Sewing

from cq_vrfillet.check import continuity, edge_index
from cq_vrfillet.cli import main
from cq_vrfillet.errors import SelectionError

PART_11752 = Path("/work/shared/parts/11752.stp")


# -- shapes ------------------------------------------------------------------------------
def cylinder_on_inclined_plate() -> cq.Solid:
    """A cylinder R 3 standing on a 4 mm plate inclined by 30° (union): one elliptic ring edge."""
    plate = cq.Workplane().box(40, 40, 4).val().rotate(cq.Vector(), cq.Vector(0, 1, 0), 30)
    cylinder = cq.Workplane().circle(3).extrude(12).val()
    return plate.fuse(cylinder).clean()


def two_cylinders() -> cq.Solid:
    """Cylinders R 3 (axis z) and R 2 (axis x) at right angles, united: two closed crossing curves."""
    big = cq.Workplane("XY").circle(3).extrude(10, both=True).val()
    small = cq.Workplane("YZ").circle(2).extrude(10, both=True).val()
    return big.fuse(small).clean()


def crossing_edges(solid: cq.Shape) -> list:
    """The edges of a union that are neither lines nor circles: the intersection curves."""
    return [e for e in solid.Edges() if e.geomType() not in ("LINE", "CIRCLE")]


def quad(corners) -> cq.Face:
    return cq.Face.makeFromWires(cq.Wire.makePolygon([cq.Vector(*p) for p in corners], close=True))


def sewn(faces, tolerance: float) -> cq.Shape:
    sewing = BRepBuilderAPI_Sewing(tolerance)
    for face in faces:
        sewing.Add(face.wrapped)
    sewing.Perform()
    return cq.Shape.cast(sewing.SewedShape())


def hinge(angle: float) -> cq.Shape:
    """Two unit squares sewn along x = 0, the second rising at ``angle`` (radians)."""
    flat = quad([(-1, 0, 0), (0, 0, 0), (0, 1, 0), (-1, 1, 0)])
    c, s = math.cos(angle), math.sin(angle)
    raised = quad([(0, 0, 0), (c, 0, s), (c, 1, s), (0, 1, 0)])
    return sewn([flat, raised], 1e-7)


def parameter_midpoint(edge: cq.Edge) -> cq.Vector:
    curve = BRepAdaptor_Curve(edge.wrapped)
    return cq.Vector(curve.Value(0.5 * (curve.FirstParameter() + curve.LastParameter())))


def assert_within_edge_tolerance(report) -> None:
    """Each pcurve image lies within the edge's tolerance of its 3-D curve, so the two
    images lie within twice it: a valid B-rep cannot show a larger gap."""
    for edge in report.edges:
        assert edge.max_gap <= 2.0 * edge.tolerance, edge


# -- OCCT's constant fillets -------------------------------------------------------------
def test_occt_box_fillet_plane_cylinder_boundaries_are_exact():
    solid = cq.Workplane().box(10, 8, 6).edges("|Z").fillet(2).val()
    report = continuity(solid)
    assert report.ok
    assert len(report.edges) == 8                         # 4 blends x 2 boundaries
    assert report.sharp == len(solid.Edges()) - 8 and not report.skipped
    for edge in report.edges:
        assert sorted(edge.surface_types) == ["cylinder", "plane"]
        assert edge.max_gap < 1e-12 and edge.max_angle < 1e-12
        # indices and midpoints follow shape.Edges()
        assert (parameter_midpoint(solid.Edges()[edge.index]) - cq.Vector(*edge.midpoint)).Length < 1e-12
        blend = solid.Faces()[edge.faces[edge.surface_types.index("cylinder")]]
        assert blend.geomType() == "CYLINDER"


def test_occt_ring_fillet_of_cylinder_on_inclined_plate():
    solid = cylinder_on_inclined_plate()
    (ring,) = crossing_edges(solid)
    filleted = solid.fillet(1.0, [ring])
    assert filleted.isValid()
    report = continuity(filleted)
    assert len(report.edges) == 2
    kinds = {tuple(sorted(e.surface_types)): e for e in report.edges}
    assert set(kinds) == {("bspline", "plane"), ("bspline", "cylinder")}
    on_plate, on_cylinder = kinds[("bspline", "plane")], kinds[("bspline", "cylinder")]
    # OCCT's approximated blend meets the plate to round-off, the cylinder only to ~1e-5
    # (measured 8.1e-6 and 2.5e-5 rad): above our 1e-7 / 1e-6 acceptance, as the issue says.
    assert on_plate.max_gap < 1e-9 and on_plate.max_angle < 1e-9
    assert 1e-7 < on_cylinder.max_gap < 1e-3
    assert 1e-6 < on_cylinder.max_angle < 1e-3
    assert report.worst_gap == on_cylinder.max_gap and report.worst_gap_edge == on_cylinder.index
    assert not report.ok and report.violations == (on_cylinder,)
    assert_within_edge_tolerance(report)
    assert [s.reason for s in report.skipped] == ["seam", "seam"]     # cylinder and blend seams
    loose = continuity(filleted, gap_limit=1e-3, angle_limit=1e-3)
    assert loose.ok and loose.worst_gap == report.worst_gap


def test_occt_fillet_of_two_crossing_cylinders():
    solid = two_cylinders()
    filleted = solid.fillet(0.5, crossing_edges(solid))
    assert filleted.isValid()
    report = continuity(filleted)
    cylinder_sides = [e for e in report.edges if "cylinder" in e.surface_types]
    between_blends = [e for e in report.edges if e.surface_types == ("bspline", "bspline")]
    assert len(cylinder_sides) >= 6 and between_blends
    # measured: gaps 7.6e-7 .. 3.0e-6, angles 1.0e-5 .. 5.5e-5 rad on the cylinder sides
    for edge in cylinder_sides:
        assert 0.0 < edge.max_gap < 1e-3
        assert 1e-6 < edge.max_angle < 1e-3
    for edge in between_blends:                           # OCCT's blend pieces join to round-off
        assert edge.max_gap < 1e-9 and edge.max_angle < 1e-9
    assert not report.ok
    assert_within_edge_tolerance(report)


def test_edges_continuity_through_the_adjacency_maps_measures_as_continuity_does():
    """The path vr_fillet's last check takes (edges and their faces from the result's
    cached maps) and the public one (the shape mapped anew) give the same report on
    OCCT's fillet of two crossing cylinders: seams, violations, every measured edge."""
    from cq_vrfillet.adjacency import adjacency
    from OCP.TopoDS import TopoDS

    from cq_vrfillet.check import edges_continuity

    solid = two_cylinders()
    filleted = solid.fillet(0.5, crossing_edges(solid))
    topo = filleted.wrapped
    table = adjacency(topo)
    chosen = [i for i, e in enumerate(filleted.Edges()) if i % 2 == 0]  # half of them
    pairs = [(i, TopoDS.Edge_s(table.edges.FindKey(i + 1))) for i in chosen]
    mapped = edges_continuity(pairs, lambda e: [(table.face_index(f), f) for f in table.faces_of_edge(e)],
                              table.edges.Extent())
    public = continuity(filleted, edges=chosen)
    assert mapped.edges and mapped.skipped and mapped.violations  # measured, seams, defects
    assert mapped == public


def test_step_round_trip_measures_the_same(tmp_path):
    solid = cylinder_on_inclined_plate()
    filleted = solid.fillet(1.0, crossing_edges(solid))
    path = tmp_path / "ring.step"
    cq.exporters.export(filleted, str(path))
    before = continuity(filleted)
    after = continuity(cq.importers.importStep(str(path)).val())
    assert len(after.edges) == len(before.edges)
    assert after.worst_gap == pytest.approx(before.worst_gap, rel=1e-3)
    assert after.worst_angle == pytest.approx(before.worst_angle, rel=1e-3)


# -- shapes without tangent edges, and the skipped kinds ---------------------------------
def test_sharp_box_has_no_tangent_edges():
    report = continuity(cq.Workplane().box(3, 2, 1).val())
    assert report.ok
    assert report.edges == () and report.skipped == ()
    assert report.sharp == report.edges_total == 12
    assert report.worst_gap == 0.0 and report.worst_gap_edge is None


def test_sphere_edges_are_skipped_as_seam_and_degenerate():
    report = continuity(cq.Workplane().sphere(2).val())
    assert report.ok and report.edges == ()
    assert sorted(s.reason for s in report.skipped) == ["degenerate", "degenerate", "seam"]


# -- constructed defects ------------------------------------------------------------------
def test_two_degree_hinge_is_reported_as_an_angle_violation():
    report = continuity(hinge(math.radians(2.0)))
    (edge,) = report.edges
    assert edge.surface_types == ("plane", "plane")
    assert edge.max_angle == pytest.approx(math.radians(2.0), abs=1e-12)
    assert edge.max_gap < 1e-12
    assert not report.ok and report.violations == (edge,)
    assert report.worst_angle_edge == edge.index
    assert [s.reason for s in report.skipped] == ["free"] * 6
    # below the tangent threshold it is a sharp edge, not a blend boundary
    strict = continuity(hinge(math.radians(2.0)), tangent_angle=math.radians(1.0))
    assert strict.ok and strict.edges == () and strict.sharp == 1


def test_sewn_step_is_reported_as_a_gap_violation():
    """Parallel faces 1e-5 apart, sewn with a 1e-4 tolerance: one shared edge whose pcurves
    land on the two planes 1e-5 apart, though the edge has one 3-D curve."""
    step = 1e-5
    flat = quad([(-1, 0, 0), (0, 0, 0), (0, 1, 0), (-1, 1, 0)])
    lifted = quad([(0, 0, step), (1, 0, step), (1, 1, step), (0, 1, step)])
    report = continuity(sewn([flat, lifted], 1e-4))
    (edge,) = report.edges
    assert edge.max_gap == pytest.approx(step, rel=1e-9)
    assert edge.max_angle == 0.0
    assert not report.ok and report.worst_gap_edge == edge.index
    assert continuity(sewn([flat, lifted], 1e-4), gap_limit=2 * step).ok


# -- the API ------------------------------------------------------------------------------
def test_edges_filter_and_edge_index():
    solid = cq.Workplane().box(10, 8, 6).edges("|Z").fillet(2).val()
    full = continuity(solid)
    first = full.edges[0]
    by_index = continuity(solid, edges=[first.index])
    by_object = continuity(solid, edges=[solid.Edges()[first.index]])
    assert by_index.edges == by_object.edges == (first,)
    assert by_index.edges_considered == 1 and by_index.edges_total == full.edges_total
    assert edge_index(solid, solid.Edges()[first.index]) == first.index
    with pytest.raises(SelectionError, match="out of range"):
        continuity(solid, edges=[full.edges_total])
    with pytest.raises(SelectionError, match="not an edge"):
        continuity(solid, edges=[cq.Workplane().box(1, 1, 1).edges().val()])
    with pytest.raises(ValueError, match="samples"):
        continuity(solid, samples=1)


def test_report_to_dict_is_json():
    report = continuity(hinge(math.radians(2.0)))
    data = json.loads(json.dumps(report.to_dict()))
    assert data["ok"] is False
    assert data["counts"] == {"edges": 7, "considered": 7, "tangent": 1, "sharp": 0, "skipped": 6,
                              "violations": 1, "law_violations": 0}
    assert data["worst"]["angle"] == pytest.approx(math.radians(2.0), abs=1e-12)
    assert data["violations"] == [data["edges"][0]["index"]]
    assert data["law_residuals"] == []
    assert data["limits"] == {"gap": 1e-7, "angle": 1e-6, "law": 1e-7}


# -- a real STEP part ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def part_11752():
    if not PART_11752.exists():
        pytest.skip(f"{PART_11752} not present")
    return cq.importers.importStep(str(PART_11752)).val()


def test_real_part_edges_next_to_its_tori(part_11752):
    faces = part_11752.Faces()
    tori = [f for f in faces if f.geomType() == "TORUS"][:8]
    chosen = sorted({edge_index(part_11752, e) for f in tori for e in f.Edges()})
    report = continuity(part_11752, edges=chosen)
    assert report.edges_considered == len(chosen)
    assert {e.index for e in report.edges} | {s.index for s in report.skipped} <= set(chosen)
    assert report.edges and all("torus" in e.surface_types for e in report.edges)
    assert_within_edge_tolerance(report)


def test_real_part_whole(part_11752):
    """All 2161 edges (about 1 s): every edge is measured, sharp or skipped; analytic
    plane/cylinder blends are exact, the written B-spline and torus boundaries reach
    millimetre-thousandths, within the edge tolerances the file records."""
    report = continuity(part_11752)
    assert report.edges_total == len(part_11752.Edges())
    assert len(report.edges) + report.sharp + len(report.skipped) == report.edges_total
    assert {s.reason for s in report.skipped} == {"seam"}
    analytic = [e for e in report.edges if set(e.surface_types) <= {"plane", "cylinder"}]
    assert len(analytic) > 100
    assert max(e.max_gap for e in analytic) < 1e-9 and max(e.max_angle for e in analytic) < 1e-9
    assert 1e-7 < report.worst_gap < 1e-2 and not report.ok
    assert_within_edge_tolerance(report)


# -- the command ----------------------------------------------------------------------------
def test_cli_check_exit_codes(tmp_path, capsys):
    exact = tmp_path / "box.step"
    cq.exporters.export(cq.Workplane().box(10, 8, 6).edges("|Z").fillet(2), str(exact))
    assert main(["check", str(exact)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["ok"] is True and data["counts"]["tangent"] == 8

    solid = cylinder_on_inclined_plate()
    occt = tmp_path / "ring.step"
    cq.exporters.export(solid.fillet(1.0, crossing_edges(solid)), str(occt))
    assert main(["check", str(occt), "--samples", "16"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["ok"] is False and data["settings"]["samples"] == 16 and data["violations"]
    assert main(["check", str(occt), "--gap-limit", "1e-3", "--angle-limit", "1e-3"]) == 0
    capsys.readouterr()

    # the 2° hinge is a tangent edge under the default 5° threshold, a sharp one under 1°
    folded = tmp_path / "hinge.step"
    cq.exporters.export(hinge(math.radians(2.0)), str(folded))
    assert main(["check", str(folded)]) == 1
    assert json.loads(capsys.readouterr().out)["worst"]["angle"] == pytest.approx(math.radians(2.0), abs=1e-9)
    assert main(["check", str(folded), "--tangent-angle", "1"]) == 0
    assert json.loads(capsys.readouterr().out)["counts"]["tangent"] == 0

    junk = tmp_path / "junk.step"
    junk.write_text("not a step file\n")
    for path in (junk, tmp_path / "missing.step"):
        assert main(["check", str(path)]) == 2
        assert "cannot read STEP file" in capsys.readouterr().err
