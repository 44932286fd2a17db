"""Figures of the operating envelope: the Campbell diagram, a run-up's waterfall against speed
and its order spectrum. Units on every axis, order lines labelled."""

from __future__ import annotations

import math

import numpy as np
import scipy.signal
from matplotlib.figure import Figure

from gearbox_mbs.plots.run import SHAFT_COLORS, set_margins
from gearbox_mbs.topology import DRIVER, TOPOLOGY

# Crossings within this fraction of the operating speed are named (jobs.campbell's value).
NAMED_CROSSING_RANGE = 0.25
_ORDER_STYLE = {"fm1": ("C3", "-"), "fm2": ("C0", "-"), "fr": ("0.4", ":")}
# Modes by whirl (models.whirl): forward solid green, backward dashed purple, others thin black.
_WHIRL_STYLE = {"forward": ("C2", "-", 1.6), "backward": ("C4", "--", 1.6), "none": ("k", "-", 1.0)}


def _style(label):
    return next(v for k, v in _ORDER_STYLE.items() if k in label)


def _free_slots(wanted_px, gap_px):
    """Greedy: of the label heights `wanted_px` (display y, in priority order) those at least
    `gap_px` from every one kept before; returns the kept indices."""
    kept: list[int] = []
    for i, y in enumerate(wanted_px):
        if all(abs(y - wanted_px[j]) >= gap_px for j in kept):
            kept.append(i)
    return kept


def plot_campbell(diagram, crossings, path=None, operating_rpm=None, runup_rpm=None, modes=None, margin=0.10):
    """Natural frequencies (Hz) against input speed (rpm), forward whirl branches solid green and
    backward ones dashed purple where `diagram.whirl` labels them, with the shaft and mesh order lines
    (labelled at their right end) and their crossings marked; with `operating_rpm` the
    operating speed (a line) and its +-`margin` separation band (shaded), the crossings within
    25 % of it named with order, mode and margin in %; `runup_rpm` [start, end] the run-up's
    speed range (shaded); `modes` [{mode, dominant}] (jobs.campbell.operating_modes) names each
    mode at its left end. The frequency axis stops a little above the highest order line at
    the top speed (the modes above it meet no order line; their number is stated)."""
    v, f = diagram.speeds_rpm, diagram.frequencies_hz
    top_order = max(diagram.orders.values()) * v[-1] / 60.0
    top = min(1.1 * float(np.max(f)), 1.15 * top_order)
    above = int(np.count_nonzero(f[0] > top))
    fig = Figure(figsize=(11, 8))
    ax = fig.subplots()
    if runup_rpm is not None:
        ax.axvspan(runup_rpm[0], runup_rpm[1], color="tab:cyan", alpha=0.12, lw=0, label="run-up speed range")
    if operating_rpm is not None:
        ax.axvspan(
            (1 - margin) * operating_rpm,
            (1 + margin) * operating_rpm,
            color="tab:orange",
            alpha=0.15,
            lw=0,
            label=f"+-{100 * margin:g} % separation margin",
        )
        ax.axvline(operating_rpm, color="tab:orange", lw=1.5, label=f"operating speed {operating_rpm:.1f} rpm")
    whirl = getattr(diagram, "whirl", None) or [["none"] * f.shape[1]] * len(v)
    legend = {"none": "natural frequencies (mode number, dominant coordinate)"}
    legend |= {"forward": "forward whirl", "backward": "backward whirl (dashed)"}
    for j in range(f.shape[1]):
        # One segment per speed step, styled by its whirl where both ends agree.
        for i in range(len(v) - 1):
            kind = whirl[i][j] if whirl[i][j] == whirl[i + 1][j] else "none"
            color, ls, lw = _WHIRL_STYLE[kind]
            ax.plot(v[i : i + 2], f[i : i + 2, j], color=color, ls=ls, lw=lw, label=legend.pop(kind, None))
    shaft_lines = 0
    for label, order in diagram.orders.items():
        color, ls = _style(label)
        line = order * v / 60.0
        ax.plot(v, line, color=color, ls=ls, lw=0.9)
        inside = np.nonzero(line <= top)[0]
        if inside.size:
            i = inside[-1]
            # The shaft lines end close together near the axis: their labels are stacked.
            lift = 9 * shaft_lines if label.startswith("fr") else 0
            shaft_lines += label.startswith("fr")
            ax.annotate(label, (v[i], line[i]), textcoords="offset points", xytext=(3, lift), fontsize=8, color=color)
    ax.set_xlim(v[0], v[-1])
    ax.set_ylim(0, top)
    if crossings:
        ax.plot(
            [c["speed_rpm"] for c in crossings],
            [c["frequency_hz"] for c in crossings],
            "o",
            mfc="none",
            color="C1",
            ms=5,
            label="crossings (crossings.csv)",
        )
    fig.subplots_adjust(left=0.08, right=0.88, top=0.93, bottom=0.2)
    px_per_hz = fig.get_size_inches()[1] * 0.73 * 110 / top
    if modes:
        shown = [j for j in range(f.shape[1]) if f[0, j] <= top]
        kept = _free_slots([f[0, j] * px_per_hz for j in shown], 11)
        for i in kept:
            j = shown[i]
            m = modes[j] if j < len(modes) else {"mode": j + 1, "dominant": "?"}
            ax.annotate(
                f"m{m['mode']} {m['dominant']}",
                (v[0], f[0, j]),
                textcoords="offset points",
                xytext=(3, 2),
                fontsize=7,
                color="0.25",
            )
    if operating_rpm is not None and crossings:
        near = [c for c in crossings if abs(c["speed_rpm"] - operating_rpm) <= NAMED_CROSSING_RANGE * operating_rpm]
        near.sort(key=lambda c: abs(c["speed_rpm"] - operating_rpm))
        kept = _free_slots([c["frequency_hz"] * px_per_hz for c in near], 12)[:8]
        for i in kept:
            c = near[i]
            margin_pct = 100 * (c["speed_rpm"] - operating_rpm) / operating_rpm
            ax.annotate(
                f"{c['order_label']} x m{c['mode']}, {margin_pct:+.0f} %",
                (c["speed_rpm"], c["frequency_hz"]),
                textcoords="offset points",
                xytext=(6, -3),
                fontsize=7.5,
                color="tab:red",
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8},
            )
    ax.set_xlabel("input speed (rpm)")
    ax.set_ylabel("frequency (Hz)")
    more = f"; {above} higher modes above the axis meet no order line" if above else ""
    ax.set_title(
        f"Campbell diagram: undamped modes of the linearised gearbox, shaft (fr) and mesh (fm) orders{more}",
        fontsize=9,
    )
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=3, fontsize=8, frameon=False)
    ax.grid(alpha=0.3)
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


