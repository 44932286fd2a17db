"""A flexible shaft as a Craig-Bampton reduced body in the housing (non-rotating) frame
(`[model] shaft_model = "reduced"`, the flexible variant's default; docs/model.md, "Reduced
shafts").

The full model is the beam of beam_shaft (Exudyn's `ObjectBeamGeometricallyExact` on the same
nodes) with each gear's mass, diametral and polar inertia added at its node, linearized by
Exudyn about the straight, unspun shaft: M and K over the nodes' [ux, uy, uz, theta_x, theta_y,
theta_z] (m, rad), theta_x the total spin (a rigid spin is in K's null space, so the linear
torsion holds for any spin angle) and theta_y, theta_z the housing-frame tilts (no spin in
them: that is why the reduced body is exact without a floating frame, docs/exudyn_notes.md).
Craig-Bampton (Craig and Bampton 1968): the interface is every coordinate of the gear, seat and
coupling nodes; the interior follows by the static constraint modes Psi = -K_ii^-1 K_ib plus
the fixed-interface modes Phi (K_ii, M_ii) up to a cutoff frequency; T = [[I, 0], [Psi, Phi]],
M_r = T^T M T, K_r = T^T K T. The spin's gyroscopic coupling, Omega times M's spin block
(the beam's polar inertia as its elements interpolate the rotations, plus the gears') placed
skew on (theta_y, theta_z), the gyroscopic matrix consistent with the beam's own mass matrix,
reduced the same way, is the body's damping matrix (skew: it does no work), at the operating
speed.

Pure numpy except `beam_matrices`, which asks Exudyn for the beam's linearization.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gearbox_mbs.beam_shaft import ShaftGeometry, add_beam_shaft

NODE_DOF = 6
SPIN = 3


def beam_matrices(geometry: ShaftGeometry, youngs_modulus_pa, poisson_ratio, density_kg_m3):
    """(M, K) (6 n x 6 n, SI) of the bare beam of `geometry` (beam_shaft.add_beam_shaft alone in
    an Exudyn system) linearized by Exudyn about the straight, unspun shaft; node coordinates
    [ux, uy, uz, theta_x, theta_y, theta_z], nodes along the shaft."""
    from gearbox_mbs.exudyn_import import ComputeLinearizedSystem, exu

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    beam = add_beam_shaft(mbs, geometry, youngs_modulus_pa, poisson_ratio, density_kg_m3)
    mbs.Assemble()
    m, k = (np.asarray(x, dtype=float) for x in ComputeLinearizedSystem(mbs)[:2])
    order = [mbs.GetNodeODE2Index(n) + c for n in beam.nodes for c in range(NODE_DOF)]
    return m[np.ix_(order, order)], k[np.ix_(order, order)]


@dataclass(frozen=True)
class ReducedShaft:
    """A Craig-Bampton shaft. `interface`: (full-model node index, its node coordinates kept)
    per interface node, in their order in the reduced coordinates (b of them in all),
    `transform` T (6 n, b + r) from reduced to full coordinates, `mass`, `stiffness`,
    `gyroscopic` (b + r, b + r) per unit
    spin rate (N m s/rad per rad/s: multiply by Omega), `mode_frequencies_hz` (r,) of the kept
    fixed-interface modes, `full_mass`, `full_stiffness` the full model's."""

    interface: tuple
    transform: np.ndarray
    mass: np.ndarray
    stiffness: np.ndarray
    gyroscopic: np.ndarray
    mode_frequencies_hz: np.ndarray
    full_mass: np.ndarray
    full_stiffness: np.ndarray

    @property
    def interface_coordinates(self) -> int:
        return sum(len(c) for _, c in self.interface)

    @property
    def modes(self) -> int:
        return self.mass.shape[0] - self.interface_coordinates

    def reduced_from_full(self, u) -> np.ndarray:
        """Reduced coordinates (b + r,) that best represent full coordinates `u` (6 n,): the
        interface's own, the modes' amplitudes by least squares (exact for u = T q)."""
        q, *_ = np.linalg.lstsq(self.transform, np.asarray(u, dtype=float), rcond=None)
        return q


def craig_bampton(m, k, interface, cutoff_hz, gyroscopic=None) -> ReducedShaft:
    """The ReducedShaft of full matrices M, K (6 n x 6 n, SI) with the interface `interface`
    ((node index, node coordinates) pairs, e.g. (4, (0, 1, 2, 3, 4, 5)) for a gear node or
    (0, (0, 1, 2)) for a seat node), the fixed-interface modes below `cutoff_hz` (Hz) kept
    (mass-normalized), `gyroscopic` (6 n x 6 n per unit spin rate) reduced alongside (default
    zero)."""
    m, k = np.asarray(m, dtype=float), np.asarray(k, dtype=float)
    n = m.shape[0]
    b = [NODE_DOF * node + c for node, coordinates in interface for c in coordinates]
    i = [j for j in range(n) if j not in set(b)]
    psi = -np.linalg.solve(k[np.ix_(i, i)], k[np.ix_(i, b)])
    from scipy.linalg import eigh

    w2, phi = eigh(k[np.ix_(i, i)], m[np.ix_(i, i)])
    freq = np.sqrt(np.clip(w2, 0.0, None)) / (2 * math.pi)
    keep = freq < cutoff_hz
    phi, freq = phi[:, keep], freq[keep]
    t = np.zeros((n, len(b) + phi.shape[1]))
    t[b, : len(b)] = np.eye(len(b))
    t[np.ix_(i, range(len(b)))] = psi
    t[np.ix_(i, range(len(b), t.shape[1]))] = phi
    g = np.zeros_like(m) if gyroscopic is None else np.asarray(gyroscopic, dtype=float)
    return ReducedShaft(tuple(interface), t, t.T @ m @ t, t.T @ k @ t, t.T @ g @ t, freq, m, k)


def shaft_with_gears(geometry: ShaftGeometry, material, gears):
    """(M, K, G) (6 n x 6 n) of the beam of `geometry` in `material` (E Pa, nu, rho kg/m^3) with
    the rigid `gears` added at their nodes: [(layout gear index, mass kg, polar kg m^2,
    diametral kg m^2)] (beam_shaft.shaft_layout's node of each gear position); G per unit spin
    rate, consistent with M: its spin block (the beam's polar inertia as its elements
    interpolate the rotations, plus the gears') placed skew on the tilts."""
    e, nu, rho = material
    m, k = beam_matrices(geometry, e, nu, rho)
    for node, mass, j_p, j_d in gears:
        base = NODE_DOF * int(node)
        for c in range(3):
            m[base + c, base + c] += mass
        m[base + SPIN, base + SPIN] += j_p
        m[base + 4, base + 4] += j_d
        m[base + 5, base + 5] += j_d
    spin = np.arange(SPIN, m.shape[0], NODE_DOF)
    # H_y = J_d theta_y' + J_p Omega theta_z, H_z = J_d theta_z' - J_p Omega theta_y, with the
    # polar inertia J_p the spin block of M (node to node).
    g = np.zeros_like(m)
    g[np.ix_(spin + 1, spin + 2)] = m[np.ix_(spin, spin)]
    g[np.ix_(spin + 2, spin + 1)] = -m[np.ix_(spin, spin)]
    return m, k, g
