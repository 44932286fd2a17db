"""How much of the wear signature survives the transfer path to the housing: `python -m
studies.transfer_path [CONFIG] [--preset NAME] [--models lumped,rigid3d] [--severities 0,0.1,0.2]
[--duration T] [--sample-rate HZ] [--out DIR]`.

Runs each model at each wear severity (models other than `lumped` on the housing of the
config's `[housing]`, enabled), reads the stage-1 wear features (mesh harmonics, sidebands,
condition indicators; gearbox_mbs.transfer_path) at the gear centre and at the housing's
stage-1 accelerometer, and writes into --out `transfer_path.csv`, `transfer_path.png` and
`TRANSFER_PATH.md`; for the housed models also the transfer paths of each line (seat force
times the housing's FRF to the accelerometer): `transfer_lines.csv`, `transfer_paths.csv`,
`transfer_path.json` (with the SER gate's verdicts) and `transfer_frf.png`.
"""

from __future__ import annotations

import argparse
import copy
import csv
import io
import os
import shutil
import sys
import warnings
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from gearbox_mbs.analysis import amplitude_spectrum
from gearbox_mbs.commands.notices import run_study, study_description, verbose_arg
from gearbox_mbs.config import load_config, parse_config, preset_names
from gearbox_mbs.errors import ConfigError, SimulationFailed
from gearbox_mbs.housing.frf import seat_force_frf, seat_force_name
from gearbox_mbs.models.kinds import model_kind
from gearbox_mbs.models.rigid3d_housing import housing_of
from gearbox_mbs.results.dirs import MARKER_NAME, prepare_output_dir, tag_png, write_marker
from gearbox_mbs.results.files import write_json
from gearbox_mbs.simulation import simulate
from gearbox_mbs.transfer_path import (
    line_phasors,
    mean_survival_db,
    path_contributions,
    ser_gate,
    stage1_lines,
    transfer_rows,
    wear_signature,
)

FEATURES_SHOWN = ("1fm1", "2fm1", "3fm1", "2fm1-fr2", "rms", "fm0")
COLUMNS = (
    "model",
    "severity",
    "feature",
    "gear_centre",
    "housing",
    "gear_centre_change_db",
    "housing_change_db",
    "transfer_db",
    "survival_db",
)


