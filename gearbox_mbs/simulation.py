"""Solve the Exudyn gearbox: step choice from the eigenvalues, RK44, divergence watch, signals,
power and energy bookkeeping, spectral peaks."""

from __future__ import annotations

import contextlib
import io
import math
import time
import warnings
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from gearbox_mbs import analysis, input_drive  # noqa: E402
from gearbox_mbs.config import GearboxConfig, check_record_length, require_dynamics  # noqa: E402
from gearbox_mbs.errors import AliasWarning, ConfigError, ImpactStepWarning, SimulationFailed  # noqa: E402
from gearbox_mbs.exudyn_import import exu  # noqa: E402
from gearbox_mbs.mesh_setup import contact_temperatures_c, face_load_summary  # noqa: E402
from gearbox_mbs.models.base import ModelOutputs  # noqa: E402
from gearbox_mbs.models.face_alignment import aligned_plant  # noqa: E402
from gearbox_mbs.models.kinds import variant  # noqa: E402
from gearbox_mbs.models.modes import operating_modes
from gearbox_mbs.plant import GearboxPlant, bearing_springs, gearbox_plant  # noqa: E402
from gearbox_mbs.progress import Progress
from gearbox_mbs.topology import DRIVER, LOAD, dof

RK4_STABILITY = 2.0 * math.sqrt(2.0)  # h * omega limit of classical RK4 on an undamped oscillator
UNIT_SUFFIXES = (("_m_s2", "m/s^2"), ("_rad_s", "rad/s"), ("_nm", "N m"), ("_n", "N"), ("_m", "m"))
# States are stored at this multiple of the output rate and decimated through an anti-alias
# filter: content of the stiff modes above the stored Nyquist folds to above the output band.
OVERSAMPLING = 4
EDGE_SAMPLES = 64  # output samples simulated past the end, so the filter's edge is cut off


@dataclass
class SimulationResult:
    """Time series on a uniform grid `t` (s, absolute time, settling dropped) and the run's figures.

    `signals`: sensor name -> (n,) array in SI units (names carry the unit). `q`, `v`: (n, 18)
    plant coordinates and velocities. `summary`: the dict written to summary.json.
    """

    t: np.ndarray
    signals: dict
    q: np.ndarray
    v: np.ndarray
    summary: dict
    plant: GearboxPlant = field(repr=False, default=None)
    failed: bool = False
    error: str | None = None
    extra: dict = field(default_factory=dict)  # a variant's further coordinates, name -> (n, k)


def natural_frequencies_hz(model) -> np.ndarray:
    """Undamped natural frequencies (Hz) of the Exudyn system linearized at its initial state,
    rigid-body mode included (as ~0), ascending: what the step's accuracy bound is taken against
    (its largest value). Exudyn's symmetric solve of a Jacobian made slightly non-symmetric by
    friction: not the listed modes (summary.json's come from models.modes)."""
    values, _ = model.mbs.ComputeODE2Eigenvalues()
    return np.sort(np.sqrt(np.abs(values))) / (2 * math.pi)


def stiffest_omega_rad_s(plant: GearboxPlant, frequencies_hz) -> float:
    """Angular frequency (rad/s) of the stiffest undamped mode, from the natural frequencies
    `frequencies_hz` (Hz, any shape) at the linearization point, scaled up by how much stiffer
    the meshes get over a revolution: what the accuracy bound h omega_max is taken against."""
    stiffen = max(
        math.sqrt(m.stage_mesh.table.loaded_stiffness_n_m.max() / m.stage_mesh.table.loaded_stiffness_n_m[0])
        for m in plant.meshes
    )
    return 2 * math.pi * float(np.max(frequencies_hz)) * stiffen


def rk4_amplification(z):
    """|R(z)| of classical RK4, R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24, for complex z = h lambda."""
    z = np.asarray(z, dtype=complex)
    return np.abs(1 + z * (1 + z * (1 / 2 + z * (1 / 6 + z / 24))))


def rk4_stability_limit_s(eigenvalues) -> float:
    """Largest step h (s) with |R(h lambda)| <= 1 for every h' <= h and every eigenvalue
    lambda (1/s, complex, any shape): for each eigenvalue the first exit from RK4's stability
    region along its ray, found on a grid of |h lambda| in (0, 3.5] and refined by bisection.
    Real parts above zero (a growing mode, which no step makes stable, or rounding in a
    rigid-body mode) are set to zero, and a purely positive real eigenvalue sets no limit;
    eigenvalues below 1e-9 of the largest are rigid-body modes and set none either. inf when
    no eigenvalue sets one."""
    lam = np.ravel(np.asarray(eigenvalues, dtype=complex))
    size = np.abs(lam)
    keep = size > 1e-9 * size.max(initial=0.0)
    if not np.any(keep):
        return math.inf
    lam, size = lam[keep], size[keep]
    unit = np.minimum(lam.real, 0.0) / size + 1j * lam.imag / size  # direction of h lambda
    ray = np.abs(unit) > 1e-12
    if not np.any(ray):
        return math.inf
    unit, size = unit[ray], size[ray]
    # RK4's region lies within |z| < 2.97 (its farthest point, 2.96, is at 98 deg) and each
    # ray leaves it once, so the grid brackets every exit.
    radius = np.linspace(1e-3, 3.5, 3500)
    outside = rk4_amplification(radius[:, None] * unit[None, :]) > 1.0 + 1e-12
    first = np.argmax(outside, axis=0)
    low, high = radius[np.maximum(first - 1, 0)], radius[first]
    for _ in range(50):
        mid = 0.5 * (low + high)
        out = rk4_amplification(mid * unit) > 1.0 + 1e-12
        high, low = np.where(out, mid, high), np.where(out, low, mid)
    return float(np.min(low / size))


def stability_limit_s(plant: GearboxPlant) -> float:
    """RK4 stability limit (s) of the damped linearized gearbox: `rk4_stability_limit_s` of the
    eigenvalues of the variant's linearized first-order system. Light damping moves eigenvalues just left of the
    imaginary axis, where RK4's region reaches a little further than 2.83 / omega; heavy damping
    turns them towards the real axis (2.79 / |lambda|, 2.62 at its narrowest) and makes |lambda|
    of an overdamped mode grow as c / m, so the limit can fall far below the undamped one."""
    return rk4_stability_limit_s(np.linalg.eigvals(variant(plant).linearized_system(plant)))


# A run of more steps than this would take about 7 h on one core (26 us per step on the
# default preset).
MAX_STEPS = 1e9


