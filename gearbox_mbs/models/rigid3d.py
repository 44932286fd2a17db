"""The two-stage gearbox with 3D rigid gears (`[model] kind = "rigid3d"`, docs/model.md, "The
rigid3d variant").

Each gear is a rigid body on a `NodeRigidBodyRxyz` with its shaft along global X and the spin
as the first Tait-Bryan angle; its bearings resist the gear centre's axial (X) and radial (Y, Z)
displacements and the tilts psi1, psi2; the shafts are torsional springs on the spins, the
driver and load rotors and their torques are those of the lumped model, and the meshes are the
lumped model's mesh closure (user_forces.mesh_kinematics, HelicalMeshForce, unchanged) behind
the coordinate adapter `rigid3d_coordinates`, which adds the helical mesh's overturning moments
on the tilts. Exudyn axes (X, Y, Z) are the plant's (z, x, y).

`build_rigid3d_gearbox` builds it in the order of its parts with a `Rigid3dBuilder`, whose steps
are meant to be reused:

    b = Rigid3dBuilder(plant)
    b.add_gears()          # gear bodies, b.gear_nodes[i]
    b.add_rotors()         # driver and load rotor inertias
    b.add_shafts()         # torsional springs (input, intermediate, output)
    b.add_bearings()       # radial, axial and tilt spring-dampers, seat = ground
    b.add_meshes()         # one GenericODE2 over the gear nodes through the adapter
    b.add_drive()          # induction-machine and generator torques
    model = b.finish(output_period_s)

Extension recipes:
(a) a flexible shaft (branch flexshaft): call `add_gears(gears=...)` without that shaft's two
    gears and `add_shafts(shafts=...)` without its torsional spring; build the beam elements on
    Rxyz nodes along X, put each gear's ObjectRigidBody (mass, inertia from `gear_inertia`) on
    its beam node and store that node in `b.gear_nodes[i]` (and `b.gear_frames[i]` stays); the
    gear's bearings then go to the bearing seats with `add_bearings(gears=..., nodes={gear:
    seat node})`; `add_meshes` and `add_drive` work unchanged on whatever nodes hold the gears.
    A shaft end on a rotor needs the rotor's spring to the beam's end node (`rotor_nodes`).
(b) a housing (branch housing): pass `seats={gear: node}` to `add_bearings`, each seat a node
    whose coordinates 0, 1, 2 are the seat's X, Y, Z displacements: the radial and axial
    springs then act on gear minus seat; the tilt springs stay to the ground (a seat rotation is
    not coupled).
Anything added before `finish` is in the system; `finish` assembles it and maps the nodes back
to the plant's 18 coordinates. The energy terms here (`kinetic_energy_j`, `tilt_energy_terms`,
and simulation.power_balance's bearings to the ground) cover the parts built here; a variant
that adds beams or a housing adds their energies through its ModelOutputs (gearbox_mbs.models.base).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gearbox_mbs.exudyn_import import (
    MarkerNodeCoordinate,
    Node1D,
    NodePointGround,
    NodeRigidBodyRxyz,
    ObjectConnectorCoordinateSpringDamper,
    ObjectGenericODE2,
    ObjectRigidBody,
    ObjectRotationalMass1D,
    SensorNode,
    exu,  # first: it selects the fast build
)
from gearbox_mbs.models.base import ModelOutputs
from gearbox_mbs.models.lumped import add_driver_and_load
from gearbox_mbs.models.mesh_connector import COMPILED_MESHES, connector_forces
from gearbox_mbs.models.rigid3d_coordinates import (
    GearFrame,
    adapted_force_function,
    frame_tilt,
    mesh_point_coordinates,
    node_forces,
    shaft_adapted_function,
    two_mesh_adapted_function,
)
from gearbox_mbs.models.rigid3d_coordinates_compiled import compiled_shaft_adapted_function
from gearbox_mbs.plant import GearboxPlant, pitch_points, static_state
from gearbox_mbs.topology import DRIVER, LOAD, N_DOF, dof

# Exudyn coordinate of a gear node that carries each plant axis: (x, y, z) = (Y, Z, X), theta = psi0.
PLANT_AXIS_COORDINATE = {"x": 1, "y": 2, "z": 0, "t": 3}
TILT_COORDINATES = (4, 5)
# Positions and velocities only, as for the lumped model: a gear centre's acceleration is its
# force over its mass (the node is the centre of mass), computed afterwards from the stored
# states (simulation.output_accelerations), so the solver skips its end-of-step evaluation.
STATE_OUTPUTS = (("q", exu.OutputVariableType.Coordinates), ("v", exu.OutputVariableType.Coordinates_t))


def gear_frames(plant: GearboxPlant) -> list:
    """One GearFrame per gear (gear order): its spin sign and where its mesh's force acts."""
    topo = plant.topology
    ccw = topo.shaft_counterclockwise
    points = {}
    for mesh in plant.meshes:
        points[mesh.driver], points[mesh.driven] = pitch_points(mesh)
    return [
        GearFrame(1.0 if ccw[topo.gear_shafts[i] - 1] else -1.0, points.get(i, (0.0, 0.0)), 0.0)
        for i in range(len(plant.gears))
    ]


