"""`gearbox-mbs mesh`: geometry and mesh stiffness of one stage, as a dict, text, CSV or PNG.

`mesh_report(config, stage_number)` is pure (no printing, no files): it returns the figures of
one stage as a JSON-ready dict (keys in README, "Command line", SI units unless the key or `units` says
otherwise). The command-line front end is gearbox_mbs/commands/mesh.py: it computes everything
first and only then writes, each file to a temporary name renamed into place, so a failure
leaves no half-written file.

Stiffness figures:
- `tvms`: unworn time-varying mesh stiffness K(s) of the paper's Eq. 1 (sum over slices in
  contact, user_forces.mesh_stiffness.mesh_stiffness) over one mesh period, N/m along the
  transverse line of action; `mean_per_width_n_mm_um` is its mean per unit face width in ISO's
  units, to compare with `iso6336.c_gamma_alpha`.
- `loaded` (gearbox configs only): the secant stiffness N/TE at the quasi-static operating point
  of the config's load (motor operating point solved by gearbox_mbs.plant), unworn and, for the
  worn stage, with the config's wear map.
- ISO 6336-1 method B values use the gear with fewer teeth as ISO's pinion (index 1), whichever
  gear drives; blank data from web_thickness_ratio / rim_thickness_ratio (absent = solid). With
  the operating point known (gearbox configs), also ISO's low-load correction of c' at the
  operating specific load F_t / b (F_t at the reference cylinder, K_A = 1).

Face-load figures (`face_load`, mesh_setup.face_load_summary) at the same operating point as
the lubrication's (null without one): K_Hbeta of the cycle-averaged load per unit face width and
the load per slice, from the stage's mesh_misalignment_um and lead modifications (a 3D kind's
static misalignment belongs to a run: summary.json `face_load`).

Lubrication figures (`friction`, `friction_worn`, `hertz`) at an operating point: the one
given (`--torque-nm` on the stage's driver gear, `--speed-rpm` of that gear), else the config's
dynamics operating point, else none (null, `operating_point_note` says why). They come from the
quasi-static load share along the path and the [lubricant] law (user_forces.lubrication,
docs/model.md "Friction and lubrication"): friction coefficient mean/min/max over the loaded
contact points beside ISO/TR 14179-2's mean coefficient whatever the model, film ratio and
central film thickness as means over them, the regime of the mean film ratio, the friction power
loss sum mu N |v1 - v2|, the stage efficiency 1 - loss / (T omega), Blok's maximum flash
temperature and the contact temperature (oil + flash). `friction` is the unworn flanks';
`friction_worn` (same keys) the config's worn flanks, present only where the config wears this
stage. Hertz pressure and half-width at the pitch point under the mean load per unit contact
length, and the largest slice pressure.
"""

from __future__ import annotations

import io
import math
import os
from pathlib import Path

import numpy as np

from gearbox_mbs.config import GearboxConfig, GearConfig, StageConfig
from gearbox_mbs.errors import ConfigError
from gearbox_mbs.mesh_setup import (
    PROFILE_POINTS,
    contact_temperatures_c,
    face_load_summary,
    stage_backlash_m,
    stage_mesh,
)
from user_forces.backlash import back_flank_phase_m, geometric_backlash_m, minimum_normal_backlash_m
from user_forces.fillet_foundation import hub_torsional_stiffness
from user_forces.iso6336 import iso6336_stiffness
from user_forces.lubrication import lubrication_regime
from user_forces.mesh_stiffness import mesh_stiffness, slice_stiffness_table
from user_forces.mesh_tables import OperatingPoint
from user_forces.wear import SEED_FULL_SCALE_DEPTH_M, seed_wear_map

TVMS_POINTS = 256  # roll positions per mesh period for the unworn TVMS
REVOLUTION_POINTS_PER_PERIOD = 64  # roll positions per mesh period over a revolution (plot, CSV)
PLOT_SEVERITIES = (0.0, 0.05, 0.1, 0.2)
N_PER_MM_UM = 1e9  # 1 N/(mm um) = 1e9 N/m per m of face width


