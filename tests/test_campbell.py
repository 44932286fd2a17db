"""Campbell diagram: the crossing table, the linearised mesh stiffness, the diagram's response to
load, the `campbell` command, and the crossings against the resonances of a slow run-up
(docs/checks.md, "Campbell diagram")."""

import json

import numpy as np
import pytest

from gearbox_mbs.config import load_config
from gearbox_mbs.jobs.campbell import (
    campbell_diagram,
    order_crossings,
    shaft_and_mesh_orders,
    tangent_mesh_stiffness_n_m,
)
from gearbox_mbs.plant import gearbox_plant
from tests.cli_runner import run_cli


def test_crossings_of_flat_modes_with_an_order_line_are_exact():
    """Modes at 100 and 250 Hz, order 10: f = 10 v / 60 meets them at 600 and 1500 rpm. Both
    lines are straight, so the interpolation between grid speeds is exact."""
    speeds = np.linspace(0.0, 2000.0, 7)
    freqs = np.tile([100.0, 250.0], (7, 1))
    out = order_crossings(speeds, freqs, {"10x": 10.0, "fr1": 1.0})
    assert [(c["mode"], c["order_label"]) for c in out] == [(1, "10x"), (2, "10x")]
    assert out[0]["speed_rpm"] == pytest.approx(600.0) and out[0]["frequency_hz"] == pytest.approx(100.0)
    assert out[1]["speed_rpm"] == pytest.approx(1500.0) and out[1]["frequency_hz"] == pytest.approx(250.0)


def test_orders_of_the_default_gearbox():
    """59/13 then 47/58 teeth: fm1 is order 59 of the input, fm2 order 59 x 47 / 13 = 213.31,
    the intermediate shaft order 59 / 13, the output 59 x 47 / (13 x 58) (docs/checks.md, seed
    operating point: fm1 198.6 Hz and fm2 718.1 Hz at 202 rpm)."""
    o = shaft_and_mesh_orders(load_config(None, None))
    assert o["1fm1"] * 202 / 60 == pytest.approx(198.6, abs=0.1)
    assert o["1fm2"] * 202 / 60 == pytest.approx(718.1, abs=0.1)
    assert o["fr2"] == pytest.approx(59 / 13) and o["fr3"] == pytest.approx(59 * 47 / (13 * 58))
    assert o["3fm2"] == pytest.approx(3 * o["1fm2"])


@pytest.mark.slow
def test_tangent_stiffness_is_the_secant_one_without_gaps_and_above_it_with_wear():
    """Unworn, every slice is in contact at any TE: N is linear in TE and dN/dTE = N / TE. With
    wear gaps more slices close as the load grows, so dN/dTE > N / TE."""
    unworn = gearbox_plant(load_config(None, None, {"wear.model": "none"}))
    for m in unworn.meshes:
        assert tangent_mesh_stiffness_n_m(m) == pytest.approx(m.force.table.mean_stiffness_n_m, rel=1e-6)
    worn = gearbox_plant(load_config(None, None, {"wear.severity": 0.2}))
    m = worn.meshes[0]
    assert tangent_mesh_stiffness_n_m(m) > 1.01 * m.force.table.mean_stiffness_n_m


@pytest.mark.slow
def test_constant_load_gives_flat_lines_proportional_load_stiffens_a_worn_mesh():
    """The lumped model has no gyroscopic terms: its modes move with speed only through the load.
    A constant load torque leaves them where they are; a generator torque rising with speed
    closes more of the worn flank's gaps and raises the stage-1 mesh stiffness."""
    flat = campbell_diagram(load_config(None, None, {"wear.model": "none"}), [150.0, 300.0])
    assert np.allclose(flat.frequencies_hz[0], flat.frequencies_hz[1], rtol=1e-9)
    worn = load_config(
        None, None, {"wear.severity": 0.2, "load.model": "proportional", "load.reference_speed_rpm": 743.0}
    )
    d = campbell_diagram(worn, [150.0, 300.0])
    assert d.driver_torque_nm[1] == pytest.approx(2 * d.driver_torque_nm[0], rel=1e-9)
    assert d.mesh_stiffness_n_m[1, 0] > d.mesh_stiffness_n_m[0, 0]
    assert np.max(d.frequencies_hz[1]) > np.max(d.frequencies_hz[0])


