"""Bifurcation by quasi-static continuation (gearbox_mbs.jobs.bifurcation): the continuation itself,
the softening jump of a gear pair that loses contact, resume, determinism and failed steps
(docs/checks.md, "Bifurcation diagrams"; docs/model.md, "Bifurcation diagrams")."""

import json
import math

import numpy as np
import pytest

from gearbox_mbs import commands, simulation
from gearbox_mbs.config import load_config
from gearbox_mbs.errors import ConfigError, SimulationFailed
from gearbox_mbs.jobs import bifurcation
from gearbox_mbs.models.reference import ReferenceModel
from gearbox_mbs.plant import gearbox_plant
from studies.bifurcation_jump import SCALED

# SCALED, a stage-1-dominated gearbox (docs/checks.md, "Bifurcation diagrams"): the preset with
# a spur first stage (stiffness ripple 56 % of the mean, the strong parametric excitation of a
# spur pair), a 10 kg, 0.01 kg m^2 stage-1 pinion (its mesh mode, 91 % of whose strain energy is
# in mesh 1, falls from 9.4 kHz to 2.91 kHz, where 40 mesh periods take 14 ms), light load
# (20 N m at the output, 21 % of the preset's), mesh damping ratio 0.02, no friction, no wear,
# 40 kHz output (13 samples per mesh period at the resonance).


def _files(folder):
    return sorted(p.name for p in folder.iterdir())


@pytest.mark.slow
def test_a_run_continued_from_a_final_state_is_the_uninterrupted_run():
    # A (0.01 s settle, 0.02 s), then B started from A's last state (0.01 s settle, 0.01 s
    # record) against one run C of 0.05 s: B's record is C's last 0.01 s. Only rounding may
    # differ (measured 3.5e-12 of the TE's peak-to-peak); 1e-9 allows for other BLAS builds.
    over = {"solver.settle_time_s": 0.01, "wear.model": "none"}
    a = simulation.simulate(load_config(None, None, {**over, "solver.duration_s": 0.02}))
    b = simulation.simulate(
        load_config(None, None, {**over, "solver.duration_s": 0.01}), initial_state=(a.q[-1], a.v[-1])
    )
    c = simulation.simulate(load_config(None, None, {**over, "solver.duration_s": 0.04}))
    te_b = b.signals["stage1_te_m"]
    te_c = np.interp(b.t + a.t[-1], c.t, c.signals["stage1_te_m"])
    assert np.max(np.abs(te_b - te_c)) < 1e-9 * np.ptp(c.signals["stage1_te_m"])


@pytest.mark.slow
def test_synchronous_speed_gives_the_requested_input_speed():
    # The plant's lossless operating point at the computed synchronous speed runs the input at
    # the requested speed (the Kloss slip depends on the torque alone), to rounding.
    base = load_config(None, None, {"bifurcation.parameter": "speed"})
    for rpm in (150.0, 1234.5):
        plant = gearbox_plant(bifurcation.step_config(base, rpm * bifurcation.RPM))
        assert plant.speeds_rad_s[16] / bifurcation.RPM == pytest.approx(rpm, rel=1e-9)


def _scaled_run(tmp_path, name, extra, **kw):
    over = {**SCALED, **extra}
    return bifurcation.run_bifurcation(overrides=over, out=tmp_path / name, progress=False, **kw)


SHORT = {
    "bifurcation.from_rpm": 2200.0,
    "bifurcation.to_rpm": 2600.0,
    "bifurcation.steps": 3,
    "bifurcation.direction": "up",
    "bifurcation.settle_mesh_periods": 20,
    "bifurcation.settle_time_constants": 0.0,  # short tests: mesh periods only
    "bifurcation.record_mesh_periods": 32,
    "bifurcation.max_period": 1,
}


