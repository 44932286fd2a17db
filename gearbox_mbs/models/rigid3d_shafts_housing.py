"""The shaft-body rigid3d gearbox on the elastic housing (`[model] kind = "rigid3d"` with
`[housing] enabled = true`; docs/model.md, "Housing"): models.rigid3d_shafts with every body
seat's spring-damper on a housing seat. The default housing gives every shaft a seat in both
end walls (housing.model.default_seats with all shafts), and each body seat takes the housing
seat of its shaft nearest along the shaft (rigid3d_shafts.housing_seat_names); the run starts
at the joint static state of bodies and housing."""

from __future__ import annotations

from gearbox_mbs.models.rigid3d_shafts import build_rigid3d_shafts_gearbox, rigid3d_shafts_outputs
from gearbox_mbs.models.rigid3d_shafts import linearized_matrices as shafts_linearized_matrices
from gearbox_mbs.models.rigid3d_shafts import stationary_matrices as shafts_stationary_matrices
from gearbox_mbs.plant import GearboxPlant


def build(plant: GearboxPlant, output_period_s=None, meshes=True, static=True):
    """The gearbox of the lumped `plant` on its housing, sensors every `output_period_s` s."""
    return build_rigid3d_shafts_gearbox(plant, output_period_s, meshes, housed=True, static=static)


def linearized_matrices(plant: GearboxPlant, mesh_stiffness_n_m=None):
    """(M, K, C) (n x n, SI) of the housed gearbox (rigid3d_shafts.linearized_matrices)."""
    return shafts_linearized_matrices(plant, mesh_stiffness_n_m, housed=True)


def stationary_matrices(plant: GearboxPlant, mesh_stiffness_n_m=None):
    """The housed gearbox in the housing frame with its gyroscopic matrix
    (rigid3d_shafts.stationary_matrices)."""
    return shafts_stationary_matrices(plant, mesh_stiffness_n_m, housed=True)


outputs = rigid3d_shafts_outputs
