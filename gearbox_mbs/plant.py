"""The two-stage gearbox as lumped parameters: what both the Exudyn model and the 18-DoF
reference are built from.

Degrees of freedom (this order everywhere, SI units): for each gear i = 0..3 (gear1 = stage-1
driver on the input shaft, gear2 = stage-1 driven and gear3 = stage-2 driver on the
intermediate shaft, gear4 = stage-2 driven on the output shaft) x, y (bearing plane, m),
z (axial, m), theta (rad); then the driver rotor theta (index 16) and the load rotor theta
(index 17). Every theta is positive in its own shaft's direction of rotation, so all running
speeds are positive; the line-of-action vectors carry the physical directions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from gearbox_mbs.config import GearboxConfig, GearConfig
from gearbox_mbs.drive_models import GeneratorLoad, InductionMotor
from gearbox_mbs.errors import ConfigError
from gearbox_mbs.mesh_setup import StageMesh, stage_mesh
from gearbox_mbs.topology import DRIVER, GEAR_NAMES, LOAD, N_DOF, SHAFT_GEARS, TOPOLOGY, GearboxTopology, dof
from user_forces.fillet_foundation import hub_torsional_stiffness
from user_forces.mesh_force import HelicalMeshForce
from user_forces.mesh_kinematics import THETA_1, THETA_2, MeshKinematics
from user_forces.mesh_tables import OperatingPoint


def bearing_springs(plant):
    """(coordinate index, stiffness N/m, damping N s/m) of each bearing spring-damper to the
    housing: x and y radial, z axial, for every gear of `plant` (a GearboxPlant)."""
    for i, g in enumerate(plant.gears):
        yield dof(i, "x"), g.radial_stiffness_n_m, g.radial_damping_ns_m
        yield dof(i, "y"), g.radial_stiffness_n_m, g.radial_damping_ns_m
        yield dof(i, "z"), g.axial_stiffness_n_m, g.axial_damping_ns_m


class ShaftSpeeds(NamedTuple):
    """Speeds of the three shafts (rad/s)."""

    input_rad_s: float
    intermediate_rad_s: float
    output_rad_s: float


class MeshFrequencies(NamedTuple):
    """Mesh frequencies of the two stages (Hz)."""

    stage1_hz: float
    stage2_hz: float


@dataclass(frozen=True)
class GearBody:
    name: str
    mass_kg: float
    inertia_kg_m2: float
    radial_stiffness_n_m: float
    axial_stiffness_n_m: float
    radial_damping_ns_m: float
    axial_damping_ns_m: float
    # Used by the 3D variants only (docs/model.md, "The rigid3d variant"): the inertia about a
    # diameter through the centre (kg m^2) and the bearings' tilt stiffness and damping.
    diametral_inertia_kg_m2: float = 0.0
    tilt_stiffness_nm_rad: float = 0.0
    tilt_damping_nms_rad: float = 0.0


@dataclass(frozen=True)
class Shaft:
    name: str
    dof_a: int  # upstream theta
    dof_b: int  # downstream theta
    stiffness_nm_rad: float
    damping_nms_rad: float


def hub_stiffnesses_nm_rad(config: GearboxConfig) -> dict:
    """Each gear's hub spring (N m/rad), in series with the torsion of the shaft it sits on.

    With `gear_body = "local"` the wind-up of a gear's body between its bore and its root circle
    is not in the mesh stiffness (user_forces.fillet_foundation: the FE reference shows it turns
    the rim against the hub), so it is here: 4 pi G b / (1/r_int^2 - 1/r_f^2). With "sainsot"
    the mesh carries it, and the hub is rigid (inf). Keys gear1..gear4.
    """
    shear = config.material.youngs_modulus_pa / (2.0 * (1.0 + config.material.poisson_ratio))
    out = {}
    names = iter(GEAR_NAMES)
    for stage in config.stages:
        for gear in (stage.geometry.gear1, stage.geometry.gear2):
            out[next(names)] = (
                math.inf
                if stage.gear_body == "sainsot"
                else hub_torsional_stiffness(gear.root_radius_m, gear.bore_radius_m, shear, stage.face_width_m)
            )
    return out


@dataclass
class Mesh:
    """One helical mesh between gear `driver` and gear `driven` (indices 0..3).

    `kinematics` holds its geometry (TE, its gradient and rate, the force map, the mesh power:
    user_forces/mesh_kinematics.py) on the mesh's 8 coordinates, which are the plant
    coordinates `coordinates` (indices into the 18); `force` the contact physics.
    """

    name: str
    driver: int
    driven: int
    kinematics: MeshKinematics
    force: HelicalMeshForce
    stage_mesh: StageMesh
    damping_ns_m: float

    @property
    def coordinates(self) -> tuple:
        """Plant indices (8,) of [x1, y1, theta1, z1, x2, y2, theta2, z2] (mesh_kinematics order)."""
        return tuple(dof(g, axis) for g in (self.driver, self.driven) for axis in ("x", "y", "t", "z"))

    @property
    def base_radius_1_m(self) -> float:
        return self.kinematics.base_radius_1_m

    @property
    def base_radius_2_m(self) -> float:
        return self.kinematics.base_radius_2_m

    @property
    def tan_base_helix(self) -> float:
        return self.kinematics.tan_base_helix

    @property
    def line_of_action(self) -> tuple:
        return self.kinematics.line_of_action

    @property
    def sliding_direction(self) -> tuple:
        return self.kinematics.sliding_direction


@dataclass
class GearboxPlant:
    config: GearboxConfig
    gears: list
    driver_inertia_kg_m2: float
    load_inertia_kg_m2: float
    shafts: list
    meshes: list
    motor: InductionMotor
    load: GeneratorLoad
    speeds_rad_s: np.ndarray  # (18,) nominal speeds of every coordinate
    initial_positions: np.ndarray  # (18,) loaded static state at the start
    operating: dict = field(default_factory=dict)
    topology: GearboxTopology = TOPOLOGY
    # The input drive when it varies in time (gearbox_mbs/input_drive.py): torque(t, speed);
    # None: the induction machine `motor` at its fixed synchronous speed.
    drive: object = None

    @property
    def mass_vector(self) -> np.ndarray:
        """Diagonal of the mass matrix (kg, kg m^2), shape (18,)."""
        m = np.zeros(N_DOF)
        for i, g in enumerate(self.gears):
            m[4 * i : 4 * i + 3] = g.mass_kg
            m[4 * i + 3] = g.inertia_kg_m2
        m[DRIVER], m[LOAD] = self.driver_inertia_kg_m2, self.load_inertia_kg_m2
        return m

    @property
    def shaft_speeds_rad_s(self):
        """Nominal speeds of the input, intermediate and output shafts, a ShaftSpeeds (rad/s)."""
        return ShaftSpeeds(*(float(self.speeds_rad_s[j]) for j in self.topology.shaft_speed_coordinates))

    @property
    def mesh_frequencies_hz(self):
        """Nominal mesh frequencies of stage 1 and 2, a MeshFrequencies (Hz)."""
        w = self.speeds_rad_s
        return MeshFrequencies(
            *(float(w[dof(m.driver, "t")]) * m.stage_mesh.stage.driver.teeth / (2 * math.pi) for m in self.meshes)
        )


def disc_properties(
    gear: GearConfig, pitch_radius_m: float, face_width_m: float, density_kg_m3: float, shaft_share=(0.0, 0.0)
):
    """Mass (kg) and polar inertia (kg m^2) of a gear on its shaft.

    The gear is an annulus from bore to pitch circle of width `face_width_m` (m) and density
    `density_kg_m3`, unless the config gives its mass_kg / inertia_kg_m2; `shaft_share` is the
    (mass kg, polar inertia kg m^2) of the part of its shaft lumped into it (`shaft_shares`),
    added in either case.
    """
    ro, ri = pitch_radius_m, gear.bore_diameter_m / 2
    mass = density_kg_m3 * math.pi * (ro**2 - ri**2) * face_width_m
    inertia = 0.5 * mass * (ro**2 + ri**2)
    return (
        (gear.mass_kg if gear.mass_kg is not None else mass) + shaft_share[0],
        (gear.inertia_kg_m2 if gear.inertia_kg_m2 is not None else inertia) + shaft_share[1],
    )


def shaft_properties(diameter_m: float, length_m: float, density_kg_m3: float):
    """Mass (kg) and polar inertia about its axis (kg m^2) of a solid cylindrical shaft of
    diameter `diameter_m` (m) and length `length_m` (m): m = rho pi d^2 L / 4, J = m d^2 / 8."""
    mass = density_kg_m3 * math.pi * diameter_m**2 * length_m / 4.0
    return mass, mass * diameter_m**2 / 8.0


def diametral_inertia(
    mass_kg: float,
    polar_inertia_kg_m2: float,
    face_width_m: float,
    shaft_share_mass_kg=0.0,
    shaft=None,
    share_fraction=0.5,
) -> float:
    """Inertia (kg m^2) of a gear on its shaft about a diameter through its centre.

    The disc of mass `mass_kg` (kg) and polar inertia `polar_inertia_kg_m2` (kg m^2) and width
    `face_width_m` (m): J_d = J_p / 2 + m b^2 / 12 (an annulus; the same relation for a
    config-given mass and inertia). The shaft share `shaft_share_mass_kg` (kg) of a `shaft`
    (a ShaftConfig with diameter_m and length_m, or None) is a solid cylinder centred on the gear,
    of the share's part l = `share_fraction` L of the shaft's length (`shaft_shares`):
    m_s (3 (d/2)^2 + l^2) / 12."""
    disc = 0.5 * polar_inertia_kg_m2 + mass_kg * face_width_m**2 / 12.0
    if shaft is None or shaft.diameter_m is None:
        return disc
    length = share_fraction * shaft.length_m
    return disc + shaft_share_mass_kg * (3.0 * (shaft.diameter_m / 2) ** 2 + length**2) / 12.0


def bearing_tilt(bearing, shaft, face_width_m: float):
    """(tilt stiffness N m/rad, tilt damping N m s/rad) of a gear's bearings.

    The config's values (`bearing`, a BearingConfig) when given; otherwise those of two equal
    bearings a span L apart with the gear midway, whose radial stiffness and damping add up to
    the gear's: k_tilt = k_r L^2 / 4, c_tilt = c_r L^2 / 4. L is the `shaft`'s length_mm (the
    length between its bearings) or, for a shaft without one, twice the face width
    `face_width_m` (m): bearings against the gear's faces."""
    span = shaft.length_m if shaft is not None and shaft.length_m is not None else 2.0 * face_width_m
    k = bearing.tilt_stiffness_nm_rad
    c = bearing.tilt_damping_nms_rad
    return (
        bearing.radial_stiffness_n_m * span**2 / 4.0 if k is None else k,
        bearing.radial_damping_ns_m * span**2 / 4.0 if c is None else c,
    )


