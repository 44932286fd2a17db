"""Whirl in the stationary frame (docs/checks.md, "Campbell of the 3D kinds in the housing
frame"): the gyroscopic linearization against a closed-form rotor and against Exudyn's own
rotating-frame linearization, the whirl labels, and the 3D kinds' stationary matrices."""

import dataclasses
import math

import numpy as np
import pytest

from gearbox_mbs.config import load_config
from gearbox_mbs.models.kinds import variant
from gearbox_mbs.models.modes import tangent_mesh_stiffness_n_m, undamped_frequencies_hz
from gearbox_mbs.models.whirl import (
    BACKWARD,
    FORWARD,
    NONE,
    WhirlPair,
    gyroscopic_modes,
    largest_real_part,
    whirl_ratios,
)
from gearbox_mbs.plant import gearbox_plant
from gearbox_mbs.topology import DRIVER

# A disc midway between two bearings a = 0.1 m either side: tilt and translation decouple; the
# tilt stiffness is 2 k a^2. J_p / J_d = 1.6 (a thick disc), so the gyroscopic split is large.
DISC = {"mass": 10.0, "polar": 0.08, "diametral": 0.05, "bearing": 2.0e6, "half_span": 0.1}


def _disc_rotor(spin_rad_s):
    """The disc as an Exudyn rigid body (shaft along X, Rxyz node) on two Cartesian seat
    springs to the ground, spinning at `spin_rad_s`. Returns (support, node)."""
    from types import SimpleNamespace

    from gearbox_mbs.exudyn_import import (
        MarkerBodyPosition,
        NodeRigidBodyRxyz,
        ObjectConnectorCartesianSpringDamper,
        ObjectGround,
        ObjectRigidBody,
        exu,
    )

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    node = mbs.AddNode(
        NodeRigidBodyRxyz(
            referenceCoordinates=[0.0] * 6,
            initialCoordinates=[0.0, 0.0, 0.0, 0.7, 0.0, 0.0],
            initialVelocities=[0.0, 0.0, 0.0, spin_rad_s, 0.0, 0.0],
        )
    )
    j_p, j_d = DISC["polar"], DISC["diametral"]
    body = mbs.AddObject(ObjectRigidBody(nodeNumber=node, mass=DISC["mass"], inertia=[j_p, j_d, j_d, 0, 0, 0]))
    ground = mbs.AddObject(ObjectGround())
    k = DISC["bearing"]
    for s in (-DISC["half_span"], DISC["half_span"]):
        markers = [mbs.AddMarker(MarkerBodyPosition(bodyNumber=b, localPosition=[s, 0, 0])) for b in (ground, body)]
        # Light seat damping: it must stay out of the gyroscopic matrix.
        spring = ObjectConnectorCartesianSpringDamper(markerNumbers=markers, stiffness=[k] * 3, damping=[5.0] * 3)
        mbs.AddObject(spring)
    mbs.Assemble()
    return SimpleNamespace(sc=sc, mbs=mbs), node


def _linearize(support):
    m, k, c = support.mbs.ComputeLinearizedSystem()[:3]
    return (np.asarray(x, dtype=float) for x in (m, k, c))


def _closed_form_tilt_whirl(spin):
    """(forward, backward) rad/s: the roots of omega^2 -+ (J_p/J_d) Omega omega - k_t/J_d = 0."""
    r = DISC["polar"] / DISC["diametral"] * spin
    w2 = 2 * DISC["bearing"] * DISC["half_span"] ** 2 / DISC["diametral"]
    root = math.sqrt(r * r + 4 * w2)
    return (r + root) / 2, (-r + root) / 2


def _disc_modes(spin):
    from gearbox_mbs.models.stationary import stationary_linearization

    support, node = _disc_rotor(spin)
    st = stationary_linearization(support, _linearize, [[node]])
    return st, gyroscopic_modes(st.mass, st.stiffness, st.gyroscopic, st.pairs)


def _tilt_modes(modes, base=0):
    # The tilt modes: their shape lies in the tilts (coordinates 4, 5 of the node).
    x = np.abs(modes.shapes)
    return [j for j in range(x.shape[1]) if x[base + 4 : base + 6, j].sum() > 0.99 * x[:, j].sum()]


