"""Cost of the time-varying input drives against the induction machine at a fixed speed, on
the same run.

    PYTHONPATH=. taskset -c 0 python bench/bench_input_drive.py [DURATION_S] [REPEATS]

Default preset, 0.2 s after 0.02 s settling (default), three variants interleaved in one
process, the fastest solve of each over the repeats: the constant machine (symbolic Kloss
curve in C++), a converter "ramp" from the synchronous speed to itself (the same torque,
the ramp in the symbolic expression), and a wind-torque series against the proportional load
(a Python spring function reading the series). Prints the
wall times and the ratios to the constant machine; it asserts nothing.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gearbox_mbs.config import load_config
from gearbox_mbs.simulation import simulate

VARIANTS = {
    "constant (symbolic Kloss)": {},
    "speed_ramp 205 -> 205 rpm (symbolic ramp)": {
        "operating.mode": "speed_ramp",
        "operating.start_speed_rpm": 205.0,
        "operating.end_speed_rpm": 205.0,
    },
    "wind, Kaimal series (Python torque)": {
        "operating.mode": "wind",
        "operating.mean_torque_nm": 349.4,
        "load.model": "proportional",
        "load.reference_speed_rpm": 743.0,
    },
}


def main(duration=0.2, repeats=3):
    best = {}
    for _ in range(repeats):
        for name, over in VARIANTS.items():
            config = load_config(None, None, {"solver.duration_s": duration, "solver.settle_time_s": 0.02, **over})
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                wall = simulate(config).summary["wall_time_s"]
            best[name] = min(best.get(name, wall), wall)
    base = best["constant (symbolic Kloss)"]
    for name, wall in best.items():
        print(f"{name:45s} {wall:7.3f} s  ratio {wall / base:.3f}")


if __name__ == "__main__":
    args = [float(a) for a in sys.argv[1:]]
    main(args[0] if args else 0.2, int(args[1]) if len(args) > 1 else 3)