# ----------------------------------------------------------------------------- the pure part
def mesh_report(config: GearboxConfig, stage_number: int, loaded=None, operating=None) -> dict:
    """Geometry and stiffness of stage `stage_number` (1-based) as a JSON-ready dict.

    Raises ConfigError for a stage that does not exist or blank data ISO cannot use.
    Keys (at least): contact_ratio, overlap_ratio, base_pitch_m, path_of_contact_m,
    iso6336.{c_prime_th, c_prime, c_gamma_alpha, c_gamma_beta} (N/(mm um)),
    tvms.{mean, min, max} (N/m, unworn, one mesh period), friction and hertz (see the module
    docstring; null without an operating point). `loaded` is a precomputed
    `loaded_stiffness(config, stage_number)` (else computed here); `operating` an
    OperatingPoint (driver torque N m, driver speed rad/s) that overrides the config's.
    """
    stage = config.stage(stage_number)
    g = stage.geometry
    table = _slice_table(config, stage)
    positions, k = unworn_tvms(config, stage, table=table)
    axial_span = g.face_width_m * math.tan(g.base_helix_angle_rad)
    report = {
        "stage": stage_number,
        "name": stage.name,
        "units": "SI (m, rad/s, N/m) unless the key says otherwise; iso6336 in N/(mm um)",
        "contact_ratio": g.transverse_contact_ratio,
        "overlap_ratio": g.overlap_ratio,
        "total_contact_ratio": g.total_contact_ratio,
        "base_pitch_m": g.base_pitch_m,
        "path_of_contact_m": g.path_of_contact_m,
        "axial_span_m": axial_span,
        "regime": "b tan(beta_b) > L_CD" if axial_span > g.path_of_contact_m else "b tan(beta_b) < L_CD",
        "center_distance_m": g.center_distance_m,
        "normal_module_m": g.normal_module_m,
        "transverse_module_m": g.transverse_module_m,
        "face_width_m": g.face_width_m,
        "normal_pressure_angle_deg": math.degrees(g.normal_pressure_angle_rad),
        "transverse_pressure_angle_deg": math.degrees(g.transverse_pressure_angle_rad),
        "working_pressure_angle_deg": math.degrees(g.working_pressure_angle_rad),
        "helix_angle_deg": math.degrees(g.helix_angle_rad),
        "base_helix_angle_deg": math.degrees(g.base_helix_angle_rad),
        "gear_ratio": g.gear_ratio,
        "driver": _gear_entry(stage.driver, g.gear1),
        "driven": _gear_entry(stage.driven, g.gear2),
        "iso6336": iso_stiffness(stage, f"stage[{stage_number - 1}]"),
        "tvms": {
            "mean": float(k.mean()),
            "min": float(k.min()),
            "max": float(k.max()),
            "peak_to_peak_over_mean": float((k.max() - k.min()) / k.mean()),
            "mean_per_width_n_mm_um": float(k.mean() / g.face_width_m / N_PER_MM_UM),
            "points_per_mesh_period": TVMS_POINTS,
            "slices": stage.slices,
            "units": "N/m along the transverse line of action; mean_per_width in N/(mm um)",
        },
        "single_pair": single_pair_report(stage, table),
        "gear_body": gear_body_report(config, stage),
        "backlash": backlash_report(stage),
        "loaded": None,
    }
    if loaded is None:
        loaded = loaded_stiffness(config, stage_number)
    if loaded is not None:
        report["loaded"] = {key: value for key, value in loaded.items() if not key.startswith("_")}
    # ISO's low-load correction at the rated torque (--torque-nm) or else the dynamics' one.
    torque = (
        operating.driver_torque_nm
        if operating is not None
        else (loaded["driver_torque_nm"] if loaded is not None else None)
    )
    if torque is not None:
        report["iso6336"] = iso_stiffness(
            stage, f"stage[{stage_number - 1}]", tangential_force_n=torque / g.gear1.pitch_radius_m
        )
    # The unworn mesh at the operating point, built once for the friction and the face load.
    unworn = stage_mesh(config, stage_number - 1, operating, None) if operating is not None else None
    report.update(lubrication_report(config, stage_number, operating, loaded, unworn=unworn))
    report["face_load"] = None
    if unworn is not None:
        report["face_load"] = face_load_summary(unworn)
    elif loaded is not None:
        report["face_load"] = face_load_summary(loaded["_unworn_mesh"])
    return report


SINGLE_PAIR_POINTS = 61  # roll positions of one tooth pair's centre in the report
SINGLE_PAIR_SUBSAMPLES = 16  # points per slice width where a helical pair's line leaves the path


def single_pair_report(stage: StageConfig, table) -> dict:
    """One tooth pair's stiffness per unit face width (N/(mm um)) along the path (the slice
    table's series of Hertz, bending, shear, axial and foundation, docs/model.md section 3).

    Spur: at path positions u in [0, L_CD]. Helical: the pair's contact line is inclined, so at
    each roll position u of its centre (the line's mid-face point) the pair's stiffness is the
    sum of its slices on the path, over the face width; u then runs over every position where
    the line touches the path, [-b tan(b_b) / 2, L_CD + b tan(b_b) / 2].
    """
    g = stage.geometry
    span = g.face_width_m * math.tan(g.base_helix_angle_rad)
    u = np.linspace(-0.5 * span, g.path_of_contact_m + 0.5 * span, SINGLE_PAIR_POINTS)
    per_width = table.stiffness_n_m / table.slice_width_m  # N/m per m of face width
    if span == 0.0:
        k = np.interp(u, table.profile_positions_m, per_width)
    else:
        n = stage.slices * SINGLE_PAIR_SUBSAMPLES
        z = (np.arange(n) + 0.5) / n  # fraction of the face width
        u_line = u[:, None] + (0.5 - z[None, :]) * span
        on = (u_line >= 0.0) & (u_line <= g.path_of_contact_m)
        k = np.where(on, np.interp(u_line, table.profile_positions_m, per_width), 0.0).mean(axis=1)
    k_pitch = float(
        np.interp(g.pitch_point_m, table.profile_positions_m, per_width)
        if span == 0.0
        else np.interp(g.pitch_point_m, u, k)
    )
    return {
        "path_positions_m": u.tolist(),
        "stiffness_n_per_mm_um": (k / N_PER_MM_UM).tolist(),
        "pitch_position_m": g.pitch_point_m,
        "pitch_n_per_mm_um": k_pitch / N_PER_MM_UM,
        "gear_body": stage.gear_body,
        "units": "u in m along the path of contact (0 at its start A); stiffness per unit face width in N/(mm um)",
    }


