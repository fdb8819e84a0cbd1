"""vr_fillet against OCCT's BRepFilletAPI_MakeFillet on the same edges of the same solids.

Two sections, each timed as medians of repeated runs in this one process, ours and
then OCCT's for each row, so a shared machine's load falls on both alike; each side
runs once untimed first (``WARM_UP``: both are slower on a solid's first runs):

1. Constant law: ``vr_fillet(solid, edges, laws.constant(R))`` against
   ``BRepFilletAPI_MakeFillet`` with ``Add(R, edge)``.  Columns: the medians, their
   ratio, the share of our time spent in march + fit + blend surface (timed inside
   the same runs; the rest is B-rep work: sections, splitting, sewing, checks), the
   largest distance from our blend faces to OCCT's fillet faces, and our continuity
   check (worst gap and normal angle over the result's tangent edges).
2. θ laws: ``laws.arc_length(L)`` and ``laws.chord(W)`` against OCCT's variable fillet
   ``Add(UandR, edge)`` / ``SetRadius(UandR, IC, IinC)`` through the radii our spine
   produced: each spine sample's ball centre is projected onto the edge, and the foot's
   relative arc length along the edge (OCCT's relative spine parameter) is paired with
   that sample's radius.  Columns as above, plus the radius range and OCCT's own
   continuity; "OCCT failed" when its fillet raises or does not build.

Both sides get the prepared solid and its TopoDS edges: selection, Workplane wrapping
and ``clean()`` are outside the timings.  The blend distance samples our blend faces
only where the points lie inside the trimmed face (a grid over the face's UV box would
also take points of the surface beyond its trimming, wherever an end face cuts the
blend obliquely, as on the Bézier part), and measures to OCCT's fillet faces only
(``NewFaces``), not to base faces it might happen to pass near.  On the curved cases
the distance mostly measures OCCT's approximation of the rolling-ball surface, not
ours: compare with the continuity columns and see docs/blending.md.

Run: ``python benchmarks/vs_occt.py [--repeats N] [--quick]`` (``make bench`` does).
Issue 5 carries the target (ratio ≤ 1); this measures where we are.
"""

from __future__ import annotations

import argparse
import importlib
import math
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, List, Sequence, Tuple

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "examples"))

import cadquery as cq  # noqa: E402
from OCP.BRep import BRep_Tool  # noqa: E402
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface  # noqa: E402
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex  # noqa: E402
from OCP.BRepClass import BRepClass_FaceClassifier  # noqa: E402
from OCP.BRepExtrema import BRepExtrema_DistShapeShape  # noqa: E402
from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet  # noqa: E402
from OCP.BRepTools import BRepTools  # noqa: E402
from OCP.GCPnts import GCPnts_AbscissaPoint  # noqa: E402
from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve  # noqa: E402
from OCP.TColgp import TColgp_Array1OfPnt2d  # noqa: E402
from OCP.TopAbs import TopAbs_IN, TopAbs_ON, TopAbs_REVERSED  # noqa: E402
from OCP.TopoDS import TopoDS_Edge, TopoDS_Face, TopoDS_Shape  # noqa: E402
from OCP.gp import gp_Pnt, gp_Pnt2d, gp_Vec  # noqa: E402

from cq_vrfillet import laws  # noqa: E402
from cq_vrfillet.check import blend_faces, continuity  # noqa: E402
from cq_vrfillet.fillet import vr_fillet  # noqa: E402
from cq_vrfillet.laws import RadiusLaw  # noqa: E402
from test_fillet import (box_edge, cylinder_on_plate_ring, l_block_inner_edge, rib_toe, top_ring,  # noqa: E402
                         two_cylinder_rings)

import bracket as bracket_example  # noqa: E402
import fig11_bezier  # noqa: E402

Prepared = Tuple[TopoDS_Shape, List[TopoDS_Edge]]

NUMERIC_STAGES = ("march_spine", "fit_spine", "build_blend_surface")
#: the numeric stages as one stage of :class:`StageTimers`: the names ``vr_fillet`` calls
#: in ``cq_vrfillet.fillet``, whose time together is the "numeric" column
NUMERIC = (("numeric", "cq_vrfillet.fillet", NUMERIC_STAGES),)


class OcctFailed(Exception):
    """OCCT's fillet raised (StdFail_NotDone through OCP) or did not build."""


@dataclass(frozen=True)
class Case:
    """A solid and edges to fillet, the constant radius, and the θ laws to compare (none: skip)."""

    name: str
    prepare: Callable[[], Prepared]
    radius: float
    theta_laws: Tuple[RadiusLaw, ...] = ()
    quick: bool = False  # part of the --quick run