@pytest.mark.parametrize("spin", [150.0, 600.0, -600.0])
def test_disc_whirl_frequencies_match_the_closed_form(spin):
    """Forward and backward tilt whirl of the disc within 1e-6 of the closed form (the
    eigen-solve is exact to round-off), the forward one whirling with the spin (kappa = +1:
    a circular orbit), whichever way the disc spins."""
    _, modes = _disc_modes(spin)
    tilt = _tilt_modes(modes)
    assert len(tilt) == 2
    forward, backward = _closed_form_tilt_whirl(abs(spin))
    f = sorted(modes.frequencies_hz[tilt])
    assert f[1] == pytest.approx(forward / (2 * math.pi), rel=1e-6)
    assert f[0] == pytest.approx(backward / (2 * math.pi), rel=1e-6)
    by_frequency = {modes.whirl[j]: modes.frequencies_hz[j] for j in tilt}
    assert by_frequency[FORWARD] > by_frequency[BACKWARD]
    assert all(abs(abs(modes.whirl_ratio[j]) - 1) < 1e-9 for j in tilt)


def test_disc_stationary_whirl_is_exudyns_rotating_frame_whirl_shifted_by_the_spin():
    """Exudyn's own linearization of the spinning disc (not at rest: its tilts turn with the
    spin, with the rotating frame's Coriolis and centrifugal terms) sees the forward whirl at
    omega_f - Omega and the backward one at omega_b + Omega (isotropic rotor): an independent
    check of the gyroscopic matrix's size and sign against Exudyn's rigid-body equations
    (1e-6: both eigen-solves are exact to round-off)."""
    spin = 600.0
    support, _ = _disc_rotor(spin)
    m, k, c = _linearize(support)
    rotating = gyroscopic_modes(m, k, c - (c + c.T) / 2)  # Exudyn's skew part: the frame's Coriolis terms
    _, modes = _disc_modes(spin)
    f_rot = rotating.frequencies_hz[_tilt_modes(rotating)]
    by = {modes.whirl[j]: modes.frequencies_hz[j] for j in _tilt_modes(modes)}
    expected = sorted([abs(by[FORWARD] - spin / (2 * math.pi)), by[BACKWARD] + spin / (2 * math.pi)])
    assert np.allclose(sorted(f_rot), expected, rtol=1e-6)


def test_the_split_grows_with_speed_as_the_closed_form_says():
    """omega_f - omega_b = (J_p / J_d) Omega exactly (the two roots' difference), the forward
    branch rising and the backward falling with speed."""
    speeds = [0.0, 200.0, 400.0, 800.0]
    forward, backward = [], []
    for spin in speeds[1:]:
        _, modes = _disc_modes(spin)
        by = {modes.whirl[j]: modes.frequencies_hz[j] for j in _tilt_modes(modes)}
        forward.append(by[FORWARD])
        backward.append(by[BACKWARD])
        ratio = DISC["polar"] / DISC["diametral"]
        assert 2 * math.pi * (by[FORWARD] - by[BACKWARD]) == pytest.approx(ratio * spin, rel=1e-6)
    assert np.all(np.diff(forward) > 0) and np.all(np.diff(backward) < 0)


def test_the_disc_gyroscopic_matrix_is_skew_and_the_eigenvalues_imaginary():
    st, _ = _disc_modes(600.0)
    g = st.gyroscopic
    assert np.array_equal(g, -g.T) and g[4, 5] == pytest.approx(DISC["polar"] * 600.0, rel=1e-12)
    assert largest_real_part(st.mass, st.stiffness, st.gyroscopic) < 1e-10
    # The seat dampers stay in the damping, symmetric; nothing of the spin in them.
    assert np.allclose(st.damping, st.damping.T, rtol=0, atol=1e-12)


def test_whirl_ratio_of_synthetic_orbits():
    """kappa: +1 for a circular orbit turning with the spin, -1 against it, 0 on a line, the
    sign following the spin's sense; a mode with half its amplitude outside the pair, +0.5."""
    m = np.eye(3)
    with_spin = [WhirlPair(0, 1, 1.0)]
    shapes = np.array([[1, 1, 1, 1], [-1j, 1j, 0.5, -1j], [0, 0, 0, np.sqrt(2)]])
    kappa = whirl_ratios(shapes, m, with_spin)
    assert kappa == pytest.approx([1.0, -1.0, 0.0, 0.5])
    assert whirl_ratios(shapes, m, [WhirlPair(0, 1, -1.0)]) == pytest.approx([-1.0, 1.0, 0.0, -0.5])


