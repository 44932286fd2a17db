"""`gearbox-mbs bifurcation`: Poincare points of the transmission error against a swept input
speed or load torque, up and down, by quasi-static continuation."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gearbox_mbs.bifurcation_config import (
    DIRECTIONS,
    MAX_MESH_PERIODS,
    MAX_STEPS,
    PARAMETERS,
    SPEED_RPM,
    TORQUE_NM,
    BifurcationConfig,
)
from gearbox_mbs.commands.arguments import (
    checked_model_kind,
    config_args,
    model_args,
    model_override,
    number,
    output_args,
    sample_rate_arg,
    wear_args,
)
from gearbox_mbs.config import check_number, load_config
from gearbox_mbs.errors import ConfigError
from gearbox_mbs.jobs.bifurcation import run_bifurcation
from gearbox_mbs.models.kinds import KINDS

FLAG_KEYS = (
    ("parameter", "bifurcation.parameter"),
    ("steps", "bifurcation.steps"),
    ("direction", "bifurcation.direction"),
    ("settle_periods", "bifurcation.settle_mesh_periods"),
    ("settle_time_constants", "bifurcation.settle_time_constants"),
    ("record_periods", "bifurcation.record_mesh_periods"),
    ("section_phase", "bifurcation.section_phase"),
    ("stage", "bifurcation.stage"),
    ("wear_model", "wear.model"),
    ("severity", "wear.severity"),
    ("sample_rate", "solver.sample_rate_hz"),
)


def number_list(text):
    """argparse type for --portraits: a non-empty comma-separated list of finite numbers."""
    items = [v.strip() for v in text.split(",")]
    if not text.strip() or "" in items:
        raise argparse.ArgumentTypeError(f"{text!r}: allowed a comma-separated list of numbers, e.g. 2200,2800")
    return [number()(v) for v in items]


def add_parser(sub):
    p = sub.add_parser("bifurcation", help="bifurcation diagram: Poincare TE points over a swept speed or torque")
    config_args(p)
    d = BifurcationConfig()  # the [bifurcation] defaults, which each flag replaces
    p.add_argument(
        "--parameter",
        choices=PARAMETERS,
        help=f"swept parameter: input speed (rpm) or load torque (N m); replaces [bifurcation] parameter "
        f"(default {d.parameter})",
    )
    p.add_argument(
        "--from",
        dest="start",
        type=number(),
        metavar="X",
        help="start of the range (rpm or N m); replaces [bifurcation] from_rpm / from_nm (default 0.5 x the "
        "operating input speed, or 0.25 x load.torque_nm)",
    )
    p.add_argument(
        "--to",
        dest="stop",
        type=number(),
        metavar="Y",
        help="end of the range (rpm or N m), above --from; replaces [bifurcation] to_rpm / to_nm (default 1.5 x "
        "the operating input speed, or 1.5 x load.torque_nm)",
    )
    p.add_argument(
        "--steps",
        type=number(2, MAX_STEPS, integer=True),
        help=f"parameter values per branch, 2..{MAX_STEPS} (default {d.steps})",
    )
    p.add_argument("--direction", choices=DIRECTIONS, help=f"up, down or both branches (default {d.direction})")
    p.add_argument(
        "--settle-periods",
        type=number(0, MAX_MESH_PERIODS, integer=True),
        help=f"mesh periods (of the slower mesh) discarded per step, 0..{MAX_MESH_PERIODS:g} "
        f"(default {d.settle_mesh_periods})",
    )
    p.add_argument(
        "--settle-time-constants",
        type=number(0.0, 100.0),
        help="and at least this many 1/(zeta omega) of the slowest damped linear mode, 0..100 (default 6)",
    )
    p.add_argument(
        "--record-periods",
        type=number(8, MAX_MESH_PERIODS, integer=True),
        help=f"mesh periods recorded per step, 8..{MAX_MESH_PERIODS:g} (default {d.record_mesh_periods})",
    )
    p.add_argument(
        "--section-phase",
        type=number(0.0, 1.0, high_open=True),
        help=f"mesh phase of the Poincare section, fraction of the mesh period in [0, 1) (default {d.section_phase:g})",
    )
    p.add_argument(
        "--stage",
        type=number(1, 2, integer=True),
        help=f"stage of the diagram and the jumps, 1 or 2 (default {d.stage})",
    )
    p.add_argument(
        "--portraits",
        type=number_list,
        default=[],
        metavar="X,Y",
        help="phase portraits at these parameter values (rpm or N m; default none)",
    )
    # A continuation restarts each step from the 18 plant coordinates: only kinds that have no others.
    model_args(p, tuple(name for name, kind in KINDS.items() if kind.continues_from_plant_state))
    wear_args(p)
    sample_rate_arg(p)
    p.add_argument("--resume", action="store_true", help="continue the chains from the step records in --out")
    output_args(p, "runs/bifurcation", "bifurcation folder", "an earlier one", json_help="print the summary as JSON")


def bifurcation_overrides(args):
    """Config overrides (dotted keys) from the flags; --from and --to go to the range keys of the
    swept parameter (from the flag, else the config), checked against that parameter's range."""
    over = {key: getattr(args, flag) for flag, key in FLAG_KEYS if getattr(args, flag, None) is not None}
    if args.start is None and args.stop is None:
        return over
    parameter = args.parameter or load_config(args.config, args.preset, over).bifurcation.parameter
    unit, (low, high), low_open = ("rpm", SPEED_RPM, True) if parameter == "speed" else ("nm", TORQUE_NM, False)
    for flag, value, end in (("--from", args.start, "from"), ("--to", args.stop, "to")):
        if value is not None:
            over[f"bifurcation.{end}_{unit}"] = check_number(
                f"{flag} ({parameter}, {'rpm' if unit == 'rpm' else 'N m'})",
                value,
                low=low,
                high=high,
                low_open=low_open,
            )
    if args.start is not None and args.stop is not None and not args.start < args.stop:
        raise ConfigError(
            f"--from {args.start:g} --to {args.stop:g}: allowed --from < --to (--direction sets the order)"
        )
    return over


