"""The rigid3d gearbox with each shaft one rigid body (`[model] kind = "rigid3d"`, on the ground
or, with `[housing] enabled`, on the housing; docs/model.md, "The rigid3d variant").

Each shaft is one `NodeRigidBodyRxyz` + `ObjectRigidBody` along global X, its node at the
shaft's centre of mass, carrying its gears at their axial positions (`[[shaft]]
gear_positions_mm`) and its share of the shaft's mass and diametral inertia as a solid
cylinder. The body's spin (the first Tait-Bryan angle) is its first gear's; a further gear on
the same shaft (gear3 on the intermediate one) keeps its own spin on a Node1D, joined by the
shaft's torsional spring as in the lumped model, so the torsional dynamics stay the lumped
model's while bending and tilt are the body's. Its polar inertia is not spinning with the body
(its gyroscopic moment on the tilts is left out: 1e-4 of the tilt stiffness on this rig).

Bearings sit at their true axial positions (`bearing_positions_mm`, default both shaft ends,
i.e. both end walls): one Cartesian spring-damper per seat, radial and axial, between the
body's point at the seat and the ground or the housing seat, acting in the housing frame, so
its damping is a non-rotating one; each seat takes the `[[bearing]]` that `seat_bearings`
names (default the shaft's gears in turn), shared equally among the seats naming it. A
bearing's configured `tilt_stiffness_nm_rad` (a moment stiffness) adds an isotropic moment
spring on the body's tilts (exact for an isotropic spring); its tilt stiffness otherwise comes
from the seats' spacing. A rigid body on two seats is statically determinate: the loads split
by the lever rule (tests/test_rigid3d_shafts.py).

The meshes are the lumped model's mesh closure behind rigid3d_coordinates.shaft_adapted_function,
with each gear's mesh point at its axial offset from the body's centre; the rotors and drive are
rigid3d's. The run starts at the static state of bodies (and housing) under the static mesh
loads, each mesh at its static TE.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from gearbox_mbs.exudyn_import import (
    MarkerBodyPosition,
    MarkerNodePosition,
    Node1D,
    NodeRigidBodyRxyz,
    ObjectConnectorCartesianSpringDamper,
    ObjectGenericODE2,
    ObjectGround,
    ObjectRigidBody,
    ObjectRotationalMass1D,
    SensorMarker,
    SensorNode,
    exu,
)
from gearbox_mbs.models.base import ModelOutputs
from gearbox_mbs.models.mesh_connector import COMPILED_MESHES, connector_forces
from gearbox_mbs.models.rigid3d import (
    Rigid3dBuilder,
    compiled_mesh_user_function,
    gear_frames,
    python_mesh_user_function,
    support_with_meshes,
)
from gearbox_mbs.models.rigid3d_coordinates import (
    GearFrame,
    mesh_point_coordinates,
    shaft_adapted_function,
    tilt_rate,
    tilt_vector,
)
from gearbox_mbs.plant import GearboxPlant, diametral_inertia, shaft_properties, shaft_shares, static_state
from gearbox_mbs.topology import DRIVER, GEAR_NAMES, LOAD, N_DOF, SHAFT_GEARS, SHAFT_NAMES, dof

NODE_OUTPUTS = (
    ("q", exu.OutputVariableType.Coordinates),
    ("v", exu.OutputVariableType.Coordinates_t),
    ("a", exu.OutputVariableType.Coordinates_tt),
)
FREE_BODY_COORDINATES = (0, 1, 2, 4, 5)  # translations and tilts; the spin is the drive train's


@dataclass(frozen=True)
class BodySeat:
    """One bearing seat of a shaft body: its axial position `position_m` (m along the shaft),
    the `[[bearing]]` (gear name) it takes, its radial and axial stiffness (N/m) and damping
    (N s/m)."""

    position_m: float
    bearing: str
    radial_stiffness_n_m: float
    axial_stiffness_n_m: float
    radial_damping_ns_m: float
    axial_damping_ns_m: float


@dataclass(frozen=True)
class ShaftBody:
    """A shaft as one rigid body, SI units: its gears (indices, the first carries the body's
    spin) at `gear_positions_m` along the shaft, its length, the seats (BodySeat), mass (kg),
    centre of mass `com_m` (m along the shaft), polar inertia about its axis of what spins with
    the body (kg m^2), diametral inertia about the centre of mass (kg m^2), and the moment
    stiffness of configured bearing tilt stiffnesses (N m/rad, 0 for none)."""

    name: str
    gears: tuple
    gear_positions_m: tuple
    length_m: float
    seats: tuple
    mass_kg: float
    com_m: float
    polar_inertia_kg_m2: float
    diametral_inertia_kg_m2: float
    moment_stiffness_nm_rad: float = 0.0

    def offset_m(self, position_m: float) -> float:
        """Axial offset (m) of the shaft position `position_m` from the body's centre of mass."""
        return position_m - self.com_m


def _face_width(plant: GearboxPlant, gear: int) -> float:
    stage = next(k for k, pair in enumerate(plant.topology.stage_gears) if gear in pair)
    return plant.meshes[stage].stage_mesh.stage.face_width_m


def body_layout(plant: GearboxPlant, name: str):
    """(length m, gear positions m, seat positions m) of shaft `name`: its `[[shaft]]` keys, or
    for a shaft without them an assumed layout: a length of twice its gears' face widths (the
    bearings against the faces, as plant.bearing_tilt assumes), the gears evenly spaced, the
    seats at both ends."""
    shaft = plant.config.shaft(name)
    gears = [GEAR_NAMES.index(g) for g in SHAFT_GEARS[name]]
    length = shaft.length_m if shaft.length_m is not None else 2.0 * sum(_face_width(plant, g) for g in gears)
    positions = shaft.gear_positions_m
    if positions is None:
        positions = tuple(length * (k + 1) / (len(gears) + 1) for k in range(len(gears)))
    seats = shaft.bearing_positions_m or (0.0, length)
    return length, tuple(positions), tuple(seats)


