"""The housing as the gearbox uses it: its geometry and supports in SI units, the reduced
elastic body built from them, and the accelerometers on it (docs/model.md, "Housing").

Frame: x along the shafts (the rigid3d gearbox's global X), y horizontal, z vertical up, origin
at the housing's lower corner, m. Shafts pass through the two end walls x = 0 ("front") and
x = length ("rear"); each passage is a bearing seat.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gearbox_mbs.housing.mesh import HousingMesh, box_housing_mesh, longest_edges_m, nearest_node, nodes_within
from gearbox_mbs.housing.mesh_convert import as_element
from gearbox_mbs.housing.mesh_file import read_mesh_file
from gearbox_mbs.housing.reduction import ReducedHousing, RigidPatch, craig_bampton, linked_housing

AXES = ("x", "y", "z")


@dataclass(frozen=True)
class Seat:
    """A bearing seat (or a foot): `point_m` (3,) m the seat's centre (its reference point),
    `radius_m` m the radius of the patch of wall nodes tied to it (the bearing's outer ring,
    rigid); `gear` the gear (gear1 .. gear4) whose bearing sits in it (None for a foot)."""

    name: str
    point_m: tuple
    radius_m: float
    gear: str | None = None


@dataclass(frozen=True)
class Accelerometer:
    """An accelerometer at the mesh node nearest `point_m` (3,) m, along `axes` (of x, y, z)."""

    name: str
    point_m: tuple
    axes: tuple


@dataclass(frozen=True)
class HousingSpec:
    """Everything the housing is built from, SI units.

    outer_m (3,) m and wall_m m and element_size_m m describe the box, element its element
    type (housing.mesh_convert.BOX_ELEMENTS), mesher "grid" (box_housing_mesh) or "gmsh"
    (housing.gmsh_box, with bores of bore_radius_m m at the seats in the end walls when > 0),
    all unused with mesh_file, whose coordinates are in units of mesh_unit_m metres; material
    (E Pa, nu, rho kg/m^3); feet as Seats (patches on the floor); mount_stiffness_n_m None for fixed feet, else N/m per
    foot and direction; cutoff_hz (Hz) selects the fixed-interface modes, max_modes (None: no
    cap) caps their count; damping_ratio
    the modal damping of every mode."""

    outer_m: tuple
    wall_m: float
    element_size_m: float
    material: tuple
    seats: tuple
    feet: tuple
    accelerometers: tuple
    mount_stiffness_n_m: float | None = None
    max_modes: int | None = None
    cutoff_hz: float = 7500.0
    damping_ratio: float = 0.02
    mesh_file: str | None = None
    mesh_unit_m: float = 1e-3
    element: str = "C3D8I"
    mesher: str = "grid"
    bore_radius_m: float = 0.0


def housing_mesh(spec: HousingSpec) -> HousingMesh:
    """The mesh of `spec`: read from its mesh_file, or the box with grid planes through the
    seat and foot centres, in elements of spec.element."""
    if spec.mesh_file is not None:
        return read_mesh_file(spec.mesh_file, spec.mesh_unit_m)
    if spec.mesher == "gmsh":
        from gearbox_mbs.housing.gmsh_box import gmsh_box_mesh

        bores = [b for b in (seat_bore(spec, s) for s in spec.seats) if b is not None]
        return gmsh_box_mesh(spec.outer_m, spec.wall_m, spec.element_size_m, bores, quadratic=spec.element == "C3D10")
    points = np.array([s.point_m for s in (*spec.seats, *spec.feet)])
    through = tuple(tuple(points[:, k]) for k in range(3))
    return as_element(box_housing_mesh(spec.outer_m, spec.wall_m, spec.element_size_m, through), spec.element)


def seat_bore(spec: HousingSpec, seat: Seat):
    """(x, y, z, radius) m of the bore at `seat` when spec has bores and the seat lies in an
    end wall (x within a wall thickness of either end), else None."""
    x = seat.point_m[0]
    in_wall = x <= spec.wall_m or x >= spec.outer_m[0] - spec.wall_m
    return (*seat.point_m, spec.bore_radius_m) if spec.bore_radius_m > 0 and in_wall else None


def _patches(mesh, places):
    return [RigidPatch(p.name, nodes_within(mesh, p.point_m, p.radius_m), np.asarray(p.point_m, float)) for p in places]


def reduced_housing(spec: HousingSpec, mesh: HousingMesh | None = None) -> ReducedHousing:
    """The Craig-Bampton housing of `spec` (on `mesh`, default housing_mesh(spec)). ValueError
    names the seat or foot whose patch holds fewer than 3 nodes."""
    mesh = housing_mesh(spec) if mesh is None else mesh
    seats, feet = _patches(mesh, spec.seats), _patches(mesh, spec.feet)
    linked = linked_housing(mesh, spec.material, seats, feet, spec.mount_stiffness_n_m)
    return craig_bampton(linked, spec.max_modes, spec.cutoff_hz, spec.damping_ratio)


def largest_element_edge_m(mesh: HousingMesh) -> float:
    """The longest element edge (m): how far an accelerometer may sit from its node."""
    return float(longest_edges_m(mesh).max())


def signal_name(accelerometer: str, axis: str) -> str:
    """The result name of one accelerometer axis, m/s^2."""
    return f"housing_{accelerometer}_acc_{axis}_m_s2"


def accelerometer_matrix(reduced: ReducedHousing, accelerometers):
    """(names, A): A (s, n) maps the reduced coordinates' accelerations to the s accelerometer
    signals (m/s^2), one row per accelerometer axis, named by signal_name. ValueError names an
    accelerometer farther from every mesh node than the longest element edge."""
    mesh = reduced.linked.mesh
    reach = largest_element_edge_m(mesh)
    names, rows = [], []
    for acc in accelerometers:
        node, distance = nearest_node(mesh, acc.point_m)
        if distance > reach:
            raise ValueError(
                f"accelerometers: {acc.name} at {np.round(np.asarray(acc.point_m) * 1e3, 1).tolist()} mm is "
                f"{distance * 1e3:.1f} mm from the housing's nearest node (allowed {reach * 1e3:.1f} mm)"
            )
        shape = reduced.node_displacement_matrix(node)
        for axis in acc.axes:
            names.append(signal_name(acc.name, axis))
            rows.append(shape[AXES.index(axis)])
    return names, np.array(rows).reshape(len(rows), -1)


# Where each gear's bearing sits by default: its shaft's seat in the end wall next to its stage
# (stage 1 in front, stage 2 at the rear), so that each shaft is held in both walls where it
# carries gears on both stages.
GEAR_SEATS = {
    "gear1": ("input", "front"),
    "gear2": ("intermediate", "front"),
    "gear3": ("intermediate", "rear"),
    "gear4": ("output", "rear"),
}


def default_seats(shaft_centres_m, length_m, wall_m, radius_m, beam_shafts=()):
    """One seat per gear bearing (GEAR_SEATS), named `<shaft>_<front|rear>`, in the front
    (x = wall_m / 2) or rear (x = length_m - wall_m / 2) end wall at its shaft's centre;
    `shaft_centres_m` {shaft name: (y, z) m}; radius `radius_m` m. A shaft in `beam_shafts`
    (the flexible variant's beams, which bear on both end walls) has a seat in both walls, the
    one its gear's bearing lacks holding that gear too (input_rear, output_front)."""
    x = {"front": 0.5 * wall_m, "rear": length_m - 0.5 * wall_m}
    places = dict(((shaft, side), gear) for gear, (shaft, side) in GEAR_SEATS.items())
    for shaft in beam_shafts:
        gear = next(g for (s, _), g in places.items() if s == shaft)
        for side in x:
            places.setdefault((shaft, side), gear)
    return tuple(
        Seat(f"{shaft}_{side}", (x[side], *map(float, shaft_centres_m[shaft])), radius_m, gear)
        for (shaft, side), gear in places.items()
    )


def default_accelerometers(seats, length_m):
    """One accelerometer per seat on the outside of its end wall, on top of the bearing (1.5
    seat radii above the shaft), measuring radial horizontal (y), radial vertical (z) and
    axial (x), as a test rig mounts them; named after the seat."""
    out = []
    for seat in seats:
        x, y, z = seat.point_m
        outside = 0.0 if x < 0.5 * length_m else length_m
        out.append(Accelerometer(seat.name, (outside, y, z + 1.5 * seat.radius_m), ("y", "z", "x")))
    return tuple(out)


def default_feet(outer_m, inset_m, radius_m):
    """Four feet at the corners of the floor (z = 0), `inset_m` m in from each side, patches of
    `radius_m` m, named front_left, front_right, rear_left, rear_right."""
    length, width, _ = outer_m
    return tuple(
        Seat(f"{fx}_{fy}", (x, y, 0.0), radius_m)
        for fx, x in (("front", inset_m), ("rear", length - inset_m))
        for fy, y in (("left", inset_m), ("right", width - inset_m))
    )
