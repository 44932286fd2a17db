"""Craig-Bampton (Hurty) reduction of the housing's finite-element model with the bearing seats
as interfaces (docs/model.md, "Housing").

Each seat and each foot is a patch of nodes tied rigidly to a reference point with 6 degrees of
freedom (an RBE2 link: u = u_ref + theta_ref x (x - x_ref)). Fixed feet clamp their reference
point; elastic mounts are translational springs from it to the ground. The reduced coordinates
are the seats' 6 (ux, uy, uz, theta_x, theta_y, theta_z per seat, m and rad, in seat order),
then the amplitudes of the fixed-interface modes (m sqrt(kg) free: the modes are mass
normalised, so each modal mass is 1). Own implementation with scipy (sparse LU and eigsh);
Exudyn's FEMinterface is not used, so the reduction has no Exudyn in it and is checked against
a full sparse eigensolve of the same model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from gearbox_mbs.housing.fe import assemble
from gearbox_mbs.housing.mesh import HousingMesh


@dataclass(frozen=True)
class RigidPatch:
    """Nodes tied rigidly to a reference point: `nodes` indices, `point_m` (3,) m."""

    name: str
    nodes: np.ndarray
    point_m: np.ndarray


def rigid_link_matrix(mesh: HousingMesh, patches, clamped=()):
    """T (3 n, r) sparse: the full nodal displacements from the r remaining coordinates.

    The remaining coordinates are the displacements of the nodes in no patch (in node order),
    then 6 per patch of `patches` (u then theta of its reference point). Patches named in
    `clamped` are tied to a fixed reference point: their nodes do not move and they add no
    coordinates. Returns (T, first coordinate of each unclamped patch as a dict by name).
    """
    n = len(mesh.nodes)
    owner = np.full(n, -1)
    for p, patch in enumerate(patches):
        if len(patch.nodes) < 3:
            raise ValueError(f"patches: {patch.name} ties {len(patch.nodes)} nodes, at least 3 needed")
        if np.any(owner[patch.nodes] >= 0):
            raise ValueError(f"patches: {patch.name} shares nodes with {patches[owner[patch.nodes].max()].name}")
        owner[patch.nodes] = p
    free = np.nonzero(owner < 0)[0]
    rows = [(3 * free[:, None] + np.arange(3)).ravel()]
    cols = [np.arange(3 * len(free))]
    vals = [np.ones(3 * len(free))]
    start, column = {}, 3 * len(free)
    for patch in patches:
        if patch.name in clamped:
            continue
        start[patch.name] = column
        d = mesh.nodes[patch.nodes] - patch.point_m
        for node, (dx, dy, dz) in zip(patch.nodes, d):
            # u = u_ref + theta x d, row by row: (ux, uy, uz) over (u_ref, theta_x, theta_y, theta_z).
            link = np.array([[1, 0, 0, 0, dz, -dy], [0, 1, 0, -dz, 0, dx], [0, 0, 1, dy, -dx, 0]], dtype=float)
            r, c = np.nonzero(link)
            rows.append(3 * node + r)
            cols.append(column + c)
            vals.append(link[r, c])
        column += 6
    t = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(3 * n, column))
    return t, start


@dataclass(frozen=True)
class LinkedHousing:
    """The housing's FE model after the rigid links: M (kg), K (N/m) sparse (r, r) on the
    remaining coordinates, T (3 n, r) back to the nodes; per seat its first coordinate and its
    reference point (3,) m."""

    mesh: HousingMesh
    mass: sp.csr_matrix
    stiffness: sp.csr_matrix
    link: sp.csr_matrix
    seat_start: dict
    seat_names: tuple
    seat_points_m: dict


def linked_housing(mesh, material, seats, feet, mount_stiffness_n_m=None):
    """The FE model of `mesh` with `seats` and `feet` (RigidPatch lists) linked.

    material: (youngs_modulus_pa, poisson_ratio, density_kg_m3). mount_stiffness_n_m: None for
    fixed feet, else the stiffness (N/m) of each foot's mount in x, y and z.
    """
    if mount_stiffness_n_m is not None and not mount_stiffness_n_m > 0:
        raise ValueError(f"mount_stiffness_n_m = {mount_stiffness_n_m!r}: allowed > 0 N/m, or None for fixed feet")
    m_full, k_full = assemble(mesh, *material)
    clamped = {f.name for f in feet} if mount_stiffness_n_m is None else set()
    t, start = rigid_link_matrix(mesh, [*seats, *feet], clamped)
    mass = (t.T @ m_full @ t).tocsr()
    stiffness = (t.T @ k_full @ t).tolil()
    if mount_stiffness_n_m is not None:
        for foot in feet:
            for c in range(3):
                stiffness[start[foot.name] + c, start[foot.name] + c] += mount_stiffness_n_m
    seat_start = {s.name: start[s.name] for s in seats}
    points = {s.name: s.point_m for s in seats}
    return LinkedHousing(mesh, mass, stiffness.tocsr(), t, seat_start, tuple(s.name for s in seats), points)


@dataclass(frozen=True)
class ReducedHousing:
    """The Craig-Bampton housing. Coordinates: 6 per seat (seat order), then the modes.

    mass (kg, kg m, kg m^2), stiffness, damping (n, n) dense; fixed_interface_hz (modes,) Hz;
    basis (r, n): the linked model's coordinates from the reduced ones (LinkedHousing.link maps
    those to the nodes)."""

    linked: LinkedHousing
    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    basis: np.ndarray
    fixed_interface_hz: np.ndarray

    @property
    def seat_names(self):
        return self.linked.seat_names

    @property
    def interface_coordinates(self):
        return 6 * len(self.seat_names)

    def node_displacement_matrix(self, node):
        """(3, n): the displacement (m) of mesh node `node` per unit reduced coordinate."""
        rows = self.linked.link[3 * node : 3 * node + 3]
        return np.asarray(rows @ self.basis)


def interface_dofs(linked: LinkedHousing):
    """Indices of the seats' coordinates in the linked model, seat order, 6 each."""
    return np.concatenate([linked.seat_start[name] + np.arange(6) for name in linked.seat_names])