def seat_bearing_names(plant: GearboxPlant, name: str, n_seats: int) -> tuple:
    """The gear whose `[[bearing]]` each of the `n_seats` seats of shaft `name` takes: the
    config's `seat_bearings`, else the shaft's gears in turn."""
    given = plant.config.shaft(name).seat_bearings
    gears = SHAFT_GEARS[name]
    return given if given is not None else tuple(gears[k % len(gears)] for k in range(n_seats))


def shaft_body(plant: GearboxPlant, name: str) -> ShaftBody:
    """The ShaftBody of shaft `name` of the lumped `plant`: bare gears (the plant's gear minus
    its lumped shaft share) at their positions plus the shaft as a solid cylinder over its
    length; the spin carrier's polar inertia the plant's (its share of the shaft included, as
    in the lumped model); seats sharing their named bearing equally."""
    config = plant.config
    shaft = config.shaft(name)
    shares = shaft_shares(config)
    length, positions, seat_positions = body_layout(plant, name)
    gears = tuple(GEAR_NAMES.index(g) for g in SHAFT_GEARS[name])
    parts = []  # (mass kg, position m, diametral inertia about its own centre kg m^2)
    for i, s in zip(gears, positions):
        g = plant.gears[i]
        share_m, share_j = shares[g.name]
        m, j = g.mass_kg - share_m, g.inertia_kg_m2 - share_j
        parts.append((m, s, diametral_inertia(m, j, _face_width(plant, i))))
    if shaft.diameter_m is not None:
        m_s, _ = shaft_properties(shaft.diameter_m, shaft.length_m, config.material.density_kg_m3)
        parts.append((m_s, 0.5 * shaft.length_m, m_s * (3.0 * (shaft.diameter_m / 2) ** 2 + shaft.length_m**2) / 12.0))
    mass = sum(m for m, _, _ in parts)
    com = sum(m * s for m, s, _ in parts) / mass
    j_d = sum(jd + m * (s - com) ** 2 for m, s, jd in parts)
    names = seat_bearing_names(plant, name, len(seat_positions))
    seats = []
    for s, bearing in zip(seat_positions, names):
        g = plant.gears[GEAR_NAMES.index(bearing)]
        share = 1.0 / names.count(bearing)
        seats.append(
            BodySeat(
                float(s),
                bearing,
                share * g.radial_stiffness_n_m,
                share * g.axial_stiffness_n_m,
                share * g.radial_damping_ns_m,
                share * g.axial_damping_ns_m,
            )
        )
    moment = sum(
        config.bearing(GEAR_NAMES[i]).tilt_stiffness_nm_rad or 0.0 for i in gears
    )  # only configured values: the seats' spacing gives the rest
    return ShaftBody(
        name,
        gears,
        positions,
        length,
        tuple(seats),
        mass,
        com,
        plant.gears[gears[0]].inertia_kg_m2,
        j_d,
        moment,
    )


def body_plant(plant: GearboxPlant) -> GearboxPlant:
    """`plant` as the power balance of this variant needs it: no bearings or tilt springs at
    the gear centres (the bearings are the bodies' seats, counted through ModelOutputs); masses,
    shafts, meshes and the static state unchanged."""
    zero = dict.fromkeys(
        (
            "radial_stiffness_n_m",
            "axial_stiffness_n_m",
            "radial_damping_ns_m",
            "axial_damping_ns_m",
            "tilt_stiffness_nm_rad",
            "tilt_damping_nms_rad",
        ),
        0.0,
    )
    return dataclasses.replace(plant, gears=[dataclasses.replace(g, **zero) for g in plant.gears])


@dataclass
class BodyRecord:
    """One shaft body in a built model: its ShaftBody, Exudyn body node and object, the spin
    node of each further gear {gear: Node1D}, the seat markers on the body, each seat's
    reference position (3,) m on the body, and the seat sensors [(position, velocity)]."""

    spec: ShaftBody
    node: int
    body: int
    spin_nodes: dict
    seat_markers: list
    seat_points_m: list
    seat_sensors: list = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def seats(self) -> tuple:
        return self.spec.seats

    def seat_states(self, mbs) -> list:
        """Per seat (q (n, 3) m, v (n, 3) m/s): the stored displacement and velocity of the
        body's point at the seat, Exudyn X, Y, Z (axial, plant x, plant y)."""
        out = []
        for point, (s_q, s_v) in zip(self.seat_points_m, self.seat_sensors):
            out.append((mbs.GetSensorStoredData(s_q)[:, 1:4] - point, mbs.GetSensorStoredData(s_v)[:, 1:4]))
        return out