def gear_body_report(config: GearboxConfig, stage: StageConfig) -> dict:
    """The treatment of the gear bodies and each gear's hub torsional stiffness (N m/rad, the
    wind-up of its body between the bore and the root circle, user_forces.fillet_foundation
    .hub_torsional_stiffness): in series with the shaft's torsion with gear_body = "local",
    inside the mesh stiffness with "sainsot"."""
    g = stage.geometry
    shear = config.material.youngs_modulus_pa / (2.0 * (1.0 + config.material.poisson_ratio))
    return {
        "treatment": stage.gear_body,
        "hub_torsional_stiffness_nm_rad": {
            name: hub_torsional_stiffness(gear.root_radius_m, gear.bore_radius_m, shear, g.face_width_m)
            for name, gear in (("driver", g.gear1), ("driven", g.gear2))
        },
        "windup_in": "mesh" if stage.gear_body == "sainsot" else "hub (series with the shaft torsion)",
    }


def backlash_report(stage: StageConfig) -> dict:
    """The stage's backlash (docs/model.md, "Backlash and back-flank contact"): `normal_m` (j_bn)
    and `transverse_m` (b along the transverse line of action, the TE travel between the
    flanks), `source` (`backlash_um` or the default), `iso_minimum_normal_m` (ISO/TR 10064-2),
    `center_distance_opening_m` (transverse, from the centre distance over the backlash-free
    one) and `back_flank_phase_m` (c: the back flank of drive-path position u is at c - u)."""
    g = stage.geometry
    b = stage_backlash_m(stage)
    return {
        "normal_m": b * math.cos(g.base_helix_angle_rad),
        "transverse_m": b,
        "source": "backlash_um" if stage.normal_backlash_m is not None else "ISO/TR 10064-2 minimum + opening",
        "iso_minimum_normal_m": minimum_normal_backlash_m(g.center_distance_m, g.normal_module_m),
        "center_distance_opening_m": geometric_backlash_m(g),
        "back_flank_phase_m": back_flank_phase_m(g, b),
    }


def lubrication_report(config: GearboxConfig, stage_number: int, operating=None, loaded=None, unworn=None) -> dict:
    """{"operating_point", "friction", "friction_worn", "hertz"} of the stage (module docstring).

    `operating` (OperatingPoint) wins over the dynamics operating point in `loaded`; with
    neither, friction and hertz are None and "operating_point_note" says why. `friction_worn`
    (same keys as `friction`) is there only where the config wears this stage. `unworn`: the
    stage's unworn StageMesh at `operating` when the caller has built it already.
    """
    worn = None
    if operating is not None:
        source = "--torque-nm / --speed-rpm"
        if unworn is None:
            unworn = stage_mesh(config, stage_number - 1, operating, None)
        table = unworn.table
        if _worn_stage(config, stage_number):
            worn = stage_mesh(config, stage_number - 1, operating, config.wear).table
    elif loaded is not None:
        source = "dynamics operating point of the config"
        table = loaded["_unworn_table"]
        worn = loaded.get("_worn_table")
        operating = OperatingPoint(loaded["driver_torque_nm"], loaded["driver_speed_rpm"] * math.pi / 30.0)
    else:
        return {
            "operating_point": None,
            "friction": None,
            "friction_worn": None,
            "hertz": None,
            "operating_point_note": "no operating point: give --torque-nm and --speed-rpm, or the dynamics "
            "sections ([driver] onwards) of a two-stage config",
        }
    lub = table.lubrication
    loaded_points = np.isfinite(lub["friction_coefficient"]) & (lub["normal_load_n"] > 0)
    hertz = pitch_hertz(table)
    hertz["max_pressure_pa"] = float(np.max(lub["max_pressure_pa"][loaded_points]))
    out = {
        "operating_point": {
            "driver_torque_nm": operating.driver_torque_nm,
            "driver_speed_rpm": operating.driver_speed_rad_s * 30.0 / math.pi,
            "source": source,
        },
        "friction": friction_figures(config, table, operating, "unworn"),
        "hertz": hertz,
    }
    if worn is not None:
        out["friction_worn"] = friction_figures(config, worn, operating, "worn")
    return out


