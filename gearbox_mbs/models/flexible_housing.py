"""The flexible gearbox on the elastic housing (`[model] kind = "flexible"` with `[housing]
enabled = true`; docs/model.md, "The flexible gearbox on the housing").

The flexible variant's build (models.flexible) with every bearing on a housing seat instead of
the ground: a rigid shaft's gear bearing to its gear's seat (as models.rigid3d_housing), and each
beam seat's spring-dampers to the housing seat of its shaft nearest along the shaft
(`beam_seat_names`: the seat whose x, as a fraction of the housing's length, is nearest the
beam seat's position as a fraction of the shaft's). The default seats give a beam shaft one
seat in each end wall (housing.model.default_seats). The run starts at the static state of
the whole support: beams, rigid gears and housing solved together under the static mesh loads.
"""

from __future__ import annotations

import dataclasses

from gearbox_mbs.config import GearboxConfig
from gearbox_mbs.exudyn_import import SensorNode, exu
from gearbox_mbs.housing.config import housing_spec, stage_sensors
from gearbox_mbs.housing.model import HousingSpec, accelerometer_matrix
from gearbox_mbs.models.flexible import (
    FlexibleGearbox,
    beam_free_coordinates,
    beam_node_displacements,
    build_flexible_gearbox,
    flexible_frames,
    flexible_outputs,
    flexible_shafts,
    shaft_geometry,
    static_problem,
    static_solution,
    static_start_positions,
)
from gearbox_mbs.models.flexible import linearized_matrices as flexible_linearized_matrices
from gearbox_mbs.models.flexible import stationary_matrices as flexible_stationary_matrices
from gearbox_mbs.models.housing_exudyn import add_housing, housing_coordinates
from gearbox_mbs.models.rigid3d import PLANT_AXIS_COORDINATE
from gearbox_mbs.models.rigid3d_housing import HOUSING_OUTPUTS, HousingParts, _reduced, housing_outputs
from gearbox_mbs.plant import GearboxPlant, bearing_springs
from gearbox_mbs.topology import GEAR_NAMES, SHAFT_GEARS, dof


def beam_seat_names(config: GearboxConfig, spec: HousingSpec) -> dict:
    """{beam shaft: (housing seat name per beam seat)} of `config`'s flexible shafts on the
    housing `spec`: among the seats holding a gear of the shaft, the one whose x / housing
    length is nearest the beam seat's position / shaft length (ties: the first in the spec)."""
    out = {}
    length = spec.outer_m[0]
    for name in flexible_shafts(config):
        shaft = config.shaft(name)
        positions = shaft_geometry(shaft).bearing_positions_m
        candidates = [s for s in spec.seats if s.gear in SHAFT_GEARS[name]]
        out[name] = tuple(
            min(candidates, key=lambda s: abs(s.point_m[0] / length - p / shaft.length_m)).name for p in positions
        )
    return out


def _housing_parts(plant: GearboxPlant):
    # (spec, reduced housing, {rigid gear index: seat name}, beam_seat_names)
    spec = housing_spec(plant.config.housing, plant.config.stages, flexible_shafts(plant.config))
    reduced = _reduced(spec)
    beams = {GEAR_NAMES.index(g) for name in flexible_shafts(plant.config) for g in SHAFT_GEARS[name]}
    gear_seats = {GEAR_NAMES.index(s.gear): s.name for s in spec.seats if GEAR_NAMES.index(s.gear) not in beams}
    return spec, reduced, gear_seats, beam_seat_names(plant.config, spec)


