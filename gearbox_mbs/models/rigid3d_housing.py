"""What every gearbox on the elastic housing shares (docs/model.md, "Housing"): the housing's
parts in a built model (HousingParts), its state sensors, the spring-dampers from bodies to
seats (the flexible variant's rigid gears at their centres and beam seats, the shaft bodies'
seats of models.rigid3d_shafts), the seat loads they put on the housing, and what the housing
adds to a run (accelerometer signals, energy, dissipation). The builders are
models.rigid3d_shafts(_housing) and models.flexible_housing.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from gearbox_mbs.exudyn_import import exu
from gearbox_mbs.housing.config import housing_spec
from gearbox_mbs.housing.frf import seat_force_name
from gearbox_mbs.housing.model import AXES, HousingSpec, accelerometer_matrix, reduced_housing
from gearbox_mbs.housing.reduction import ReducedHousing, mass_decoupled
from gearbox_mbs.models.housing_exudyn import (
    ExudynHousing,
    housing_accelerations,
    housing_dissipation_power,
    housing_energy,
)
from gearbox_mbs.models.rigid3d import (
    PLANT_AXIS_COORDINATE,
    Rigid3dGearbox,
    Rigid3dStates,
)
from gearbox_mbs.plant import bearing_springs
from gearbox_mbs.topology import SHAFT_NAMES

HOUSING_OUTPUTS = (
    ("q", exu.OutputVariableType.Coordinates),
    ("v", exu.OutputVariableType.Coordinates_t),
    ("a", exu.OutputVariableType.Coordinates_tt),
)


@functools.lru_cache(maxsize=4)
def _reduced(spec: HousingSpec) -> ReducedHousing:
    # The build and the step's linearization both need it; a sweep's cases share one spec.
    return mass_decoupled(reduced_housing(spec))


@dataclass(frozen=True)
class HousingParts:
    """The housing of a built gearbox: its spec and reduced model, the Exudyn items, the
    accelerometer signal names and matrix (s, n) (m/s^2 per unit reduced acceleration), the
    (stage 1, stage 2) sensors for spectra, the seat of each gear index whose bearing is at its
    centre, the state sensors {"q" | "v" | "a": [sensor per housing node]}, and (the flexible
    variant) the seat of each beam seat {shaft: (seat name per beam seat)}."""

    spec: HousingSpec
    reduced: ReducedHousing
    exudyn: ExudynHousing
    signal_names: tuple
    accelerometers: np.ndarray
    stage_sensors: tuple
    gear_seats: dict
    sensors: dict
    beam_seats: dict = dataclasses.field(default_factory=dict)


def housing_of(config):
    """(spec, reduced housing, accelerometer signal names, accelerometer matrix (s, n)) that the
    housed build of `config` uses: every shaft's seats in both walls under rigid3d (shaft
    bodies), the `[model] flexible_shafts` beams' under flexible (models.flexible_housing)."""
    shafts = tuple(config.model.flexible_shafts) if config.model.kind == "flexible" else SHAFT_NAMES
    spec = housing_spec(config.housing, config.stages, shafts)
    reduced = _reduced(spec)
    names, matrix = accelerometer_matrix(reduced, spec.accelerometers)
    return spec, reduced, tuple(names), matrix


def housing_states(model: Rigid3dGearbox):
    """(q, v, a) (n, c) of the housing's reduced coordinates from its state sensors; `a` is
    Exudyn's end-of-step accelerations, meaningful only when the solver computes them."""
    parts, mbs = model.housing, model.mbs
    return tuple(
        np.hstack([mbs.GetSensorStoredData(s)[:, 1:] for s in parts.sensors[var]]) for var, _ in HOUSING_OUTPUTS
    )


def gear_seat_springs(model: Rigid3dGearbox):
    """Each rigid gear's bearing spring on a housing seat: (plant coordinate j of the gear's
    axis, housing coordinate of the seat's axis, k N/m, c N s/m). A beam gear's bearings are at
    its beam's seats (`seat_springs`)."""
    parts = model.housing
    seat_coordinate = {name: 6 * k for k, name in enumerate(parts.reduced.seat_names)}
    for j, k, c in bearing_springs(model.plant):
        gear, axis = divmod(j, 4)  # plant.dof: x, y, z, theta per gear
        if gear in parts.gear_seats:
            yield j, seat_coordinate[parts.gear_seats[gear]] + PLANT_AXIS_COORDINATE["xyz"[axis]], k, c