@pytest.fixture(scope="module")
def rigid3d_plant():
    return gearbox_plant(load_config(None, None, {"model.kind": "rigid3d"}))


def _stiffness(plant):
    return [tangent_mesh_stiffness_n_m(m) for m in plant.meshes]


@pytest.mark.slow
def test_rigid3d_at_rest_has_its_non_spinning_modes(rigid3d_plant):
    """With every speed zero there is no gyroscopic matrix and no rotating-frame term: the
    stationary linearization's modes (first-order gyroscopic eigen-solve, spins at psi0 = 0)
    equal the kind's existing linearization's undamped modes (generalized eigen-solve) within
    1e-9 (round-off of two solvers)."""
    plant = dataclasses.replace(rigid3d_plant, speeds_rad_s=np.zeros_like(rigid3d_plant.speeds_rad_s))
    chosen = variant(plant)
    k = _stiffness(plant)
    st = chosen.stationary_matrices(plant, k)
    assert not np.any(st.gyroscopic)
    modes = gyroscopic_modes(st.mass, st.stiffness, st.gyroscopic, st.pairs)
    m, kk, _ = chosen.linearized_matrices(plant, k)
    existing = undamped_frequencies_hz(m, kk)
    assert modes.frequencies_hz == pytest.approx(existing, rel=1e-9)
    assert set(modes.whirl) == {NONE}


@pytest.mark.slow
def test_rigid3d_gyroscopic_matrix_is_skew_and_its_whirl_pairs_split_the_right_way(rigid3d_plant):
    """At the operating speed and at twice it: G skew, C symmetric, the undamped eigenvalues
    imaginary (1e-9 of |lambda|: round-off), and each forward whirl mode above its backward
    partner with the gap growing with speed (the closed form's sign)."""
    chosen = variant(rigid3d_plant)
    config = rigid3d_plant.config
    rpm = float(rigid3d_plant.speeds_rad_s[DRIVER]) * 30 / math.pi
    gaps = []
    for factor in (1.0, 2.0):
        plant = gearbox_plant(config, input_speed_rad_s=factor * rpm * math.pi / 30)
        st = chosen.stationary_matrices(plant, _stiffness(plant))
        assert np.array_equal(st.gyroscopic, -st.gyroscopic.T) and np.any(st.gyroscopic)
        assert np.allclose(st.damping, st.damping.T, rtol=1e-12, atol=0)
        assert largest_real_part(st.mass, st.stiffness, st.gyroscopic) < 1e-9
        modes = gyroscopic_modes(st.mass, st.stiffness, st.gyroscopic, st.pairs)
        pairs = [
            (modes.frequencies_hz[j], modes.frequencies_hz[j + 1])
            for j in range(len(modes.whirl) - 1)
            if (modes.whirl[j], modes.whirl[j + 1]) == (BACKWARD, FORWARD)
        ]
        assert pairs, modes.whirl
        gaps.append(pairs[0][1] - pairs[0][0])
    assert gaps[1] > gaps[0] > 0


@pytest.mark.slow
def test_reduced_shaft_whirl_matches_the_full_beam():
    """The flexible kind at four times its operating speed (a larger split): the Craig-Bampton
    shaft's gyroscopic modes below 5 kHz within 0.5 % of the full beam's (the reduction's
    target; measured 0.09 %), with the same whirl label each (its G is the beam's, reduced)."""
    modes = {}
    for shaft_model in ("reduced", "beam"):
        config = load_config(None, None, {"model.kind": "flexible", "model.shaft_model": shaft_model})
        plant = gearbox_plant(config, input_speed_rad_s=4 * 202 * math.pi / 30)
        st = variant(config).stationary_matrices(plant, _stiffness(plant))
        modes[shaft_model] = gyroscopic_modes(st.mass, st.stiffness, st.gyroscopic, st.pairs)
    beam, reduced = modes["beam"], modes["reduced"]
    n = int(np.count_nonzero(beam.frequencies_hz < 5000.0))
    assert reduced.frequencies_hz[:n] == pytest.approx(beam.frequencies_hz[:n], rel=0.005)
    assert reduced.whirl[:n] == beam.whirl[:n] and {FORWARD, BACKWARD} <= set(beam.whirl[:n])
