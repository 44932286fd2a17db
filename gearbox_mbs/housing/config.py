"""The `[housing]` section of the config: read, checked, and turned into a HousingSpec with the
gearbox layout's defaults (README, "[housing]"; docs/model.md, "Housing").

Without `[[housing.seat]]` the seats follow the gear layout: the input shaft (gear 1) at the
housing's mid-height, the intermediate shaft one stage-1 centre distance along stage 1's line of
centres, the output shaft one stage-2 centre distance from it along stage 2's; the bearing plane's
x, y map to the housing's y, z, and the layout is centred in the box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gearbox_mbs.errors import ConfigError
from gearbox_mbs.housing.gmsh_box import gmsh_available
from gearbox_mbs.housing.mesh import grid_lines, nearest_node, nodes_within
from gearbox_mbs.housing.mesh_convert import BOX_ELEMENTS
from gearbox_mbs.housing.mesh_file import ALLOWED_FILES, read_mesh_file
from gearbox_mbs.housing.model import (
    AXES,
    Accelerometer,
    HousingSpec,
    Seat,
    default_accelerometers,
    default_feet,
    default_seats,
    housing_mesh,
    largest_element_edge_m,
    seat_bore,
    signal_name,
)
from gearbox_mbs.topology import GEAR_NAMES, SHAFT_GEARS

# Ductile cast iron EN-GJS-400-15 (EN 1563, typical values): the usual housing material.
IRON_YOUNGS_MODULUS_GPA, IRON_POISSON_RATIO, IRON_DENSITY_KG_M3 = 169.0, 0.275, 7100.0
# Larger meshes take minutes to reduce and gigabytes to factorise: use a coarser element or an
# imported mesh made for the purpose.
MAX_NODES = 60000
# Nodes of the box per corner node of its hexahedral grid, by element: a 20-node hexahedron adds
# a node on each of the grid's 3 edges per corner, a 10-node tetrahedron on each of Kuhn's 7
# (3 along the axes, 3 face diagonals, 1 body diagonal); fewer at the box's surfaces, so an
# upper estimate (gmsh's unstructured C3D10 box of 30 mm edges: 10848 nodes against 13120).
_NODES_PER_CORNER = {"C3D8I": 1, "C3D4": 1, "C3D20": 4, "C3D10": 8}
# The box's meshers: (default element, allowed elements) of each.
MESHERS = {"grid": ("C3D8I", tuple(BOX_ELEMENTS)), "gmsh": ("C3D10", ("C3D10", "C3D4"))}
LENGTH_MM = (20.0, 20000.0)


@dataclass(frozen=True)
class HousingConfig:
    """The checked `[housing]` section, SI units; seats, feet and accelerometers None where the
    gearbox layout gives the defaults (housing_spec)."""

    enabled: bool
    outer_m: tuple
    wall_m: float
    element_size_m: float
    element: str
    mesher: str
    bore_radius_m: float
    mesh_file: str | None
    mesh_unit_m: float
    material: tuple
    max_modes: int | None
    cutoff_hz: float | None
    damping_ratio: float
    mounts: str
    mount_stiffness_n_m: float
    seat_radius_m: float
    seats: tuple | None
    feet: tuple | None
    foot_radius_m: float
    foot_inset_m: float
    accelerometers: tuple | None
    stage_sensors: tuple


def _point(t, key, outer_m):
    value = t.data.get(key)
    t.used.add(key)
    ok = isinstance(value, list) and len(value) == 3
    ok = ok and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
    if not ok:
        raise ConfigError(f"{t._key(key)} = {value!r}: allowed [x, y, z] in mm, three finite numbers")
    point = np.asarray(value, dtype=float) * 1e-3
    if np.any(point < -1e-12) or np.any(point > np.asarray(outer_m) + 1e-12):
        size = ", ".join(f"{v * 1e3:g}" for v in outer_m)
        raise ConfigError(f"{t._key(key)} = {value!r}: allowed inside the housing, [0, 0, 0] .. [{size}] mm")
    return tuple(point)


def _name(t, used_names):
    name = t.text("name", None)
    if name in used_names:
        raise ConfigError(f"{t._key('name')} = {name!r}: allowed a name not used before in the section")
    if not all(c.isalnum() or c == "_" for c in name):
        raise ConfigError(f"{t._key('name')} = {name!r}: allowed letters, digits and _ (it names result signals)")
    used_names.add(name)
    return name


def _places(tables, outer_m, default_radius_m, gears=False):
    """Seats (with `gears`: each names the gear whose bearing it holds, every gear once) or feet."""

    out, names = [], set()
    for t in tables:
        out.append(
            Seat(
                _name(t, names),
                _point(t, "position_mm", outer_m),
                t.number("radius_mm", default_radius_m * 1e3, low=1.0, high=2000.0) * 1e-3,
                t.choice("gear", None, GEAR_NAMES) if gears else None,
            )
        )
        t.finish()
    if gears and out:
        held = [s.gear for s in out]
        for gear in GEAR_NAMES:
            if held.count(gear) < 1:
                raise ConfigError(
                    f"[[housing.seat]] gear: {gear} is held by no seat; allowed each of "
                    f"{', '.join(GEAR_NAMES)} in at least one seat"
                )
    return tuple(out) if out else None


def check_seat_gears(config_housing: HousingConfig, beam_shafts=()):
    """ConfigError unless every gear off the beam shafts `beam_shafts` (the flexible variant's;
    its bearing is at its centre) is in exactly one `[[housing.seat]]`; a beam shaft's gear may
    be in several, its beam seats each taking the nearest along the shaft."""

    if config_housing.seats is None:
        return
    on_beams = {g for shaft in beam_shafts for g in SHAFT_GEARS[shaft]}
    held = [s.gear for s in config_housing.seats]
    for gear in GEAR_NAMES:
        if gear not in on_beams and held.count(gear) != 1:
            raise ConfigError(
                f"[[housing.seat]] gear: {gear} is held by {held.count(gear)} seats; allowed each gear in exactly "
                "one seat (a gear of a model.flexible_shafts beam under kind flexible: one or more)"
            )


def _axes(t):
    t.used.add("axes")
    value = t.data.get("axes", ["y", "z", "x"])
    if not (isinstance(value, list) and value and all(a in AXES for a in value) and len(set(value)) == len(value)):
        raise ConfigError(f'{t._key("axes")} = {value!r}: allowed a list of distinct axes out of "x", "y", "z"')
    return tuple(value)


def _node_estimate(outer_m, wall_m, element_size_m):
    counts = [len(grid_lines(a, wall_m, element_size_m)) for a in outer_m]
    inner = [max(c - 2 * math.ceil(wall_m / element_size_m - 1e-9) - 1, 0) for c in counts]
    return int(np.prod(counts) - np.prod(inner))


def _check_mesh_file(path, unit_m):
    """ConfigError unless the file `path` reads as a valid mesh (housing.mesh_file, check_mesh)
    of at most MAX_NODES nodes whose size, in `unit_m` m per file unit, is that of a housing
    (LENGTH_MM): a mesh written in m but read as mm is 1000 times too small."""
    try:
        mesh = read_mesh_file(path, unit_m)
    except ConfigError:
        raise  # the bounded reader's refusal names the key and file already
    except (OSError, ValueError) as error:
        raise ConfigError(f"housing.mesh_file = {path!r}: {error}; allowed {ALLOWED_FILES}") from None
    if len(mesh.nodes) > MAX_NODES:
        raise ConfigError(
            f"housing.mesh_file = {path!r}: {len(mesh.nodes)} nodes, allowed at most {MAX_NODES} (a coarser mesh)"
        )
    span_mm = float(np.ptp(mesh.nodes, axis=0).max()) * 1e3
    if not LENGTH_MM[0] <= span_mm <= LENGTH_MM[1]:
        raise ConfigError(
            f"housing.mesh_file_unit_mm = {unit_m * 1e3:g}: the mesh of {path!r} spans {span_mm:.4g} mm, allowed a "
            f"housing of {LENGTH_MM[0]:g}..{LENGTH_MM[1]:g} mm (is the file's unit right?)"
        )


def _tables(t, key):
    """`[[housing.KEY]]` tables; an empty list (`KEY = []`) is refused: it would silently mean
    the defaults, which leaving the key out says."""
    if key in t.data and t.data[key] == []:
        raise ConfigError(
            f"housing.{key} = []: allowed one or more [[housing.{key}]] tables, or no {key} key for the defaults"
        )
    return t.array_of_tables(key)


def parse_housing(t) -> HousingConfig:
    """The `[housing]` table `t` (config._Table) checked; ConfigError names the key and range."""
    outer = tuple(
        t.number(key, default, low=LENGTH_MM[0], high=LENGTH_MM[1]) * 1e-3
        for key, default in (("length_mm", 300.0), ("width_mm", 360.0), ("height_mm", 380.0))
    )
    wall = t.number("wall_thickness_mm", 15.0, low=0.0, low_open=True, high=0.5e3 * min(outer), high_open=True) * 1e-3
    element = t.number("element_size_mm", 30.0, low=1.0, high=2000.0) * 1e-3
    mesher = t.choice("mesher", "grid", MESHERS)
    if mesher == "gmsh" and not gmsh_available():
        raise ConfigError(
            'housing.mesher = "gmsh": the gmsh package does not import; allowed "grid", or gmsh installed '
            '(pip install "gearbox-mbs[mesh]")'
        )
    element_type = t.choice("element", *MESHERS[mesher])
    bore = t.number("bore_radius_mm", 0.0, low=0.0, high=2000.0) * 1e-3
    if bore > 0 and mesher != "gmsh":
        raise ConfigError(f'housing.bore_radius_mm = {bore * 1e3:g}: allowed 0 with mesher "grid" (gmsh cuts bores)')
    mesh_file = t.data.get("mesh_file")
    mesh_unit = t.number("mesh_file_unit_mm", 1.0, low=1e-6, high=1e4) * 1e-3
    if mesh_file is not None:
        mesh_file = t.text("mesh_file", None)
        for key in ("element", "mesher", "bore_radius_mm"):
            if key in t.data:
                raise ConfigError(
                    f"housing.{key} = {t.data[key]!r} with housing.mesh_file: allowed one of them (a mesh file "
                    "brings its own elements and geometry)"
                )
        _check_mesh_file(mesh_file, mesh_unit)
    else:
        t.used.add("mesh_file")
        nodes = _node_estimate(outer, wall, element) * _NODES_PER_CORNER[element_type]
        if nodes > MAX_NODES:
            raise ConfigError(
                f"housing.element_size_mm = {element * 1e3:g}: the box mesh of {element_type} would have about "
                f"{nodes} nodes, "
                f"allowed at most {MAX_NODES} (a larger element, or a mesh_file)"
            )
    enabled = t.boolean("enabled", False)
    mounts = t.choice("mounts", "fixed", ("fixed", "elastic"))
    seat_radius = t.number("seat_radius_mm", 40.0, low=1.0, high=2000.0) * 1e-3
    foot_radius = t.number("foot_radius_mm", 30.0, low=1.0, high=2000.0) * 1e-3
    accelerometers, names = [], set()
    for a in _tables(t, "accelerometer"):
        accelerometers.append(Accelerometer(_name(a, names), _point(a, "position_mm", outer), _axes(a)))
        a.finish()
    stage_sensors = []
    for key in ("stage1_sensor", "stage2_sensor"):
        t.used.add(key)
        stage_sensors.append(t.text(key, None) if key in t.data else None)
    config = HousingConfig(
        enabled=enabled,
        outer_m=outer,
        wall_m=wall,
        element_size_m=element,
        element=element_type,
        mesher=mesher,
        bore_radius_m=bore,
        mesh_file=mesh_file,
        mesh_unit_m=mesh_unit,
        material=(
            t.number("youngs_modulus_gpa", IRON_YOUNGS_MODULUS_GPA, low=1.0, high=1000.0) * 1e9,
            t.number("poisson_ratio", IRON_POISSON_RATIO, low=0.0, high=0.5, high_open=True),
            t.number("density_kg_m3", IRON_DENSITY_KG_M3, low=100.0, high=30000.0),
        ),
        # No count cap unless set; the cutoff's default (1.5 x the output band) needs [solver]:
        # gearbox_mbs.config fills it in.
        max_modes=t.optional("modes", low=0, high=2000, integer=True),
        cutoff_hz=t.optional("mode_cutoff_hz", low=0.0, low_open=True, high=1e6),
        damping_ratio=t.number("modal_damping_ratio", 0.02, low=0.0, high=1.0, high_open=True),
        mounts=mounts,
        mount_stiffness_n_m=t.number("mount_stiffness_n_m", 1e8, low=1e3, high=1e13),
        seat_radius_m=seat_radius,
        seats=_places(_tables(t, "seat"), outer, seat_radius, gears=True),
        feet=_places(_tables(t, "foot"), outer, foot_radius),
        foot_radius_m=foot_radius,
        foot_inset_m=t.number("foot_inset_mm", 40.0, low=0.0, high=0.5e3 * min(outer[:2])) * 1e-3,
        accelerometers=tuple(accelerometers) or None,
        stage_sensors=tuple(stage_sensors),
    )
    t.finish()
    return config


def shaft_centres_m(config_housing: HousingConfig, stages):
    """{shaft: (y, z) m} of the input, intermediate and output shafts in the housing, from the
    stages' centre distances and lines of centres (module docstring); ConfigError when a seat of
    radius seat_radius_mm would not fit inside the end walls."""
    a1, a2 = (s.geometry.center_distance_m for s in stages)
    p1, p2 = (s.line_of_centers_angle_rad for s in stages)
    planar = np.array([[0.0, 0.0], [a1 * math.cos(p1), a1 * math.sin(p1)]])
    planar = np.vstack([planar, planar[1] + [a2 * math.cos(p2), a2 * math.sin(p2)]])
    _, width, height = config_housing.outer_m
    centred = planar - 0.5 * (planar.min(axis=0) + planar.max(axis=0)) + [0.5 * width, 0.5 * height]
    margin = config_housing.wall_m + config_housing.seat_radius_m
    if np.any(centred < margin) or np.any(centred > np.array([width, height]) - margin):
        span = np.ptp(planar, axis=0) * 1e3 + 2e3 * margin
        raise ConfigError(
            f"housing.width_mm, housing.height_mm = {width * 1e3:g}, {height * 1e3:g}: the shafts' seats need at "
            f"least {span[0]:.0f} x {span[1]:.0f} mm (centre distances plus walls and seat radii)"
        )
    return dict(zip(("input", "intermediate", "output"), map(tuple, centred)))


# The shaft whose front seat carries each stage's default sensor: the shaft of the gear the
# gear-centre sensor sits on (plant topology: both on the intermediate shaft), radial vertical,
# near the stage-1 line of action (stage 1's line of centres is horizontal in the presets).
STAGE_SENSOR_SEATS = ("intermediate_front", "intermediate_rear")


def stage_sensors(config_housing: HousingConfig, spec: HousingSpec):
    """(stage-1, stage-2) housing signal read for spectra: `stageN_sensor` if given, else the
    z axis of the accelerometer of STAGE_SENSOR_SEATS, else the first accelerometer's first axis."""
    names = [signal_name(a.name, axis) for a in spec.accelerometers for axis in a.axes]
    out = []
    for given, seat in zip(config_housing.stage_sensors, STAGE_SENSOR_SEATS):
        default = signal_name(seat, "z")
        out.append(given if given is not None else default if default in names else names[0])
    return tuple(out)