@dataclass
class Rigid3dShaftsGearbox:
    """The built gearbox. `bodies`: a BodyRecord per shaft (input, intermediate, output);
    `gear_frames[i]`: gear i's GearFrame (its axial offset from its body's centre);
    `exudyn_index`, `exudyn_sign`: the ODE2 index and sign of each plant coordinate (a gear's
    x, y, z: its body's translation, exact for the centre of mass only); `sensors` {name:
    sensor}; `housing` (models.rigid3d_housing.HousingParts) when on the housing, which also
    sets `linear_solver_type` (simulation.simulate reads it)."""

    SC: object
    mbs: object
    plant: GearboxPlant
    bodies: list
    gear_frames: list
    driver_node: int
    load_node: int
    exudyn_index: np.ndarray
    exudyn_sign: np.ndarray
    sensors: dict
    mesh_object: int | None
    keep_alive: list = field(default_factory=list)
    housing: object = None

    @property
    def shaft_bodies(self) -> list:
        """The BodyRecords (what the housing's seat bookkeeping iterates over)."""
        return self.bodies

    @property
    def coordinates(self) -> int:
        """Number of ODE2 coordinates of the system."""
        return int(self.mbs.systemData.GetODE2Coordinates().size)

    def stored_states(self):
        """The sensors' states in plant terms (ShaftStates, shaft_states)."""
        return shaft_states(self)

    def body_of(self, gear: int) -> BodyRecord:
        """The BodyRecord carrying gear `gear`."""
        return next(b for b in self.bodies if gear in b.spec.gears)


def mesh_layout(bodies) -> tuple:
    """(nodes, body_slots, spin_slots, n) of the mesh object over `bodies` (BodyRecords): the
    body nodes (6 coordinates each) then the further gears' spin nodes (1 each); per gear
    (gear order) the slot of its body's first coordinate and of its spin; n coordinates in all."""
    nodes = [b.node for b in bodies]
    extra = [(g, n) for b in bodies for g, n in sorted(b.spin_nodes.items())]
    nodes += [n for _, n in extra]
    body_slots, spin_slots = {}, {}
    for k, b in enumerate(bodies):
        for g in b.spec.gears:
            body_slots[g] = 6 * k
            spin_slots[g] = 6 * k + 3
    for k, (g, _) in enumerate(extra):
        spin_slots[g] = 6 * len(bodies) + k
    gears = sorted(body_slots)
    return nodes, [body_slots[g] for g in gears], [spin_slots[g] for g in gears], 6 * len(bodies) + len(extra)


def system_indices(mbs, nodes) -> list:
    """ODE2 indices of the coordinates of `nodes` (6 for a body node, 1 for a Node1D), in order
    (call after Assemble)."""
    out = []
    for node in nodes:
        start = mbs.GetNodeODE2Index(node)
        count = np.size(mbs.GetNodeOutput(node, exu.OutputVariableType.Coordinates))
        out.extend(range(start, start + count))
    return out