def choose_time_step(
    limit_s, sample_rate_hz, requested_s=None, safety=0.85, accuracy_h_omega=0.8, omega_max_rad_s=None
):
    """A step (s) that divides the storage period exactly (so samples lie on a uniform grid).

    Default: at most `safety` x the stability limit `limit_s` (s) and at most
    `accuracy_h_omega` / `omega_max_rad_s`, the stiffest undamped mode (rad/s; default
    2.83 / limit_s). Stability alone is not enough: at h omega = 2.2 the gear accelerations
    are 31 % (RMS) off a converged solution, at 0.76 within 0.35 % (bench/bench_step_accuracy.py).
    A requested step is only refused when it is above the stability limit."""
    if requested_s is not None and requested_s > limit_s:
        raise ConfigError(
            f"solver.time_step_s / --time-step = {requested_s:.3g} s exceeds the RK4 stability limit "
            f"{limit_s:.3g} s of the damped system: allowed <= {limit_s:.3g} s"
        )
    omega_max = RK4_STABILITY / limit_s if omega_max_rad_s is None else omega_max_rad_s
    target = requested_s if requested_s is not None else min(safety * limit_s, accuracy_h_omega / omega_max)
    per_sample = max(1, math.ceil(1.0 / (OVERSAMPLING * sample_rate_hz * target) - 1e-9))
    return 1.0 / (OVERSAMPLING * sample_rate_hz * per_sample)


def check_run_size(time_step_s, end_s, omega_max_rad_s, requested=False):
    """ConfigError when a run of `end_s` (s) at step `time_step_s` (s) needs more than MAX_STEPS
    steps. The message names what set the step: the request (`requested`), or the stiffest
    mode (`omega_max_rad_s`, rad/s)."""
    steps = end_s / time_step_s
    if steps > MAX_STEPS:
        why = (
            "requested"
            if requested
            else f"set by the stiffest mode, {omega_max_rad_s / (2 * math.pi):.4g} Hz: "
            "check the masses and stiffnesses that make it"
        )
        raise ConfigError(
            f"solver.duration_s: {end_s:.4g} s (with settling and filter edges) at a step of "
            f"{time_step_s:.3g} s ({why}) is {steps:.3g} RK4 steps: allowed at most {MAX_STEPS:.0e} "
            "(about 7 h on one core)"
        )


class RunCheck(NamedTuple):
    """What `check_run` found: the operating plant, the RK4 stability limit (s) of the damped
    linearized system, and the time step (s) the run would take (the requested one, or an
    estimate of the default from the linearized system's frequencies)."""

    plant: GearboxPlant
    stability_limit_s: float
    time_step_s: float


def check_run(
    config: GearboxConfig, *, severity=None, duration_s=None, sample_rate_hz=None, time_step_s=None, plant=None
) -> RunCheck:
    """Every check `simulate` makes on `config` (same arguments) before it builds the Exudyn
    model: the dynamics sections, the model kind, the record length, the operating schedule
    (a wind CSV is read), the output rate against the mesh frequencies, the time step against
    the RK4 stability limit and the run's step count. ConfigError (one line) on the first that
    fails; nothing is written. A sweep, a run-up and a bifurcation call it on every case before
    any runs (README, "Checks before work")."""
    require_dynamics(config, "simulate")
    chosen = variant(config)
    so = config.solver
    duration = so.duration_s if duration_s is None else duration_s
    fs = so.sample_rate_hz if sample_rate_hz is None else sample_rate_hz
    for name, value in (("--duration", duration), ("--sample-rate", fs)):
        if not (value > 0 and math.isfinite(value)):
            raise ConfigError(f"{name} = {value}: allowed values > 0")
    check_record_length(duration, so.settle_time_s, fs, "--duration" if duration_s is not None else "solver.duration_s")
    if time_step_s is not None and not time_step_s > 0:
        raise ConfigError(f"--time-step = {time_step_s}: allowed values > 0")
    requested = time_step_s if time_step_s is not None else so.time_step_s
    start = max(so.settle_time_s, EDGE_SAMPLES / fs)
    plant = operating_plant(config, severity, start, duration + 2 * EDGE_SAMPLES / fs) if plant is None else plant
    fm = max(plant.mesh_frequencies_hz)
    if fm >= 0.5 * fs:
        raise ConfigError(
            f"solver.sample_rate_hz / --sample-rate = {fs:g} Hz: its Nyquist frequency {0.5 * fs:g} Hz is below the "
            f"mesh frequency {fm:.4g} Hz, so the spectra would miss the mesh lines; allowed > {2 * fm:.4g} Hz"
        )
    eigenvalues = np.linalg.eigvals(chosen.linearized_system(plant))
    limit = rk4_stability_limit_s(eigenvalues)
    freqs = np.abs(eigenvalues) / (2 * math.pi)  # about the undamped ones: the bound below is coarse
    band = freqs if chosen.kind.accuracy_all_modes else freqs[freqs <= 0.5 * OVERSAMPLING * fs]
    omega_max = stiffest_omega_rad_s(plant, band if band.size else freqs)
    h = choose_time_step(limit, fs, requested, so.step_safety_factor, so.accuracy_h_omega, omega_max)
    check_run_size(h, start + duration + EDGE_SAMPLES / fs, omega_max, requested is not None)
    return RunCheck(plant, limit, h)


