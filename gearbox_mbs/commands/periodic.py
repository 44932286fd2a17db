"""`gearbox-mbs periodic`: periodic steady states continued over the input speed, by shooting on
the 18-DoF reference, with their Floquet multipliers, bifurcations and dynamic factors."""

from __future__ import annotations

import sys

from gearbox_mbs.commands.arguments import config_args, output_args, wear_args
from gearbox_mbs.jobs.periodic import MAX_POINTS, run_periodic
from gearbox_mbs.results.files import json_text


def add_parser(sub):
    p = sub.add_parser("periodic", help="periodic orbits over the input speed: shooting, continuation, Floquet")
    config_args(p)
    p.add_argument(
        "--speeds-rpm",
        required=True,
        metavar="START:STOP:STEP",
        help=f"input speeds (rpm) from START towards STOP (either order, in [1, 1e5]), points about STEP apart "
        f"(0 < STEP <= |STOP - START|, at most {MAX_POINTS} steps); the continuation passes folds",
    )
    wear_args(p)
    output_args(
        p,
        "runs/periodic",
        "output folder",
        "an earlier periodic folder",
        json_help="print the summary (points, folds, period doublings) as JSON",
    )


def run(args) -> int:
    over = {}
    if args.wear_model is not None:
        over["wear.model"] = args.wear_model
    if args.severity is not None:
        over["wear.severity"] = args.severity
    summary = run_periodic(
        config=args.config,
        preset=args.preset,
        overrides=over,
        speeds_rpm=args.speeds_rpm,
        out=args.out,
        progress=not args.quiet,
    )
    if args.json:
        print(json_text(summary))
    else:
        points = summary["points"]
        unstable = sum(not p["stable"] for p in points)
        print(
            f"{args.out}: {len(points)} periodic orbits {points[0]['speed_rpm']:.6g}..{points[-1]['speed_rpm']:.6g} "
            f"rpm, {unstable} unstable; folds at {summary['folds_rpm'] or 'none'}, period doublings at "
            f"{summary['period_doublings_rpm'] or 'none'}, Neimark-Sacker at {summary['neimark_sacker_rpm'] or 'none'}"
        )
    if summary["error"]:
        print(f"gearbox-mbs: periodic: the branch ended early: {summary['error']}", file=sys.stderr)
        return 1
    return 0