class Rigid3dShaftsBuilder(Rigid3dBuilder):
    """Builds the gearbox of shaft bodies step by step (module docstring), reusing the rigid3d
    builder's rotors, drive, markers and springs:

        b = Rigid3dShaftsBuilder(plant)
        b.add_bodies()      # one rigid body per shaft, further gears' spin nodes
        b.add_rotors()
        b.add_shafts()      # torsional springs on the spins
        b.add_seats()       # Cartesian spring-dampers at the seats (ground, or seat nodes)
        b.add_meshes()
        b.add_drive()
        model = b.finish(output_period_s, start)
    """

    def __init__(self, plant: GearboxPlant):
        super().__init__(plant)
        self.lumped = plant
        self.specs = [shaft_body(plant, name) for name in SHAFT_NAMES]
        frames = gear_frames(plant)
        for spec in self.specs:
            for g, s in zip(spec.gears, spec.gear_positions_m):
                frames[g] = frames[g]._replace(axial_offset_m=spec.offset_m(s))
        self.gear_frames = frames
        self.plant = body_plant(plant)
        self.records: list = []
        self.ground_body = self.mbs.AddObject(ObjectGround(name="housing_ground"))
        self.extra_nodes: list = []

    def add_bodies(self):
        """One rigid body per shaft at its loaded static spin and operating speed, untilted and
        undisplaced (finish(start=...) sets the static state); a Node1D with the gear's polar
        inertia for each further gear on a shaft. Returns the BodyRecords."""
        q0, v0 = self.lumped.initial_positions, self.lumped.speeds_rad_s
        for spec in self.specs:
            carrier = spec.gears[0]
            sign = self.gear_frames[carrier].spin_sign
            node = self.mbs.AddNode(
                NodeRigidBodyRxyz(
                    name=f"{spec.name}_shaft_node",
                    referenceCoordinates=[0.0] * 6,
                    initialCoordinates=[0.0, 0.0, 0.0, sign * q0[dof(carrier, "t")], 0.0, 0.0],
                    initialVelocities=[0.0, 0.0, 0.0, sign * v0[dof(carrier, "t")], 0.0, 0.0],
                )
            )
            j_d = spec.diametral_inertia_kg_m2
            body = self.mbs.AddObject(
                ObjectRigidBody(
                    name=f"{spec.name}_shaft_body",
                    nodeNumber=node,
                    mass=spec.mass_kg,
                    inertia=[spec.polar_inertia_kg_m2, j_d, j_d, 0.0, 0.0, 0.0],
                )
            )
            spins = {}
            for g in spec.gears[1:]:
                gear = self.lumped.gears[g]
                spins[g] = self.mbs.AddNode(
                    Node1D(
                        name=f"{gear.name}_spin",
                        referenceCoordinates=[0.0],
                        initialCoordinates=[sign * q0[dof(g, "t")]],
                        initialVelocities=[sign * v0[dof(g, "t")]],
                    )
                )
                self.mbs.AddObject(
                    ObjectRotationalMass1D(name=f"{gear.name}_polar", nodeNumber=spins[g], inertia=gear.inertia_kg_m2)
                )
            self.records.append(BodyRecord(spec, node, body, spins, [], []))
        return self.records

    def _spin_marker(self, index):
        if index in self.rotor_nodes:
            return self._marker(self.rotor_nodes[index])
        gear = index // 4
        record = next(r for r in self.records if gear in r.spec.gears)
        if gear in record.spin_nodes:
            return self._marker(record.spin_nodes[gear])
        return self._marker(record.node, 3)

    def add_seats(self, seat_nodes=None, seat_points_m=None, record=False):
        """Each seat's Cartesian spring-damper (housing-frame X axial, Y and Z radial) from the
        ground, or from `seat_nodes` {shaft: [node per seat]} (housing seats at `seat_points_m`
        {shaft: [(3,) m]}), to the body's point at the seat; the bodies' moment springs; the
        seat sensors when `record`."""
        for rec in self.records:
            spec = rec.spec
            for k, seat in enumerate(spec.seats):
                point = [spec.offset_m(seat.position_m), 0.0, 0.0]
                on_body = self.mbs.AddMarker(MarkerBodyPosition(bodyNumber=rec.body, localPosition=point))
                if seat_nodes is None:
                    fixed = self.mbs.AddMarker(MarkerBodyPosition(bodyNumber=self.ground_body, localPosition=point))
                    offset = [0.0, 0.0, 0.0]
                else:
                    fixed = self.mbs.AddMarker(MarkerNodePosition(nodeNumber=seat_nodes[spec.name][k]))
                    offset = (np.asarray(point) - np.asarray(seat_points_m[spec.name][k], dtype=float)).tolist()
                k_a, k_r = seat.axial_stiffness_n_m, seat.radial_stiffness_n_m
                c_a, c_r = seat.axial_damping_ns_m, seat.radial_damping_ns_m
                self.mbs.AddObject(
                    ObjectConnectorCartesianSpringDamper(
                        name=f"{spec.name}_seat{k}",
                        markerNumbers=[fixed, on_body],
                        stiffness=[k_a, k_r, k_r],
                        damping=[c_a, c_r, c_r],
                        offset=offset,
                    )
                )
                rec.seat_markers.append(on_body)
                rec.seat_points_m.append(np.asarray(point))
                if record:
                    rec.seat_sensors.append(
                        tuple(
                            self.mbs.AddSensor(
                                SensorMarker(markerNumber=on_body, storeInternal=True, outputVariableType=o)
                            )
                            for o in (exu.OutputVariableType.Position, exu.OutputVariableType.Velocity)
                        )
                    )
            if spec.moment_stiffness_nm_rad > 0:
                for coordinate in (4, 5):
                    self._spring(
                        f"{spec.name}_moment{coordinate - 3}",
                        self.ground_marker,
                        self._marker(rec.node, coordinate),
                        spec.moment_stiffness_nm_rad,
                        0.0,
                    )

    def add_meshes(self):
        """The meshes as one ObjectGenericODE2 over the body and spin nodes: the lumped model's
        mesh closure behind shaft_adapted_function. Returns the object."""
        nodes, body_slots, spin_slots, n = mesh_layout(self.records)
        meshes, frames = self.lumped.meshes, self.gear_frames
        if COMPILED_MESHES:
            user_function = compiled_mesh_user_function(meshes, frames, body_slots, spin_slots, n)
        else:
            forces = shaft_adapted_function(connector_forces(meshes), frames, body_slots, spin_slots, n)
            user_function = python_mesh_user_function(forces)

        self.mesh_object = self.mbs.AddObject(
            ObjectGenericODE2(
                name="gear_meshes",
                nodeNumbers=nodes,
                massMatrix=exu.MatrixContainer(),  # massless: no entries for the solver to add
                forceUserFunction=user_function,
            )
        )
        self.keep_alive.append(user_function)
        return self.mesh_object

    def finish(self, output_period_s=None, start=None) -> Rigid3dShaftsGearbox:
        """State sensors every `output_period_s` s (None: none); `start` {node: initial
        coordinates} replaces the nodes' initial coordinates (the static state); assemble and
        return the model."""
        mbs, sensors = self.mbs, {}
        for node, values in (start or {}).items():
            mbs.SetNodeParameter(node, "initialCoordinates", list(map(float, values)))
        if output_period_s is not None:
            nodes = {f"{r.name}_shaft": r.node for r in self.records}
            nodes.update({self.lumped.gears[g].name: n for r in self.records for g, n in r.spin_nodes.items()})
            nodes.update(driver=self.rotor_nodes[DRIVER], load=self.rotor_nodes[LOAD])
            for name, node in nodes.items():
                for var, out in NODE_OUTPUTS:
                    sensors[f"{name}_{var}"] = mbs.AddSensor(
                        SensorNode(nodeNumber=node, storeInternal=True, outputVariableType=out)
                    )
        mbs.Assemble()
        index, sign = np.zeros(N_DOF, dtype=int), np.ones(N_DOF)
        for r in self.records:
            base = mbs.GetNodeODE2Index(r.node)
            for g in r.spec.gears:
                for axis, k in (("x", 1), ("y", 2), ("z", 0)):
                    index[dof(g, axis)] = base + k
                index[dof(g, "t")] = mbs.GetNodeODE2Index(r.spin_nodes[g]) if g in r.spin_nodes else base + 3
                sign[dof(g, "t")] = self.gear_frames[g].spin_sign
        for j, node in self.rotor_nodes.items():
            index[j] = mbs.GetNodeODE2Index(node)
        return Rigid3dShaftsGearbox(
            self.SC,
            mbs,
            self.plant,
            self.records,
            self.gear_frames,
            self.rotor_nodes[DRIVER],
            self.rotor_nodes[LOAD],
            index,
            sign,
            sensors,
            self.mesh_object,
            self.keep_alive,
        )