def simulate(
    config: GearboxConfig,
    *,
    severity=None,
    duration_s=None,
    sample_rate_hz=None,
    time_step_s=None,
    progress=False,
    progress_label="simulate",
    plant=None,
    initial_state=None,
) -> SimulationResult:
    """Run the gearbox of `config` (severity 0..1 overrides wear.severity; durations in s,
    rates in Hz) as the multibody variant of config.model.kind and [housing]
    (gearbox_mbs.models.kinds.variant). `plant` replaces the
    plant built from config (for studies of variants).
    `initial_state` (q, v), each (18,) plant coordinates (m, rad) and velocities (m/s, rad/s),
    replaces the loaded static state and operating speeds at t = 0 (a continuation starting
    from an earlier run's final state); the step and the natural frequencies stay those of the
    operating point.
    `progress`: False, True (a bar or plain lines on stderr, gearbox_mbs.progress, headed
    `progress_label`, in simulated seconds from t = 0 through the settling), or a callable
    (simulated time (s), end time (s)) that reports it elsewhere (a sweep worker).
    Raises ConfigError for bad input before anything runs and SimulationFailed (with .partial,
    a SimulationResult marked failed) when the solution diverges."""
    checked = check_run(
        config,
        severity=severity,
        duration_s=duration_s,
        sample_rate_hz=sample_rate_hz,
        time_step_s=time_step_s,
        plant=plant,
    )
    chosen = variant(config)
    kind = chosen.kind
    so = config.solver
    duration = so.duration_s if duration_s is None else duration_s
    fs = so.sample_rate_hz if sample_rate_hz is None else sample_rate_hz
    requested = time_step_s if time_step_s is not None else so.time_step_s
    start = max(so.settle_time_s, EDGE_SAMPLES / fs)
    plant, limit = checked.plant, checked.stability_limit_s
    model = chosen.build(plant, 1.0 / fs)
    freqs = natural_frequencies_hz(model)
    # Modes above the stored states' Nyquist frequency need only be stable (ModelKind).
    band = freqs if kind.accuracy_all_modes else freqs[freqs <= 0.5 * OVERSAMPLING * fs]
    omega_max = stiffest_omega_rad_s(plant, band)
    h = choose_time_step(limit, fs, requested, so.step_safety_factor, so.accuracy_h_omega, omega_max)
    end = start + duration + EDGE_SAMPLES / fs
    check_run_size(h, end, omega_max, requested is not None)
    # A whole number of storage periods: Exudyn also stores the final state, which would fall
    # between two grid points (a shorter last spacing) if the run ended inside a period.
    per_sample = max(1, int(round(1.0 / (OVERSAMPLING * fs * h))))
    n_steps = per_sample * math.ceil(end * OVERSAMPLING * fs - 1e-9)
    if initial_state is not None:
        set_initial_state(model, *initial_state)

    ss = exu.SimulationSettings()
    ti = ss.timeIntegration
    ti.numberOfSteps, ti.endTime, ti.verboseMode = n_steps, n_steps * h, 0
    # Four mesh evaluations per step instead of five: the output accelerations are computed
    # afterwards from the stored states (output_accelerations), not once every step.
    ti.explicit.computeEndOfStepAccelerations = kind.end_of_step_accelerations
    if kind.sparse_mass_matrix:
        ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    ss.solution.file.write = False
    # A variant may name a faster linear solver for its mass matrix (the housed gearbox does).
    ss.linearSolver.solverType = getattr(model, "linear_solver_type", ss.linearSolver.solverType)
    # The mass matrix's sparsity pattern never changes during a run: analysed once, not at
    # every stage (docs/model.md, "Cost of the housed variants").
    ss.linearSolver.reuseAnalyzedPattern = ss.linearSolver.solverType == exu.LinearSolverType.EigenSparse
    # Exactly the storage period: Exudyn accumulates it, so any margin drifts the sample grid.
    ss.solution.sensors.writePeriod = 1.0 / (OVERSAMPLING * fs)
    ti.automaticStepSize = False
    ss.show.computationTime = False

    shown = None
    if progress is True:
        shown = Progress(progress_label, n_steps * h, "s simulated")
        report = lambda t, end_s: shown.update_to(t)  # noqa: E731
    else:
        report = progress or None
    watch = _Watch(model, end, report, h, limit)
    model.mbs.SetPreStepUserFunction(watch)
    t0 = time.perf_counter()
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # Exudyn's failure banner; we say it in one line
            model.mbs.SolveDynamic(ss, solverType=exu.DynamicSolverType.RK44)
    except Exception as e:  # Exudyn reports solver trouble as exceptions of its own
        first = next((line.strip() for line in str(e).splitlines() if line.strip()), type(e).__name__)
        watch.failure = watch.failure or watch.explain(f"the solver stopped ({first[:120]})")
    finally:
        wall = time.perf_counter() - t0
        watch.finish()
        if shown is not None:
            shown.close()

    out = chosen.outputs(model)
    if watch.failure is None and not (np.all(np.isfinite(out.q)) and np.all(np.isfinite(out.v))):
        watch.failure = watch.explain("the solution became NaN or infinite")
    # The output starts EDGE_SAMPLES in at the earliest, past the decimation filter's start edge.
    window = (start - 0.25 / fs, start + duration + 0.25 / fs)
    # The model's own plant: a variant may build from a changed one (the flexible kind's gears
    # on beams carry no bearings at their centres), and the power balance must count what was built.
    if watch.failure is None:
        result = _result(model.plant, out, fs, window, wall, limit, operating_modes(plant, chosen))
    else:
        result = _partial_result(model.plant, out, wall, window[0])
    result.summary["time_step_s"] = h
    result.summary["aliasing"] = alias_check(freqs, fs)
    if watch.failure is None:
        result.summary["impact_step"] = impact_step_check(result.summary["contact"], h, omega_max)
    result.summary["operating"] = operating_summary(config, plant.drive)
    result.summary["model"] = {"kind": kind.name, "coordinates": int(model.mbs.systemData.GetODE2Coordinates().size)}
    if watch.failure is not None:
        result.failed, result.error = True, watch.failure
        result.summary.update(status="failed", error=watch.failure)
        reached = float(result.t[-1]) if len(result.t) else watch.last_time
        raise SimulationFailed(f"{watch.failure} (near t = {reached:.4f} s of {end:.4f} s)", partial=result)
    return result


# h omega_max at or below which tooth impacts are resolved: on the light-load rattle of
# `validate --case backlash` (README, "Speed") 0.19 gives 0.10 % / 0.32 % TE and 7 % gear-3
# acceleration error, 0.37 gives 3.8 % / 11 % and 90 %. Each contact onset is a kink in the
# force the fixed step does not locate, so the step must be small against the impact itself.
IMPACT_H_OMEGA = 0.2


def folded_modes(frequencies_hz, sample_rate_hz, oversampling=OVERSAMPLING) -> list:
    """The modes whose content folds into the output band: [(mode Hz, alias Hz)] for each
    frequency of `frequencies_hz` (n,) Hz above the stored states' Nyquist frequency
    (0.5 oversampling fs) whose alias |f - k oversampling fs| (k the nearest whole multiple)
    lies below the output band's edge 0.5 fs, `sample_rate_hz` fs the output rate (Hz).

    The states are sampled, not averaged, at oversampling fs: a mode above that Nyquist frequency
    shows in them at its alias, and the decimation to fs removes only what lands above 0.5 fs.
    So the rule that stiff modes "fold above the band" holds for modes below
    (oversampling - 0.5) fs only (docs/model.md, "Output sampling and aliasing")."""
    stored = oversampling * sample_rate_hz
    out = []
    for f in np.asarray(frequencies_hz, dtype=float).ravel():
        if f <= 0.5 * stored:
            continue
        alias = abs(f - round(f / stored) * stored)
        if alias < 0.5 * sample_rate_hz:
            out.append((float(f), float(alias)))
    return sorted(set(out))