def gear_inertia(gear) -> list:
    """Exudyn's inertia 6-vector [Jxx, Jyy, Jzz, Jyz, Jxz, Jxy] (kg m^2) of a GearBody about its
    centre, the shaft along X: polar inertia about X, diametral about Y and Z."""
    return [gear.inertia_kg_m2, gear.diametral_inertia_kg_m2, gear.diametral_inertia_kg_m2, 0.0, 0.0, 0.0]


def node_coordinates(plant_values, gear: int, spin_sign: float, tilt=(0.0, 0.0)) -> list:
    """Gear `gear`'s node coordinates [X, Y, Z, psi0, psi1, psi2] (m, rad, or their rates) from
    plant coordinates `plant_values` (18,) and the spinning-frame tilt `tilt` (psi1, psi2)."""
    x = plant_values
    return [x[dof(gear, "z")], x[dof(gear, "x")], x[dof(gear, "y")], spin_sign * x[dof(gear, "t")], *tilt]


def static_tilts(plant: GearboxPlant, frames) -> dict:
    """{gear: (psi1, psi2)} (rad): each gear's tilt under its mesh's static load (the lumped
    static state's MeshLoad, plant.static_state) on its tilt spring alone, psi = Q_psi / k_tilt
    with Q the adapter's moments at the untilted static state. The chain is statically
    determinate (the load torque fixes each normal force), so the moment does not depend on the
    tilt; the tilt only shifts the TE that carries the force, by tan(b_b) r_w phi (1e-5 of it on
    the default preset), and the roll position with it, which is left out."""
    q0, out = plant.initial_positions, {}
    for mesh, load in zip(plant.meshes, static_state(plant).mesh_loads):
        forces = mesh.kinematics.generalized_forces(
            load.normal_force_n, load.friction_force_n, load.friction_torque_1_nm, load.friction_torque_2_nm
        )
        for slot, gear in enumerate((mesh.driver, mesh.driven)):
            k = plant.gears[gear].tilt_stiffness_nm_rad
            f = forces[4 * slot : 4 * slot + 4]
            q6 = node_coordinates(q0, gear, frames[gear].spin_sign)
            moments = node_forces(q6, [f[0], f[1], f[2], f[3]], frames[gear])[4:]
            out[gear] = (float(moments[0] / k), float(moments[1] / k)) if k > 0 else (0.0, 0.0)
    return out


