"""`gearbox-mbs validate`: the Exudyn model against the independent 18-DoF reference.

Both start from the same plant (same parameters, same loaded initial state) and write the same
sensors; the reference is sampled at the Exudyn model's storage rate and decimated through the
same anti-alias filter, so any difference comes from the assembly or the integration.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from . import analysis
from .config import VALIDATE_DURATION_S, VALIDATE_SEVERITY, VALIDATE_TOLERANCE
from .errors import ConfigError
from .plant import gearbox_plant
from .reference import ReferenceModel
from .simulation import EDGE_SAMPLES, OVERSAMPLING, simulate


def relative_rms_deviation(x, reference):
    """RMS(x - reference) / RMS(reference) for two (n,) arrays (0 when both are zero)."""
    ref = float(np.sqrt(np.mean(np.square(reference))))
    diff = float(np.sqrt(np.mean(np.square(np.asarray(x) - np.asarray(reference)))))
    return diff / ref if ref > 0 else (0.0 if diff == 0 else math.inf)


def compare(
    config,
    *,
    severity=VALIDATE_SEVERITY,
    duration_s=VALIDATE_DURATION_S,
    tolerance=VALIDATE_TOLERANCE,
    reference_method="DOP853",
    exudyn_plant=None,
    rtol=1e-8,
):
    """Run both models on one case and return the comparison dict (see README, validate).

    `exudyn_plant` replaces the plant of the Exudyn side only (to show that a mis-wired model
    is caught)."""
    if config.model.kind != "lumped":
        raise ConfigError(
            f"model.kind = {config.model.kind!r}: the 18-DoF reference is the lumped model; allowed lumped"
        )
    if not 0.0 <= severity <= 1.0:
        raise ConfigError(f"--severity {severity:g}: allowed values in [0, 1]")
    if not duration_s > 0:
        raise ConfigError(f"--duration {duration_s:g}: allowed values > 0 s")
    if not tolerance > 0:
        raise ConfigError(f"--tolerance {tolerance:g}: allowed values > 0")
    if config.operating.mode != "constant":
        raise ConfigError(
            f"operating.mode = {config.operating.mode!r}: validate compares the models with the machine at a "
            "fixed synchronous speed (the reference has no time-varying drive); allowed 'constant'"
        )
    fs = config.solver.sample_rate_hz
    settle = config.solver.settle_time_s
    ex = simulate(config, severity=severity, duration_s=duration_s, plant=exudyn_plant)
    plant = gearbox_plant(config, severity)
    ref_model = ReferenceModel(plant)
    margin = EDGE_SAMPLES / fs
    start = max(0.0, settle - margin)
    kw = {"time_step_s": ex.summary["time_step_s"]} if reference_method == "rk4" else {"rtol": rtol}
    ref = ref_model.solve(
        duration_s + settle - start + margin, OVERSAMPLING * fs, method=reference_method, settle_time_s=start, **kw
    )
    t_ref = ref.t[::OVERSAMPLING]
    ref_signals = {k: analysis.anti_alias_decimate(v, OVERSAMPLING) for k, v in ref.signals.items()}
    k_ex = np.rint(ex.t * fs).astype(np.int64)
    k_ref = np.rint(t_ref * fs).astype(np.int64)
    common, i_ex, i_ref = np.intersect1d(k_ex, k_ref, return_indices=True)
    if len(common) < 16:
        raise RuntimeError("validate: the two models' output grids do not overlap")
    per_sensor = {
        name: relative_rms_deviation(ex.signals[name][i_ex], ref_signals[name][i_ref]) for name in ex.summary["sensors"]
    }
    peaks = []
    fm = {1: ex.summary["mesh_frequency_hz"]["stage1"], 2: ex.summary["mesh_frequency_hz"]["stage2"]}
    sh = ex.summary["shaft_frequency_hz"]
    fr = {1: sh["input"], 2: sh["intermediate"], 3: sh["output"]}
    topo = plant.topology
    for stage in topo.stages:
        sensor = topo.stage_sensor(stage)
        spectra = []
        for x in (ex.signals[sensor][i_ex], ref_signals[sensor][i_ref]):
            f, a = analysis.amplitude_spectrum(x, fs)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                spectra.append(
                    analysis.mesh_peaks(f, a, {stage: fm[stage]}, fr, harmonics=3, stage_shafts=topo.stage_shafts)
                )
        for pe, pr in zip(*spectra):
            if "+" in pe["label"] or "-" in pe["label"]:
                continue
            peaks.append(
                {
                    "label": pe["label"],
                    "sensor": sensor,
                    "exudyn_amplitude": pe["amplitude"],
                    "reference_amplitude": pr["amplitude"],
                    "relative_difference": abs(pe["amplitude"] - pr["amplitude"]) / abs(pr["amplitude"])
                    if pr["amplitude"]
                    else None,
                }
            )
    worst = max(per_sensor.values())
    return {
        "case": {
            "severity": severity,
            "wear_model": config.wear.model,
            "duration_s": duration_s,
            "settle_time_s": settle,
            "sample_rate_hz": fs,
            "reference_method": reference_method,
            "exudyn_time_step_s": ex.summary["time_step_s"],
            "samples_compared": int(len(common)),
        },
        "max_relative_deviation": worst,
        "worst_sensor": max(per_sensor, key=per_sensor.get),
        "per_sensor": per_sensor,
        "mesh_harmonic_peaks": peaks,
        "exudyn_wall_s": ex.summary["wall_time_s"],
        "reference_wall_s": ref.wall_time_s,
        "speedup": ref.wall_time_s / ex.summary["wall_time_s"],
        "tolerance": tolerance,
        "passed": worst <= tolerance,
    }