def housing_seat_names(plant: GearboxPlant, spec) -> dict:
    """{shaft: (housing seat name per body seat)}: among the housing `spec`'s seats holding a
    gear of the shaft, the one whose x / housing length is nearest the body seat's position /
    shaft length (ties: the first in the spec)."""
    out = {}
    length = spec.outer_m[0]
    for name in SHAFT_NAMES:
        shaft_length, _, positions = body_layout(plant, name)
        candidates = [s for s in spec.seats if s.gear in SHAFT_GEARS[name]]
        out[name] = tuple(
            min(candidates, key=lambda s: abs(s.point_m[0] / length - p / shaft_length)).name for p in positions
        )
    return out


def _build(plant: GearboxPlant, output_period_s=None, meshes=True, housed=False, start=None, q_housing=None):
    """The model of the lumped `plant` (see build_rigid3d_shafts_gearbox), its nodes at `start`."""
    b = Rigid3dShaftsBuilder(plant)
    b.add_bodies()
    b.add_rotors()
    b.add_shafts()
    parts = None
    if housed:
        from gearbox_mbs.housing.config import housing_spec, stage_sensors
        from gearbox_mbs.housing.model import accelerometer_matrix
        from gearbox_mbs.models.housing_exudyn import add_housing
        from gearbox_mbs.models.rigid3d_housing import HOUSING_OUTPUTS, HousingParts, _reduced

        config = plant.config
        spec = housing_spec(config.housing, config.stages, SHAFT_NAMES)
        reduced = _reduced(spec)
        housing = add_housing(b.mbs, reduced, initial_coordinates=q_housing)
        names = housing_seat_names(plant, spec)
        points = reduced.linked.seat_points_m
        b.add_seats(
            {s: [housing.seat_nodes[n] for n in ns] for s, ns in names.items()},
            {s: [points[n] for n in ns] for s, ns in names.items()},
            record=output_period_s is not None,
        )
        sensors = {}
        if output_period_s is not None:
            for var, out in HOUSING_OUTPUTS:
                sensors[var] = [
                    b.mbs.AddSensor(SensorNode(nodeNumber=n, storeInternal=True, outputVariableType=out))
                    for n in housing.nodes
                ]
        signal_names, matrix = accelerometer_matrix(reduced, spec.accelerometers)
        parts = HousingParts(
            spec,
            reduced,
            housing,
            tuple(signal_names),
            matrix,
            stage_sensors(config.housing, spec),
            {},
            sensors,
            names,
        )
    else:
        b.add_seats(record=output_period_s is not None)
    if meshes and plant.meshes:
        b.add_meshes()
    b.add_drive()
    model = b.finish(output_period_s, start)
    if parts is not None:
        model.housing = parts
        # The mass-decoupled housing's blocks, the seats' and the modes' identity: a sparse LU
        # refactorizes only the seats' block densely (docs/exudyn_notes.md, "Cost of the housed variants").
        model.linear_solver_type = exu.LinearSolverType.EigenSparse
    return model


def _state_nodes(model: Rigid3dShaftsGearbox) -> list:
    """Every node whose initial coordinates the static start sets: bodies, spin nodes, rotors,
    the housing's."""
    nodes = [r.node for r in model.bodies] + [n for r in model.bodies for n in r.spin_nodes.values()]
    nodes += [model.driver_node, model.load_node]
    if model.housing is not None:
        nodes += list(model.housing.exudyn.nodes)
    return nodes


def closure_coordinates(model: Rigid3dShaftsGearbox, q) -> list:
    """The mesh closure's 16 inputs (each gear's x, y, theta, z at its mesh point, gear order)
    at the ODE2 coordinates `q` of `model` (velocities zero)."""
    nodes, body_slots, spin_slots, n = mesh_layout(model.bodies)
    index = system_indices(model.mbs, nodes)
    seen = {}

    def record(qc, vc):
        seen["q"] = list(qc)
        return [0.0] * len(qc)

    shaft_adapted_function(record, model.gear_frames, body_slots, spin_slots, n)(
        [float(q[i]) for i in index], [0.0] * n
    )
    return seen["q"]


def static_start(plant: GearboxPlant, housed=False):
    """({node: initial coordinates}, housing reduced coordinates or None): static_coordinates
    as the build's initial state."""
    support, q, housing, _ = static_coordinates(plant, housed)
    start = {}
    for node in _state_nodes(support):
        start[node] = q[system_indices(support.mbs, [node])]
    q_housing = q[housing] if housed else None
    return start, q_housing


def static_gear_states(plant: GearboxPlant, housed=False) -> list:
    """[static, with a unit couple on mesh 0, on mesh 1, ...]: each a list, per gear (gear
    order), of (q6 (6,), GearFrame), its body node's coordinates and the gear's frame on that
    body; the first at the static state (static_coordinates), the others at the static state
    plus the response to a couple of 1 N m of that mesh's contact force across its face
    (mesh_couple_loads). models.face_alignment reads each mesh's static misalignment and its
    compliance to the face load's moment from them."""
    support, q, _, couple_q = static_coordinates(plant, housed, couples=True)
    out = []
    for state in [q, *couple_q]:
        gears = [None] * len(plant.gears)
        for r in support.bodies:
            q6 = state[system_indices(support.mbs, [r.node])]
            for g in r.spec.gears:
                gears[g] = (q6, support.gear_frames[g])
        out.append(gears)
    return out


