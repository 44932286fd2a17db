"""report.html of the operating-envelope folders: a Campbell diagram (its figure, the modes at
the operating speed, every crossing with its separation margin), a run-up and a bifurcation
(their summary and the figures of the folder). Each page is one self-contained file
(gearbox_mbs.report.html): a table of contents, the figures embedded, the config folded.

`campbell`, `runup` and `bifurcation` write theirs with their folder; `gearbox-mbs report DIR`
rewrites one from the files in the folder.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from gearbox_mbs.plots.run import png_bytes
from gearbox_mbs.report.html import (
    REPORT_NAME,
    document,
    figure_html,
    number,
    paragraph,
    section,
    table_html,
    verdict_span,
    warning_html,
    write_atomic,
    write_html,
)
from gearbox_mbs.report.reports import config_section

# ---------------------------------------------------------------------------------------------
# Campbell
# ---------------------------------------------------------------------------------------------


def diagram_from_summary(summary):
    """A jobs.campbell.CampbellDiagram-like object from a campbell folder's summary.json."""
    from types import SimpleNamespace

    return SimpleNamespace(
        speeds_rpm=np.asarray(summary["speeds_rpm"], dtype=float),
        frequencies_hz=np.asarray(summary["natural_frequencies_hz"], dtype=float),
        orders=summary["orders"],
        whirl=summary.get("whirl"),
    )


def campbell_figure(diagram, summary) -> bytes:
    """campbell.png as PNG bytes, with the operating speed, the run-up range, the mode names and
    the separation margin summary.json holds."""
    from gearbox_mbs.plots.envelope import plot_campbell

    fig = plot_campbell(
        diagram,
        summary.get("crossings", []),
        operating_rpm=summary.get("operating_speed_rpm"),
        runup_rpm=summary.get("runup_range_rpm"),
        modes=summary.get("modes"),
        margin=summary.get("separation_margin_percent", 10.0) / 100,
    )
    return png_bytes(fig)


def campbell_report_html(summary, config_text, png) -> str:
    """The Campbell folder's page: what was linearised, the crossings within the separation
    margin (a warning naming them), the crossing table with margins, the modes at the
    operating speed, the figure, the config."""
    model = summary.get("model", {})
    v = summary["speeds_rpm"]
    rpm = summary.get("operating_speed_rpm")
    parts = [
        section(
            "Diagram",
            paragraph(
                f"{model.get('kind', 'lumped')} model, {model.get('coordinates', 'n/a')} coordinates, "
                f"{model.get('linearisation', '')}; {len(v)} input speeds {v[0]:.4g} to {v[-1]:.4g} rpm"
                + (f"; operating speed {rpm:.2f} rpm" if rpm else "")
                + (
                    f"; run-up range {summary['runup_range_rpm'][0]:.4g} to {summary['runup_range_rpm'][1]:.4g} rpm"
                    if summary.get("runup_range_rpm")
                    else ""
                )
                + "."
            ),
            ident="diagram",
        )
    ]
    whirl = summary.get("operating_whirl") or {}
    if whirl.get("modes"):
        # Forward and backward whirl pairs: the gyroscopic split of the housing-frame modes.
        parts.append(
            section(
                "Whirl at the operating speed",
                paragraph(
                    f"Housing-frame gyroscopic modes against the same linearization without spin: the largest "
                    f"shift is {whirl['max_shift_percent']:.3g} %. Whirl: the sense of the spinning parts' orbits "
                    "against the spin (docs/model.md, 'Whirl in the stationary frame')."
                ),
                table_html(
                    ["mode", "frequency (Hz)", "without spin (Hz)", "shift (%)", "whirl", "kappa"],
                    [
                        [
                            str(m["mode"]),
                            f"{m['frequency_hz']:.2f}",
                            f"{m['frequency_without_spin_hz']:.2f}",
                            f"{m['shift_percent']:+.2e}",
                            m["whirl"],
                            f"{m['whirl_ratio']:+.3f}",
                        ]
                        for m in whirl["modes"]
                    ],
                    "whirl",
                    text_columns=(4,),
                ),
                ident="whirl",
            )
        )
    margins = summary.get("crossing_margins")
    if margins is not None:
        band = summary.get("separation_margin_percent", 10.0)
        inside = [c for c in margins if c["within_margin"]]
        verdict = (
            warning_html(
                f"{len(inside)} crossing(s) within +-{band:g} % of the operating speed: "
                + "; ".join(f"{c['order_label']} with mode {c['mode']} at {c['speed_rpm']:.1f} rpm" for c in inside)
            )
            if inside
            else paragraph(f"No crossing within +-{band:g} % of the operating speed.")
        )
        whirl_of = {
            (c["order_label"], c["mode"], c["speed_rpm"]): c["whirl"] for c in summary.get("critical_speeds", [])
        }
        rows = [
            [
                c["order_label"],
                str(c["mode"]),
                whirl_of.get((c["order_label"], c["mode"], c["speed_rpm"]), "none"),
                f"{c['speed_rpm']:.1f}",
                f"{c['frequency_hz']:.1f}",
                f"{c['margin_percent']:+.1f}",
                verdict_span("no: inside the margin" if c["within_margin"] else "yes"),
            ]
            for c in margins
        ]
        parts.append(
            section(
                "Crossings and separation margins",
                verdict,
                paragraph(
                    "Every crossing of a mode with an order line (crossings.csv; with its whirl in "
                    "critical_speeds.csv), nearest the operating speed first; "
                    "margin: the crossing's speed from the operating speed in % of it."
                ),
                table_html(
                    ["order", "mode", "whirl", "speed (rpm)", "frequency (Hz)", "margin (%)", f"clear of +-{band:g} %"],
                    rows,
                    "crossings",
                    text_columns=(0, 2, 6),
                ),
                ident="crossings",
            )
        )
    if summary.get("modes"):
        rows = [
            [str(m["mode"]), f"{m['frequency_hz']:.1f}", m["dominant"], f"{100 * m['share']:.0f}"]
            for m in summary["modes"]
        ]
        parts.append(
            section(
                "Modes at the operating speed",
                paragraph("Undamped; the coordinate holding the largest share of each mode's kinetic energy."),
                table_html(
                    ["mode", "frequency (Hz)", "dominant coordinate", "its share of the kinetic energy (%)"],
                    rows,
                    "modes",
                    text_columns=(2,),
                ),
                ident="modes",
            )
        )
    parts.append(
        section(
            "Figure",
            figure_html(
                png,
                "Natural frequencies against input speed, the order lines, the operating speed with its separation "
                "band, the run-up range; crossings near the operating speed named with order, mode and margin.",
                "campbell.png",
            ),
            ident="figures",
        )
    )
    parts.append(config_section(config_text))
    return document("gearbox-mbs Campbell diagram", *parts)