def craig_bampton(linked: LinkedHousing, max_modes, cutoff_hz, damping_ratio):
    """The reduced housing: constraint modes of the seats plus the fixed-interface modes below
    `cutoff_hz` (Hz), at most `max_modes` of them (None: all below the cutoff); modal damping
    `damping_ratio` (of critical, every mode of the reduced housing on its feet)."""
    b = interface_dofs(linked)
    i = np.setdiff1d(np.arange(linked.mass.shape[0]), b)
    k, m = linked.stiffness, linked.mass
    k_ii, k_ib = k[i][:, i].tocsc(), k[i][:, b]
    m_ii = m[i][:, i].tocsc()
    lu = sla.splu(k_ii)
    psi = -lu.solve(k_ib.toarray())
    limit = len(i) - 2 if max_modes is None else min(int(max_modes), len(i) - 2)
    w2, phi = np.zeros(0), np.zeros((len(i), 0))
    n_modes = min(limit, 40)
    shift_invert = sla.LinearOperator(k_ii.shape, lu.solve)
    while n_modes > 0:
        w2, phi = sla.eigsh(k_ii, k=n_modes, M=m_ii, sigma=0, which="LM", OPinv=shift_invert)
        order = np.argsort(w2)
        w2, phi = w2[order], phi[:, order]
        # Enough when the highest found lies above the cutoff or the cap is reached; else ask
        # for twice as many (the cutoff, not a count, selects the modes).
        if np.sqrt(np.abs(w2[-1])) / (2 * np.pi) > cutoff_hz or n_modes >= limit:
            break
        n_modes = min(limit, 2 * n_modes)
    keep = np.sqrt(np.abs(w2)) / (2 * np.pi) <= cutoff_hz
    w2, phi = w2[keep], phi[:, keep]
    basis = np.zeros((k.shape[0], len(b) + len(w2)))
    basis[b, np.arange(len(b))] = 1.0
    basis[np.ix_(i, np.arange(len(b)))] = psi
    basis[np.ix_(i, len(b) + np.arange(len(w2)))] = phi
    mass = basis.T @ (m @ basis)
    stiffness = basis.T @ (k @ basis)
    mass, stiffness = 0.5 * (mass + mass.T), 0.5 * (stiffness + stiffness.T)
    return ReducedHousing(
        linked,
        mass,
        stiffness,
        modal_damping(mass, stiffness, damping_ratio),
        basis,
        np.sqrt(np.abs(w2)) / (2 * np.pi),
    )


