"""Run directories on disk: config.toml, result.npz, summary.json and the figures.

A run is written into a temporary sibling directory and renamed into place at the end, so an
interrupted run never leaves a directory that looks complete.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from .config import to_toml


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


def write_run_directory(out_dir, result, config_data: dict, figures=True):
    """Write a SimulationResult (complete or failed) as a run directory at `out_dir`."""
    out = Path(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    tmp.chmod(0o755)
    try:
        (tmp / "config.toml").write_text(to_toml(config_data))
        arrays = {"t": result.t}
        arrays.update(result.signals)
        np.savez_compressed(tmp / "result.npz", **arrays)
        write_json(tmp / "summary.json", result.summary)
        if figures and len(result.t) > 16:
            from .plots import plot_spectrum, plot_time_signals
            plot_time_signals(result, tmp / "time_signals.png")
            plot_spectrum(result, tmp / "spectrum.png")
        if out.exists():
            shutil.rmtree(out)
        os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out
