"""The Craig-Bampton housing against the unreduced finite-element model of the same geometry
(docs/checks.md, "Housing reduction")."""

from dataclasses import replace

import numpy as np
import pytest

from gearbox_mbs.housing.model import Accelerometer, accelerometer_matrix, housing_mesh, reduced_housing
from gearbox_mbs.housing.reduction import (
    RigidPatch,
    full_natural_frequencies_hz,
    natural_frequencies_hz,
    rigid_link_matrix,
)
from tests.housing_cases import small_housing_spec


@pytest.mark.slow
@pytest.mark.parametrize("mount_stiffness_n_m", [None, 1e8], ids=["fixed_feet", "elastic_mounts"])
def test_reduced_modes_within_2_percent_of_the_full_eigensolve(mount_stiffness_n_m):
    # The seats free (their 6 coordinates kept, nothing attached): the housing's own modes on
    # its feet, the reduction's weakest case. The reference is the full sparse eigenproblem of
    # the same linked model (scipy eigsh, shift-invert), so the only difference is the
    # truncation to 20 fixed-interface modes. Tolerance 2 % on the lowest 10 (the issue's).
    spec = small_housing_spec(mount_stiffness_n_m=mount_stiffness_n_m)
    reduced = reduced_housing(spec)
    full = full_natural_frequencies_hz(reduced.linked, 10)
    mine = natural_frequencies_hz(reduced.mass, reduced.stiffness, 10)
    assert np.max(np.abs(mine / full - 1)) < 0.02
    assert np.all(mine >= full * (1 - 1e-9))  # a Ritz reduction only ever stiffens


@pytest.mark.slow
def test_more_modes_converge_on_the_full_solve():
    few, many = (reduced_housing(small_housing_spec(max_modes=n)) for n in (6, 30))
    full = full_natural_frequencies_hz(many.linked, 8)
    error = [np.max(natural_frequencies_hz(r.mass, r.stiffness, 8) / full - 1) for r in (few, many)]
    assert error[1] < error[0]
    assert error[1] < 0.005


@pytest.mark.slow
def test_cutoff_frequency_limits_the_modes():
    reduced = reduced_housing(small_housing_spec(max_modes=30, cutoff_hz=2000.0))
    assert 0 < len(reduced.fixed_interface_hz) < 30
    assert reduced.fixed_interface_hz.max() <= 2000.0
    assert reduced.mass.shape == (reduced.interface_coordinates + len(reduced.fixed_interface_hz),) * 2
    assert reduced.interface_coordinates == 6 * len(reduced.seat_names)


@pytest.mark.slow
def test_modal_damping_ratio_of_every_mode():
    spec = small_housing_spec()
    reduced = reduced_housing(spec)
    w2, phi = np.linalg.eig(np.linalg.solve(reduced.mass, reduced.stiffness))
    phi = np.real(phi[:, np.argsort(np.real(w2))[:5]])
    omega = np.sqrt(np.sort(np.real(w2))[:5])
    modal_c = np.diag(phi.T @ reduced.damping @ phi) / np.diag(phi.T @ reduced.mass @ phi)
    assert modal_c / (2 * omega) == pytest.approx(np.full(5, spec.damping_ratio), rel=1e-6)


def test_rigid_seat_moves_its_patch_rigidly():
    # A unit rotation about x of a seat's reference point: every tied node moves by
    # theta x (x - x_ref), perpendicular to its arm, by the arm's length.
    spec = small_housing_spec()
    mesh = housing_mesh(spec)
    seat = spec.seats[0]
    nodes = np.nonzero(np.linalg.norm(mesh.nodes - seat.point_m, axis=1) <= seat.radius_m)[0]
    link, start = rigid_link_matrix(mesh, [RigidPatch(seat.name, nodes, np.array(seat.point_m))])
    q = np.zeros(link.shape[1])
    q[start[seat.name] + 3] = 1e-3
    u = (link @ q).reshape(-1, 3)[nodes]
    arm = mesh.nodes[nodes] - seat.point_m
    assert np.allclose(u, 1e-3 * np.cross([1.0, 0.0, 0.0], arm), atol=1e-15)
    assert np.allclose((link @ q).reshape(-1, 3)[np.setdiff1d(np.arange(len(mesh.nodes)), nodes)], 0.0)


