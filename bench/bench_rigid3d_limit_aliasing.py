"""Why the rigid3d shaft-body limit's 1fm1 line was 6.8 % off lumped: aliasing of the output.

    PYTHONPATH=. python bench/bench_rigid3d_limit_aliasing.py [sample_rate_hz ...]

The limit configuration of tests/test_rigid3d_shafts.py (`_limit_overrides`: massless shafts,
the intermediate shaft's gears on their own seats 2.08 m apart, stiff axial bearings and tilts),
both kinds at 2.5e-6 s, 0.2 s after 0.05 s, at each output rate (default 10, 25 and 400 kHz;
the states are stored at 4x that). Prints per rate and kind the folded modes of summary.json,
the summary's 1fm1 peak, and gear2's acceleration lines at fm1 and fm1 + fr2 (Hann-window DFT
at the exact frequency, m/s^2); at an output rate above twice 40.21 kHz also the line there,
near the rigid3d-only tilt modes (42.03, 42.05 kHz), which folds to fm1 + fr2 when stored at
40 kHz.
"""

import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))  # the limit configuration is the test's, in one place

import numpy as np  # noqa: E402
from test_rigid3d_shafts import _limit_overrides  # noqa: E402

from gearbox_mbs.config import load_config  # noqa: E402
from gearbox_mbs.plant import gearbox_plant  # noqa: E402
from gearbox_mbs.simulation import simulate  # noqa: E402

FOLDED_LINE_HZ = 40214.0  # measured peak of rigid3d's gear2 acceleration stored at 1.6 MHz
rates = [float(a) for a in sys.argv[1:]] or [10000.0, 25000.0, 400000.0]


def line(x, t, f0):
    """Amplitude (units of x) of the line at f0 Hz: Hann-window DFT at that frequency."""
    x = x - np.mean(x)
    w = np.hanning(len(x))
    return abs(2.0 * np.sum(x * w * np.exp(-2j * np.pi * f0 * t)) / np.sum(w))


base = gearbox_plant(load_config())
fm1 = base.mesh_frequencies_hz.stage1_hz
fr2 = fm1 / base.meshes[0].stage_mesh.stage.driven.teeth
print(f"fm1 {fm1:.2f} Hz, fm1 + fr2 {fm1 + fr2:.2f} Hz")
for rate in rates:
    for kind in ("lumped", "rigid3d"):
        over = {**_limit_overrides(base, kind), "solver.sample_rate_hz": rate}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            run = simulate(load_config(overrides=over), duration_s=0.2, time_step_s=2.5e-6)
        a, t = run.signals["gear2_acc_y_m_s2"], run.t
        peak = next(p["amplitude"] for p in run.summary["spectrum_peaks"] if p["label"] == "1fm1")
        folded = [round(m["mode_hz"]) for m in run.summary["aliasing"]["folded_modes"]]
        text = (
            f"{rate:8.0f} Hz {kind:8s} folded {folded}  1fm1 peak {peak:.4e}  "
            f"fm1 {line(a, t, fm1):.4e}  fm1+fr2 {line(a, t, fm1 + fr2):.4e}"
        )
        if 0.5 * rate > FOLDED_LINE_HZ:
            text += f"  {FOLDED_LINE_HZ:.0f} Hz {line(a, t, FOLDED_LINE_HZ):.4e}"
        print(text, flush=True)