def _list(text, flag, convert):
    try:
        values = [convert(v.strip()) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ConfigError(f"{flag} {text!r}: allowed a comma-separated list") from None
    if not values:
        raise ConfigError(f"{flag} {text!r}: allowed a non-empty comma-separated list")
    return values


def _severities(text):
    values = _list(text, "--severities", float)
    if any(not (0.0 <= v <= 1.0) for v in values) or 0.0 not in values or len(set(values)) != len(values):
        raise ConfigError(
            f"--severities {text!r}: allowed distinct values in [0, 1] including 0 (the healthy reference)"
        )
    return sorted(values)


def case_config(config, model):
    """`config` as model kind `model`: rigid3d and flexible on its `[housing]` enabled; lumped
    without one (it has no bearing seats: its housing columns are nan)."""
    data = copy.deepcopy(config.source)
    data.setdefault("model", {})["kind"] = model
    if model != "lumped":
        data.setdefault("housing", {})["enabled"] = True
    elif "housing" in data:
        data["housing"]["enabled"] = False
    return parse_config(data)


def _stage1_shafts(result):
    """{shaft number: Hz} of the shafts meshing in stage 1, at the run's mean speeds."""
    topo = result.plant.topology
    fr = result.summary["shaft_frequency_hz"]
    return {k: fr[name] for k, name in enumerate(topo.shaft_names, start=1) if k in topo.stage_shafts[1]}


def _stage1_sensors(result):
    """{location: signal name}: the gear centre's stage-1 sensor and, with a housing, the
    housing's."""
    sensors = {"gear_centre": result.plant.topology.stage_sensor(1)}
    housing = result.summary.get("stage_sensors", {}).get("stage1")
    if housing and housing != sensors["gear_centre"]:
        sensors["housing"] = housing
    return sensors


def signatures_of(result):
    """{location: wear_signature} of a run: the gear centre's and, with a housing, the
    housing's stage-1 sensor."""
    s = result.summary
    fm1, fs = s["mesh_frequency_hz"]["stage1"], s["sample_rate_hz"]
    shafts = _stage1_shafts(result)
    return {loc: wear_signature(result.signals[name], fs, fm1, shafts) for loc, name in _stage1_sensors(result).items()}


def ser_verdicts(result):
    """{location: ser_gate verdict} of a run at the gear centre and (housed) on the housing's
    stage-1 sensor."""
    s = result.summary
    fs = s["sample_rate_hz"]
    rates = list(_stage1_shafts(result).values())
    out = {}
    for location, name in _stage1_sensors(result).items():
        x = result.signals[name]
        freqs, amp = amplitude_spectrum(x, fs)
        out[location] = ser_gate(freqs, amp, len(x) / fs, s["mesh_frequency_hz"]["stage1"], rates)
    return out


def line_paths(result):
    """The transfer paths of a housed run's stage-1 sensor at each line of stage1_lines: (lines,
    paths). lines: one dict per line (label, frequency_hz, measured and synthesised amplitude
    m/s^2, synthesis_error, the dominant path and its share); paths: one per line and seat
    force component (FRF magnitude (m/s^2)/N and phase, force N and phase, contribution m/s^2
    and phase, share). Phases in degrees, relative to the record's first sample."""
    s = result.summary
    fs = s["sample_rate_hz"]
    sensor = s["stage_sensors"]["stage1"]
    _, reduced, names, matrix = housing_of(result.plant.config)
    labels = stage1_lines(s["mesh_frequency_hz"]["stage1"], s["mesh_frequency_hz"]["stage2"], _stage1_shafts(result))
    freqs = np.array(list(labels.values()))
    inputs, h = seat_force_frf(reduced, matrix[[names.index(sensor)]], freqs)
    h = h[:, 0, :]
    forces = np.array([line_phasors(result.signals[seat_force_name(*p)], fs, freqs) for p in inputs]).T
    measured = line_phasors(result.signals[sensor], fs, freqs)
    c = path_contributions(h, forces, measured)
    lines, paths = [], []
    deg = np.degrees
    for k, (label, f) in enumerate(labels.items()):
        top = int(np.argmax(c["share"][k]))
        lines.append(
            {
                "line": label,
                "frequency_hz": float(f),
                "sensor": sensor,
                "measured_m_s2": float(abs(measured[k])),
                "synthesised_m_s2": float(abs(c["synthesised"][k])),
                "synthesis_error": float(c["synthesis_error"][k]),
                "dominant_path": "{}_{}".format(*inputs[top]),
                "dominant_share": float(c["share"][k, top]),
            }
        )
        for p, (seat, axis) in enumerate(inputs):
            paths.append(
                {
                    "line": label,
                    "frequency_hz": float(f),
                    "seat": seat,
                    "axis": axis,
                    "frf_m_s2_per_n": float(abs(h[k, p])),
                    "frf_phase_deg": float(deg(np.angle(h[k, p]))),
                    "force_n": float(abs(forces[k, p])),
                    "force_phase_deg": float(deg(np.angle(forces[k, p]))),
                    "contribution_m_s2": float(abs(c["contribution"][k, p])),
                    "contribution_phase_deg": float(deg(np.angle(c["contribution"][k, p]))),
                    "share": float(c["share"][k, p]),
                }
            )
    return lines, paths


def frf_curves(config, sensor, f_max_hz, count=600):
    """(freqs (count,) Hz, {path "seat_axis": |H| (count,) (m/s^2)/N}) of the housing of
    `config` to `sensor`, from 10 Hz to `f_max_hz`."""
    _, reduced, names, matrix = housing_of(config)
    freqs = np.linspace(10.0, f_max_hz, count)
    inputs, h = seat_force_frf(reduced, matrix[[names.index(sensor)]], freqs)
    return freqs, {"{}_{}".format(*p): np.abs(h[:, 0, k]) for k, p in enumerate(inputs)}


def plot_frf(curves, lines, paths, path, title):
    """transfer_frf.png: top, |H| of every path (colour the seat, line style the axis) with the
    stage-1 lines marked; bottom, each path's contribution to the accelerometer at 1-3 fm1 and
    fm2 (the worst case's), the measured line as a black bar."""
    freqs, mags = curves
    fig = Figure(figsize=(12, 9))
    top, bottom = fig.subplots(2, 1)
    seats = sorted({name.rsplit("_", 1)[0] for name in mags})
    styles = {"x": ":", "y": "-", "z": "--"}
    for name, mag in mags.items():
        seat, axis = name.rsplit("_", 1)
        top.semilogy(freqs, mag, styles[axis], color=f"C{seats.index(seat)}", label=name, lw=1)
    main = [r for r in lines if "+" not in r["line"] and "-" not in r["line"]]
    for r in main:
        top.axvline(r["frequency_hz"], color="k", lw=0.6, alpha=0.5)
        top.annotate(r["line"], (r["frequency_hz"], 1.0), xycoords=("data", "axes fraction"), va="top", fontsize=8)
    top.set_xlabel("frequency (Hz)")
    top.set_ylabel("|H| accelerometer per seat force ((m/s$^2$)/N)")
    top.set_title("Housing FRFs from each seat force component to the stage-1 sensor")
    top.legend(fontsize=6, ncol=6, loc="lower right")
    top.grid(alpha=0.3, which="both")
    names = [f"{p['seat']}_{p['axis']}" for p in paths if p["line"] == main[0]["line"]]
    width = 0.8 / (len(names) + 1)
    for k, name in enumerate(names):
        values = [
            next(p["contribution_m_s2"] for p in paths if p["line"] == r["line"] and f"{p['seat']}_{p['axis']}" == name)
            for r in main
        ]
        seat, axis = name.rsplit("_", 1)
        bottom.bar(
            np.arange(len(main)) + k * width,
            values,
            width,
            color=f"C{seats.index(seat)}",
            hatch={"x": "..", "y": "", "z": "//"}[axis],
            label=name,
        )
    bottom.bar(
        np.arange(len(main)) + len(names) * width,
        [r["measured_m_s2"] for r in main],
        width,
        color="k",
        label="measured line",
    )
    bottom.set_yscale("log")
    bottom.set_xticks(np.arange(len(main)) + 0.4, [f"{r['line']}\n{r['frequency_hz']:.1f} Hz" for r in main])
    bottom.set_ylabel("|contribution H F| (m/s$^2$)")
    bottom.set_title("Each path's contribution to the sensor's line (they add as complex numbers)")
    bottom.legend(fontsize=6, ncol=6)
    bottom.grid(alpha=0.3, axis="y")
    fig.suptitle(title)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100)
    _atomic_write(path, tag_png(buffer.getvalue(), "studies.transfer_path"))