@pytest.mark.slow
def test_campbell_command_writes_its_folder_and_prints_the_frequencies(tmp_path):
    out = tmp_path / "camp"
    proc = run_cli("campbell", "--speeds-rpm", "100:900:3", "--out", out, "--json", "--quiet")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["speeds_rpm"] == [100.0, 500.0, 900.0]
    freqs = np.array(summary["natural_frequencies_hz"])
    assert freqs.shape == (3, 17) and np.all(np.diff(freqs, axis=1) >= 0)
    assert {p.name for p in out.iterdir()} >= {"campbell.csv", "crossings.csv", "campbell.png", "summary.json"}
    header = (out / "crossings.csv").read_text().splitlines()[0]
    assert header == "speed_rpm,frequency_hz,mode,order_label,order"
    # 1fm1 (order 59) sweeps 98..885 Hz: it crosses the 688.6 Hz mode (the third) near 700 rpm.
    hits = [c for c in summary["crossings"] if c["order_label"] == "1fm1" and c["mode"] == 3]
    assert len(hits) == 1 and 650 < hits[0]["speed_rpm"] < 750


@pytest.mark.slow
def test_campbell_crossing_matches_the_resonance_of_a_slow_run_up(tmp_path):
    """The default preset unworn, a converter ramp 600 -> 800 rpm in 1.5 s: fm1 sweeps 590 -> 790
    Hz at ~130 Hz/s, so it takes 0.25 s to cross the mode's half-power band (2 zeta f = 33 Hz at
    zeta 0.024), 26 times the mode's decay time 1 / (zeta omega) = 9.6 ms: quasi-stationary,
    the peak is not dragged by the sweep. The 1fm1 order's resonance on the stage-1 sensor must sit within
    2 % of the Campbell crossing of 1fm1 with mode 3 (688.6 Hz; its neighbours 263.7 and
    817.2 Hz are 16 % and more away). Measured: 703.8 rpm against 700.3 rpm (0.5 %)."""
    config = load_config(None, None, {"wear.model": "none"})
    d = campbell_diagram(config, np.linspace(600.0, 800.0, 21))
    crossing = next(
        c
        for c in order_crossings(d.speeds_rpm, d.frequencies_hz, d.orders)
        if c["order_label"] == "1fm1" and c["mode"] == 3
    )
    out = tmp_path / "ru"
    proc = run_cli(
        "runup", "--start-rpm", 600, "--end-rpm", 800, "--ramp-time", 1.5, "--wear-model", "none",
        "--out", out, "--json", "--quiet", timeout=900,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["energy_balance_error"] < 0.005
    peaks = [r for r in summary["runup"]["resonances"] if r["order_label"] == "1fm1"]
    assert peaks, summary["runup"]["resonances"]
    assert peaks[0]["speed_rpm"] == pytest.approx(crossing["speed_rpm"], rel=0.02)
    assert peaks[0]["frequency_hz"] == pytest.approx(crossing["frequency_hz"], rel=0.02)


@pytest.mark.slow
def test_rigid3d_campbell_holds_the_drive_trains_torsion_modes():
    """The rigid3d kind (shaft bodies) keeps the lumped drive train's torsion: its two lowest
    modes (motor against load, and the first mesh-torsion mode) within 1 % of the lumped ones
    (measured 0.9 % and 0.15 %: the shafts' bending and tilt compliance in series with the
    meshes), and the diagram names the kind (docs/checks.md, "Campbell diagram of the 3D
    kinds"). Above them the bodies' translation and tilt modes replace the lumped gears' bearing
    modes: the intermediate shaft couples its two gears, so those do not reappear."""
    speeds = [150.0, 300.0]
    lumped = campbell_diagram(load_config(None, None), speeds)
    rigid = campbell_diagram(load_config(None, None, {"model.kind": "rigid3d"}), speeds)
    assert (rigid.kind, rigid.coordinates) == ("rigid3d", 21)
    for row_l, row_r in zip(lumped.frequencies_hz, rigid.frequencies_hz):
        assert np.allclose(row_r[:2], row_l[:2], rtol=0.01)


@pytest.mark.slow
def test_campbell_on_the_housing_adds_the_housing_modes():
    """With `[housing] enabled`, the rigid3d diagram linearizes the gearbox on the housing (132
    coordinates): the housing's modes join the gearbox's, so below 2 kHz there are more modes
    than on the ground, and the lowest (the drivetrain's torsion, which the housing does not
    carry) stays within 1 %."""
    speeds = [150.0, 300.0]
    ground = campbell_diagram(load_config(None, None, {"model.kind": "rigid3d"}), speeds)
    housed = campbell_diagram(load_config(None, "wind_turbine_rig_housed"), speeds)
    assert (housed.kind, housed.coordinates) == ("rigid3d", 132)
    below = lambda d: int(np.count_nonzero(d.frequencies_hz[0] < 2000.0))  # noqa: E731
    assert below(housed) > below(ground)
    assert housed.frequencies_hz[0, 0] == pytest.approx(ground.frequencies_hz[0, 0], rel=0.01)


def test_critical_speed_table_takes_the_whirl_at_the_nearest_speed_and_the_margin():
    """A forward branch at 100 Hz and a backward one at 250 Hz, order 10: the crossings at 600
    and 1500 rpm carry the label of the grid speed nearest them and their margin from a 1000 rpm
    operating speed (-40 % and +50 %)."""
    from types import SimpleNamespace

    from gearbox_mbs.jobs.campbell import critical_speeds

    speeds = np.linspace(0.0, 2000.0, 5)
    freqs = np.tile([100.0, 250.0], (5, 1))
    diagram = SimpleNamespace(
        speeds_rpm=speeds,
        whirl=[["forward", "backward"]] * 5,
        whirl_ratio=np.tile([0.9, -0.8], (5, 1)),
    )
    table = critical_speeds(diagram, order_crossings(speeds, freqs, {"10x": 10.0}), 1000.0)
    assert [(c["mode"], c["whirl"]) for c in table] == [(1, "forward"), (2, "backward")]
    assert [c["margin_percent"] for c in table] == pytest.approx([-40.0, 50.0])
    assert [c["within_margin"] for c in table] == [False, False]
    assert table[1]["whirl_ratio"] == pytest.approx(-0.8)


@pytest.mark.slow
def test_rigid3d_campbell_labels_whirl_and_writes_the_critical_speed_table(tmp_path):
    """`campbell --model rigid3d` at the operating speed and twice it: the housing-frame
    gyroscopic modes carry forward and backward whirl pairs (the intermediate body's tilt
    modes near 2.4 and 3.4 kHz), critical_speeds.csv/.json hold every crossing with its whirl
    and margin, and summary.json the gyroscopic shift at the operating speed, below 0.1 % on
    this rig (the spins, 21-96 rad/s, are tiny against the tilt modes)."""
    out = tmp_path / "camp3d"
    proc = run_cli("campbell", "--model", "rigid3d", "--speeds-rpm", "202:404:2", "--out", out, "--json", "--quiet")
    assert proc.returncode == 0, proc.stderr
    s = json.loads(proc.stdout)
    assert {"forward", "backward"} <= set(s["whirl"][0]) and len(s["whirl"][0]) == len(s["natural_frequencies_hz"][0])
    header = (out / "critical_speeds.csv").read_text().splitlines()[0]
    assert header == "speed_rpm,frequency_hz,mode,whirl,whirl_ratio,order_label,order,margin_percent,within_margin"
    table = json.loads((out / "critical_speeds.json").read_text())
    assert len(table) == len(s["crossings"]) and table == s["critical_speeds"]
    assert all(c["whirl"] in ("forward", "backward", "none") for c in table)
    w = s["operating_whirl"]
    assert 0 < w["max_shift_percent"] < 0.1
    assert {m["whirl"] for m in w["modes"]} >= {"forward", "backward"}
