"""Fuzz cases for vr_fillet: real solids × edge selections × radius laws × kind (issue 6).

A *case* is a plain JSON-able dict (part family and its dimensions, which edges, the
law's constructor and parameters, kind), drawn by the hypothesis strategy
:func:`cases`.  :func:`run_case` builds the part, snapshots the input, calls
:func:`cq_vrfillet.vr_fillet` under a time budget and classifies the result:

- ``"valid"``: a solid passing ``BRepCheck_Analyzer`` with blend faces, the continuity
  check over the blend's edges within ``GAP`` / ``ANGLE``, the law residual within
  ``LAW``, every ball touching its base faces from one side (r·κ < ``BALL_SIDE``,
  :func:`cq_vrfillet.check.ball_sides`) and no two blends crossing;
- ``"named error"``: a :class:`cq_vrfillet.VRFilletError` subclass (its type name kept);
- ``"failure"``: anything else: another exception, an invalid or non-solid result, a
  continuity, law or ball-side violation, crossing blends, a changed input, a hang (> ``HANG_SECONDS``).

Failures are saved as reproducers under ``tests/regressions/`` by :func:`save_reproducer`;
``python tests/fuzz_cases.py tests/regressions/<file>.json`` replays one.

Not a test module: ``tests/test_fuzz.py`` draws a fixed-seed sample, ``benchmarks/fuzz.py``
a large one.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import signal
import sys
import tempfile
import time
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional

from hypothesis import strategies as st

GAP, ANGLE, LAW = 1e-7, 1e-6, 1e-7
BALL_SIDE = 1.0 - 1e-6  # r·κ of a ball on its base face (check.ball_sides): at 1 the ball cuts the face
HANG_SECONDS = 60.0          # a case slower than this is a hang (a failure)
HARD_STOP_SECONDS = 300.0    # past this the case is interrupted (SIGALRM, main thread only)
REGRESSIONS = Path(__file__).resolve().parent / "regressions"

FAMILIES = ("box", "wedge", "cylinder_plate", "cone_plate", "two_cylinders", "convex_polygon", "star_polygon")
# parts whose edges make tangent chains across faces (a rounded box's top loop, a slot's
# rim): drawn by ``benchmarks/fuzz.py --families tangent`` (FAMILIES stays the default,
# so that runs of one seed compare across sessions)
TANGENT_FAMILIES = ("rounded_box", "slot_plate")
# parts whose corners join convex and concave edges (a boss's foot, a pocket's rim, a
# step's inner edge at its ends), their edges picked, every one, or the three at one
# vertex: ``benchmarks/fuzz.py --families corner``
CORNER_FAMILIES = ("boss_plate", "pocket_plate", "step_block")
SELECTIONS = ("picks", "every", "vertex")
LAW_NAMES = ("constant", "arc_length", "circular_area", "area", "range_distance", "circular_distance", "power",
             "chord")
KINDS = ("spherical", "circular")


# -- the strategy ------------------------------------------------------------------------
def _f(lo: float, hi: float) -> st.SearchStrategy:
    """A float in [lo, hi], rounded to 4 decimals so reproducers read well."""
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False).map(lambda x: round(x, 4))


@st.composite
def parts(draw, families=FAMILIES) -> Dict[str, Any]:
    family = draw(st.sampled_from(families))
    if family == "box":
        dims = {"lx": draw(_f(3, 20)), "ly": draw(_f(3, 20)), "lz": draw(_f(2, 12))}
    elif family == "wedge":
        # a quadrilateral (or near-triangular) profile in XZ with base angles a1, a2, extruded along Y
        dims = {"width": draw(_f(6, 20)), "height": draw(_f(2, 10)), "depth": draw(_f(3, 15)),
                "a1": draw(_f(25, 155)), "a2": draw(_f(25, 155))}
    elif family in ("cylinder_plate", "cone_plate"):
        dims = {"plate": draw(_f(20, 40)), "thickness": draw(_f(2, 6)), "incline": draw(_f(0, 40)),
                "radius": draw(_f(1.5, 6)), "height": draw(_f(6, 20))}
        if family == "cone_plate":
            dims["top_ratio"] = draw(_f(0.2, 0.9))
    elif family == "rounded_box":
        lx, ly = draw(_f(4, 20)), draw(_f(4, 20))
        dims = {"lx": lx, "ly": ly, "lz": draw(_f(2, 10)),
                "round": round(min(lx, ly) / 2 * draw(_f(0.1, 0.9)), 4)}
    elif family == "slot_plate":
        length, width = draw(_f(4, 16)), draw(_f(1.5, 6))
        dims = {"length": length, "width": width, "depth": draw(_f(1, 5)), "through": draw(st.booleans()),
                "angle": draw(_f(0, 90))}
    elif family in ("boss_plate", "pocket_plate"):
        lx, ly = draw(_f(8, 30)), draw(_f(8, 30))
        # the boss or pocket inside the plate, at least 0.5 from its sides
        bx, by = round(lx * draw(_f(0.15, 0.7)), 4), round(ly * draw(_f(0.15, 0.7)), 4)
        dims = {"lx": lx, "ly": ly, "lz": draw(_f(2, 8)), "bx": bx, "by": by,
                "ox": round((lx / 2 - bx / 2 - 0.5) * draw(_f(-1, 1)), 4),
                "oy": round((ly / 2 - by / 2 - 0.5) * draw(_f(-1, 1)), 4),
                "depth": draw(_f(0.2, 0.85)) if family == "pocket_plate" else draw(_f(1, 8))}
    elif family == "step_block":
        width, height = draw(_f(6, 24)), draw(_f(4, 16))
        dims = {"width": width, "height": height, "depth": draw(_f(3, 15)),
                "sx": round(width * draw(_f(0.2, 0.8)), 4), "sz": round(height * draw(_f(0.2, 0.8)), 4)}
    elif family == "two_cylinders":
        r1 = draw(_f(2, 6))
        dims = {"r1": r1, "r2": round(r1 * draw(_f(0.3, 0.85)), 4), "angle": draw(_f(35, 90)),
                "offset": round(r1 * draw(_f(0, 0.3)), 4), "length": draw(_f(10, 24))}
    else:
        n = draw(st.integers(3, 8) if family == "convex_polygon" else st.integers(4, 8))
        # angles from n gaps (each at least 20°), radii around 6
        gaps = draw(st.lists(_f(1, 3), min_size=n, max_size=n))
        if family == "convex_polygon":
            radii = [6.0] * n
            dims = {"gaps": gaps, "height": draw(_f(2, 10)), "rx": draw(_f(3, 10)), "ry": draw(_f(3, 10))}
        else:
            radii = draw(st.lists(_f(2.5, 8), min_size=n, max_size=n))
            dims = {"gaps": gaps, "radii": radii, "height": draw(_f(2, 10))}
    return {"family": family, "dims": dims}


@st.composite
def law_specs(draw) -> Dict[str, Any]:
    """A law constructor and its parameters, chosen so that r(π/2) = r0 in [0.05, 4]."""
    name = draw(st.sampled_from(LAW_NAMES))
    r0 = round(math.exp(draw(st.floats(math.log(0.05), math.log(4.0)))), 4)
    spec: Dict[str, Any] = {"name": name, "r0": r0}
    q = math.pi / 2
    if name == "power":
        spec["p"] = draw(_f(-1.0, 2.5))
        spec["c"] = round(r0 * q ** spec["p"], 6)
    else:
        spec["c"] = round({
            "constant": r0, "arc_length": r0 * q, "circular_area": r0 * r0 * q / 2,
            "area": r0 * r0 * (1 - math.pi / 4), "range_distance": r0, "circular_distance": r0 / math.cos(q / 2),
            "chord": 2 * r0 * math.sin(q / 2),
        }[name], 6)
    regularise = draw(st.sampled_from(("none", "none", "eps", "r_max")))
    if regularise == "eps":
        spec["eps"] = draw(_f(0.01, 0.5))
    elif regularise == "r_max":
        spec["r_max"] = round(r0 * draw(_f(1.2, 10)), 4)
    return spec


@st.composite
def cases(draw, families=FAMILIES) -> Dict[str, Any]:
    part = draw(parts(families))
    n_edges = draw(st.sampled_from((1, 1, 1, 2, 3)))
    picks = draw(st.lists(st.integers(0, 10_000), min_size=n_edges, max_size=n_edges))
    case = {**part, "focus": draw(st.booleans()), "picks": picks, "law": draw(law_specs()),
            "kind": draw(st.sampled_from(KINDS)), "scale": 1.0}
    if part["family"] in CORNER_FAMILIES:  # (the other families draw as they always did)
        case["selection"] = draw(st.sampled_from(SELECTIONS))
    return case


def sample_cases(n: int, seed: int = 0, families=FAMILIES) -> List[Dict[str, Any]]:
    """n cases drawn by hypothesis with a fixed seed (the same list on every run)."""
    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis import seed as hseed

    drawn: List[Dict[str, Any]] = []

    @hseed(seed)
    @settings(max_examples=n, database=None, deadline=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @given(cases(families))
    def collect(case):
        drawn.append(case)

    collect()
    return drawn


# -- building the part and the law -------------------------------------------------------
def make_law(spec: Dict[str, Any], scale: float = 1.0):
    """The law of a spec; ``scale`` scales lengths (the constant by s, or s² for the area laws)."""
    from cq_vrfillet import laws

    name = spec["name"]
    power = 2 if name in ("circular_area", "area") else 1
    c = spec["c"] * scale ** power
    kwargs = {}
    if "eps" in spec:
        kwargs["eps"] = spec["eps"]
    if "r_max" in spec:
        kwargs["r_max"] = spec["r_max"] * scale
    if name == "power":
        return laws.power(c, spec["p"], **kwargs)
    return getattr(laws, name)(c, **kwargs)


def build_part(case: Dict[str, Any]):
    """The solid (a cq.Solid) of a case, at the case's scale."""
    import cadquery as cq

    d, family = case["dims"], case["family"]
    if family == "box":
        wp = cq.Workplane().box(d["lx"], d["ly"], d["lz"])
    elif family == "wedge":
        w, h = d["width"], d["height"]
        x1 = h / math.tan(math.radians(d["a1"]))
        x2 = w - h / math.tan(math.radians(d["a2"]))
        if x2 - x1 < 0.5:  # keep a top face: lower the profile
            h *= max(0.1, (w - 0.5) / max(w - x2 + x1, 1e-9))
            x1 = h / math.tan(math.radians(d["a1"]))
            x2 = w - h / math.tan(math.radians(d["a2"]))
        wp = cq.Workplane("XZ").polyline([(0, 0), (w, 0), (x2, h), (x1, h)]).close().extrude(-d["depth"])
    elif family in ("cylinder_plate", "cone_plate"):
        t = d["thickness"]
        plate = (cq.Workplane().box(d["plate"], d["plate"], t).translate((0, 0, -t / 2))
                 .rotate((0, 0, 0), (0, 1, 0), d["incline"]))
        h = d["height"]
        if family == "cylinder_plate":
            post = cq.Workplane().circle(d["radius"]).extrude(h + h).translate((0, 0, -h))
        else:
            r = d["radius"]
            base = -min(h, d["plate"] / 2 * math.tan(math.radians(d["incline"])) + t + 1)
            top_r = r * d["top_ratio"]
            # the cone's radius is r at z = 0
            slope = (r - top_r) / h
            cone = cq.Solid.makeCone(r + slope * (-base), top_r, h - base, pnt=cq.Vector(0, 0, base))
            post = cq.Workplane().add(cone)
        wp = plate.union(post)
    elif family == "rounded_box":
        wp = cq.Workplane().box(d["lx"], d["ly"], d["lz"]).edges("|Z").fillet(d["round"])
    elif family == "slot_plate":
        size = d["length"] + 2 * d["width"] + 4
        thickness = d["depth"] + 1.0
        plate = cq.Workplane().box(size, size, thickness)
        slot = (cq.Workplane().workplane(offset=thickness / 2 - (thickness if d["through"] else d["depth"]))
                .transformed(rotate=(0, 0, d["angle"])).slot2D(d["length"], d["width"])
                .extrude(thickness + 1.0))
        wp = plate.cut(slot)
    elif family in ("boss_plate", "pocket_plate"):
        plate = cq.Workplane().box(d["lx"], d["ly"], d["lz"])
        sketch = plate.faces(">Z").workplane().center(d["ox"], d["oy"]).rect(d["bx"], d["by"])
        wp = sketch.extrude(d["depth"]) if family == "boss_plate" else sketch.cutBlind(-d["depth"] * d["lz"])
    elif family == "step_block":
        w, h, sx, sz = d["width"], d["height"], d["sx"], d["sz"]
        wp = cq.Workplane("XZ").polyline([(0, 0), (w, 0), (w, sz), (sx, sz), (sx, h), (0, h)]).close() \
            .extrude(-d["depth"])
    elif family == "two_cylinders":
        first = cq.Workplane("XY").circle(d["r1"]).extrude(d["length"] / 2, both=True)
        second = (cq.Workplane("YZ").circle(d["r2"]).extrude(d["length"] / 2, both=True)
                  .translate((0, d["offset"], 0)).rotate((0, 0, 0), (0, 1, 0), 90 - d["angle"]))
        wp = first.union(second)
    else:
        gaps = d["gaps"]
        total = sum(gaps)
        angles, acc = [], 0.0
        for g in gaps:
            angles.append(2 * math.pi * acc / total)
            acc += g
        if family == "convex_polygon":
            pts = [(d["rx"] * math.cos(t), d["ry"] * math.sin(t)) for t in angles]
        else:
            pts = [(r * math.cos(t), r * math.sin(t)) for r, t in zip(d["radii"], angles)]
        wp = cq.Workplane().polyline(pts).close().extrude(d["height"])
    solid = wp.findSolid()
    s = case.get("scale", 1.0)
    if s != 1.0:
        solid = solid.scale(s)
    return solid