def alias_check(frequencies_hz, sample_rate_hz) -> dict:
    """summary.json `aliasing`: {stored_rate_hz, folded_modes: [{mode_hz, alias_hz}],
    clear_sample_rate_hz}; `clear_sample_rate_hz` (Hz) is the lowest output rate, on a 100 Hz
    grid from `sample_rate_hz` (Hz) up, at which no mode of `frequencies_hz` (n,) Hz folds into
    the band. Warns (AliasWarning) when a mode folds at `sample_rate_hz`."""
    folds = folded_modes(frequencies_hz, sample_rate_hz)
    clear = float(sample_rate_hz)
    if folds:
        # Every mode below (OVERSAMPLING - 0.5) fs folds above the band: a rate that surely
        # clears them all; a lower one may, in the gaps between the modes' aliases.
        top = math.ceil(float(np.max(frequencies_hz)) / (OVERSAMPLING - 0.5) / 100.0) * 100.0
        steps = np.arange(math.ceil(sample_rate_hz / 100.0) * 100.0, top, 100.0)
        clear = next((float(r) for r in steps if not folded_modes(frequencies_hz, r)), top)
        listed = ", ".join(f"{f:.0f} Hz to {a:.0f} Hz" for f, a in folds[:4]) + (" ..." if len(folds) > 4 else "")
        warnings.warn(
            AliasWarning(
                f"states stored at {OVERSAMPLING * sample_rate_hz:g} Hz: {len(folds)} mode(s) fold into the "
                f"{0.5 * sample_rate_hz:g} Hz output band ({listed}), which the decimation cannot remove; "
                f"rerun with --sample-rate {clear:g} (the lowest rate on a 100 Hz grid from this one at which "
                "none folds)"
            ),
            stacklevel=2,
        )
    return {
        "stored_rate_hz": OVERSAMPLING * sample_rate_hz,
        "folded_modes": [{"mode_hz": f, "alias_hz": a} for f, a in folds],
        "clear_sample_rate_hz": clear,
    }


def impact_step_check(contact: dict, time_step_s, omega_max_rad_s) -> dict:
    """summary.json `impact_step`: whether the step resolves tooth impacts. `contact`: the
    summary's {stageN: contact_fractions}; the step (s) and the stiffest accurate mode (rad/s).
    Returns {h_omega_max, impacts (a mesh separated or touched its back flank), limit
    (IMPACT_H_OMEGA), coarse (impacts at h omega_max above the limit)}; warns
    (ImpactStepWarning) when coarse. The run is not refined automatically: the need shows only
    after it, and a rerun at the step asked for costs h omega_max / IMPACT_H_OMEGA times more."""
    h_omega = float(time_step_s * omega_max_rad_s)
    hit = {k: c for k, c in contact.items() if c["separated_fraction"] > 0 or c["back_fraction"] > 0}
    coarse = bool(hit) and h_omega > IMPACT_H_OMEGA
    if coarse:
        where = ", ".join(
            f"{k} apart {100 * c['separated_fraction']:.2g} %, back flank {100 * c['back_fraction']:.2g} %"
            for k, c in hit.items()
        )
        warnings.warn(
            ImpactStepWarning(
                f"tooth impacts ({where}) at h omega_max = {h_omega:.2f}: impacts need <= {IMPACT_H_OMEGA} "
                f"(at 0.37 the rattle case's accelerations are 90 % off); rerun with solver.accuracy_h_omega = "
                f"{IMPACT_H_OMEGA} or --time-step {time_step_s * IMPACT_H_OMEGA / h_omega:.3g}"
            ),
            stacklevel=2,
        )
    return {"h_omega_max": h_omega, "impacts": bool(hit), "limit": IMPACT_H_OMEGA, "coarse": coarse}


def operating_plant(config: GearboxConfig, severity, start_time_s, covers_s) -> GearboxPlant:
    """The plant of `config` at the start of its [operating] schedule, with its time-varying
    drive (`plant.drive`, gearbox_mbs/input_drive.py) starting at `start_time_s` (s) and
    covering `covers_s` (s) after it; for mode "constant", `gearbox_plant(config, severity)`; its
    mesh tables carry the static misalignment with `[model] mesh_misalignment = "static"`
    (models.face_alignment.aligned_plant)."""
    drive = input_drive.build_drive(config, start_time_s, covers_s)
    if drive is None:
        return aligned_plant(
            gearbox_plant(config, severity), lambda f: gearbox_plant(config, severity, mesh_mismatches_m=f)
        )
    start_config = input_drive.drive_start_config(config)
    speed = input_drive.start_input_speed_rad_s(config, drive)
    plant = aligned_plant(
        gearbox_plant(start_config, severity, speed),
        lambda f: gearbox_plant(start_config, severity, speed, mesh_mismatches_m=f),
    )
    plant.drive = drive
    return plant


def operating_summary(config: GearboxConfig, drive=None) -> dict:
    """summary.json `operating`: the mode of [operating] and the settings it uses (rpm, s, N m);
    for a Kaimal wind with its `drive` (the TorqueDrive the run used), also the turbulence the
    series realised: the torque map T (1 + g u'/U) is linear, so sigma_u = std(T) U / (g T_mean)."""
    op = config.operating
    out = {"mode": op.mode}
    if op.mode == "speed_ramp":
        out.update(start_speed_rpm=op.start_speed_rad_s * 30 / math.pi, end_speed_rpm=op.end_speed_rad_s * 30 / math.pi)
    elif op.mode == "torque_ramp":
        out.update(start_torque_nm=op.start_torque_nm, end_torque_nm=op.end_torque_nm)
    elif op.mode == "wind" and op.wind_csv is not None:
        out.update(wind_csv=op.wind_csv)
    elif op.mode == "wind":
        out.update(
            spectrum="Kaimal (IEC 61400-1 Ed. 3 Annex C)",
            mean_wind_speed_m_s=op.mean_wind_speed_m_s,
            turbulence_class=op.turbulence_class,
            turbulence_model="IEC 61400-1 normal turbulence" if op.turbulence_class else "given intensity",
            turbulence_intensity=op.turbulence_intensity,
            sigma_m_s=op.turbulence_intensity * op.mean_wind_speed_m_s,
            length_scale_m=op.length_scale_m,
            cutoff_hz=op.wind_cutoff_hz,
            seed=op.wind_seed,
            mean_torque_nm=op.mean_torque_nm,
            torque_gain=op.torque_gain,
            rotor_torque_model=op.rotor_torque_model,
        )
        torques = np.asarray(getattr(drive, "torques_nm", ()), dtype=float)
        sigma = None
        if isinstance(drive, input_drive.AeroRotorDrive):
            out.update(
                torque_gain=None,
                rotor="Heier's Cp(lambda) at zero pitch, scaled to the rig",
                tip_speed_ratio=op.tip_speed_ratio,
                rotor_radius_m=drive.radius_m,
                design_speed_rpm=drive.design_speed_rad_s * 30 / math.pi,
                aerodynamic_damping_nms_rad=drive.damping_nms_rad(drive.design_speed_rad_s),
                three_p_fraction=op.three_p_fraction,
            )
            sigma = float(np.std(drive.wind_m_s)) if len(drive.wind_m_s) > 1 else None
        elif len(torques) > 1 and op.torque_gain > 0:
            sigma = float(np.std(torques)) * op.mean_wind_speed_m_s / (op.torque_gain * op.mean_torque_nm)
        if sigma is not None:
            # A record short against the turbulence's length scale L / U holds little of its
            # variance: 1 s of a 34 s scale realises a few % of sigma.
            out.update(realised_sigma_m_s=sigma, realised_turbulence_intensity=sigma / op.mean_wind_speed_m_s)
            if sigma < 0.5 * op.turbulence_intensity * op.mean_wind_speed_m_s:
                u, asked = op.mean_wind_speed_m_s, op.turbulence_intensity * op.mean_wind_speed_m_s
                warnings.warn(
                    f"operating: the wind series realises sigma = {sigma:.3g} m/s (TI {sigma / u:.3g}), less than "
                    f"half the {asked:.3g} m/s asked: the record is short against the length scale "
                    f"({op.length_scale_m / u:.3g} s)",
                    UserWarning,
                    stacklevel=2,
                )
    if op.mode in ("speed_ramp", "torque_ramp"):
        out["ramp_time_s"] = op.ramp_time_s
    return out


