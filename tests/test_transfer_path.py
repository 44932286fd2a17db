"""`python -m studies.transfer_path` at tiny size (docs/checks.md, "Transfer path study"), and
its refusals of bad input."""

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from gearbox_mbs import analysis
from gearbox_mbs.config import load_preset_data, to_toml
from gearbox_mbs.housing.frf import seat_force_name
from gearbox_mbs.simulation import simulate
from gearbox_mbs.transfer_path import (
    MIN_CARRIER_OVER_FLOOR_DB,
    change_db,
    is_amplitude,
    line_phasors,
    path_contributions,
    ser_gate,
    transfer_rows,
    wear_signature,
)
from studies import transfer_path


def _files(root):
    return sorted(str(p.relative_to(root)) for p in Path(root).rglob("*"))


def _tiny_config(tmp_path):
    data = load_preset_data("wind_turbine_rig")
    data["housing"] = {"element_size_mm": 40.0, "modes": 8}
    data["solver"]["settle_time_s"] = 0.005
    path = tmp_path / "tiny.toml"
    path.write_text(to_toml(data))
    return path


def test_transfer_rows_compare_housing_with_gear_centre():
    signatures = {
        ("m", "gear_centre", 0.0): {"2fm1": 1.0, "kurtosis": 3.0},
        ("m", "gear_centre", 0.2): {"2fm1": 2.0, "kurtosis": 3.0},
        ("m", "housing", 0.0): {"2fm1": 0.1, "kurtosis": 3.0},
        ("m", "housing", 0.2): {"2fm1": 0.1, "kurtosis": 6.0},
        ("lumped", "gear_centre", 0.0): {"2fm1": 1.0, "kurtosis": 3.0},
        ("lumped", "gear_centre", 0.2): {"2fm1": 10.0, "kurtosis": 3.0},
    }
    rows = {(r["model"], r["severity"], r["feature"]): r for r in transfer_rows(signatures)}
    worn = rows[("m", 0.2, "2fm1")]
    assert worn["gear_centre_change_db"] == pytest.approx(20 * math.log10(2))
    assert worn["housing_change_db"] == pytest.approx(0.0)
    assert worn["survival_db"] == pytest.approx(-20 * math.log10(2))  # the path masks the rise
    assert rows[("m", 0.0, "2fm1")]["transfer_db"] == pytest.approx(-20.0)
    assert math.isnan(rows[("m", 0.2, "kurtosis")]["transfer_db"])  # a ratio, not an amplitude
    assert rows[("m", 0.2, "kurtosis")]["survival_db"] == pytest.approx(20 * math.log10(2))
    assert math.isnan(rows[("lumped", 0.2, "2fm1")]["housing"])
    assert rows[("lumped", 0.2, "2fm1")]["gear_centre_change_db"] == pytest.approx(20.0)
    assert is_amplitude("3fm1-fr2") and is_amplitude("rms") and not is_amplitude("fm0")
    assert math.isnan(change_db(0.0, 1.0))