def _atomic_write(path, data: bytes):
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def write_csv(path, rows, columns=COLUMNS):
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=columns, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    _atomic_write(path, buffer.getvalue().encode())


def plot(rows, path):
    """Change with wear (dB from healthy) of the FEATURES_SHOWN, per model, gear centre solid
    and housing dashed; a sideband, absent when healthy, as its amplitude where accepted."""
    fig = Figure(figsize=(12, 7))
    axes = fig.subplots(2, 3).ravel()
    models = sorted({r["model"] for r in rows})
    for ax, feature in zip(axes, FEATURES_SHOWN):
        sideband = "+" in feature or "-" in feature
        keys = ("gear_centre", "housing") if sideband else ("gear_centre_change_db", "housing_change_db")
        for k, model in enumerate(models):
            mine = [r for r in rows if r["model"] == model and r["feature"] == feature]
            sev = [r["severity"] for r in mine]
            for key, style, where in zip(keys, ("-o", "--s"), ("gear centre", "housing")):
                values = [r[key] for r in mine]
                if any(np.isfinite(values)):
                    ax.plot(sev, values, style, color=f"C{k}", label=f"{model} {where}")
        if sideband:
            ax.set_yscale("log")
            ax.set_ylabel("amplitude where accepted (m/s$^2$)")
        else:
            ax.set_ylabel("change from healthy (dB)")
        ax.set_title(feature)
        ax.set_xlabel("wear severity")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("Stage-1 wear signature at the gear centre and on the housing")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100)
    _atomic_write(path, tag_png(buffer.getvalue(), "studies.transfer_path"))


def _fmt(x, digits=1):
    return "-" if x is None or not np.isfinite(x) else f"{x:+.{digits}f}"


