"""`gearbox-mbs periodic`: the gearbox's periodic steady states continued over the input speed
(gearbox_mbs.gearbox_orbits on the reference model, gearbox_mbs.shooting for the continuation),
their Floquet multipliers and bifurcations, the RMS dynamic TE and the dynamic factor K_v per
stage (docs/model.md, "Periodic orbits"). One folder: periodic.csv, periodic.png, summary.json,
config.toml, written in a temporary sibling and swapped in whole (gearbox_mbs.results.dirs).
"""

from __future__ import annotations

import math
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from gearbox_mbs.bifurcation_config import RPM
from gearbox_mbs.config import GearboxConfig, load_config, require_dynamics, to_toml
from gearbox_mbs.errors import ConfigError, SimulationFailed
from gearbox_mbs.gearbox_orbits import SHAFT, GearboxOrbits
from gearbox_mbs.jobs.bifurcation import slowest_decay_rate_1_s, step_config, synchronous_speed_for
from gearbox_mbs.models.kinds import KINDS, variant
from gearbox_mbs.plant import gearbox_plant
from gearbox_mbs.results.dirs import commit_dir, locked_output, make_temp_dir
from gearbox_mbs.results.files import csv_text, write_json
from gearbox_mbs.shooting import ContinuationFailed, continue_orbits, multiplier_counts
from gearbox_mbs.topology import DRIVER

SPEED_RPM = (1.0, 1e5)
MAX_POINTS = 400  # continuation points of one run: a finer request is a typing error (~1 min each)
SETTLE_TIME_CONSTANTS = 6.0  # the start orbit's guess: e^-6 of the slowest mode's transient left
COLUMNS = [
    "point",
    "speed_rpm",
    "synchronous_speed_rpm",
    "period_s",
    "stable",
    "floquet_max_modulus",
    "multipliers_above_plus_one",
    "multipliers_below_minus_one",
    "complex_multipliers_outside",
    "stage1_te_rms_m",
    "stage2_te_rms_m",
    "stage1_dynamic_factor",
    "stage2_dynamic_factor",
    "stage1_separated_fraction",
    "stage2_separated_fraction",
    "separated_fraction",
    "newton_iterations",
]


def speed_range(text) -> tuple[float, float, float]:
    """(start, stop, step) rpm from "START:STOP:STEP": 1 <= START, STOP <= 1e5, START != STOP,
    0 < STEP <= |STOP - START|, at most MAX_POINTS steps. ConfigError naming --speeds-rpm."""
    allowed = (
        "allowed START:STOP:STEP with START and STOP in [1, 1e5] rpm, START != STOP and "
        f"0 < STEP <= |STOP - START|, at most {MAX_POINTS} steps"
    )
    try:
        start, stop, step = (float(p) for p in str(text).split(":"))
    except ValueError:
        raise ConfigError(f"--speeds-rpm {text!r}: {allowed}") from None
    ok = all(math.isfinite(x) for x in (start, stop, step)) and all(
        SPEED_RPM[0] <= x <= SPEED_RPM[1] for x in (start, stop)
    )
    if not ok or start == stop or not 0 < step <= abs(stop - start) or abs(stop - start) / step > MAX_POINTS:
        raise ConfigError(f"--speeds-rpm {text!r}: {allowed}")
    return start, stop, step