def _candidates(solid) -> list:
    """Edges with two faces not both planar (the interesting ones), or all edges when none."""
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopExp import TopExp
    from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape

    ancestors = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(solid.wrapped, TopAbs_EDGE, TopAbs_FACE, ancestors)
    import cadquery as cq

    chosen = []
    for edge in solid.Edges():
        faces = [cq.Face(f) for f in ancestors.FindFromKey(edge.wrapped)]
        if any(f.geomType() != "PLANE" for f in faces):
            chosen.append(edge)
    return chosen


def select_edges(case: Dict[str, Any], solid) -> list:
    edges = solid.Edges()
    selection = case.get("selection", "picks")
    if selection == "every":
        return edges
    if selection == "vertex":  # the edges of the vertex the first pick names
        vertex = solid.Vertices()[case["picks"][0] % len(solid.Vertices())]
        return [e for e in edges if any(vertex.isSame(v) for v in e.Vertices())]
    pool = _candidates(solid) if case.get("focus") else []
    pool = pool or edges
    chosen = []
    for pick in case["picks"]:
        edge = pool[pick % len(pool)]
        if not any(edge.isSame(e) for e in chosen):
            chosen.append(edge)
    return chosen


# -- snapshots and checks ----------------------------------------------------------------
def brep_hash(topods) -> str:
    from OCP.BRepTools import BRepTools

    fd, name = tempfile.mkstemp(suffix=".brep")
    os.close(fd)
    try:
        BRepTools.Write_s(topods, name)
        return hashlib.sha256(Path(name).read_bytes()).hexdigest()
    finally:
        os.unlink(name)