def pitch_points(mesh) -> tuple:
    """((x1, y1), (x2, y2)): where the mesh force acts in the bearing plane relative to the
    driver's and the driven gear's centre (m): the operating pitch point, on the line of centres
    at the working pitch radii r_w = r_b / cos(alpha_w). `mesh` is a Mesh."""
    stage = mesh.stage_mesh.stage
    cos_a = math.cos(stage.geometry.working_pressure_angle_rad)
    phi = stage.line_of_centers_angle_rad
    ec = (math.cos(phi), math.sin(phi))  # from the driver's centre to the driven gear's
    r1, r2 = mesh.base_radius_1_m / cos_a, mesh.base_radius_2_m / cos_a
    return (r1 * ec[0], r1 * ec[1]), (-r2 * ec[0], -r2 * ec[1])


# Which lumped inertias each shaft joins (config [[shaft]] names), in the lumped model's order.
SHAFT_ENDS = {"input": ("driver_rotor", "gear1"), "intermediate": ("gear2", "gear3"), "output": ("gear4", "load_rotor")}


def shaft_shares(config: GearboxConfig) -> dict:
    """(mass kg, polar inertia kg m^2) lumped into each gear and rotor from the shafts.

    A shaft's mass and inertia are split between the two inertias it joins (SHAFT_ENDS) by the
    lever rule on where they sit along it (`lever_shares`): the intermediate shaft's gears at
    its gear_positions_mm, a rotor at the coupling (`ShaftConfig.coupling_m`) and the gear of an
    end shaft at its gear_positions_mm; half and half only when a shaft gives no positions. A
    shaft without diameter_mm and length_mm is massless. Keys: "gear1".."gear4", "driver_rotor",
    "load_rotor".
    """
    shares = {name: (0.0, 0.0) for ends in SHAFT_ENDS.values() for name in ends}
    for shaft in config.shafts:
        if shaft.diameter_m is None:
            continue
        m, j = shaft_properties(shaft.diameter_m, shaft.length_m, config.material.density_kg_m3)
        positions = shaft_end_positions(shaft)
        fractions = (0.5, 0.5) if positions is None else lever_shares(shaft.length_m, *positions)
        for end, f in zip(SHAFT_ENDS[shaft.name], fractions):
            shares[end] = (shares[end][0] + f * m, shares[end][1] + f * j)
    return shares


