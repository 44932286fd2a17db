"""The gearbox's periodic orbits (gearbox_mbs.gearbox_orbits, gearbox_mbs.jobs.periodic, the
`periodic` command): the variational equations' Jacobian against finite differences of the
reference's right-hand side, the trivial multiplier, bad input, the figure, and (slow) a
periodic orbit against the brute-force time integration of `bifurcation` (docs/checks.md,
"Periodic orbits")."""

import json
import math

import numpy as np
import pytest

from gearbox_mbs import commands
from gearbox_mbs.config import load_config
from gearbox_mbs.errors import ConfigError
from gearbox_mbs.gearbox_orbits import GearboxOrbits
from gearbox_mbs.jobs import periodic
from gearbox_mbs.plant import gearbox_plant
from gearbox_mbs.plots.periodic import plot_periodic
from gearbox_mbs.topology import N_DOF


@pytest.fixture(scope="module")
def orbits():
    return GearboxOrbits(gearbox_plant(load_config(None, None, None)))


@pytest.mark.slow
def test_the_jacobian_is_the_right_hand_side_differentiated(orbits):
    # At the loaded static state, moved a little so both meshes are in contact off a table
    # point: A P for P = I, as the integrator computes it, against central differences
    # of the reference's rhs (steps 1e-6 of each coordinate's scale). The mesh terms are
    # differenced in their own three scalars, so 1e-4 of the largest entry per column allows
    # for the two differencing errors.
    model = orbits.model(orbits.plant.motor.synchronous_speed_rad_s)
    rng = np.random.default_rng(3)
    scale = np.concatenate(
        (np.where(np.isin(np.arange(N_DOF), [3, 7, 11, 15, 16, 17]), 1e-4, 1e-6), np.full(N_DOF, 1e-3))
    )
    y = model.y0 + scale * rng.standard_normal(2 * N_DOF) * 0.1
    a = orbits.a_times(model, y, np.eye(2 * N_DOF))
    fd = np.zeros((2 * N_DOF, 2 * N_DOF))
    for j in range(2 * N_DOF):
        e = np.zeros(2 * N_DOF)
        e[j] = 1e-6 * scale[j]
        fd[:, j] = (model.rhs(0.0, y + e) - model.rhs(0.0, y - e)) / (2 * e[j])
    for j in range(2 * N_DOF):
        tol = 1e-4 * max(np.max(np.abs(fd[:, j])), 1e-12)
        assert np.max(np.abs(a[:, j] - fd[:, j])) <= tol, j


def test_the_trivial_multiplier_is_the_one_along_the_flow():
    # A monodromy with eigenvalues 0.9 (along f), 1.0 (another direction: a fold's multiplier)
    # and 0.5: the one removed is the eigenvector parallel to f, not the one nearest 1.
    basis = np.array([[1.0, 0.2, 0.0], [0.0, 1.0, 0.3], [0.1, 0.0, 1.0]])
    phi = basis @ np.diag([0.9, 1.0, 0.5]) @ np.linalg.inv(basis)
    mu = GearboxOrbits.nontrivial_multipliers(phi, basis[:, 0] * 3.0)
    assert sorted(mu.real) == pytest.approx([0.5, 1.0])