def driver_torque_nm(plant: GearboxPlant, t, speed_rad_s) -> np.ndarray:
    """Torque (N m) on the driver rotor at times `t` (s) and speeds (rad/s), arrays (n,): the
    time-varying drive's, else the induction machine's."""
    if plant.drive is not None:
        return plant.drive.torques(t, speed_rad_s)
    return np.array([plant.motor.torque(w) for w in np.asarray(speed_rad_s).tolist()])


def set_initial_state(model, q, v):
    """Start the Exudyn system `model` at plant coordinates `q` (18,) (m, rad) and velocities
    `v` (18,) (m/s, rad/s) instead of those it was built with."""
    data = model.mbs.systemData
    if data.ODE2Size() != len(model.exudyn_index):
        # A variant's extra coordinates (tilts, beam nodes, housing modes) are not in (q, v).
        raise ConfigError(
            f"model.kind = {model.plant.config.model.kind!r}: a continued run starts the lumped model only; "
            "allowed lumped"
        )
    for setter, values in ((data.SetODE2Coordinates, q), (data.SetODE2Coordinates_t, v)):
        coordinates = np.zeros(data.ODE2Size())
        coordinates[model.exudyn_index] = np.asarray(values, dtype=float)
        setter(coordinates.tolist(), configuration=exu.ConfigurationType.Initial)


def coordinate_name(index: int) -> str:
    """Plant coordinate `index` (0..17) in words: "gear2 y", "gear1 theta", "driver rotor theta"."""
    if index == DRIVER:
        return "driver rotor theta"
    if index == LOAD:
        return "load rotor theta"
    return f"gear{index // 4 + 1} {('x', 'y', 'z', 'theta')[index % 4]}"


def runaway_coordinate(times_s, energies_j):
    """Which coordinate ran away, from snapshots of per-coordinate vibration energies.

    `times_s` (n,) check times (s), `energies_j` (n, 18) kinetic energies 0.5 m (v - v0)^2 (J)
    of each coordinate's deviation from its operating speed v0. Among the coordinates whose
    energy grew more than 100-fold from its lowest snapshot to the last (a mode's coordinates
    grow together), the one holding the most energy at the last snapshot; among all of them
    when none grew so. Returns (index, lowest energy (J), its time (s), last energy (J), last
    time (s))."""
    e = np.asarray(energies_j, dtype=float)
    low = np.argmin(e, axis=0)
    floor = e[low, np.arange(e.shape[1])]
    grown = e[-1] > 100.0 * floor
    i = int(np.argmax(np.where(grown, e[-1], -np.inf) if np.any(grown) else e[-1]))
    return i, float(floor[i]), float(times_s[low[i]]), float(e[-1, i]), float(times_s[-1])


class _Watch:
    """Pre-step hook: stops a diverging run, says which coordinate ran away and why, and prints
    progress on stderr for long runs."""

    CHECK_EVERY = 400
    HISTORY = 12  # snapshots kept for the diagnosis
    REPORT_EVERY_S = 0.25  # wall time between progress reports: a bar redraws smoothly, costs nothing

    def __init__(self, model, end_time, progress, time_step_s=None, limit_s=None):
        """`progress`: None, or a callable(simulated time (s), end time (s)) called every
        REPORT_EVERY_S of wall time and once at the end."""
        self.model, self.end, self.progress = model, end_time, progress or None
        self.time_step_s, self.limit_s = time_step_s, limit_s
        self.calls, self.next_check, self.failure, self.last_time = 0, 1, None, 0.0
        self.last_print = time.perf_counter()
        plant = model.plant
        w_sync = plant.motor.synchronous_speed_rad_s
        scale = plant.drive.speed_scale if plant.drive is not None else 1.0
        self.speed_limit = 3.0 * scale * max(w_sync, float(np.max(plant.speeds_rad_s)))
        self.index = np.asarray(model.exudyn_index, dtype=int)
        self.sign = getattr(model, "exudyn_sign", None)
        self.speed_plant = [DRIVER, LOAD, dof(1, "t"), dof(3, "t")]
        self.mass = np.asarray(plant.mass_vector, dtype=float)
        self.v0 = np.asarray(plant.speeds_rad_s, dtype=float)
        self.times, self.energies = [], []

    def __call__(self, mbs, t):
        self.calls += 1
        if self.calls < self.next_check:
            return True
        # Checks at steps 1, 2, 4, ... then every CHECK_EVERY: a fast divergence is still seen.
        self.next_check += min(self.CHECK_EVERY, self.calls)
        self.last_time = t
        v = np.asarray(mbs.systemData.GetODE2Coordinates_t())[self.index]
        if self.sign is not None:
            v = v * self.sign
        if not np.all(np.isfinite(v)):
            self.failure = self.explain("the solution became NaN or infinite")
            return False
        self.times.append(t)
        self.energies.append(0.5 * self.mass * (v - self.v0) ** 2)
        del self.times[: -self.HISTORY], self.energies[: -self.HISTORY]
        speeds = np.abs(v[self.speed_plant])
        if np.any(speeds > self.speed_limit):
            name = coordinate_name(self.speed_plant[int(np.argmax(speeds))])
            what = f"runaway speed of {name}, {np.max(speeds):.4g} rad/s (limit {self.speed_limit:.4g} rad/s)"
            near_limit = self.time_step_s and self.limit_s and self.time_step_s > 0.8 * self.limit_s
            if near_limit or np.max(speeds) > 100 * self.speed_limit:
                self.failure = self.explain(what)  # an unstable mode overshoots by far between checks
            else:
                ratios = ", ".join(
                    f"{coordinate_name(j).rsplit(' ', 1)[0]} x{r:.3g}"
                    for j, r in zip(self.speed_plant, speeds / self.v0[self.speed_plant])
                )
                self.failure = (
                    f"{what}: speeds {ratios} of the operating ones; likely cause: a net torque on "
                    "the part that speeds up (a mesh out of contact, a load far below the motor "
                    "torque, a force added to the model)"
                )
            return False
        now = time.perf_counter()
        if self.progress is not None and now - self.last_print > self.REPORT_EVERY_S:
            self.progress(t, self.end)
            self.last_print = now
        return True

    def explain(self, what):
        """`what` went wrong, followed by the coordinate that ran away, when, and the likely cause."""
        if len(self.times) < 2:
            return f"{what} within the first steps; likely cause: {self._cause()}"
        i, e_from, t_from, e_to, t_to = runaway_coordinate(self.times, self.energies)
        return (
            f"{what}: {coordinate_name(i)} ran away (vibration energy {e_from:.2g} J at t = {t_from:.4g} s, "
            f"{e_to:.2g} J at t = {t_to:.4g} s); likely cause: {self._cause()}"
        )

    def _cause(self):
        ratio = self.time_step_s / self.limit_s if self.time_step_s and self.limit_s else None
        if ratio is not None and ratio > 0.8:
            return (
                f"the step {self.time_step_s:.3g} s, {100 * ratio:.0f} % of the RK4 stability limit "
                f"{self.limit_s:.3g} s of the damped system (contact changes stiffen it further): give a "
                "smaller solver.time_step_s"
            )
        step = "" if ratio is None else f" ({100 * ratio:.0f} % of the RK4 limit)"
        return (
            f"not the step{step}: an unstable mode, negative stiffness or damping (friction, contact loss "
            "at high wear); check that coordinate's bearing, mass and mesh"
        )

    def finish(self):
        if self.progress is not None and self.failure is None:
            self.progress(self.end, self.end)