def shaft_end_positions(shaft) -> tuple | None:
    """(a, b): where the two inertias a shaft joins sit along it (m, SHAFT_ENDS' order), or None
    when the config does not say (no gear_positions_mm)."""
    if shaft.length_m is None or shaft.gear_positions_m is None:
        return None
    if shaft.name == "intermediate":
        return tuple(shaft.gear_positions_m[:2])
    gear = shaft.gear_positions_m[0]
    rotor = shaft.coupling_m
    return (rotor, gear) if shaft.name == "input" else (gear, rotor)


def lever_shares(length_m: float, a_m: float, b_m: float) -> tuple:
    """(f_a, f_b): the fractions of a uniform shaft 0 <= s <= `length_m` (m) lumped into points at
    s = a and s = b (m, different): each element of the shaft goes to the two by the lever rule,
    (b - s) / (b - a) to a, clipped to [0, 1] (an overhang beyond a point goes wholly to it), so
    the part between them splits half and half and f_a + f_b = 1."""
    lo, hi = min(a_m, b_m), max(a_m, b_m)
    if hi - lo <= 0.0:
        return 0.5, 0.5
    between = hi - lo
    to_lo = (lo + 0.5 * between) / length_m  # the overhang below lo, and half of the span
    to_lo = min(max(to_lo, 0.0), 1.0)
    return (to_lo, 1.0 - to_lo) if a_m <= b_m else (1.0 - to_lo, to_lo)