@pytest.mark.slow
def test_accelerometer_rows_are_the_mode_shapes_at_its_node():
    spec = small_housing_spec()
    reduced = reduced_housing(spec)
    names, matrix = accelerometer_matrix(reduced, spec.accelerometers)
    assert names[:3] == [f"housing_{spec.seats[0].name}_acc_{a}_m_s2" for a in ("y", "z", "x")]
    assert matrix.shape == (3 * len(spec.accelerometers), reduced.mass.shape[0])
    # A rigid vertical translation of every seat with the modes at rest moves a sensor on the
    # end wall vertically by about as much (the constraint modes carry the wall along).
    q = np.zeros(reduced.mass.shape[0])
    q[2 : reduced.interface_coordinates : 6] = 1.0
    signal = matrix @ q
    assert signal[1] == pytest.approx(1.0, abs=0.2)


@pytest.mark.slow
def test_far_accelerometer_refused_by_name():
    spec = small_housing_spec()
    reduced = reduced_housing(spec)
    with pytest.raises(ValueError, match="accelerometers: floating at"):
        accelerometer_matrix(reduced, [Accelerometer("floating", (0.15, 0.18, 0.19), ("z",))])


def test_seat_patch_too_small_refused():
    spec = small_housing_spec()
    tiny = type(spec.seats[0])(spec.seats[0].name, spec.seats[0].point_m, 1e-4)
    with pytest.raises(ValueError, match=f"{tiny.name} ties"):
        reduced_housing(replace(spec, seats=(tiny, *spec.seats[1:])))


def _synthetic_reduced(seats=2, modes=5, seed=3):
    # A Craig-Bampton-shaped housing without a mesh: SPD mass with M_mm = I and a coupling
    # M_mb, stiffness block-diagonal (K_bm = 0, Omega^2 on the modes), modal damping, and a
    # random basis to the linked coordinates.
    from types import SimpleNamespace

    from gearbox_mbs.housing.reduction import ReducedHousing, modal_damping

    rng = np.random.default_rng(seed)
    b, n = 6 * seats, 6 * seats + modes
    coupling = 0.3 * rng.standard_normal((modes, b))
    m_bb = rng.standard_normal((b, b))
    mass = np.block([[m_bb @ m_bb.T + b * np.eye(b) + coupling.T @ coupling, coupling.T], [coupling, np.eye(modes)]])
    k_bb = rng.standard_normal((b, b))
    stiffness = np.zeros((n, n))
    stiffness[:b, :b] = 1e8 * (k_bb @ k_bb.T + b * np.eye(b))
    stiffness[b:, b:] = np.diag(1e8 * (1.0 + np.arange(modes)))
    linked = SimpleNamespace(seat_names=tuple(f"seat{k}" for k in range(seats)))
    basis = rng.standard_normal((3 * n, n))
    return ReducedHousing(linked, mass, stiffness, modal_damping(mass, stiffness, 0.02), basis, np.ones(modes))


def test_mass_decoupled_housing_is_the_same_housing_with_a_block_diagonal_mass():
    # The change of modal coordinates keeps the subspace: the same natural frequencies (1e-10:
    # two dense eigensolves of matrices of condition ~1e3), the same physical motion for the same
    # seat motion and modal state (basis' q' = basis S q'), the seats' coordinates untouched, and
    # a mass matrix whose seat-mode blocks are exact zeros (what the sparse solver exploits).
    from gearbox_mbs.housing.reduction import mass_decoupled

    reduced = _synthetic_reduced()
    decoupled = mass_decoupled(reduced)
    b = reduced.interface_coordinates
    assert np.all(decoupled.mass[b:, :b] == 0.0) and np.all(decoupled.mass[:b, b:] == 0.0)
    assert np.array_equal(decoupled.mass[b:, b:], np.diag(np.diag(decoupled.mass[b:, b:])))
    before = natural_frequencies_hz(reduced.mass, reduced.stiffness)
    assert natural_frequencies_hz(decoupled.mass, decoupled.stiffness) == pytest.approx(before, rel=1e-10)
    s = np.linalg.solve(reduced.basis.T @ reduced.basis, reduced.basis.T @ decoupled.basis)
    assert np.allclose(s[:b], np.eye(b, s.shape[1]), atol=1e-10)  # seat coordinates unchanged
    q = np.random.default_rng(4).standard_normal(reduced.mass.shape[0])
    energy = 0.5 * q @ decoupled.stiffness @ q
    assert energy == pytest.approx(0.5 * (s @ q) @ reduced.stiffness @ (s @ q), rel=1e-12)
    assert 0.5 * q @ decoupled.mass @ q == pytest.approx(0.5 * (s @ q) @ reduced.mass @ (s @ q), rel=1e-12)
    assert q @ decoupled.damping @ q == pytest.approx((s @ q) @ reduced.damping @ (s @ q), rel=1e-10)