def snapshot(shape) -> Dict[str, Any]:
    """Topology counts, adaptive volume and BRep-text hash of a cq Shape."""
    from cq_vrfillet.topology import volume

    return {"faces": len(shape.Faces()), "edges": len(shape.Edges()), "vertices": len(shape.Vertices()),
            "volume": volume(shape.wrapped), "hash": brep_hash(shape.wrapped)}


def blend_edge_indices(shape) -> List[int]:
    """Edges bounding our blend faces (the part's own tangent edges are not ours to judge)."""
    from cq_vrfillet.check import blend_faces

    blend = [shape.Faces()[i] for i in blend_faces(shape)]
    return [i for i, e in enumerate(shape.Edges()) if any(any(e.isSame(x) for x in f.Edges()) for f in blend)]


def judge_result(result, law) -> Optional[str]:
    """None when a returned shape is a valid result, else what is wrong with it."""
    import cadquery as cq
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.TopAbs import TopAbs_SOLID

    from cq_vrfillet.check import ball_sides, blend_faces, continuity, law_residuals

    if result is None or result.IsNull():
        return "a null shape was returned"
    if result.ShapeType() != TopAbs_SOLID:
        return f"the result is a {result.ShapeType().name}, not a solid"
    if not BRepCheck_Analyzer(result).IsValid():
        return "the result fails BRepCheck_Analyzer"
    shape = cq.Shape.cast(result)
    if not blend_faces(shape):
        return "the result has no blend face"
    edges = blend_edge_indices(shape)
    report = continuity(shape, edges=edges)
    if not report.edges:
        return "no tangent blend edge was measured by the continuity check"
    if not (report.worst_gap <= GAP and report.worst_angle <= ANGLE):
        return f"continuity out of limits: gap {report.worst_gap:.3g}, angle {report.worst_angle:.3g}"
    residuals = law_residuals(shape, law)
    worst = max(r.law for r in residuals)
    if not worst <= LAW:
        return f"law residual {worst:.3g} > {LAW:g}"
    for side in ball_sides(shape):
        if side.measured == 0:
            return f"blend face {side.face}: no base face was found across its contact edges"
        if not side.worst < BALL_SIDE:
            return f"blend face {side.face}: its ball cuts through a base face (r·κ = {side.worst:.6g})"
    crossing = crossing_blends(shape)
    if crossing:
        return f"blend faces {crossing[0]} and {crossing[1]} cross each other"
    return None