def line_of_action_vectors(working_pressure_angle_rad, line_of_centers_angle_rad, driver_counterclockwise):
    """(n, e_t): unit line of action (driver pushes driven along n) and the driver's surface
    velocity direction at the contact, in the housing x-y plane."""
    a, phi = working_pressure_angle_rad, line_of_centers_angle_rad
    ec = np.array([math.cos(phi), math.sin(phi)])
    rot = np.array([-ec[1], ec[0]])
    n = math.sin(a) * ec + math.cos(a) * rot
    et = np.array([-n[1], n[0]])
    if not driver_counterclockwise:
        # A clockwise driver is the mirror image across the line of centres.
        n, et = 2 * (n @ ec) * ec - n, 2 * (et @ ec) * ec - et
    return tuple(float(v) for v in n), tuple(float(v) for v in et)


def gearbox_plant(
    config: GearboxConfig, severity=None, input_speed_rad_s=None, wear_maps=None, mesh_mismatches_m=None
) -> GearboxPlant:
    """Lumped parameters, mesh forces and the loaded initial state of the two-stage gearbox.

    `severity` overrides config.wear.severity (0..1). `input_speed_rad_s` (rad/s) sets the
    input speed of the operating point instead of the motor's balance with the load (a
    prescribed input torque, or a point of the Campbell diagram); the load torque follows from
    the load model at that speed. `wear_maps` {stage index (0-based): WearMap} replaces the
    wear the config's model would give those stages (wear grown over hours: jobs.wear_run).
    `mesh_mismatches_m` (m, one per stage, or None): the misalignment across the face the 3D
    kinds' static deflection gives (models.face_alignment), added to each stage's own."""
    if not config.is_gearbox:
        raise ConfigError("[driver]: the config has no gearbox dynamics sections ([driver], [load], ...)")
    if severity is not None and not 0.0 <= severity <= 1.0:
        raise ConfigError(f"--severity {severity}: allowed values in [0, 1]")
    s1, s2 = config.stages
    g1, g2 = s1.geometry, s2.geometry
    ratio1, ratio2 = s1.driven.teeth / s1.driver.teeth, s2.driven.teeth / s2.driver.teeth
    motor = InductionMotor(
        config.driver.synchronous_speed_rad_s, config.driver.breakdown_torque_nm, config.driver.breakdown_slip
    )
    load = GeneratorLoad(config.load.model, config.load.torque_nm, config.load.reference_speed_rad_s)

    # Lossless operating point: the speed at which the motor torque balances the load.
    w_in = (
        motor.speed_at_torque(load.torque(config.load.reference_speed_rad_s) / (ratio1 * ratio2))
        if input_speed_rad_s is None
        else float(input_speed_rad_s)
    )
    for _ in range(0 if input_speed_rad_s is not None else 50):
        t_in = load.torque(w_in / (ratio1 * ratio2)) / (ratio1 * ratio2)
        w_new = motor.speed_at_torque(t_in)
        if abs(w_new - w_in) < 1e-12 * w_in:
            break
        w_in = w_new
    w_mid, w_out = w_in / ratio1, w_in / (ratio1 * ratio2)
    t_out = load.torque(w_out)
    t_mid = t_out / ratio2
    if input_speed_rad_s is not None:
        t_in = t_mid / ratio1

    shares = shaft_shares(config)
    rho = config.material.density_kg_m3
    gears = []
    for gname, (stage, gear, radius) in zip(
        GEAR_NAMES,
        (
            (s1, s1.driver, g1.gear1.pitch_radius_m),
            (s1, s1.driven, g1.gear2.pitch_radius_m),
            (s2, s2.driver, g2.gear1.pitch_radius_m),
            (s2, s2.driven, g2.gear2.pitch_radius_m),
        ),
    ):
        m, j = disc_properties(gear, radius, stage.face_width_m, config.material.density_kg_m3, shares[gname])
        b = config.bearing(gname)
        shaft = config.shaft(TOPOLOGY.shaft_names[TOPOLOGY.gear_shafts[len(gears)] - 1])
        share_m, share_j = shares[gname]
        whole = 0.0 if shaft.diameter_m is None else shaft_properties(shaft.diameter_m, shaft.length_m, rho)[0]
        fraction = share_m / whole if whole > 0 else 0.0
        j_d = diametral_inertia(m - share_m, j - share_j, stage.face_width_m, share_m, shaft, fraction)
        k_tilt, c_tilt = bearing_tilt(b, shaft, stage.face_width_m)
        gears.append(
            GearBody(
                gname,
                m,
                j,
                b.radial_stiffness_n_m,
                b.axial_stiffness_n_m,
                b.radial_damping_ns_m,
                b.axial_damping_ns_m,
                j_d,
                k_tilt,
                c_tilt,
            )
        )
    shafts = []
    hubs = hub_stiffnesses_nm_rad(config)
    # A beam shaft of the flexible variant carries its own torsion and no hub springs yet (README,
    # gear_body): its lumped spring (static state, the rotor couplings) stays the configured one.
    beams = set(config.model.flexible_shafts) if config.model.kind == "flexible" else set()
    for name, (a, b) in zip(TOPOLOGY.shaft_names, TOPOLOGY.shaft_ends):
        sc = config.shaft(name)
        on_hubs = () if name in beams else SHAFT_GEARS[name]
        compliance = 1.0 / sc.torsional_stiffness_nm_rad + sum(1.0 / hubs[g] for g in on_hubs)
        shafts.append(Shaft(name, a, b, 1.0 / compliance, sc.torsional_damping_nms_rad))

    meshes = []
    for index, (stage, (drv, drn), torque, speed, ccw) in enumerate(
        zip((s1, s2), TOPOLOGY.stage_gears, (t_in, t_mid), (w_in, w_mid), TOPOLOGY.driver_counterclockwise)
    ):
        sm = stage_mesh(
            config,
            index,
            OperatingPoint(torque, speed),
            config.wear,
            severity,
            (wear_maps or {}).get(index),
            system_mismatch_m=mesh_mismatches_m[index] if mesh_mismatches_m is not None else 0.0,
        )
        geo = stage.geometry
        j1, j2 = gears[drv].inertia_kg_m2, gears[drn].inertia_kg_m2
        rb1, rb2 = geo.gear1.base_radius_m, geo.gear2.base_radius_m
        m_e = j1 * j2 / (j1 * rb2**2 + j2 * rb1**2)
        c = 2.0 * stage.mesh_damping_ratio * math.sqrt(sm.table.mean_stiffness_n_m * m_e)
        n, et = line_of_action_vectors(geo.working_pressure_angle_rad, stage.line_of_centers_angle_rad, ccw)
        centres = (math.cos(stage.line_of_centers_angle_rad), math.sin(stage.line_of_centers_angle_rad))
        kinematics = MeshKinematics(rb1, rb2, math.tan(geo.base_helix_angle_rad), n, et, centres)
        force = HelicalMeshForce(sm.table, c, sm.back_table, sm.backlash_m)
        meshes.append(Mesh(stage.name, drv, drn, kinematics, force, sm, c))

    speeds = np.zeros(N_DOF)
    for i, w in enumerate((w_in, w_mid, w_mid, w_out)):
        speeds[dof(i, "t")] = w
    speeds[DRIVER], speeds[LOAD] = w_in, w_out
    plant = GearboxPlant(
        config,
        gears,
        config.driver.rotor_inertia_kg_m2 + shares["driver_rotor"][1],
        config.load.rotor_inertia_kg_m2 + shares["load_rotor"][1],
        shafts,
        meshes,
        motor,
        load,
        speeds,
        np.zeros(N_DOF),
        {"driver_torque_nm": t_in, "load_torque_nm": t_out},
    )
    plant.initial_positions = static_state(plant).positions
    return plant