# Colour range of the waterfall below its strongest level: the order lines of both stages stand
# 40-100 dB above the floor of the solver and the decimation filter.
WATERFALL_RANGE_DB = 100.0
NAMED_ORDER_PEAKS = 8


def plot_waterfall(result, analysed, path=None):
    """Spectrogram of each stage sensor against input speed (colour: amplitude in dB re 1 m/s^2,
    amplitude-correct Hann segments of about 0.05 s, WATERFALL_RANGE_DB of range below the
    strongest level of all panels, so that both stages' orders show in every panel), the
    tracked mesh orders dashed and named, the natural frequencies at the start dotted and
    numbered (f1, f2, ...), resonance peaks circled; below, the tracked order amplitudes
    against speed."""
    fs = result.summary["sample_rate_hz"]
    sensors = list(analysed["order_spectrum"])
    speed = result.v[:, DRIVER] * 30 / math.pi
    fig = Figure(figsize=(11, 5 * len(sensors) + 4.5))
    axes = fig.subplots(len(sensors) + 1, 1)
    nper = int(2 ** round(math.log2(max(64, 0.05 * fs))))
    maps = []
    for sensor in sensors:
        x = result.signals[sensor]
        nseg = min(nper, len(x))
        f, t, p = scipy.signal.spectrogram(
            x - np.mean(x), fs, window="hann", nperseg=nseg, noverlap=nseg * 3 // 4, scaling="spectrum"
        )
        # scaling="spectrum": a sinusoid's one-sided power A^2 / 2, so its amplitude is sqrt(2 P).
        db = 10 * np.log10(np.maximum(2 * p, 1e-30))
        maps.append((f, t, db))
    vmax = max(float(db.max()) for _, _, db in maps)
    natural = [fn for fn in result.summary.get("natural_frequencies_hz", []) if fn < fs / 2]
    for ax, sensor, (f, t, db) in zip(axes, sensors, maps):
        seg_speed = np.interp(t + result.t[0], result.t, speed)
        mesh = ax.pcolormesh(
            f, seg_speed, db.T, shading="nearest", vmin=vmax - WATERFALL_RANGE_DB, vmax=vmax, cmap="viridis"
        )
        fig.colorbar(mesh, ax=ax, label="amplitude (dB re 1 m/s$^2$)")
        for label, order in analysed["order_values"].items():
            ax.plot(order * seg_speed / 60.0, seg_speed, color="w", lw=0.6, ls="--")
            ax.annotate(
                label,
                (order * seg_speed[-1] / 60.0, seg_speed[-1]),
                textcoords="offset points",
                xytext=(3, -12),
                color="w",
                fontsize=8,
            )
        span = f[-1] - f[0]
        kept = _free_slots([fn / span * 800 for fn in natural], 14)
        for i, fn in enumerate(natural):
            ax.axvline(fn, color="w", lw=0.4, ls=":")
            if i in kept:
                ax.text(fn, 0.02, f" f{i + 1}", transform=ax.get_xaxis_transform(), color="w", fontsize=7, rotation=90)
        for r in analysed["resonances"]:
            if r["sensor"] == sensor:
                ax.plot(r["frequency_hz"], r["speed_rpm"], "o", mfc="none", color="r", ms=8)
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel("input speed (rpm)")
        ax.set_title(
            f"{sensor}: waterfall (dashed: mesh orders; dotted f1..: natural frequencies at the start; "
            "circles: resonances)",
            fontsize=9,
        )
    ax = axes[-1]
    for label, amp in analysed["tracked"].items():
        ax.semilogy(analysed["block_speed_rpm"], amp, label=f"{label} ({analysed['sensors'][label]})")
    ax.set_xlabel("input speed (rpm)")
    ax.set_ylabel("order amplitude (m/s$^2$)")
    ax.set_title("Tracked mesh orders (order tracking, 1-revolution blocks)", fontsize=9)
    ax.legend(fontsize=8, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.2), frameon=False)
    ax.grid(alpha=0.3, which="both")
    set_margins(fig, left=0.9, right=0.3, top=0.4, bottom=1.2, hspace=0.35)
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def order_name(order, mesh_orders, tolerance=0.25, most=12):
    """'4fm1' when `order` (cycles per input revolution) lies within `tolerance` of a multiple
    k <= `most` of a mesh order of `mesh_orders` {label '1fm1': order}; else 'order 236.0'."""
    for label, base in mesh_orders.items():
        if not label.startswith("1fm"):
            continue
        k = round(order / base)
        if 1 <= k <= most and abs(order - k * base) <= tolerance:
            return f"{k}{label[1:]}"
    return f"order {order:.1f}"


