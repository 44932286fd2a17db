"""From config to the mesh-force objects of each stage: wear map, slice table, mesh table.

This is the one place where config values meet user_forces; the multibody builder only
receives finished HelicalMeshForce objects.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from gearbox_mbs.config import GearboxConfig, StageConfig, WearConfig
from gearbox_mbs.errors import ConfigError
from user_forces.backlash import (
    back_flank_phase_m,
    geometric_backlash_m,
    minimum_normal_backlash_m,
    transverse_backlash_m,
)
from user_forces.face_load import lead_separation_m, slice_axial_positions_m
from user_forces.hertz_contact import effective_modulus
from user_forces.iso6336 import face_load_factor as iso_face_load_factor
from user_forces.lubrication import Oil
from user_forces.mesh_stiffness import SliceStiffnessTable, mesh_stiffness, slice_stiffness_table
from user_forces.mesh_tables import FrictionSpec, MeshTable, OperatingPoint, build_mesh_table
from user_forces.wear import WearMap, archard_profile_rate, archard_wear_map, seed_wear_map

PROFILE_POINTS = 241


@dataclass
class StageMesh:
    """Everything about one stage's mesh: tables, the wear map (or None) and which gear wears;
    `back_table` the unworn back flanks' table and `backlash_m` (m) the transverse backlash
    along the line of action (`stage_backlash_m`); `mismatch_m` the misalignment across the face
    the tables carry (m)."""

    stage: StageConfig
    stiffness: SliceStiffnessTable
    table: MeshTable
    wear: WearMap | None
    worn_teeth: int | None
    back_table: MeshTable | None = None
    backlash_m: float | None = None
    mismatch_m: float = 0.0  # f_beta (m) the tables' lead separation carries (user_forces.face_load)
    # Where a system mismatch came from (models.face_alignment.aligned_plant); empty: given only.
    misalignment: dict = field(default_factory=dict)


def stage_backlash_m(stage: StageConfig) -> float:
    """Transverse backlash b (m) of a stage along its line of action: from `backlash_um` (the
    normal backlash j_bn) when given, else what the centre distance opens over the
    backlash-free one plus the ISO/TR 10064-2 minimum normal backlash of industrial drives
    (user_forces.backlash), which the tooth-thickness allowances provide."""
    g = stage.geometry
    if stage.normal_backlash_m is not None:
        return transverse_backlash_m(stage.normal_backlash_m, g.base_helix_angle_rad)
    iso = minimum_normal_backlash_m(g.center_distance_m, g.normal_module_m)
    return max(geometric_backlash_m(g), 0.0) + transverse_backlash_m(iso, g.base_helix_angle_rad)


def friction_spec(config: GearboxConfig, follow_load=None) -> FrictionSpec:
    """The friction law of the config's [lubricant]; `follow_load` overrides friction_follows_load.
    A fully lost flank counts as worn to the Archard full-scale depth (user_forces.surface_roughness)."""
    lu = config.lubricant
    if lu is None:
        return FrictionSpec(model="none")
    full_depth = config.wear.archard_full_scale_depth_m if config.wear is not None else 20e-6
    return FrictionSpec(
        lu.friction_model,
        lu.friction_coefficient,
        oil=oil_of(config),
        oil_temperature_c=lu.oil_temperature_c,
        roughness_m=lu.roughness_m,
        boundary_coefficient=lu.boundary_friction_coefficient,
        lubricant_factor=lu.lubricant_factor,
        roughness_growth=lu.roughness_growth,
        wear_equivalent_depth_m=full_depth,
        follow_load=lu.friction_follows_load if follow_load is None else follow_load,
    )


def oil_of(config: GearboxConfig) -> Oil:
    """The user_forces.lubrication.Oil of the config's [lubricant] (the defaults without one)."""
    lu = config.lubricant
    if lu is None:
        return Oil()
    return Oil(
        nu_40_mm2_s=lu.viscosity_40c_mm2_s,
        nu_100_mm2_s=lu.viscosity_100c_mm2_s,
        density_15c_kg_m3=lu.density_15c_kg_m3,
        pressure_viscosity_1_pa=lu.pressure_viscosity_1_pa,
        thermal_conductivity_w_mk=lu.thermal_conductivity_w_mk,
        eyring_stress_pa=lu.eyring_stress_pa,
        limiting_shear_coefficient=lu.limiting_shear_coefficient,
    )