def crossing_blends(shape) -> Optional[tuple]:
    """Two blend faces (indices in ``shape.Faces()``) that share no edge yet meet: the
    blends of a call must not cross (a solid can pass BRepCheck_Analyzer with its blends
    through each other); None when no two do."""
    from OCP.BRepExtrema import BRepExtrema_DistShapeShape

    from cq_vrfillet.check import blend_faces

    faces = shape.Faces()
    ours = blend_faces(shape)
    for k, i in enumerate(ours):
        for j in ours[k + 1:]:
            if any(a.isSame(b) for a in faces[i].Edges() for b in faces[j].Edges()):
                continue  # neighbours in a chain meet along their common section (or a mitre)
            shared = [v.toTuple() for v in faces[i].Vertices() if any(v.isSame(w) for w in faces[j].Vertices())]
            tool = BRepExtrema_DistShapeShape(faces[i].wrapped, faces[j].wrapped)
            tool.Perform()
            if not (tool.IsDone() and tool.Value() < 1e-7):
                continue
            # two blends of a sphere corner touch at one point, a vertex of both: meeting
            # only there is no crossing
            points = [tool.PointOnShape1(n).Coord() for n in range(1, tool.NbSolution() + 1)]
            if shared and all(min(math.dist(p, q) for q in shared) < 1e-7 for p in points):
                continue
            return (i, j)
    return None