@pytest.mark.slow
def test_a_torque_sweep_sets_the_load_torque_of_each_step(tmp_path):
    # A constant load is the configured torque exactly, whatever the vibration.
    summary = _scaled_run(
        tmp_path,
        "t",
        {
            **{k: v for k, v in SHORT.items() if not k.endswith("_rpm")},
            "bifurcation.parameter": "torque",
            "driver.synchronous_speed_rpm": 2400.0,  # 2.3 kHz mesh: a short step (the preset's 198 Hz is 12x longer)
        },
    )
    assert summary["unit"] == "N m"
    rows = (tmp_path / "t" / "bifurcation_steps.csv").read_text().splitlines()[1:]
    torques = [(float(r.split(",")[0]), float(r.split(",")[5])) for r in rows]
    assert [t for t, _ in torques] == [5.0, 5.0, 17.5, 17.5, 30.0, 30.0]  # 0.25..1.5 x 20 N m, per stage
    assert all(measured == pytest.approx(value, rel=1e-9) for value, measured in torques)


@pytest.mark.slow
def test_same_settings_same_result_and_resume_continues_from_the_records(tmp_path):
    first = _scaled_run(tmp_path, "a", SHORT)
    second = _scaled_run(tmp_path, "b", SHORT)
    table = (tmp_path / "a" / "bifurcation.csv").read_text()
    assert table == (tmp_path / "b" / "bifurcation.csv").read_text()
    assert first["branches"] == second["branches"]
    # A killed run: the last step's record missing. --resume runs that step again from the
    # stored state of the one before, and the table is the same as the uninterrupted one's.
    (tmp_path / "b" / "step_up_0002.npz").unlink()
    resumed = _scaled_run(tmp_path, "b", SHORT, resume=True)
    assert (tmp_path / "b" / "bifurcation.csv").read_text() == table
    assert resumed["branches"] == first["branches"]
    assert len(table.splitlines()) > 1 + 3 * 2 * 30  # header + 3 steps x 2 stages x >= 30 points
    with pytest.raises(ConfigError, match="bifurcation.steps = 3, this run asks 4"):
        _scaled_run(tmp_path, "b", {**SHORT, "bifurcation.steps": 4}, resume=True)


@pytest.mark.slow
def test_a_diverged_step_is_a_failed_row_and_its_branch_goes_on(tmp_path, monkeypatch):
    # A divergence is forced at the top speed: the first step of the down branch, the last of
    # the up branch. The workers are forked, so they see the patched simulate. The down
    # branch goes on from the static state of its next step.
    real = simulation.simulate
    top = bifurcation.synchronous_speed_for(load_config(None, None, SCALED), 2600.0 * bifurcation.RPM)

    def diverging(config, **kw):
        if math.isclose(config.driver.synchronous_speed_rad_s, top, rel_tol=1e-9):
            raise SimulationFailed("the solution became NaN or infinite (forced)")
        return real(config, **kw)

    monkeypatch.setattr(simulation, "simulate", diverging)
    summary = _scaled_run(tmp_path, "f", {**SHORT, "bifurcation.direction": "both"})
    up, down = summary["branches"]["up"], summary["branches"]["down"]
    assert up["status"] == ["ok", "ok", "failed"]
    assert down["status"] == ["failed", "ok", "ok"]
    assert down["from_static"] == [True, True, False]
    assert "forced" in down["errors"][0]
    names = _files(tmp_path / "f")
    assert {"step_down_0000.npz", "step_down_0001.npz", "step_down_0002.npz"} <= set(names)
    steps = (tmp_path / "f" / "bifurcation_steps.csv").read_text()
    assert steps.count(",failed,") == 2 * 2  # two failed steps, a row per stage