def _selected(workplane: cq.Workplane) -> Prepared:
    return workplane.findSolid().wrapped, [e.wrapped for e in workplane.vals()]


def _bracket(points) -> Callable[[], Prepared]:
    def prepare() -> Prepared:
        part = bracket_example.bracket()
        return part.val().wrapped, [part.edges(bracket_example.Near(p)).val().wrapped for p in points]
    return prepare


def _bezier(index: int) -> Callable[[], Prepared]:
    """The Fig. 11 solid (two bicubic Bézier patches in a box) and its edge ``index``:
    15 is B1 ∩ B2 (Bézier/Bézier, concave), 12 the wall B2 against the top plane (convex)."""
    def prepare() -> Prepared:
        solid = fig11_bezier.build_part().val()
        return solid.wrapped, [solid.Edges()[index].wrapped]
    return prepare


PART_11752 = ROOT.parent / "shared" / "parts" / "11752.stp"


def _real_part_rims(count: int) -> Callable[[], Prepared]:
    """The first ``count`` hole rims (a plane against a perpendicular cylinder, radius > 1)
    of the real part 11752.stp (1018 faces), as tests/test_real_part.py picks them."""
    def prepare() -> Prepared:
        from test_real_part import _rims

        part = cq.importers.importStep(str(PART_11752)).val()
        return part.wrapped, [e.wrapped for e in _rims(part, count)]
    return prepare


CASES = [
    Case("box edge", lambda: _selected(box_edge()), 1.0, (laws.arc_length(1.0), laws.chord(1.5)), quick=True),
    Case("cylinder top ring", lambda: _selected(top_ring()), 1.0),
    Case("concave L edge", lambda: _selected(l_block_inner_edge()), 1.0),
    Case("rib toe (concave)", lambda: _selected(rib_toe()), 1.0),
    Case("cylinder on 30° plate", lambda: _selected(cylinder_on_plate_ring()), 1.0,
         (laws.arc_length(1.0), laws.chord(1.5)), quick=True),
    Case("two cylinders R3 ∪ R2", lambda: _selected(two_cylinder_rings()), 0.5,
         (laws.arc_length(1.0, r_max=8.0), laws.chord(0.8))),
    Case("box top loop, 4 mitres", lambda: _selected(cq.Workplane().box(10, 8, 4).edges(">Z")), 1.0),
    Case("box 12 edges, 8 spheres", lambda: _selected(cq.Workplane().box(10, 8, 4).edges()), 1.0),
    Case("D-shaft loop, 2 mitres", lambda: _selected(cq.Workplane().circle(5).extrude(8).cut(
        cq.Workplane().center(4, 0).rect(2, 12).extrude(8)).edges(">Z")), 0.8),
    Case("round box top, mitres", lambda: _selected(cq.Workplane().box(10, 8, 4).edges("|Z and >X")
                                                                .fillet(1.5).edges(">Z")), 0.8),
    Case("tube, every edge", lambda: _selected(cq.Workplane().circle(10).circle(7).extrude(20).edges()), 0.5),
    Case("slot top loop", lambda: _selected(cq.Workplane().slot2D(10, 4).extrude(3).edges(">Z")), 0.5),
    Case("rounded rect top loop", lambda: _selected(cq.Workplane().rect(10, 6).extrude(3).edges("|Z").fillet(1.0)
                                                    .edges(">Z")), 0.5),
    Case("bracket convex edge", _bracket([bracket_example.EDGES["convex upright top, inner"]]), math.sqrt(2.0)),
    Case("bracket concave edge", _bracket([bracket_example.EDGES["concave plate/upright, front piece"]]),
         math.sqrt(2.0)),
    Case("bracket, example's 8", _bracket(list(bracket_example.EDGES.values())), math.sqrt(2.0),
         (laws.arc_length(2.0), laws.chord(2.0))),
    Case("Bézier B1 ∩ B2", _bezier(15), 3.0, (laws.arc_length(3.0), laws.chord(3.0)), quick=True),
    Case("Bézier wall/plane", _bezier(12), 1.0, (laws.arc_length(1.0), laws.chord(1.5))),
]
if PART_11752.exists():  # the shared real part, where it is present
    CASES += [Case("11752.stp, 1 hole rim", _real_part_rims(1), 0.3),
              Case("11752.stp, 10 hole rims", _real_part_rims(10), 0.3)]


