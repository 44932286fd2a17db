"""The flexible variant's default reduced (Craig-Bampton) shaft, `[model] shaft_model =
"reduced"` (gearbox_mbs/models/reduced_shaft.py; docs/checks.md, "Reduced shafts"): the
reduction against its full model, the gearbox's modes against the full beam's, the gyroscopic
matrix, the energy balance and the static start of a run, every shaft reduced."""

from __future__ import annotations

import functools
import math
import warnings

import numpy as np
import pytest

from gearbox_mbs.config import load_config
from gearbox_mbs.models.base import undamped_frequencies_hz
from gearbox_mbs.models.kinds import variant
from gearbox_mbs.models.reduced_shaft import craig_bampton
from gearbox_mbs.plant import gearbox_plant
from gearbox_mbs.simulation import simulate


def _config(shaft_model="reduced", **over):
    return load_config(overrides={"model.kind": "flexible", "model.shaft_model": shaft_model, **over})


@functools.lru_cache(maxsize=2)
def _frequencies(shaft_model):
    config = _config(shaft_model)
    plant = gearbox_plant(config)
    m, k, _ = variant(config).linearized_matrices(plant)
    return undamped_frequencies_hz(m, k)


@pytest.mark.slow
def test_gearbox_modes_below_5_khz_within_half_a_percent_of_the_full_beam():
    # The whole linearized gearbox (meshes at their largest stiffness, bearings, rigid gears,
    # rotors) with the intermediate shaft reduced (fixed-interface modes below 3 x 5 kHz) and
    # as its 16 beam elements: every mode below 5 kHz within 0.5 % (the issue's; measured at
    # most 0.1 %), the same number of them.
    reduced, beam = _frequencies("reduced"), _frequencies("beam")
    low = beam[beam < 5000.0]
    assert len(reduced[reduced < 5000.0 * 1.005]) >= len(low)
    assert np.max(np.abs(reduced[: len(low)] - low) / low) < 0.005


def test_the_reductions_top_mode_is_far_below_the_beams():
    # What the reduction is for: the beam elements' stiffest modes (near 190 kHz) set the full
    # model's RK4 step; the reduced shaft keeps the band and drops them (measured 23 kHz).
    reduced, beam = _frequencies("reduced"), _frequencies("beam")
    assert beam.max() > 100e3
    assert reduced.max() < 0.3 * beam.max()


def test_craig_bampton_is_exact_with_every_mode_and_keeps_a_rigid_spin_free():
    # A free-free bar of 5 nodes (one coordinate each used; the others stiff and light): with
    # every fixed-interface mode kept the reduction is exact (same eigenvalues), and a rigid
    # spin (1 on every spin coordinate) costs no strain energy.
    rng = np.random.default_rng(3)
    n = 5
    m, k = np.zeros((6 * n, 6 * n)), np.zeros((6 * n, 6 * n))
    for c in range(6):
        idx = [6 * j + c for j in range(n)]
        for j in range(n - 1):
            kk = (1.0 + rng.random()) * 1e6
            a, b = idx[j], idx[j + 1]
            k[np.ix_([a, b], [a, b])] += kk * np.array([[1, -1], [-1, 1]])
        m[idx, idx] += 1.0 + rng.random(n)
    k += 1e-3 * np.eye(6 * n)  # grounded weakly: a regular eigenproblem
    full = undamped_frequencies_hz(m, k)
    red = craig_bampton(m, k, [(0, tuple(range(6))), (4, (0, 1, 2))], cutoff_hz=1e12)
    assert np.allclose(undamped_frequencies_hz(red.mass, red.stiffness), full, rtol=1e-9)
    spin = np.zeros(red.mass.shape[0])
    spin[3] = 1.0
    u = red.transform @ spin
    assert np.allclose(u.reshape(n, 6)[:, 3], 1.0)