def run(args) -> int:
    overrides = bifurcation_overrides(args) | model_override(args)
    config = load_config(args.config, args.preset, overrides)
    kind = config.model.kind
    if not checked_model_kind(config, args).continues_from_plant_state:
        # A continuation restarts each step from the 18 plant coordinates of the last one; the
        # 3D kinds' further coordinates (tilts, beam nodes, housing modes) are not carried over.
        flag = "--model" if args.model else "model.kind"
        raise ConfigError(f"{flag} = {kind!r}: bifurcation continues the lumped model only; allowed lumped")
    summary = run_bifurcation(
        config=args.config,
        preset=args.preset,
        overrides=overrides,
        out=args.out,
        resume=args.resume,
        portraits=args.portraits,
        progress=not args.quiet,
    )
    failed = {b: s["errors"] for b, s in summary["branches"].items() if s["errors"]}
    if args.json:
        print((Path(args.out) / "summary.json").read_text().rstrip())  # NaN already written as null
    else:
        print(f"{args.out}: bifurcation over {summary['parameter']} ({summary['unit']})")
        for branch, s in summary["branches"].items():
            jumps = ", ".join(f"{j['from']:.6g} -> {j['to']:.6g}" for j in s["jumps"]) or "none"
            print(f"  {branch}: {len(s['parameter_values'])} steps, jumps {jumps}")
        differ = summary["branches_differ_at"]
        print(f"  up and down differ at: {', '.join(f'{v:.6g}' for v in differ) or 'none'}")
    for branch, errors in failed.items():
        first = errors[0][:300]
        print(f"gearbox-mbs: {branch} branch has {len(errors)} failed step(s), first: {first}", file=sys.stderr)
    return 1 if failed else 0
