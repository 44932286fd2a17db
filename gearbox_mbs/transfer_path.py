"""How much of the wear signature survives the transfer path from the gear centre to the
housing (docs/model.md, "Transfer path"): the features of one record, their change with wear
in dB, and the housing-to-gear-centre comparison. Used by `python -m studies.transfer_path`.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from gearbox_mbs import analysis

INDICATORS = ("rms", "kurtosis", "fm0", "fm4", "na4", "ser")
MIN_RESOLVED_BINS = 4.0  # a sideband this many bins or more from its carrier is read (analysis)
# SER sums 6 sideband pairs of the slowest stage shaft: the input shaft's 3.37 Hz needs 4 bins of
# 1 / T, T >= 1.19 s; 1.2 s whatever the shafts, as the issue asks.
MIN_SER_RECORD_S = 1.2
# Each of SER's 12 sideband readings on a flat floor adds floor / carrier: a carrier 40 dB over
# the floor keeps that bias at 12 %  of an SER of 1 (0.12 absolute), below the changes wear makes.
MIN_CARRIER_OVER_FLOOR_DB = 40.0
SER_SIDEBANDS = 6


def wear_signature(x, sample_rate_hz, mesh_frequency_hz, shaft_frequencies_hz, stage=1, harmonics=3):
    """The wear features of one acceleration record `x` (n,) m/s^2 sampled at `sample_rate_hz`
    (Hz), for the stage meshing at `mesh_frequency_hz` (Hz) between shafts turning at
    `shaft_frequencies_hz` {shaft number: Hz}: {"1fm1": amplitude m/s^2, ..., "2fm1+fr2": ...,
    "rms": m/s^2, "kurtosis", "fm0", "fm4", "na4", "ser": dimensionless}.

    SER is nan where ser_gate refuses it (a record shorter than MIN_SER_RECORD_S, a carrier
    too weak over the floor). A sideband is nan unless the record resolves its shaft rate (4 bins or more) and
    analysis.sideband_acceptance accepts it (a Hann peak within 0.1 bin of its kinematic
    frequency, 6 dB over the local floor): a number read off the floor or the carrier's skirt
    would make a change in dB out of nothing."""
    freqs, amp = analysis.amplitude_spectrum(x, sample_rate_hz)
    df = freqs[1] - freqs[0]
    shafts = sorted(shaft_frequencies_hz)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # unresolved slow-shaft sidebands: nan
        peaks = analysis.mesh_peaks(
            freqs,
            amp,
            {stage: mesh_frequency_hz},
            shaft_frequencies_hz,
            harmonics=harmonics,
            stage_shafts={stage: shafts},
        )
        indicators = analysis.condition_indicators(
            x, sample_rate_hz, mesh_frequency_hz, [shaft_frequencies_hz[k] for k in shafts], harmonics
        )
    lines = [p["expected_hz"] for p in peaks]
    rates = [shaft_frequencies_hz[k] for k in shafts]
    indicators["ser"] = ser_gate(freqs, amp, len(x) / sample_rate_hz, mesh_frequency_hz, rates)["ser"]
    out = {}
    for p in peaks:
        value = float(p["amplitude"])
        if "+" in p["label"] or "-" in p["label"]:
            shaft = int(p["label"].rsplit("fr", 1)[1])
            others = [f for f in lines if f != p["expected_hz"]]
            resolved = shaft_frequencies_hz[shaft] >= MIN_RESOLVED_BINS * df
            if not (resolved and analysis.sideband_acceptance(freqs, amp, p["expected_hz"], others)["accepted"]):
                value = math.nan
        out[p["label"]] = value
    out.update({k: float(indicators[k]) for k in INDICATORS})
    return out


def is_amplitude(feature: str) -> bool:
    """Whether `feature` of wear_signature is an amplitude in m/s^2 (a line or the RMS): its
    housing / gear-centre ratio is a transfer; the other indicators are ratios of their own,
    compared by their change with wear only."""
    return feature == "rms" or feature not in INDICATORS


def change_db(value, healthy):
    """20 log10(value / healthy) (dB); nan unless both are finite and > 0."""
    if not (np.isfinite(value) and np.isfinite(healthy) and value > 0 and healthy > 0):
        return math.nan
    return 20.0 * math.log10(value / healthy)


def transfer_rows(signatures):
    """Rows of the transfer-path table from `signatures` {(model, location, severity): feature
    dict}, location "gear_centre" or "housing" (a model without a housing has no "housing"
    entries: its housing columns are nan). Each row: model, severity, feature, the gear-centre
    and housing values, each one's change from the model's healthy case (severity 0) in dB,
    `transfer_db` (housing / gear centre, amplitudes only) and `survival_db` (the housing's
    change minus the gear centre's: 0 dB means the wear signature reaches the housing whole,
    negative that the path masks it, positive that it amplifies the change)."""
    rows = []
    nothing = {}
    for model in sorted({m for m, _, _ in signatures}):
        healthy_c = signatures[(model, "gear_centre", 0.0)]
        healthy_h = signatures.get((model, "housing", 0.0), nothing)
        severities = sorted(s for m, loc, s in signatures if m == model and loc == "gear_centre")
        for severity in severities:
            centre = signatures[(model, "gear_centre", severity)]
            housing = signatures.get((model, "housing", severity), nothing)
            for feature, c in centre.items():
                h = housing.get(feature, math.nan)
                dc, dh = change_db(c, healthy_c[feature]), change_db(h, healthy_h.get(feature, math.nan))
                rows.append(
                    {
                        "model": model,
                        "severity": severity,
                        "feature": feature,
                        "gear_centre": c,
                        "housing": h,
                        "gear_centre_change_db": dc,
                        "housing_change_db": dh,
                        "transfer_db": change_db(h, c) if is_amplitude(feature) else math.nan,
                        "survival_db": dh - dc,
                    }
                )
    return rows


def mean_survival_db(rows, features):
    """Mean survival_db (dB) over the worn rows (severity > 0) of `features`, ignoring nan;
    nan when none is finite."""
    values = [r["survival_db"] for r in rows if r["severity"] > 0 and r["feature"] in features]
    finite = [v for v in values if np.isfinite(v)]
    return float(np.mean(finite)) if finite else math.nan


def spectrum_floor(freqs, amp, mesh_frequency_hz, shaft_frequencies_hz, n_sidebands=SER_SIDEBANDS):
    """The spectrum's noise and leakage floor (amplitude, units of `amp`) under SER's band: the
    median of `amp` over fm +/- (n_sidebands + 1) fr_max, leaving out 2 bins (the Hann main
    lobe) around the carrier and each sideband fm +/- j fr of every shaft rate (Hz)."""
    df = freqs[1] - freqs[0]
    fm, rates = float(mesh_frequency_hz), [float(f) for f in shaft_frequencies_hz]
    half = (n_sidebands + 1) * max(rates)
    band = np.abs(freqs - fm) <= max(half, 20 * df)
    for f in [fm, *(fm + j * fr for fr in rates for j in range(-n_sidebands, n_sidebands + 1) if j)]:
        band &= np.abs(freqs - f) > 2.0 * df
    return float(np.median(amp[band])) if band.any() else math.nan


def ser_gate(freqs, amp, record_s, mesh_frequency_hz, shaft_frequencies_hz):
    """SER (analysis.sideband_energy_ratio, the largest over the stage's shafts) where it means
    something, else nan with the reason: {"ser", "computed" (bool), "reason" ("" when computed),
    "record_s", "required_record_s" (s), "carrier_over_floor_db" (dB), "floor_ser" (the SER a
    spectrum of floor alone would give, 2 SER_SIDEBANDS floor / carrier)}.

    Refused when the record (`record_s` s) is shorter than MIN_SER_RECORD_S (its bins too wide
    to resolve the input shaft's sidebands) or when the carrier at `mesh_frequency_hz` (Hz) is
    less than MIN_CARRIER_OVER_FLOOR_DB over spectrum_floor (the sidebands would be read off
    the floor). freqs, amp: a Hann amplitude spectrum (Hz, any unit); shaft rates in Hz."""
    rates = [float(f) for f in shaft_frequencies_hz]
    df = freqs[1] - freqs[0]
    _, carrier = analysis.peak_near(freqs, amp, mesh_frequency_hz, max(0.5 * df, min(0.4 * min(rates), 2 * df)))
    floor = spectrum_floor(freqs, amp, mesh_frequency_hz, rates)
    level = 20.0 * math.log10(carrier / floor) if carrier > 0 and floor > 0 else math.nan
    out = {
        "ser": math.nan,
        "computed": False,
        "reason": "",
        "record_s": float(record_s),
        "required_record_s": MIN_SER_RECORD_S,
        "carrier_over_floor_db": level,
        "floor_ser": 2 * SER_SIDEBANDS * floor / carrier if carrier > 0 else math.nan,
    }
    if record_s < MIN_SER_RECORD_S:
        out["reason"] = (
            f"record {record_s:.3g} s shorter than {MIN_SER_RECORD_S:g} s: its {df:.3g} Hz bins do not resolve "
            f"the {min(rates):.3g} Hz shaft's sidebands"
        )
    elif not level >= MIN_CARRIER_OVER_FLOOR_DB:
        out["reason"] = (
            f"carrier {level:.1f} dB over the floor, below {MIN_CARRIER_OVER_FLOOR_DB:g} dB: the sidebands "
            "would be read off noise and leakage"
        )
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            sers = [analysis.sideband_energy_ratio(freqs, amp, mesh_frequency_hz, fr, SER_SIDEBANDS) for fr in rates]
        finite = [v for v in sers if np.isfinite(v)]
        out.update(ser=float(max(finite)) if finite else math.nan, computed=bool(finite))
        if not finite:
            out["reason"] = "no carrier inside the spectrum"
    return out


def line_phasors(x, sample_rate_hz, freqs_hz):
    """Complex amplitudes (..., f) of the lines at `freqs_hz` (f,) Hz in records `x` (..., n)
    sampled at `sample_rate_hz` (Hz): the Hann-windowed discrete-time Fourier transform at each
    frequency itself (not at a bin), 2 sum(w x e^{-i omega t}) / sum(w), mean removed, so that
    A cos(omega t + phi) at a line gives A e^{i phi} whole (no scalloping; leakage from the
    other lines aside). Units of `x`; phase relative to the record's first sample."""
    x = np.asarray(x, dtype=float)
    n = x.shape[-1]
    w = analysis._window_samples("hann", n)
    t = np.arange(n) / float(sample_rate_hz)
    kernel = w * np.exp(-2j * np.pi * np.outer(np.asarray(freqs_hz, dtype=float), t))  # (f, n)
    return 2.0 * ((x - x.mean(axis=-1, keepdims=True)) @ kernel.T) / np.sum(w)


def stage1_lines(fm1_hz, fm2_hz, shaft_frequencies_hz, harmonics=3):
    """{label: Hz} of the lines the transfer-path study reads: 1..`harmonics` fm1, each with
    its sidebands at the stage-1 shaft rates `shaft_frequencies_hz` {shaft number: Hz}
    ("2fm1+fr2"), and fm2 ("1fm2")."""
    lines = {}
    for n in range(1, harmonics + 1):
        lines[f"{n}fm1"] = n * fm1_hz
        for shaft, fr in sorted(shaft_frequencies_hz.items()):
            lines[f"{n}fm1-fr{shaft}"] = n * fm1_hz - fr
            lines[f"{n}fm1+fr{shaft}"] = n * fm1_hz + fr
    lines["1fm2"] = fm2_hz
    return lines


def path_contributions(frf, forces, measured):
    """Per line, each path's share of the accelerometer line. frf (f, p) (m/s^2)/N from each of
    the p seat force components to the accelerometer; forces (f, p) N and measured (f,) m/s^2
    the complex line amplitudes (line_phasors) of the seat forces and of the accelerometer.
    Returns {"contribution" (f, p) m/s^2 complex H F, "synthesised" (f,) m/s^2 their sum,
    "share" (f, p) the part of the synthesised line along each contribution, Re(c conj(s)) /
    |s|^2 (sums to 1; a negative share cancels others), "synthesis_error" (f,) |s - m| / |m|}."""
    contribution = np.asarray(frf) * np.asarray(forces)
    total = contribution.sum(axis=-1)
    measured = np.asarray(measured)
    with np.errstate(divide="ignore", invalid="ignore"):
        share = np.real(contribution * np.conj(total)[..., None]) / np.abs(total)[..., None] ** 2
        error = np.abs(total - measured) / np.abs(measured)
    return {"contribution": contribution, "synthesised": total, "share": share, "synthesis_error": error}
