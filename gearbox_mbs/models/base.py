"""The one interface between the solver and a multibody variant, numpy only (config and the
command line check a kind without importing Exudyn).

A variant is a module that provides

- `build(plant, output_period_s)` -> a built model with `mbs`, `plant`, `exudyn_index` (18,) and
  optionally `exudyn_sign` (18,) (plant = sign x Exudyn);
- `linearized_matrices(plant, mesh_stiffness_n_m=None)` -> (M, K, C), each (n, n) in SI units,
  at the operating point, each mesh at its table's largest stiffness or at `mesh_stiffness_n_m`
  (N/m, one per mesh);
- `outputs(model)` -> ModelOutputs, its stored states in plant terms;
- optionally `stationary_matrices(plant, mesh_stiffness_n_m=None)` -> models.whirl's
  StationaryLinearization: the linearization in the housing frame with the spinning parts'
  gyroscopic matrix (the 3D kinds; models.kinds.Variant gives a kind without it G = 0).

`ModelKind` holds a kind's static facts; `gearbox_mbs.models.kinds.variant` is the one place that
reads `[model] kind` and `[housing] enabled` and hands out the variant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class ModelOutputs:
    """A run's stored states in plant terms, on the sensor grid `t` (n,) s.

    `q`, `v` (n, 18): plant coordinates of the gear centres and rotors and their rates;
    `mesh_q`, `mesh_v` (n, 18): the same with each gear's x, y, z at the point its mesh force
    acts (what the mesh closure sees; equal to q, v for the lumped model); `accelerations`
    (n, 18) or None (then simulation.output_accelerations computes them from the lumped forces:
    for the gear centres' translations, the sensors, exact in any variant whose gear node is the
    gear's centre of mass, m a = F with the bearings' and the mesh closure's forces);
    `kinetic_energy_j` (n,) or None (then 1/2 m v^2 of the diagonal plant masses);
    `extra_stored_j`, `extra_loss_w` (n,) or None: stored energy and dissipated power of the
    variant's elements beyond the lumped bearings and shafts; `extra`: further coordinates kept
    in the result, name (with unit) -> (n, k) array; `signals`: further output signals, name
    (with unit) -> (n,) array (the housing accelerometers); `stage_sensors`: the (stage 1,
    stage 2) signals for spectra when not the gear-centre ones; `acceleration_offset` (n, 18)
    m/s^2 or None: added to the force-over-mass accelerations, the share of the bearing forces
    that the moving seats carry (k q_seat + c v_seat over the gear mass) when the bearings sit
    on a housing instead of the ground."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    mesh_q: np.ndarray
    mesh_v: np.ndarray
    accelerations: np.ndarray | None = None
    kinetic_energy_j: np.ndarray | None = None
    extra_stored_j: np.ndarray | None = None
    extra_loss_w: np.ndarray | None = None
    extra: dict = field(default_factory=dict)
    signals: dict = field(default_factory=dict)
    stage_sensors: tuple | None = None
    acceleration_offset: np.ndarray | None = None

    def select(self, mask) -> ModelOutputs:
        """The same outputs at the samples `mask` selects (boolean or index array)."""
        named = ("extra", "signals", "stage_sensors")
        pick = {k: (None if x is None else x[mask]) for k, x in vars(self).items() if k not in named}
        return ModelOutputs(
            **pick,
            extra={k: x[mask] for k, x in self.extra.items()},
            signals={k: x[mask] for k, x in self.signals.items()},
            stage_sensors=self.stage_sensors,
        )


@dataclass(frozen=True)
class ModelKind:
    """One kind's static facts. `module`, `housed_module`: dotted names of the variant modules
    on the ground and on the housing (None: the kind cannot sit on the housing);
    `end_of_step_accelerations`: whether the solver must store accelerations (outputs reads
    them); `accuracy_all_modes`: the step's accuracy bound applies to every mode (True) or to
    the modes the stored states resolve, below their Nyquist frequency (False: a stiff mode
    above it only has to be stable, docs/model.md, "The rigid3d variant"); `sparse_mass_matrix`:
    the explicit solver factorizes the mass matrix with Exudyn's sparse solver (a beam's banded
    mass matrix, configuration-dependent and so factorized at every stage: docs/exudyn_notes.md);
    `keeps_all_modes`: every linearized mode is a mode of the drive train worth listing (the
    lumped model's 17); False: a Campbell diagram keeps those below twice the highest order line
    (tilts and beam elements reach far above); `has_reference_model`: the independent 18-DoF
    reference describes this kind (validate);
    `continues_from_plant_state`: a run restarts completely from the 18 plant coordinates of an
    earlier one (a bifurcation continuation); `cost_per_step`, `cost_per_simulated_s`: its cost
    relative to lumped (bench/bench_model_kinds.py, bench/bench_flexible_cost.py), which orders a
    sweep's cases longest first."""

    name: str
    module: str
    housed_module: str | None = None
    end_of_step_accelerations: bool = False
    accuracy_all_modes: bool = True
    sparse_mass_matrix: bool = False
    keeps_all_modes: bool = False
    has_reference_model: bool = False
    continues_from_plant_state: bool = False
    cost_per_step: float = 1.0
    cost_per_simulated_s: float = 1.0


def first_order_system(m, k, c) -> np.ndarray:
    """[[0, I], [-M^-1 K, -M^-1 C]] (2n, 2n), 1/s and 1/s^2, of the second-order system
    M q'' + C q' + K q = 0 with M, K, C (n, n) in SI units. A diagonal M is inverted entry by
    entry (exact), any other with its LU factorization."""
    m, k, c = (np.asarray(x, dtype=float) for x in (m, k, c))
    n = len(m)
    if np.count_nonzero(m - np.diag(np.diag(m))) == 0:
        inv_diag = (1.0 / np.diag(m))[:, None]
        lower = np.hstack([-inv_diag * k, -inv_diag * c])
    else:
        inv = np.linalg.inv(m)
        lower = np.hstack([-inv @ k, -inv @ c])
    return np.vstack([np.hstack([np.zeros((n, n)), np.eye(n)]), lower])


RIGID_BODY_HZ = 0.1  # below this an undamped "frequency" is a rigid-body mode's round-off


def undamped_frequencies_hz(m, k) -> np.ndarray:
    """Undamped natural frequencies (Hz, ascending) of M q'' + K q = 0, M and K (n, n) SI: the
    square roots of the eigenvalues of M^-1 K, rigid-body modes (below RIGID_BODY_HZ) left out."""
    omega2 = np.linalg.eigvals(np.linalg.solve(np.asarray(m, dtype=float), np.asarray(k, dtype=float))).real
    f = np.sqrt(np.clip(omega2, 0.0, None)) / (2 * math.pi)
    return np.sort(f[f > RIGID_BODY_HZ])