class MeshLoad(NamedTuple):
    """The load a mesh carries at rest (damping part zero): normal force, friction force (N),
    friction torques on gear 1 and 2 (N m), and the TE that carries them (m)."""

    normal_force_n: float
    friction_force_n: float
    friction_torque_1_nm: float
    friction_torque_2_nm: float
    te_m: float


@dataclass(frozen=True)
class StaticState:
    """The loaded static state: `positions` (18,) plant coordinates (m, rad) with the driver
    rotor at angle 0, and `mesh_loads` one MeshLoad per mesh (stage order)."""

    positions: np.ndarray
    mesh_loads: tuple


def static_state(plant: GearboxPlant, iterations=10) -> StaticState:
    """Loaded static deflections of `plant` at its nominal load torque.

    The chain is statically determinate: the load torque fixes each mesh force, the table
    gives the TE that carries it, the shafts twist and the bearings yield under it. The mesh
    tables depend on the roll position, which depends on the deflections: a few passes settle it.
    """
    q = np.zeros(N_DOF)
    t_load = plant.load.torque(plant.speeds_rad_s[LOAD])
    m1, m2 = plant.meshes
    k_shaft = {sh.name: sh.stiffness_nm_rad for sh in plant.shafts}
    for _ in range(iterations):
        q_new = np.zeros(N_DOF)
        f2 = _mesh_load_for_torque(m2, m2.kinematics.roll_position(q[list(m2.coordinates)]), t_load)
        t_gear3 = -_mesh_forces(m2, f2)[THETA_1]  # what the intermediate shaft must deliver
        f1 = _mesh_load_for_torque(m1, m1.kinematics.roll_position(q[list(m1.coordinates)]), t_gear3)
        t_gear1 = -_mesh_forces(m1, f1)[THETA_1]
        for mesh, load in ((m1, f1), (m2, f2)):
            forces = _mesh_forces(mesh, load)
            for gear, offset in ((mesh.driver, 0), (mesh.driven, 4)):
                body = plant.gears[gear]
                q_new[dof(gear, "x")] += forces[offset] / body.radial_stiffness_n_m
                q_new[dof(gear, "y")] += forces[offset + 1] / body.radial_stiffness_n_m
                q_new[dof(gear, "z")] += forces[offset + 3] / body.axial_stiffness_n_m
        q_new[dof(0, "t")] = -t_gear1 / k_shaft["input"]
        q_new[dof(1, "t")] = _driven_angle(m1, q_new, f1.te_m)
        q_new[dof(2, "t")] = q_new[dof(1, "t")] - t_gear3 / k_shaft["intermediate"]
        q_new[dof(3, "t")] = _driven_angle(m2, q_new, f2.te_m)
        q_new[LOAD] = q_new[dof(3, "t")] - t_load / k_shaft["output"]
        done = np.allclose(q_new, q, rtol=1e-10, atol=1e-14)
        q = q_new
        if done:
            break
    return StaticState(q, (f1, f2))