# -- timing ---------------------------------------------------------------------------

class StageTimers:
    """While active, the stages' functions are wrapped in their modules by timers that add
    their seconds to ``seconds[stage]`` (the outermost call only, when they nest)."""

    def __init__(self, stages: Sequence[Tuple[str, str, Tuple[str, ...]]]) -> None:
        self.stages = stages
        self.seconds: Dict[str, float] = {}
        self._depth: Dict[str, int] = {}
        self._saved: List[Tuple[object, str, Callable]] = []

    def _timed(self, stage: str, fn: Callable) -> Callable:
        def timed(*args, **kwargs):
            self._depth[stage] = self._depth.get(stage, 0) + 1
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self._depth[stage] -= 1
                if self._depth[stage] == 0:
                    self.seconds[stage] = self.seconds.get(stage, 0.0) + time.perf_counter() - t0
        return timed

    def __enter__(self) -> "StageTimers":
        self.seconds = {stage: 0.0 for stage, _, _ in self.stages}
        for stage, module_name, names in self.stages:
            module = importlib.import_module(module_name)
            for name in names:
                fn = getattr(module, name)  # AttributeError: a stage renamed, fix its table
                self._saved.append((module, name, fn))
                setattr(module, name, self._timed(stage, fn))
        return self

    def __exit__(self, *exc) -> None:
        for module, name, fn in reversed(self._saved):
            setattr(module, name, fn)
        self._saved.clear()


#: Each side runs once untimed before its timed runs.  The first runs on a solid are slow
#: on both sides, OCCT's most: its fillet of the 30° plate took 7.2 and 5.9 ms on its
#: first two runs and 2.5 ms from the third on (ours 54 ms, then 42), so a median of
#: three timed runs from the first was the second run's, twice the steady cost.
WARM_UP = 1


def time_runs(fn: Callable[[], object], repeats: int):
    """Median seconds of ``repeats`` runs after one untimed run (:data:`WARM_UP`), the
    median share of the numeric stages, the last result."""
    times, shares, result = [], [], None
    for _ in range(WARM_UP):
        fn()
    for _ in range(repeats):
        with StageTimers(NUMERIC) as clock:
            t0 = time.perf_counter()
            result = fn()
            seconds = time.perf_counter() - t0
        times.append(seconds)
        shares.append(clock.seconds["numeric"] / seconds)
    return statistics.median(times), statistics.median(shares), result


def time_occt(fn: Callable[[], object], repeats: int):
    """Median seconds of ``repeats`` OCCT runs after one untimed run (:data:`WARM_UP`) and
    the last result, or NaN and the exception it raised."""
    times, result = [], None
    try:
        for _ in range(WARM_UP):
            fn()
    except Exception as exc:  # OCCT's StdFail_NotDone and friends
        return math.nan, exc
    for _ in range(repeats):
        t0 = time.perf_counter()
        try:
            result = fn()
        except Exception as exc:  # OCCT's StdFail_NotDone and friends
            return math.nan, exc
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


# -- OCCT's fillets ---------------------------------------------------------------------

def _built(maker: BRepFilletAPI_MakeFillet) -> Tuple[TopoDS_Shape, List[TopoDS_Face]]:
    maker.Build()
    if not maker.IsDone():
        raise OcctFailed("BRepFilletAPI_MakeFillet is not done")
    shape = maker.Shape()
    faces = [f for i in range(1, maker.NbSurfaces() + 1) for f in maker.NewFaces(i)]
    return shape, faces


def occt_constant(solid: TopoDS_Shape, edges: Sequence[TopoDS_Edge], radius: float):
    """OCCT's constant fillet: the new solid and its fillet faces."""
    maker = BRepFilletAPI_MakeFillet(solid)
    for edge in edges:
        maker.Add(radius, edge)
    return _built(maker)


#: per contour edge (IC, IinC): the (relative spine parameter, radius) pairs
RadiusPlan = Dict[Tuple[int, int], List[Tuple[float, float]]]


def occt_variable(solid: TopoDS_Shape, edges: Sequence[TopoDS_Edge], plan: RadiusPlan):
    """OCCT's variable fillet through the planned (relative parameter, radius) pairs."""
    maker = BRepFilletAPI_MakeFillet(solid)
    for edge in edges:
        if maker.Contour(edge) == 0:
            maker.Add(edge)
    for (contour, index), pairs in plan.items():
        array = TColgp_Array1OfPnt2d(1, len(pairs))
        for i, (x, r) in enumerate(pairs, start=1):
            array.SetValue(i, gp_Pnt2d(x, r))
        maker.SetRadius(array, contour, index)
    return _built(maker)