def report(rows, settings):
    """TRANSFER_PATH.md: the settings, per model the features at the largest severity, and the
    mean survival per feature group."""
    top = max(r["severity"] for r in rows)
    lines = [
        "# Transfer path of the stage-1 wear signature",
        "",
        f"Models {', '.join(settings['models'])}; severities {', '.join(f'{s:g}' for s in settings['severities'])}; "
        f"{settings['duration_s']:g} s records at {settings['sample_rate_hz']:g} Hz; gear-centre sensor "
        f"{settings['gear_centre']}, housing sensor {settings['housing'] or '(none)'}.",
        "",
        "Change = 20 log10(worn / healthy) of the same model and location. Transfer = housing / gear "
        "centre (amplitudes, dB). Survival = housing change minus gear-centre change: 0 dB the "
        "signature reaches the housing whole, negative the path masks it. '-' where a value is "
        "missing: a sideband the record does not resolve (its shaft rate below 4 frequency bins) "
        "or that analysis.sideband_acceptance refuses (not 6 dB over the local floor), in either "
        "case compared; the lumped model has no housing.",
        "",
    ]
    for model in sorted({r["model"] for r in rows}):
        mine = [r for r in rows if r["model"] == model and r["severity"] == top]
        lines += [
            f"## {model}, severity {top:g}",
            "",
            "| feature | gear centre change (dB) | housing change (dB) | transfer healthy (dB) | "
            "transfer worn (dB) | survival (dB) |",
            "|---|---|---|---|---|---|",
        ]
        healthy = {r["feature"]: r for r in rows if r["model"] == model and r["severity"] == 0.0}
        for r in mine:
            lines.append(
                f"| {r['feature']} | {_fmt(r['gear_centre_change_db'])} | {_fmt(r['housing_change_db'])} | "
                f"{_fmt(healthy[r['feature']]['transfer_db'])} | {_fmt(r['transfer_db'])} | {_fmt(r['survival_db'])} |"
            )
        harmonics = [f"{n}fm1" for n in (1, 2, 3)]
        sidebands = sorted({r["feature"] for r in mine if "fm1+" in r["feature"] or "fm1-" in r["feature"]})
        indicators = ["rms", "kurtosis", "fm0", "fm4", "na4", "ser"]
        model_rows = [r for r in rows if r["model"] == model]
        lines += [
            "",
            f"Mean survival over the worn cases: harmonics {_fmt(mean_survival_db(model_rows, harmonics))} dB, "
            f"sidebands {_fmt(mean_survival_db(model_rows, sidebands))} dB, condition indicators "
            f"{_fmt(mean_survival_db(model_rows, indicators))} dB.",
            "",
        ]
    lines += _ser_section(settings.get("ser", {})) + _paths_section(settings.get("lines", {}))
    return "\n".join(lines) + "\n"


def _ser_section(verdicts):
    out = [
        "## SER gate",
        "",
        "| model | severity | location | SER | carrier over floor (dB) | note |",
        "|---|---|---|---|---|---|",
    ]
    for (model, severity, location), v in sorted(verdicts.items()):
        value = f"{v['ser']:.3g}" if v["computed"] else "not computed"
        out.append(
            f"| {model} | {severity:g} | {location} | {value} | {v['carrier_over_floor_db']:.1f} | "
            f"{v['reason'] or '-'} |"
        )
    return [*out, ""]


def _paths_section(lines_by_run):
    out = []
    for (model, severity), lines in sorted(lines_by_run.items()):
        out += [
            f"## Transfer paths of {model} at severity {severity:g} ({lines[0]['sensor']})",
            "",
            "| line | Hz | measured (m/s^2) | H F summed (m/s^2) | synthesis error | dominant path (share) |",
            "|---|---|---|---|---|---|",
        ]
        for r in lines:
            out.append(
                f"| {r['line']} | {r['frequency_hz']:.2f} | {r['measured_m_s2']:.3g} | {r['synthesised_m_s2']:.3g} | "
                f"{100 * r['synthesis_error']:.1f} % | {r['dominant_path']} ({r['dominant_share']:.2f}) |"
            )
        out.append("")
    return out


PROG = "python -m studies.transfer_path"


