"""The two-stage gearbox with flexible shafts (`[model] kind = "flexible"`, docs/model.md, "The
flexible variant").

The rigid3d gearbox (models.rigid3d.Rigid3dBuilder) with the shafts named in `[model]
flexible_shafts` (default the intermediate one) as beams (beam_shaft): each gear of such a
shaft is a rigid body on the beam node at its position, sharing that node; its bearings are
spring-dampers at the bearing seats (the `[[bearing]]` entries the shaft's `seat_bearings`
name); the shaft's torsional spring is the beam itself; its `torsional_damping_nms_rad` stays
a discrete torsional damper between the spins of its two gears, as in the lumped model. The
meshes, rotors, drive and the rigid shafts are rigid3d's, unchanged.

The plant handed to the builder (`flexible_plant`) is the lumped plant with the gears of the
beam shafts bare (their shaft is in the beam), without bearings at their centres and without
tilt springs, and the beam shafts' torsional stiffness zero: so every lumped and rigid3d
bookkeeping of bearings, shafts and kinetic energy stays right, and the beam's own energies
(Exudyn's, per element) and the seats' come in through `beam_energy_terms`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from gearbox_mbs.beam_shaft import ShaftGeometry, add_beam_shaft, shaft_layout, torsional_stiffness_nm_rad
from gearbox_mbs.config import GearboxConfig, ShaftConfig
from gearbox_mbs.exudyn_import import ObjectRigidBody, SensorBody, SensorNode, exu
from gearbox_mbs.models.reduced_shaft import ReducedShaft, craig_bampton, shaft_with_gears
from gearbox_mbs.models.rigid3d import PLANT_AXIS_COORDINATE, Rigid3dBuilder, Rigid3dGearbox, gear_frames, gear_inertia
from gearbox_mbs.plant import GearboxPlant, diametral_inertia, shaft_shares
from gearbox_mbs.topology import DRIVER, GEAR_NAMES, LOAD, N_DOF, SHAFT_GEARS, dof

SEAT_AXES = (("z", 0), ("x", 1), ("y", 2))  # plant axis and the Exudyn node coordinate it is


def shaft_geometry(shaft: ShaftConfig) -> ShaftGeometry:
    """The beam geometry (SI) of a `[[shaft]]` made flexible (config checked it: diameter,
    length, gear positions, enough elements)."""
    return ShaftGeometry(
        length_m=shaft.length_m,
        section_diameters_m=shaft.section_diameters_m or (shaft.diameter_m,),
        gear_positions_m=shaft.gear_positions_m,
        bearing_positions_m=shaft.bearing_positions_m or (0.0, shaft.length_m),
        elements=shaft.elements,
        step_positions_m=shaft.step_positions_m,
        coupling_positions_m=() if shaft.coupling_m is None else (shaft.coupling_m,),
    )


def coupling_stiffness_nm_rad(shaft_stiffness_nm_rad: float, beam_stiffness_nm_rad: float) -> float:
    """Torsional stiffness (N m/rad) of the coupling between a rotor and its beam shaft: what,
    in series with the beam between the coupling and the gear (`beam_stiffness_nm_rad`), gives
    the `[[shaft]]`'s torsional stiffness from rotor to gear, 1 / (1/k_shaft - 1/k_beam) (config
    refuses a beam as soft as the shaft or softer)."""
    return 1.0 / (1.0 / shaft_stiffness_nm_rad - 1.0 / beam_stiffness_nm_rad)


def seat_bearing_names(shaft: ShaftConfig, n_seats: int) -> tuple:
    """The gear whose `[[bearing]]` each seat takes (the config's `seat_bearings`, else the
    shaft's gears in turn)."""
    if shaft.seat_bearings is not None:
        return shaft.seat_bearings
    gears = SHAFT_GEARS[shaft.name]
    return tuple(gears[i % len(gears)] for i in range(n_seats))


@dataclass(frozen=True)
class Seat:
    """A bearing seat on a beam: the beam node index `node` (0-based along the shaft) and its
    spring-dampers, N/m and N s/m, radial (x, y) and axial (z)."""

    node: int
    radial_stiffness_n_m: float
    axial_stiffness_n_m: float
    radial_damping_ns_m: float
    axial_damping_ns_m: float


def seats_of(plant: GearboxPlant, shaft: ShaftConfig, seat_nodes) -> list:
    """One Seat per bearing seat of `shaft` at the beam node indices `seat_nodes`: each takes
    the named gear's bearing of the lumped `plant`, shared equally among the seats naming it."""
    names = seat_bearing_names(shaft, len(seat_nodes))
    out = []
    for node, name in zip(seat_nodes, names):
        g = plant.gears[GEAR_NAMES.index(name)]
        share = 1.0 / names.count(name)
        out.append(
            Seat(
                int(node),
                share * g.radial_stiffness_n_m,
                share * g.axial_stiffness_n_m,
                share * g.radial_damping_ns_m,
                share * g.axial_damping_ns_m,
            )
        )
    return out


def flexible_shafts(config: GearboxConfig) -> tuple:
    """The names of the shafts the flexible variant makes beams (`[model] flexible_shafts`)."""
    return tuple(config.model.flexible_shafts)


def bare_gear(plant: GearboxPlant, gear: int):
    """(mass kg, polar kg m^2, diametral kg m^2) of gear `gear` of the lumped `plant` without
    its lumped share of the shaft (a beam carries the shaft)."""
    g = plant.gears[gear]
    share_m, share_j = shaft_shares(plant.config)[g.name]
    m, j = g.mass_kg - share_m, g.inertia_kg_m2 - share_j
    stage = next(k for k, pair in enumerate(plant.topology.stage_gears) if gear in pair)
    return m, j, diametral_inertia(m, j, plant.meshes[stage].stage_mesh.stage.face_width_m)


def flexible_plant(plant: GearboxPlant) -> GearboxPlant:
    """`plant` as the flexible builder needs it: the gears of the beam shafts bare (mass and
    inertias of the gear alone: the beam carries the shaft), without bearings or tilt springs
    at their centres (theirs are at the seats), the rotors of beam end shafts without their share
    of the shaft, the beam shafts' torsional stiffness zero (the beam, and a rotor's coupling, are
    the spring; the damping stays, from gear to gear or rotor to gear). Meshes and the static
    state unchanged."""
    config = plant.config
    names = flexible_shafts(config)
    shares = shaft_shares(config)
    gears = list(plant.gears)
    # A reduced shaft's body carries its gears' mass and inertia (models.reduced_shaft).
    carried = 0.0 if config.model.shaft_model == "reduced" else 1.0
    for name in names:
        for gname in SHAFT_GEARS[name]:
            i = GEAR_NAMES.index(gname)
            g = gears[i]
            m, j, j_d = bare_gear(plant, i)
            gears[i] = dataclasses.replace(
                g,
                mass_kg=carried * m,
                inertia_kg_m2=carried * j,
                diametral_inertia_kg_m2=carried * j_d,
                radial_stiffness_n_m=0.0,
                axial_stiffness_n_m=0.0,
                radial_damping_ns_m=0.0,
                axial_damping_ns_m=0.0,
                tilt_stiffness_nm_rad=0.0,
                tilt_damping_nms_rad=0.0,
            )
    shafts = [dataclasses.replace(s, stiffness_nm_rad=0.0) if s.name in names else s for s in plant.shafts]
    rotors = {
        "driver_inertia_kg_m2": plant.driver_inertia_kg_m2 - ("input" in names) * shares["driver_rotor"][1],
        "load_inertia_kg_m2": plant.load_inertia_kg_m2 - ("output" in names) * shares["load_rotor"][1],
    }
    return dataclasses.replace(plant, gears=gears, shafts=shafts, **rotors)


@dataclass
class ReducedRecord:
    """A Craig-Bampton shaft in a built model: its ReducedShaft, the Exudyn node of each
    interface node (in the reduction's order), the modal node (None without modes), the
    GenericODE2 object, the state sensors [(coordinates, rates) per node of `nodes_all`]."""

    shaft: ReducedShaft
    interface_nodes: list
    modal_node: int | None
    body: int
    sensors: list

    @property
    def nodes_all(self) -> list:
        return [*self.interface_nodes, *([] if self.modal_node is None else [self.modal_node])]

    def rigid_spin(self) -> np.ndarray:
        """(b + r,) the reduced coordinates of a unit rigid spin: 1 on every interface spin."""
        out = np.zeros(self.shaft.mass.shape[0])
        k = 0
        for _, coordinates in self.shaft.interface:
            for c in coordinates:
                out[k] = 1.0 if c == 3 else 0.0
                k += 1
        return out


@dataclass
class BeamRecord:
    """One beam shaft in a built model: its name, node positions x_m (n,) m, Exudyn nodes and
    elements, the seats (Seat), the sensor numbers of its element energies and seat states, the
    beam's torsional stiffness between its torque-carrying points (N m/rad: gear to gear, or
    coupling to gear), and for an end shaft its rotor coupling."""

    name: str
    x_m: np.ndarray
    nodes: list
    elements: list
    seats: list
    energy_sensors: list
    seat_sensors: list
    torsional_stiffness_nm_rad: float
    # (rotor plant index, coupling stiffness N m/rad, sensor of the coupling node, its column of the spin)
    coupling: tuple | None = None
    reduced: ReducedRecord | None = None  # a Craig-Bampton shaft (shaft_model = "reduced")


@dataclass
class FlexibleGearbox(Rigid3dGearbox):
    """The built flexible system: a Rigid3dGearbox (its `plant` the flexible_plant) plus its
    beams (BeamRecord per beam shaft) and the sensors of the gears' and rotors' accelerations
    (gear index 0..3 or rotor plant index -> sensor)."""

    beams: list = dataclasses.field(default_factory=list)
    acceleration_sensors: dict = dataclasses.field(default_factory=dict)
    kind: str = "flexible"


def _initial_node_states(plant, gear_indices, gear_x, x, spin_sign, spin_anchor=None):
    """(q0, v0) (n, 6) for beam nodes at positions x (m): translations and spin linearly
    interpolated between the gears' static values (flat beyond them: a uniform shaft twists
    linearly between the points that load it), every node at the shaft speed, no tilt.
    `spin_anchor`: (position m, plant spin rad) of a further torque-carrying point (a rotor
    coupling) for the spin."""
    q0p, v0p = plant.initial_positions, plant.speeds_rad_s
    gear_x = np.asarray(gear_x, dtype=float)
    q0, v0 = np.zeros((len(x), 6)), np.zeros((len(x), 6))
    for axis, k in PLANT_AXIS_COORDINATE.items():
        points = list(zip(gear_x, (q0p[dof(i, axis)] for i in gear_indices)))
        if axis == "t" and spin_anchor is not None:
            points.append(spin_anchor)
        points.sort()
        scale = spin_sign if axis == "t" else 1.0
        q0[:, k] = scale * np.interp(x, [p for p, _ in points], [v for _, v in points])
        v0[:, k] = scale * v0p[dof(gear_indices[0], axis)]
    return q0, v0


def _add_beam(
    b: Rigid3dBuilder, plant: GearboxPlant, name: str, record: bool, deflection=None, seat_nodes=None
) -> BeamRecord:
    """Shaft `name` as a beam in the builder `b` (its plant the flexible_plant of the lumped
    `plant`): the beam, its gears' bodies on their nodes (recorded in b.gear_nodes), the seat
    spring-dampers and, for an end shaft, the coupling spring from the rotor to the beam;
    energy and seat sensors when `record`. `deflection` (n, 6): the nodes' static translations
    and tilts (m, rad; spin column unused) replacing the interpolated ones. `seat_nodes`: the
    node each seat's spring-dampers go to (its coordinates 0..2 the seat's X, Y, Z: a housing
    seat), default the ground. Returns the BeamRecord."""
    if plant.config.model.shaft_model == "reduced":
        return _add_reduced(b, plant, name, record, deflection, seat_nodes)
    config, fplant = plant.config, b.plant
    mat, shaft = config.material, config.shaft(name)
    geometry = shaft_geometry(shaft)
    gear_indices = [GEAR_NAMES.index(g) for g in SHAFT_GEARS[name]]
    # Every shaft's nodes spin as their gears (rigid3d's sign); the end shafts turn
    # counter-clockwise (+1), so a rotor's spin and its coupling node's agree, as in add_shafts.
    sign = b.gear_frames[gear_indices[0]].spin_sign
    layout = shaft_layout(geometry)
    g = mat.youngs_modulus_pa / (2.0 * (1.0 + mat.poisson_ratio))
    carrying = [*geometry.gear_positions_m, *geometry.coupling_positions_m]
    k_beam = torsional_stiffness_nm_rad(layout.x_m, layout.diameters_m, g, min(carrying), max(carrying))
    anchor, rotor = None, None
    if geometry.coupling_positions_m:
        rotor = DRIVER if name == "input" else LOAD
        # The lumped shaft's stiffness (a beam shaft's has no hub springs, gearbox_mbs.plant): the
        # coupling makes the beam between rotor and gear that stiff, as in the lumped model.
        k_lumped = next(s.stiffness_nm_rad for s in plant.shafts if s.name == name)
        k_c = coupling_stiffness_nm_rad(k_lumped, k_beam)
        theta_r, theta_g = plant.initial_positions[rotor], plant.initial_positions[dof(gear_indices[0], "t")]
        # The static twist rotor -> gear shared in proportion to the compliances.
        anchor = (
            geometry.coupling_positions_m[0],
            theta_r + (theta_g - theta_r) * k_lumped / k_c,
        )
    q0, v0 = _initial_node_states(fplant, gear_indices, geometry.gear_positions_m, layout.x_m, sign, anchor)
    if deflection is not None:
        bending = [k for k in range(6) if k != PLANT_AXIS_COORDINATE["t"]]
        q0[:, bending] = deflection[:, bending]
    beam = add_beam_shaft(
        b.mbs,
        geometry,
        mat.youngs_modulus_pa,
        mat.poisson_ratio,
        mat.density_kg_m3,
        name=f"{name}_shaft",
        initial_coordinates=q0,
        initial_velocities=v0,
    )
    for i, node in zip(gear_indices, beam.gear_nodes):
        gear = fplant.gears[i]
        b.mbs.AddObject(
            ObjectRigidBody(name=f"{gear.name}_body", nodeNumber=node, mass=gear.mass_kg, inertia=gear_inertia(gear))
        )
        b.gear_nodes[i] = node
    seats = seats_of(plant, shaft, layout.seat_index)
    for k, (seat, node) in enumerate(zip(seats, beam.seat_nodes)):
        for axis, coordinate in SEAT_AXES:
            stiff = seat.axial_stiffness_n_m if axis == "z" else seat.radial_stiffness_n_m
            damp = seat.axial_damping_ns_m if axis == "z" else seat.radial_damping_ns_m
            housing = b.ground_marker if seat_nodes is None else b._marker(seat_nodes[k], coordinate)
            b._spring(f"{name}_seat{k}_{axis}", housing, b._marker(node, coordinate), stiff, damp)
    coupling = None
    if rotor is not None:
        node = beam.coupling_nodes[0]
        spin = PLANT_AXIS_COORDINATE["t"]
        b._spring(f"{name}_coupling", b._marker(b.rotor_nodes[rotor]), b._marker(node, spin), k_c, 0.0)
        sensor = None
        if record:
            sensor = b.mbs.AddSensor(
                SensorNode(nodeNumber=node, storeInternal=True, outputVariableType=exu.OutputVariableType.Coordinates)
            )
        coupling = (rotor, k_c, sensor, 1 + PLANT_AXIS_COORDINATE["t"])
    energy_sensors, seat_sensors = [], []
    if record:
        for element in beam.elements:
            energy_sensors.append(
                tuple(
                    b.mbs.AddSensor(SensorBody(bodyNumber=element, storeInternal=True, outputVariableType=kind))
                    for kind in (exu.OutputVariableType.KineticEnergy, exu.OutputVariableType.PotentialEnergy)
                )
            )
        for node in beam.seat_nodes:
            seat_sensors.append(
                tuple(
                    b.mbs.AddSensor(SensorNode(nodeNumber=node, storeInternal=True, outputVariableType=kind))
                    for kind in (exu.OutputVariableType.Coordinates, exu.OutputVariableType.Coordinates_t)
                )
            )
    return BeamRecord(
        name, layout.x_m, beam.nodes, beam.elements, seats, energy_sensors, seat_sensors, k_beam, coupling
    )


def _add_reduced(
    b: Rigid3dBuilder, plant: GearboxPlant, name: str, record: bool, deflection=None, seat_nodes=None
) -> BeamRecord:
    """Shaft `name` as a Craig-Bampton body (models.reduced_shaft) in the builder `b`, what
    `_add_beam` does for a beam: the gears (their mass and inertia inside the reduced body, a
    stationary GearFrame each), the seats on the translations of their interface nodes, the
    rotor coupling on its node's spin; sensors of the reduced coordinates when `record`.
    Interface: every coordinate of the gear nodes, the translations of the seat nodes, the
    spin of the coupling node; fixed-interface modes below `[model] shaft_mode_cutoff` times
    half `[solver] sample_rate_hz`."""
    from gearbox_mbs.exudyn_import import NodeGenericODE2, ObjectGenericODE2

    config = plant.config
    mat, shaft = config.material, config.shaft(name)
    geometry = shaft_geometry(shaft)
    layout = shaft_layout(geometry)
    gear_indices = [GEAR_NAMES.index(g) for g in SHAFT_GEARS[name]]
    sign = b.gear_frames[gear_indices[0]].spin_sign
    g_mod = mat.youngs_modulus_pa / (2.0 * (1.0 + mat.poisson_ratio))
    carrying = [*geometry.gear_positions_m, *geometry.coupling_positions_m]
    k_beam = torsional_stiffness_nm_rad(layout.x_m, layout.diameters_m, g_mod, min(carrying), max(carrying))
    anchor, rotor, k_c = None, None, None
    if geometry.coupling_positions_m:
        rotor = DRIVER if name == "input" else LOAD
        k_c = coupling_stiffness_nm_rad(shaft.torsional_stiffness_nm_rad, k_beam)
        theta_r, theta_g = plant.initial_positions[rotor], plant.initial_positions[dof(gear_indices[0], "t")]
        anchor = (
            geometry.coupling_positions_m[0],
            theta_r + (theta_g - theta_r) * shaft.torsional_stiffness_nm_rad / k_c,
        )
    q0, v0 = _initial_node_states(b.plant, gear_indices, geometry.gear_positions_m, layout.x_m, sign, anchor)
    gears = [(node, *bare_gear(plant, i)) for i, node in zip(gear_indices, layout.gear_index)]
    m, k, g = shaft_with_gears(geometry, (mat.youngs_modulus_pa, mat.poisson_ratio, mat.density_kg_m3), gears)
    coordinates: dict = {}
    for node in layout.gear_index:
        coordinates[int(node)] = set(range(6))
    for node in layout.seat_index:
        coordinates.setdefault(int(node), set()).update((0, 1, 2))
    for node in layout.coupling_index:
        coordinates.setdefault(int(node), set()).add(3)
    interface = [(node, tuple(sorted(c))) for node, c in sorted(coordinates.items())]
    cutoff = config.model.shaft_mode_cutoff * 0.5 * config.solver.sample_rate_hz
    reduced = craig_bampton(m, k, interface, cutoff, g)
    u0 = q0.copy()
    if deflection is not None:
        bending = [c for c in range(6) if c != 3]
        u0[:, bending] = deflection[:, bending]
    start = reduced.reduced_from_full(u0.reshape(-1))
    rate = np.zeros_like(start)
    k_row = 0
    for node, cs in interface:
        for c in cs:
            start[k_row] = u0[node, c]  # the interface coordinates exactly
            rate[k_row] = v0[node, c]
            k_row += 1
    nodes = []
    k_row = 0
    for node, cs in interface:
        n = len(cs)
        nodes.append(
            b.mbs.AddNode(
                NodeGenericODE2(
                    name=f"{name}_shaft_node{node}",
                    numberOfODE2Coordinates=n,
                    referenceCoordinates=[0.0] * n,
                    initialCoordinates=start[k_row : k_row + n].tolist(),
                    initialCoordinates_t=rate[k_row : k_row + n].tolist(),
                )
            )
        )
        k_row += n
    modal = None
    if reduced.modes:
        modal = b.mbs.AddNode(
            NodeGenericODE2(
                name=f"{name}_shaft_modes",
                numberOfODE2Coordinates=reduced.modes,
                referenceCoordinates=[0.0] * reduced.modes,
                initialCoordinates=start[k_row:].tolist(),
                initialCoordinates_t=[0.0] * reduced.modes,
            )
        )
    spin_rate = sign * plant.speeds_rad_s[dof(gear_indices[0], "t")]
    body = b.mbs.AddObject(
        ObjectGenericODE2(
            name=f"{name}_shaft_body",
            nodeNumbers=[*nodes, *([] if modal is None else [modal])],
            massMatrix=np.ascontiguousarray(reduced.mass),
            stiffnessMatrix=np.ascontiguousarray(reduced.stiffness),
            dampingMatrix=np.ascontiguousarray(spin_rate * reduced.gyroscopic),
        )
    )
    node_of = {full: exu_node for (full, _), exu_node in zip(interface, nodes)}
    column_of = {full: cs for full, cs in interface}
    for i, node in zip(gear_indices, layout.gear_index):
        b.gear_nodes[i] = node_of[int(node)]
        b.gear_frames[i] = b.gear_frames[i]._replace(stationary=True)
    seats = seats_of(plant, shaft, layout.seat_index)
    for k_seat, seat in enumerate(seats):
        node = node_of[seat.node]
        for axis, coordinate in SEAT_AXES:
            stiff = seat.axial_stiffness_n_m if axis == "z" else seat.radial_stiffness_n_m
            damp = seat.axial_damping_ns_m if axis == "z" else seat.radial_damping_ns_m
            housing = b.ground_marker if seat_nodes is None else b._marker(seat_nodes[k_seat], coordinate)
            b._spring(f"{name}_seat{k_seat}_{axis}", housing, b._marker(node, coordinate), stiff, damp)
    coupling = None
    if rotor is not None:
        full = int(layout.coupling_index[0])
        spin = column_of[full].index(3)
        b._spring(f"{name}_coupling", b._marker(b.rotor_nodes[rotor]), b._marker(node_of[full], spin), k_c, 0.0)
        sensor = None
        if record:
            sensor = b.mbs.AddSensor(
                SensorNode(
                    nodeNumber=node_of[full], storeInternal=True, outputVariableType=exu.OutputVariableType.Coordinates
                )
            )
        coupling = (rotor, k_c, sensor, 1 + spin)
    sensors, seat_sensors = [], []
    rec = ReducedRecord(reduced, nodes, modal, body, sensors)
    if record:
        for node in rec.nodes_all:
            sensors.append(
                tuple(
                    b.mbs.AddSensor(SensorNode(nodeNumber=node, storeInternal=True, outputVariableType=kind))
                    for kind in (exu.OutputVariableType.Coordinates, exu.OutputVariableType.Coordinates_t)
                )
            )
        for seat in seats:
            seat_sensors.append(
                tuple(
                    b.mbs.AddSensor(
                        SensorNode(nodeNumber=node_of[seat.node], storeInternal=True, outputVariableType=kind)
                    )
                    for kind in (exu.OutputVariableType.Coordinates, exu.OutputVariableType.Coordinates_t)
                )
            )
    return BeamRecord(name, layout.x_m, nodes, [], seats, [], seat_sensors, k_beam, coupling, rec)


def static_deflections(plant: GearboxPlant) -> dict:
    """{shaft name: (n, 6)} the beam nodes' static translations and tilts (m, rad; spin column
    zero) under the static mesh loads of the lumped `plant` (plant.static_state) on the beam
    gears, through the coordinate adapter (forces and overturning moments): K u = F over the
    beam nodes' translations and tilts, K Exudyn's linearized stiffness of the system without
    meshes (beam, seats), the spins held."""
    support = build_flexible_gearbox(plant, None, meshes=False, static_start=False)
    k, f = static_problem(plant, support)
    u = static_solution(k, f, beam_free_coordinates(support))
    return beam_node_displacements(support, u)


def static_problem(plant: GearboxPlant, support: FlexibleGearbox):
    """(K (m, m), F (m,)) over the ODE2 coordinates of `support` (a build without meshes):
    Exudyn's linearized stiffness (N/m, N m/rad) and the static mesh loads (N, N m) of the
    lumped `plant` on the beam gears' nodes (through the coordinate adapter: forces and
    overturning moments)."""
    from gearbox_mbs.models.rigid3d_coordinates import node_forces
    from gearbox_mbs.plant import static_state

    mbs = support.mbs
    _, k, _ = (np.asarray(x, dtype=float) for x in mbs.ComputeLinearizedSystem()[:3])
    q = np.asarray(mbs.systemData.GetODE2Coordinates(), dtype=float)
    f = np.zeros(len(q))
    beam_gears = {GEAR_NAMES.index(g) for beam in support.beams for g in SHAFT_GEARS[beam.name]}
    for mesh, load in zip(plant.meshes, static_state(plant).mesh_loads):
        forces = mesh.kinematics.generalized_forces(
            load.normal_force_n, load.friction_force_n, load.friction_torque_1_nm, load.friction_torque_2_nm
        )
        for slot, gear in enumerate((mesh.driver, mesh.driven)):
            if gear in beam_gears:
                base = mbs.GetNodeODE2Index(support.gear_nodes[gear])
                f[base : base + 6] += node_forces(
                    q[base : base + 6], forces[4 * slot : 4 * slot + 4], support.gear_frames[gear]
                )
    return k, f


def beam_free_coordinates(support: FlexibleGearbox) -> list:
    """ODE2 indices of the beam nodes' translations and tilts (the spins excluded); of a
    reduced shaft its interface nodes' and all its modal coordinates."""
    mbs = support.mbs
    out = []
    for beam in support.beams:
        if beam.reduced is None:
            out += [mbs.GetNodeODE2Index(node) + c for node in beam.nodes for c in range(6) if c != 3]
            continue
        rec = beam.reduced
        for node, (_, coordinates) in zip(rec.interface_nodes, rec.shaft.interface):
            out += [mbs.GetNodeODE2Index(node) + k for k, c in enumerate(coordinates) if c != 3]
        if rec.modal_node is not None:
            out += list(
                range(mbs.GetNodeODE2Index(rec.modal_node), mbs.GetNodeODE2Index(rec.modal_node) + rec.shaft.modes)
            )
    return out


def static_solution(k, f, free) -> np.ndarray:
    """(m,) displacements: K u = f over the ODE2 indices `free`, the others held at zero."""
    u = np.zeros(len(f))
    u[free] = np.linalg.solve(k[np.ix_(free, free)], f[free])
    return u


def beam_node_displacements(support: FlexibleGearbox, u) -> dict:
    """{shaft name: (n, 6)} the beam nodes' rows of the ODE2 vector `u`; for a reduced shaft
    its full model's nodes, T times its reduced coordinates (the housing-frame tilts)."""
    mbs = support.mbs
    out = {}
    for beam in support.beams:
        if beam.reduced is None:
            out[beam.name] = np.array(
                [u[mbs.GetNodeODE2Index(node) : mbs.GetNodeODE2Index(node) + 6] for node in beam.nodes]
            )
            continue
        rec = beam.reduced
        index = [mbs.GetNodeODE2Index(n) + k for n in rec.nodes_all for k in range(_node_size(mbs, n))]
        out[beam.name] = (rec.shaft.transform @ u[index]).reshape(-1, 6)
    return out


def _node_size(mbs, node) -> int:
    return int(np.size(mbs.GetNodeOutput(node, exu.OutputVariableType.Coordinates)))


def flexible_frames(plant: GearboxPlant) -> list:
    """The gears' GearFrames in the flexible variant: rigid3d's, those on reduced shafts
    stationary (their node tilts are the housing frame's)."""
    frames = gear_frames(plant)
    if plant.config.model.shaft_model == "reduced":
        for name in flexible_shafts(plant.config):
            for g in SHAFT_GEARS[name]:
                i = GEAR_NAMES.index(g)
                frames[i] = frames[i]._replace(stationary=True)
    return frames


def static_start_positions(plant: GearboxPlant, deflections: dict, frames) -> np.ndarray:
    """(18,) plant coordinates to start from: the lumped static state with each beam gear's
    centre at its beam node's static deflection (`deflections`, static_deflections) and the
    spins downstream of it turned so that every mesh keeps its static TE (the mesh force stays
    the static one; each shaft keeps its twist, so its torque too). `frames`: the gears'
    GearFrames (the mesh point of a tilted gear, rigid3d_coordinates)."""
    from gearbox_mbs.models.rigid3d import node_coordinates
    from gearbox_mbs.models.rigid3d_coordinates import mesh_point_coordinates

    config, topo = plant.config, plant.topology
    q = plant.initial_positions.copy()
    tilts = {}
    for name, u in deflections.items():
        layout = shaft_layout(shaft_geometry(config.shaft(name)))
        for gname, node in zip(SHAFT_GEARS[name], layout.gear_index):
            i = GEAR_NAMES.index(gname)
            for axis, k in PLANT_AXIS_COORDINATE.items():
                if axis != "t":
                    q[dof(i, axis)] = u[node, k]
            tilts[i] = (u[node, 4], u[node, 5])

    def mesh_point(gear):
        q6 = node_coordinates(q, gear, frames[gear].spin_sign)[:4] + list(tilts.get(gear, (0.0, 0.0)))
        return mesh_point_coordinates(q6, np.zeros(6), frames[gear])[0]

    for mesh in plant.meshes:  # power-flow order: a mesh's driven shaft drives the next mesh
        kin = mesh.kinematics
        target = kin.transmission_error(plant.initial_positions[list(mesh.coordinates)])
        te = kin.transmission_error(np.concatenate([mesh_point(mesh.driver), mesh_point(mesh.driven)]))
        turn = (te - target) / kin.base_radius_2_m
        shaft = topo.gear_shafts[mesh.driven]
        for i, s in enumerate(topo.gear_shafts):
            if s == shaft:
                q[dof(i, "t")] += turn
        if shaft == topo.gear_shafts[-1]:  # the output shaft carries the load rotor
            q[LOAD] += turn
    return q


def static_gear_states(plant: GearboxPlant) -> list:
    """[static, with a unit couple on mesh 0, on mesh 1, ...] as models.rigid3d_shafts
    .static_gear_states: per gear (q6 (6,), GearFrame). At the static state the build starts
    from, a beam gear's node from its static deflection (static_deflections), a rigid gear's
    its lumped static state with rigid3d's static tilt; a couple of 1 N m of a mesh's contact
    force across its face adds the beams' response (K u = F as static_deflections) and the rigid
    gears' tilt on their tilt springs (moment / k_tilt)."""
    from gearbox_mbs.models.rigid3d import node_coordinates, static_tilts
    from gearbox_mbs.models.rigid3d_coordinates import node_forces

    frames = flexible_frames(plant)
    support = build_flexible_gearbox(plant, None, meshes=False, static_start=False)
    k, f = static_problem(plant, support)
    free = beam_free_coordinates(support)
    deflections = beam_node_displacements(support, static_solution(k, f, free))
    q = static_start_positions(plant, deflections, frames)
    base_tilts = static_tilts(plant, frames)
    mbs = support.mbs
    q_support = np.asarray(mbs.systemData.GetODE2Coordinates(), dtype=float)

    def states(defl, extra_tilts):
        tilts = {i: np.add(base_tilts.get(i, (0.0, 0.0)), extra_tilts.get(i, (0.0, 0.0))) for i in base_tilts}
        q_now = q.copy()
        for name, u in defl.items():
            layout = shaft_layout(shaft_geometry(plant.config.shaft(name)))
            for gname, node in zip(SHAFT_GEARS[name], layout.gear_index):
                i = GEAR_NAMES.index(gname)
                tilts[i] = (u[node, 4], u[node, 5])
                for axis, c in PLANT_AXIS_COORDINATE.items():
                    if axis != "t":
                        q_now[dof(i, axis)] = u[node, c]
        return [
            (np.array(node_coordinates(q_now, i, frames[i].spin_sign, tuple(tilts.get(i, (0.0, 0.0))))), frames[i])
            for i in range(len(plant.gears))
        ]

    out = [states(deflections, {})]
    beam_gears = {GEAR_NAMES.index(g) for beam in support.beams for g in SHAFT_GEARS[beam.name]}
    for mesh in plant.meshes:
        b = mesh.stage_mesh.stage.geometry.face_width_m
        f_c, extra = np.zeros(len(q_support)), {}
        for end in (0.5, -0.5):
            forces = mesh.kinematics.generalized_forces(math.copysign(1.0 / b, end), 0.0, 0.0, 0.0)
            for slot, gear in enumerate((mesh.driver, mesh.driven)):
                frame = support.gear_frames[gear]._replace(axial_offset_m=frames[gear].axial_offset_m + end * b)
                if gear in beam_gears:
                    base = mbs.GetNodeODE2Index(support.gear_nodes[gear])
                    f_c[base : base + 6] += node_forces(
                        q_support[base : base + 6], forces[4 * slot : 4 * slot + 4], frame
                    )
                else:
                    kt = plant.gears[gear].tilt_stiffness_nm_rad
                    q6 = node_coordinates(plant.initial_positions, gear, frame.spin_sign)
                    moment = node_forces(q6, forces[4 * slot : 4 * slot + 4], frame)[4:]
                    extra[gear] = np.add(extra.get(gear, (0.0, 0.0)), moment / kt if kt > 0 else (0.0, 0.0))
        u_c = beam_node_displacements(support, static_solution(k, f_c, free))
        out.append(states({name: deflections[name] + u_c[name] for name in deflections}, extra))
    return out


def build_flexible_gearbox(
    plant: GearboxPlant, output_period_s=None, meshes=True, static_start=True, deflections=None, attach=None
) -> FlexibleGearbox:
    """The gearbox of the lumped `plant` with the `[model] flexible_shafts` as beams, state
    sensors every `output_period_s` (s; None: none). `meshes=False` leaves the meshes out.
    `static_start`: the beams start at their static deflection (`static_deflections`), else
    at the lumped gears' static displacements interpolated along the shaft.

    For the housing (models.flexible_housing): `deflections` {shaft: (n, 6)} the beams' static
    deflections, already in `plant`'s start (static_start_positions), replacing the computed
    ones; `attach(b)`, called once the gears and rotors are built, adds the seats and returns
    ({rigid gear: seat node}, {beam shaft: [seat node per beam seat]})."""
    names = flexible_shafts(plant.config)
    on_beams = {GEAR_NAMES.index(g) for name in names for g in SHAFT_GEARS[name]}
    rigid = [i for i in range(len(plant.gears)) if i not in on_beams]
    if deflections is None:
        deflections = static_deflections(plant) if static_start else {}
        if deflections:
            start = static_start_positions(plant, deflections, flexible_frames(plant))
            plant = dataclasses.replace(plant, initial_positions=start)
    # The rigid gears from the lumped plant (their bodies and bearings are its; their start may
    # need its static state, which the flexible plant, without bearings on the beam gears, has
    # not); everything after from the flexible plant.
    b = Rigid3dBuilder(plant)
    b.add_gears(gears=rigid)
    b.plant = fplant = flexible_plant(plant)
    b.add_rotors()
    gear_seats, beam_seats = attach(b) if attach is not None else ({}, {})
    b.add_bearings(gears=rigid, seats=gear_seats)
    record = output_period_s is not None
    beams = [_add_beam(b, plant, name, record, deflections.get(name), beam_seats.get(name)) for name in names]
    # The beam shafts' entries have no stiffness in fplant: what add_shafts builds for them is
    # their torsional damper, gear to gear or rotor to gear.
    b.add_shafts()
    if meshes and fplant.meshes:
        b.add_meshes()
    b.add_drive()
    # A beam gear's acceleration is not its bearing and mesh forces over its mass (the beam
    # pushes on it too): every gear's and rotor's comes from the solver's end-of-step
    # accelerations (ModelKind end_of_step_accelerations).
    accelerations = {}
    if output_period_s is not None:
        nodes = {**{i: b.gear_nodes[i] for i in range(len(fplant.gears))}, **b.rotor_nodes}
        acceleration = exu.OutputVariableType.Coordinates_tt
        for index, node in nodes.items():
            accelerations[index] = b.mbs.AddSensor(
                SensorNode(nodeNumber=node, storeInternal=True, outputVariableType=acceleration)
            )
    model = b.finish(output_period_s)
    fields = {f.name: getattr(model, f.name) for f in dataclasses.fields(Rigid3dGearbox) if f.name != "kind"}
    out = FlexibleGearbox(**fields, beams=beams, acceleration_sensors=accelerations)
    if plant.config.model.shaft_model == "reduced":
        # A reduced shaft's dense block and a few rigid gears (38 coordinates on the default
        # preset): Eigen's dense LU beats the sparse one, 1.45x (docs/exudyn_notes.md, "Cost of the
        # housed variants"); a beam's band stays with the kind's sparse solver.
        out.linear_solver_type = exu.LinearSolverType.EigenDense
    return out


def stored_accelerations(model: FlexibleGearbox) -> np.ndarray:
    """(n, 18) plant accelerations (m/s^2, rad/s^2) of the gear centres and rotors from the
    end-of-step acceleration sensors (gear index 0..3 or the rotor's plant index -> sensor)."""
    mbs = model.mbs
    out = None
    for index, sensor in model.acceleration_sensors.items():
        data = mbs.GetSensorStoredData(sensor)
        if out is None:
            out = np.zeros((len(data), N_DOF))
        if index in (DRIVER, LOAD):
            out[:, index] = data[:, 1]
            continue
        sign = model.gear_frames[index].spin_sign
        for axis, k in PLANT_AXIS_COORDINATE.items():
            out[:, dof(index, axis)] = data[:, 1 + k] * (sign if axis == "t" else 1.0)
    return out


def beam_energy_terms(model: FlexibleGearbox, t, rotor_angles):
    """(kinetic J (n,), stored J (n,), dissipated power W (n,)) of the beams on the sensor grid
    `t` (n,) s: the elements' kinetic and strain energy (Exudyn's, per element), the seats'
    spring energy 1/2 k u^2 and damper power c u_t^2, and the rotor couplings' 1/2 k_c twist^2
    (twist = coupling node spin - rotor angle, `rotor_angles` (n, 18) the plant coordinates)."""
    mbs = model.mbs
    kinetic, stored, loss = np.zeros(len(t)), np.zeros(len(t)), np.zeros(len(t))
    for beam in model.beams:
        for s_kin, s_pot in beam.energy_sensors:
            kinetic += mbs.GetSensorStoredData(s_kin)[:, 1]
            stored += mbs.GetSensorStoredData(s_pot)[:, 1]
        for seat, (s_q, s_v) in zip(beam.seats, beam.seat_sensors):
            q, v = mbs.GetSensorStoredData(s_q)[:, 1:4], mbs.GetSensorStoredData(s_v)[:, 1:4]
            k = np.array([seat.axial_stiffness_n_m, seat.radial_stiffness_n_m, seat.radial_stiffness_n_m])
            c = np.array([seat.axial_damping_ns_m, seat.radial_damping_ns_m, seat.radial_damping_ns_m])
            stored += 0.5 * (q * q) @ k
            loss += (v * v) @ c
        if beam.reduced is not None:
            rec = beam.reduced
            q = np.hstack([mbs.GetSensorStoredData(a)[:, 1:] for a, _ in rec.sensors])
            v = np.hstack([mbs.GetSensorStoredData(b)[:, 1:] for _, b in rec.sensors])
            spin = rec.rigid_spin()
            # Without the rigid spin (K's null space): 1/2 q K q of hundreds of radians would
            # lose the strain energy to rounding.
            q = q - np.outer(q[:, int(np.argmax(spin))], spin)
            stored += 0.5 * np.einsum("ni,ij,nj->n", q, rec.shaft.stiffness, q)
            kinetic += 0.5 * np.einsum("ni,ij,nj->n", v, rec.shaft.mass, v)
        if beam.coupling is not None:
            rotor, k_c, sensor, column = beam.coupling
            twist = mbs.GetSensorStoredData(sensor)[:, column] - rotor_angles[:, rotor]
            stored += 0.5 * k_c * twist**2
    return kinetic, stored, loss


def _undeflected(build):
    # Linearized about the undeflected reference: the static start only moves the state.
    def make(plant, output_period_s, meshes):
        return build(plant, output_period_s, meshes=meshes, static_start=False)

    return make


def linearized_matrices(plant: GearboxPlant, mesh_stiffness_n_m=None, builder=None):
    """(M, K, C) (n x n, SI) of the flexible gearbox (as `builder`, default build_flexible_gearbox,
    makes it: the housed one passes its own) linearized at its undeflected initial state, each
    mesh at its table's largest stiffness or at `mesh_stiffness_n_m` (one per mesh, N/m):
    models.rigid3d.linearized_matrices on this build."""
    from gearbox_mbs.models.rigid3d import linearized_matrices as rigid3d_linearized_matrices

    return rigid3d_linearized_matrices(
        plant, mesh_stiffness_n_m, builder=_undeflected(builder or build_flexible_gearbox)
    )


def stationary_matrices(plant: GearboxPlant, mesh_stiffness_n_m=None, builder=None):
    """The flexible gearbox (as `builder` makes it, default build_flexible_gearbox) linearized
    in the housing frame with its gyroscopic matrix (models.stationary; a
    StationaryLinearization, SI) at its undeflected initial state: the rigid gears and a beam's
    nodes at rest at psi0 = 0, G from their spin block of M (a beam's consistent polar inertia
    and its gears'); a reduced shaft's gyroscopic matrix taken out of its damping. Meshes at
    `mesh_stiffness_n_m` (N/m, one per mesh) or their table's largest stiffness."""
    from gearbox_mbs.models.rigid3d import support_with_meshes, te_gradients
    from gearbox_mbs.models.stationary import reduced_body, reduced_pairs, stationary_linearization

    support = _undeflected(builder or build_flexible_gearbox)(plant, None, False)
    on_beams = {GEAR_NAMES.index(g) for beam in support.beams for g in SHAFT_GEARS[beam.name]}
    spinning = [[node] for i, node in enumerate(support.gear_nodes) if i not in on_beams]
    spinning += [list(beam.nodes) for beam in support.beams if beam.reduced is None]
    reduced = [beam for beam in support.beams if beam.reduced is not None]
    return stationary_linearization(
        support,
        lambda s: support_with_meshes(plant, s, te_gradients(s), mesh_stiffness_n_m),
        spinning,
        reduced=[reduced_body(support.mbs, beam) for beam in reduced],
        pairs=[p for beam in reduced for p in reduced_pairs(support.mbs, beam)],
    )


def flexible_outputs(model: FlexibleGearbox, states=None):
    """The run's ModelOutputs from its stored states (`states`, default model.stored_states()):
    rigid3d's (gear nodes, rotors, tilt springs) with the gears' accelerations Exudyn's own, plus
    the beams' kinetic and strain energy and the seats' spring energy and damper power."""
    from gearbox_mbs.models.rigid3d import rigid3d_outputs

    states = model.stored_states() if states is None else states
    out = rigid3d_outputs(model, states)
    beam_kinetic, beam_stored, seat_loss = beam_energy_terms(model, states.t, states.q)
    return dataclasses.replace(
        out,
        accelerations=stored_accelerations(model),
        kinetic_energy_j=out.kinetic_energy_j + beam_kinetic,
        extra_stored_j=out.extra_stored_j + beam_stored,
        extra_loss_w=out.extra_loss_w + seat_loss,
    )


build = build_flexible_gearbox
outputs = flexible_outputs