def point_figures(orbits: GearboxOrbits, point, signals) -> dict:
    """One continuation point's row (COLUMNS) from its OrbitPoint and the signals of its last
    integration (TE (m) and normal force (N) per mesh on the RK4 grid over one revolution)."""
    te, force = signals["te_m"], signals["normal_force_n"]
    period = float(point.x[-1])
    rho_in = orbits.rho[DRIVER]
    counts = multiplier_counts(point.multipliers)
    row = {
        "speed_rpm": 2 * math.pi * rho_in / period / RPM,
        "synchronous_speed_rpm": point.lam / RPM,
        "period_s": period,
        "stable": bool(point.stable),
        "floquet_max_modulus": point.max_modulus,
        "multipliers_above_plus_one": counts[0],
        "multipliers_below_minus_one": counts[1],
        "complex_multipliers_outside": counts[2],
        "newton_iterations": point.iterations,
    }
    separated = force <= 0.0
    for k in range(te.shape[1]):
        # K_v (ISO 6336-1's dynamic factor): the peak mesh force over the static one, here the
        # force averaged over the revolution (the transmitted load).
        mean = float(np.mean(force[:, k]))
        row[f"stage{k + 1}_te_rms_m"] = float(np.std(te[:, k]))
        row[f"stage{k + 1}_dynamic_factor"] = float(np.max(force[:, k]) / mean) if mean > 0 else math.nan
        row[f"stage{k + 1}_separated_fraction"] = float(np.mean(separated[:, k]))
    row["separated_fraction"] = float(np.mean(np.any(separated, axis=1)))
    return row


def settled_start(orbits: GearboxOrbits, config: GearboxConfig, lam, progress=False):
    """(y0 (36,), period (s)): the state after time integration from the loaded static state
    for SETTLE_TIME_CONSTANTS decay times of the slowest damped mode (at least 2 revolutions),
    the angles taken back by whole revolutions: the first shooting guess."""
    plant = orbits.plant
    period = 2 * math.pi / float(plant.speeds_rad_s[SHAFT])
    revolutions = max(2, math.ceil(SETTLE_TIME_CONSTANTS / slowest_decay_rate_1_s(config, plant) / period))
    y = orbits.ref.y0.copy()
    for k in range(revolutions):
        y, _, _ = orbits.integrate(y, period, lam, variational=False)
        y = y - orbits.shift
        if progress:
            print(f"periodic: settling, revolution {k + 1}/{revolutions}", file=sys.stderr, flush=True)
    return y, period


def periodic_orbits(config: GearboxConfig, start_rpm, stop_rpm, step_rpm, progress=False):
    """Continue the periodic orbits of `config` from input speed `start_rpm` towards `stop_rpm`
    (rpm), about `step_rpm` apart. Returns (rows (list of dict, COLUMNS), bifurcations (list
    of dict: kind, speed_rpm), error (None or why the branch ended early))."""
    plant = gearbox_plant(step_config(config, start_rpm * RPM))
    orbits = GearboxOrbits(plant, config.solver.accuracy_h_omega)
    lam0 = synchronous_speed_for(config, start_rpm * RPM)
    lam1 = synchronous_speed_for(config, stop_rpm * RPM)
    y0, period = settled_start(orbits, config, lam0, progress)
    scale, lam_scale = orbits.scales(lam0)
    rows = []

    def record(point):
        rows.append({"point": len(rows), **point_figures(orbits, point, orbits.last)})
        if progress:
            r = rows[-1]
            print(
                f"periodic: point {r['point']} at {r['speed_rpm']:.6g} rpm: "
                f"{'stable' if r['stable'] else 'unstable'}, max |mu| {r['floquet_max_modulus']:.4g}, "
                f"TE rms {r['stage1_te_rms_m']:.4g} / {r['stage2_te_rms_m']:.4g} m",
                file=sys.stderr,
                flush=True,
            )

    try:
        points, bifurcations, error = continue_orbits(
            orbits.problem(float(y0[SHAFT])),
            orbits.unknowns(y0, period),
            lam0,
            lam1,
            1.0,
            scale=scale,
            lam_scale=lam_scale,
            lam_step=abs(lam1 - lam0) * step_rpm / abs(stop_rpm - start_rpm),
            max_points=int(3 * abs(stop_rpm - start_rpm) / step_rpm) + 10,
            # Scaled units (1e-6 m, 1e-4 rad): 1e-5 is 1e-11 m of TE, far below the RK4 error;
            # the Newton steps shrink about 60-fold each (the mesh part of A is differenced),
            # so a tighter tolerance costs revolutions and buys nothing.
            tol=1e-5,
            # The state's vibration (translation velocities of 1e-4 m/s against a scale of
            # 1e-4) turns the tangent faster than a 1-DoF branch's; the corrector's landing
            # within ds / 2 of its predictor still guards against a jump to another branch.
            max_turn_rad=1.0,
            progress=record,
        )
    except ContinuationFailed as e:
        raise SimulationFailed(f"periodic: no periodic orbit found at {start_rpm:g} rpm ({e})") from None
    found = []
    for b in bifurcations:
        a, c = rows[b.index], rows[b.index + 1]
        span = points[b.index + 1].lam - points[b.index].lam
        w = 0.0 if span == 0 else (b.lam - points[b.index].lam) / span
        found.append({"kind": b.kind, "speed_rpm": a["speed_rpm"] + w * (c["speed_rpm"] - a["speed_rpm"])})
    return rows, found, error