def back_flank_positions(plant: GearboxPlant, preload=1.0) -> np.ndarray:
    """Plant coordinates (18,) (m, rad) with every mesh pressed on its back flanks by `preload`
    (-) times the deflection its drive flanks carry in the loaded static state (a negative
    `preload` leaves the teeth that far inside the backlash), as just
    after a torque reversal of `preload` times the plant's load: the static positions with each
    driven gear and everything downstream of it turned forward until the back-flank deflection
    -b - TE_b is that (shafts untwisted by the turn, bearings as loaded).
    Released under the nominal torques, the teeth leave the back flanks, cross the backlash and
    strike the drive flanks (docs/model.md, "Backlash and back-flank contact")."""
    q = np.array(plant.initial_positions, dtype=float)
    m1, m2 = plant.meshes
    ratio2 = m2.kinematics.base_radius_1_m / m2.kinematics.base_radius_2_m
    # Each mesh's driven gear leads by the turn; the gears behind it follow through the next ratio.
    followers = (
        (m1, {dof(1, "t"): 1.0, dof(2, "t"): 1.0, dof(3, "t"): ratio2, LOAD: ratio2}),
        (m2, {dof(3, "t"): 1.0, LOAD: 1.0}),
    )
    for mesh, turns in followers:
        coords = list(mesh.coordinates)
        back_te = mesh.kinematics.back_flank().transmission_error(q[coords])
        turn = (back_te + mesh.force.backlash_m + preload * mesh.kinematics.transmission_error(q[coords])) / (
            mesh.kinematics.base_radius_2_m
        )
        for j, scale in turns.items():
            q[j] += turn * scale
    return q