def write_campbell_report(folder, diagram=None, summary=None, config_text=None) -> Path:
    """Draw campbell.png and write report.html into the campbell folder `folder`; what is not
    given is read from it (summary.json, config.toml). Returns the report's path."""
    folder = Path(folder)
    summary = json.loads((folder / "summary.json").read_text()) if summary is None else summary
    config_text = (folder / "config.toml").read_text() if config_text is None else config_text
    diagram = diagram_from_summary(summary) if diagram is None else diagram
    png = campbell_figure(diagram, summary)
    write_atomic(folder / "campbell.png", png)
    return write_html(folder / REPORT_NAME, campbell_report_html(summary, config_text, png))


# ---------------------------------------------------------------------------------------------
# Run-up and bifurcation: their summary and the figures of the folder
# ---------------------------------------------------------------------------------------------

RUNUP_FIGURES = {
    "waterfall.png": "Spectrogram of each stage sensor against input speed with the tracked mesh orders and the "
    "natural frequencies; below, the tracked order amplitudes against speed.",
    "order_spectrum.png": "Order spectrum of the whole run-up (angle-resampled), the tracked mesh orders marked.",
    "order_map.png": "Order map: each order's level against input speed (order tracking).",
}


def _folder_figures(folder, captions, pattern=None):
    folder = Path(folder)
    names = [n for n in captions if (folder / n).is_file()]
    if pattern:
        names += sorted(p.name for p in folder.glob(pattern) if p.name not in names)
    return "".join(figure_html((folder / n).read_bytes(), captions.get(n, n), n) for n in names)


def runup_report_html(folder) -> str:
    """The run-up folder's page: the ramp, the resonances (resonances.csv), the figures."""
    folder = Path(folder)
    s = json.loads((folder / "summary.json").read_text())
    r = s.get("runup", {})
    lo, hi = r.get("input_speed_range_rpm", [np.nan, np.nan])
    parts = [
        section(
            "Run-up",
            paragraph(
                f"Converter ramp {number(r.get('converter_start_speed_rpm'), '.4g')} to "
                f"{number(r.get('converter_end_speed_rpm'), '.4g')} rpm in {number(r.get('ramp_time_s'), '.3g')} s; "
                f"input speed {number(lo, '.4g')} to {number(hi, '.4g')} rpm. Order tracking over "
                f"{number(r.get('revolutions_per_block'), 'g')} input revolution(s) per block, "
                f"{number(r.get('samples_per_revolution'), 'g')} samples per revolution."
            ),
            ident="runup",
        )
    ]
    rows = [
        [
            x["order_label"],
            x["sensor"],
            f"{x['speed_rpm']:.1f}",
            f"{x['frequency_hz']:.1f}",
            f"{x['amplitude']:.3g}",
            f"{x['prominence_db']:.1f}",
        ]
        for x in r.get("resonances", [])
    ]
    parts.append(
        section(
            "Resonances",
            paragraph("Peaks of the tracked mesh orders against speed, most prominent first (resonances.csv)."),
            table_html(
                ["order", "sensor", "speed (rpm)", "frequency (Hz)", "amplitude (m/s^2)", "prominence (dB)"],
                rows,
                "resonances",
                text_columns=(0, 1),
            ),
            ident="resonances",
        )
    )
    parts.append(section("Figures", _folder_figures(folder, RUNUP_FIGURES), ident="figures"))
    parts.append(config_section((folder / "config.toml").read_text()))
    return document(f"gearbox-mbs run-up {folder.name}", *parts)