def modal_damping(mass, stiffness, damping_ratio):
    """C = M Phi diag(2 zeta omega) Phi^T M: every mode of (K, M) damped at `damping_ratio`
    of critical (Phi mass-normalised). mass, stiffness (n, n); returns (n, n)."""
    w2, phi = la.eigh(stiffness, mass)
    modal = 2.0 * damping_ratio * np.sqrt(np.clip(w2, 0.0, None))
    mp = mass @ phi
    return (mp * modal) @ mp.T


def natural_frequencies_hz(mass, stiffness, count=None):
    """The lowest `count` (all when None) natural frequencies (Hz) of dense (K, M)."""
    w2 = la.eigh(stiffness, mass, eigvals_only=True)
    f = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
    return f if count is None else f[:count]


def full_natural_frequencies_hz(linked: LinkedHousing, count):
    """The lowest `count` natural frequencies (Hz) of the linked model without any reduction
    (sparse shift-invert eigsh): the reference of the reduction's check."""
    k, m = linked.stiffness.tocsc(), linked.mass.tocsc()
    w2 = sla.eigsh(k, k=count, M=m, sigma=0, which="LM", return_eigenvectors=False)
    return np.sort(np.sqrt(np.abs(w2))) / (2 * np.pi)


def mass_decoupled(reduced: ReducedHousing) -> ReducedHousing:
    """`reduced` in coordinates whose mass matrix is block diagonal: the seats' 6 s coordinates
    unchanged, the modal amplitudes xi = eta + M_mb u_b (eta the fixed-interface modes', M_mb
    (r, 6 s) their mass coupling to the seats), so that M = diag(M_bb - M_bm M_mb, I).

    The same subspace of the linked model (the basis changes by S = [[I, 0], [-M_mb, I]],
    M' = S^T M S, K' = S^T K S, C' = S^T C S): every motion and every frequency is the
    reduced housing's. What it buys: the explicit solver factorizes the system mass matrix at
    every stage (the shafts' rigid bodies make it configuration-dependent), and the housing's
    block then costs the seats' (6 s)^3 instead of (6 s + r)^3 (docs/model.md, "Cost of the
    housed variants")."""
    b = reduced.interface_coordinates
    n = reduced.mass.shape[0]
    if n == b:
        return reduced
    s = np.eye(n)
    s[b:, :b] = -np.linalg.solve(reduced.mass[b:, b:], reduced.mass[b:, :b])  # M_mm = I up to round-off
    mass, stiffness, damping = (s.T @ x @ s for x in (reduced.mass, reduced.stiffness, reduced.damping))
    # Zero but for round-off (M_mm of mass-normalised modes is I to 1e-15): structural zeros for
    # the sparse solver.
    mass[b:, :b] = mass[:b, b:] = 0.0
    mass[b:, b:] = np.diag(np.diag(mass[b:, b:]))
    mass, stiffness, damping = (0.5 * (x + x.T) for x in (mass, stiffness, damping))
    return ReducedHousing(reduced.linked, mass, stiffness, damping, reduced.basis @ s, reduced.fixed_interface_hz)