def main(argv=None):
    p = argparse.ArgumentParser(prog=PROG, description=study_description(__doc__))
    p.add_argument("config", nargs="?", help="TOML config (default: the preset)")
    p.add_argument("--preset", help=f"preset (default wind_turbine_rig): {', '.join(preset_names())}")
    p.add_argument("--models", default="lumped,rigid3d", help="comma-separated model kinds (default lumped,rigid3d)")
    p.add_argument(
        "--severities",
        default="0,0.1,0.2",
        help="comma-separated wear severities, 0..1, 0 included (default 0,0.1,0.2)",
    )
    p.add_argument(
        "--duration",
        type=float,
        default=1.2,
        help="simulated time after settling (s; default 1.2, the shortest record SER is computed on)",
    )
    p.add_argument("--sample-rate", type=float, default=5000.0, help="output sample rate (Hz; default 5000)")
    p.add_argument("--out", default="runs/transfer_path", help="folder of the results (default runs/transfer_path)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    verbose_arg(p)
    args = p.parse_args(argv)
    out = Path(args.out)
    created = False
    try:
        if args.config and args.preset:
            raise ConfigError("CONFIG and --preset: give one")
        config = load_config(args.config, args.preset)
        models = _list(args.models, "--models", str)
        for model in models:
            model_kind(model, "--models")
        severities = _severities(args.severities)
        configs = {model: case_config(config, model) for model in models}
        state = prepare_output_dir("--out", out, "figures")
        signatures, sensors, verdicts, line_rows, path_rows, curves = {}, {}, {}, {}, [], None
        for model in models:
            for severity in severities:
                if not args.quiet:
                    print(f"transfer_path: {model} at severity {severity:g}", file=sys.stderr, flush=True)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # the friction law's fit-range note, once per run
                    result = simulate(
                        configs[model], severity=severity, duration_s=args.duration, sample_rate_hz=args.sample_rate
                    )
                for location, features in signatures_of(result).items():
                    signatures[(model, location, severity)] = features
                for location, verdict in ser_verdicts(result).items():
                    verdicts[(model, severity, location)] = verdict
                sensors.setdefault("gear_centre", result.plant.topology.stage_sensor(1))
                if model != "lumped":
                    sensors["housing"] = result.summary["stage_sensors"]["stage1"]
                    lines, paths = line_paths(result)
                    line_rows[(model, severity)] = lines
                    path_rows += [{"model": model, "severity": severity, **r} for r in paths]
                    if curves is None:
                        curves = frf_curves(configs[model], sensors["housing"], 0.5 * args.sample_rate)
    except ConfigError as e:
        print(f"transfer_path: error: {e}", file=sys.stderr)
        return 2
    except SimulationFailed as e:
        print(f"transfer_path: a run failed: {e}", file=sys.stderr)
        return 1
    out.mkdir(parents=True, exist_ok=True)
    created = state != "ours"
    write_marker(out, "figures")
    try:
        rows = transfer_rows(signatures)
        write_csv(out / "transfer_path.csv", rows)
        plot(rows, out / "transfer_path.png")
        settings = {
            "models": models,
            "severities": severities,
            "duration_s": args.duration,
            "sample_rate_hz": args.sample_rate,
            "gear_centre": sensors["gear_centre"],
            "housing": sensors.get("housing"),
            "ser": verdicts,
            "lines": line_rows,
        }
        _atomic_write(out / "TRANSFER_PATH.md", report(rows, settings).encode())
        if line_rows:
            flat = [{"model": m, "severity": sev, **r} for (m, sev), rs in sorted(line_rows.items()) for r in rs]
            write_csv(out / "transfer_lines.csv", flat, tuple(flat[0]))
            write_csv(out / "transfer_paths.csv", path_rows, tuple(path_rows[0]))
            worst = max(line_rows)
            plot_frf(
                curves,
                line_rows[worst],
                [r for r in path_rows if (r["model"], r["severity"]) == worst],
                out / "transfer_frf.png",
                f"Transfer paths to {sensors['housing']}: {worst[0]} at severity {worst[1]:g}",
            )
        write_json(
            out / "transfer_path.json",
            {
                "settings": {k: settings[k] for k in ("models", "severities", "duration_s", "sample_rate_hz")},
                "sensors": sensors,
                "ser_gate": [
                    {"model": m, "severity": sev, "location": loc, **v} for (m, sev, loc), v in sorted(verdicts.items())
                ],
                "lines": [{"model": m, "severity": sev, **r} for (m, sev), rs in sorted(line_rows.items()) for r in rs],
            },
        )
    except BaseException:
        if created and [q.name for q in out.iterdir()] == [MARKER_NAME]:
            shutil.rmtree(out)
        raise
    if not args.quiet:
        written = ", ".join(sorted(q.name for q in out.iterdir() if q.name != MARKER_NAME))
        print(f"transfer_path: wrote {written} in {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(run_study(main, PROG))
