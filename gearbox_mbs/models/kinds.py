"""The registry of multibody variants behind `[model] kind` (and `--model`), and `variant`: the
one place that reads `[model] kind` and `[housing] enabled` and hands out the module that builds,
linearizes and reads back that gearbox (gearbox_mbs.models.base describes the interface).

Variant modules are imported when first asked for, so that config and command-line code can
check a kind without importing Exudyn. A kind of MODEL_KINDS without an entry here is refused as
bad input (exit 2).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from types import ModuleType

import numpy as np

from gearbox_mbs.config import MODEL_KINDS
from gearbox_mbs.errors import ConfigError
from gearbox_mbs.models.base import ModelKind, ModelOutputs, first_order_system
from gearbox_mbs.models.whirl import StationaryLinearization

KINDS = {
    "lumped": ModelKind(
        "lumped",
        module="gearbox_mbs.models.lumped",
        keeps_all_modes=True,
        has_reference_model=True,
        continues_from_plant_state=True,
    ),
    "rigid3d": ModelKind(
        "rigid3d",
        module="gearbox_mbs.models.rigid3d_shafts",
        housed_module="gearbox_mbs.models.rigid3d_shafts_housing",
        end_of_step_accelerations=True,
        accuracy_all_modes=False,
        cost_per_step=2.6,
        cost_per_simulated_s=1.7,
    ),
    # A reduced shaft by default (a beam's element modes, 60-700 kHz, would set the RK4 limit);
    # the accuracy bound applies to the modes the stored states resolve (docs/model.md, "The
    # flexible variant", "Reduced shafts"). Costs: the reduced shaft's (bench/bench_model_kinds.py).
    "flexible": ModelKind(
        "flexible",
        module="gearbox_mbs.models.flexible",
        housed_module="gearbox_mbs.models.flexible_housing",
        end_of_step_accelerations=True,
        accuracy_all_modes=False,
        sparse_mass_matrix=True,
        cost_per_step=3.9,
        cost_per_simulated_s=5.2,
    ),
}


def model_kind(name: str, key: str = "model.kind") -> ModelKind:
    """The ModelKind `name`; ConfigError naming `key` (the config key or flag that chose it)
    when it is not a kind or its builder is not part of this build."""
    if name not in MODEL_KINDS:
        raise ConfigError(f"{key} = {name!r}: allowed one of {', '.join(MODEL_KINDS)}")
    if name not in KINDS:
        raise ConfigError(
            f"{key} = {name!r}: this kind's builder is not part of this version; allowed {', '.join(KINDS)}"
        )
    return KINDS[name]


@dataclass(frozen=True)
class Variant:
    """The variant a config asks for: its kind's facts, whether it sits on the housing, and the
    module that implements build / linearized_matrices / outputs."""

    kind: ModelKind
    housed: bool

    @property
    def module(self) -> ModuleType:
        """The variant module (imported on first use: it imports Exudyn)."""
        return importlib.import_module(self.kind.housed_module if self.housed else self.kind.module)

    def build(self, plant, output_period_s):
        """The built model (see gearbox_mbs.models.base) with sensors every `output_period_s` s."""
        return self.module.build(plant, output_period_s)

    def linearized_matrices(self, plant, mesh_stiffness_n_m=None):
        """(M, K, C), each (n, n) SI, at the operating point; meshes at their largest stiffness
        or at `mesh_stiffness_n_m` (N/m, one per mesh)."""
        return self.module.linearized_matrices(plant, mesh_stiffness_n_m)

    def stationary_matrices(self, plant, mesh_stiffness_n_m=None) -> StationaryLinearization:
        """The linearization in the housing frame with the spinning parts' gyroscopic matrix
        (models.whirl.StationaryLinearization, SI), meshes as in `linearized_matrices`. A kind
        whose module has none (lumped: planar gears, no spinning inertia on any lateral
        coordinate) gives its linearized matrices with G = 0 and no whirl pairs."""
        own = getattr(self.module, "stationary_matrices", None)
        if own is not None:
            return own(plant, mesh_stiffness_n_m)
        m, k, c = (np.asarray(x, dtype=float) for x in self.linearized_matrices(plant, mesh_stiffness_n_m))
        return StationaryLinearization(m, k, c, np.zeros_like(m), ())

    def linearized_system(self, plant, mesh_stiffness_n_m=None) -> np.ndarray:
        """First-order matrix (2n, 2n), 1/s and 1/s^2, of `linearized_matrices`."""
        return first_order_system(*self.linearized_matrices(plant, mesh_stiffness_n_m))

    def outputs(self, model) -> ModelOutputs:
        """The built and solved `model`'s stored states in plant terms."""
        return self.module.outputs(model)


def housed(config) -> bool:
    """Whether `config` (a GearboxConfig) puts the gearbox on the housing ([housing] enabled)."""
    return config.housing is not None and config.housing.enabled


def variant(config, key: str = "model.kind") -> Variant:
    """The Variant of `config` (a GearboxConfig, or anything with a `.config` such as a plant):
    its `[model] kind` (refused naming `key` when this version cannot build it) on the ground or,
    with `[housing] enabled`, on the housing."""
    config = getattr(config, "config", config)
    kind = model_kind(config.model.kind, key)
    on_housing = housed(config)
    if on_housing and kind.housed_module is None:
        raise ConfigError(f"{key} = {kind.name!r}: this kind cannot sit on the housing; set [housing] enabled = false")
    return Variant(kind, on_housing)
