"""The stored states' aliasing: which modes fold into the output band (simulation.folded_modes,
alias_check), checked against the decimation the runs use (analysis.anti_alias_decimate)."""

import warnings

import numpy as np
import pytest

from gearbox_mbs import analysis, simulation
from gearbox_mbs.errors import AliasWarning

M = simulation.OVERSAMPLING


def _line_amplitude(x, fs, f):
    """Amplitude of the line at f (Hz) of record x sampled at fs (Hz), Hann-windowed."""
    w = np.hanning(len(x))
    spec = np.abs(np.fft.rfft(x * w)) * 2 / w.sum()
    freqs = np.fft.rfftfreq(len(x), 1 / fs)
    return spec[np.argmin(abs(freqs - f))]


@pytest.mark.parametrize("mode_hz, folds", [(3.7 * 1000.0, True), (3.3 * 1000.0, False), (1.9 * 1000.0, False)])
def test_a_sampled_mode_shows_in_the_decimated_output_where_folded_modes_says(mode_hz, folds):
    # fs = 1 kHz: states at 4 kHz. A 3.7 kHz sine sampled at 4 kHz is a 300 Hz sine, inside the
    # 500 Hz band; 3.3 kHz is at 700 Hz and the decimation filter removes it; 1.9 kHz is below the
    # stored Nyquist frequency and the filter removes it as itself.
    fs = 1000.0
    t = np.arange(int(4 * M * fs)) / (M * fs)
    out = analysis.anti_alias_decimate(np.sin(2 * np.pi * mode_hz * t), M)
    listed = simulation.folded_modes([mode_hz], fs)
    assert bool(listed) == folds
    if folds:
        ((f, alias),) = listed
        assert alias == pytest.approx(M * fs - mode_hz)
        # The alias passes the decimation whole (the filter is flat in the band: 1 % is its ripple
        # and the window's scalloping at an exact bin)
        assert _line_amplitude(out, fs, alias) == pytest.approx(1.0, rel=0.01)
    else:
        # ... and what does not fold into the band is gone (the filter's stop band, < 1e-3)
        assert np.max(np.abs(out[len(out) // 4 : -len(out) // 4])) < 1e-3


def test_alias_check_warns_and_its_clear_rate_folds_nothing():
    # The housed rigid3d preset's highest modes (Hz, measured on its build) at a 4 kHz output.
    modes = [1013.0, 15266.0, 15701.0, 20723.0, 21224.0, 21872.0, 22094.0, 25111.0, 25400.0]
    with pytest.warns(AliasWarning, match=r"16000 Hz: 2 mode\(s\) fold .*--sample-rate 4500"):
        check = simulation.alias_check(modes, 4000.0)
    assert [m["mode_hz"] for m in check["folded_modes"]] == [15266.0, 15701.0]
    assert check["clear_sample_rate_hz"] == 4500.0
    assert not simulation.folded_modes(modes, check["clear_sample_rate_hz"])
    # Every rate on the grid below the clear one folds something: it is the lowest.
    assert all(simulation.folded_modes(modes, r) for r in np.arange(4000.0, 4500.0, 100.0))
    # A higher rate is not always clear: at 5 kHz (states at 20 kHz) the modes of 20.7-22.1 kHz
    # fold to 0.7-2.1 kHz, inside the 2.5 kHz band.
    assert [m for m, _ in simulation.folded_modes(modes, 5000.0)] == [20723.0, 21224.0, 21872.0, 22094.0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        quiet = simulation.alias_check(modes, 10000.0)  # the default rate: nothing folds
    assert quiet["folded_modes"] == [] and quiet["clear_sample_rate_hz"] == 10000.0