def mesh_couple_loads(plant: GearboxPlant, support, q, m: int) -> np.ndarray:
    """(n_ode2,) generalized forces (N, N m) on `support`'s coordinates at `q` of a couple of
    1 N m of mesh `m`'s contact force across its face b: +1/b (the force conjugate to the TE,
    pushing the flanks apart) at the face's +z end, -1/b at its -z end, through the adapter."""
    mesh = plant.meshes[m]
    b = mesh.stage_mesh.stage.geometry.face_width_m
    nodes, body_slots, spin_slots, n = mesh_layout(support.bodies)
    index = system_indices(support.mbs, nodes)
    f = np.zeros(len(q))
    for end in (0.5, -0.5):
        loads = [0.0] * (8 * len(plant.meshes))
        loads[8 * m : 8 * m + 8] = list(mesh.kinematics.generalized_forces(math.copysign(1.0 / b, end), 0.0, 0.0, 0.0))
        frames = [fr._replace(axial_offset_m=fr.axial_offset_m + end * b) for fr in support.gear_frames]
        f[index] += shaft_adapted_function(lambda qc, vc, loads=loads: loads, frames, body_slots, spin_slots, n)(
            [float(q[i]) for i in index], [0.0] * n
        )
    return f


def static_coordinates(plant: GearboxPlant, housed=False, couples=False):
    """(support, q (n_ode2,), housing ODE2 indices or [], couple states): a build without meshes and the joint
    static state of its bodies (and housing) under the static mesh loads of the lumped `plant`
    (plant.static_state, through the adapter: forces, thrusts and overturning moments), K u =
    F over the bodies' translations and tilts (and the housing's coordinates), K Exudyn's
    linearized stiffness of the build without meshes; then, in power-flow order, each mesh's
    driven shaft (and the load rotor behind the output shaft) turned so that the mesh keeps its
    static TE, so the run starts at the static mesh forces. With `couples`, the couple states
    are per mesh q plus K^-1 times its unit couple (mesh_couple_loads), else []."""
    from gearbox_mbs.exudyn_import import ComputeLinearizedSystem

    support = _build(plant, None, meshes=False, housed=housed)
    mbs = support.mbs
    _, k, _ = (np.asarray(x, dtype=float) for x in ComputeLinearizedSystem(mbs)[:3])
    q = np.asarray(mbs.systemData.GetODE2Coordinates(), dtype=float)
    loads = []
    for mesh, load in zip(plant.meshes, static_state(plant).mesh_loads):
        loads += list(
            mesh.kinematics.generalized_forces(
                load.normal_force_n, load.friction_force_n, load.friction_torque_1_nm, load.friction_torque_2_nm
            )
        )
    nodes, body_slots, spin_slots, n = mesh_layout(support.bodies)
    index = system_indices(mbs, nodes)
    generalized = shaft_adapted_function(lambda qc, vc: loads, support.gear_frames, body_slots, spin_slots, n)(
        [float(q[i]) for i in index], [0.0] * n
    )
    f = np.zeros(len(q))
    f[index] += generalized
    free = [mbs.GetNodeODE2Index(r.node) + c for r in support.bodies for c in FREE_BODY_COORDINATES]
    housing = []
    if housed:
        from gearbox_mbs.models.housing_exudyn import housing_coordinates

        housing = list(housing_coordinates(mbs, support.housing.exudyn))
        free += housing
    rhs = [f] + ([mesh_couple_loads(plant, support, q, m) for m in range(len(plant.meshes))] if couples else [])
    u = np.linalg.solve(k[np.ix_(free, free)], np.array([r[free] for r in rhs]).T)
    q = q.copy()
    q[free] += u[:, 0]
    topo = plant.topology
    for m, mesh in enumerate(plant.meshes):
        kin = mesh.kinematics
        target = kin.transmission_error(plant.initial_positions[list(mesh.coordinates)])
        te = kin.transmission_error(np.asarray(closure_coordinates(support, q)[8 * m : 8 * m + 8]))
        turn = (te - target) / kin.base_radius_2_m
        shaft = topo.gear_shafts[mesh.driven]
        for i, s in enumerate(topo.gear_shafts):
            if s == shaft:
                q[support.exudyn_index[dof(i, "t")]] += support.exudyn_sign[dof(i, "t")] * turn
        if shaft == topo.gear_shafts[-1]:  # the output shaft carries the load rotor
            q[support.exudyn_index[LOAD]] += turn
    couple_q = []
    for j in range(1, len(rhs)):
        qc = q.copy()
        qc[free] += u[:, j]
        couple_q.append(qc)
    return support, q, housing, couple_q


def build_rigid3d_shafts_gearbox(plant: GearboxPlant, output_period_s=None, meshes=True, housed=False, static=True):
    """The gearbox of the lumped `plant` with shaft bodies, on the ground or (`housed`) on the
    housing, state sensors every `output_period_s` s (None: none); `meshes=False` leaves the
    meshes out; `static`: start at the joint static state (static_start), else undeflected."""
    start, q_housing = static_start(plant, housed) if static else (None, None)
    return _build(plant, output_period_s, meshes, housed, start, q_housing)


