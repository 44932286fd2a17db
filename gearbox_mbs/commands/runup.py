"""`gearbox-mbs runup`: a run-up (or run-down) through a converter speed ramp, order-tracked."""

from __future__ import annotations

import math
import sys

from gearbox_mbs.commands.arguments import (
    checked_model_kind,
    config_args,
    model_args,
    model_override,
    number,
    output_args,
    sample_rate_arg,
    time_step_arg,
    wear_args,
)
from gearbox_mbs.config import (
    DEFAULT_PRESET,
    MAX_DURATION_S,
    load_config,
    load_file_data,
    load_preset_data,
)
from gearbox_mbs.errors import ConfigError, SimulationFailed
from gearbox_mbs.jobs.run import write_run_directory
from gearbox_mbs.results.dirs import check_output_dir, locked_output

SPEED_RPM = (1.0, 1e5)
END_OVER_START = 2.0  # default --end-rpm when the config has no speed ramp: twice the start


def add_parser(sub):
    p = sub.add_parser(
        "runup", help="run-up (or run-down) through a converter speed ramp: waterfall, order tracking, resonances"
    )
    config_args(p)
    speed = number(*SPEED_RPM)
    p.add_argument(
        "--start-rpm",
        type=speed,
        help="converter synchronous speed at the start (rpm), 1..1e5 (default [operating] start_speed_rpm, "
        "else the driver's synchronous speed)",
    )
    p.add_argument(
        "--end-rpm",
        type=speed,
        help="converter synchronous speed at the end (rpm), 1..1e5; below the start for a run-down "
        f"(default [operating] end_speed_rpm of a speed_ramp config, else {END_OVER_START:g} x the start)",
    )
    p.add_argument(
        "--ramp-time",
        type=number(0.0, MAX_DURATION_S, low_open=True),
        help="ramp duration (s), (0, 1e4]; the record is the ramp (default [operating] ramp_time_s, 1 s)",
    )
    model_args(p)
    wear_args(p)
    sample_rate_arg(p)
    time_step_arg(p)
    output_args(
        p,
        "runs/runup",
        "output folder",
        "an earlier runup folder",
        json_help="print the summary (with the resonance peaks) as JSON",
    )


def runup_overrides(args, base) -> dict:
    """Config overrides of a run-up from the flags and the base config mapping `base`: a speed
    ramp whose record is the ramp."""
    op = base.get("operating", {}) if isinstance(base.get("operating", {}), dict) else {}
    ramp = op.get("mode") == "speed_ramp"
    sync = base.get("driver", {}).get("synchronous_speed_rpm")
    start = args.start_rpm if args.start_rpm is not None else op.get("start_speed_rpm", sync)
    end = args.end_rpm
    if end is None:
        end = op.get("end_speed_rpm") if ramp and "end_speed_rpm" in op else None
    if end is None and isinstance(start, (int, float)) and not isinstance(start, bool):
        end = END_OVER_START * start
    ramp_time = args.ramp_time if args.ramp_time is not None else op.get("ramp_time_s", 1.0)
    over = {
        "operating.mode": "speed_ramp",
        "operating.start_speed_rpm": start,
        "operating.end_speed_rpm": end,
        "operating.ramp_time_s": ramp_time,
        "solver.duration_s": ramp_time,
    }
    for flag, key in (
        ("wear_model", "wear.model"),
        ("severity", "wear.severity"),
        ("sample_rate", "solver.sample_rate_hz"),
        ("time_step", "solver.time_step_s"),
    ):
        if getattr(args, flag) is not None:
            over[key] = getattr(args, flag)
    over.update(model_override(args))
    return {k: v for k, v in over.items() if v is not None}


def check_ramp(config):
    """ConfigError when the ramp's start and end speeds are equal: no run-up, and the order
    tracking's speed axis would be one point."""
    op = config.operating
    if op.start_speed_rad_s == op.end_speed_rad_s:
        rpm = op.start_speed_rad_s * 30 / math.pi
        raise ConfigError(
            f"--start-rpm / --end-rpm (operating.start_speed_rpm, end_speed_rpm) = {rpm:g} rpm both: allowed "
            "different speeds (a run-up or run-down); simulate runs one speed"
        )


MIN_REVOLUTIONS = 2.0  # order tracking works on whole revolutions: at least two blocks of one


def check_revolutions(config):
    """ConfigError unless the ramp turns the input shaft at least MIN_REVOLUTIONS times (from
    the converter's mean synchronous speed, which the shaft follows within its slip)."""
    op = config.operating
    revs = 0.5 * (op.start_speed_rad_s + op.end_speed_rad_s) / (2 * math.pi) * op.ramp_time_s
    if revs < MIN_REVOLUTIONS:
        raise ConfigError(
            f"--ramp-time / operating.ramp_time_s = {op.ramp_time_s:g} s: the ramp turns the input about "
            f"{revs:.2g} revolutions, allowed at least {MIN_REVOLUTIONS:g} (order tracking works on whole "
            "revolutions): a longer ramp or higher speeds"
        )


def run(args) -> int:
    from gearbox_mbs.jobs.runup import analyse_runup, runup_summary, write_runup_directory
    from gearbox_mbs.results.files import json_text
    from gearbox_mbs.simulation import check_run, simulate

    base = load_file_data(args.config) if args.config is not None else load_preset_data(args.preset or DEFAULT_PRESET)
    config = load_config(args.config, args.preset, runup_overrides(args, base))
    checked_model_kind(config, args)
    check_output_dir("--out", args.out, "runup")  # a bad --out first: it costs nothing to check
    check_ramp(config)
    check_revolutions(config)
    checked = check_run(config)  # simulate's checks (step, stability, sampling) before the folder is touched
    with locked_output("--out", args.out, "runup"):
        try:
            result = simulate(config, progress=not args.quiet, progress_label="runup", plant=checked.plant)
        except SimulationFailed as e:
            # As simulate does: the states until the divergence, marked failed, no order analysis.
            if e.partial is not None:
                write_run_directory(args.out, e.partial, config.source, figures=False, kind="runup")
                print(
                    f"gearbox-mbs: partial results kept in {args.out} (marked failed in summary.json)", file=sys.stderr
                )
            raise
        analysed = analyse_runup(result, config)
        summary = runup_summary(result, config, analysed)
        write_runup_directory(args.out, result, analysed, summary, config.source)
    if args.json:
        print(json_text(summary))
    else:
        print("\n".join(summary_lines(args.out, config, summary)))
    return 0


def summary_lines(out, config, summary) -> list:
    """The lines `runup` prints: a run-up or a run-down (the converter ramp's direction), the
    input speeds in the order passed, the energy balance, then each resonance."""
    lo, hi = summary["runup"]["input_speed_range_rpm"]
    op = config.operating
    down = op.end_speed_rad_s < op.start_speed_rad_s
    first, last = (hi, lo) if down else (lo, hi)
    lines = [
        f"{out}: {'run-down' if down else 'run-up'} {first:.1f}..{last:.1f} rpm input in {op.ramp_time_s:g} s, "
        f"energy balance error {summary['energy_balance_error']:.2e}; resonances:"
    ]
    for r in summary["runup"]["resonances"]:
        lines.append(
            f"  {r['order_label']:5s} on {r['sensor']}: {r['speed_rpm']:.1f} rpm, {r['frequency_hz']:.1f} Hz, "
            f"{r['prominence_db']:.1f} dB above its surroundings"
        )
    return lines
