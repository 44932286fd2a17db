"""`python -m studies.transfer_path` at tiny size (docs/checks.md, "Transfer path study"), and
its refusals of bad input."""

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from gearbox_mbs.config import load_preset_data, to_toml
from gearbox_mbs.transfer_path import change_db, is_amplitude, transfer_rows, wear_signature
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
