"""How much each mesh line's amplitude moves with the RK4 step, against a run at a fine step.

Run from the repository root:

    PYTHONPATH=. python bench/bench_line_step_accuracy.py [--duration S] [--steps H1,H2,...] [--reference H]

The default preset (lumped) is simulated for S seconds after settling at each step H (s; "auto"
is the step rule's own choice) and at the reference step; printed per sensor and line (the mesh
harmonics and their sidebands at the intermediate- and output-shaft rates; the input-shaft
sidebands need records of 2.5 s and more) the reference amplitude (m/s^2) and each step's
relative difference from it. The step rule bounds h x omega of the stiffest mode; the small
lines (1 fm1 is 3 % of 3 fm1 on the preset) are the first to feel the step (README, "Solver").
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gearbox_mbs.config import load_config  # noqa: E402
from gearbox_mbs.simulation import simulate  # noqa: E402


def line_amplitudes(config, duration_s, time_step_s):
    """{(sensor, label): amplitude m/s^2} of the run's spectrum peaks, input-shaft sidebands left out."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = simulate(config, duration_s=duration_s, time_step_s=time_step_s)
    lines = {(p["sensor"], p["label"]): p["amplitude"] for p in r.summary["spectrum_peaks"] if "fr1" not in p["label"]}
    return r.summary["time_step_s"], lines


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=1.0)
    p.add_argument("--steps", default="auto,6.25e-6")
    p.add_argument("--reference", type=float, default=2.5e-6)
    args = p.parse_args(argv)
    config = load_config(None, None)
    steps = [None if s == "auto" else float(s) for s in args.steps.split(",")]
    _, ref = line_amplitudes(config, args.duration, args.reference)
    runs = [line_amplitudes(config, args.duration, h) for h in steps]
    print(f"reference step {args.reference:g} s; columns: step " + ", ".join(f"{h:g} s" for h, _ in runs))
    for key in sorted(ref):
        diffs = " ".join(f"{(amps[key] / ref[key] - 1) * 100:+7.2f} %" for _, amps in runs)
        print(f"{key[0]:18s} {key[1]:10s} {ref[key]:10.4g} m/s^2  {diffs}")


if __name__ == "__main__":
    main()