@dataclass
class Rigid3dStates:
    """Stored states on the sensor grid: `t` (n,) s; `q`, `v` (n, 18) the plant coordinates of
    the gear centres and rotors and their rates (m, rad, m/s, rad/s); `node_q`, `node_v`
    (n_gears, 6, n) the gear nodes' coordinates and velocities; `tilt`, `tilt_rate` (n, 2 n_gears):
    per gear the tilt about plant x and y (rad) and its rate (rad/s)."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    node_q: np.ndarray
    node_v: np.ndarray
    tilt: np.ndarray
    tilt_rate: np.ndarray


@dataclass
class Rigid3dGearbox:
    """The built rigid3d system. `gear_nodes[i]`: the Rxyz node of gear i; `exudyn_index[j]`,
    `exudyn_sign[j]`: the ODE2 index and sign of plant coordinate j (plant = sign x Exudyn)."""

    SC: object
    mbs: object
    plant: GearboxPlant
    gear_nodes: list
    gear_frames: list
    driver_node: int
    load_node: int
    exudyn_index: np.ndarray
    exudyn_sign: np.ndarray
    sensors: dict
    mesh_object: int | None
    keep_alive: list = field(default_factory=list)

    @property
    def coordinates(self) -> int:
        """Number of ODE2 coordinates of the system."""
        return int(self.mbs.systemData.GetODE2Coordinates().size)

    def stored_states(self) -> Rigid3dStates:
        """The states the sensors stored, in plant coordinates and SI units (Rigid3dStates)."""
        mbs, s = self.mbs, self.sensors
        t = mbs.GetSensorStoredData(s["driver_q"])[:, 0]
        n_gears = len(self.gear_nodes)
        node = {var: np.zeros((n_gears, 6, len(t))) for var, _ in STATE_OUTPUTS}
        plant = {var: np.zeros((len(t), N_DOF)) for var, _ in STATE_OUTPUTS}
        for i in range(n_gears):
            sign = self.gear_frames[i].spin_sign
            for var, _ in STATE_OUTPUTS:
                data = mbs.GetSensorStoredData(s[f"gear{i + 1}_{var}"])[:, 1:7].T
                node[var][i] = data
                for axis, k in PLANT_AXIS_COORDINATE.items():
                    plant[var][:, dof(i, axis)] = data[k] * (sign if axis == "t" else 1.0)
        for name, index in (("driver", DRIVER), ("load", LOAD)):
            for var, _ in STATE_OUTPUTS:
                plant[var][:, index] = mbs.GetSensorStoredData(s[f"{name}_{var}"])[:, 1]
        tilt = np.zeros((len(t), 2 * n_gears))
        rate = np.zeros_like(tilt)
        for i in range(n_gears):
            fy, fz, dfy, dfz = frame_tilt(node["q"][i], node["v"][i], self.gear_frames[i])
            tilt[:, 2 * i], tilt[:, 2 * i + 1], rate[:, 2 * i], rate[:, 2 * i + 1] = fy, fz, dfy, dfz
        return Rigid3dStates(t, plant["q"], plant["v"], node["q"], node["v"], tilt, rate)


def python_mesh_user_function(forces):
    """Exudyn's forceUserFunction around the Python adapter `forces(q, v)` (plain float lists)."""

    def user_function(mbs, t, item_number, q, q_t):
        # Exudyn passes numpy arrays while solving and lists while building Jacobians.
        if type(q) is not list:
            q, q_t = q.tolist(), q_t.tolist()
        return forces(q, q_t)

    return user_function


def compiled_mesh_user_function(meshes, frames, body_slots, spin_slots, n_coordinates):
    """Exudyn's forceUserFunction of the `meshes` over a 3D variant's nodes: the adapter and the
    mesh closure in one numba call (rigid3d_coordinates_compiled: the Python adapter's forces
    within 1e-12; arguments as compiled_shaft_adapted_function's)."""
    forces = compiled_shaft_adapted_function(meshes, frames, body_slots, spin_slots, n_coordinates)

    def user_function(mbs, t, item_number, q, q_t):
        # Exudyn passes numpy arrays while solving and lists while building Jacobians.
        if type(q) is list:
            q, q_t = np.array(q, dtype=float), np.array(q_t, dtype=float)
        return forces(q, q_t)

    return user_function


