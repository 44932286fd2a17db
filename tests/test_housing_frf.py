"""The housing's force-to-acceleration FRFs (docs/checks.md, "Transfer paths of the housing"):
exact against modal superposition, reciprocal for collocated pairs, and the reduced housing's
against the unreduced finite-element model's."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.linalg as la

from gearbox_mbs.housing.frf import (
    accelerance,
    full_seat_force_frf,
    seat_force_frf,
    seat_force_inputs,
    seat_translation_outputs,
)
from gearbox_mbs.housing.mesh import nearest_node
from gearbox_mbs.housing.model import accelerometer_matrix, reduced_housing
from gearbox_mbs.housing.reduction import full_natural_frequencies_hz, modal_damping
from tests.housing_cases import small_housing_spec


def _random_housing(seats=3, modes=5, damping_ratio=0.03, seed=4):
    """A stand-in for a ReducedHousing: 6 coordinates per seat plus `modes`, M and K symmetric
    positive definite with natural frequencies in the kHz range, modal damping."""
    rng = np.random.default_rng(seed)
    n = 6 * seats + modes
    a = rng.standard_normal((n, n))
    mass = a @ a.T / n + np.eye(n)
    b = rng.standard_normal((n, n))
    stiffness = (b @ b.T / n + np.eye(n)) * (2 * np.pi * 1000.0) ** 2
    return SimpleNamespace(
        seat_names=tuple(f"s{k}" for k in range(seats)),
        mass=mass,
        stiffness=stiffness,
        damping=modal_damping(mass, stiffness, damping_ratio),
    )


def test_frf_equals_modal_superposition():
    # With modal damping the modes decouple exactly: H = -w^2 sum_r o phi_r phi_r^T b /
    # (w_r^2 - w^2 + 2 i zeta w_r w), phi mass normalised. An independent route to the same
    # numbers (eigh instead of a solve per frequency): agreement to rounding, 1e-9 relative.
    zeta = 0.03
    h = _random_housing(damping_ratio=zeta)
    w2, phi = la.eigh(h.stiffness, h.mass)
    _, b = seat_force_inputs(h.seat_names, h.mass.shape[0])
    o = np.random.default_rng(7).standard_normal((4, h.mass.shape[0]))
    wr = np.sqrt(w2)
    freqs = np.array([50.0, *(wr[:3] / (2 * np.pi)), 3000.0])  # resonances included
    mine = accelerance(h.mass, h.stiffness, h.damping, b, o, freqs)
    for f, got in zip(freqs, mine):
        w = 2 * np.pi * f
        modal = (o @ phi) @ np.diag(1.0 / (w2 - w**2 + 2j * zeta * wr * w)) @ (phi.T @ b)
        assert np.max(np.abs(got + w**2 * modal)) < 1e-9 * np.max(np.abs(got))


def test_frf_is_reciprocal_for_collocated_pairs():
    # M, K, C symmetric: the acceleration of seat i along a per unit force at seat j along b
    # equals that of j along b per unit force at i along a (Maxwell-Betti), to rounding.
    h = _random_housing()
    _, frf = seat_force_frf(h, seat_translation_outputs(h), [120.0, 900.0, 2500.0])
    assert frf.shape == (3, 9, 9)
    for m in frf:
        assert np.max(np.abs(m - m.T)) < 1e-10 * np.max(np.abs(m))
        assert np.max(np.abs(m - np.diag(np.diag(m)))) > 1e-3 * np.max(np.abs(m))  # coupled: a real check


def test_quasi_static_limit_is_minus_omega_squared_times_compliance():
    # Far below the first mode H -> -w^2 O K^-1 B (the static compliance): 1 Hz against a
    # system whose modes are near 1 kHz, so the inertia term is about (f / f_r)^2 = 1e-6 of the
    # stiffness one and the damping term 2 zeta f / f_r = 6e-5 (tolerance 2e-4).
    h = _random_housing()
    _, b = seat_force_inputs(h.seat_names, h.mass.shape[0])
    o = seat_translation_outputs(h)
    got = accelerance(h.mass, h.stiffness, h.damping, b, o, [1.0])[0]
    static = -((2 * np.pi) ** 2) * o @ np.linalg.solve(h.stiffness, b)
    assert np.max(np.abs(got - static)) < 2e-4 * np.max(np.abs(static))


@pytest.fixture(scope="module")
def small_reduced():
    # The coarse box of the housing tests (45 mm elements, the default seats), fixed-interface
    # modes to 8 kHz: about 10 s to build, a few more for the sparse reference.
    spec = small_housing_spec(element_size_m=0.045, max_modes=None, cutoff_hz=8000.0)
    return spec, reduced_housing(spec)


@pytest.mark.slow
def test_real_housing_frf_is_reciprocal(small_reduced):
    _, reduced = small_reduced
    _, frf = seat_force_frf(reduced, seat_translation_outputs(reduced), [200.0, 700.0, 1500.0])
    for m in frf:
        assert np.max(np.abs(m - m.T)) < 1e-8 * np.max(np.abs(m))


@pytest.mark.slow
def test_reduced_frf_matches_the_full_finite_element_frf(small_reduced):
    # The unreduced linked model (every node's 3 displacements, about 3400 coordinates) solved
    # per frequency, both undamped, to the accelerometer above the intermediate shaft's front
    # seat. Below the first mode the only difference is the static completeness of the
    # Craig-Bampton basis: 1e-3 measured up to 450 Hz (tolerance 0.5 %). Between modes the
    # frequency error of the reduced modes (0.01-0.25 % with modes to 8 kHz) moves each
    # resonance a little: at least 8 % away from every full mode below 0.5 x the cutoff the
    # error measured 1.4 % at most (tolerance 3 %; 1 % holds only below the first mode).
    spec, reduced = small_reduced
    acc = next(a for a in spec.accelerometers if a.name == "intermediate_front")
    node, _ = nearest_node(reduced.linked.mesh, acc.point_m)
    _, matrix = accelerometer_matrix(reduced, [acc])
    undamped = replace(reduced, damping=np.zeros_like(reduced.damping))
    full_modes = full_natural_frequencies_hz(reduced.linked, 90)
    candidates = np.arange(100.0, 4000.0, 37.0)
    away = [f for f in candidates if np.min(np.abs(full_modes / f - 1)) > 0.08]
    freqs = np.array(away[:: max(1, len(away) // 12)])
    _, mine = seat_force_frf(undamped, matrix, freqs)
    full = full_seat_force_frf(reduced.linked, [(node, a) for a in acc.axes], freqs)
    error = np.linalg.norm(mine - full, axis=(1, 2)) / np.linalg.norm(full, axis=(1, 2))
    below = freqs < 0.9 * full_modes[0]
    assert below.any() and np.all(error[below] < 0.005), error
    assert np.all(error < 0.03), dict(zip(freqs, error))