def friction_figures(config: GearboxConfig, table, operating: OperatingPoint, flanks: str) -> dict:
    """The `friction` dict of a mesh table at its operating point: coefficient mean/min/max over
    the loaded contact points, ISO/TR 14179-2's mean for comparison, film ratio and (thermally
    reduced) central film as means, composite roughness, regime of the mean film ratio, the
    friction power loss sum mu N |v1 - v2| (mean over the table) and the efficiency 1 - loss / (T
    omega), Blok's maximum flash temperature (K) and the contact temperature oil + flash (deg C)."""
    g = table.geometry
    lub = table.lubrication
    loaded_points = np.isfinite(lub["friction_coefficient"]) & (lub["normal_load_n"] > 0)
    mu = lub["friction_coefficient"][loaded_points]
    omega1 = operating.driver_speed_rad_s
    omega2 = omega1 * g.gear1.teeth / g.gear2.teeth
    loss = float(np.mean(-(table.friction_torque_1_nm * omega1 + table.friction_torque_2_nm * omega2)))
    power = operating.driver_torque_nm * omega1
    lam_mean = float(np.mean(lub["film_ratio"][loaded_points]))
    flash, contact = contact_temperatures_c(config, table)
    return {
        "model": config.lubricant.friction_model,
        "mean_coefficient": float(mu.mean()),
        "min_coefficient": float(mu.min()),
        "max_coefficient": float(mu.max()),
        "iso14179_mean_coefficient": float(table.info["iso14179_mean_coefficient"]),
        "film_ratio": lam_mean,
        "min_film_ratio": float(np.min(lub["film_ratio"][loaded_points])),
        "central_film_thickness_m": float(np.mean(lub["central_film_thickness_m"][loaded_points])),
        "composite_roughness_m": float(np.mean(lub["roughness_m"][loaded_points])),
        "regime": lubrication_regime(lam_mean),
        "power_loss_w": loss,
        "efficiency": 1.0 - loss / power if power > 0 else None,
        "max_flash_temperature_c": flash,
        "max_contact_temperature_c": contact,
        "flanks": flanks,
    }


PITCH_BAND = 0.025  # contact points within this fraction of L_CD of the pitch point count as "at the pitch point"


def pitch_hertz(table) -> dict:
    """Hertz line contact at the pitch point from the quasi-static load distribution: the mean
    maximum pressure (Pa) and half-width (m) of the loaded contact points within PITCH_BAND x L_CD
    of the pitch point, so a spur pair's single-tooth load there is counted as it is carried."""
    g = table.geometry
    lub = table.lubrication
    x1_pitch = g.start_of_contact_m + g.pitch_point_m
    distance = np.where(lub["normal_load_n"] > 0, np.abs(lub["x1_m"] - x1_pitch), np.inf)
    # A pitch point off the active path (large profile shifts) falls back to the nearest loaded points.
    near = distance <= max(PITCH_BAND * g.path_of_contact_m, float(distance.min()))
    return {
        "pitch_pressure_pa": float(np.mean(lub["max_pressure_pa"][near])),
        "pitch_half_width_m": float(np.mean(lub["half_width_m"][near])),
        "pitch_load_per_length_n_m": float(np.mean(lub["line_load_n_m"][near])),
    }


def _gear_entry(gear: GearConfig, geo) -> dict:
    return {
        "teeth": gear.teeth,
        "profile_shift": gear.profile_shift,
        "pitch_radius_m": geo.pitch_radius_m,
        "base_radius_m": geo.base_radius_m,
        "tip_radius_m": geo.tip_radius_m,
        "root_radius_m": geo.root_radius_m,
        "bore_radius_m": geo.bore_radius_m,
        "tip_tooth_thickness_m": geo.tip_tooth_thickness_m,
    }


def _slice_table(config: GearboxConfig, stage: StageConfig):
    return slice_stiffness_table(
        stage.geometry,
        youngs_modulus_pa=config.material.youngs_modulus_pa,
        poisson_ratio=config.material.poisson_ratio,
        n_slices=stage.slices,
        gear_body=stage.gear_body,
    )


def unworn_tvms(config: GearboxConfig, stage: StageConfig, points=TVMS_POINTS, table=None):
    """(roll positions s (m), K(s) (N/m)) of the unworn stage over one mesh period, `points` long."""
    g = stage.geometry
    table = table or _slice_table(config, stage)
    s = np.arange(points) * g.base_pitch_m / points
    return s, mesh_stiffness(s, g, table, stage.slices)


def _blank(gear: GearConfig, path: str):
    web, rim = gear.web_thickness_ratio, gear.rim_thickness_ratio
    if web is None and rim is None:
        return None
    if web is None or rim is None:
        missing = "web_thickness_ratio" if web is None else "rim_thickness_ratio"
        raise ConfigError(
            f"{path}.{missing} is missing: a webbed blank needs both web_thickness_ratio "
            f"(allowed [0.2, 1.2]) and rim_thickness_ratio (allowed (0, 20]); give neither for a solid one"
        )
    return {"web_thickness_ratio": web, "rim_thickness_ratio": rim}