def seat_springs(model: Rigid3dGearbox, states: Rigid3dStates):
    """Each spring-damper from a body to a housing seat: (housing coordinate of the seat's axis,
    k N/m, c N s/m, body displacement (n,) m, body velocity (n,) m/s) on the stored states'
    grid. The gears' bearings (at their centres), a flexible model's beam seats (their
    beam nodes' seat sensors) and a shaft-body model's seats (models.rigid3d_shafts)."""
    parts = model.housing
    seat_coordinate = {name: 6 * k for k, name in enumerate(parts.reduced.seat_names)}
    for j, seat, k, c in gear_seat_springs(model):
        yield seat, k, c, states.q[:, j], states.v[:, j]
    mbs = model.mbs
    for beam in getattr(model, "beams", ()):
        for name, seat, (s_q, s_v) in zip(parts.beam_seats[beam.name], beam.seats, beam.seat_sensors):
            q, v = mbs.GetSensorStoredData(s_q), mbs.GetSensorStoredData(s_v)
            for axis in "zxy":
                coordinate = PLANT_AXIS_COORDINATE[axis]  # the beam node's and the seat node's
                radial = axis != "z"
                k = seat.radial_stiffness_n_m if radial else seat.axial_stiffness_n_m
                c = seat.radial_damping_ns_m if radial else seat.axial_damping_ns_m
                yield seat_coordinate[name] + coordinate, k, c, q[:, 1 + coordinate], v[:, 1 + coordinate]
    for body in getattr(model, "shaft_bodies", ()):
        for name, seat, (q, v) in zip(parts.beam_seats[body.name], body.seats, body.seat_states(mbs)):
            for axis in "zxy":
                coordinate = PLANT_AXIS_COORDINATE[axis]  # Exudyn X, Y, Z: the seat point's and the seat node's
                radial = axis != "z"
                k = seat.radial_stiffness_n_m if radial else seat.axial_stiffness_n_m
                c = seat.radial_damping_ns_m if radial else seat.axial_damping_ns_m
                yield seat_coordinate[name] + coordinate, k, c, q[:, coordinate], v[:, coordinate]


def bearing_seat_loads(model: Rigid3dGearbox, states: Rigid3dStates, q, v):
    """(n, 6 s) forces (N) of the bearings on the seats: each bearing spring-damper on body
    minus seat, k (q_body - q_seat) + c (v_body - v_seat), at the seat coordinate of its axis
    (seat_springs); q, v (n, c) the housing's reduced coordinates and rates (housing_states)."""
    loads = np.zeros((len(states.t), model.housing.reduced.interface_coordinates))
    for seat, k, c, qb, vb in seat_springs(model, states):
        loads[:, seat] += k * (qb - q[:, seat]) + c * (vb - v[:, seat])
    return loads


def seat_force_signals(reduced: ReducedHousing, seat_loads):
    """{seat_force_name: (n,) N}: the force each seat receives from its bearings along housing
    x, y, z, from `seat_loads` (n, 6 s) (bearing_seat_loads). The bearings put no moment on
    the seats (their moment springs act on the ground), so these are the housing's whole
    input: the sources of its transfer paths (housing.frf)."""
    return {
        seat_force_name(seat, axis): seat_loads[:, 6 * k + a]
        for k, seat in enumerate(reduced.seat_names)
        for a, axis in enumerate(AXES)
    }


def housing_outputs(model: Rigid3dGearbox, states: Rigid3dStates):
    """What the housing adds to a run: (signals {name: (n,) m/s^2 or N}, stored energy (n,) J,
    dissipated power (n,) W).

    Signals: the accelerometers (m/s^2), then the seat forces (seat_force_signals, N). The
    accelerometers read the reduced accelerations M^-1 (f - K q - C v) at the stored
    states, f the bearings' loads (housing_accelerations), so they need no end-of-step
    evaluation of the solver. Stored: the housing's strain and kinetic energy, and the
    bearings' (and beam seats') spring energy measured on body minus seat instead of the body
    alone (what power_balance, or the flexible variant's seat terms, count for a spring to the
    ground); dissipated: the housing's modal damping and the same correction of the dampers."""
    parts = model.housing
    q, v, _ = housing_states(model)
    loads = bearing_seat_loads(model, states, q, v)
    a = housing_accelerations(parts.reduced, q, v, loads)
    signals = dict(zip(parts.signal_names, (a @ parts.accelerometers.T).T))
    signals.update(seat_force_signals(parts.reduced, loads))
    strain, kinetic = housing_energy(parts.reduced, q, v)
    stored = strain + kinetic
    loss = housing_dissipation_power(parts.reduced, v)
    for seat, k, c, qb, vb in seat_springs(model, states):
        qs, vs = q[:, seat], v[:, seat]
        stored += 0.5 * k * ((qb - qs) ** 2 - qb**2)
        loss += c * ((vb - vs) ** 2 - vb**2)
    return signals, stored, loss