def stage_wear_map(
    config: GearboxConfig,
    stage: StageConfig,
    stiffness: SliceStiffnessTable,
    operating: OperatingPoint,
    wear: WearConfig,
    severity=None,
):
    """Wear map of the stage's worn gear (WearMap, teeth) or (None, None) when unworn."""
    sev = wear.severity if severity is None else severity
    if wear.model == "none" or sev == 0.0:
        return None, None
    g = stage.geometry
    teeth = (stage.driven if wear.worn_gear == "driven" else stage.driver).teeth
    prof = np.linspace(0.0, g.path_of_contact_m, PROFILE_POINTS)
    slices = (np.arange(stage.slices) + 0.5) * g.face_width_m / stage.slices
    if wear.model == "seed":
        return seed_wear_map(
            teeth,
            prof,
            slices,
            g.path_of_contact_m,
            sev,
            wear.max_wear_angle_rad,
            variant=wear.seed_variant,
            pitch_point_m=min(max(g.pitch_point_m, 0.0), g.path_of_contact_m),
            full_scale_depth_m=wear.seed_full_scale_depth_m,
        ), teeth
    # Quasi-static load per unit contact length: each slice carries k(u) TE with the mean TE
    # that transmits the torque, so q(u) follows the potential-energy stiffness along the profile.
    force_t = operating.driver_torque_nm / g.gear1.base_radius_m
    s = np.linspace(0.0, g.base_pitch_m, 64, endpoint=False)
    te = force_t / mesh_stiffness(s, g, stiffness, stage.slices).mean()
    q = stiffness.at(prof) * te / stiffness.slice_width_m
    omega1 = operating.driver_speed_rad_s
    omega2 = omega1 * g.gear1.teeth / g.gear2.teeth
    x1, x2 = g.roll_distances_m(prof)
    rate = archard_profile_rate(
        q,
        x1,
        x2,
        omega1,
        omega2,
        2 if wear.worn_gear == "driven" else 1,
        effective_modulus(config.material.youngs_modulus_pa, config.material.poisson_ratio),
        wear.archard_wear_coefficient_m2_n,
        g.base_helix_angle_rad,
    )
    m = archard_wear_map(
        teeth,
        prof,
        slices,
        rate,
        sev,
        wear.archard_full_scale_depth_m,
        wear.max_wear_angle_rad,
        wear.gamma_cov,
        wear.gamma_time_exponent,
        wear.seed,
    )
    return m, teeth


def stage_mesh(
    config: GearboxConfig,
    index: int,
    operating: OperatingPoint,
    wear: WearConfig | None = None,
    severity=None,
    wear_map: WearMap | None = None,
    system_mismatch_m: float = 0.0,
) -> StageMesh:
    """The mesh of stage `index` (0-based) at an operating point; wear applies to wear.stage only.
    `wear_map` (a WearMap of the worn gear, wear.worn_gear of this stage) replaces the map the
    config's wear model would make (a wear map grown over operating hours: jobs.wear_run).
    `system_mismatch_m` (m): the misalignment across the face the multibody model's static
    deflection gives (models.face_alignment), added to the stage's mesh_misalignment_um."""
    stage = config.stages[index]
    mat = config.material
    stiffness = slice_stiffness_table(
        stage.geometry,
        youngs_modulus_pa=mat.youngs_modulus_pa,
        poisson_ratio=mat.poisson_ratio,
        n_slices=stage.slices,
        gear_body=stage.gear_body,
    )
    teeth = None
    if wear_map is not None:
        teeth = wear_map.n_teeth
    elif wear is not None and wear.stage == index + 1:
        wear_map, teeth = stage_wear_map(config, stage, stiffness, operating, wear, severity)
    points = config.solver.points_per_mesh_period if config.solver else 64
    backlash = stage_backlash_m(stage)
    common = {
        "n_slices": stage.slices,
        "operating": operating,
        "friction": friction_spec(config),
        "youngs_modulus_pa": mat.youngs_modulus_pa,
        "poisson_ratio": mat.poisson_ratio,
        "points_per_mesh_period": points,
    }
    mismatch = stage.mesh_misalignment_m + system_mismatch_m
    lead = lead_separation_m(stage.geometry.face_width_m, stage.slices, mismatch, stage.driver.lead, stage.driven.lead)
    try:
        with np.errstate(over="ignore", invalid="ignore"):  # an overflowing law is refused below, by name
            table = build_mesh_table(
                stage.geometry, stiffness, wear=wear_map, worn_teeth=teeth, lead_gap_m=lead, **common
            )
    except ValueError as e:
        raise ConfigError(f"wear.severity: {e}") from None
    _check_friction(table, index)
    warn_scuffing_risk(config, table, index)
    with np.errstate(over="ignore", invalid="ignore"):
        # The back flanks see the mismatch mirrored (the end the drive flanks open, they close).
        back = build_mesh_table(
            stage.geometry,
            stiffness,
            back_flank_phase_m=back_flank_phase_m(stage.geometry, backlash),
            lead_gap_m=lead_separation_m(
                stage.geometry.face_width_m, stage.slices, -mismatch, stage.driver.lead, stage.driven.lead
            ),
            **common,
        )
    return StageMesh(stage, stiffness, table, wear_map, teeth, back, backlash, mismatch)


