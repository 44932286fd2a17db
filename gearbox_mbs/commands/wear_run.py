"""`gearbox-mbs wear-run`: wear grown over operating hours, with the remaining useful life."""

from __future__ import annotations

import json
import sys

from gearbox_mbs.commands.arguments import config_args, number, output_args


def add_parser(sub):
    p = sub.add_parser(
        "wear-run",
        help="grow the wear over operating hours (Archard on short dynamic runs) and estimate the remaining life",
    )
    config_args(p)
    p.add_argument(
        "--hours", type=number(0, 1e6, low_open=True), default=100.0, help="operating hours (h, default 100)"
    )
    p.add_argument(
        "--intervals",
        type=number(1, 1000, integer=True),
        default=5,
        help="intervals the hours are cut into, a short simulation each (default 5)",
    )
    p.add_argument(
        "--seeds",
        type=number(1, 100, integer=True),
        default=1,
        help="random seeds of the tooth-to-tooth scatter, from wear.seed on (default 1)",
    )
    output_args(
        p,
        "runs/wear_run",
        "output folder",
        "an earlier wear_run folder",
        json_help="print rul.json instead of the summary line",
    )


def run(args) -> int:
    from gearbox_mbs.jobs.wear_run import run_wear_run

    rul = run_wear_run(
        config=args.config,
        preset=args.preset,
        hours=float(args.hours),
        intervals=int(args.intervals),
        seeds=int(args.seeds),
        out=args.out,
        progress=not args.quiet,
    )
    if args.json:
        print(json.dumps(rul, indent=2))
    else:
        d = rul["depth_threshold"]["crossing"]
        where = "not reached" if d["median_h"] is None else f"reached at {d['median_h']:.4g} h (median)"
        print(
            f"{args.out}: wear grown over {rul['hours']:g} h, {len(rul['seeds'])} seed(s); depth threshold "
            f"{rul['depth_threshold']['threshold_um']:g} um {where}",
            file=sys.stderr,
        )
    return 0
