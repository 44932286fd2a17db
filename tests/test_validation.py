"""The Exudyn model against the independent 18-DoF reference (issue 4)."""
import dataclasses

import pytest

from gearbox_mbs.config import load_config
from gearbox_mbs.plant import gearbox_plant
from gearbox_mbs.validation import compare

TOLERANCE = 0.01  # the 1 % relative RMS deviation per sensor


@pytest.mark.parametrize("severity", [0.0, 0.05])
def test_exudyn_and_reference_agree_on_the_default_preset(severity):
    # Same RK4 at the same step: any deviation is a difference in how the 18 DoF are assembled.
    out = compare(load_config(), severity=severity, duration_s=0.05, reference_method="rk4")
    assert out["max_relative_deviation"] < TOLERANCE, out["per_sensor"]
    assert out["passed"]
    assert out["exudyn_wall_s"] > 0 and out["reference_wall_s"] > 0


def test_a_miswired_bearing_in_the_exudyn_model_is_detected():
    config = load_config()
    plant = gearbox_plant(config, 0.05)
    g = plant.gears[1]
    plant.gears[1] = dataclasses.replace(g, radial_stiffness_n_m=1.3 * g.radial_stiffness_n_m)
    out = compare(config, severity=0.05, duration_s=0.05, reference_method="rk4", exudyn_plant=plant)
    assert out["max_relative_deviation"] > TOLERANCE
    assert not out["passed"]


def test_tight_tolerance_reference_agrees_on_transmission_error_and_forces():
    # DOP853 with rtol 1e-9 is an independent integrator: the slow signals agree within 1 %.
    out = compare(load_config(), severity=0.05, duration_s=0.01, reference_method="DOP853")
    for name in ("stage1_te_m", "stage2_te_m", "stage1_normal_force_n", "stage2_normal_force_n",
                 "driver_speed_rad_s", "load_speed_rad_s", "driver_torque_nm"):
        assert out["per_sensor"][name] < TOLERANCE, (name, out["per_sensor"][name])