def periodic_summary(rows, bifurcations, error) -> dict:
    """The summary (and `--json`) of a run: points, folds_rpm, period_doublings_rpm,
    neimark_sacker_rpm, branch_points_rpm, error."""
    keys = ("speed_rpm", "stage1_te_rms_m", "stage2_te_rms_m", "stable", "floquet_max_modulus", "separated_fraction")
    extra = ("stage1_dynamic_factor", "stage2_dynamic_factor", "period_s")
    by_kind = {k: [b["speed_rpm"] for b in bifurcations if b["kind"] == k] for k in _KINDS}
    return {
        "points": [{k: r[k] for k in keys + extra} for r in rows],
        "folds_rpm": by_kind["fold"],
        "period_doublings_rpm": by_kind["period_doubling"],
        "neimark_sacker_rpm": by_kind["neimark_sacker"],
        "branch_points_rpm": by_kind["branch_point"],
        "error": error,
    }


_KINDS = ("fold", "period_doubling", "neimark_sacker", "branch_point")


def run_periodic(*, config=None, preset=None, overrides=None, speeds_rpm="", out="runs/periodic", progress=True):
    """The `periodic` command's job: check the input, continue, write the folder at `out`.
    Returns the summary dict. ConfigError before anything is written for bad input."""
    from gearbox_mbs.plots.periodic import plot_periodic
    from gearbox_mbs.report.envelope import write_periodic_report

    base = load_config(config, preset, overrides)
    require_dynamics(base, "periodic")
    start, stop, step = speed_range(speeds_rpm)
    chosen = variant(base)
    if not chosen.kind.has_reference_model or chosen.housed:
        allowed = ", ".join(name for name, kind in KINDS.items() if kind.has_reference_model)
        raise ConfigError(
            f"model.kind = {chosen.kind.name!r}{' with [housing] enabled' if chosen.housed else ''}: periodic "
            f"shoots the independent 18-DoF reference model of its kind; allowed {allowed} without housing"
        )
    if base.operating.mode != "constant":
        raise ConfigError(
            f"operating.mode = {base.operating.mode!r}: a periodic orbit needs a steady drive; allowed 'constant'"
        )
    with locked_output("--out", out, "periodic"):  # one job per folder, for the job's life
        started = time.perf_counter()
        rows, bifurcations, error = periodic_orbits(base, start, stop, step, progress)
        summary = periodic_summary(rows, bifurcations, error)
        summary["wall_time_s"] = time.perf_counter() - started
        out = Path(out)
        tmp = make_temp_dir(out, "periodic")
        try:
            (tmp / "config.toml").write_text(to_toml(base.source))
            (tmp / "periodic.csv").write_text(csv_text(COLUMNS, [[r[k] for k in COLUMNS] for r in rows]))
            plot_periodic(tmp / "periodic.png", rows, bifurcations)
            write_json(tmp / "summary.json", summary)
            write_periodic_report(tmp)
            commit_dir(tmp, out, "--out", "periodic")
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    return summary