def face_load_summary(sm: StageMesh) -> dict:
    """The face-load distribution of a stage's drive-flank table at its operating point (JSON-
    ready; user_forces.face_load.face_load_profile): K_Hbeta of the load per unit width averaged
    over the table's roll positions (one mesh period, or a revolution of the worn gear), its
    largest instantaneous value, the loaded share of the face, the load per slice (N/m) at the
    slice centres (m, from mid-face along +z), the mismatch and lead modifications the table
    carries, and ISO 6336-1's K_Hbeta of that mismatch alone with c_gamma the table's mean
    stiffness of every slice that can touch per unit width (a linear mismatch on uniform springs,
    no lead modification: the comparison, not the model)."""
    stage, table = sm.stage, sm.table
    g = stage.geometry
    fl = table.info["face_load"]
    return {
        "face_load_factor": fl["face_load_factor"],
        "basis": "cycle mean: load per unit width averaged over the table's roll positions at the static TE",
        "peak_face_load_factor": fl["peak_face_load_factor"],
        "loaded_face_fraction": fl["loaded_face_fraction"],
        "mismatch_m": sm.mismatch_m,
        "misalignment": sm.misalignment or {"source": "stage mesh_misalignment_um"},
        "iso6336_face_load_factor": iso_face_load_factor(
            sm.mismatch_m, table.info["contact_stiffness_n_m"] / g.face_width_m, g.face_width_m, table.nominal_force_n
        ),
        "lead_crowning_m": {"driver": stage.driver.lead.crowning_m, "driven": stage.driven.lead.crowning_m},
        "end_relief_m": {"driver": stage.driver.lead.end_relief_m, "driven": stage.driven.lead.end_relief_m},
        "end_relief_length_m": {
            "driver": stage.driver.lead.end_relief_length_m,
            "driven": stage.driven.lead.end_relief_length_m,
        },
        "slice_positions_m": slice_axial_positions_m(g.face_width_m, stage.slices).tolist(),
        "load_per_width_n_m": np.asarray(fl["load_per_width_n_m"]).tolist(),
        "units": "m; load per unit face width in N/m along the transverse line of action",
    }


MAX_FRICTION_COEFFICIENT = 0.5  # the bound of lubricant.friction_coefficient


class ScuffingRiskWarning(UserWarning):
    """The contact temperature at the operating point passes lubricant.scuffing_temperature_c."""


_SCUFFING_WARNED: set = set()


def contact_temperatures_c(config: GearboxConfig, table: MeshTable):
    """(max Blok flash temperature (K), max contact temperature = oil + flash (deg C)) over the
    loaded contact points of a table at its operating point; (0, oil temperature) when unloaded."""
    lub = table.lubrication
    loaded = np.isfinite(lub["flash_temperature_k"]) & (lub["normal_load_n"] > 0)
    flash = float(np.max(lub["flash_temperature_k"][loaded])) if loaded.any() else 0.0
    oil = config.lubricant.oil_temperature_c if config.lubricant is not None else 0.0
    return flash, oil + flash


def warn_scuffing_risk(config: GearboxConfig, table: MeshTable, index: int):
    """One warning line per stage and process when the stage's contact temperature passes the
    scuffing temperature of [lubricant] (docs/model.md, "Flash temperature")."""
    if config.lubricant is None or index in _SCUFFING_WARNED:
        return
    flash, contact = contact_temperatures_c(config, table)
    limit = config.lubricant.scuffing_temperature_c
    if math.isfinite(contact) and contact > limit:
        _SCUFFING_WARNED.add(index)
        warnings.warn_explicit(
            f"stage {index + 1}: contact temperature {contact:.0f} deg C (oil + Blok flash {flash:.0f} K) above "
            f"lubricant.scuffing_temperature_c = {limit:g}: scuffing risk",
            ScuffingRiskWarning,
            "scuffing-risk",
            0,
        )


def _check_friction(table: MeshTable, index: int):
    """ConfigError naming the lubricant keys when the friction law's mean coefficient over the
    loaded slices at the stage's operating point exceeds MAX_FRICTION_COEFFICIENT, or its forces
    are not finite: an empirical law such as Xu's grows as exp(b9 exp(S)) with the roughness S
    and overflows far outside the conditions it was fitted on."""
    mu = float(table.info["mean_friction_coefficient"])
    if not (mu <= MAX_FRICTION_COEFFICIENT and np.all(np.isfinite(table.friction_force_n))):
        raise ConfigError(
            f"lubricant.roughness_um / viscosity_40c_mm2_s: the friction law gives a mean friction coefficient of "
            f"{mu:.3g} on stage {index + 1} at the operating point: allowed at most {MAX_FRICTION_COEFFICIENT:g} "
            "(an EHL film gives about 0.01-0.08)"
        )