def housing_spec(config_housing: HousingConfig, stages, beam_shafts=()) -> HousingSpec:
    """The HousingSpec of the section, its defaults filled in from the gear layout; the shafts
    named in `beam_shafts` (the flexible variant's beams) get a default seat in both end walls."""
    c = config_housing
    seats = c.seats
    if seats is None:
        seats = default_seats(shaft_centres_m(c, stages), c.outer_m[0], c.wall_m, c.seat_radius_m, beam_shafts)
    feet = c.feet if c.feet is not None else default_feet(c.outer_m, c.foot_inset_m, c.foot_radius_m)
    accelerometers = c.accelerometers if c.accelerometers is not None else default_accelerometers(seats, c.outer_m[0])
    signals = {signal_name(a.name, axis) for a in accelerometers for axis in a.axes}
    for key, value in zip(("stage1_sensor", "stage2_sensor"), c.stage_sensors):
        if value is not None and value not in signals:
            raise ConfigError(f"housing.{key} = {value!r}: allowed one of {', '.join(sorted(signals))}")
    spec = HousingSpec(
        c.outer_m,
        c.wall_m,
        c.element_size_m,
        c.material,
        seats,
        feet,
        accelerometers,
        mount_stiffness_n_m=c.mount_stiffness_n_m if c.mounts == "elastic" else None,
        max_modes=c.max_modes,
        cutoff_hz=HousingSpec.cutoff_hz if c.cutoff_hz is None else c.cutoff_hz,
        damping_ratio=c.damping_ratio,
        mesh_file=c.mesh_file,
        mesh_unit_m=c.mesh_unit_m,
        element=c.element,
        mesher=c.mesher,
        bore_radius_m=c.bore_radius_m,
    )
    _check_bores(c, spec)
    _check_on_mesh(c, spec)
    return spec