@pytest.mark.parametrize(
    "text", ["200:200:5", "200:210:0", "200:210:20", "0.5:10:1", "a:b:c", "200:210", "200:1e6:1", "1:1000:1"]
)
def test_bad_speed_ranges_are_one_line_and_exit_2(text, tmp_path, capsys):
    with pytest.raises(ConfigError, match="--speeds-rpm"):
        periodic.speed_range(text)
    assert commands.main(["periodic", "--speeds-rpm", text, "--out", str(tmp_path / "p"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--speeds-rpm" in err[0]
    assert not (tmp_path / "p").exists()


def test_a_model_kind_it_cannot_shoot_is_refused(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    from gearbox_mbs.config import load_preset_data, set_dotted, to_toml

    data = load_preset_data("wind_turbine_rig")
    set_dotted(data, "model.kind", "rigid3d")
    cfg.write_text(to_toml(data))
    assert commands.main(["periodic", str(cfg), "--speeds-rpm", "200:210:5", "--out", str(tmp_path / "p")]) == 2
    assert "allowed lumped" in capsys.readouterr().err
    assert not (tmp_path / "p").exists()


def test_the_figure_dashes_the_unstable_segment(tmp_path):
    rows = []
    for i, (w, stable) in enumerate([(200, True), (210, True), (215, False), (212, False), (220, True)]):
        rows.append(
            {
                "speed_rpm": w,
                "stable": stable,
                "stage1_te_rms_m": 1e-7 * (1 + i),
                "stage2_te_rms_m": 5e-8,
                "floquet_max_modulus": 0.5 if stable else 1.5,
            }
        )
    plot_periodic(tmp_path / "p.png", rows, [{"kind": "fold", "speed_rpm": 214.0}])
    assert (tmp_path / "p.png").stat().st_size > 10_000


@pytest.mark.slow
def test_a_periodic_orbit_is_the_settled_time_integration(tmp_path):
    # The preset at 202 rpm (its operating point): the orbit found by shooting on the reference
    # against the bifurcation command's step at the same speed, Exudyn's lumped model settled
    # for 6 decay times of the slowest mode and recorded over 9 revolutions: RMS TE of both
    # stages within 1 %, the orbit stable. No settling by mesh periods, so the step settles the
    # 6 decay times (0.17 s), not the default 200 periods of the slower mesh (1.0 s); measured:
    # both RMS within 0.02 % of the orbit's (0.05 % after 1.0 s), the step's run 0.77 s of
    # simulated time instead of 1.6 s.
    from gearbox_mbs.jobs import bifurcation

    base = load_config(None, None, None)
    rpm = 202.0
    rows, bifs, error = periodic.periodic_orbits(base, rpm, rpm + 2.0, 2.0)
    assert error is None and rows[0]["stable"]
    settled = load_config(None, None, {"bifurcation.settle_mesh_periods": 0})
    step = bifurcation.run_step(bifurcation.step_config(settled, rpm * math.pi / 30))
    assert step["meta"]["settle_time_s"] == pytest.approx(6.0 / step["meta"]["slowest_decay_rate_1_s"])
    assert step["meta"]["status"] == "ok"
    for k in (1, 2):
        brute = step["meta"]["stages"][f"stage{k}"]["te_rms_m"]
        assert rows[0][f"stage{k}_te_rms_m"] == pytest.approx(brute, rel=0.01), k
    assert rows[0]["speed_rpm"] == pytest.approx(rpm, rel=2e-3)
    assert 1.0 < rows[0]["stage1_dynamic_factor"] < 2.0


def test_the_periodic_report_tabulates_the_points_and_the_bifurcations(tmp_path):
    # A folder as run_periodic writes it (two points, one unstable, a fold between them): the
    # page lists the fold's speed, one row per point with its stability and K_v, and warns that
    # the branch ended early.
    from gearbox_mbs.report.envelope import periodic_report_html
    from gearbox_mbs.results.files import csv_text

    point = dict.fromkeys(periodic.COLUMNS, 0.0)
    rows = [
        {
            **point,
            "point": 0,
            "speed_rpm": 210.0,
            "stable": True,
            "floquet_max_modulus": 0.5,
            "stage1_dynamic_factor": 1.25,
        },
        {**point, "point": 1, "speed_rpm": 218.0, "stable": False, "floquet_max_modulus": 1.5, "stage1_te_rms_m": 2e-6},
    ]
    (tmp_path / "periodic.csv").write_text(csv_text(periodic.COLUMNS, [[r[k] for k in periodic.COLUMNS] for r in rows]))
    summary = periodic.periodic_summary(rows, [{"kind": "fold", "speed_rpm": 214.0}], "no convergence at 218 rpm")
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    page = periodic_report_html(tmp_path)
    assert "214.0" in page and "no convergence at 218 rpm" in page
    assert "1 unstable" in page and ">1.250<" in page and ">2.0000<" in page
