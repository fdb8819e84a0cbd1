"""The ``vrfillet`` command line.

Subcommands:
    vrfillet laws [--theta θ ...]          the radius laws and their values at some angles
    vrfillet spine FILE.step --edge N --law NAME:VALUE[:P] [--r-max R] [--method march|trace]
                   [--csv OUT.csv]         march (or trace) the spine of edge N of a STEP part;
                                           a JSON summary on stdout
    vrfillet fillet IN.step --edges SELECTOR --law NAME:VALUE[:P] [--kind K] -o OUT.step
                                           each blend face of OUT.step named by its law
    vrfillet check FILE.step [--law NAME:VALUE]   continuity report (JSON); exit 1 past a limit
    vrfillet check FILE.step [--gap-limit G] [--angle-limit A] [--law-limit L] [--tangent-angle DEG]
                   [--samples N]           the continuity report of the tangent edges as JSON,
                                           with the law residual of every blend face named by
                                           its law (a file vrfillet fillet or export_step wrote);
                                           exit 0 when within the limits, 1 when one is passed,
                                           2 when the file cannot be read
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from typing import Optional, Sequence

import numpy as np

from . import laws as law_module
from .errors import LawError, VRFilletError

LAW_NAMES = {
    "constant": law_module.constant,
    "arc_length": law_module.arc_length,
    "circular_area": law_module.circular_area,
    "area": law_module.area,
    "range_distance": law_module.range_distance,
    "circular_distance": law_module.circular_distance,
    "chord": law_module.chord,
    "power": law_module.power,
}


def parse_law(spec: str, r_max: Optional[float] = None, eps: Optional[float] = None) -> law_module.RadiusLaw:
    """A law from ``NAME:VALUE`` (``power:C:P`` for the power family), e.g. ``arc_length:1.0``.

    Raises:
        LawError: for an unknown name or malformed numbers, naming the spec.
    """
    parts = spec.split(":")
    name = parts[0].strip()
    if name not in LAW_NAMES:
        raise LawError(f"unknown law {name!r} in {spec!r}; known: {', '.join(sorted(LAW_NAMES))}")
    expected = 3 if name == "power" else 2
    if len(parts) != expected:
        form = "power:C:P" if name == "power" else f"{name}:VALUE"
        raise LawError(f"law spec {spec!r} should read {form}")
    try:
        values = [float(x) for x in parts[1:]]
    except ValueError as exc:
        raise LawError(f"law spec {spec!r}: {exc}") from None
    return LAW_NAMES[name](*values, eps=eps, r_max=r_max)


def _cmd_laws(args: argparse.Namespace) -> int:
    thetas = args.theta or [math.pi / 6, math.pi / 4, math.pi / 3, math.pi / 2, 2 * math.pi / 3]
    rows = []
    for name, make in LAW_NAMES.items():
        law = make(1.0, 1.0) if name == "power" else make(1.0)
        rows.append({"law": law.name, "r": {f"{t:.6g}": float(law(t)) for t in thetas}})
    json.dump(rows, sys.stdout, indent=2)
    print()
    return 0


def _cmd_spine(args: argparse.Namespace) -> int:
    import cadquery as cq

    from .edges import edge_surfaces
    from .hdtrace import trace_spine_hd
    from .march import march_spine

    law = parse_law(args.law, r_max=args.r_max)
    shape = cq.importers.importStep(args.file).val()
    edges = shape.Edges()
    if not 0 <= args.edge < len(edges):
        print(f"vrfillet: edge index {args.edge} out of range: the part has {len(edges)} edges", file=sys.stderr)
        return 2
    edge = edges[args.edge]
    setup = edge_surfaces(shape, edge)
    method = march_spine if args.method == "march" else trace_spine_hd
    spine = method(setup.P, setup.Q, law, edge)
    if args.csv:
        with open(args.csv, "w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["x", "y", "z", "s", "t", "u", "v", "r", "theta"])
            writer.writerows(np.round(spine.states, 12).tolist())
    summary = {
        "edge": args.edge,
        "convex": setup.convex,
        "law": law.name,
        "method": args.method,
        "samples": len(spine),
        "closed": spine.closed,
        "ends": list(spine.end_reasons),
        "length": spine.length(),
        "radius": [float(spine.radius.min()), float(spine.radius.max())],
        "theta": [float(spine.theta.min()), float(spine.theta.max())],
    }
    json.dump(summary, sys.stdout, indent=2)
    print()
    return 0


def _cmd_check(args: argparse.Namespace) -> int:
    import cadquery as cq

    from .check import continuity

    if args.samples < 2:
        print(f"vrfillet: --samples must be at least 2, got {args.samples}", file=sys.stderr)
        return 2
    from .records import import_step

    try:  # with the laws its blend faces are named by, when export_step wrote it
        shape = import_step(args.file)
    except Exception as exc:  # StepFileError; OCCT may raise its own failures
        print(f"vrfillet: cannot read STEP file {args.file!r}: {exc}", file=sys.stderr)
        return 2
    if not isinstance(shape, cq.Shape) or shape.wrapped.IsNull():
        print(f"vrfillet: STEP file {args.file!r} holds no shape", file=sys.stderr)
        return 2
    report = continuity(shape, tangent_angle=math.radians(args.tangent_angle), samples=args.samples,
                        gap_limit=args.gap_limit, angle_limit=args.angle_limit, law_limit=args.law_limit)
    out = report.to_dict()
    ok = report.ok
    from .check import BALL_SIDE_LIMIT, ball_sides

    sides = ball_sides(shape)  # our blend faces' balls against their base faces
    out["ball_sides"] = {"limit": BALL_SIDE_LIMIT, "worst": max((b.worst for b in sides), default=0.0),
                         "blend_faces": [b.to_dict() for b in sides]}
    ok = ok and all(b.worst < BALL_SIDE_LIMIT for b in sides)
    out["ok"] = ok
    if args.law:
        from .check import law_residuals

        law = parse_law(args.law, r_max=args.r_max)
        residuals = law_residuals(shape, law)
        out["law_residuals"] = [r.to_dict() for r in residuals]
        out["law"] = {"law": law.name, "limit": args.law_limit,
                      "worst": max((r.law for r in residuals), default=0.0), "blend_faces": len(residuals)}
        ok = ok and all(r.law <= args.law_limit for r in residuals)
        out["ok"] = ok
    json.dump(out, sys.stdout, indent=2)
    print()
    return 0 if ok else 1


def _cmd_fillet(args: argparse.Namespace) -> int:
    import cadquery as cq

    from .fillet import vr_fillet

    law = parse_law(args.law, r_max=args.r_max)
    try:
        part = cq.importers.importStep(args.file)
    except Exception as exc:
        print(f"vrfillet: cannot read STEP file {args.file!r}: {exc}", file=sys.stderr)
        return 2
    selection = part.edges(args.edges)
    edges = selection.vals()
    if not edges:
        print(f"vrfillet: the selector {args.edges!r} selects no edge of {args.file!r}", file=sys.stderr)
        return 2
    from .check import continuity
    from .topology import volume

    solid = part.findSolid()
    result = cq.Shape.cast(vr_fillet(solid, edges, law, kind=args.kind, tol=args.tol))
    from .records import export_step

    export_step(result, args.output)  # each blend face named by its law, for vrfillet check
    report = continuity(result)
    summary = {
        "input": args.file, "output": args.output, "edges": len(edges), "law": law.name, "kind": args.kind,
        "valid": result.isValid(), "faces": len(result.Faces()),
        "volume": {"before": volume(solid.wrapped), "after": volume(result.wrapped)},
        "worst_gap": report.worst_gap, "worst_angle": report.worst_angle,
    }
    json.dump(summary, sys.stdout, indent=2)
    print()
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="vrfillet", description="Variable-radius rolling-ball fillets.")
    sub = parser.add_subparsers(dest="command", required=True)
    p_laws = sub.add_parser("laws", help="list the radius laws and their values")
    p_laws.add_argument("--theta", type=float, action="append", help="an angle in radians (repeatable)")
    p_laws.set_defaults(run=_cmd_laws)
    p_spine = sub.add_parser("spine", help="trace the spine of one edge of a STEP part")
    p_spine.add_argument("file", help="the STEP file")
    p_spine.add_argument("--edge", type=int, required=True, help="index of the edge in the part's edge list")
    p_spine.add_argument("--law", required=True, help="NAME:VALUE, or power:C:P")
    p_spine.add_argument("--r-max", type=float, default=None, help="the law's largest radius (sets ε)")
    p_spine.add_argument("--method", choices=("march", "trace"), default="march")
    p_spine.add_argument("--csv", help="write the samples to this CSV file")
    p_spine.set_defaults(run=_cmd_spine)
    p_check = sub.add_parser("check", help="continuity (position gap, normal angle) across the tangent edges of a "
                             "STEP part, and each blend's ball against its base faces")
    p_check.add_argument("file", help="the STEP file")
    p_check.add_argument("--gap-limit", type=float, default=1e-7, help="largest position gap, model units (1e-7)")
    p_check.add_argument("--angle-limit", type=float, default=1e-6, help="largest normal angle, radians (1e-6)")
    p_check.add_argument("--tangent-angle", type=float, default=5.0,
                         help="edges whose face normals agree within this angle, in degrees, are checked (5)")
    p_check.add_argument("--samples", type=int, default=32, help="samples per edge (32)")
    p_check.add_argument("--law", help="also measure this radius law (NAME:VALUE) on every blend face "
                                       "(the laws the file's faces are named by are measured anyway)")
    p_check.add_argument("--r-max", type=float, default=None, help="the law's r_max (sets ε)")
    p_check.add_argument("--law-limit", type=float, default=1e-7, help="largest relative law residual (1e-7)")
    p_check.set_defaults(run=_cmd_check)
    p_fillet = sub.add_parser("fillet", help="variable-radius fillet of edges of a STEP part")
    p_fillet.add_argument("file", help="the STEP file to read")
    p_fillet.add_argument("--edges", required=True, help="a CadQuery edge selector, e.g. '|Z' or '>Z and >X'")
    p_fillet.add_argument("--law", required=True, help="NAME:VALUE, or power:C:P")
    p_fillet.add_argument("--r-max", type=float, default=None, help="the law's largest radius (sets ε)")
    p_fillet.add_argument("--kind", choices=("spherical", "circular"), default="spherical")
    p_fillet.add_argument("--tol", type=float, default=None,
                          help="fitting tolerance, model units (default 1e-7, or 1e-10 of the part's size if larger)")
    p_fillet.add_argument("-o", "--output", required=True, help="the STEP file to write")
    p_fillet.set_defaults(run=_cmd_fillet)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.run(args))
    except VRFilletError as exc:
        print(f"vrfillet: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