# -- running a case ----------------------------------------------------------------------
@dataclass
class Outcome:
    kind: str                          # "valid", "named error", "failure", "skipped"
    detail: str = ""                   # error type name, or what failed
    message: str = ""                  # the exception message / the failure's description
    seconds: float = 0.0
    case: Dict[str, Any] = field(default_factory=dict)
    volume_before: float = float("nan")
    volume_after: float = float("nan")
    call: str = ""                     # for "changed input": how the call itself was classified
    changed: List[str] = field(default_factory=list)   # for "changed input": what changed

    @property
    def label(self) -> str:
        return self.kind if self.kind in ("valid", "skipped") else f"{self.kind}: {self.detail}"

    def to_dict(self) -> Dict[str, Any]:
        return asdict(self)

    @property
    def signatures(self) -> List[str]:
        """Short names of what failed, e.g. ``["changed input ['hash']", "bad result: not a solid"]``,
        to match a failure with the open reproducers of a known library bug."""
        if self.kind != "failure":
            return []
        if self.detail == "changed input":
            found = [f"changed input {self.changed}"]
            if self.call.startswith("failure: "):
                inner = self.message.split(f"(the call itself: {self.call} ", 1)[-1]
                inner = inner[:-1] if inner.endswith(")") else inner
                found.append(_signature(self.call[len("failure: "):], inner))
            return found
        return [_signature(self.detail, self.message)]


def _signature(detail: str, message: str) -> str:
    if detail == "bad result":
        if "not a solid" in message:
            return "bad result: not a solid"
        import re

        return "bad result: " + re.sub(r"[-+]?\d[\d.e+-]*", "#", message.split(":")[0])[:60]
    return detail


class _HardStop(Exception):
    pass


def _alarm(signum, frame):  # pragma: no cover - only on a real hang
    raise _HardStop(f"interrupted after {HARD_STOP_SECONDS:g} s")