def _edge_positions(edge: TopoDS_Edge, forward: bool, centres: np.ndarray):
    """Where each ball centre's perpendicular foot lies along ``edge``: its relative arc
    length x in [0, 1] in the contour's direction and its distance; NaN distance where
    the centre is beyond the edge's ends (x then from the end tangent's extension)."""
    adaptor = BRepAdaptor_Curve(edge)
    u0, u1 = adaptor.FirstParameter(), adaptor.LastParameter()
    length = GCPnts_AbscissaPoint.Length_s(adaptor)
    curve = BRep_Tool.Curve_s(edge, u0, u1)
    ends = []
    for u, sign in ((u0, -1.0), (u1, 1.0)):
        point, tangent = gp_Pnt(), gp_Vec()
        adaptor.D1(u, point, tangent)
        ends.append((np.array(point.Coord()), np.array(tangent.Normalized().Coord()), sign))
    x = np.empty(len(centres))
    distance = np.full(len(centres), math.nan)
    for k, centre in enumerate(centres):
        projector = GeomAPI_ProjectPointOnCurve(gp_Pnt(*centre), curve, u0, u1)
        if projector.NbPoints() > 0:
            u = projector.LowerDistanceParameter()
            x[k] = GCPnts_AbscissaPoint.Length_s(adaptor, u0, u) / length
            distance[k] = projector.LowerDistance()
        else:
            p0, t0, _ = ends[0]
            p1, t1, _ = ends[1]
            before, after = float(np.dot(centre - p0, t0)), float(np.dot(centre - p1, t1))
            x[k] = before / length if abs(before) < abs(after) else 1.0 + after / length
    if not forward:
        x = 1.0 - x
    return x, distance


def radius_plan(solid: TopoDS_Shape, edges: Sequence[TopoDS_Edge], spines: Sequence) -> RadiusPlan:
    """The (relative spine parameter, radius) pairs of every edge of OCCT's contours of
    ``edges``, from our spines' samples: each sample goes to the edge its ball centre
    projects onto most closely; the values at an edge's ends are interpolated."""
    maker = BRepFilletAPI_MakeFillet(solid)
    for edge in edges:
        if maker.Contour(edge) == 0:
            maker.Add(edge)
    centres = np.vstack([s.points for s in spines])
    radii = np.concatenate([s.radius for s in spines])
    slots, positions, distances = [], [], []
    for contour in range(1, maker.NbContours() + 1):
        for index in range(1, maker.NbEdges(contour) + 1):
            edge = maker.Edge(contour, index)
            x, d = _edge_positions(edge, edge.Orientation() != TopAbs_REVERSED, centres)
            slots.append((contour, index, maker.Closed(contour) and maker.NbEdges(contour) == 1))
            positions.append(x)
            distances.append(d)
    distances = np.array(distances)
    interior = np.isfinite(distances)
    owner = np.argmin(np.where(interior, distances, np.inf), axis=0)
    beyond = ~interior.any(axis=0)  # the spine's run past the ends
    plan: RadiusPlan = {}
    for slot, (contour, index, periodic) in enumerate(slots):
        own = (owner == slot) & ~beyond
        if periodic:
            x, r = positions[slot][own], radii[own]
            order = np.argsort(x)
            end = float(np.interp(0.0, x[order], r[order], period=1.0))
        else:
            near = own | (beyond & (np.abs(positions[slot] - 0.5) < 0.5 + 0.25))
            x, r = positions[slot][near], radii[near]
            order = np.argsort(x)
            x, r = x[order], r[order]
        pairs = [(0.0, end if periodic else float(np.interp(0.0, x, r)))]
        pairs += [(float(a), float(b)) for a, b in zip(x, r) if 1e-6 < a < 1.0 - 1e-6]
        pairs.append((1.0, end if periodic else float(np.interp(1.0, x, r))))
        plan[(contour, index)] = pairs
    return plan


# -- accuracy -------------------------------------------------------------------------

def blend_distance(ours: TopoDS_Shape, occt_faces: Sequence[TopoDS_Face], across: int = 7, along: int = 15) -> float:
    """Largest distance from points inside our blend faces to OCCT's fillet faces."""
    shape = cq.Shape.cast(ours)
    worst = 0.0
    for index in blend_faces(shape):
        face = shape.Faces()[index].wrapped
        u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
        surface = BRepAdaptor_Surface(face)
        for u in np.linspace(u0, u1, across):
            for v in np.linspace(v0, v1, along):
                if BRepClass_FaceClassifier(face, gp_Pnt2d(u, v), 1e-9).State() not in (TopAbs_IN, TopAbs_ON):
                    continue
                vertex = BRepBuilderAPI_MakeVertex(surface.Value(u, v)).Vertex()
                worst = max(worst, min(BRepExtrema_DistShapeShape(vertex, f).Value() for f in occt_faces))
    return worst