def transmission_error(mesh: Mesh, q, dq=None):
    """Transverse TE (m) of a mesh for plant coordinates q (18,) or (18, n), or its rate (m/s)
    for velocities dq of the same shape; a float or (n,)."""
    v = np.asarray(q if dq is None else dq, dtype=float)
    return mesh.kinematics.transmission_error(v[list(mesh.coordinates)])


def _mesh_forces(mesh: Mesh, load: MeshLoad) -> np.ndarray:
    """Generalized forces (8,) of a MeshLoad on the mesh's coordinates (N, N m)."""
    return mesh.kinematics.generalized_forces(
        load.normal_force_n, load.friction_force_n, load.friction_torque_1_nm, load.friction_torque_2_nm
    )


def _driven_angle(mesh: Mesh, q, te):
    """Driven-gear angle (rad) that gives transmission error `te` (m) with the other coordinates of q."""
    q = q.copy()
    q[dof(mesh.driven, "t")] = 0.0
    return (te - transmission_error(mesh, q)) / mesh.kinematics.te_gradient[THETA_2]


def _mesh_load_for_torque(mesh: Mesh, roll_m, torque_nm) -> MeshLoad:
    """The MeshLoad with which the mesh drives its driven gear with `torque_nm` (N m) at roll
    position `roll_m` (m), at rest (no damping)."""

    def load_at(te):
        n_t, _, fr, t1, t2 = mesh.force.evaluate(roll_m, te, 0.0)
        return MeshLoad(n_t, fr, t1, t2, te)

    def driving(te):
        return _mesh_forces(mesh, load_at(te))[THETA_2]

    lo, hi = 0.0, 1e-6
    while driving(hi) < torque_nm:
        hi *= 2.0
        if hi > 1e-2:
            raise ConfigError("load.torque_nm: the meshes cannot carry this torque (no contact at 10 mm of TE)")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if driving(mid) < torque_nm:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-16:
            break
    return load_at(0.5 * (lo + hi))