@pytest.mark.slow
def test_study_at_tiny_size_writes_table_figure_and_report(tmp_path):
    out = tmp_path / "tp"
    argv = [str(_tiny_config(tmp_path)), "--severities", "0,0.2", "--duration", "0.008"]
    code = transfer_path.main([*argv, "--sample-rate", "4000", "--out", str(out), "--quiet"])
    assert code == 0
    assert {"transfer_path.csv", "transfer_path.png", "TRANSFER_PATH.md"} <= set(_files(out))
    rows = list(csv.DictReader((out / "transfer_path.csv").open()))
    housed = [r for r in rows if r["model"] == "rigid3d"]
    lumped = [r for r in rows if r["model"] == "lumped"]
    assert housed and lumped
    assert all(r["housing"] == "nan" for r in lumped)
    harmonics = [r for r in housed if r["feature"] in ("1fm1", "2fm1", "3fm1")]
    assert all(float(r["housing"]) > 0 and float(r["gear_centre"]) > 0 for r in harmonics)
    # The housing record is its own signal, not the gear centre's under another name.
    assert any(abs(float(r["transfer_db"])) > 1.0 for r in harmonics)
    report = (out / "TRANSFER_PATH.md").read_text()
    assert "housing_intermediate_front_acc_z_m_s2" in report and "gear2_acc_y_m_s2" in report
    new = {"transfer_lines.csv", "transfer_paths.csv", "transfer_path.json", "transfer_frf.png"}
    assert new <= set(_files(out))
    # 8 ms records: SER is refused everywhere, with the reason written out.
    gate = json.loads((out / "transfer_path.json").read_text())["ser_gate"]
    assert gate and all(g["ser"] is None and "shorter than 1.2 s" in g["reason"] for g in gate)
    lines = list(csv.DictReader((out / "transfer_lines.csv").open()))
    assert {r["model"] for r in lines} == {"rigid3d"} and {r["severity"] for r in lines} == {"0", "0.2"}


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["--severities", "0.1,0.2"], "--severities"),
        (["--severities", "0,2"], "--severities"),
        (["--models", "lumped,spring"], "--models"),
        (["--preset", "nope"], "--preset"),
        (["--duration", "-1"], "--duration"),
    ],
)
def test_bad_input_is_refused_and_nothing_written(tmp_path, monkeypatch, capsys, argv, fragment):
    monkeypatch.chdir(tmp_path)
    code = transfer_path.main([*argv, "--out", "tp", "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and fragment in err[0], err
    assert _files(tmp_path) == []


def test_wear_signature_reads_accepted_sidebands_only():
    # 1 s at 4 kHz: a 200 Hz carrier (1 m/s^2) with a 0.1 m/s^2 line at 200 + 15 Hz over weak
    # white noise. The 15 Hz shaft's upper sideband is read (within 2 %: Hann interpolation of
    # a line on a bin), its lower one is absent (nan), and a 3 Hz shaft (3 bins) is unresolved.
    fs, fm = 4000.0, 200.0
    t = np.arange(int(fs)) / fs
    rng = np.random.default_rng(1)
    x = np.sin(2 * np.pi * fm * t) + 0.1 * np.sin(2 * np.pi * (fm + 15.0) * t) + 1e-4 * rng.standard_normal(len(t))
    features = wear_signature(x, fs, fm, {1: 3.0, 2: 15.0}, harmonics=1)
    assert features["1fm1"] == pytest.approx(1.0, rel=0.02)
    assert features["1fm1+fr2"] == pytest.approx(0.1, rel=0.02)
    assert math.isnan(features["1fm1-fr2"])
    assert math.isnan(features["1fm1+fr1"]) and math.isnan(features["1fm1-fr1"])
    assert features["rms"] == pytest.approx(np.sqrt(0.5 * (1 + 0.01)), rel=1e-3)


def test_case_config_puts_both_3d_kinds_on_the_housing(tmp_path):
    # The lumped model has no bearing seats; rigid3d and flexible carry the housing.
    from gearbox_mbs.config import load_config

    config = load_config(_tiny_config(tmp_path))
    cases = {model: transfer_path.case_config(config, model) for model in ("lumped", "rigid3d", "flexible")}
    assert {m: (c.model.kind, c.housing.enabled) for m, c in cases.items()} == {
        "lumped": ("lumped", False),
        "rigid3d": ("rigid3d", True),
        "flexible": ("flexible", True),
    }


def test_ser_gate_refuses_a_half_second_record_and_says_why():
    # The same carrier and sideband at 0.5 s and 1.2 s: the short record's 2 Hz bins cannot
    # hold 3.33 Hz sidebands apart from the carrier's skirt. Lines on the 1.2 s record's bins
    # (200 Hz, 3.333 Hz = 4 bins, 15 Hz = 18 bins) over 1e-7 of noise, so that SER's 24 readings
    # see no skirt: SER is the one sideband's 0.05 over the unit carrier (1e-3: the noise).
    fs, fm, fr = 4000.0, 200.0, 10.0 / 3.0
    rng = np.random.default_rng(2)
    verdicts = {}
    for seconds in (0.5, 1.2):
        t = np.arange(int(seconds * fs)) / fs
        x = np.sin(2 * np.pi * fm * t) + 0.05 * np.sin(2 * np.pi * (fm + fr) * t) + 1e-7 * rng.standard_normal(len(t))
        freqs, amp = analysis.amplitude_spectrum(x, fs)
        verdicts[seconds] = ser_gate(freqs, amp, len(x) / fs, fm, [fr, 15.0])
    short, long = verdicts[0.5], verdicts[1.2]
    assert not short["computed"] and math.isnan(short["ser"])
    assert "shorter than 1.2 s" in short["reason"] and "3.33 Hz" in short["reason"]
    assert long["computed"] and long["reason"] == ""
    assert long["ser"] == pytest.approx(0.05, rel=1e-3)


def test_ser_gate_refuses_a_carrier_in_the_noise():
    # A carrier 20 dB over white noise: the 24 sideband readings would be the noise's.
    fs, fm = 4000.0, 198.6
    t = np.arange(int(1.5 * fs)) / fs
    rng = np.random.default_rng(3)
    x = 0.05 * np.sin(2 * np.pi * fm * t) + 0.1 * rng.standard_normal(len(t))
    freqs, amp = analysis.amplitude_spectrum(x, fs)
    verdict = ser_gate(freqs, amp, 1.5, fm, [3.37, 15.3])
    assert not verdict["computed"] and "dB over the floor" in verdict["reason"]
    assert verdict["carrier_over_floor_db"] < MIN_CARRIER_OVER_FLOOR_DB
    assert verdict["floor_ser"] > 0.1  # what SER would have read off the noise alone


def test_line_phasors_read_amplitude_and_phase_off_bin():
    # Two lines off the bins (0.37 and 0.8 bin), 8 bins apart: the windowed transform at each
    # line's own frequency returns A e^{i phi} within the other line's Hann leakage (-58 dB at 8
    # bins, so 2e-3 of it), no scalloping.
    fs, n = 2000.0, 2000
    t = np.arange(n) / fs
    x = 2.0 * np.cos(2 * np.pi * 100.37 * t + 0.4) + 0.5 * np.cos(2 * np.pi * 108.8 * t - 1.0) + 3.0
    got = line_phasors(x, fs, [100.37, 108.8])
    assert got == pytest.approx([2.0 * np.exp(0.4j), 0.5 * np.exp(-1.0j)], abs=2e-3)


def test_path_contributions_share_and_synthesis():
    # Two paths, one cancelling part of the other: shares 1.5 and -0.5 sum to 1.
    frf = np.array([[2.0 + 0j, 1.0j]])
    forces = np.array([[1.5, 1.0j]])  # contributions 3 and -1
    c = path_contributions(frf, forces, np.array([2.0 + 0j]))
    assert c["synthesised"] == pytest.approx([2.0])
    assert c["share"][0] == pytest.approx([1.5, -0.5])
    assert c["synthesis_error"] == pytest.approx([0.0])


@pytest.mark.slow
def test_housing_line_equals_seat_forces_times_frf(tmp_path):
    # The housing is linear and driven by the seats' bearing forces alone, so each line of the
    # accelerometer is the sum over the 18 seat force components of H(f) F(f). 0.1 s at 4 kHz
    # on the coarse housing (8 modes). Measured: 1.4 % at 2fm1, 0.4 % at 3fm1, 0.08 % at fm2
    # (tolerance 4 %: the sidebands 15 Hz away share the 20 Hz Hann main lobe and H varies
    # over it). 1fm1 is left out: at this output rate its measured line (1.6e-3 m/s^2) is
    # 2.5 times what H F gives, content near the stored 16 kHz rate folded onto it (at a 12 kHz
    # output the two agree within 1.2 %; docs/checks.md, "Transfer paths of the housing").
    from gearbox_mbs.config import parse_config

    data = load_preset_data("wind_turbine_rig")
    data["housing"] = {"enabled": True, "element_size_mm": 40.0, "modes": 8}
    data["model"] = {"kind": "rigid3d"}
    data["solver"]["settle_time_s"] = 0.005
    config = parse_config(data)
    result = simulate(config, duration_s=0.1, sample_rate_hz=4000.0)
    s = result.summary
    assert {seat_force_name(seat, a) for seat in ("input_front", "output_rear") for a in "xyz"} <= set(s["sensors"])
    assert s["sensor_units"][seat_force_name("input_front", "y")] == "N"
    lines, paths = transfer_path.line_paths(result)
    by_line = {r["line"]: r for r in lines}
    for label in ("2fm1", "3fm1", "1fm2"):
        assert by_line[label]["synthesis_error"] < 0.04, by_line[label]
    assert len(paths) == 18 * len(lines)
    shares = [sum(p["share"] for p in paths if p["line"] == "2fm1")]
    assert shares == pytest.approx([1.0])