class MeshSignals(NamedTuple):
    """Time series of one mesh, each (n,): TE (m), TE rate (m/s), roll position (m), normal
    force N_t and its damping part (N), friction force (N), friction torques on gear 1 and 2
    (N m); the names and signs of user_forces/mesh_kinematics.py. `flank` says which flanks
    carry the load (1 drive, 0 apart, -1 back: `HelicalMeshForce.flanks`); the forces are
    then that flank's (N_t >= 0 on either), along its own line of action, and `deflection_m`,
    `deflection_rate_m_s` are its compression and rate (m, m/s: TE on the drive flank,
    -b - TE_b on the back flank, TE while apart)."""

    te_m: np.ndarray
    te_rate_m_s: np.ndarray
    roll_position_m: np.ndarray
    normal_force_n: np.ndarray
    damping_force_n: np.ndarray
    friction_force_n: np.ndarray
    friction_torque_1_nm: np.ndarray
    friction_torque_2_nm: np.ndarray
    flank: np.ndarray
    deflection_m: np.ndarray
    deflection_rate_m_s: np.ndarray

    def select(self, mask) -> MeshSignals:
        """The same signals at the samples `mask` selects (boolean or index array)."""
        return MeshSignals._make(x[mask] for x in self)


def mesh_signals(plant: GearboxPlant, q, v) -> list:
    """One MeshSignals per mesh (stage order) for plant coordinate arrays q, v (n, 18)."""
    out = []
    for mesh in plant.meshes:
        kin, idx = mesh.kinematics, list(mesh.coordinates)
        qm, vm = q[:, idx].T, v[:, idx].T
        te, rate, roll = kin.transmission_error(qm), kin.te_rate(vm), kin.roll_position(qm)
        force = mesh.force
        if force.back is None:
            back_te, back_rate = np.full_like(te, math.inf), np.zeros_like(te)
        else:
            rear = kin.back_flank()
            back_te, back_rate = rear.transmission_error(qm), rear.te_rate(vm)
        f = np.array(
            [
                force.flanks(*state)
                for state in zip(roll.tolist(), te.tolist(), rate.tolist(), back_te.tolist(), back_rate.tolist())
            ]
        ).reshape(-1, 6)
        flank = f[:, 0].astype(np.int8)
        back = flank < 0
        deflection = np.where(back, -force.backlash_m - back_te, te)
        deflection_rate = np.where(back, -back_rate, rate)
        out.append(MeshSignals(te, rate, roll, *f[:, 1:].T, flank, deflection, deflection_rate))
    return out


def contact_fractions(flank) -> dict:
    """summary.json `contact` of one mesh from its per-sample `flank` (n,) (MeshSignals):
    drive_fraction, separated_fraction, back_fraction (fractions of the samples, summing to
    1) and separations (the number of drive-contact -> apart transitions)."""
    flank = np.asarray(flank)
    n = max(len(flank), 1)
    return {
        "drive_fraction": float(np.count_nonzero(flank > 0)) / n,
        "separated_fraction": float(np.count_nonzero(flank == 0)) / n,
        "back_fraction": float(np.count_nonzero(flank < 0)) / n,
        "separations": int(np.count_nonzero((flank[:-1] > 0) & (flank[1:] == 0))),
    }