def iso_stiffness(stage: StageConfig, path="stage", tangential_force_n=None) -> dict:
    """ISO 6336-1 method B stiffness of the stage (N/(mm um)); ISO's pinion is the smaller gear.
    `path` prefixes the config keys in error messages (e.g. "stage[0]"). With the operating
    tangential force at the reference cylinder `tangential_force_n` (N), also ISO's low-load
    values: specific_load_n_mm (F_t / b, K_A = 1), low_load_factor, c_prime_low_load,
    c_gamma_alpha_low_load."""
    g = stage.geometry
    gears = [("driver", stage.driver), ("driven", stage.driven)]
    if stage.driven.teeth < stage.driver.teeth:
        gears.reverse()
    (name1, p), (name2, w) = gears
    blank_1, blank_2 = _blank(p, f"{path}.{name1}"), _blank(w, f"{path}.{name2}")
    try:
        r = iso6336_stiffness(
            teeth_1=p.teeth,
            teeth_2=w.teeth,
            profile_shift_1=p.profile_shift,
            profile_shift_2=w.profile_shift,
            helix_angle_rad=g.helix_angle_rad,
            normal_pressure_angle_rad=g.normal_pressure_angle_rad,
            face_width_m=g.face_width_m,
            transverse_contact_ratio=g.transverse_contact_ratio,
            rack_dedendum_coefficient=stage.dedendum_coefficient,
            blank_1=blank_1,
            blank_2=blank_2,
            tangential_force_n=tangential_force_n,
        )
    except ValueError as e:
        raise ConfigError(f"{path}: outside the range of ISO 6336-1 method B ({e})") from None
    out = {
        key: float(r[key])
        for key in (
            "c_prime_th",
            "c_prime",
            "c_gamma_alpha",
            "c_gamma_beta",
            "q_prime",
            "z_n1",
            "z_n2",
            "C_M",
            "C_R",
            "C_B",
        )
    }
    if tangential_force_n is not None:
        out.update(
            {
                key: float(r[key])
                for key in ("specific_load_n_mm", "low_load_factor", "c_prime_low_load", "c_gamma_alpha_low_load")
            }
        )
    out["pinion"] = name1
    out["units"] = "N/(mm um) per unit face width (q_prime in mm um/N)"
    return out


def _worn_stage(config: GearboxConfig, stage_number: int) -> bool:
    w = config.wear
    return config.is_gearbox and w is not None and w.model != "none" and w.severity > 0.0 and w.stage == stage_number


def loaded_stiffness(config: GearboxConfig, stage_number: int):
    """Loaded (secant) mesh stiffness at the config's operating point, or None without dynamics.

    Returns a dict: operating point, unworn mean/min/max (N/m) over one mesh period and, for the
    worn stage, the worn figures over one revolution of the worn gear. Keys starting with "_"
    hold the tables (for the CSV) and are not part of the JSON.
    """
    if not config.is_gearbox:
        return None
    from gearbox_mbs.plant import gearbox_plant
    from gearbox_mbs.topology import dof
    from user_forces.mesh_tables import OperatingPoint

    plant = gearbox_plant(config)
    index = stage_number - 1
    if index == 0:
        torque, speed = plant.operating["driver_torque_nm"], plant.speeds_rad_s[dof(0, "t")]
    else:
        s2 = config.stages[1]
        torque = plant.operating["load_torque_nm"] * s2.driver.teeth / s2.driven.teeth
        speed = plant.speeds_rad_s[dof(2, "t")]
    op = OperatingPoint(float(torque), float(speed))
    unworn_mesh = stage_mesh(config, index, op, None)
    unworn = unworn_mesh.table
    out = {
        "driver_torque_nm": op.driver_torque_nm,
        "driver_speed_rpm": op.driver_speed_rad_s * 30.0 / math.pi,
        "unworn_mean_n_m": float(unworn.loaded_stiffness_n_m.mean()),
        "unworn_min_n_m": float(unworn.loaded_stiffness_n_m.min()),
        "unworn_max_n_m": float(unworn.loaded_stiffness_n_m.max()),
        "wear": None,
        "_unworn_table": unworn,
        "_unworn_mesh": unworn_mesh,
    }
    if _worn_stage(config, stage_number):
        w = config.wear
        sm = plant.meshes[index].stage_mesh
        k = sm.table.loaded_stiffness_n_m
        out["wear"] = {
            "model": w.model,
            "severity": w.severity,
            "worn_gear": w.worn_gear,
            "worn_teeth": sm.worn_teeth,
            "mean_n_m": float(k.mean()),
            "min_n_m": float(k.min()),
            "max_n_m": float(k.max()),
            "relative_change_of_mean": float(k.mean() / unworn.loaded_stiffness_n_m.mean() - 1.0),
            "span": "one revolution of the worn gear",
        }
        out["_worn_table"] = sm.table
    return out


def worn_gear_of(config: GearboxConfig, stage: StageConfig):
    """("driver"|"driven", GearConfig, base radius m, angle of max wear rad) of the gear the plot wears."""
    name = config.wear.worn_gear if config.wear is not None else "driven"
    theta_c = config.wear.max_wear_angle_rad if config.wear is not None else 0.0
    gear, geo = (stage.driven, stage.geometry.gear2) if name == "driven" else (stage.driver, stage.geometry.gear1)
    return name, gear, geo.base_radius_m, theta_c


