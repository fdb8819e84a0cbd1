"""Measurements the examples write next to their STEP files and pictures.

:func:`measure` gathers, for one filleted solid: validity, face counts, the adaptive
volume before and after (``cq_vrfillet.topology.volume``; CadQuery's ``.Volume()`` is
not accurate enough on NURBS faces), the continuity report across every tangent edge
(``cq_vrfillet.check.continuity``) and the radius-law residual of every blend face
(``cq_vrfillet.check.law_residuals``), plus the STEP round trip when a path is given.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any, Dict, Optional

import cadquery as cq
from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet

from cq_vrfillet.check import blend_faces, continuity, law_residuals
from cq_vrfillet.records import export_step, import_step
from cq_vrfillet.topology import volume

OUT = Path(__file__).resolve().parent.parent / "out"
GAP, ANGLE, LAW = 1e-7, 1e-6, 1e-7  # the acceptance limits of issue 3


def _shape(shape) -> cq.Shape:
    return shape.val() if isinstance(shape, cq.Workplane) else shape


def measure(before, after, law=None, step: Optional[Path] = None, seconds: float = float("nan"),
            laws_by_face: Optional[Dict[int, Any]] = None) -> Dict[str, Any]:
    """Everything the gallery tabulates about one fillet, as a JSON-ready dict.

    Args:
        before, after: the solid before and after filleting (cq Shape or Workplane).
        law: the radius law of every blend face (or give ``laws_by_face``).
        step: if given, ``after`` is exported there, read back and compared.
        seconds: the time the fillet took.
    """
    before, after = _shape(before), _shape(after)
    v0, v1 = volume(before.wrapped), volume(after.wrapped)
    report = continuity(after)
    residuals = []
    if laws_by_face:
        for face, face_law in laws_by_face.items():
            residuals += law_residuals(after, face_law, faces=[face])
    elif law is not None:
        residuals = law_residuals(after, law)
    out: Dict[str, Any] = {
        "valid": bool(after.isValid()),
        "faces_before": len(before.Faces()),
        "faces_after": len(after.Faces()),
        "blend_faces": blend_faces(after),
        "volume_before": v0,
        "volume_after": v1,
        "volume_change": v1 - v0,
        "seconds": seconds,
        "worst_gap": report.worst_gap,
        "worst_angle": report.worst_angle,
        "worst_law_residual": max((r.law for r in residuals), default=float("nan")),
        "worst_skew": max((r.skew for r in residuals), default=float("nan")),
        "law_residuals": [r.to_dict() for r in residuals],
        "continuity": report.to_dict(),
    }
    if step is not None:
        step = Path(step)
        step.parent.mkdir(parents=True, exist_ok=True)
        named = export_step(after, step)  # each blend face named by its law
        back = import_step(step)  # and the laws read back with the part
        v2 = volume(back.wrapped)
        back_report = continuity(back)
        out["step"] = {
            "path": str(step.relative_to(OUT.parent)) if step.is_relative_to(OUT.parent) else str(step),
            "valid": bool(back.isValid()),
            "faces": len(back.Faces()),
            "volume": v2,
            "volume_rel_change": abs(v2 - v1) / abs(v1),
            "worst_gap": back_report.worst_gap,
            "faces_named_by_law": named,
            "worst_law_residual": max((r.law for r in back_report.law_residuals), default=float("nan")),
        }
    out["within_limits"] = bool(out["valid"] and report.worst_gap <= GAP and report.worst_angle <= ANGLE
                                and not (out["worst_law_residual"] > LAW))
    return out


def fillet_against_occt(make, pick, law, step: Path, per_edge: bool = False):
    """``pick(make()).vrfillet(law)`` timed and measured (:func:`measure`, through
    ``step``), beside OCCT's fillet of the same edges with the radius the law gives at
    90° (every edge of these parts is at 90°, or the law is constant), or, ``per_edge``,
    with each straight edge's own radius law(θ), θ the angle between its two planes'
    normals: (the filleted workplane, the measurements with ``law`` and
    ``occt_constant_fillet`` added, OCCT's solid)."""
    part = make()
    start = time.perf_counter()
    filleted = pick(part).vrfillet(law)
    seconds = time.perf_counter() - start
    m = measure(part, filleted, law, step=step, seconds=seconds)
    m["law"] = law.name
    if per_edge:
        picked = pick(make())
        maker = BRepFilletAPI_MakeFillet(picked.findSolid().wrapped)
        radii = []
        for edge in picked.vals():
            n1, n2 = (f.normalAt(edge.Center()) for f in picked.findSolid().Faces()
                      if any(e.isSame(edge) for e in f.Edges()))
            radii.append(float(law(math.acos(max(-1.0, min(1.0, n1.dot(n2)))))))
            maker.Add(radii[-1], edge.wrapped)
        occt = cq.Shape.cast(maker.Shape())
        radius = min(radii)
    else:
        radius = radii = float(law(math.pi / 2))
        occt = pick(make()).fillet(radius).val()
    m["occt_constant_fillet"] = {"radius": radius, "radii": radii, "valid": bool(occt.isValid()),
                                 "faces": len(occt.Faces()),
                                 "volume_rel_diff": abs(m["volume_after"] - volume(occt.wrapped))
                                 / volume(occt.wrapped)}
    return filleted, m, occt


def summary_line(name: str, m: Dict[str, Any]) -> str:
    """One line for the console: the numbers the gallery's table holds."""
    law = m["worst_law_residual"]
    law_text = "n/a" if isinstance(law, float) and math.isnan(law) else f"{law:.1e}"
    return (f"{name:<34} valid={m['valid']!s:<5} faces {m['faces_before']}->{m['faces_after']}  "
            f"dV={m['volume_change']:+.6f} ({m['volume_change'] / m['volume_before']:+.3%})  "
            f"gap={m['worst_gap']:.1e} angle={m['worst_angle']:.1e} law={law_text}  {m['seconds']:.1f} s")


def write_json(path: Path, data: Any) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2, default=_jsonable, allow_nan=True))
    return path


def _jsonable(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    if hasattr(value, "to_dict"):
        return value.to_dict()
    return str(value)