def plot_order_spectrum(analysed, path=None):
    """Order spectrum of the whole run-up (amplitude against order of the input shaft) for each
    stage sensor up to 12 mesh orders of stage 1 (or the highest tracked order), the tracked
    mesh orders dashed, their first sidebands at the stage's shaft orders ticked along the
    bottom in the shafts' colours (with "shaft_orders" in `analysed`), the NAMED_ORDER_PEAKS
    largest peaks marked and named (order_name: multiples of the mesh orders up to 12, else the
    order)."""
    import scipy.signal as sps

    sensors = list(analysed["order_spectrum"])
    orders = analysed["orders"]
    values = analysed["order_values"]
    base = values.get("1fm1", max(values.values(), default=float(orders[-1])))
    top = min(float(orders[-1]), 1.05 * max(12.5 * base, max(values.values(), default=0.0)))
    fig = Figure(figsize=(11, 4.2 * len(sensors) + 1.0))
    axes = np.atleast_1d(fig.subplots(len(sensors), 1))
    handles: dict = {}
    for ax, sensor in zip(axes, sensors):
        band = orders <= top
        a = analysed["order_spectrum"][sensor]
        o, y = orders[band], np.maximum(a[band], 1e-12)
        ax.semilogy(o, y, lw=0.6, color="0.3")
        for label, order in values.items():
            color, _ = _style(label)
            ax.axvline(order, color=color, lw=0.6, ls="--")
            ax.annotate(
                label,
                (order, 1.0),
                xycoords=("data", "axes fraction"),
                fontsize=8,
                color=color,
                xytext=(2, -10),
                textcoords="offset points",
            )
        # The first sidebands of each tracked mesh order at its stage's shaft orders, as ticks
        # along the bottom (the stage's shafts: 1fm1 +- fr1, fr2; fm2 +- fr2, fr3).
        shaft_orders = analysed.get("shaft_orders", {})
        for label, order in values.items():
            stage = int(label[-1])
            for k in TOPOLOGY.stage_shafts.get(stage, ()):
                fo = shaft_orders.get(f"fr{k}")
                if fo is None:
                    continue
                for sb in (order - fo, order + fo):
                    h = ax.plot(
                        [sb], [0.03], "|", color=SHAFT_COLORS[k], ms=8, mew=1.2, transform=ax.get_xaxis_transform()
                    )[0]
                    handles.setdefault(f"sidebands n fm +- fr{k} ({TOPOLOGY.shaft_names[k - 1]} shaft)", h)
        peaks, _ = sps.find_peaks(y, distance=max(1, int(0.02 * o.size)))
        best = sorted(peaks, key=lambda i: -y[i])[:NAMED_ORDER_PEAKS]
        ax.plot(o[best], y[best], "v", color="C3", ms=5)
        for i in best:
            ax.annotate(
                order_name(float(o[i]), values),
                (o[i], y[i]),
                textcoords="offset points",
                xytext=(0, 5),
                ha="center",
                fontsize=7,
            )
        ax.set_ylim(top=float(np.max(y)) * 30)
        ax.set_xlim(0, top)
        ax.set_xlabel("order (cycles per input-shaft revolution)")
        ax.set_ylabel("amplitude (m/s$^2$)")
        ax.set_title(f"{sensor}: order spectrum of the run-up (angle-resampled)", fontsize=9)
        ax.grid(alpha=0.3, which="both")
    if handles:
        fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=3, fontsize=8, frameon=False)
    set_margins(fig, left=0.9, right=0.3, top=0.4, bottom=1.0, hspace=0.45)
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def plot_order_map(analysed, path=None):
    """The run-up's order map, one panel per stage sensor: the level of each order (cycles per
    input revolution, up to 12.5 x the 1fm1 order) against input speed (rpm), in dB re 1 m/s^2,
    WATERFALL_RANGE_DB below the strongest level; the tracked mesh orders dashed and named. An
    order line is vertical here whatever the speed does; a resonance is a bright patch on it."""
    sensors = list(analysed["order_map"])
    values = analysed["order_values"]
    speed = np.asarray(analysed["block_speed_rpm"], dtype=float)
    base = values.get("1fm1", max(values.values(), default=10.0))
    fig = Figure(figsize=(11, 4.6 * len(sensors) + 0.4))
    axes = np.atleast_1d(fig.subplots(len(sensors), 1))
    levels = {}
    for sensor in sensors:
        orders, amp = analysed["order_map"][sensor]
        keep = orders <= min(float(orders[-1]), 12.5 * base)
        levels[sensor] = (orders[keep], 20 * np.log10(np.maximum(np.asarray(amp)[:, keep], 1e-15)))
    vmax = max(float(lev.max()) for _, lev in levels.values())
    for ax, sensor in zip(axes, sensors):
        orders, lev = levels[sensor]
        image = ax.pcolormesh(
            orders, speed, lev, shading="nearest", vmin=vmax - WATERFALL_RANGE_DB, vmax=vmax, cmap="viridis"
        )
        fig.colorbar(image, ax=ax, label="amplitude (dB re 1 m/s$^2$)")
        for label, order in values.items():
            if order <= orders[-1]:
                ax.axvline(order, color="w", lw=0.6, ls="--")
                ax.text(order, 0.97, f" {label}", transform=ax.get_xaxis_transform(), color="w", fontsize=8, va="top")
        ax.set_xlabel("order (cycles per input-shaft revolution)")
        ax.set_ylabel("input speed (rpm)")
        ax.set_title(f"{sensor}: order map of the run-up (order tracking, 1-revolution blocks)", fontsize=9)
    set_margins(fig, left=0.9, right=0.3, top=0.4, bottom=0.7, hspace=0.4)
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