def build_housed_flexible_gearbox(
    plant: GearboxPlant, output_period_s=None, meshes=True, static_start=True
) -> FlexibleGearbox:
    """The flexible gearbox of the lumped `plant` with its bearings and beam seats on the
    housing; the returned model carries `housing` (models.rigid3d_housing.HousingParts, its
    `beam_seats` filled). State sensors every `output_period_s` s (None: none); `meshes=False`
    leaves the meshes out; `static_start`: beams, rigid gears and housing start at their joint
    static state (`static_support_state`), else the beam nodes at the lumped gears' static
    displacements interpolated along the shaft (models.flexible's start without it), the
    housing undeflected."""
    spec, reduced, gear_seats, beam_seats = _housing_parts(plant)
    deflections, q_housing = {}, None
    if static_start:
        deflections, translations, q_housing = static_support_state(plant)
        start = plant.initial_positions.copy()
        for i, u in translations.items():
            for axis, k in PLANT_AXIS_COORDINATE.items():
                if axis != "t":
                    start[dof(i, axis)] = u[k]
        plant = dataclasses.replace(plant, initial_positions=start)
        start = static_start_positions(plant, deflections, flexible_frames(plant))
        plant = dataclasses.replace(plant, initial_positions=start)
    made = {}

    def attach(b):
        housing = add_housing(b.mbs, reduced, initial_coordinates=q_housing)
        made["housing"] = housing
        if output_period_s is not None:
            made["sensors"] = {
                var: [
                    b.mbs.AddSensor(SensorNode(nodeNumber=n, storeInternal=True, outputVariableType=out))
                    for n in housing.nodes
                ]
                for var, out in HOUSING_OUTPUTS
            }
        nodes = housing.seat_nodes
        return (
            {i: nodes[name] for i, name in gear_seats.items()},
            {shaft: [nodes[name] for name in names] for shaft, names in beam_seats.items()},
        )

    model = build_flexible_gearbox(
        plant, output_period_s, meshes, static_start=False, deflections=deflections, attach=attach
    )
    names, matrix = accelerometer_matrix(reduced, spec.accelerometers)
    model.housing = HousingParts(
        spec,
        reduced,
        made["housing"],
        tuple(names),
        matrix,
        stage_sensors(plant.config.housing, spec),
        gear_seats,
        made.get("sensors", {}),
        beam_seats,
    )
    # The mass-decoupled housing's seat block and modal diagonal: the sparse LU refactorizes
    # only the dense blocks (docs/model.md, "Cost of the housed variants").
    model.linear_solver_type = exu.LinearSolverType.EigenSparse
    return model


def static_support_state(plant: GearboxPlant):
    """The joint static state of beams, rigid gears and housing under the static loads of the
    lumped `plant`: K u = F over the beam nodes' translations and tilts, the rigid gears'
    translations and the housing's reduced coordinates, K Exudyn's linearized stiffness of the
    housed build without meshes, F the static mesh loads on the beam gears (through the
    coordinate adapter) and on each rigid gear the force its bearings carry in the lumped
    static state, k q0 per axis (what its mesh puts on it). Returns ({shaft: (n, 6)} beam node
    displacements m, rad (spin column zero), {rigid gear: (6,) node coordinates, translations
    set} m, (c,) housing reduced coordinates m, rad, modal)."""
    support = build_housed_flexible_gearbox(plant, None, meshes=False, static_start=False)
    mbs = support.mbs
    k, f = static_problem(plant, support)
    rigid = sorted(support.housing.gear_seats)
    xyz = [PLANT_AXIS_COORDINATE[a] for a in "xyz"]
    for j, stiffness, _ in bearing_springs(plant):
        i, axis = divmod(j, 4)
        if i in rigid:
            base = mbs.GetNodeODE2Index(support.gear_nodes[i])
            f[base + PLANT_AXIS_COORDINATE["xyz"[axis]]] = stiffness * plant.initial_positions[j]
    housing = housing_coordinates(mbs, support.housing.exudyn)
    free = [
        *beam_free_coordinates(support),
        *(mbs.GetNodeODE2Index(support.gear_nodes[i]) + c for i in rigid for c in xyz),
        *housing,
    ]
    u = static_solution(k, f, free)
    gears = {}
    for i in rigid:
        base = mbs.GetNodeODE2Index(support.gear_nodes[i])
        gears[i] = u[base : base + 6]
    return beam_node_displacements(support, u), gears, u[housing]


def linearized_matrices(plant: GearboxPlant, mesh_stiffness_n_m=None):
    """(M, K, C) (n x n, SI) of the housed flexible gearbox at its undeflected initial state,
    meshes at their largest stiffness or at `mesh_stiffness_n_m` (N/m, one per mesh):
    models.flexible's on this builder."""
    return flexible_linearized_matrices(plant, mesh_stiffness_n_m, builder=build_housed_flexible_gearbox)


def stationary_matrices(plant: GearboxPlant, mesh_stiffness_n_m=None):
    """The housed flexible gearbox in the housing frame with its gyroscopic matrix
    (models.flexible.stationary_matrices on this builder)."""
    return flexible_stationary_matrices(plant, mesh_stiffness_n_m, builder=build_housed_flexible_gearbox)


def housed_flexible_outputs(model: FlexibleGearbox):
    """The run's ModelOutputs: the flexible variant's, plus the housing's signals, stage
    sensors, energy and the correction of every seat spring to body minus seat
    (models.rigid3d_housing.housing_outputs)."""
    states = model.stored_states()
    out = flexible_outputs(model, states)
    signals, stored, loss = housing_outputs(model, states)
    return dataclasses.replace(
        out,
        extra_stored_j=out.extra_stored_j + stored,
        extra_loss_w=out.extra_loss_w + loss,
        signals=signals,
        stage_sensors=model.housing.stage_sensors,
    )


build = build_housed_flexible_gearbox
outputs = housed_flexible_outputs
