"""`gearbox-mbs simulate`: one run of the gearbox into a run directory."""

from __future__ import annotations

import sys

from gearbox_mbs.commands.arguments import (
    checked_model_kind,
    config_args,
    config_default,
    duration,
    model_args,
    output_args,
    sample_rate_arg,
    time_step_arg,
    wear_args,
)
from gearbox_mbs.config import MAX_DURATION_S, load_config
from gearbox_mbs.errors import SimulationFailed
from gearbox_mbs.jobs.run import write_run_directory
from gearbox_mbs.models.kinds import variant
from gearbox_mbs.results.dirs import check_output_dir, locked_output


def add_parser(sub):
    p = sub.add_parser("simulate", help="simulate the gearbox and write a run directory")
    config_args(p)
    model_args(p)
    wear_args(p)
    p.add_argument(
        "--duration",
        type=duration,
        help=f"simulated time after settling (s), at most {MAX_DURATION_S:g}; replaces "
        f"{config_default('solver', 'duration_s', 's')}",
    )
    sample_rate_arg(p)
    time_step_arg(p)
    output_args(p, "runs/simulate", "run directory", "an earlier run")


def run_overrides(args):
    """Config overrides (dotted keys) from the flags of `simulate`, already checked by their types."""
    over = {}
    for flag, key in (
        ("wear_model", "wear.model"),
        ("severity", "wear.severity"),
        ("duration", "solver.duration_s"),
        ("sample_rate", "solver.sample_rate_hz"),
        ("time_step", "solver.time_step_s"),
        ("model", "model.kind"),
    ):
        value = getattr(args, flag, None)
        if value is not None:
            over[key] = value
    return over


def run(args) -> int:
    from gearbox_mbs.simulation import check_run, simulate

    config = load_config(args.config, args.preset, run_overrides(args))
    checked_model_kind(config, args)
    check_output_dir("--out", args.out, "run")  # a bad --out first: it costs nothing to check
    checked = check_run(config)  # simulate's checks before the folder is locked
    with locked_output("--out", args.out, "run"):
        try:
            result = simulate(config, progress=not args.quiet, plant=checked.plant)
        except SimulationFailed as e:
            if e.partial is not None:
                write_run_directory(args.out, e.partial, config.source, figures=False)
                print(
                    f"gearbox-mbs: partial results kept in {args.out} (marked failed in summary.json)", file=sys.stderr
                )
            raise
        write_run_directory(args.out, result, config.source)
    print(summary_line(args.out, config, result.summary))
    return 0


def summary_line(out, config, s) -> str:
    """The line `simulate` prints: where, which model, what was simulated and how fast, the
    operating point and the energy balance (`s`: the run's summary.json mapping)."""
    return (
        f"{out}: {config.model.kind} model{' on the housing' if variant(config).housed else ''}, "
        f"{s['simulated_time_s']:.3f} s simulated in {s['wall_time_s']:.2f} s "
        f"({pace(s['real_time_factor'])}); fm1 {s['mesh_frequency_hz']['stage1']:.2f} Hz, "
        f"fm2 {s['mesh_frequency_hz']['stage2']:.2f} Hz; driver {s['driver']['torque_nm']:.2f} N m at "
        f"{s['driver']['speed_rpm']:.2f} rpm; energy balance error {s['energy_balance_error']:.2e}"
    )


def pace(real_time_factor) -> str:
    """How fast a run went against real time, from `real_time_factor` (simulated over wall
    time): "3.2x real time" when faster, "42x slower than real time" when slower (a slow model's
    factor would print as 0.00 in a fixed format)."""
    if not real_time_factor:
        return "wall time not measured"
    if real_time_factor >= 1:
        return f"{real_time_factor:.3g}x real time"
    return f"{1 / real_time_factor:.3g}x slower than real time"
