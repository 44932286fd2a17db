"""Run directories on disk: config.toml, result.npz, summary.json and the figures.

A run is written into a temporary sibling directory and renamed into place at the end, so an
interrupted run never leaves a directory that looks complete; an earlier run at the same place
is replaced only if this program wrote it (gearbox_mbs.output_dirs).
"""

from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path

import numpy as np

from .config import to_toml
from .output_dirs import commit_dir, make_temp_dir


def _json_default(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(type(x))


def _clean(obj):
    """NaN and inf are not JSON: write them as null."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (float, np.floating)) and not math.isfinite(float(obj)):
        return None
    return obj


def write_json(path, data):
    """Write JSON atomically (temp file, then rename)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(_clean(data), indent=2, default=_json_default) + "\n")
    os.replace(tmp, path)


def write_run_directory(out_dir, result, config_data: dict, figures=True, kind="run", flag="--out"):
    """Write a SimulationResult (complete or failed) as a run directory at `out_dir`.

    `kind` is the marker's kind ("run", or "case" inside a sweep); `flag` names the option the
    folder came from in the message of a refusal (an existing folder this program did not write
    is never replaced: ConfigError). Returns the Path written."""
    out = Path(out_dir)
    tmp = make_temp_dir(out, kind)
    try:
        (tmp / "config.toml").write_text(to_toml(config_data))
        arrays = {"t": result.t}
        arrays.update(result.signals)
        arrays.update(result.extra)  # a variant's further coordinates (rigid3d: tilts), (n, k)
        np.savez_compressed(tmp / "result.npz", **arrays)
        write_json(tmp / "summary.json", result.summary)
        if figures and len(result.t) > 16:
            from .plots import plot_spectrum, plot_time_signals

            plot_time_signals(result, tmp / "time_signals.png")
            plot_spectrum(result, tmp / "spectrum.png")
        commit_dir(tmp, out, flag, kind)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out