@dataclass
class ShaftStates:
    """Stored states on the sensor grid: `t` (n,) s; `q`, `v`, `a` (n, 18) plant coordinates of
    the gear centres and rotors, their rates and accelerations; `body_q`, `body_v`, `body_a`
    {shaft: (6, n)} the body nodes' coordinates and rates; `spin` {gear: (3, n)} each further
    gear's spin, rate, acceleration; `tilt`, `tilt_rate` (n, 8) per gear its body's tilt about
    plant x and y (rad) and its rate (rad/s)."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    body_q: dict
    body_v: dict
    body_a: dict
    spin: dict
    tilt: np.ndarray
    tilt_rate: np.ndarray


def point_acceleration(q6, v6, a6, offset_m):
    """(a_x, a_y, a_z) plant axes (m/s^2), each (n,), of the point `offset_m` (m) along the axis
    of a body with node coordinates, rates and accelerations q6, v6, a6 (6, n): the second time
    derivative of the first-order map (X, Y + a phi_z, Z - a phi_y) of rigid3d_coordinates, with
    phi = Rx(psi0) (0, psi1, psi2)."""
    c, s = np.cos(q6[3]), np.sin(q6[3])
    w0, a0 = v6[3], a6[3]
    fy, fz = tilt_vector(q6)
    fy_t, fz_t = tilt_rate(q6, v6)
    fy_tt = c * a6[4] - s * a6[5] - w0 * (s * v6[4] + c * v6[5]) - a0 * fz - w0 * fz_t
    fz_tt = s * a6[4] + c * a6[5] + w0 * (c * v6[4] - s * v6[5]) + a0 * fy + w0 * fy_t
    return a6[1] + offset_m * fz_tt, a6[2] - offset_m * fy_tt, a6[0]


def shaft_states(model: Rigid3dShaftsGearbox) -> ShaftStates:
    """The sensors' states in plant terms (ShaftStates)."""
    mbs, s = model.mbs, model.sensors
    data = {name: mbs.GetSensorStoredData(sensor) for name, sensor in s.items()}
    t = data["driver_q"][:, 0]
    n = len(t)
    out = {var: np.zeros((n, N_DOF)) for var in "qva"}
    body = {var: {} for var in "qva"}
    spin = {}
    tilt, rate = np.zeros((n, 8)), np.zeros((n, 8))
    for r in model.bodies:
        for var in "qva":
            body[var][r.name] = data[f"{r.name}_shaft_{var}"][:, 1:7].T
        q6, v6, a6 = (body[var][r.name] for var in "qva")
        for g in r.spec.gears:
            frame = model.gear_frames[g]
            centre = GearFrame(frame.spin_sign, (0.0, 0.0), frame.axial_offset_m)
            qc, vc = mesh_point_coordinates(q6, v6, centre)
            ac = point_acceleration(q6, v6, a6, frame.axial_offset_m)
            for k, axis in ((0, "x"), (1, "y"), (3, "z")):
                out["q"][:, dof(g, axis)], out["v"][:, dof(g, axis)] = qc[k], vc[k]
            for value, axis in zip(ac, "xyz"):
                out["a"][:, dof(g, axis)] = value
            if g in r.spin_nodes:
                spin[g] = np.array([data[f"{model.plant.gears[g].name}_{var}"][:, 1] for var in "qva"])
                own = spin[g]
            else:
                own = np.array([q6[3], v6[3], a6[3]])
            for var, row in zip("qva", own):
                out[var][:, dof(g, "t")] = frame.spin_sign * row
            tilt[:, 2 * g], tilt[:, 2 * g + 1] = tilt_vector(q6)
            rate[:, 2 * g], rate[:, 2 * g + 1] = tilt_rate(q6, v6)
    for name, index in (("driver", DRIVER), ("load", LOAD)):
        for var in "qva":
            out[var][:, index] = data[f"{name}_{var}"][:, 1]
    return ShaftStates(t, out["q"], out["v"], out["a"], body["q"], body["v"], body["a"], spin, tilt, rate)


def mesh_point_states(model: Rigid3dShaftsGearbox, states: ShaftStates):
    """(q, v) (n, 18): the plant coordinates with each gear's x, y, z those of its mesh point
    (the closure's inputs) and its theta its own spin; rotors as stored."""
    q, v = states.q.copy(), states.v.copy()
    for r in model.bodies:
        for g in r.spec.gears:
            qc, vc = mesh_point_coordinates(states.body_q[r.name], states.body_v[r.name], model.gear_frames[g])
            for k, axis in ((0, "x"), (1, "y"), (3, "z")):
                q[:, dof(g, axis)], v[:, dof(g, axis)] = qc[k], vc[k]
    return q, v