def seed_revolution_curves(
    config: GearboxConfig,
    stage: StageConfig,
    severities=PLOT_SEVERITIES,
    roll_positions_m=None,
    transmission_error_m=None,
):
    """Mesh stiffness K(s) (N/m) of the stage with the `seed` wear model on its worn gear.

    Returns (s (m), {severity: K}) with s over one revolution of the worn gear unless
    `roll_positions_m` is given. Severity 0 is the unworn stiffness. With `transmission_error_m`
    (m) K is the secant stiffness N/TE there (worn slices whose gap that TE closes count), else
    the stiffness of the slices in contact at zero TE.
    """
    g = stage.geometry
    _, gear, _, theta_c = worn_gear_of(config, stage)
    teeth = gear.teeth
    table = _slice_table(config, stage)
    if roll_positions_m is None:
        n = teeth * REVOLUTION_POINTS_PER_PERIOD
        roll_positions_m = np.arange(n) * g.base_pitch_m / REVOLUTION_POINTS_PER_PERIOD
    s = np.asarray(roll_positions_m, dtype=float)
    prof = np.linspace(0.0, g.path_of_contact_m, PROFILE_POINTS)
    slices = (np.arange(stage.slices) + 0.5) * g.face_width_m / stage.slices
    w = config.wear
    seed_options = {"pitch_point_m": min(max(g.pitch_point_m, 0.0), g.path_of_contact_m)}
    if w is not None:
        seed_options.update(variant=w.seed_variant, full_scale_depth_m=w.seed_full_scale_depth_m)
    curves = {}
    for sev in severities:
        if sev == 0.0:
            curves[sev] = mesh_stiffness(s, g, table, stage.slices)
        else:
            wmap = seed_wear_map(teeth, prof, slices, g.path_of_contact_m, sev, theta_c, **seed_options)
            curves[sev] = mesh_stiffness(
                s, g, table, stage.slices, wear=wmap, worn_teeth=teeth, transmission_error_m=transmission_error_m
            )
    return s, curves


def nominal_static_te_m(config: GearboxConfig, stage_number: int, table=None):
    """TE (m) of the unworn stage carrying the lossless nominal torque of `[load]` (constant
    stiffness at its mean), or None for a config without dynamics."""
    if not config.is_gearbox:
        return None
    s1, s2 = config.stages
    torque = config.load.torque_nm * s2.driver.teeth / s2.driven.teeth
    if stage_number == 1:
        torque *= s1.driver.teeth / s1.driven.teeth
    stage = config.stage(stage_number)
    _, k = unworn_tvms(config, stage, table=table)
    return torque / stage.geometry.gear1.base_radius_m / float(k.mean())


# ----------------------------------------------------------------------------- outputs
def tvms_csv_text(config: GearboxConfig, stage_number: int, loaded=None) -> str:
    """CSV text: block 1 the unworn K over one mesh period; block 2 (worn stage only) the loaded
    stiffness over one revolution of the worn gear, unworn and worn. `loaded` as in mesh_report."""
    stage = config.stage(stage_number)
    g = stage.geometry
    s, k = unworn_tvms(config, stage)
    lines = [
        f"# gearbox-mbs mesh: stage {stage_number} ({stage.name}), {stage.driver.teeth}/{stage.driven.teeth} teeth",
        "# Block 1: unworn mesh stiffness over one mesh period (the paper's Eq. 1).",
        "#   roll_position_m: s = r_b1 theta_1, position of the driver along the line of action (m)",
        "#   mesh_stiffness_n_m: K(s), sum of the slice stiffnesses in contact (N/m)",
        "roll_position_m,mesh_stiffness_n_m",
    ]
    lines += [f"{a:.9e},{b:.9e}" for a, b in zip(s, k)]
    if loaded is None and _worn_stage(config, stage_number):
        loaded = loaded_stiffness(config, stage_number)
    if loaded is not None and loaded.get("wear") is not None:
        worn = loaded["_worn_table"]
        unworn = loaded["_unworn_table"]
        w = loaded["wear"]
        rb_worn = g.gear2.base_radius_m if w["worn_gear"] == "driven" else g.gear1.base_radius_m
        s2 = worn.roll_positions_m
        k_unworn = np.interp(s2, unworn.roll_positions_m, unworn.loaded_stiffness_n_m, period=unworn.roll_period_m)
        lines += [
            "",
            f"# Block 2: loaded (secant N/TE) mesh stiffness over one revolution of the worn {w['worn_gear']} gear "
            f"({w['worn_teeth']} teeth), wear model {w['model']} severity {w['severity']:g},",
            f"#   at the operating point: driver torque {loaded['driver_torque_nm']:.6g} N m, "
            f"driver speed {loaded['driver_speed_rpm']:.6g} rpm.",
            "#   roll_position_m: s = r_b1 theta_1 (m); worn_gear_rotation_deg: s / r_b(worn gear) (deg)",
            "#   loaded_stiffness_unworn_n_m, loaded_stiffness_worn_n_m: N/m",
            "roll_position_m,worn_gear_rotation_deg,loaded_stiffness_unworn_n_m,loaded_stiffness_worn_n_m",
        ]
        lines += [
            f"{a:.9e},{math.degrees(a / rb_worn):.6f},{b:.9e},{c:.9e}"
            for a, b, c in zip(s2, k_unworn, worn.loaded_stiffness_n_m)
        ]
    return "\n".join(lines) + "\n"