@pytest.mark.slow
def test_command_writes_the_tables_figures_and_prints_the_summary(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    cfg = _scaled_toml(tmp_path)
    argv = ["bifurcation", str(cfg), "--from", "2200", "--to", "2600", "--steps", "2", "--settle-periods", "10"]
    argv += ["--settle-time-constants", "0"]
    argv += ["--record-periods", "32", "--portraits", "2400", "--out", "out", "--json", "--quiet"]
    assert commands.main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["branches"]["up"]["parameter_values"] == [2200.0, 2600.0]
    assert summary["branches"]["down"]["parameter_values"] == [2600.0, 2200.0]
    assert set(summary["branches"]["up"]) >= {"period", "distinct_points", "jumps", "te_rms_m", "separated_fraction"}
    # Each step's energy balance (driver = load + losses + stored change) within the 0.5 % the
    # issue asks of a run (docs/checks.md, "Bifurcation diagrams"), continued state or not.
    assert all(0 <= e < 5e-3 for b in summary["branches"].values() for e in b["energy_balance_error"])
    # The stage-1 mesh mode of SCALED (see above): 2.91 kHz, 91 % of its strain energy in mesh 1
    # (2.97 kHz with the shafts split half and half; the lever rule makes gear 1 heavier).
    mode = summary["mesh_modes"]["stage1"]
    assert mode["frequency_hz"] == pytest.approx(2907.6, rel=0.01) and mode["strain_energy_share"] > 0.85
    assert mode["input_speed_rpm"] == pytest.approx(mode["frequency_hz"] * 60 / 59, rel=1e-9)
    assert _files(tmp_path / "out") == sorted(
        [".gearbox-mbs-run", "config.toml", "bifurcation.csv", "bifurcation.png", "bifurcation_manifest.json"]
        + ["bifurcation_steps.csv", "portrait_2400.png", "report.html", "summary.json"]
        + [f"step_{b}_000{i}.npz" for b in ("up", "down") for i in (0, 1)]
    )
    header = (tmp_path / "out" / "bifurcation.csv").read_text().splitlines()[0]
    assert header == "parameter_value,branch,step,stage,sample,time_s,te_m,te_rate_m_s"
    page = (tmp_path / "out" / "report.html").read_text()
    assert page.count("<img ") == 2 and '<nav class="toc">' in page


@pytest.mark.slow
def test_light_load_mesh_resonance_jumps_up_and_down_at_different_speeds(tmp_path):
    # Kahraman & Singh 1990 (J. Sound Vib. 142(1)): a gear pair that loses contact near its mesh
    # resonance is a softening oscillator: the response bends to lower speeds, and a slow sweep
    # up stays on the low (in-contact) branch and jumps up, a sweep down stays on the high
    # (separating) branch and jumps down at a lower speed; between the jumps the two differ,
    # outside they agree. Here: SCALED, 1600..3000 rpm in 100 rpm steps (mesh frequency 1573 to
    # 2950 Hz, the linear resonance of the mesh mode at 2908 Hz = 2957 rpm), 100 mesh periods
    # settled per step (5 decay times of the mode at zeta = 0.02), 40 recorded. (With the shafts
    # split half and half the loop closed at 2000-2100 rpm; the lever rule's heavier input gear
    # carries the separating branch down to 1700 rpm.) Mesh periods only, no decay times of the
    # drive-train mode (12 1/s, whose default 6 decay times were 0.5 s a step, 90 % of the simulated time):
    # a step starts from the last one's state shifted to its speed (continued_state), so no
    # speed transient excites that mode. Measured against the default settling: every step's
    # RMS TE within 0.15 % but the down branch's first step past its jump (2100 rpm, still
    # leaving the separating branch, 48 % above, a second smaller down jump; inside the 150 rpm
    # left out below), the same up jump from 2400 and down jump from 2200 rpm, the same
    # 2200-2400 rpm where the branches differ.
    summary = _scaled_run(
        tmp_path,
        "k",
        {
            "bifurcation.from_rpm": 1600.0,
            "bifurcation.to_rpm": 3000.0,
            "bifurcation.steps": 15,
            "bifurcation.settle_mesh_periods": 100,
            "bifurcation.settle_time_constants": 0.0,
            "bifurcation.record_mesh_periods": 40,
        },
    )
    up, down = summary["branches"]["up"], summary["branches"]["down"]
    assert up["status"] == down["status"] == ["ok"] * 15
    rms_up = dict(zip(up["parameter_values"], up["te_rms_m"]))
    rms_down = dict(zip(down["parameter_values"], down["te_rms_m"]))
    sep_down = dict(zip(down["parameter_values"], down["separated_fraction"]))
    # Separation: the high branch is out of contact a large part of each mesh period (measured
    # 0.4-0.7); the low branch at 1600 rpm stays in contact.
    assert max(sep_down.values()) > 0.3
    assert sep_down[1600.0] == 0.0
    # Jumps: up jumps up, down jumps down, at a lower speed (the hysteresis loop of softening).
    up_jumps = [j for j in up["jumps"] if j["te_rms_after_m"] > j["te_rms_before_m"]]
    down_jumps = [j for j in down["jumps"] if j["te_rms_after_m"] < j["te_rms_before_m"]]
    assert up_jumps and down_jumps
    assert min(j["from"] for j in up_jumps) > max(j["from"] for j in down_jumps)
    # The branches differ (by the jump ratio 1.5) over an interval of at least 200 rpm (measured
    # 2300-2500 rpm; 300 rpm or more before issue 19's stiffer spur mesh and rescaled pinion) ...
    differ = summary["branches_differ_at"]
    assert len(differ) >= 3 and max(differ) - min(differ) >= 200.0
    # ... and agree away from it, within 3 % (unsettled remainder: 5 decay times, e^-5 < 1 %).
    outside = [v for v in rms_up if v < min(differ) - 150.0 or v > max(differ) + 150.0]
    assert len(outside) >= 4
    for v in outside:
        assert rms_down[v] == pytest.approx(rms_up[v], rel=0.03), v
    # Softening: the largest response lies more than 10 % below the linear resonance speed of
    # the mode with most of its strain energy in mesh 1.
    plant = gearbox_plant(load_config(None, None, SCALED))
    ref = ReferenceModel(plant)
    freqs, shapes = ref.linear_modes("mean")
    g = ref.te_gradient(0)
    mesh_share = (g @ shapes) ** 2 * plant.meshes[0].stage_mesh.table.mean_stiffness_n_m / freqs**2
    f_mode = freqs[int(np.argmax(mesh_share))]
    linear_rpm = f_mode * 60.0 / plant.meshes[0].stage_mesh.stage.driver.teeth
    peak_rpm = max(rms_down, key=rms_down.get)
    assert peak_rpm < 0.9 * linear_rpm
    # Away from the folds the response repeats every intermediate-shaft revolution (period 1).
    assert up["period"][0] == down["period"][0] == 1


def _scaled_toml(folder):
    from gearbox_mbs.config import load_preset_data, set_dotted, to_toml

    data = load_preset_data("wind_turbine_rig")
    for key, value in SCALED.items():
        set_dotted(data, key, value)
    path = folder / "scaled.toml"
    path.write_text(to_toml(data))
    return path


@pytest.mark.slow
def test_a_killed_run_leaves_whole_records_and_resume_finishes_it(tmp_path):
    # SIGTERM after the second of six steps: exit 143, the records written are whole, nothing
    # else; --resume finishes the chain and its table is that of an uninterrupted run.
    import signal
    import subprocess
    import sys

    from tests.cli_runner import REPO

    cfg = _scaled_toml(tmp_path)
    args = ["bifurcation", str(cfg), "--from", "2200", "--to", "2700", "--steps", "6", "--direction", "up"]
    args += ["--settle-periods", "20", "--settle-time-constants", "0", "--record-periods", "32"]
    env = {"PYTHONPATH": str(REPO), "MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "gearbox_mbs", *args, "--out", str(tmp_path / "k")],
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
        env=env,
    )
    for line in proc.stderr:
        if "up 2/6" in line:
            proc.send_signal(signal.SIGTERM)
            break
    proc.stderr.read()
    assert proc.wait(timeout=120) == 143
    names = _files(tmp_path / "k")
    records = [n for n in names if n.startswith("step_up_")]
    assert 2 <= len(records) < 6
    assert all(bifurcation.read_record(tmp_path / "k" / n) is not None for n in records)
    assert "summary.json" not in names and not [n for n in names if n.endswith(".tmp")]
    over = {
        "bifurcation.from_rpm": 2200.0,
        "bifurcation.to_rpm": 2700.0,
        "bifurcation.steps": 6,
        "bifurcation.direction": "up",
        "bifurcation.settle_mesh_periods": 20,
        "bifurcation.settle_time_constants": 0.0,
        "bifurcation.record_mesh_periods": 32,
    }
    bifurcation.run_bifurcation(config=cfg, out=tmp_path / "k", resume=True, progress=False, overrides=over)
    bifurcation.run_bifurcation(config=cfg, out=tmp_path / "whole", progress=False, overrides=over)
    assert (tmp_path / "k" / "bifurcation.csv").read_text() == (tmp_path / "whole" / "bifurcation.csv").read_text()


PRESET_SHORT = {
    "bifurcation.from_rpm": 200.0,
    "bifurcation.to_rpm": 220.0,
    "bifurcation.steps": 2,
    "bifurcation.direction": "up",
    "bifurcation.settle_mesh_periods": 10,
    "bifurcation.settle_time_constants": 0.5,
    "bifurcation.record_mesh_periods": 16,
    "bifurcation.max_period": 1,
}


@pytest.mark.slow
def test_a_run_ending_inside_a_storage_period_stays_on_the_grid():
    # 10 kHz output, 4 x oversampled, a step of 1/2 storage period: a settle time of 0.01234 s
    # ended the run 0.6 of a storage period past the last grid point, where Exudyn stores the
    # final state (the crash of issue 22); now the run ends on a whole storage period.
    over = {"solver.settle_time_s": 0.01234, "solver.duration_s": 0.0111, "wear.model": "none"}
    result = simulation.simulate(load_config(None, None, over))
    dt = np.diff(result.t)
    assert np.max(np.abs(dt / 1e-4 - 1.0)) < 1e-6


@pytest.mark.slow
def test_the_default_preset_at_its_10_khz_runs_every_step(tmp_path):
    # The issue's crash: at the preset's 10 kHz the run ended inside a storage period, Exudyn
    # stored the final state off the grid and stored_states refused the record (both branches
    # died). Every step now ends on the grid; the settling covers the requested decay times of
    # the slowest damped mode, the record 2 P + 1 revolutions of the intermediate shaft.
    summary = bifurcation.run_bifurcation(overrides=PRESET_SHORT, out=tmp_path / "p", progress=False)
    up = summary["branches"]["up"]
    assert up["status"] == ["ok", "ok"] and not up["errors"]
    meta = bifurcation.read_record(tmp_path / "p" / "step_up_0000.npz")["meta"]
    assert meta["settle_time_s"] >= 0.5 / meta["slowest_decay_rate_1_s"] * (1 - 1e-12)
    # The slowest damped mode of the preset is the drive-train mode (35-40 Hz, zeta omega
    # 19-45 1/s between 100 and 300 rpm: docs/checks.md).
    assert 10.0 < meta["slowest_decay_rate_1_s"] < 60.0
    stage = meta["stages"]["stage1"]
    assert stage["revolutions"] >= 3 and stage["period"] in (1, None)
    assert isinstance(stage["settled"], bool) and stage["poincare_peaks"]


@pytest.mark.slow
def test_a_finer_step_and_full_settling_at_10_khz(tmp_path):
    # accuracy_h_omega = 0.2 (a step 4 x finer) killed both branches before; with the default
    # settling (6 decay times of the slowest mode) every step runs and is settled.
    over = {**PRESET_SHORT, "bifurcation.direction": "both", "solver.accuracy_h_omega": 0.2}
    over["bifurcation.settle_time_constants"] = 6.0
    summary = bifurcation.run_bifurcation(overrides=over, out=tmp_path / "p", progress=False)
    for branch in summary["branches"].values():
        assert branch["status"] == ["ok", "ok"]
        assert branch["settled"] == [True, True]


def test_impacts_at_a_coarse_step_warn_and_say_what_step_they_need():
    # The README's rattle figures: 90 % acceleration error at h omega_max 0.37, 7 % at 0.19.
    apart = {
        "stage1": {"separated_fraction": 0.3, "back_fraction": 0.0},
        "stage2": {"separated_fraction": 0.0, "back_fraction": 0.0},
    }
    with pytest.warns(simulation.ImpactStepWarning, match=r"h omega_max = 0.73.*--time-step 3.4"):
        check = simulation.impact_step_check(apart, 1.25e-5, 0.73 / 1.25e-5)
    assert check == {"h_omega_max": pytest.approx(0.73), "impacts": True, "limit": 0.2, "coarse": True}
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not simulation.impact_step_check(apart, 1e-6, 0.19 / 1e-6)["coarse"]  # fine enough
        closed = {k: {"separated_fraction": 0.0, "back_fraction": 0.0} for k in apart}
        assert not simulation.impact_step_check(closed, 1.25e-5, 0.73 / 1.25e-5)["coarse"]  # no impact