@pytest.mark.slow
def test_the_gyroscopic_matrix_is_consistent_with_the_mass_and_holds_the_whole_polar_inertia():
    # G = M's spin block placed skew on (theta_y, theta_z): skew (no work, so no term in the
    # energy balance), and summed over its node pairs the whole polar inertia, rho J L of the
    # shaft (the element shape functions sum to one) plus the gears' (closed form; 1e-12: sums
    # of a few dozen terms).
    from gearbox_mbs.beam_shaft import shaft_layout
    from gearbox_mbs.models.flexible import bare_gear, shaft_geometry
    from gearbox_mbs.models.reduced_shaft import shaft_with_gears

    config = _config()
    plant = gearbox_plant(config)
    geometry = shaft_geometry(config.shaft("intermediate"))
    layout = shaft_layout(geometry)
    mat = (config.material.youngs_modulus_pa, config.material.poisson_ratio, config.material.density_kg_m3)
    gears = [(node, *bare_gear(plant, i)) for i, node in zip((1, 2), layout.gear_index)]
    m, _, g = shaft_with_gears(geometry, mat, gears)
    assert np.allclose(g, -g.T, rtol=0, atol=0)
    spin = np.arange(3, m.shape[0], 6)
    assert np.array_equal(g[np.ix_(spin + 1, spin + 2)], m[np.ix_(spin, spin)])
    shaft_polar = mat[2] * math.pi * 0.03**4 / 32 * 0.25  # rho J L of the 30 mm x 250 mm shaft
    assert g[np.ix_(spin + 1, spin + 2)].sum() == pytest.approx(shaft_polar + gears[0][2] + gears[1][2], rel=1e-12)


@pytest.fixture(scope="module")
def reduced_run():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate(_config(**{"solver.settle_time_s": 0.01}), duration_s=0.005)


@pytest.mark.slow
def test_reduced_run_balances_its_energy_and_starts_static(reduced_run):
    # Driver energy = load + friction + mesh, seat and shaft damping + change of the kinetic
    # (1/2 v M_r v of the reduced shaft, gears, rotors) and elastic (1/2 q K_r q without the
    # rigid spin, seats, meshes) energy, within 0.5 % (measured 1e-6); the static start keeps
    # the mesh vibration as small as the beam's (mesh damping power below 0.002 W,
    # tests/test_flexible.py); 38 coordinates: gear1, gear4 (6 each), the reduced shaft's 4
    # interface nodes (6 + 6 + 3 + 3) and its 6 fixed-interface modes below 15 kHz, the two
    # rotors.
    s = reduced_run.summary
    assert s["energy_balance_error"] < 0.005
    assert s["losses_w"]["mesh_damping"] < 0.002
    assert s["model"]["kind"] == "flexible" and s["model"]["coordinates"] == 12 + 18 + 6 + 2


@pytest.mark.slow
def test_every_shaft_reduced_keeps_the_energy_balance():
    # The end shafts reduced too: the rotor couples to its coupling node's spin.
    over = {"model.flexible_shafts": ["input", "intermediate", "output"], "solver.settle_time_s": 0.01}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        summary = simulate(_config(**over), duration_s=0.005).summary
    assert summary["energy_balance_error"] < 0.005


@pytest.mark.slow
def test_mesh_lines_within_one_percent_of_the_full_beam():
    # Both shaft models at one step (2e-6 s, inside the beam's stability limit), 0.05 s after
    # 0.02 s of settling: the 1-3 fm1 and 1-3 fm2 lines of the stage sensors within 1 % of the
    # full beam's (the issue's). The claim is the two models alike in the same run, not settled
    # lines: both start from the same loaded static state. Measured: after 0.05 s of settling
    # the lines within 0.35 % (3fm2; 0.26 % 1fm1, the rest below 0.14 %), after 0.02 s within
    # 0.41 % (3fm2; 0.27 % 1fm1, the rest below 0.15 %), while the lines themselves move by up
    # to 27 % (3fm2) between the two, alike in both models; 35 000 steps a run, not 50 000.
    runs = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for model in ("reduced", "beam"):
            runs[model] = simulate(_config(model, **{"solver.settle_time_s": 0.02}), duration_s=0.05, time_step_s=2e-6)
    peaks = {k: {p["label"]: p["amplitude"] for p in r.summary["spectrum_peaks"]} for k, r in runs.items()}
    for label in ("1fm1", "2fm1", "3fm1", "1fm2", "2fm2", "3fm2"):
        assert peaks["reduced"][label] == pytest.approx(peaks["beam"][label], rel=0.01), label