def kinetic_energy_j(model: Rigid3dShaftsGearbox, states: ShaftStates) -> np.ndarray:
    """Kinetic energy (n,) J: each body's 1/2 m |v|^2 + 1/2 w.J w (w the body-frame angular
    velocity of its Rxyz angles, as models.rigid3d.kinetic_energy_j), each further gear's
    1/2 J_p w^2 and the rotors'."""
    lumped_plant = model.plant
    e = (
        0.5 * lumped_plant.driver_inertia_kg_m2 * states.v[:, DRIVER] ** 2
        + 0.5 * lumped_plant.load_inertia_kg_m2 * states.v[:, LOAD] ** 2
    )
    for r in model.bodies:
        q, v = states.body_q[r.name], states.body_v[r.name]
        c1, s1, c2, s2 = np.cos(q[4]), np.sin(q[4]), np.cos(q[5]), np.sin(q[5])
        wx = v[3] * c1 * c2 + v[4] * s2
        wy = -v[3] * c1 * s2 + v[4] * c2
        wz = v[3] * s1 + v[5]
        spec = r.spec
        e += 0.5 * spec.mass_kg * (v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
        e += 0.5 * (spec.polar_inertia_kg_m2 * wx**2 + spec.diametral_inertia_kg_m2 * (wy**2 + wz**2))
        for g in r.spin_nodes:
            e += 0.5 * lumped_plant.gears[g].inertia_kg_m2 * states.spin[g][1] ** 2
    return e


def seat_energy_terms(model: Rigid3dShaftsGearbox, n: int):
    """(stored J (n,), dissipated W (n,)) of the seats' spring-dampers measured on the body
    points alone (against the ground; the housing corrects them to body minus seat,
    models.rigid3d_housing.housing_outputs), plus the moment springs' 1/2 k |psi|^2."""
    stored, loss = np.zeros(n), np.zeros(n)
    for r in model.bodies:
        for seat, (q, v) in zip(r.seats, r.seat_states(model.mbs)):
            k = np.array([seat.axial_stiffness_n_m, seat.radial_stiffness_n_m, seat.radial_stiffness_n_m])
            c = np.array([seat.axial_damping_ns_m, seat.radial_damping_ns_m, seat.radial_damping_ns_m])
            stored += 0.5 * (q * q) @ k
            loss += (v * v) @ c
    return stored, loss


def moment_energy(model: Rigid3dShaftsGearbox, states: ShaftStates) -> np.ndarray:
    """Stored energy (n,) J of the bodies' moment springs, 1/2 k (psi1^2 + psi2^2)."""
    e = np.zeros(len(states.t))
    for r in model.bodies:
        q = states.body_q[r.name]
        e += 0.5 * r.spec.moment_stiffness_nm_rad * (q[4] ** 2 + q[5] ** 2)
    return e


def rigid3d_shafts_outputs(model: Rigid3dShaftsGearbox) -> ModelOutputs:
    """The run's ModelOutputs: plant coordinates of the gear centres, their accelerations (the
    bodies' end-of-step accelerations through point_acceleration), mesh-point states, the
    kinetic energy, the seats' and moment springs' energy and the seats' damper power; on the
    housing, its signals and energies (models.rigid3d_housing.housing_outputs)."""
    states = shaft_states(model)
    mesh_q, mesh_v = mesh_point_states(model, states)
    stored, loss = seat_energy_terms(model, len(states.t))
    stored += moment_energy(model, states)
    out = ModelOutputs(
        states.t,
        states.q,
        states.v,
        mesh_q,
        mesh_v,
        states.a,
        kinetic_energy_j(model, states),
        stored,
        loss,
        {"tilt_rad": states.tilt, "tilt_rate_rad_s": states.tilt_rate},
    )
    if model.housing is None:
        return out
    from gearbox_mbs.models.rigid3d_housing import housing_outputs

    signals, h_stored, h_loss = housing_outputs(model, states)
    return dataclasses.replace(
        out,
        extra_stored_j=out.extra_stored_j + h_stored,
        extra_loss_w=out.extra_loss_w + h_loss,
        signals=signals,
        stage_sensors=model.housing.stage_sensors,
    )


def te_gradients(model: Rigid3dShaftsGearbox) -> list:
    """Per mesh, dTE/dq (n_ode2,) at the model's initial coordinates, by central differences
    of the adapter's map (TE is linear in translations, tilts and spins; step 1e-7)."""
    mbs = model.mbs
    q0 = np.asarray(mbs.systemData.GetODE2Coordinates(), dtype=float)
    nodes, *_ = mesh_layout(model.bodies)
    index = system_indices(mbs, nodes)
    grads = [np.zeros(len(q0)) for _ in model.plant.meshes]
    for i in index:
        dq = np.zeros(len(q0))
        dq[i] = 1e-7
        plus, minus = closure_coordinates(model, q0 + dq), closure_coordinates(model, q0 - dq)
        for m, mesh in enumerate(model.plant.meshes):
            te = mesh.kinematics.transmission_error
            a, b = np.asarray(plus[8 * m : 8 * m + 8]), np.asarray(minus[8 * m : 8 * m + 8])
            grads[m][i] = (te(a) - te(b)) / 2e-7
    return grads


def linearized_matrices(plant: GearboxPlant, mesh_stiffness_n_m=None, housed=False):
    """(M, K, C) (n x n, SI) of the gearbox undeflected at its initial spins: Exudyn's
    ComputeLinearizedSystem of the build without meshes (bodies, seats, shafts, housing, the
    motor's and load's slopes) plus k g g^T and c g g^T per mesh, g its TE gradient, k its
    table's largest stiffness or `mesh_stiffness_n_m` (N/m, one per mesh)."""
    support = _build(plant, None, meshes=False, housed=housed)
    return support_with_meshes(plant, support, te_gradients(support), mesh_stiffness_n_m)


def stationary_matrices(plant: GearboxPlant, mesh_stiffness_n_m=None, housed=False):
    """The gearbox linearized in the housing frame with its bodies' gyroscopic matrix
    (models.stationary; a StationaryLinearization, SI): linearized_matrices' build with each
    body at rest at psi0 = 0, G from each body's polar inertia and a further gear's (gear3 on
    the intermediate body, on its own spin), each mesh at `mesh_stiffness_n_m` (N/m, one per
    mesh) or its table's largest stiffness."""
    from gearbox_mbs.models.stationary import stationary_linearization

    support = _build(plant, None, meshes=False, housed=housed)
    mbs = support.mbs
    further = [(r.node, mbs.GetNodeODE2Index(n)) for r in support.bodies for n in r.spin_nodes.values()]
    return stationary_linearization(
        support,
        lambda s: support_with_meshes(plant, s, te_gradients(s), mesh_stiffness_n_m),
        [[r.node] for r in support.bodies],
        further,
    )


build = build_rigid3d_shafts_gearbox
outputs = rigid3d_shafts_outputs
