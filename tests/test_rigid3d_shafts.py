"""The rigid3d variant with shafts as bodies (docs/model.md, "The rigid3d variant"; docs/checks.md,
"Shaft bodies"): the bodies carry the lumped mass and polar inertias, a gear's load splits
between the walls by the lever rule, the adapter with a further gear's own spin is the virtual
work of the closure's forces, the run starts at its static state, its energy balance, and the
lumped model as the limit of massless rigid shafts with gears on their seats and stiff tilts."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from gearbox_mbs.config import load_config
from gearbox_mbs.exudyn_import import ComputeLinearizedSystem
from gearbox_mbs.models.rigid3d_coordinates import (
    GearFrame,
    adapted_force_function,
    mesh_point_coordinates,
    shaft_adapted_function,
)
from gearbox_mbs.models.rigid3d_shafts import (
    FREE_BODY_COORDINATES,
    _build,
    build_rigid3d_shafts_gearbox,
    mesh_layout,
    shaft_body,
    system_indices,
)
from gearbox_mbs.plant import gearbox_plant
from gearbox_mbs.simulation import simulate
from gearbox_mbs.topology import SHAFT_GEARS, SHAFT_NAMES

RNG = np.random.default_rng(21)


@pytest.fixture(scope="module")
def plant():
    return gearbox_plant(load_config())


@pytest.mark.slow
def test_bodies_carry_the_lumped_polar_inertias_and_the_whole_shaft_mass(plant):
    # Polar: the carrier's spin has the lumped gear's inertia (its half of the shaft included)
    # and gear3 keeps its own. Mass: the bare gears plus the whole shaft cylinder, rho pi d^2 L / 4.
    from gearbox_mbs.plant import shaft_properties, shaft_shares

    shares = shaft_shares(plant.config)
    for name in SHAFT_NAMES:
        spec = shaft_body(plant, name)
        shaft = plant.config.shaft(name)
        gears = [plant.gears[g] for g in spec.gears]
        assert spec.polar_inertia_kg_m2 == gears[0].inertia_kg_m2
        m_shaft, _ = shaft_properties(shaft.diameter_m, shaft.length_m, plant.config.material.density_kg_m3)
        bare = sum(g.mass_kg - shares[g.name][0] for g in gears)
        assert spec.mass_kg == pytest.approx(bare + m_shaft, rel=1e-12)
        assert [plant.gears[g].name for g in spec.gears] == list(SHAFT_GEARS[name])


def _seat_shares(plant, gear):
    """Front and rear seat forces (N, along plant x) of the static solve under a unit radial
    force on `gear` alone, through the adapter (at the gear's axial position)."""
    support = _build(plant, None, meshes=False)
    mbs = support.mbs
    _, k, _ = (np.asarray(x) for x in ComputeLinearizedSystem(mbs)[:3])
    q = np.asarray(mbs.systemData.GetODE2Coordinates(), dtype=float)
    nodes, body_slots, spin_slots, n = mesh_layout(support.bodies)
    index = system_indices(mbs, nodes)
    unit = [0.0] * 16
    unit[4 * gear] = 1.0  # the closure's x force on the gear (plant x)
    g = shaft_adapted_function(lambda qc, vc: unit, support.gear_frames, body_slots, spin_slots, n)(
        [float(q[i]) for i in index], [0.0] * n
    )
    f = np.zeros(len(q))
    f[index] += g
    free = [mbs.GetNodeODE2Index(r.node) + c for r in support.bodies for c in FREE_BODY_COORDINATES]
    u = np.zeros(len(q))
    u[free] = np.linalg.solve(k[np.ix_(free, free)], f[free])
    body = support.body_of(gear)
    base = mbs.GetNodeODE2Index(body.node)
    # Plant x is Exudyn Y; a tilt psi2 about Exudyn Z (spin zero here: psi1, psi2 are the
    # housing-frame tilts to first order) moves a point at axial offset a by a psi2 along Y.
    spin = q[base + 3]
    fz = np.sin(spin) * u[base + 4] + np.cos(spin) * u[base + 5]
    return [
        seat.radial_stiffness_n_m * (u[base + 1] + point[0] * fz) for seat, point in zip(body.seats, body.seat_points_m)
    ], body.spec


@pytest.mark.parametrize("gear, front", [(1, 0.66), (2, 0.344)], ids=["gear2", "gear3"])
def test_a_gears_load_splits_between_the_walls_by_the_lever_rule(plant, gear, front):
    # The intermediate shaft (250 mm, gear2 at 85 mm, gear3 at 164 mm, seats at both ends): a
    # rigid body on two seats is statically determinate, so the front wall takes (L - s) / L of
    # a gear's radial load, 66 % of gear2's and 34.4 % of gear3's (the lumped model: 100 % and
    # 0 %), whatever the seats' stiffnesses; the seats together carry it all. 1e-5: Exudyn's
    # linearized stiffness is a numerical derivative (measured 1.6e-6 off).
    forces, spec = _seat_shares(plant, gear)
    s = spec.gear_positions_m[spec.gears.index(gear)]
    assert (spec.length_m - s) / spec.length_m == pytest.approx(front, abs=1e-12)
    assert sum(forces) == pytest.approx(1.0, rel=1e-5)
    assert forces[0] == pytest.approx(front, rel=1e-5)


def test_a_further_gears_own_spin_gets_the_closure_torque_and_the_rest_is_the_bodys():
    # With each gear on its body's spin, the shaft map is rigid3d's map; with gear 1 on a spin
    # coordinate of its own, its closure theta is that coordinate and the generalized forces are
    # the virtual work of the closure's forces on the combined coordinates (central differences).
    frames = [GearFrame(1.0, (0.05, 0.01), 0.02), GearFrame(1.0, (-0.03, 0.04), -0.06)]
    fixed = list(RNG.standard_normal(8) * 1e3)
    q = (RNG.standard_normal(12) * np.tile([3e-5, 3e-5, 3e-5, 30.0, 1e-3, 1e-3], 2)).tolist()
    v = (RNG.standard_normal(12) * np.tile([1e-2, 1e-2, 1e-2, 80.0, 5.0, 5.0], 2)).tolist()
    same = shaft_adapted_function(lambda qc, vc: fixed, frames, [0, 6], [3, 9], 12)(q, v)
    assert np.allclose(same, adapted_force_function(lambda qc, vc: fixed, frames)(q, v), rtol=1e-13, atol=1e-9)
    # Both gears on the first body, gear 1 spinning with coordinate 6.
    q7 = q[:6] + [q[9]]

    def closure_q(x):
        seen = {}

        def record(qc, vc):
            seen["q"] = list(qc)
            return fixed

        shaft_adapted_function(record, frames, [0, 0], [3, 6], 7)(list(x), [0.0] * 7)
        return np.array(seen["q"])

    out = shaft_adapted_function(lambda qc, vc: fixed, frames, [0, 0], [3, 6], 7)(q7, [0.0] * 7)
    for k in range(7):
        step = 1e-7 if k < 3 else 1e-6
        dq = np.zeros(7)
        dq[k] = step
        work = np.asarray(fixed) @ (closure_q(np.asarray(q7) + dq) - closure_q(np.asarray(q7) - dq)) / (2 * step)
        assert out[k] == pytest.approx(work, abs=1e-7 * np.abs(fixed).max())
    own = mesh_point_coordinates(np.array(q7[:6]), np.zeros(6), frames[1])[0]
    assert closure_q(q7)[4:8] == pytest.approx([own[0], own[1], q7[6], own[3]], abs=1e-15)


@pytest.fixture(scope="module")
def shafts_run():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate(
            load_config(overrides={"model.kind": "rigid3d", "solver.settle_time_s": 0.005}), duration_s=0.01
        )


@pytest.mark.slow
def test_energy_balance_within_half_a_percent(shafts_run):
    # Driver work = load work + friction + mesh, seat and shaft damping + change of kinetic
    # (bodies, gear3's spin, rotors) and elastic (seats, shafts, meshes) energy.
    s = shafts_run.summary
    assert s["model"] == {"kind": "rigid3d", "coordinates": 21}
    assert s["energy_balance_error"] < 0.005
    assert s["losses_w"]["bearings"] > 0 and s["losses_w"]["friction"] > 0


@pytest.mark.slow
def test_run_starts_at_its_static_state(shafts_run):
    # The static start (bodies under the static mesh loads, each mesh at its static TE): the
    # mean TE over the run is the lumped run's (the mean load is the same, so is the mean
    # deflection of the mesh; measured 4e-5 apart, 1e-3 allowed).
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        lumped = simulate(load_config(overrides={"solver.settle_time_s": 0.005}), duration_s=0.01)
    for stage in (1, 2):
        te = np.mean(shafts_run.signals[f"stage{stage}_te_m"])
        assert te == pytest.approx(np.mean(lumped.signals[f"stage{stage}_te_m"]), rel=1e-3)


def test_static_tilts_are_the_shafts_rotation_and_the_seats_deflections(plant):
    # The static body tilts: the difference of its seats' deflections over their spacing.
    model = build_rigid3d_shafts_gearbox(plant, None, meshes=False)
    mbs = model.mbs
    q = np.asarray(mbs.systemData.GetODE2Coordinates(), dtype=float)
    for r in model.bodies:
        base = mbs.GetNodeODE2Index(r.node)
        spin = q[base + 3]
        fz = np.sin(spin) * q[base + 4] + np.cos(spin) * q[base + 5]
        ends = [q[base + 1] + p[0] * fz for p in r.seat_points_m]
        spacing = r.seat_points_m[-1][0] - r.seat_points_m[0][0]
        assert (ends[-1] - ends[0]) / spacing == pytest.approx(fz, rel=1e-12)
        assert abs(fz) > 0


LIMIT_SAMPLE_RATE_HZ = 25000.0


def _limit_overrides(plant, kind):
    # Massless shafts (1 mm diameter), the intermediate shaft's gears on their own seats and
    # 2.08 m apart (its tilt couples their translations through J_d / spacing^2: 5e-4 kg here,
    # 0.3 kg at the preset's 79 mm, as much as gear2's mass), axial bearings 100 x stiffer (one
    # axial coordinate per shaft body, one per gear in the lumped model) and the single-gear
    # shafts' tilts 100 x stiffer: the limit in which the bodies are the lumped gears.
    # Those stiff tilts put rigid3d-only modes at 25-75 kHz (42.03 and 42.05 kHz among them).
    # At the 10 kHz default the states are stored at 40 kHz, and rigid3d's gear2 acceleration
    # line at 40.21 kHz (1.4e-4 m/s^2, 1.3e-5 in lumped) folds to 214 Hz = fm1 + fr2, 0.77 of
    # the 0.05 s record's 20 Hz bins from 1fm1 (1.2e-3 m/s^2): the 1fm1 peak read 6.8 % off.
    # Stored at 1.6 MHz the fm1 + fr2 line is the lumped one (5.5e-6, 5.7e-6 m/s^2) and 1fm1
    # 0.15 % off. At 25 kHz (stored at 100 kHz) no mode of either kind folds into the band
    # (docs/checks.md, "The rigid3d limit's 1fm1 line"; bench/bench_rigid3d_limit_aliasing.py).
    over = {
        "model.kind": kind,
        "solver.settle_time_s": 0.05,
        "solver.sample_rate_hz": LIMIT_SAMPLE_RATE_HZ,
        "shaft.intermediate.length_mm": 2500.0,
        "shaft.intermediate.gear_positions_mm": [85.0, 2164.0],
        "shaft.intermediate.bearing_positions_mm": [85.0, 2164.0],
    }
    for name in SHAFT_NAMES:
        over[f"shaft.{name}.diameter_mm"] = 1.0
    for gear in plant.gears:
        over[f"bearing.{gear.name}.axial_stiffness_n_m"] = 100.0 * gear.axial_stiffness_n_m
        over[f"bearing.{gear.name}.axial_damping_ns_m"] = 10.0 * gear.axial_damping_ns_m
        if gear.name in ("gear1", "gear4"):
            over[f"bearing.{gear.name}.tilt_stiffness_nm_rad"] = 100.0 * gear.tilt_stiffness_nm_rad
    return over


@pytest.mark.slow
def test_the_lumped_model_is_the_limit_of_massless_rigid_shafts_with_gears_on_their_seats(plant):
    # One step for both, 2.5e-6 s (the 1fm1 acceleration line is 5 % of 3fm1 and 6 % off its
    # converged value at the lumped default step), output at LIMIT_SAMPLE_RATE_HZ (why there:
    # _limit_overrides). Measured: TE 4.0e-5 and 3.2e-5 RMS apart; lines off lumped by 0.16 %
    # (1fm1), 0.04 %, 0.59 % (2-3 fm1), 0.78 %, 1.05 %, 0.44 % (1-3 fm2), hence 1.5 % for all.
    runs = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for kind in ("lumped", "rigid3d"):
            runs[kind] = simulate(
                load_config(overrides=_limit_overrides(plant, kind)), duration_s=0.05, time_step_s=2.5e-6
            )
    lumped, rigid = runs["lumped"], runs["rigid3d"]
    for run in (lumped, rigid):
        assert run.summary["aliasing"]["folded_modes"] == []
    for stage in (1, 2):
        te_l, te_r = lumped.signals[f"stage{stage}_te_m"], rigid.signals[f"stage{stage}_te_m"]
        assert np.sqrt(np.mean((te_r - te_l) ** 2)) < 1e-3 * np.sqrt(np.mean(te_l**2))
    peaks_l = {p["label"]: p["amplitude"] for p in lumped.summary["spectrum_peaks"]}
    peaks_r = {p["label"]: p["amplitude"] for p in rigid.summary["spectrum_peaks"]}
    for label in ("1fm1", "2fm1", "3fm1", "1fm2", "2fm2", "3fm2"):
        assert peaks_r[label] == pytest.approx(peaks_l[label], rel=0.015), label


def test_compiled_adapter_equals_the_python_one(plant):
    # The numba hot path (adapter and mesh closure in one call) against the Python reference
    # (shaft_adapted_function around connector_forces) at states about the loaded static one,
    # meshes in contact: gear 2 on a spin coordinate of its own (the intermediate body's second
    # gear), gear 3 on a stationary frame (a reduced shaft's node), face offsets on all, so every
    # term is in play. 1e-12 of the largest force: the compiled closure's own bound against the
    # Python one (user_forces/mesh_force_compiled.py), the map adds rounding only.
    from gearbox_mbs.models.mesh_connector import connector_forces
    from gearbox_mbs.models.rigid3d import gear_frames, node_coordinates
    from gearbox_mbs.models.rigid3d_coordinates_compiled import compiled_shaft_adapted_function

    frames = [f._replace(axial_offset_m=0.01 * (g + 1)) for g, f in enumerate(gear_frames(plant))]
    frames[3] = frames[3]._replace(stationary=True)
    body_slots, spin_slots, n = [0, 6, 6, 12], [3, 9, 18, 15], 19
    static, speeds = np.zeros(n), np.zeros(n)
    for g, (j, k) in enumerate(zip(body_slots, spin_slots)):
        sign = frames[g].spin_sign
        static[j : j + 4] = node_coordinates(plant.initial_positions, g, sign)[:4]
        speeds[j : j + 4] = node_coordinates(plant.speeds_rad_s, g, sign)[:4]
        static[k], speeds[k] = static[j + 3], speeds[j + 3]
    python = shaft_adapted_function(connector_forces(plant.meshes), frames, body_slots, spin_slots, n)
    compiled = compiled_shaft_adapted_function(plant.meshes, frames, body_slots, spin_slots, n)
    for _ in range(20):
        q = static + RNG.standard_normal(n) * 1e-6
        v = speeds + RNG.standard_normal(n) * 1e-2
        expected = np.array(python(q.tolist(), v.tolist()))
        assert np.max(np.abs(expected)) > 1e3  # in contact: the comparison is not of zeros
        assert np.allclose(compiled(q, v), expected, rtol=0.0, atol=1e-12 * np.max(np.abs(expected)))