def plot_png_bytes(config: GearboxConfig, stage_number: int) -> bytes:
    """PNG of the stage's mesh stiffness over one revolution of the worn gear, seed wear model,
    severities PLOT_SEVERITIES (the paper's Figs. 4-5), with a zoom on three mesh periods."""
    from matplotlib.figure import Figure

    stage = config.stage(stage_number)
    g = stage.geometry
    worn_name, gear, rb_worn, theta_c = worn_gear_of(config, stage)
    teeth = gear.teeth
    paper = config.wear is None or config.wear.seed_variant == "paper"
    te = nominal_static_te_m(config, stage_number) if paper else None
    s, curves = seed_revolution_curves(config, stage, transmission_error_m=te)
    to_deg = 180.0 / math.pi / rb_worn  # roll position (m) -> worn-gear rotation (deg)
    # Zoom: three mesh periods centred on the engagement of the most worn tooth.
    k_max = int(round((theta_c % (2 * math.pi)) / (2 * math.pi) * teeth)) % teeth
    centre = k_max * g.base_pitch_m + 0.5 * (g.path_of_contact_m + g.face_width_m * math.tan(g.base_helix_angle_rad))
    s_zoom = np.linspace(centre - 1.5 * g.base_pitch_m, centre + 1.5 * g.base_pitch_m, 601)
    _, zoom = seed_revolution_curves(config, stage, roll_positions_m=s_zoom, transmission_error_m=te)

    fig = Figure(figsize=(10, 7.5), dpi=110, layout="constrained")
    ax1, ax2 = fig.subplots(2, 1)
    colours = ("black", "tab:blue", "tab:orange", "tab:red", "tab:green", "tab:purple")
    for (sev, k), colour in zip(curves.items(), colours):
        label = "severity 0 (unworn)" if sev == 0 else f"severity {sev:g}"
        ax1.plot(s * to_deg, k / 1e6, color=colour, lw=1.0 if sev else 1.4, label=label)
        ax2.plot(s_zoom * to_deg, zoom[sev] / 1e6, color=colour, lw=1.2 if sev else 1.6, label=label)
    ax1.set_xlim(0.0, 360.0)
    ax1.set_xticks(np.arange(0, 361, 30))
    ax1.set_xlabel(
        f"worn-gear rotation (deg); tooth k enters contact at k \u00d7 {360.0 / teeth:.2f} deg (one mesh period)"
    )
    ax1.set_ylabel("mesh stiffness (N/\u00b5m)")
    modulation = "cos\u00b2((\u03b8_k \u2212 \u03b8_c)/2)"
    if not paper:
        pattern = (
            f"tooth k loses contact over \u03b4_k = severity \u00b7 L_CD \u00b7 {modulation} from the start of the path"
        )
    else:
        depth = config.wear.seed_full_scale_depth_m if config.wear is not None else SEED_FULL_SCALE_DEPTH_M
        at = (
            f"secant stiffness at the nominal static TE {te * 1e6:.2f} \u00b5m"
            if te is not None
            else "slices in contact at zero TE"
        )
        pattern = (
            f"tooth k worn at root and tip, up to severity \u00b7 {depth * 1e6:g} \u00b5m \u00b7 {modulation}\n{at}"
        )
    fig.suptitle(
        f"Stage {stage_number} ({stage.name}), {stage.driver.teeth}/{stage.driven.teeth} teeth: mesh "
        f"stiffness over one revolution of the worn {worn_name} gear ({teeth} teeth), seed wear model\n"
        f"{pattern}; most worn tooth at \u03b8_c = {math.degrees(theta_c) % 360:.0f} deg",
        fontsize=10,
    )
    ax1.grid(True, alpha=0.3)
    ax2.set_xlabel("worn-gear rotation (deg)")
    ax2.set_ylabel("mesh stiffness (N/\u00b5m)")
    ax2.set_title(
        f"Zoom: three mesh periods around the engagement of the most worn tooth (tooth {k_max}); "
        f"\u03b5\u03b1 = {g.transverse_contact_ratio:.3f}, \u03b5\u03b2 = {g.overlap_ratio:.3f}",
        fontsize=10,
    )
    ax2.grid(True, alpha=0.3)
    handles, labels = ax1.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(curves), fontsize=9)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()