def run_case(case: Dict[str, Any], *, save: bool = False) -> Outcome:
    """Build, fillet and classify one case (see the module docstring)."""
    import cadquery as cq  # noqa: F401

    import cq_vrfillet as vr
    from cq_vrfillet.topology import volume

    try:
        solid = build_part(case)
        edges = select_edges(case, solid)
        law = make_law(case["law"], case.get("scale", 1.0))
        if not solid.isValid() or not edges:
            return Outcome("skipped", "part", "the generated part is not a valid solid", case=case)
    except Exception as exc:  # the generator's own trouble, not the library's
        return Outcome("skipped", type(exc).__name__, f"building the part: {exc}", case=case)
    before = snapshot(solid)
    result = None
    error: Optional[BaseException] = None
    use_alarm = hasattr(signal, "SIGALRM") and _main_thread()
    if use_alarm:
        previous = signal.signal(signal.SIGALRM, _alarm)
        signal.setitimer(signal.ITIMER_REAL, HARD_STOP_SECONDS)
    start = time.perf_counter()
    try:
        result = vr.vr_fillet(solid, edges, law, kind=case["kind"])
    except BaseException as exc:  # noqa: B902 - every exception is classified below
        if isinstance(exc, KeyboardInterrupt):
            raise
        error = exc
    finally:
        seconds = time.perf_counter() - start
        if use_alarm:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
    outcome = _classify(case, law, result, error, seconds)
    outcome.volume_before = before["volume"]
    if outcome.kind == "valid":
        outcome.volume_after = volume(result)
    after = snapshot(solid)
    if after != before:
        changed = [k for k in before if before[k] != after[k]]
        outcome = Outcome("failure", "changed input",
                          f"the input changed: {changed} (the call itself: {outcome.label} {outcome.message})"[:4000],
                          outcome.seconds, case, before["volume"], outcome.volume_after, outcome.label, changed)
    if outcome.kind == "failure" and save:
        save_reproducer(outcome)
    return outcome


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def _classify(case, law, result, error, seconds) -> Outcome:
    from cq_vrfillet import VRFilletError

    if seconds > HANG_SECONDS:
        what = f"{type(error).__name__}: {error}" if error is not None else "a result"
        return Outcome("failure", "hang", f"{seconds:.1f} s (> {HANG_SECONDS:g} s), ended with {what}", seconds, case)
    if error is not None:
        if isinstance(error, VRFilletError):
            return Outcome("named error", type(error).__name__, str(error), seconds, case)
        text = "".join(traceback.format_exception(type(error), error, error.__traceback__)[-6:])
        return Outcome("failure", type(error).__name__, f"{error!r}\n{text}", seconds, case)
    try:
        problem = judge_result(result, law)
    except Exception as exc:  # the check itself failing on a returned shape is a failure too
        problem = f"checking the result raised {exc!r}"
    if problem is not None:
        return Outcome("failure", "bad result", problem, seconds, case)
    return Outcome("valid", "", "", seconds, case)


# -- reproducers -------------------------------------------------------------------------
def case_id(case: Dict[str, Any]) -> str:
    return hashlib.sha1(json.dumps(case, sort_keys=True).encode()).hexdigest()[:10]


def save_reproducer(outcome: Outcome, directory: Path = REGRESSIONS) -> Path:
    """Write a failure as ``<family>-<id>.json``: the case, what happened, how to replay."""
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{outcome.case['family']}-{case_id(outcome.case)}.json"
    record = {
        "case": outcome.case,
        "outcome": outcome.kind,
        "detail": outcome.detail,
        "message": outcome.message[:4000],
        "seconds": round(outcome.seconds, 2),
        "signatures": outcome.signatures,
        "changed": outcome.changed,
        "call": outcome.call,
        "status": "open",   # "open": a known library bug, replayed as xfail until fixed
        "script": f".venv/bin/python tests/fuzz_cases.py tests/regressions/{path.name}",
    }
    path.write_text(json.dumps(record, indent=2, sort_keys=True) + "\n")
    return path


def open_signatures(directory: Path = REGRESSIONS) -> Dict[str, str]:
    """Signature -> reproducer file, for every reproducer whose status is "open"."""
    found: Dict[str, str] = {}
    for path in sorted(directory.glob("*.json")):
        record = load_reproducer(path)
        if record.get("status") == "open":
            for sig in record.get("signatures", []):
                found.setdefault(sig, path.name)
    return found


def load_reproducer(path) -> Dict[str, Any]:
    return json.loads(Path(path).read_text())


def main(argv: List[str]) -> int:
    """Replay reproducers: ``python tests/fuzz_cases.py FILE.json ...``."""
    status = 0
    for name in argv:
        record = load_reproducer(name)
        outcome = run_case(record["case"])
        print(f"{name}: {outcome.label} in {outcome.seconds:.2f} s\n{outcome.message}")
        status |= outcome.kind == "failure"
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