class Rigid3dBuilder:
    """Builds the rigid3d gearbox step by step (module docstring); each step adds Exudyn items
    named for the machine part they are and records the nodes it made."""

    def __init__(self, plant: GearboxPlant):
        self.plant = plant
        self.SC = exu.SystemContainer()
        self.mbs = self.SC.AddSystem()
        self.ground = self.mbs.AddNode(NodePointGround(name="housing"))
        self.ground_marker = self._marker(self.ground)
        self.gear_nodes: dict = {}
        self.gear_frames = gear_frames(plant)
        self.rotor_nodes: dict = {}
        self.mesh_object = None
        self.keep_alive: list = []

    def _marker(self, node, coordinate=0):
        return self.mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=coordinate))

    def _spring(self, name, marker_a, marker_b, stiffness, damping):
        return self.mbs.AddObject(
            ObjectConnectorCoordinateSpringDamper(
                name=name, markerNumbers=[marker_a, marker_b], stiffness=stiffness, damping=damping
            )
        )

    def add_gears(self, gears=None):
        """Gear bodies (Rxyz node + ObjectRigidBody) for the gear indices `gears` (default all),
        at the plant's loaded static state (tilts `static_tilts`) and operating speeds. Returns
        {gear: node}."""
        q0, v0 = self.plant.initial_positions, self.plant.speeds_rad_s
        tilts = static_tilts(self.plant, self.gear_frames)
        for i in range(len(self.plant.gears)) if gears is None else gears:
            gear, sign = self.plant.gears[i], self.gear_frames[i].spin_sign
            node = self.mbs.AddNode(
                NodeRigidBodyRxyz(
                    name=f"{gear.name}_node",
                    referenceCoordinates=[0.0] * 6,
                    initialCoordinates=node_coordinates(q0, i, sign, tilts.get(i, (0.0, 0.0))),
                    initialVelocities=node_coordinates(v0, i, sign),
                )
            )
            self.mbs.AddObject(
                ObjectRigidBody(
                    name=f"{gear.name}_body", nodeNumber=node, mass=gear.mass_kg, inertia=gear_inertia(gear)
                )
            )
            self.gear_nodes[i] = node
        return dict(self.gear_nodes)

    def add_rotors(self):
        """Driver and load rotors (Node1D + ObjectRotationalMass1D), as in the lumped model.
        Returns {plant index: node}."""
        q0, v0 = self.plant.initial_positions, self.plant.speeds_rad_s
        for index, name, inertia in (
            (DRIVER, "driver_rotor", self.plant.driver_inertia_kg_m2),
            (LOAD, "load_rotor", self.plant.load_inertia_kg_m2),
        ):
            node = self.mbs.AddNode(
                Node1D(
                    name=name, referenceCoordinates=[0.0], initialCoordinates=[q0[index]], initialVelocities=[v0[index]]
                )
            )
            self.mbs.AddObject(ObjectRotationalMass1D(name=f"{name}_inertia", nodeNumber=node, inertia=inertia))
            self.rotor_nodes[index] = node
        return dict(self.rotor_nodes)

    def _spin_marker(self, index):
        if index in self.rotor_nodes:
            return self._marker(self.rotor_nodes[index])
        return self._marker(self.gear_nodes[index // 4], PLANT_AXIS_COORDINATE["t"])

    def add_shafts(self, shafts=None):
        """Torsional spring-dampers on the spins of each shaft's ends (plant.shafts, or the names
        in `shafts`). Both ends of a shaft turn the same way, so the spring on the Exudyn spins
        is the plant's on theta_b - theta_a. Returns {name: object}."""
        out = {}
        for shaft in self.plant.shafts:
            if shafts is not None and shaft.name not in shafts:
                continue
            out[shaft.name] = self._spring(
                f"shaft_{shaft.name}",
                self._spin_marker(shaft.dof_a),
                self._spin_marker(shaft.dof_b),
                shaft.stiffness_nm_rad,
                shaft.damping_nms_rad,
            )
        return out

    def add_bearings(self, gears=None, seats=None, nodes=None):
        """Each gear's bearings (gear indices `gears`, default those built): axial (X) and radial
        (Y, Z) spring-dampers from the seat to the bearing node, and tilt spring-dampers on psi1
        and psi2 to the ground.

        `seats`: {gear: node whose coordinates 0..2 are the seat's X, Y, Z} (default: the
        ground); `nodes`: {gear: node the bearing holds} (default the gear's own node). An
        isotropic tilt spring on the spinning frame's psi1, psi2 stores 1/2 k |phi|^2 with phi
        the housing-frame tilt (the spin only rotates it), so it is exact; its damper acts in the
        spinning frame (docs/model.md, "The rigid3d variant"). Returns {gear: [objects]}."""
        seats, nodes = seats or {}, nodes or {}
        out = {}
        for i in sorted(self.gear_nodes) if gears is None else gears:
            gear = self.plant.gears[i]
            node = nodes.get(i, self.gear_nodes[i])
            items = []
            for axis, k, c in (
                ("z", gear.axial_stiffness_n_m, gear.axial_damping_ns_m),
                ("x", gear.radial_stiffness_n_m, gear.radial_damping_ns_m),
                ("y", gear.radial_stiffness_n_m, gear.radial_damping_ns_m),
            ):
                coordinate = PLANT_AXIS_COORDINATE[axis]
                seat = self._marker(seats[i], coordinate) if i in seats else self.ground_marker
                items.append(self._spring(f"bearing_{gear.name}_{axis}", seat, self._marker(node, coordinate), k, c))
            for label, coordinate in zip(("tilt1", "tilt2"), TILT_COORDINATES):
                items.append(
                    self._spring(
                        f"bearing_{gear.name}_{label}",
                        self.ground_marker,
                        self._marker(node, coordinate),
                        gear.tilt_stiffness_nm_rad,
                        gear.tilt_damping_nms_rad,
                    )
                )
            out[i] = items
        return out

    def add_meshes(self):
        """The meshes as one ObjectGenericODE2 over their gears' nodes: the lumped model's mesh
        closure (mesh_connector.connector_forces) behind the adapter. Returns the object."""
        meshes = self.plant.meshes
        gears = [g for m in meshes for g in (m.driver, m.driven)]
        if len(set(gears)) != len(gears):
            raise ValueError("add_meshes: each gear may be in one mesh only")
        frames = [self.gear_frames[g] for g in gears]
        slots = [6 * k for k in range(len(frames))]
        if COMPILED_MESHES:
            user_function = compiled_mesh_user_function(meshes, frames, slots, [j + 3 for j in slots], 6 * len(frames))
        else:
            closure = connector_forces(meshes)
            if any(f.stationary for f in frames):  # a reduced shaft's gears (models.reduced_shaft)
                forces = shaft_adapted_function(closure, frames, slots, [j + 3 for j in slots], 6 * len(frames))
            else:
                forces = (two_mesh_adapted_function if len(frames) == 4 else adapted_force_function)(closure, frames)
            user_function = python_mesh_user_function(forces)
        self.mesh_object = self.mbs.AddObject(
            ObjectGenericODE2(
                name="gear_meshes",
                nodeNumbers=[self.gear_nodes[g] for g in gears],
                massMatrix=exu.MatrixContainer(),  # massless: no entries for the solver to add
                forceUserFunction=user_function,
            )
        )
        self.keep_alive.append(user_function)
        return self.mesh_object

    def add_drive(self):
        """The induction machine on the driver rotor and the generator on the load rotor."""
        self.keep_alive += add_driver_and_load(
            self.mbs, self.plant, self.ground_marker, self.rotor_nodes[DRIVER], self.rotor_nodes[LOAD]
        )

    def finish(self, output_period_s=None) -> Rigid3dGearbox:
        """Add the state sensors (every `output_period_s` s via the solver's write period; None:
        no sensors), assemble, and return the Rigid3dGearbox."""
        mbs, sensors = self.mbs, {}
        if output_period_s is not None:
            for i, node in self.gear_nodes.items():
                for var, out in STATE_OUTPUTS:
                    sensors[f"gear{i + 1}_{var}"] = mbs.AddSensor(
                        SensorNode(nodeNumber=node, storeInternal=True, outputVariableType=out)
                    )
            for name, index in (("driver", DRIVER), ("load", LOAD)):
                for var, out in STATE_OUTPUTS:
                    sensors[f"{name}_{var}"] = mbs.AddSensor(
                        SensorNode(nodeNumber=self.rotor_nodes[index], storeInternal=True, outputVariableType=out)
                    )
        mbs.Assemble()
        index, sign = np.zeros(N_DOF, dtype=int), np.ones(N_DOF)
        for i, node in self.gear_nodes.items():
            base = mbs.GetNodeODE2Index(node)
            for axis, k in PLANT_AXIS_COORDINATE.items():
                index[dof(i, axis)] = base + k
            sign[dof(i, "t")] = self.gear_frames[i].spin_sign
        for j, node in self.rotor_nodes.items():
            index[j] = mbs.GetNodeODE2Index(node)
        return Rigid3dGearbox(
            self.SC,
            mbs,
            self.plant,
            [self.gear_nodes[i] for i in sorted(self.gear_nodes)],
            self.gear_frames,
            self.rotor_nodes[DRIVER],
            self.rotor_nodes[LOAD],
            index,
            sign,
            sensors,
            self.mesh_object,
            self.keep_alive,
        )


def build_rigid3d_gearbox(plant: GearboxPlant, output_period_s=None, meshes=True) -> Rigid3dGearbox:
    """The gearbox of `plant` with 3D rigid gears, state sensors every `output_period_s` (s;
    None: none). `meshes=False` leaves the meshes out (for the linearized support system)."""
    b = Rigid3dBuilder(plant)
    b.add_gears()
    b.add_rotors()
    b.add_shafts()
    b.add_bearings()
    if meshes and plant.meshes:
        b.add_meshes()
    b.add_drive()
    return b.finish(output_period_s)


def mesh_point_states(model: Rigid3dGearbox, states: Rigid3dStates):
    """(q, v) (n, 18): the plant coordinates with each gear's x, y, z those of the point where
    its mesh force acts (the mesh closure's inputs), so that simulation.mesh_signals and the
    mesh powers of MeshKinematics apply unchanged; rotors as stored."""
    q, v = states.q.copy(), states.v.copy()
    for i, frame in enumerate(model.gear_frames):
        qc, vc = mesh_point_coordinates(states.node_q[i], states.node_v[i], frame)
        for k, axis in enumerate(("x", "y", "t", "z")):
            q[:, dof(i, axis)], v[:, dof(i, axis)] = qc[k], vc[k]
    return q, v


def kinetic_energy_j(model: Rigid3dGearbox, states: Rigid3dStates) -> np.ndarray:
    """Kinetic energy (n,) (J) of the gear bodies and rotors: 1/2 m |v|^2 + 1/2 w.J w per gear,
    w the body-frame angular velocity of the Rxyz angles, w = (w0 c1 c2 + w1 s2,
    -w0 c1 s2 + w1 c2, w0 s1 + w2) with c_k, s_k = cos, sin of psi_k."""
    plant = model.plant
    e = (
        0.5 * plant.driver_inertia_kg_m2 * states.v[:, DRIVER] ** 2
        + 0.5 * plant.load_inertia_kg_m2 * states.v[:, LOAD] ** 2
    )
    for i, gear in enumerate(plant.gears):
        q, v = states.node_q[i], states.node_v[i]
        c1, s1, c2, s2 = np.cos(q[4]), np.sin(q[4]), np.cos(q[5]), np.sin(q[5])
        wx = v[3] * c1 * c2 + v[4] * s2
        wy = -v[3] * c1 * s2 + v[4] * c2
        wz = v[3] * s1 + v[5]
        e += 0.5 * gear.mass_kg * (v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
        e += 0.5 * (gear.inertia_kg_m2 * wx**2 + gear.diametral_inertia_kg_m2 * (wy**2 + wz**2))
    return e


def tilt_energy_terms(model: Rigid3dGearbox, states: Rigid3dStates):
    """(stored J (n,), dissipated power W (n,)) of the tilt spring-dampers: 1/2 k (psi1^2 +
    psi2^2) and c (psi1_t^2 + psi2_t^2) per gear, what add_bearings' tilt springs do."""
    stored = np.zeros(len(states.t))
    loss = np.zeros(len(states.t))
    for i, gear in enumerate(model.plant.gears):
        q, v = states.node_q[i], states.node_v[i]
        stored += 0.5 * gear.tilt_stiffness_nm_rad * (q[4] ** 2 + q[5] ** 2)
        loss += gear.tilt_damping_nms_rad * (v[4] ** 2 + v[5] ** 2)
    return stored, loss


def te_gradients(model: Rigid3dGearbox, q_nodes=None) -> list:
    """Per mesh, dTE/dq (n_ode2,) over the system's ODE2 coordinates at the node state
    `q_nodes` (default the initial one), by central differences of the adapter's map (the TE is
    linear in translations and tilts; the step is 1e-7 m or rad)."""
    mbs = model.mbs
    q0 = np.asarray(mbs.systemData.GetODE2Coordinates(), dtype=float) if q_nodes is None else q_nodes
    out = []
    for mesh in model.plant.meshes:
        grad = np.zeros(len(q0))
        for gear in (mesh.driver, mesh.driven):
            base = mbs.GetNodeODE2Index(model.gear_nodes[gear])
            for k in range(6):
                dq = np.zeros(len(q0))
                dq[base + k] = 1e-7
                grad[base + k] = (_te(model, mesh, q0 + dq) - _te(model, mesh, q0 - dq)) / 2e-7
        out.append(grad)
    return out


def _te(model, mesh, q):
    coords = np.zeros(8)
    for slot, gear in enumerate((mesh.driver, mesh.driven)):
        base = model.mbs.GetNodeODE2Index(model.gear_nodes[gear])
        qc, _ = mesh_point_coordinates(q[base : base + 6], np.zeros(6), model.gear_frames[gear])
        coords[4 * slot : 4 * slot + 4] = qc
    return float(mesh.kinematics.transmission_error(coords))


def rigid3d_outputs(model: Rigid3dGearbox, states: Rigid3dStates | None = None):
    """The run's ModelOutputs from its stored states (`states`, default model.stored_states()):
    plant coordinates, the mesh points' states, the 3D kinetic energy, the tilt springs' energy
    and dampers' power, the tilts kept; the gear centres' accelerations are left to the lumped
    model's force over mass (simulation.output_accelerations)."""

    states = model.stored_states() if states is None else states
    mesh_q, mesh_v = mesh_point_states(model, states)
    stored, loss = tilt_energy_terms(model, states)
    return ModelOutputs(
        states.t,
        states.q,
        states.v,
        mesh_q,
        mesh_v,
        None,
        kinetic_energy_j(model, states),
        stored,
        loss,
        {"tilt_rad": states.tilt, "tilt_rate_rad_s": states.tilt_rate},
    )


def linearized_matrices(plant: GearboxPlant, mesh_stiffness_n_m=None, builder=None):
    """(M, K, C) (n x n, SI) of the rigid3d gearbox (as `builder`, default build_rigid3d_gearbox,
    makes it: the housed gearbox passes its own) linearized at its initial state, each mesh
    at its table's largest stiffness (what the RK4 step is taken against, as for the lumped
    model): Exudyn's ComputeLinearizedSystem of the system without meshes (bodies, bearings,
    shafts, the motor's and load's slopes), plus k_max g g^T and c g g^T per mesh, g its TE
    gradient through the adapter (`te_gradients`). `mesh_stiffness_n_m` (one per mesh, N/m)
    replaces k_max (the Campbell diagram linearizes at the mean tangent stiffness)."""
    support = (builder or build_rigid3d_gearbox)(plant, None, meshes=False)
    return support_with_meshes(plant, support, te_gradients(support), mesh_stiffness_n_m)


def support_with_meshes(plant: GearboxPlant, support, gradients, mesh_stiffness_n_m=None):
    """(M, K, C) (n x n, SI): Exudyn's ComputeLinearizedSystem of `support` (a build without
    meshes) plus k g g^T and c g g^T per mesh of the plant, g its TE gradient (n,) in
    `gradients`, k its table's largest stiffness or `mesh_stiffness_n_m` (N/m, one per mesh)."""
    from gearbox_mbs.exudyn_import import ComputeLinearizedSystem

    m, k, c = (np.asarray(x, dtype=float) for x in ComputeLinearizedSystem(support.mbs)[:3])
    stiffness = mesh_stiffness_n_m or [mesh.stage_mesh.table.loaded_stiffness_n_m.max() for mesh in plant.meshes]
    for mesh, g, k_mesh in zip(plant.meshes, gradients, stiffness):
        k = k + k_mesh * np.outer(g, g)
        c = c + mesh.force.damping_ns_m * np.outer(g, g)
    return m, k, c


build = build_rigid3d_gearbox
outputs = rigid3d_outputs
