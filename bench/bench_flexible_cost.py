"""Cost per simulated second of the flexible variant against the lumped one, in one process.

Run from the repository root (one core, so that the two share it alike):

    PYTHONPATH=. taskset -c 0 python bench/bench_flexible_cost.py [--duration S] [--repeats N] [--elements N ...]
        [--housing]

The default preset (seed wear 0.05) as `[model] kind = "lumped"`, then `"flexible"` for each
beam element count of `--elements` (default the preset's), with `--housing` each of those also
on the default `[housing]` (enabled; its reduction is part of the build, not of the solve
timed here), each run by simulate() for
`--duration` s after a 0.01 s settle (the edges of the decimation filter included, so a few
hundredths of a second are solved). Cost = wall time of the solve alone (summary wall_time_s)
per solved simulated second. The runs are interleaved `--repeats` times and each figure is the
fastest of its repeats (another process on the core only ever slows a run down). Prints, per
variant: coordinates, time step, RK4 limit, steps per simulated second, cost (s per simulated
s), cost per step (us) and the ratio of its cost to the lumped model's.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gearbox_mbs.config import load_config  # noqa: E402
from gearbox_mbs.simulation import simulate  # noqa: E402

SETTLE_S = 0.01


def run(kind, elements, duration, housing=False):
    overrides = {"model.kind": kind, "solver.settle_time_s": SETTLE_S, "wear.severity": 0.05}
    if elements is not None:
        overrides["shaft.intermediate.elements"] = elements
    if housing:
        overrides["housing.enabled"] = True
    result = simulate(load_config(overrides=overrides), duration_s=duration)
    s = result.summary
    return {
        "cost": s["wall_time_s"] / s["solved_time_s"],
        "step": s["time_step_s"],
        "limit": s["stability_limit_s"],
        "coordinates": s["model"]["coordinates"],
        "error": s["energy_balance_error"],
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=0.01, help="simulated s after settling (default 0.01)")
    p.add_argument("--repeats", type=int, default=2, help="interleaved repeats, fastest counts (default 2)")
    p.add_argument("--elements", type=int, nargs="*", default=[None], help="beam element counts (default the preset's)")
    p.add_argument("--housing", action="store_true", help="also each flexible variant on the default housing")
    args = p.parse_args()
    housings = (False, True) if args.housing else (False,)
    variants = [("lumped", None, False)] + [("flexible", n, h) for n in args.elements for h in housings]
    best = {}
    for _ in range(args.repeats):
        for variant in variants:
            kind, n, housing = variant
            r = run(kind, n, args.duration, housing)
            if variant not in best or r["cost"] < best[variant]["cost"]:
                best[variant] = r
    base = best[("lumped", None, False)]["cost"]
    columns = (
        "variant, coordinates, step (us), RK4 limit (us), steps per s, cost (s per simulated s), "
        "per step (us), vs lumped, energy balance error"
    ).split(", ")
    print("| " + " | ".join(columns) + " |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (kind, n, housing), r in best.items():
        name = (kind if n is None else f"{kind}, {n} elements") + (" on the housing" if housing else "")
        print(
            f"| {name} | {r['coordinates']} | {r['step'] * 1e6:.3g} | {r['limit'] * 1e6:.3g} | {1 / r['step']:.4g} | "
            f"{r['cost']:.3g} | {r['cost'] * r['step'] * 1e6:.3g} | {r['cost'] / base:.3g} | {r['error']:.2g} |"
        )


if __name__ == "__main__":
    main()
