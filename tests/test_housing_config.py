"""The `[housing]` section: defaults from the gear layout, explicit entries, an imported mesh
(README, "[housing]"). Refusals are in tests/test_bad_inputs.py."""

from pathlib import Path

import numpy as np
import pytest

from gearbox_mbs.config import load_preset_data, parse_config
from gearbox_mbs.housing_config import housing_spec, stage_sensors
from gearbox_mbs.housing_model import housing_mesh

DATA = Path(__file__).parent / "data"


def _config(**housing):
    data = load_preset_data("wind_turbine_rig")
    data["housing"] = housing
    return parse_config(data)


def test_default_seats_follow_the_centre_distances():
    config = _config(enabled=True)
    spec = housing_spec(config.housing, config.stages)
    seats = {s.name: np.array(s.point_m) for s in spec.seats}
    assert len(seats) == 4 and len(spec.feet) == 4 and len(spec.accelerometers) == 4
    assert [s.gear for s in spec.seats] == ["gear1", "gear2", "gear3", "gear4"]
    a1, a2 = (s.geometry.center_distance_m for s in config.stages)
    # Stage 1's line of centres at 0 deg (horizontal, housing y), stage 2's at 90 deg (up, z).
    step1 = seats["intermediate_front"] - seats["input_front"]
    step2 = seats["output_rear"] - seats["intermediate_rear"]
    assert step1 == pytest.approx([0.0, a1, 0.0], abs=1e-12)
    assert step2 == pytest.approx([0.0, 0.0, a2], abs=1e-12)
    assert seats["intermediate_rear"][0] == pytest.approx(0.3 - 0.0075)
    assert stage_sensors(config.housing, spec) == (
        "housing_intermediate_front_acc_z_m_s2",
        "housing_intermediate_rear_acc_z_m_s2",
    )


def test_explicit_accelerometer_and_stage_sensor():
    config = _config(
        enabled=True,
        accelerometer=[{"name": "top", "position_mm": [150, 180, 380], "axes": ["z"]}],
        stage1_sensor="housing_top_acc_z_m_s2",
    )
    spec = housing_spec(config.housing, config.stages)
    assert spec.accelerometers[0].point_m == pytest.approx((0.15, 0.18, 0.38))
    assert stage_sensors(config.housing, spec)[0] == "housing_top_acc_z_m_s2"


def test_mesh_file_is_read_in_its_units():
    config = _config(enabled=True, mesh_file=str(DATA / "housing_block.inp"), mesh_file_unit_mm=1.0)
    mesh = housing_mesh(housing_spec(config.housing, config.stages))
    assert mesh.nodes.max(axis=0) == pytest.approx([0.04, 0.02, 0.01])