def format_text(report: dict) -> str:
    """A short human-readable table of a mesh report."""
    r, iso, tv = report, report["iso6336"], report["tvms"]
    d, n = r["driver"], r["driven"]
    rows = [
        f"stage {r['stage']} ({r['name']}): driver {d['teeth']} teeth -> driven {n['teeth']} teeth",
        f"  normal module               {r['normal_module_m'] * 1e3:10.4g} mm",
        f"  helix / base helix angle    {r['helix_angle_deg']:10.4g} / {r['base_helix_angle_deg']:.4g} deg",
        f"  working pressure angle      {r['working_pressure_angle_deg']:10.4g} deg",
        f"  center distance             {r['center_distance_m'] * 1e3:10.4f} mm",
        f"  face width                  {r['face_width_m'] * 1e3:10.4g} mm",
        f"  tip diameters               {2e3 * d['tip_radius_m']:10.4f} / {2e3 * n['tip_radius_m']:.4f} mm",
        f"  base diameters              {2e3 * d['base_radius_m']:10.4f} / {2e3 * n['base_radius_m']:.4f} mm",
        f"  base pitch                  {r['base_pitch_m'] * 1e3:10.4f} mm",
        f"  path of contact L_CD        {r['path_of_contact_m'] * 1e3:10.4f} mm",
        f"  b tan(beta_b)               {r['axial_span_m'] * 1e3:10.4f} mm   ({r['regime']})",
        f"  contact ratio eps_a         {r['contact_ratio']:10.4f}",
        f"  overlap ratio eps_b         {r['overlap_ratio']:10.4f}",
        f"  total contact ratio         {r['total_contact_ratio']:10.4f}",
        f"  TVMS unworn mean / min / max {tv['mean'] / 1e6:9.1f} / {tv['min'] / 1e6:.1f} / {tv['max'] / 1e6:.1f} N/um",
        f"  TVMS mean per face width    {tv['mean_per_width_n_mm_um']:10.3f} N/(mm um)",
        f"  ISO 6336 c'_th / c'         {iso['c_prime_th']:10.3f} / {iso['c_prime']:.3f} N/(mm um)",
        f"  single pair at pitch point  {r['single_pair']['pitch_n_per_mm_um']:10.3f} N/(mm um)"
        f"  (ISO c'_th C_B {iso['c_prime_th'] * iso['C_B']:.3f}; gear body {r['single_pair']['gear_body']})",
        f"  ISO 6336 c_gamma_alpha      {iso['c_gamma_alpha']:10.3f} N/(mm um)"
        f"  (c_gamma_beta {iso['c_gamma_beta']:.3f})",
        f"  backlash normal / along LoA {r['backlash']['normal_m'] * 1e6:10.1f} / "
        f"{r['backlash']['transverse_m'] * 1e6:.1f} um ({r['backlash']['source']})",
    ]
    fr, hz = r.get("friction"), r.get("hertz")
    if fr:
        op = r["operating_point"]
        rows.append(
            f"  lubrication at              {op['driver_torque_nm']:10.4g} N m, {op['driver_speed_rpm']:.4g} rpm "
            f"(driver; {op['source']}), model {fr['model']}"
        )
        for f in (fr, r.get("friction_worn")):
            if f:
                rows += _friction_rows(f)
        rows.append(
            f"  Hertz pitch / max pressure  {hz['pitch_pressure_pa'] / 1e6:10.1f} / "
            f"{hz['max_pressure_pa'] / 1e6:.1f} MPa"
            f", pitch half-width {hz['pitch_half_width_m'] * 1e6:.1f} um"
        )
    else:
        rows.append(f"  lubrication                 n/a: {r.get('operating_point_note', '')}")
    fl = r.get("face_load")
    if fl:
        rows.append(
            f"  face-load factor K_Hbeta    {fl['face_load_factor']:10.3f}   (cycle mean; mismatch "
            f"{fl['mismatch_m'] * 1e6:.2f} um, {100 * fl['loaded_face_fraction']:.0f} % of the face loaded; "
            f"ISO 6336-1 {fl['iso6336_face_load_factor']:.3f})"
        )
    lo = r.get("loaded")
    if lo:
        rows.append(
            f"  operating point             {lo['driver_torque_nm']:10.4g} N m at {lo['driver_speed_rpm']:.4g} rpm "
            f"(driver)"
        )
        rows.append(f"  loaded stiffness unworn     {lo['unworn_mean_n_m'] / 1e6:10.1f} N/um mean")
        w = lo.get("wear")
        if w:
            rows.append(
                f"  loaded stiffness worn       {w['mean_n_m'] / 1e6:10.1f} N/um mean "
                f"({w['model']} severity {w['severity']:g}, {100 * w['relative_change_of_mean']:+.2f} %)"
            )
    return "\n".join(rows)


def _friction_rows(fr: dict) -> list:
    """Text rows of one `friction` dict (unworn or worn flanks)."""
    eff = "n/a" if fr["efficiency"] is None else f"{100 * fr['efficiency']:.3f} %"
    return [
        f"  {fr['flanks']} flanks",
        f"    friction coefficient      {fr['mean_coefficient']:10.4f} mean ({fr['min_coefficient']:.4f} .. "
        f"{fr['max_coefficient']:.4f}); ISO/TR 14179-2 mean {fr['iso14179_mean_coefficient']:.4f}",
        f"    central film / film ratio {fr['central_film_thickness_m'] * 1e6:10.3f} um / {fr['film_ratio']:.3f} "
        f"({fr['regime']}), composite roughness {fr['composite_roughness_m'] * 1e6:.3f} um",
        f"    friction loss / efficiency{fr['power_loss_w']:10.4g} W / {eff}",
        f"    flash / contact temp.     {fr['max_flash_temperature_c']:10.1f} K / "
        f"{fr['max_contact_temperature_c']:.1f} deg C (max)",
    ]


def write_atomic(path: Path, data: bytes):
    """Write `data` (bytes) to `path` through a temporary sibling and a rename."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


CSV_SIGNATURE = "# gearbox-mbs mesh:"  # first line of every --tvms-csv file


def csv_written_here(path: Path) -> bool:
    """Whether the file at `path` is a --tvms-csv file this program wrote (its first line)."""
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            return fh.readline().startswith(CSV_SIGNATURE)
    except OSError:
        return False
