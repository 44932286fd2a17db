"""`gearbox-mbs campbell`: the Campbell diagram of the linearised gearbox into a folder."""

from __future__ import annotations

import math

from gearbox_mbs.commands.arguments import (
    checked_model_kind,
    config_args,
    model_args,
    model_override,
    output_args,
    wear_args,
)
from gearbox_mbs.config import load_config
from gearbox_mbs.results.dirs import locked_output

SPEED_RANGE = (0.1, 2.0, 39)  # default --speeds-rpm: fractions of the driver's synchronous speed, count


def add_parser(sub):
    p = sub.add_parser("campbell", help="natural frequencies against input speed, with the order lines")
    config_args(p)
    p.add_argument(
        "--speeds-rpm",
        metavar="START:STOP:N",
        help=f"input speeds (rpm): N evenly spaced from START to STOP, 0 < START < STOP <= 1e5, N in [2, 1000] "
        f"(default {SPEED_RANGE[0]:g} to {SPEED_RANGE[1]:g} x the driver's synchronous speed, {SPEED_RANGE[2]} speeds)",
    )
    model_args(p)
    wear_args(p)
    output_args(
        p,
        "runs/campbell",
        "output folder",
        "an earlier campbell folder",
        json_help="print the summary (speeds, natural frequencies) as JSON",
    )


def run(args) -> int:
    from gearbox_mbs.jobs.campbell import (
        campbell_diagram,
        campbell_summary,
        named_operating_modes,
        operating_whirl,
        order_crossings,
        runup_range_rpm,
        speed_grid,
        write_campbell_directory,
    )
    from gearbox_mbs.results.files import json_text

    over = {}
    if args.wear_model is not None:
        over["wear.model"] = args.wear_model
    if args.severity is not None:
        over["wear.severity"] = args.severity
    config = load_config(args.config, args.preset, over | model_override(args))
    checked_model_kind(config, args)
    if args.speeds_rpm is not None:
        speeds = speed_grid(args.speeds_rpm)
    else:
        sync = config.driver.synchronous_speed_rad_s * 30 / math.pi
        speeds = speed_grid((SPEED_RANGE[0] * sync, SPEED_RANGE[1] * sync, SPEED_RANGE[2]))
    with locked_output("--out", args.out, "campbell"):
        diagram = campbell_diagram(config, speeds, progress=not args.quiet)
        crossings = order_crossings(diagram.speeds_rpm, diagram.frequencies_hz, diagram.orders)
        rpm, modes = named_operating_modes(config)
        operating = {"operating_speed_rpm": rpm, "runup_range_rpm": runup_range_rpm(config), "modes": modes}
        operating["operating_whirl"] = operating_whirl(config)
        summary = campbell_summary(diagram, crossings, operating)
        write_campbell_directory(args.out, diagram, crossings, config.source, summary)
    if args.json:
        print(json_text(summary))
    else:
        f = diagram.frequencies_hz
        print(
            f"{args.out}: Campbell diagram of the {config.model.kind} model, {len(speeds)} speeds "
            f"{speeds[0]:.4g}..{speeds[-1]:.4g} rpm, {f.shape[1]} modes "
            f"{f.min():.4g}..{f.max():.4g} Hz, {len(crossings)} crossings with the order lines "
            "(crossings.csv; critical_speeds.csv with whirl and margin)"
        )
    return 0