def _continuity(shape: TopoDS_Shape) -> str:
    report = continuity(shape)
    return f"{report.worst_gap:8.1e} {report.worst_angle:8.1e}"


# -- the two sections -----------------------------------------------------------------

def constant_section(cases: Sequence[Case], repeats: int) -> None:
    print(f"constant law, medians of {repeats} after {WARM_UP} untimed: ours = vr_fillet(laws.constant(R)), OCCT = BRepFilletAPI_MakeFillet(R)")
    print(f"{'case':24s} {'R':>6s} {'ours s':>8s} {'OCCT s':>8s} {'ours/OCCT':>10s} {'numeric':>8s} "
          f"{'distance':>9s} {'gap':>8s} {'angle':>8s}")
    for case in cases:
        solid, edges = case.prepare()
        law = laws.constant(case.radius)
        t_ours, share, ours = time_runs(lambda: vr_fillet(solid, edges, law), repeats)
        t_occt, theirs = time_occt(lambda: occt_constant(solid, edges, case.radius), repeats)
        if isinstance(theirs, Exception):
            occt_columns = f"{'OCCT failed':>8s} {'':>10s} {share:8.0%} {'':>9s}"
        else:
            occt_columns = (f"{t_occt:8.4f} {t_ours / t_occt:10.1f} {share:8.0%} "
                            f"{blend_distance(ours, theirs[1]):9.1e}")
        print(f"{case.name:24s} {case.radius:6.3f} {t_ours:8.4f} {occt_columns} {_continuity(ours)}", flush=True)


def theta_section(cases: Sequence[Case], repeats: int) -> None:
    print(f"\nθ laws, medians of {repeats} after {WARM_UP} untimed: OCCT = BRepFilletAPI_MakeFillet with (relative parameter, radius) "
          f"pairs from our spine")
    print(f"{'case':24s} {'law':22s} {'r range':>13s} {'ours s':>8s} {'OCCT s':>8s} {'ours/OCCT':>10s} "
          f"{'distance':>9s} {'gap':>8s} {'angle':>8s} {'OCCT gap':>8s} {'OCCT ang':>8s}")
    for case in cases:
        if not case.theta_laws:
            continue
        solid, edges = case.prepare()
        for law in case.theta_laws:
            records: list = []

            def ours_run():
                records.clear()
                return vr_fillet(solid, edges, law, records=records)

            t_ours, _, ours = time_runs(ours_run, repeats)
            plan = radius_plan(solid, edges, [record.spine for record in records])
            radii = [r for pairs in plan.values() for _, r in pairs]
            t_occt, theirs = time_occt(lambda: occt_variable(solid, edges, plan), repeats)
            head = f"{case.name:24s} {law.name:22s} {min(radii):6.3f}-{max(radii):6.3f} {t_ours:8.4f}"
            if isinstance(theirs, Exception):
                print(f"{head} {'OCCT failed':>19s} {'':>9s} {_continuity(ours)} ({type(theirs).__name__})",
                      flush=True)
                continue
            print(f"{head} {t_occt:8.4f} {t_ours / t_occt:10.1f} {blend_distance(ours, theirs[1]):9.1e} "
                  f"{_continuity(ours)} {_continuity(theirs[0])}", flush=True)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="runs per median (default 3)")
    parser.add_argument("--quick", action="store_true", help="three cases, one run each")
    parser.add_argument("--section", choices=("constant", "theta", "both"), default="both")
    parser.add_argument("--case", action="append", help="only the cases whose names contain this (repeatable)")
    args = parser.parse_args(argv)
    cases = [c for c in CASES if c.quick] if args.quick else CASES
    if args.case:
        cases = [c for c in cases if any(part in c.name for part in args.case)]
    repeats = 1 if args.quick else args.repeats
    start = time.perf_counter()
    if args.section in ("constant", "both"):
        constant_section(cases, repeats)
    if args.section in ("theta", "both"):
        theta_section(cases, repeats)
    print(f"\n(total {time.perf_counter() - start:.0f} s; times are medians on a shared machine: read the ratios)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
