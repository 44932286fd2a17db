"""`gearbox-mbs sweep`: cases over wear severity (or any config key), sweep.csv and figures."""

from __future__ import annotations

from gearbox_mbs.commands.arguments import (
    MAX_JOBS,
    WEAR_MODELS,
    config_args,
    duration,
    model_args,
    number,
    output_args,
    severity_list,
)
from gearbox_mbs.config import MAX_DURATION_S, SWEEP_DURATION_S, SWEEP_SEVERITIES
from gearbox_mbs.jobs.sweep import parse_params, run_sweep


def add_parser(sub):
    p = sub.add_parser("sweep", help="sweep wear severity (or any config key) and extract features")
    config_args(p)
    model_args(p)
    p.add_argument(
        "--severities",
        type=severity_list,
        help="comma-separated wear severities in [0, 1], e.g. 0,0.02,0.05 "
        f"(default {','.join(f'{v:g}' for v in SWEEP_SEVERITIES)} when no --param is given)",
    )
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="KEY=LIST",
        help="sweep a dotted config key over comma-separated values, e.g. load.torque_nm=80,95 (repeatable; "
        "default: none, the wear severity alone)",
    )
    p.add_argument(
        "--wear-model",
        choices=WEAR_MODELS,
        help="wear model; replaces [wear] model in every case (default: the config's)",
    )
    p.add_argument(
        "--duration",
        type=duration,
        help=f"simulated time after settling per case (s), at most {MAX_DURATION_S:g} (default {SWEEP_DURATION_S:g})",
    )
    p.add_argument(
        "--jobs",
        type=number(1, MAX_JOBS, integer=True),
        default=None,
        help=f"worker processes, 1..{MAX_JOBS} (default: every core this process may use; "
        "never more workers than cases; ignored with --executor mpi)",
    )
    p.add_argument(
        "--executor",
        choices=("process", "mpi"),
        default="process",
        help="process: a local process pool (default); mpi: mpi4py.futures under mpiexec",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="keep the cases already finished in --out, refused if made with other settings (an unfinished "
        "sweep of the same settings is resumed even without it)",
    )
    p.add_argument(
        "--fresh",
        action="store_true",
        help="run every case again, even over an unfinished sweep of the same settings in --out",
    )
    output_args(p, "runs/sweep", "sweep directory", "an earlier sweep")


def run(args) -> int:
    params = parse_params(args.param, args.severities)
    rows = run_sweep(
        config=args.config,
        preset=args.preset,
        severities=args.severities,
        params=params,
        wear_model=args.wear_model,
        model=args.model,
        duration_s=args.duration,
        jobs=args.jobs,
        executor=args.executor,
        resume=args.resume,
        fresh=args.fresh,
        out=args.out,
        progress=not args.quiet,
    )
    failed = [r for r in rows if r.get("status") != "ok"]
    print(summary_line(args.out, rows, [k for k, _ in params]))
    for r in failed:
        print(f"  {r['case']}: {r.get('error')}")
    return 1 if failed else 0


def summary_line(out, rows, keys) -> str:
    """The line `sweep` prints: its table, how many cases over which keys (`keys`: the --param
    keys; wear severity when none), how many finished."""
    failed = sum(r.get("status") != "ok" for r in rows)
    over = ", ".join(keys) if keys else "wear severity"
    return f"{out}/sweep.csv: sweep of {len(rows)} cases over {over}, {len(rows) - failed} ok, {failed} failed"
