"""The blend surface's number of cross sections, measured on the blends vr_fillet makes.

``build_blend_surface`` starts from 8 cross sections and, while its rows miss the
tolerance at the midpoints between them, jumps to the number the h^4 decay of a cubic
interpolation's error predicts for an eighth of the tolerance.  What must hold,
measured densely (at 4001 parameters, none of them sites or midpoints): the boundary
rows lie within the tolerance of P(l_P(β)) and Q(l_Q(β)), on straight, circular,
curved and closed blends; and a straight blend keeps its first sections.
"""

from __future__ import annotations

import sys
from pathlib import Path

import cadquery as cq
import numpy as np
import pytest

from cq_vrfillet import blend as blend_module
from cq_vrfillet import laws
from cq_vrfillet.blend import build_blend_surface
from cq_vrfillet.fillet import vr_fillet

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "examples"))

from test_fillet import box_edge, cylinder_on_plate_ring, top_ring, two_cylinder_rings  # noqa: E402

import fig11_bezier  # noqa: E402


def _bezier_edge():
    solid = fig11_bezier.build_part().val()
    return cq.Workplane().add(solid).newObject([solid.Edges()[15]])


CASES = {
    "box edge": (box_edge, 1.0),
    "cylinder top ring": (top_ring, 1.0),
    "cylinder on 30° plate": (cylinder_on_plate_ring, 1.0),
    "two cylinders": (two_cylinder_rings, 0.5),
    "Bézier B1 ∩ B2": (_bezier_edge, 3.0),
}


def _swept(monkeypatch, make, radius):
    """Each call of build_blend_surface as vr_fillet makes it: (P, Q, curves, periodic,
    tol, the surface)."""
    from cq_vrfillet import fillet

    calls = []

    def spy(P, Q, curves, periodic, **options):
        surface = build_blend_surface(P, Q, curves, periodic, **options)
        calls.append((P, Q, curves, periodic, options["tol"], surface))
        return surface

    monkeypatch.setattr(fillet, "build_blend_surface", spy)
    selection = make()
    vr_fillet(selection.findSolid().wrapped, [e.wrapped for e in selection.vals()], laws.constant(radius))
    assert calls
    return calls


@pytest.mark.parametrize("name", list(CASES))
def test_the_rows_hold_the_tolerance_between_the_sites(monkeypatch, name):
    make, radius = CASES[name]
    for P, Q, curves, periodic, tol, surface in _swept(monkeypatch, make, radius):
        beta = np.linspace(0.0, 1.0, 4001)
        exact = blend_module.cross_sections(P, Q, curves, beta)
        rows = surface.evaluate([0.0, 1.0], beta)
        error = max(np.linalg.norm(rows[0] - exact.p0, axis=1).max(), np.linalg.norm(rows[1] - exact.p2, axis=1).max())
        assert error <= tol, (name, error, tol, surface.poles.shape)


def test_a_straight_blend_takes_the_first_sections(monkeypatch):
    """Two planes: the rows are straight lines and the weight constant, so the first 8
    sections hold them to round-off (the old rule kept 65).  vr_fillet builds it as
    affine, unmeasured between the sites: measured here at 4001 parameters, its rows
    and boundary normals are the exact sections' to round-off, as the measuring rule
    finds on the same curves."""
    ((P, Q, curves, periodic, tol, surface),) = _swept(monkeypatch, box_edge, 1.0)
    assert surface.poles.shape[1] == 9
    exact = blend_module.cross_sections(P, Q, curves, np.linspace(0.0, 1.0, 4001))
    error, turn = blend_module._boundary_errors(surface, exact)
    assert error < 1e-13 and turn < 1e-12, (error, turn)
    measured = build_blend_surface(P, Q, curves, periodic, tol=tol)
    assert measured.boundary_error < 1e-13
    np.testing.assert_allclose(measured.poles, surface.poles, rtol=0.0, atol=1e-15)