def bifurcation_report_html(folder) -> str:
    """The bifurcation folder's page: its summary.json as a table, the figures
    (bifurcation.png and the phase portraits)."""
    folder = Path(folder)
    s = json.loads((folder / "summary.json").read_text())
    flat = []
    for key, value in s.items():
        if isinstance(value, (str, int, float, bool)) or value is None:
            flat.append([key, str(value)])
        elif isinstance(value, dict):
            flat += [[f"{key}.{k}", str(v)] for k, v in value.items() if not isinstance(v, (dict, list))]
    parts = [
        section(
            "Bifurcation",
            paragraph("summary.json of the continuation (README, `gearbox-mbs bifurcation`)."),
            table_html(["key", "value"], flat, "summary", text_columns=(0, 1)),
            ident="bifurcation",
        ),
        section(
            "Figures",
            _folder_figures(
                folder, {"bifurcation.png": "Response against the swept parameter, both branches."}, "portrait_*.png"
            ),
            ident="figures",
        ),
    ]
    config = folder / "config.toml"
    if config.is_file():
        parts.append(config_section(config.read_text()))
    return document(f"gearbox-mbs bifurcation {folder.name}", *parts)


PERIODIC_FIGURES = {
    "periodic.png": "RMS TE per stage against speed (unstable dashed, bifurcations marked), multiplier moduli.",
}


def periodic_report_html(folder) -> str:
    """The periodic folder's page: the bifurcations found, each point of the branch
    (periodic.csv: speed, stability, largest multiplier, TE RMS and dynamic factor per stage,
    separation), the figure and the config."""
    import csv

    folder = Path(folder)
    s = json.loads((folder / "summary.json").read_text())
    with open(folder / "periodic.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    stable = [r["stable"] in ("True", "true", "1") for r in rows]  # the CSV's text of a bool
    found = [
        [label, ", ".join(f"{x:.1f}" for x in s.get(key) or []) or "none"]
        for label, key in (
            ("folds", "folds_rpm"),
            ("period doublings", "period_doublings_rpm"),
            ("Neimark-Sacker", "neimark_sacker_rpm"),
            ("branch points", "branch_points_rpm"),
        )
    ]
    error = s.get("error")
    unstable = stable.count(False)
    summary = paragraph(
        f"{len(rows)} periodic orbits continued over the input speed by shooting on one revolution "
        f"of the intermediate shaft; {unstable} unstable (a Floquet multiplier outside the unit circle)."
    )
    parts = [
        section(
            "Branch",
            summary,
            warning_html(f"The branch ended early: {error}") if error else "",
            table_html(["bifurcation", "input speed (rpm)"], found, "bifurcations", text_columns=(0, 1)),
            ident="branch",
        ),
        section(
            "Points",
            paragraph("Each point of periodic.csv; K_v is the peak dynamic over the static mesh force."),
            table_html(
                [
                    "speed (rpm)",
                    "stable",
                    "max |multiplier|",
                    "stage-1 TE RMS (um)",
                    "stage-2 TE RMS (um)",
                    "stage-1 K_v",
                    "stage-2 K_v",
                    "separated fraction",
                ],
                [
                    [
                        f"{float(r['speed_rpm']):.1f}",
                        "yes" if ok else "no",
                        f"{float(r['floquet_max_modulus']):.4f}",
                        f"{1e6 * float(r['stage1_te_rms_m']):.4f}",
                        f"{1e6 * float(r['stage2_te_rms_m']):.4f}",
                        f"{float(r['stage1_dynamic_factor']):.3f}",
                        f"{float(r['stage2_dynamic_factor']):.3f}",
                        f"{float(r['separated_fraction']):.3f}",
                    ]
                    for r, ok in zip(rows, stable)
                ],
                "points",
            ),
            ident="points",
        ),
        section(
            "Figures",
            _folder_figures(folder, PERIODIC_FIGURES),
            ident="figures",
        ),
    ]
    config = folder / "config.toml"
    if config.is_file():
        parts.append(config_section(config.read_text()))
    return document(f"gearbox-mbs periodic {folder.name}", *parts)


def write_periodic_report(folder) -> Path:
    """Write report.html into the periodic folder `folder` from its files; returns its path."""
    return write_html(Path(folder) / REPORT_NAME, periodic_report_html(folder))


def write_runup_report(folder) -> Path:
    """Write report.html into the run-up folder `folder` from its files; returns its path."""
    return write_html(Path(folder) / REPORT_NAME, runup_report_html(folder))


def write_bifurcation_report(folder) -> Path:
    """Write report.html into the bifurcation folder `folder` from its files; returns its path."""
    return write_html(Path(folder) / REPORT_NAME, bifurcation_report_html(folder))