def power_balance(
    plant: GearboxPlant,
    t,
    q,
    v,
    meshes,
    driver_torque,
    load_torque,
    mesh_v=None,
    kinetic_energy_j=None,
    extra_stored_j=None,
    extra_loss_w=None,
):
    """Mean powers (W) over the window and the relative energy-balance error.

    t (n,) s; q, v (n, 18) plant coordinates; meshes: MeshSignals per mesh (`mesh_signals`);
    driver_torque, load_torque (n,) N m. A variant beyond the lumped model (ModelOutputs) gives
    `mesh_v` (n, 18), the velocities its meshes see (default v), `kinetic_energy_j` (n,) J
    (default 1/2 m v^2 of the plant masses), and `extra_stored_j` (n,) J, `extra_loss_w` (n,) W
    of its further elements (tilt springs and dampers), the loss counted with the bearings.

    driver in = load out + friction + mesh damping + bearing/shaft damping + change of stored
    (kinetic + elastic) energy. The mesh elastic energy is taken as N TE / 2 (exact without
    wear gaps); the time-varying stiffness also does a little parametric work that averages out
    over mesh cycles, and it is part of the reported error.
    """
    m = plant.mass_vector
    p_in = driver_torque * v[:, DRIVER]
    p_out = load_torque * v[:, LOAD]
    p_fric = np.zeros_like(p_in)
    p_mesh_damp = np.zeros_like(p_in)
    stored = 0.5 * (v * v) @ m if kinetic_energy_j is None else kinetic_energy_j.copy()
    if extra_stored_j is not None:
        stored += extra_stored_j
    vm = v if mesh_v is None else mesh_v
    for mesh, sig in zip(plant.meshes, meshes):
        power = mesh.kinematics.flank_mesh_power(
            vm[:, list(mesh.coordinates)].T,
            sig.flank,
            sig.normal_force_n,
            sig.friction_force_n,
            sig.friction_torque_1_nm,
            sig.friction_torque_2_nm,
        )
        p_fric += power.friction_loss_w
        p_mesh_damp += sig.damping_force_n * sig.deflection_rate_m_s
        stored += 0.5 * (sig.normal_force_n - sig.damping_force_n) * sig.deflection_m
    p_bear = np.zeros_like(p_in) if extra_loss_w is None else extra_loss_w.copy()
    for j, k, c in bearing_springs(plant):
        p_bear += c * v[:, j] ** 2
        stored += 0.5 * k * q[:, j] ** 2
    for sh in plant.shafts:
        dv = v[:, sh.dof_b] - v[:, sh.dof_a]
        p_bear += sh.damping_nms_rad * dv**2
        stored += 0.5 * sh.stiffness_nm_rad * (q[:, sh.dof_b] - q[:, sh.dof_a]) ** 2
    span = t[-1] - t[0]

    def integral(p):
        return float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t)))

    e_in = integral(p_in)
    residual = (
        e_in - integral(p_out) - integral(p_fric) - integral(p_mesh_damp) - integral(p_bear) - (stored[-1] - stored[0])
    )
    return {
        "driver_power_w": e_in / span,
        "load_power_w": integral(p_out) / span,
        "losses_w": {
            "friction": integral(p_fric) / span,
            "mesh_damping": integral(p_mesh_damp) / span,
            "bearings": integral(p_bear) / span,
        },
        "stored_energy_change_j": float(stored[-1] - stored[0]),
        "energy_balance_error": abs(residual) / abs(e_in) if e_in else float("nan"),
    }


def output_accelerations(plant: GearboxPlant, q, v, meshes, driver_torque_nm, load_torque_nm) -> np.ndarray:
    """Accelerations (n, 18) (m/s^2, rad/s^2) at stored states: M^-1 times the generalized forces.

    q, v: (n, 18) plant coordinates and velocities; meshes: MeshSignals per mesh at those
    states (`mesh_signals`); driver_torque_nm, load_torque_nm: (n,) motor and load torques
    (N m, both positive when running). The forces are those of the Exudyn model: bearings to
    the housing, the torsional shafts, the meshes through their kinematics, the motor and the
    load; the mass matrix is diagonal. What the solver's end-of-step evaluation would give at
    each stored state, for all states at once (docs/model.md, "Output accelerations")."""
    f = np.zeros(np.shape(q))
    for j, k, c in bearing_springs(plant):
        f[:, j] -= k * q[:, j] + c * v[:, j]
    for sh in plant.shafts:
        torque = sh.stiffness_nm_rad * (q[:, sh.dof_b] - q[:, sh.dof_a]) + sh.damping_nms_rad * (
            v[:, sh.dof_b] - v[:, sh.dof_a]
        )
        f[:, sh.dof_a] += torque
        f[:, sh.dof_b] -= torque
    for mesh, sig in zip(plant.meshes, meshes):
        f[:, list(mesh.coordinates)] += mesh.kinematics.flank_generalized_forces(
            sig.flank, sig.normal_force_n, sig.friction_force_n, sig.friction_torque_1_nm, sig.friction_torque_2_nm
        ).T
    f[:, DRIVER] += driver_torque_nm
    f[:, LOAD] -= load_torque_nm
    return f / plant.mass_vector


def sensor_signals(plant: GearboxPlant, q, v, meshes=None, accelerations=None, t=None, acceleration_offset=None):
    """The named sensors (see README) from plant coordinate arrays q, v (n, 18) at times t
    (n,) s (needed with a time-varying drive); the accelerations (n, 18) those given (a variant
    that stores them) or `output_accelerations` plus `acceleration_offset` (n, 18) m/s^2 (the
    seats' share of the bearing forces when the bearings sit on a housing)."""
    topo = plant.topology
    meshes = mesh_signals(plant, q, v) if meshes is None else meshes
    driver_torque = driver_torque_nm(plant, t, v[:, DRIVER])
    load_torque = np.array([plant.load.torque(w) for w in v[:, LOAD].tolist()])
    a = accelerations
    if a is None:
        a = output_accelerations(plant, q, v, meshes, driver_torque, load_torque)
        if acceleration_offset is not None:
            a = a + acceleration_offset
    signals = {name: a[:, dof(i, "y")] for i, name in enumerate(topo.vibration_sensors)}
    for stage, sig in zip(topo.stages, meshes):
        signals[topo.te_sensor(stage)] = sig.te_m
        signals[topo.normal_force_sensor(stage)] = sig.normal_force_n.copy()
    signals["driver_speed_rad_s"] = v[:, DRIVER].copy()
    signals["load_speed_rad_s"] = v[:, LOAD].copy()
    signals["driver_torque_nm"] = driver_torque
    signals["load_torque_nm"] = load_torque
    return signals


def _partial_result(plant, out: ModelOutputs, wall, settle_s):
    """What a diverged run computed: the stored states after settling (all of them if it
    diverged while settling) as signals, no spectra or balances."""
    t, q, v = out.t, out.q, out.v
    good = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(v), axis=1)
    if np.any(good & (t >= settle_s)):
        good &= t >= settle_s
    out = out.select(good)
    t, q, v = out.t, out.q, out.v
    with np.errstate(all="ignore"):
        signals = _signals(plant, out) if len(t) else {}
    summary = {
        "status": "failed",
        "sensors": list(signals),
        "simulated_time_s": float(t[-1]) if len(t) else 0.0,
        "wall_time_s": wall,
        "note": "partial run: states until the divergence, not decimated",
    }
    return SimulationResult(t, signals, q, v, summary, plant, extra=dict(out.extra))


def _signals(plant, out: ModelOutputs, meshes=None):
    """The named sensors of ModelOutputs `out` (`sensor_signals` on its mesh-point states)."""
    meshes = mesh_signals(plant, out.mesh_q, out.mesh_v) if meshes is None else meshes
    signals = sensor_signals(plant, out.q, out.v, meshes, out.accelerations, out.t, out.acceleration_offset)
    return {**signals, **out.signals}


