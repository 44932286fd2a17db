"""`gearbox-mbs simulate` end to end (python -m gearbox_mbs in a fresh process, cwd the repo),
as README tells a new user to run it; plus the failure path in-process."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest
from cli_runner import REPO, assert_one_line_error, run_cli

from tests.solver_helpers import breaking_connector

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
DURATION = 0.1
VIBRATION = [f"gear{i}_acc_y_m_s2" for i in range(1, 5)]
OTHER = [
    "stage1_te_m",
    "stage2_te_m",
    "stage1_normal_force_n",
    "stage2_normal_force_n",
    "driver_speed_rad_s",
    "load_speed_rad_s",
    "driver_torque_nm",
    "load_torque_nm",
]


def run_simulate(*args, cwd=REPO):
    return run_cli("simulate", *args, cwd=cwd)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("simulate") / "run"
    proc = run_simulate("--duration", DURATION, "--out", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    return out, proc


@pytest.fixture(scope="module")
def summary(run_dir):
    return json.loads((run_dir[0] / "summary.json").read_text())


@pytest.mark.slow
def test_run_directory_has_the_files(run_dir):
    out, proc = run_dir
    names = {p.name for p in out.iterdir()}
    assert {"config.toml", "result.npz", "summary.json", "time_signals.png", "spectrum.png"} <= names
    for png in ("time_signals.png", "spectrum.png"):
        data = (out / png).read_bytes()
        assert data[:8] == PNG_MAGIC and len(data) > 10000
    # nothing half-written left next to it (the run is written into a temp sibling, then renamed)
    assert [p.name for p in out.parent.iterdir()] == ["run"]
    assert proc.stdout.startswith(f"{out}: lumped model, ") and " s simulated in " in proc.stdout


@pytest.mark.slow
def test_result_npz_has_time_and_every_sensor(run_dir, summary):
    sensors = summary["sensors"]
    assert sensors[:4] == VIBRATION, "vibration sensors first"
    assert set(sensors) == set(VIBRATION + OTHER)
    with np.load(run_dir[0] / "result.npz") as npz:
        assert set(npz.files) == {"t", *sensors}
        t = npz["t"]
        fs = summary["sample_rate_hz"]
        assert np.allclose(np.diff(t), 1.0 / fs, rtol=1e-6)
        assert t[-1] - t[0] == pytest.approx(DURATION, abs=1.5 / fs)
        for name in sensors:
            x = npz[name]
            assert x.shape == t.shape and np.all(np.isfinite(x)), name
        # SI units, plausible magnitudes at the seed operating point
        assert np.mean(npz["driver_speed_rad_s"]) == pytest.approx(202.0 * math.pi / 30, rel=0.01)
        assert np.mean(npz["load_torque_nm"]) == pytest.approx(95.0, rel=1e-9)
        assert 1e-7 < np.mean(npz["stage1_te_m"]) < 1e-4


@pytest.mark.slow
def test_summary_has_the_contracted_keys(summary):
    for key in (
        "sensors",
        "simulated_time_s",
        "wall_time_s",
        "speeds_rpm",
        "mesh_frequency_hz",
        "driver",
        "load",
        "losses_w",
        "energy_balance_error",
        "spectrum_peaks",
    ):
        assert key in summary, key
    for side in ("driver", "load"):
        assert set(summary[side]) >= {"torque_nm", "speed_rpm", "power_w"}
        assert all(isinstance(summary[side][k], float) for k in ("torque_nm", "speed_rpm", "power_w"))
    assert set(summary["losses_w"]) >= {"friction", "mesh_damping", "bearings"}
    # The friction law's figures per stage at the operating point (docs/model.md, flash temperature):
    # the preset runs cool, the oil's 74 deg C plus a few tens of kelvin at most.
    for stage in ("stage1", "stage2"):
        fr = summary["friction"][stage]
        assert fr["model"] == "mixed" and 0 < fr["mean_coefficient"] < 0.1
        assert 0 < fr["max_flash_temperature_c"] < 50.0
        assert fr["max_contact_temperature_c"] == pytest.approx(74.0 + fr["max_flash_temperature_c"])
    assert summary["simulated_time_s"] == pytest.approx(DURATION, abs=2e-4)
    assert summary["wall_time_s"] > 0
    assert summary["speeds_rpm"]["input"] == pytest.approx(202.0, rel=0.005)
    assert summary["mesh_frequency_hz"]["stage1"] == pytest.approx(198.6, abs=0.5)  # docs/checks.md
    assert summary["mesh_frequency_hz"]["stage2"] == pytest.approx(718.1, abs=1.0)
    assert 0 <= summary["energy_balance_error"] < 0.005
    assert summary["model"] == {"kind": "lumped", "coordinates": 18}  # the default kind
    peaks = summary["spectrum_peaks"]
    for p in peaks:
        assert {"label", "frequency_hz", "amplitude"} <= set(p)
    labels = {p["label"] for p in peaks}
    for stage, shafts in ((1, (1, 2)), (2, (2, 3))):
        for n in (1, 2, 3):
            assert f"{n}fm{stage}" in labels
            for k in shafts:
                assert f"{n}fm{stage}+fr{k}" in labels and f"{n}fm{stage}-fr{k}" in labels


@pytest.mark.slow
def test_summary_sensor_units_are_right(summary):
    units = summary["sensor_units"]
    assert units["driver_speed_rad_s"] in ("rad/s", "rad s^-1")
    assert units["driver_torque_nm"] in ("N m", "N*m", "Nm", "N·m")
    assert units["stage1_normal_force_n"] == "N"
    assert units["stage1_te_m"] == "m"


@pytest.mark.slow
def test_written_config_reproduces_the_run(run_dir, summary):
    """config.toml read back is the default preset with the run's duration, and simulating it
    again gives the same numbers."""
    from gearbox_mbs.config import load_config
    from gearbox_mbs.simulation import simulate

    cfg = load_config(run_dir[0] / "config.toml")
    expected = load_config(overrides={"solver.duration_s": DURATION})
    assert cfg == expected
    assert cfg.solver.duration_s == DURATION
    assert cfg.wear.model == "seed" and cfg.wear.severity == pytest.approx(0.05)
    assert [s.driver.teeth for s in cfg.stages] == [59, 47]
    assert [s.driven.teeth for s in cfg.stages] == [13, 58]
    assert cfg.load.torque_nm == 95.0

    again = simulate(cfg).summary
    assert again["driver"]["torque_nm"] == pytest.approx(summary["driver"]["torque_nm"], rel=1e-9)
    assert again["speeds_rpm"]["input"] == pytest.approx(summary["speeds_rpm"]["input"], rel=1e-9)
    assert again["energy_balance_error"] == pytest.approx(summary["energy_balance_error"], rel=1e-3, abs=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize(
    "args, fragment",
    [
        (("--severity", "-0.1"), "--severity"),
        (("--duration", "0"), "--duration"),
        (("--preset", "no_such_preset"), "no_such_preset"),
        (("--time-step", "1e-3"), "stability limit"),
    ],
    ids=["negative-severity", "zero-duration", "unknown-preset", "unstable-step"],
)
def test_bad_input_one_line_exit_2_nothing_written(tmp_path, args, fragment):
    out = tmp_path / "runs" / "bad"
    assert_one_line_error(run_simulate(*args, "--out", out), fragment)
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []  # not even the parent or a temp sibling


@pytest.mark.slow
def test_diverging_run_exits_1_and_keeps_the_partial_run(tmp_path, monkeypatch, capsys):
    """In-process: a mesh that fails at t ~ 0.25 s (a 2 kN m torque appears on gear 2, so the
    speeds run away). Exit code 1, one line on stderr naming the failure, the run directory
    written with summary.json status "failed"."""
    import gearbox_mbs.models.mesh_connector as mesh_connector
    from gearbox_mbs.commands import main

    monkeypatch.setattr(
        mesh_connector,
        "connector_forces",
        breaking_connector(mesh_connector.connector_forces, 202.0 * math.pi / 30 * 0.25),
    )
    out = tmp_path / "run"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        rc = main(["simulate", "--duration", "0.2", "--out", str(out), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 1
    assert "Traceback" not in err
    failed = [line for line in err.strip().splitlines() if "simulation failed" in line]
    assert len(failed) == 1, err
    assert (out / "summary.json").is_file() and (out / "result.npz").is_file()
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed"
    with np.load(out / "result.npz") as npz:
        assert len(npz["t"]) > 100 and npz["t"][-1] > 0.2


def test_summary_gives_the_face_load(summary):
    """summary.json `face_load` per stage (tests/test_face_load.py checks the figures): the preset
    is aligned and unmodified, so K_Hbeta is 1 but for the helical lines' unevenness at the face
    ends (measured 1.006 on stage 1: below 2 %), the whole face loaded, a load per slice."""
    for stage in ("stage1", "stage2"):
        fl = summary["face_load"][stage]
        assert fl["mismatch_m"] == 0.0 and fl["misalignment"]["source"] == "stage mesh_misalignment_um"
        assert 1.0 <= fl["face_load_factor"] < 1.02
        assert fl["loaded_face_fraction"] == 1.0
        assert len(fl["load_per_width_n_m"]) == len(fl["slice_positions_m"])
