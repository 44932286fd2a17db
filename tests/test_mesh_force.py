"""How HelicalMeshForce reads a gap-free mesh table between its points (user_forces/mesh_force.py)."""
import numpy as np
import pytest

from gearbox_mbs.config import load_config
from gearbox_mbs.plant import gearbox_plant
from user_forces.mesh_force import HelicalMeshForce, periodic_cubic_coefficients


@pytest.fixture(scope="module")
def seed_worn_stage1():
    plant = gearbox_plant(load_config(overrides={"wear.model": "seed", "wear.severity": 0.1}))
    table = plant.meshes[0].force.table
    assert table.linear, "seed wear only removes contact, so the table must have no finite gaps"
    return HelicalMeshForce(table, damping_ns_m=0.0)


def test_spline_passes_through_the_samples_and_wraps_around():
    rng = np.random.default_rng(3)
    y = rng.normal(size=17)
    c = periodic_cubic_coefficients(y)
    assert np.allclose(c[:, 0], y, rtol=0, atol=1e-12)
    end = c.sum(axis=1)  # value at a = 1 of each interval
    assert np.allclose(end, np.roll(y, -1), rtol=0, atol=1e-12)


def test_stiffness_and_its_slope_are_continuous_at_every_table_point(seed_worn_stage1):
    # The point of the spline: RK4 keeps its order only if the force's slope has no jumps.
    force = seed_worn_stage1
    ds = force.table.position_step_m
    n = force.table.n_positions
    te = 20e-6
    eps = 1e-7 * ds
    s = np.arange(n) * ds + 3 * n * ds  # three revolutions on: the periodic wrap is read too
    k_at = lambda x: force.evaluate(float(x), te, 0.0)[0] / te  # noqa: E731
    k_samples = np.array(force.table.coefficients[0])
    k_left = np.array([k_at(x - eps) for x in s])
    k_right = np.array([k_at(x + eps) for x in s])
    # Values: the samples themselves (1e-6 of the mean: the eps offset times the slope is below it).
    assert np.max(np.abs(k_right - k_samples)) < 1e-6 * k_samples.mean()
    slope_left = np.array([(k_at(x - eps) - k_at(x - 2 * eps)) / eps for x in s])
    slope_right = np.array([(k_at(x + 2 * eps) - k_at(x + eps)) / eps for x in s])
    linear_jump = np.abs(np.diff(np.diff(np.append(k_samples, k_samples[:2])))) / ds
    # A piecewise-linear reading would jump by the samples' second difference / ds; the spline's
    # one-sided slopes differ only by finite-difference error (below 2 % of that jump's scale).
    assert np.max(np.abs(slope_right - slope_left)) < 0.02 * np.max(linear_jump)


def test_spline_stays_within_the_samples_range(seed_worn_stage1):
    # Near the sharp edges of a worn region the spline overshoots the samples a little (0.64 % of
    # the stiffness range, 0.1 % of the mean, at severity 0.1); bound it at 1 % of the range.
    force = seed_worn_stage1
    k = np.array(force.table.coefficients[0])
    ds = force.table.position_step_m
    s = (np.arange(len(k) * 10) + 0.5) * ds / 10
    k_between = np.array([force.evaluate(float(x), 1e-5, 0.0)[0] / 1e-5 for x in s])
    span = k.max() - k.min()
    assert k_between.min() > k.min() - 0.01 * span
    assert k_between.max() < k.max() + 0.01 * span