def _check_bores(c: HousingConfig, spec: HousingSpec):
    """ConfigError for a bore too wide for its seat's patch: the patch (a sphere of the seat's
    radius about its centre in mid-wall) must reach the bore's surface on both faces of the wall,
    which needs bore radius < sqrt(seat radius^2 - (wall / 2)^2)."""
    if c.bore_radius_m <= 0:
        return
    for seat in spec.seats:
        if seat_bore(spec, seat) is None:
            continue
        reach = math.sqrt(max(seat.radius_m**2 - (0.5 * c.wall_m) ** 2, 0.0))
        if c.bore_radius_m >= reach:
            raise ConfigError(
                f"housing.bore_radius_mm = {c.bore_radius_m * 1e3:g}: seat {seat.name}'s patch of radius "
                f"{seat.radius_m * 1e3:g} mm reaches the bore's surface on both wall faces only below "
                f"{reach * 1e3:.1f} mm; allowed a smaller bore or a larger seat radius"
            )


def _check_on_mesh(c: HousingConfig, spec: HousingSpec):
    """ConfigError for a seat or foot patch of fewer than 3 mesh nodes and an accelerometer
    farther from the mesh than the longest element edge (the mesh is cheap; the reduction is
    not, so this runs before anything is built)."""
    mesh = housing_mesh(spec)
    for kind, places, given in (("seat", spec.seats, c.seats), ("foot", spec.feet, c.feet)):
        for i, place in enumerate(places):
            count = len(nodes_within(mesh, place.point_m, place.radius_m))
            if count < 3:
                key = f"housing.{kind}[{i}].radius_mm" if given else f"housing.{kind}_radius_mm"
                raise ConfigError(
                    f"{key} = {place.radius_m * 1e3:g}: {kind} {place.name} holds {count} mesh nodes at "
                    f"element_size_mm = {c.element_size_m * 1e3:g}; allowed a radius that holds at least 3"
                )
    reach = largest_element_edge_m(mesh)
    for i, acc in enumerate(spec.accelerometers):
        _, distance = nearest_node(mesh, acc.point_m)
        if distance > reach:
            raise ConfigError(
                f"housing.accelerometer[{i}].position_mm: {acc.name} is {distance * 1e3:.1f} mm from the housing's "
                f"nearest node; allowed at most the longest element edge, {reach * 1e3:.1f} mm"
            )
