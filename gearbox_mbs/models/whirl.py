"""Whirl of a spinning linear system in the stationary (housing) frame (docs/model.md, "Whirl
in the stationary frame"), numpy and scipy only.

The system is M q'' + (C + G) q' + K q = 0 with G the gyroscopic matrix (skew: it does no
work). Its undamped gyroscopic modes are the eigenvalues lambda = +-i omega of the first-order
matrix [[0, I], [-M^-1 K, -M^-1 G]]: purely imaginary for M positive definite, K positive
semi-definite and G skew (Meirovitch 1974), so each gives a frequency omega / 2 pi and a
complex shape x.

A mode's whirl: for each pair (a, b) of housing-frame coordinates of a spinning part (its
centre's two radial translations, or its tilts about the same two axes), the orbit
Re((a, b) e^{i omega t}) turns about the spin axis at the time-averaged rate
a b' - b a' = -omega Im(conj(a) b). Summed over the pairs, each weighted by its mass matrix
diagonal entry and signed by the spin's sense, over the mode's whole diagonal-weighted
amplitude sum(M_ii |x_i|^2):

    kappa = sum_pairs w s (-2 Im(conj(a) b)) / sum_i M_ii |x_i|^2,   -1 <= kappa <= 1,

+1 for a circular forward whirl carrying the whole mode, -1 for a circular backward whirl, 0
for a straight-line (planar) orbit or a mode without lateral motion (torsional, axial). A
mode is a forward whirl for kappa >= WHIRL_MIN, a backward whirl for kappa <= -WHIRL_MIN,
otherwise not a whirl mode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gearbox_mbs.models.base import first_order_system
from gearbox_mbs.models.modes import RIGID_SHAPE_SHARE, rigid_body_basis, rigid_share

# |kappa| below this is not a whirl: a flat ellipse of axis ratio 1:10 carrying the whole mode
# gives 0.198, so a whirl mode circulates at least that much of its amplitude.
WHIRL_MIN = 0.2
FORWARD, BACKWARD, NONE = "forward", "backward", "none"


@dataclass(frozen=True)
class WhirlPair:
    """Two coordinates (indices `a`, `b` of q) of a spinning part in the housing frame: its
    radial translations along, or its tilts about, two axes with a x b along the spin axis;
    `spin_sign` +1 when the part spins about +(a x b), -1 about -(a x b)."""

    a: int
    b: int
    spin_sign: float


@dataclass(frozen=True)
class StationaryLinearization:
    """A linearization in the housing frame: `mass`, `stiffness`, `damping` (n, n) SI, the
    physical damping only (symmetric), `gyroscopic` (n, n) N m s/rad or N s/m, skew, at the
    operating spins, `pairs` (WhirlPair, ...) the spinning parts' coordinates."""

    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    gyroscopic: np.ndarray
    pairs: tuple


@dataclass(frozen=True)
class GyroscopicModes:
    """Undamped gyroscopic modes, ascending: `frequencies_hz` (p,), `shapes` (n, p) complex,
    `whirl_ratio` (p,) kappa (module docstring), `whirl` (p,) FORWARD, BACKWARD or NONE."""

    frequencies_hz: np.ndarray
    shapes: np.ndarray
    whirl_ratio: np.ndarray
    whirl: tuple


def whirl_ratios(shapes, mass, pairs) -> np.ndarray:
    """kappa (p,) of the complex mode shapes `shapes` (n, p) with mass matrix `mass` (n, n)
    and the spinning coordinates `pairs` (WhirlPair): the signed share of each mode's
    diagonal-weighted amplitude that circulates with the spin (module docstring)."""
    x = np.asarray(shapes, dtype=complex)
    w = np.diag(np.asarray(mass, dtype=float))
    total = (w[:, None] * np.abs(x) ** 2).sum(axis=0)
    turning = np.zeros(x.shape[1])
    for p in pairs:
        # Both coordinates of a pair carry the same inertia (an axisymmetric part).
        weight = 0.5 * (w[p.a] + w[p.b])
        turning += weight * p.spin_sign * (-2.0 * np.imag(np.conj(x[p.a]) * x[p.b]))
    return np.divide(turning, total, out=np.zeros_like(turning), where=total > 0)


def whirl_label(kappa: float) -> str:
    """FORWARD, BACKWARD or NONE for a whirl ratio kappa (WHIRL_MIN)."""
    return FORWARD if kappa >= WHIRL_MIN else BACKWARD if kappa <= -WHIRL_MIN else NONE


def gyroscopic_modes(mass, stiffness, gyroscopic, pairs=(), min_hz=0.1) -> GyroscopicModes:
    """The undamped gyroscopic modes of M q'' + G q' + K q = 0 (M, K, G (n, n) SI, G skew),
    ascending in frequency, each with its whirl (module docstring). Rigid-body modes (shape in
    K's null space, as models.modes) and frequencies below `min_hz` Hz are left out."""
    m, k, g = (np.asarray(x, dtype=float) for x in (mass, stiffness, gyroscopic))
    lam, vec = np.linalg.eig(first_order_system(m, k, g))
    x = vec[: len(m)]
    up = lam.imag > 2 * math.pi * min_hz
    elastic = rigid_share(x, rigid_body_basis(k)) < RIGID_SHAPE_SHARE
    keep = np.nonzero(up & elastic)[0]
    keep = keep[np.argsort(lam.imag[keep])]
    shapes = x[:, keep]
    kappa = whirl_ratios(shapes, m, pairs)
    return GyroscopicModes(lam.imag[keep] / (2 * math.pi), shapes, kappa, tuple(whirl_label(float(c)) for c in kappa))


def largest_real_part(mass, stiffness, gyroscopic) -> float:
    """max |Re lambda| / |lambda| over the non-zero eigenvalues of the undamped gyroscopic
    system (0 for a conservative one: its eigenvalues are purely imaginary)."""
    lam = np.linalg.eigvals(first_order_system(mass, stiffness, gyroscopic))
    size = np.abs(lam)
    big = size > 1e-6 * size.max()
    return float(np.max(np.abs(lam.real[big]) / size[big]))
