"""Figures of a run that a person reads without the code: units on every axis, peaks labelled."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from . import analysis


def _title(result):
    w = result.summary.get("wear", {})
    return (
        f"wear model {w.get('model')}, severity {w.get('severity', 0):g} "
        f"(stage {w.get('stage')}, {w.get('worn_gear')} gear)"
    )


def plot_time_signals(result, path=None):
    """Gear accelerations, transmission errors and shaft speeds over the last 0.1 s."""
    t = result.t
    s = result.signals
    show = t >= t[-1] - 0.1
    fig = Figure(figsize=(10, 9))
    axes = fig.subplots(3, 1, sharex=True)
    for name in result.plant.topology.vibration_sensors:
        axes[0].plot(t[show], s[name][show], lw=0.7, label=name.split("_")[0])
    axes[0].set_ylabel("y acceleration (m/s$^2$)")
    axes[0].legend(loc="upper right", ncol=4, fontsize=8)
    for k in (1, 2):
        axes[1].plot(t[show], 1e6 * s[f"stage{k}_te_m"][show], lw=0.8, label=f"stage {k}")
    axes[1].set_ylabel("transmission error (um)")
    axes[1].legend(loc="upper right", fontsize=8)
    axes[2].plot(t[show], s["driver_speed_rad_s"][show] * 30 / np.pi, label="driver (input)")
    ax2 = axes[2].twinx()
    ax2.plot(t[show], s["load_speed_rad_s"][show] * 30 / np.pi, color="C1", label="load (output)")
    axes[2].set_ylabel("driver speed (rpm)")
    ax2.set_ylabel("load speed (rpm)", color="C1")
    axes[2].set_xlabel("time (s)")
    axes[0].set_title("Time signals, last 0.1 s: " + _title(result))
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def _spectrum_panel(ax, f, a, peaks, sensor):
    """One amplitude spectrum (m/s^2) on `ax` with the peaks found in it marked."""
    mine = [p for p in peaks if p["sensor"] == sensor and p["amplitude"] is not None]
    top = max([p["frequency_hz"] for p in mine] + [1000.0]) * 1.1
    band = f <= top
    ax.semilogy(f[band], np.maximum(a[band], 1e-12), lw=0.6, color="0.3")
    for p in mine:
        harmonic = "+" not in p["label"] and "-" not in p["label"]
        ax.plot(
            p["frequency_hz"],
            p["amplitude"],
            "v" if harmonic else ".",
            color="C3" if harmonic else "C0",
            ms=7 if harmonic else 4,
        )
        if harmonic or p["amplitude"] > 0.3 * max(q["amplitude"] for q in mine):
            ax.annotate(
                p["label"],
                (p["frequency_hz"], p["amplitude"]),
                textcoords="offset points",
                xytext=(0, 6),
                ha="center",
                fontsize=7,
            )
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("amplitude (m/s$^2$)")
    ax.grid(alpha=0.3, which="both")
    return top


def plot_spectrum(result, path=None):
    """Amplitude spectra of the stage sensors with mesh harmonics and sidebands labelled; when
    the stage sensors are housing accelerometers, each beside its stage's gear-centre sensor
    on the same axes (the transfer path between them)."""
    peaks = result.summary.get("spectrum_peaks", [])
    topo = result.plant.topology
    stage_sensors = result.summary.get("stage_sensors") or {}
    sensors = sorted({p["sensor"] for p in peaks}) or [stage_sensors.get("stage1", topo.stage_sensor(1))]
    stage_of = {name: int(stage[-1]) for stage, name in stage_sensors.items()}
    beside = {
        s: topo.stage_sensor(stage_of[s]) for s in sensors if s in stage_of and s != topo.stage_sensor(stage_of[s])
    }
    fs = result.summary["sample_rate_hz"]
    columns = 2 if beside else 1
    fig = Figure(figsize=(11 * columns**0.8, 4.2 * len(sensors)))
    axes = np.array(fig.subplots(len(sensors), columns, squeeze=False))
    for row, sensor in zip(axes, sensors):
        f, a = analysis.amplitude_spectrum(result.signals[sensor], fs)
        top = _spectrum_panel(row[0], f, a, peaks, sensor)
        row[0].set_title(f"{sensor}: mesh harmonics (red) and shaft-rate sidebands (blue)")
        if sensor in beside:
            centre = beside[sensor]
            fc, ac = analysis.amplitude_spectrum(result.signals[centre], fs)
            band = fc <= top
            row[1].semilogy(fc[band], np.maximum(ac[band], 1e-12), lw=0.6, color="0.3")
            row[1].set_xlabel("frequency (Hz)")
            row[1].set_ylabel("amplitude (m/s$^2$)")
            row[1].grid(alpha=0.3, which="both")
            row[1].set_title(f"{centre}: gear centre of the same stage")
            low = min(row[0].get_ylim()[0], row[1].get_ylim()[0])
            high = max(row[0].get_ylim()[1], row[1].get_ylim()[1])
            for ax in row:
                ax.set_ylim(low, high)
        elif columns == 2:
            row[1].set_axis_off()
    axes[0, 0].set_title(f"{_title(result)}\n{axes[0, 0].get_title()}")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
