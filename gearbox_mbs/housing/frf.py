"""Force-to-acceleration frequency response functions of the linear housing (docs/model.md,
"Transfer paths of the housing").

The housing is linear: a force F(omega) e^{i omega t} on the seats gives the accelerations
H(omega) F(omega), H = -omega^2 O (K - omega^2 M + i omega C)^-1 B, with B putting each seat
force component on its seat's translation and O reading the output (an accelerometer axis, or a
seat's own translation for the collocated pairs of reciprocity). The reduced housing's H is
evaluated exactly by a dense solve per frequency; the unreduced linked model's (the check of the
reduction) by a sparse one, undamped.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from gearbox_mbs.housing.model import AXES
from gearbox_mbs.housing.reduction import LinkedHousing, ReducedHousing


def seat_force_name(seat: str, axis: str) -> str:
    """The result name of the force (N) the bearings put into `seat` along housing `axis`."""
    return f"seat_{seat}_force_{axis}_n"


def seat_force_inputs(seat_names, coordinates: int, seat_start=None):
    """(names, B): B (coordinates, 3 s) puts a unit force along x, y, z of each of the s seats
    `seat_names` on its translation; the seat's first coordinate is `seat_start[seat]` (default
    6 k for the k-th seat, the reduced housing's layout). names: ((seat, axis), ...) per column."""
    names, b = [], np.zeros((coordinates, 3 * len(seat_names)))
    for k, seat in enumerate(seat_names):
        start = 6 * k if seat_start is None else seat_start[seat]
        for a, axis in enumerate(AXES):
            b[start + a, len(names)] = 1.0
            names.append((seat, axis))
    return tuple(names), b


def accelerance(mass, stiffness, damping, inputs, outputs, freqs_hz):
    """H (f, o, i) complex, (m/s^2) per N: the acceleration of the o outputs per unit harmonic
    force on the i inputs at each of the f frequencies `freqs_hz` (Hz), of the linear system
    M a + C v + K q = B F. mass, stiffness, damping (n, n) dense (kg, N/m, N s/m in the
    coordinates' units); inputs B (n, i); outputs O (o, n) (output per unit coordinate)."""
    m, k, c = (np.asarray(x, dtype=float) for x in (mass, stiffness, damping))
    b, o = np.asarray(inputs, dtype=float), np.asarray(outputs, dtype=float)
    omegas = 2.0 * np.pi * np.atleast_1d(np.asarray(freqs_hz, dtype=float))
    out = np.empty((len(omegas), o.shape[0], b.shape[1]), dtype=complex)
    for j, w in enumerate(omegas):
        out[j] = -(w**2) * (o @ np.linalg.solve(k - w**2 * m + 1j * w * c, b))
    return out


def seat_force_frf(reduced: ReducedHousing, outputs, freqs_hz):
    """(names, H): H (f, o, 3 s) (m/s^2)/N of the reduced housing from each seat force component
    (names ((seat, axis), ...), seat order, x y z) to the outputs `outputs` (o, n) per unit
    reduced coordinate (accelerometer_matrix's A) at `freqs_hz` (f,) Hz, with the housing's
    modal damping."""
    names, b = seat_force_inputs(reduced.seat_names, reduced.mass.shape[0])
    return names, accelerance(reduced.mass, reduced.stiffness, reduced.damping, b, outputs, freqs_hz)


def seat_translation_outputs(reduced: ReducedHousing):
    """O (3 s, n): the seats' own translations x, y, z from the reduced coordinates, the
    collocated outputs of seat_force_frf's inputs (reciprocity: H is then symmetric)."""
    return seat_force_inputs(reduced.seat_names, reduced.mass.shape[0])[1].T


def full_seat_force_frf(linked: LinkedHousing, node_axes, freqs_hz):
    """H (f, o, 3 s) (m/s^2)/N of the unreduced, undamped linked model, the reference of the
    reduction: from each seat force component (seat_force_inputs order) to the acceleration of
    each (mesh node, axis) of `node_axes` at `freqs_hz` (f,) Hz; a real sparse LU per
    frequency. Undamped because the reduced housing's modal damping has no counterpart on the
    unreduced model (compare with the reduced housing's damping set to zero; away from the
    resonances 2 % damping changes H by about zeta^2, 4e-4, anyway)."""
    n = linked.mass.shape[0]
    _, b = seat_force_inputs(linked.seat_names, n, linked.seat_start)
    o = sp.vstack([linked.link[3 * node + AXES.index(axis)] for node, axis in node_axes]).tocsr()
    k, m = linked.stiffness.tocsc(), linked.mass.tocsc()
    omegas = 2.0 * np.pi * np.atleast_1d(np.asarray(freqs_hz, dtype=float))
    out = np.empty((len(omegas), o.shape[0], b.shape[1]), dtype=complex)
    for j, w in enumerate(omegas):
        lu = sla.splu((k - w**2 * m).tocsc(), permc_spec="MMD_AT_PLUS_A")  # symmetric: less fill
        out[j] = -(w**2) * (o @ lu.solve(b))
    return out