def _result(plant, out: ModelOutputs, fs, window, wall, limit, modes):
    """Signals at the output rate fs, decimated from states stored OVERSAMPLING times faster over
    the whole run and then cut to `window` (s, s); powers and energies from the stored rate;
    `modes` the operating point's (models.modes.operating_modes)."""
    t, q, v = out.t, out.q, out.v
    meshes = mesh_signals(plant, out.mesh_q, out.mesh_v)
    full = _signals(plant, out, meshes)
    w = (t >= window[0]) & (t <= window[1])
    ow = out.select(w)
    power = power_balance(
        plant,
        t[w],
        q[w],
        v[w],
        [m.select(w) for m in meshes],
        full["driver_torque_nm"][w],
        full["load_torque_nm"][w],
        mesh_v=ow.mesh_v,
        kinetic_energy_j=ow.kinetic_energy_j,
        extra_stored_j=ow.extra_stored_j,
        extra_loss_w=ow.extra_loss_w,
    )
    signals = {k: analysis.anti_alias_decimate(x, OVERSAMPLING) for k, x in full.items()}
    t, q, v = t[::OVERSAMPLING], q[::OVERSAMPLING], v[::OVERSAMPLING]
    keep = (t >= window[0]) & (t <= window[1])
    signals = {k: x[keep] for k, x in signals.items()}
    t, q, v = t[keep], q[keep], v[keep]
    extra = {k: x[::OVERSAMPLING][keep] for k, x in out.extra.items()}
    summary = summarize(plant, t, signals, v, power, fs, out.stage_sensors, tuple(out.signals))
    # Contact counted on every stored state of the window: a separation shorter than an output
    # interval still counts.
    summary["contact"] = {
        f"stage{stage}": contact_fractions(m.flank[w]) for stage, m in zip(plant.topology.stages, meshes)
    }
    summary["friction"] = friction_summary(plant)
    summary["face_load"] = {
        f"stage{stage}": face_load_summary(mesh.stage_mesh) for stage, mesh in zip(plant.topology.stages, plant.meshes)
    }
    summary.update(
        wall_time_s=wall,
        stability_limit_s=limit,
        natural_frequencies_hz=modes["natural_frequencies_hz"],
        damped_modes=modes["damped_modes"],
        overdamped_poles_1_s=modes["overdamped_poles_1_s"],
        solved_time_s=float(t[-1]),
        real_time_factor=float(t[-1]) / wall if wall > 0 else None,
    )
    return SimulationResult(t, signals, q, v, summary, plant, extra=extra)


def friction_summary(plant: GearboxPlant) -> dict:
    """Per stage, the friction law's figures at the quasi-static operating point its mesh table
    was built at (the drive flanks as the run has them, worn where the config wears): model,
    mean coefficient, Blok's maximum flash temperature (K) and the contact temperature oil +
    flash (deg C); summary.json "friction", beside "losses_w"."friction" of the run itself."""
    out = {}
    for stage, mesh in zip(plant.topology.stages, plant.meshes):
        table = mesh.stage_mesh.table
        flash, contact = contact_temperatures_c(plant.config, table)
        out[f"stage{stage}"] = {
            "model": plant.config.lubricant.friction_model if plant.config.lubricant else "none",
            "mean_coefficient": float(table.info["mean_friction_coefficient"]),
            "max_flash_temperature_c": flash,
            "max_contact_temperature_c": contact,
        }
    return out


def summarize(plant, t, signals, v, power, fs, stage_sensors=None, extra_sensors=()):
    """summary.json contents for a run (see README); `power` from power_balance;
    `stage_sensors` the (stage 1, stage 2) signals read for the spectra (default the
    topology's gear-centre sensors); `extra_sensors` the variant's further signals (the
    housing accelerometers), listed after the topology's."""
    topo = plant.topology
    if stage_sensors is None:
        stage_sensors = tuple(topo.stage_sensor(stage) for stage in topo.stages)
    sensors = [*topo.sensor_names, *extra_sensors]
    w_in, w_mid, w_out = (float(np.mean(v[:, j])) for j in topo.shaft_speed_coordinates)
    fr = {1: w_in / (2 * math.pi), 2: w_mid / (2 * math.pi), 3: w_out / (2 * math.pi)}
    fm = {
        s: fr[topo.gear_shafts[m.driver]] * m.stage_mesh.stage.driver.teeth for s, m in zip(topo.stages, plant.meshes)
    }
    peaks = []
    if len(t) > 16:
        for stage in topo.stages:
            sensor = stage_sensors[stage - 1]
            f, amp = analysis.amplitude_spectrum(signals[sensor], fs)
            with warnings.catch_warnings():
                # Short records blur the input-shaft sidebands; README says how long is enough.
                warnings.simplefilter("ignore", RuntimeWarning)
                found = analysis.mesh_peaks(f, amp, {stage: fm[stage]}, fr, harmonics=3, stage_shafts=topo.stage_shafts)
            for p in found:
                peaks.append(
                    {
                        "label": p["label"],
                        "frequency_hz": _num(p["frequency_hz"]),
                        "amplitude": _num(p["amplitude"]),
                        "expected_hz": _num(p["expected_hz"]),
                        "sensor": sensor,
                    }
                )
    t_d, t_l = float(np.mean(signals["driver_torque_nm"])), float(np.mean(signals["load_torque_nm"]))
    return {
        "status": "ok",
        "sensors": sensors,
        "sensor_units": {s: next(u for suffix, u in UNIT_SUFFIXES if s.endswith(suffix)) for s in sensors},
        "stage_sensors": {f"stage{k + 1}": name for k, name in enumerate(stage_sensors)},
        "simulated_time_s": float(t[-1] - t[0]) if len(t) > 1 else 0.0,
        "sample_rate_hz": fs,
        "speeds_rpm": {
            "input": w_in * 30 / math.pi,
            "intermediate": w_mid * 30 / math.pi,
            "output": w_out * 30 / math.pi,
        },
        "shaft_frequency_hz": {"input": fr[1], "intermediate": fr[2], "output": fr[3]},
        "mesh_frequency_hz": {"stage1": fm[1], "stage2": fm[2]},
        "driver": {"torque_nm": t_d, "speed_rpm": w_in * 30 / math.pi, "power_w": power["driver_power_w"]},
        "load": {"torque_nm": t_l, "speed_rpm": w_out * 30 / math.pi, "power_w": power["load_power_w"]},
        "losses_w": power["losses_w"],
        "stored_energy_change_j": power["stored_energy_change_j"],
        "energy_balance_error": power["energy_balance_error"],
        "spectrum_peaks": peaks,
        "wear": {
            "model": plant.config.wear.model,
            "severity": _wear_severity(plant),
            "stage": plant.config.wear.stage,
            "worn_gear": plant.config.wear.worn_gear,
        },
        "mean_mesh_stiffness_n_m": {
            f"stage{k + 1}": m.stage_mesh.table.mean_stiffness_n_m for k, m in enumerate(plant.meshes)
        },
    }


def _wear_severity(plant):
    sm = plant.meshes[plant.config.wear.stage - 1].stage_mesh
    return float(sm.wear.info.get("severity", plant.config.wear.severity)) if sm.wear is not None else 0.0


def _num(x):
    x = float(x)
    return x if math.isfinite(x) else None
