"""Configuration: TOML in, validated objects with SI units out.

Key names carry their units (`face_width_mm`); the objects built here hold SI values
(`face_width_m`). Every bad value raises ConfigError with one line naming the key and the
allowed range. Unknown keys are refused too, since a misspelt key would silently fall back to
its default. See README.md for the schema.
"""

from __future__ import annotations

import bisect
import copy
import math
import warnings
from dataclasses import dataclass, field, replace
from importlib import resources

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

import numpy as np
import tomli_w

from gearbox_mbs.beam_shaft import element_diameters, torsional_stiffness_nm_rad
from gearbox_mbs.bifurcation_config import BifurcationConfig, parse_bifurcation
from gearbox_mbs.errors import ConfigError
from gearbox_mbs.housing.config import check_seat_gears, housing_spec, parse_housing
from gearbox_mbs.input_files import read_text
from gearbox_mbs.topology import GEAR_NAMES, SHAFT_GEARS, SHAFT_NAMES
from gearbox_mbs.wear_run_config import WearRunConfig, parse_wear_run
from user_forces.face_load import LeadModification
from user_forces.fillet_foundation import GEAR_BODY_TREATMENTS, SAINSOT_H_FI_RANGE, sainsot_h_fi
from user_forces.friction import FitRangeWarning
from user_forces.geometry import GeometryError, StageGeometry, helical_stage_geometry
from user_forces.mesh_stiffness import tooth_outline
from user_forces.tooth_compliance import tooth_root_geometry
from user_forces.wear import SEED_FULL_SCALE_DEPTH_M, SEED_VARIANTS

DEFAULT_PRESET = "wind_turbine_rig"
BEAM_ELEMENTS = 16  # [[shaft]] elements: the preset's intermediate shaft (README, "Flexible shafts")
# [lubricant] is not among them: it also serves `gearbox-mbs mesh` rating one stage on its own.
DYNAMICS_SECTIONS = ("driver", "load", "shaft", "bearing", "wear", "solver")
# [model] kind: the multibody variant the dynamics commands build (docs/model.md, "Model kinds").
MODEL_KINDS = ("lumped", "rigid3d", "flexible")
SHAFT_MODELS = ("reduced", "beam")  # [model] shaft_model of the flexible variant
MESH_MISALIGNMENTS = ("none", "static")  # [model] mesh_misalignment
# Bound of lead crowning, end relief and a given mismatch (um): far beyond the helix deviations
# ISO 1328-1 allows even its coarse grades on gears of this size (tens of um); more is a unit slip.
MAX_LEAD_MODIFICATION_UM = 500.0
HOUSING_BAND_FACTOR = 1.5  # the housing's modes reach this multiple of the output band
DEFAULT_SAMPLE_RATE_HZ = 10000.0  # [solver] sample_rate_hz
# The rotor each end shaft couples to, and where on the shaft by default (README, "Flexible shafts").
SHAFT_ROTORS = {"input": "driver", "output": "load"}

# Bounds of physical magnitudes: wide enough for any real gearbox from a lab rig (gears of a few
# grams, shafts with flexible couplings) to a multi-MW wind turbine (ring gears of tons, MN m
# torques); values outside are typing errors, and they would drive the solver into nonsense
# (README, Configuration, gives the reasoning for each).
MASS_KG = (1e-3, 1e5)
INERTIA_KG_M2 = (1e-8, 1e6)
MAX_BACKLASH_MODULES = 0.3  # upper bound of [[stage]] backlash_um in normal modules
ROTOR_INERTIA_KG_M2 = (1e-6, 1e8)
TORQUE_NM = (1e-3, 1e7)
SHAFT_STIFFNESS_NM_RAD = (10.0, 1e11)
SHAFT_DAMPING_NMS_RAD = 1e7
BEARING_STIFFNESS_N_M = (1e4, 1e13)  # up to 1e4 x a mesh: a support made rigid on purpose
BEARING_DAMPING_NS_M = 1e8
# Tilt (rocking) stiffness and damping of a gear's bearings, the radial ranges times a bearing
# spacing of 1 mm to 10 m squared: a single spherical bearing to a widely spaced pair.
TILT_STIFFNESS_NM_RAD = (1e-2, 1e15)
TILT_DAMPING_NMS_RAD = 1e10
# Solver values shared with the command-line flags, so both refuse the same things.
MAX_DURATION_S = 1e4
MAX_TIME_STEP_S = 1e-2
SAMPLE_RATE_HZ = (100.0, 1e7)
# Fewer output samples make no spectrum (and validate compares at least 16); more than the
# maximum, settling included, need about 4 GB for the states, which are stored 4 times as fast.
MIN_OUTPUT_SAMPLES = 32
MAX_OUTPUT_SAMPLES = 2.5e6

# Defaults of the commands' flags (README, Command line), here so that no library function
# carries its own copy.
VALIDATE_SEVERITY = 0.05  # validate --severity: a mild worn case (the preset's wear.severity)
VALIDATE_DURATION_S = 0.5  # validate --duration (s after settling)
VALIDATE_TOLERANCE = 0.01  # validate --tolerance: allowed relative RMS deviation per sensor
SWEEP_SEVERITIES = (0.0, 0.04, 0.08, 0.12, 0.16, 0.2)  # sweep --severities when no --param is given
SWEEP_DURATION_S = 3.0  # sweep --duration (s after settling): resolves the 3.4 Hz input-shaft sidebands


# ----------------------------------------------------------------------------- reading helpers
class _Table:
    """A TOML table being read: tracks which keys were used so unknown ones can be refused."""

    def __init__(self, data, path):
        if not isinstance(data, dict):
            raise ConfigError(f"[{path}] = {_show(data)}: allowed a table")
        self.data, self.path, self.used = data, path, set()

    def _key(self, key):
        return f"{self.path}.{key}" if self.path else key

    def number(self, key, default=None, *, low=None, high=None, low_open=False, high_open=False, integer=False):
        self.used.add(key)
        value = self.data.get(key, default)
        if value is None and default is None and key not in self.data:
            name = self._key(key)
            raise ConfigError(f"{name} is missing: allowed {range_text(low, high, low_open, high_open, integer)}")
        return (
            None
            if value is None
            else check_number(
                self._key(key), value, low=low, high=high, low_open=low_open, high_open=high_open, integer=integer
            )
        )

    def numbers(self, key, default, *, count, low=None, high=None, low_open=False, high_open=False, unit=""):
        """A list of `count` numbers (count: an int, or a (least, most) pair), each in the
        range; `default` when the key is absent."""
        self.used.add(key)
        if key not in self.data:
            return default
        value = self.data[key]
        least, most = (count, count) if isinstance(count, int) else count
        how_many = f"{least}" if least == most else f"{least} to {most}"
        kind = range_text(low, high, low_open, high_open, False)
        if most == 1:
            kind = kind.replace("values", "value", 1)
        allowed = f"allowed a list of {how_many} {kind}{unit}"
        if not isinstance(value, list) or not least <= len(value) <= most:
            raise ConfigError(f"{self._key(key)} = {_show(value)}: {allowed}")
        for i, v in enumerate(value):
            try:
                check_number(f"{self._key(key)}[{i}]", v, low=low, high=high, low_open=low_open, high_open=high_open)
            except ConfigError as e:
                raise ConfigError(f"{self._key(key)} = {_show(value)}: {allowed}") from e
        return tuple(float(v) for v in value)

    def names(self, key, default, *, count, options):
        """A list of `count` strings, each one of `options`; `default` when the key is absent."""
        self.used.add(key)
        if key not in self.data:
            return default
        value = self.data[key]
        least, most = (count, count) if isinstance(count, int) else count
        how_many = f"{least}" if least == most else f"{least} to {most}"
        allowed = f"allowed a list of {how_many} names, each one of {', '.join(options)}"
        if not isinstance(value, list) or not least <= len(value) <= most or any(v not in options for v in value):
            raise ConfigError(f"{self._key(key)} = {_show(value)}: {allowed}")
        return tuple(value)

    def optional(self, key, **kw):
        if key not in self.data:
            self.used.add(key)
            return None
        return self.number(key, **kw)

    def choice(self, key, default, options):
        self.used.add(key)
        value = self.data.get(key, default)
        allowed = f"allowed one of {', '.join(map(str, options))}"
        if value is None:
            raise ConfigError(f"{self._key(key)} is missing: {allowed}")
        if not isinstance(value, str) or value not in options:
            raise ConfigError(f"{self._key(key)} = {_show(value)}: {allowed}")
        return value

    def boolean(self, key, default):
        self.used.add(key)
        value = self.data.get(key, default)
        if not isinstance(value, bool):
            raise ConfigError(f"{self._key(key)} = {_show(value)}: allowed true or false")
        return value

    def text(self, key, default):
        self.used.add(key)
        value = self.data.get(key, default)
        if not isinstance(value, str) or not value.strip():
            raise ConfigError(f"{self._key(key)} = {_show(value)}: allowed a non-empty string")
        return value

    def table(self, key, required=False):
        self.used.add(key)
        if key not in self.data:
            if required:
                raise ConfigError(f"[{self._key(key)}] is missing")
            return _Table({}, self._key(key))
        return _Table(self.data[key], self._key(key))

    def array_of_tables(self, key):
        self.used.add(key)
        value = self.data.get(key, [])
        if not isinstance(value, list):
            raise ConfigError(f"[[{self._key(key)}]] = {_show(value)}: allowed an array of tables")
        return [_Table(v, f"{self._key(key)}[{i}]") for i, v in enumerate(value)]

    def finish(self):
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            known = ", ".join(sorted(self.used))
            known = known if len(known) <= 160 else known[:157] + "..."
            raise ConfigError(f"{self._key(unknown[0])}: unknown key, allowed {known} (README, Configuration)")


def check_number(name, value, *, low=None, high=None, low_open=False, high_open=False, integer=False):
    """`value` as float (int when `integer`) if it is a finite number in the range, else
    ConfigError naming `name` (a config key or a flag) and the allowed range. Booleans and
    strings are refused; the range is checked before any conversion, so nan and inf never
    reach int()."""
    allowed = range_text(low, high, low_open, high_open, integer)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{name} = {_show(value)} is not a {'whole ' if integer else ''}number: allowed {allowed}")
    try:
        finite = math.isfinite(value)
    except OverflowError:  # an int beyond any float: no range of this program holds it
        finite = False
    if (
        not finite
        or (low is not None and (value <= low if low_open else value < low))
        or (high is not None and (value >= high if high_open else value > high))
    ):
        raise ConfigError(f"{name} = {_show(value)}: allowed {allowed}")
    if integer and value != math.floor(value):
        raise ConfigError(f"{name} = {_show(value)} is not a whole number: allowed {allowed}")
    return int(value) if integer else float(value)


def _show(value, width=60):
    """repr of a bad value, cut so that the error stays on one line of a terminal."""
    text = repr(value)
    return text if len(text) <= width else text[: width - 3] + "..."


def range_text(low, high, low_open, high_open, integer):
    kind = "whole numbers" if integer else "values"
    if low is not None and high is not None:
        return f"{kind} in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
    if low is not None:
        return f"{kind} {'>' if low_open else '>='} {low:g}"
    if high is not None:
        return f"{kind} {'<' if high_open else '<='} {high:g}"
    return kind


# ----------------------------------------------------------------------------- config objects
@dataclass(frozen=True)
class Material:
    youngs_modulus_pa: float
    poisson_ratio: float
    density_kg_m3: float


@dataclass(frozen=True)
class GearConfig:
    teeth: int
    profile_shift: float
    bore_diameter_m: float
    tip_diameter_m: float | None
    web_thickness_ratio: float | None
    rim_thickness_ratio: float | None
    mass_kg: float | None
    inertia_kg_m2: float | None
    # Lead micro-geometry (user_forces.face_load.LeadModification): zero leaves the mesh as it was.
    lead: LeadModification = LeadModification()


@dataclass(frozen=True)
class StageConfig:
    name: str
    normal_module_m: float
    normal_pressure_angle_rad: float
    helix_angle_rad: float
    face_width_m: float
    center_distance_m: float | None
    slices: int
    mesh_damping_ratio: float
    line_of_centers_angle_rad: float
    normal_backlash_m: float | None  # None: the default of mesh_setup.stage_backlash_m
    driver: GearConfig
    driven: GearConfig
    addendum_coefficient: float
    dedendum_coefficient: float
    root_radius_coefficient: float
    gear_body: str = "local"  # user_forces.fillet_foundation.GEAR_BODY_TREATMENTS
    # f_beta (m): the user's relative misalignment in the plane of action across the face
    # (user_forces.face_load.lead_separation_m), added to what [model] mesh_misalignment derives.
    mesh_misalignment_m: float = 0.0
    geometry: StageGeometry = field(repr=False, compare=False, default=None)


@dataclass(frozen=True)
class DriverConfig:
    """Induction machine with a Kloss torque-speed curve."""

    synchronous_speed_rad_s: float
    breakdown_torque_nm: float
    breakdown_slip: float
    rotor_inertia_kg_m2: float


@dataclass(frozen=True)
class LoadConfig:
    """Generator torque: constant, or proportional to speed through the reference speed."""

    model: str
    torque_nm: float
    reference_speed_rad_s: float
    rotor_inertia_kg_m2: float


@dataclass(frozen=True)
class ShaftConfig:
    """A [[shaft]]. The torsional spring of the lumped and rigid3d models; for a flexible shaft
    the beam geometry (docs/model.md, "The flexible variant"), SI units: gear centres and
    bearing seats along the shaft (s = 0 .. length_m), which [[bearing]] each seat takes its
    stiffness from, the element count, optional diameter steps (section i runs up to
    step_positions_m[i]) and, for the input and output shafts, where the rotor couples."""

    name: str
    torsional_stiffness_nm_rad: float
    torsional_damping_nms_rad: float
    diameter_m: float | None = None
    length_m: float | None = None
    gear_positions_m: tuple | None = None
    bearing_positions_m: tuple | None = None
    seat_bearings: tuple | None = None
    elements: int = BEAM_ELEMENTS
    step_positions_m: tuple = ()
    section_diameters_m: tuple | None = None
    coupling_position_m: float | None = None

    @property
    def coupling_m(self) -> float | None:
        """Where the rotor couples to the beam (m along the shaft): the input shaft's driver at
        s = 0 and the output shaft's load at s = length unless coupling_position_mm says; None
        for the intermediate shaft or a shaft without a length."""
        if self.name not in SHAFT_ROTORS or self.length_m is None:
            return None
        if self.coupling_position_m is not None:
            return self.coupling_position_m
        return 0.0 if self.name == "input" else self.length_m


@dataclass(frozen=True)
class BearingConfig:
    gear: str
    radial_stiffness_n_m: float
    axial_stiffness_n_m: float
    radial_damping_ns_m: float
    axial_damping_ns_m: float
    tilt_stiffness_nm_rad: float | None = None  # None: from the bearing spacing (plant.bearing_tilt)
    tilt_damping_nms_rad: float | None = None


@dataclass(frozen=True)
class ModelConfig:
    """[model]: which multibody variant the dynamics commands build (MODEL_KINDS) and, for the
    flexible one, which shafts are beams (SHAFT_NAMES, each at most once)."""

    kind: str = "lumped"
    flexible_shafts: tuple = ("intermediate",)
    # How the flexible variant models a flexible shaft: "reduced" (Craig-Bampton, the default)
    # or "beam" (every beam element); and the reduced shaft's fixed-interface modes kept up to
    # this multiple of the output band (half [solver] sample_rate_hz).
    shaft_model: str = "reduced"
    shaft_mode_cutoff: float = 3.0
    # "static": the static deflection sets each mesh's misalignment across the face (the 3D
    # kinds' own; for lumped, every shaft as a beam: models.face_alignment); "none": only the
    # stages' mesh_misalignment_um.
    mesh_misalignment: str = "none"


#: friction_model choices of [lubricant] (user_forces.mesh_tables.FrictionSpec).
FRICTION_MODELS = ("mixed", "xu", "iso14179", "constant", "none")
#: oil_type choices and the ISO/TR 14179-2 lubricant factor X_L each implies by default.
OIL_TYPES = {"mineral": 1.0, "pao": 0.8, "pag": 0.7}


@dataclass(frozen=True)
class LubricantConfig:
    """[lubricant], SI: the friction law and the oil (README, "[lubricant]")."""

    friction_model: str
    friction_coefficient: float
    roughness_m: float
    oil_type: str = "mineral"
    viscosity_40c_mm2_s: float = 100.0
    viscosity_100c_mm2_s: float = 11.1
    oil_temperature_c: float = 75.0
    density_15c_kg_m3: float = 880.0
    thermal_conductivity_w_mk: float = 0.13
    pressure_viscosity_1_pa: float = 20e-9
    eyring_stress_pa: float = 5e6
    limiting_shear_coefficient: float = 0.075
    lubricant_factor: float = 1.0
    scuffing_temperature_c: float = 150.0
    boundary_friction_coefficient: float = 0.1
    roughness_growth: float = 0.1
    friction_follows_load: bool = True


@dataclass(frozen=True)
class WearConfig:
    model: str
    severity: float
    stage: int
    worn_gear: str
    max_wear_angle_rad: float
    seed: int
    seed_variant: str
    seed_full_scale_depth_m: float
    archard_full_scale_depth_m: float
    archard_wear_coefficient_m2_n: float
    gamma_cov: float
    gamma_time_exponent: float


@dataclass(frozen=True)
class SolverConfig:
    duration_s: float
    settle_time_s: float
    time_step_s: float | None
    sample_rate_hz: float
    points_per_mesh_period: int
    step_safety_factor: float
    accuracy_h_omega: float


OPERATING_MODES = ("constant", "speed_ramp", "torque_ramp", "wind")
# The rotor-torque map of the wind mode: aerodynamic torque ~ U^2 at a fixed pitch, so a small
# gust u' raises it by 2 u'/U (docs/model.md, "Operating envelope").
WIND_TORQUE_GAIN = 2.0
# IEC 61400-1 Ed. 4 (2019), Table 1: the reference turbulence intensity I_ref of each turbulence
# category; the normal turbulence model gives sigma_1 = I_ref (0.75 V_hub + 5.6 m/s).
TURBULENCE_CLASSES = {"A+": 0.18, "A": 0.16, "B": 0.14, "C": 0.12}
ROTOR_TORQUE_MODELS = ("linear", "cq_curve")


def normal_turbulence_sigma_m_s(turbulence_class: str, mean_wind_speed_m_s: float) -> float:
    """sigma_1 (m/s) of IEC 61400-1's normal turbulence model: I_ref (0.75 V + 5.6)."""
    return TURBULENCE_CLASSES[turbulence_class] * (0.75 * mean_wind_speed_m_s + 5.6)


@dataclass(frozen=True)
class OperatingConfig:
    """How the input is driven over the record (docs/model.md, "Operating envelope").

    `mode`: "constant" (the induction machine at [driver]'s synchronous speed), "speed_ramp"
    (the machine on a frequency converter whose synchronous speed ramps from start to end),
    "torque_ramp" (a prescribed input torque ramping from start to end, the machine removed),
    "wind" (a prescribed wind-rotor torque from `wind_csv` or a Kaimal turbulence series).
    Ramps run over `ramp_time_s` from the end of settling. SI units."""

    mode: str = "constant"
    start_speed_rad_s: float | None = None
    end_speed_rad_s: float | None = None
    ramp_time_s: float = 1.0
    start_torque_nm: float | None = None
    end_torque_nm: float | None = None
    wind_csv: str | None = None
    mean_wind_speed_m_s: float = 10.0
    turbulence_intensity: float = 0.16 * 13.1 / 10.0  # class A's NTM at 10 m/s
    turbulence_class: str | None = "A"  # None: turbulence_intensity given instead
    length_scale_m: float = 340.2
    mean_torque_nm: float | None = None
    torque_gain: float = WIND_TORQUE_GAIN
    wind_seed: int = 1
    wind_cutoff_hz: float = 10.0
    # "linear": T_mean (1 + torque_gain u'/U), no speed dependence; "cq_curve": the rotor's
    # aerodynamic torque from its Cq(lambda) curve (input_drive.AeroRotorDrive), which damps.
    rotor_torque_model: str = "linear"
    tip_speed_ratio: float = 8.1
    three_p_fraction: float = 0.0


@dataclass(frozen=True)
class GearboxConfig:
    material: Material
    stages: tuple
    driver: DriverConfig | None = None
    load: LoadConfig | None = None
    shafts: tuple = ()
    bearings: tuple = ()
    lubricant: LubricantConfig | None = None
    wear: WearConfig | None = None
    solver: SolverConfig | None = None
    operating: OperatingConfig = field(default_factory=OperatingConfig)
    model: ModelConfig = ModelConfig()
    bifurcation: BifurcationConfig | None = None
    housing: object = None  # housing.config.HousingConfig; None without a [housing] section
    wear_run: WearRunConfig | None = None  # None without a [wear_run] section
    source: dict = field(repr=False, compare=False, default_factory=dict)

    def stage(self, number):
        """Stage by 1-based number; ConfigError when absent."""
        if not 1 <= number <= len(self.stages):
            raise ConfigError(f"--stage {number}: allowed 1..{len(self.stages)}")
        return self.stages[number - 1]

    def shaft(self, name):
        return next(s for s in self.shafts if s.name == name)

    def bearing(self, gear):
        return next(b for b in self.bearings if b.gear == gear)

    @property
    def is_gearbox(self):
        return self.driver is not None and len(self.stages) == 2


# ----------------------------------------------------------------------------- parsing
def _beam_keys(t: _Table, shaft: ShaftConfig) -> ShaftConfig:
    """`shaft` with the beam geometry keys of its [[shaft]] table `t` (read for every shaft, so
    a config can switch [model] kind; used by the flexible variant). Positions lie on the
    shaft, within length_mm when it is given (a beam needs it: _check_beam_shaft)."""
    gears = SHAFT_GEARS[shaft.name]
    length_mm = None if shaft.length_m is None else shaft.length_m * 1e3
    on_shaft = {"low": 0.0, "high": length_mm if length_mm is not None else 20000.0, "unit": " mm on the shaft"}
    gear_positions = t.numbers("gear_positions_mm", None, count=len(gears), **on_shaft)
    seats = t.numbers("bearing_positions_mm", None, count=(2, 4), **on_shaft)
    n_seats = 2 if seats is None else len(seats)
    seat_bearings = t.names("seat_bearings", None, count=n_seats, options=gears)
    steps = t.numbers(
        "step_positions_mm",
        (),
        count=(0, 20),
        low=0.0,
        high=on_shaft["high"],
        low_open=True,
        high_open=True,
        unit=" mm, strictly inside the shaft, ascending",
    )
    if any(b <= a for a, b in zip(steps, steps[1:])):
        raise ConfigError(f"{t.path}.step_positions_mm = {list(steps)}: allowed strictly ascending positions")
    diameters = t.numbers(
        "section_diameters_mm",
        None,
        count=len(steps) + 1,
        low=0.0,
        low_open=True,
        high=2000.0,
        unit=" mm, one per section (one more than step_positions_mm)",
    )
    if steps and diameters is None:
        raise ConfigError(
            f"{t.path}.section_diameters_mm is missing: step_positions_mm gives {len(steps)} steps, "
            f"allowed a list of {len(steps) + 1} diameters in (0, 2000] mm"
        )
    coupling = None
    if shaft.name in SHAFT_ROTORS:
        coupling = t.optional("coupling_position_mm", low=0.0, high=on_shaft["high"])
    elements = t.number("elements", BEAM_ELEMENTS, low=1, high=1000, integer=True)
    t.finish()
    return replace(
        shaft,
        gear_positions_m=_mm_all(gear_positions),
        bearing_positions_m=_mm_all(seats),
        seat_bearings=seat_bearings,
        elements=elements,
        step_positions_m=_mm_all(steps),
        section_diameters_m=_mm_all(diameters),
        coupling_position_m=_mm(coupling),
    )


def _check_beam_shaft(path: str, shaft: ShaftConfig, material: Material):
    """ConfigError unless the [[shaft]] at `path` describes a beam: diameter, length, one
    position per gear (all different), a rotor coupling apart from the gear, and at least one
    element per segment between its gears, bearing seats, diameter steps and coupling."""
    gears = SHAFT_GEARS[shaft.name]
    if shaft.length_m is None:
        raise ConfigError(
            f"{path}.diameter_mm and length_mm are missing: a flexible shaft ([model] kind = 'flexible') "
            "needs both (> 0)"
        )
    if shaft.gear_positions_m is None:
        raise ConfigError(
            f"{path}.gear_positions_mm is missing: a flexible shaft needs a list of {len(gears)} positions "
            f"in [0, {shaft.length_m * 1e3:g}] mm ({', '.join(gears)})"
        )
    if len(set(shaft.gear_positions_m)) != len(gears):
        raise ConfigError(f"{path}.gear_positions_mm: allowed different positions, one gear per beam node")
    seats = shaft.bearing_positions_m or (0.0, shaft.length_m)
    coupling = () if shaft.coupling_m is None else (shaft.coupling_m,)
    if coupling and coupling[0] in shaft.gear_positions_m:
        raise ConfigError(
            f"{path}.coupling_position_mm = {coupling[0] * 1e3:g}: allowed a position apart from the gear's "
            "(the rotor couples to the beam, which carries the torque to the gear)"
        )
    points = {0.0, shaft.length_m, *seats, *shaft.gear_positions_m, *shaft.step_positions_m, *coupling}
    if shaft.elements < len(points) - 1:
        raise ConfigError(
            f"{path}.elements = {shaft.elements}: allowed at least {len(points) - 1}, one per segment between "
            "the shaft's ends, gears, bearing seats, diameter steps and rotor coupling"
        )
    if coupling:
        # The [[shaft]]'s torsional stiffness is rotor to gear: the beam's part in series with
        # the coupling's, so the beam between them must be the stiffer.
        x = np.array(sorted(points))
        d = element_diameters(x, shaft.step_positions_m, shaft.section_diameters_m or (shaft.diameter_m,))
        g = material.youngs_modulus_pa / (2.0 * (1.0 + material.poisson_ratio))
        ends = sorted((coupling[0], shaft.gear_positions_m[0]))
        k_beam = torsional_stiffness_nm_rad(x, d, g, *ends)
        if k_beam <= shaft.torsional_stiffness_nm_rad:
            raise ConfigError(
                f"{path}.torsional_stiffness_nm_rad = {shaft.torsional_stiffness_nm_rad:g}: allowed below "
                f"{k_beam:.4g}, the beam's own G J / l from the coupling to the gear (the rest is the coupling)"
            )


def _mm_all(values):
    return None if values is None else tuple(v * 1e-3 for v in values)


def _gear(t: _Table):
    g = GearConfig(
        teeth=t.number("teeth", low=5, high=1000, integer=True),
        profile_shift=t.number("profile_shift", 0.0, low=-1.0, high=1.5),
        bore_diameter_m=t.number("bore_diameter_mm", low=0, low_open=True) * 1e-3,
        tip_diameter_m=_mm(t.optional("tip_diameter_mm", low=0, low_open=True)),
        web_thickness_ratio=t.optional("web_thickness_ratio", low=0.2, high=1.2),
        rim_thickness_ratio=t.optional("rim_thickness_ratio", low=0.0, low_open=True, high=20.0),
        mass_kg=t.optional("mass_kg", low=MASS_KG[0], high=MASS_KG[1]),
        inertia_kg_m2=t.optional("inertia_kg_m2", low=INERTIA_KG_M2[0], high=INERTIA_KG_M2[1]),
        lead=LeadModification(
            crowning_m=t.number("lead_crowning_um", 0.0, low=0.0, high=MAX_LEAD_MODIFICATION_UM) * 1e-6,
            end_relief_m=t.number("end_relief_um", 0.0, low=0.0, high=MAX_LEAD_MODIFICATION_UM) * 1e-6,
            end_relief_length_m=t.number("end_relief_length_mm", 0.0, low=0.0) * 1e-3,
        ),
    )
    if (g.lead.end_relief_m > 0.0) != (g.lead.end_relief_length_m > 0.0):
        raise ConfigError(
            f"{t.path}.end_relief_um = {g.lead.end_relief_m * 1e6:g} with end_relief_length_mm = "
            f"{g.lead.end_relief_length_m * 1e3:g}: allowed both > 0 (a relief) or both 0 (none)"
        )
    t.finish()
    return g


def _mm(v):
    return None if v is None else v * 1e-3


def _um(v):
    return None if v is None else v * 1e-6


def _stage(t: _Table, index):
    rack = t.table("rack")
    driver, driven = _gear(t.table("driver", required=True)), _gear(t.table("driven", required=True))
    module_mm = t.number("normal_module_mm", low=0.2, high=50.0)
    st = StageConfig(
        name=t.text("name", f"stage{index + 1}"),
        normal_module_m=module_mm * 1e-3,
        normal_pressure_angle_rad=math.radians(t.number("normal_pressure_angle_deg", 20.0, low=10.0, high=35.0)),
        helix_angle_rad=math.radians(t.number("helix_angle_deg", low=0.0, high=45.0, high_open=True)),
        face_width_m=t.number("face_width_mm", low=0, low_open=True, high=2000.0) * 1e-3,
        center_distance_m=_mm(t.optional("center_distance_mm", low=0, low_open=True)),
        slices=t.number("slices", 20, low=1, high=400, integer=True),
        mesh_damping_ratio=t.number("mesh_damping_ratio", 0.05, low=0.0, high=1.0),
        line_of_centers_angle_rad=math.radians(t.number("line_of_centers_angle_deg", 0.0, low=-360.0, high=360.0)),
        gear_body=t.choice("gear_body", "local", GEAR_BODY_TREATMENTS),
        mesh_misalignment_m=t.number(
            "mesh_misalignment_um", 0.0, low=-MAX_LEAD_MODIFICATION_UM, high=MAX_LEAD_MODIFICATION_UM
        )
        * 1e-6,
        # At most 0.3 m_n: about 4 times the ISO/TR 10064-2 minimum of small gears, and teeth
        # thinned by more than that lose a tenth of their thickness.
        normal_backlash_m=_um(
            t.optional("backlash_um", low=0.0, low_open=True, high=MAX_BACKLASH_MODULES * module_mm * 1e3)
        ),
        driver=driver,
        driven=driven,
        addendum_coefficient=rack.number("addendum_coefficient", 1.0, low=0.5, high=1.5),
        dedendum_coefficient=rack.number("dedendum_coefficient", 1.25, low=0.8, high=1.8),
        root_radius_coefficient=rack.number("root_radius_coefficient", 0.38, low=0.0, low_open=True, high=0.6),
    )
    rack.finish()
    t.finish()
    for name, gear in (("driver", st.driver), ("driven", st.driven)):
        if gear.lead.end_relief_length_m > 0.5 * st.face_width_m:
            raise ConfigError(
                f"{t.path}.{name}.end_relief_length_mm = {gear.lead.end_relief_length_m * 1e3:g}: allowed "
                f"values in [0, {st.face_width_m * 500:g}] (half the face width)"
            )
    try:
        geom = helical_stage_geometry(
            teeth_1=st.driver.teeth,
            teeth_2=st.driven.teeth,
            normal_module_m=st.normal_module_m,
            normal_pressure_angle_rad=st.normal_pressure_angle_rad,
            helix_angle_rad=st.helix_angle_rad,
            face_width_m=st.face_width_m,
            profile_shift_1=st.driver.profile_shift,
            profile_shift_2=st.driven.profile_shift,
            center_distance_m=st.center_distance_m,
            tip_radius_1_m=None if st.driver.tip_diameter_m is None else st.driver.tip_diameter_m / 2,
            tip_radius_2_m=None if st.driven.tip_diameter_m is None else st.driven.tip_diameter_m / 2,
            bore_radius_1_m=st.driver.bore_diameter_m / 2,
            bore_radius_2_m=st.driven.bore_diameter_m / 2,
            addendum_coefficient=st.addendum_coefficient,
            dedendum_coefficient=st.dedendum_coefficient,
            root_radius_coefficient=st.root_radius_coefficient,
        )
    except GeometryError as e:
        raise ConfigError(f"{t.path}.{e.field}: {e.reason}") from None
    _check_contact_above_form_circles(geom, t.path)
    if st.gear_body == "sainsot":
        for name, gear in (("driver", geom.gear1), ("driven", geom.gear2)):
            h_fi, clipped = sainsot_h_fi(gear.root_radius_m, gear.bore_radius_m)
            message = (
                f"{t.path}.{name}: h_fi = r_f / r_int = {gear.root_radius_m / gear.bore_radius_m:.3g} is outside "
                f"Sainsot's fitted range {SAINSOT_H_FI_RANGE[0]:g}..{SAINSOT_H_FI_RANGE[1]:g}: gear_body = 'sainsot' "
                f"uses {h_fi:g}"
            )
            if clipped and message not in _H_FI_WARNED:
                _H_FI_WARNED.add(message)
                # One line after a successful run (gearbox_mbs.commands.main prints held warnings).
                warnings.warn_explicit(message, FitRangeWarning, "sainsot-h-fi", 0)
    return replace(st, geometry=geom)


_H_FI_WARNED: set = set()  # one warning per gear and process, as the Xu law's


def _check_bores_on_shafts(stages, shafts):
    """ConfigError unless every gear's bore is at least the diameter of its shaft at its seat
    (the section diameter there for a stepped shaft): a smaller bore cannot sit on the shaft."""
    gear_of = {
        "gear1": ("stage[0].driver", stages[0].driver),
        "gear2": ("stage[0].driven", stages[0].driven),
        "gear3": ("stage[1].driver", stages[1].driver),
        "gear4": ("stage[1].driven", stages[1].driven),
    }
    for shaft in shafts:
        for k, name in enumerate(SHAFT_GEARS[shaft.name]):
            seat = shaft.diameter_m
            if shaft.section_diameters_m is not None and shaft.gear_positions_m is not None:
                seat = shaft.section_diameters_m[bisect.bisect_right(shaft.step_positions_m, shaft.gear_positions_m[k])]
            path, gear = gear_of[name]
            if seat is not None and gear.bore_diameter_m < seat * (1.0 - 1e-9):
                raise ConfigError(
                    f"{path}.bore_diameter_mm = {gear.bore_diameter_m * 1e3:g}: smaller than the {shaft.name} "
                    f"shaft it sits on ({seat * 1e3:g} mm at {name}): allowed >= {seat * 1e3:g} mm"
                )


def _check_contact_above_form_circles(geom: StageGeometry, path):
    """ConfigError naming the keys when the mating tip reaches below a gear's form circle (where
    its involute gives way to the fillet): the stiffness model, like the gear, needs contact on
    the involute. Geometry checks the base circles only; the form circle comes from the fillet
    the rack cuts."""
    x1, x2 = geom.roll_distances_m(np.array([0.0, geom.path_of_contact_m]))
    for name, mate, gear, x in (("driver", "driven", geom.gear1, x1), ("driven", "driver", geom.gear2, x2)):
        root = tooth_root_geometry(**tooth_outline(gear, geom))
        lowest = float(np.min(np.hypot(gear.base_radius_m, x)))
        if lowest < root["form_radius_m"] * (1 - 1e-12):
            raise ConfigError(
                f"{path}.{name}.profile_shift: the {mate} gear's tip reaches radius {lowest * 1e3:.3f} mm of the "
                f"{name} gear, below its form circle {root['form_radius_m'] * 1e3:.3f} mm (fillet interference): "
                f"allowed a larger {name}.profile_shift or a smaller {mate}.tip_diameter_mm"
            )


def parse_config(data: dict) -> GearboxConfig:
    """Validate a config mapping (as read from TOML) into a GearboxConfig: one function per
    section, in the order the sections' checks are made."""
    root = _Table(copy.deepcopy(data), "")
    material = _material(root)
    stages = _stages(root)
    lubricant = _lubricant(root)
    model = _model(root)
    has_dynamics = any(key in data for key in DYNAMICS_SECTIONS)
    driver = load = wear = solver = None
    shafts = bearings = ()
    operating = OperatingConfig()
    if has_dynamics:
        _require_dynamics_sections(data, stages)
        driver = _driver(root)
        load = _load(root)
        shafts = _shafts(root, model, material)
        _check_bores_on_shafts(stages, shafts)
        bearings = _bearings(root)
        wear = _wear(root)
        solver = _solver(root)
        operating = _operating(root.table("operating"), driver, load)
    bifurcation = parse_bifurcation(root.table("bifurcation")) if has_dynamics else None
    housing = _housing(root, model, stages, solver) if "housing" in data else None
    wear_run = parse_wear_run(root.table("wear_run")) if has_dynamics and "wear_run" in data else None
    root.finish()
    return GearboxConfig(
        material,
        stages,
        driver,
        load,
        tuple(shafts),
        tuple(bearings),
        lubricant,
        wear,
        solver,
        operating,
        model,
        bifurcation,
        housing,
        wear_run,
        source=copy.deepcopy(data),
    )


def _material(root: _Table) -> Material:
    """[material]: elastic constants and density of the gears (and shafts)."""
    mt = root.table("material", required=True)
    material = Material(
        youngs_modulus_pa=mt.number("youngs_modulus_gpa", 206.0, low=1.0, high=1000.0) * 1e9,
        poisson_ratio=mt.number("poisson_ratio", 0.3, low=0.0, high=0.5, high_open=True),
        density_kg_m3=mt.number("density_kg_m3", 7850.0, low=100.0, high=30000.0),
    )
    mt.finish()
    return material


def _stages(root: _Table) -> tuple:
    """[[stage]]: one or two stages (_stage reads each)."""
    stage_tables = root.array_of_tables("stage")
    if not stage_tables:
        raise ConfigError("[[stage]] is missing: allowed 1 or 2 stages")
    if len(stage_tables) > 2:
        raise ConfigError(f"[[stage]] has {len(stage_tables)} entries: allowed 1 or 2 stages")
    return tuple(_stage(t, i) for i, t in enumerate(stage_tables))


def _lubricant(root: _Table) -> LubricantConfig:
    """[lubricant]: stands alone, since `gearbox-mbs mesh` rates one stage's lubrication without
    the dynamics."""
    lu = root.table("lubricant")
    if "viscosity_mpa_s" in lu.data:
        raise ConfigError(
            "lubricant.viscosity_mpa_s: replaced by viscosity_40c_mm2_s, viscosity_100c_mm2_s (the oil's grade, "
            "ASTM D341 between them) and oil_temperature_c (README, [lubricant])"
        )
    oil_type = lu.choice("oil_type", "mineral", tuple(OIL_TYPES))
    nu40 = lu.number("viscosity_40c_mm2_s", 100.0, low=2.0, high=5000.0)
    nu100 = lu.number("viscosity_100c_mm2_s", 11.1, low=1.0, high=500.0)
    if not nu100 < nu40:
        raise ConfigError(
            f"lubricant.viscosity_100c_mm2_s = {nu100:g}: allowed below viscosity_40c_mm2_s = {nu40:g} "
            "(an oil thins as it warms)"
        )
    lubricant = LubricantConfig(
        friction_model=lu.choice("friction_model", "mixed", FRICTION_MODELS),
        friction_coefficient=lu.number("friction_coefficient", 0.05, low=0.0, high=0.5),
        roughness_m=lu.number("roughness_um", 0.5, low=0.01, high=20.0) * 1e-6,
        oil_type=oil_type,
        viscosity_40c_mm2_s=nu40,
        viscosity_100c_mm2_s=nu100,
        oil_temperature_c=lu.number("oil_temperature_c", 75.0, low=-20.0, high=150.0),
        density_15c_kg_m3=lu.number("density_15c_kg_m3", 880.0, low=700.0, high=1200.0),
        thermal_conductivity_w_mk=lu.number("thermal_conductivity_w_mk", 0.13, low=0.05, high=0.5),
        pressure_viscosity_1_pa=lu.number("pressure_viscosity_coefficient_1_gpa", 20.0, low=1.0, high=100.0) * 1e-9,
        eyring_stress_pa=lu.number("eyring_stress_mpa", 5.0, low=0.1, high=50.0) * 1e6,
        limiting_shear_coefficient=lu.number("limiting_shear_coefficient", 0.075, low=0.01, high=0.2),
        lubricant_factor=lu.number("lubricant_factor_xl", OIL_TYPES[oil_type], low=0.3, high=2.0),
        scuffing_temperature_c=lu.number("scuffing_temperature_c", 150.0, low=50.0, high=500.0),
        boundary_friction_coefficient=lu.number("boundary_friction_coefficient", 0.1, low=0.0, high=0.5),
        roughness_growth=lu.number("roughness_growth_um_per_um", 0.1, low=0.0, high=10.0),
        friction_follows_load=lu.boolean("friction_follows_load", True),
    )
    lu.finish()
    return lubricant


def _model(root: _Table) -> ModelConfig:
    """[model]: the multibody variant and, for the flexible one, which shafts are beams."""
    mo = root.table("model")
    model = ModelConfig(
        kind=mo.choice("kind", "lumped", MODEL_KINDS),
        flexible_shafts=mo.names("flexible_shafts", ("intermediate",), count=(1, 3), options=SHAFT_NAMES),
        shaft_model=mo.choice("shaft_model", "reduced", SHAFT_MODELS),
        shaft_mode_cutoff=mo.number("shaft_mode_cutoff", 3.0, low=1.0, high=100.0),
        mesh_misalignment=mo.choice("mesh_misalignment", "none", MESH_MISALIGNMENTS),
    )

    if len(set(model.flexible_shafts)) != len(model.flexible_shafts):
        raise ConfigError(f"model.flexible_shafts = {list(model.flexible_shafts)}: allowed each shaft once")
    mo.finish()
    return model


def _require_dynamics_sections(data: dict, stages: tuple) -> None:
    """A config with any dynamics section needs two stages and [driver] (the others say so when read)."""
    if len(stages) != 2:
        raise ConfigError("[[stage]]: the gearbox model needs exactly 2 stages")
    if "driver" not in data:
        present = ", ".join(f"[{k}]" for k in DYNAMICS_SECTIONS if k in data)
        raise ConfigError(
            f"[driver] is missing: {present} describe the gearbox dynamics, which need [driver], "
            "[load], 3 [[shaft]] and 4 [[bearing]]"
        )


def _driver(root: _Table) -> DriverConfig:
    """[driver]: the induction machine (Kloss curve) driving the input shaft."""
    d = root.table("driver", required=True)
    sync = d.number("synchronous_speed_rpm", low=1.0, high=1e5)
    driver = DriverConfig(
        synchronous_speed_rad_s=sync * math.pi / 30,
        breakdown_torque_nm=d.number("breakdown_torque_nm", low=TORQUE_NM[0], high=10 * TORQUE_NM[1]),
        breakdown_slip=d.number("breakdown_slip", low=0.0, low_open=True, high=1.0),
        rotor_inertia_kg_m2=d.number("rotor_inertia_kg_m2", low=ROTOR_INERTIA_KG_M2[0], high=ROTOR_INERTIA_KG_M2[1]),
    )
    d.choice("model", "induction", ("induction",))
    d.finish()
    return driver


def _load(root: _Table) -> LoadConfig:
    """[load]: the generator's torque on the output shaft."""
    lt = root.table("load", required=True)
    load = LoadConfig(
        model=lt.choice("model", "constant", ("constant", "proportional")),
        torque_nm=lt.number("torque_nm", low=TORQUE_NM[0], high=TORQUE_NM[1]),
        reference_speed_rad_s=lt.number("reference_speed_rpm", 1.0, low=1e-3, high=1e5) * math.pi / 30,
        rotor_inertia_kg_m2=lt.number("rotor_inertia_kg_m2", low=ROTOR_INERTIA_KG_M2[0], high=ROTOR_INERTIA_KG_M2[1]),
    )
    lt.finish()
    return load


def _shafts(root: _Table, model: ModelConfig, material: Material) -> list:
    """[[shaft]]: the three shafts' torsion, mass and (for beams) their layout."""
    shafts, shaft_tables = [], root.array_of_tables("shaft")
    for t in shaft_tables:
        shaft = ShaftConfig(
            name=t.choice("name", None, SHAFT_NAMES),
            torsional_stiffness_nm_rad=t.number(
                "torsional_stiffness_nm_rad", low=SHAFT_STIFFNESS_NM_RAD[0], high=SHAFT_STIFFNESS_NM_RAD[1]
            ),
            torsional_damping_nms_rad=t.number("torsional_damping_nms_rad", 0.0, low=0.0, high=SHAFT_DAMPING_NMS_RAD),
            diameter_m=_mm(t.optional("diameter_mm", low=0, low_open=True, high=2000.0)),
            length_m=_mm(t.optional("length_mm", low=0, low_open=True, high=20000.0)),
        )
        if (shaft.diameter_m is None) != (shaft.length_m is None):
            missing = "length_mm" if shaft.length_m is None else "diameter_mm"
            raise ConfigError(
                f"{t.path}.{missing} is missing: a shaft's mass needs both diameter_mm (> 0) "
                f"and length_mm (> 0); give neither for a massless shaft"
            )
        shafts.append(shaft)
    _require_each("shaft", "name", [s.name for s in shafts], SHAFT_NAMES)
    shafts = [_beam_keys(t, shaft) for t, shaft in zip(shaft_tables, shafts)]
    # The lumped kind's static misalignment bends every shaft as a beam (models.face_alignment).
    lumped_beams = model.kind == "lumped" and model.mesh_misalignment == "static"
    if model.kind == "flexible" or lumped_beams:
        for t, shaft in zip(shaft_tables, shafts):
            if lumped_beams or shaft.name in model.flexible_shafts:
                _check_beam_shaft(t.path, shaft, material)
    return shafts


def _bearings(root: _Table) -> list:
    """[[bearing]]: one per gear, radial, axial and tilt stiffness and damping."""
    bearings = []
    for t in root.array_of_tables("bearing"):
        bearings.append(
            BearingConfig(
                gear=t.choice("gear", None, GEAR_NAMES),
                radial_stiffness_n_m=t.number(
                    "radial_stiffness_n_m", low=BEARING_STIFFNESS_N_M[0], high=BEARING_STIFFNESS_N_M[1]
                ),
                axial_stiffness_n_m=t.number(
                    "axial_stiffness_n_m", low=BEARING_STIFFNESS_N_M[0], high=BEARING_STIFFNESS_N_M[1]
                ),
                radial_damping_ns_m=t.number("radial_damping_ns_m", 0.0, low=0.0, high=BEARING_DAMPING_NS_M),
                axial_damping_ns_m=t.number("axial_damping_ns_m", 0.0, low=0.0, high=BEARING_DAMPING_NS_M),
                tilt_stiffness_nm_rad=t.optional(
                    "tilt_stiffness_nm_rad", low=TILT_STIFFNESS_NM_RAD[0], high=TILT_STIFFNESS_NM_RAD[1]
                ),
                tilt_damping_nms_rad=t.optional("tilt_damping_nms_rad", low=0.0, high=TILT_DAMPING_NMS_RAD),
            )
        )
        t.finish()
    _require_each("bearing", "gear", [b.gear for b in bearings], GEAR_NAMES)
    return bearings


def _wear(root: _Table) -> WearConfig:
    """[wear]: which gear is worn, how much, and by which wear model."""
    wt = root.table("wear")
    wear = WearConfig(
        model=wt.choice("model", "seed", ("none", "seed", "archard")),
        severity=wt.number("severity", 0.0, low=0.0, high=1.0),
        stage=wt.number("stage", 1, low=1, high=2, integer=True),
        worn_gear=wt.choice("worn_gear", "driven", ("driver", "driven")),
        max_wear_angle_rad=math.radians(wt.number("max_wear_angle_deg", 0.0, low=-360.0, high=360.0)),
        seed=wt.number("seed", 1, low=0, high=2**32 - 1, integer=True),
        seed_variant=wt.choice("seed_variant", "paper", SEED_VARIANTS),
        seed_full_scale_depth_m=wt.number(
            "seed_full_scale_depth_um", SEED_FULL_SCALE_DEPTH_M * 1e6, low=0, low_open=True, high=1000.0
        )
        * 1e-6,
        archard_full_scale_depth_m=wt.number("archard_full_scale_depth_um", 20.0, low=0, low_open=True, high=1000.0)
        * 1e-6,
        archard_wear_coefficient_m2_n=wt.number(
            "archard_wear_coefficient_m2_n", 1e-16, low=0, low_open=True, high=1e-12
        ),
        gamma_cov=wt.number("gamma_cov", 0.3, low=0.0, low_open=True, high=3.0),
        gamma_time_exponent=wt.number("gamma_time_exponent", 1.5, low=0.1, high=5.0),
    )
    wt.finish()
    return wear


def _solver(root: _Table) -> SolverConfig:
    """[solver]: the record, its sampling and the RK4 step's choice."""
    so = root.table("solver")
    solver = SolverConfig(
        duration_s=so.number("duration_s", 1.0, low=0.0, low_open=True, high=MAX_DURATION_S),
        settle_time_s=so.number("settle_time_s", 0.2, low=0.0, high=1e4),
        time_step_s=so.optional("time_step_s", low=0.0, low_open=True, high=MAX_TIME_STEP_S),
        sample_rate_hz=so.number(
            "sample_rate_hz", DEFAULT_SAMPLE_RATE_HZ, low=SAMPLE_RATE_HZ[0], high=SAMPLE_RATE_HZ[1]
        ),
        points_per_mesh_period=so.number("points_per_mesh_period", 64, low=8, high=4096, integer=True),
        step_safety_factor=so.number("step_safety_factor", 0.85, low=0.05, high=1.0),
        accuracy_h_omega=so.number("accuracy_h_omega", 0.8, low=0.05, high=2.8),
    )
    so.finish()
    check_record_length(solver.duration_s, solver.settle_time_s, solver.sample_rate_hz)
    return solver


def _housing(root: _Table, model: ModelConfig, stages: tuple, solver):
    """[housing]: parsed by gearbox_mbs.housing.config, then checked against the model and stages;
    the modes' cutoff defaults to 1.5 x the output band, 0.75 x `[solver] sample_rate_hz`."""
    housing = parse_housing(root.table("housing"))
    if housing.cutoff_hz is None:
        # A config without dynamics has no output rate: the default's.
        rate = solver.sample_rate_hz if solver is not None else DEFAULT_SAMPLE_RATE_HZ
        housing = replace(housing, cutoff_hz=HOUSING_BAND_FACTOR * 0.5 * rate)
    # The shafts held in both end walls: the flexible variant's beams, every rigid3d shaft body.
    beams = tuple(model.flexible_shafts) if model.kind == "flexible" else SHAFT_NAMES if model.kind == "rigid3d" else ()
    check_seat_gears(housing, beams)
    if len(stages) == 2:
        housing_spec(housing, stages, beams)  # refuses default seats that do not fit, unknown stage sensors
    if housing.enabled and model.kind == "lumped":
        # The lumped model has no seats to attach: a housing that would silently do nothing is refused.
        raise ConfigError(
            f"housing.enabled = true with model.kind = {model.kind!r}: the housing carries the 3D variants' "
            "bearings; allowed model.kind = 'rigid3d' or 'flexible' (or housing.enabled = false)"
        )
    return housing


def _operating(t: _Table, driver: DriverConfig, load: LoadConfig) -> OperatingConfig:
    """[operating]: every key read whatever the mode (so none is refused as unknown), then
    what the mode needs."""
    rpm = math.pi / 30
    torque = {"low": -10 * TORQUE_NM[1], "high": 10 * TORQUE_NM[1]}
    mode = t.choice("mode", "constant", OPERATING_MODES)
    start = t.optional("start_speed_rpm", low=1.0, high=1e5)
    end = t.optional("end_speed_rpm", low=1.0, high=1e5)
    csv = t.data.get("wind_csv")
    t.used.add("wind_csv")
    if csv is not None and (not isinstance(csv, str) or not csv.strip()):
        raise ConfigError(f"operating.wind_csv = {_show(csv)}: allowed a path to a CSV file (time_s,torque_nm)")
    op = OperatingConfig(
        mode=mode,
        start_speed_rad_s=(start if start is not None else driver.synchronous_speed_rad_s / rpm) * rpm,
        end_speed_rad_s=(end if end is not None else driver.synchronous_speed_rad_s / rpm) * rpm,
        ramp_time_s=t.number("ramp_time_s", 1.0, low=0.0, low_open=True, high=MAX_DURATION_S),
        start_torque_nm=t.optional("start_torque_nm", **torque),
        end_torque_nm=t.optional("end_torque_nm", **torque),
        wind_csv=csv,
        mean_wind_speed_m_s=t.number("mean_wind_speed_m_s", 10.0, low=0.5, high=70.0),
        turbulence_intensity=t.number("turbulence_intensity", 0.0, low=0.0, high=1.0),
        turbulence_class=t.choice("turbulence_class", "A", tuple(TURBULENCE_CLASSES)),
        length_scale_m=t.number("length_scale_m", 340.2, low=1.0, high=1e4),
        mean_torque_nm=t.optional("mean_torque_nm", low=0.0, low_open=True, high=torque["high"]),
        torque_gain=t.number("torque_gain", WIND_TORQUE_GAIN, low=0.0, high=10.0),
        wind_seed=t.number("seed", 1, low=0, high=2**32 - 1, integer=True),
        wind_cutoff_hz=t.number("wind_cutoff_hz", 10.0, low=0.01, high=1000.0),
        rotor_torque_model=t.choice("rotor_torque_model", "linear", ROTOR_TORQUE_MODELS),
        tip_speed_ratio=t.number("tip_speed_ratio", 8.1, low=2.0, high=15.0),
        three_p_fraction=t.number("three_p_fraction", 0.0, low=0.0, high=0.5),
    )
    t.finish()
    given = "turbulence_intensity" in t.data
    if given and "turbulence_class" in t.data:
        raise ConfigError(
            "operating.turbulence_intensity and operating.turbulence_class: both given; allowed one (the class sets "
            "the intensity by IEC 61400-1's normal turbulence model)"
        )
    sigma = normal_turbulence_sigma_m_s(op.turbulence_class, op.mean_wind_speed_m_s)
    op = replace(
        op,
        turbulence_intensity=op.turbulence_intensity if given else sigma / op.mean_wind_speed_m_s,
        turbulence_class=None if given else op.turbulence_class,
    )
    if mode in ("torque_ramp", "wind") and load.model != "proportional":
        raise ConfigError(
            f"load.model = {load.model!r} with operating.mode = {mode!r}: allowed 'proportional' (a prescribed "
            "input torque against a constant load torque has no steady speed)"
        )
    if mode == "torque_ramp":
        for key, value in (("start_torque_nm", op.start_torque_nm), ("end_torque_nm", op.end_torque_nm)):
            if value is None:
                raise ConfigError(f"operating.{key} is missing: operating.mode = 'torque_ramp' needs it, N m")
        if op.start_torque_nm <= 0:
            raise ConfigError(
                f"operating.start_torque_nm = {op.start_torque_nm:g}: allowed > 0 (the run starts at the "
                "steady state this torque drives; end_torque_nm may be negative)"
            )
    if op.wind_csv is not None and op.mean_torque_nm is not None:
        raise ConfigError(
            "operating.mean_torque_nm with operating.wind_csv: allowed one of the two (the CSV gives the torque, "
            "mean_torque_nm would be ignored)"
        )
    if op.rotor_torque_model == "cq_curve" and op.wind_csv is not None:
        raise ConfigError(
            "operating.rotor_torque_model = 'cq_curve' with operating.wind_csv: allowed 'linear' (the CSV gives the "
            "torque; the Cq curve needs the wind speed of the Kaimal series)"
        )
    if mode == "wind" and op.wind_csv is None and op.mean_torque_nm is None:
        raise ConfigError(
            "operating.mean_torque_nm is missing: operating.mode = 'wind' needs it (N m, > 0) or operating.wind_csv"
        )
    return op


def check_record_length(duration_s, settle_time_s, sample_rate_hz, duration_name="solver.duration_s"):
    """ConfigError unless the record of `duration_s` (s) at `sample_rate_hz` (Hz) has at least
    MIN_OUTPUT_SAMPLES samples and, with `settle_time_s` (s), at most MAX_OUTPUT_SAMPLES.
    `duration_name`: the key or flag that set the duration, for the message."""
    n = duration_s * sample_rate_hz
    if n < MIN_OUTPUT_SAMPLES:
        raise ConfigError(
            f"{duration_name} = {duration_s:.3g} s at solver.sample_rate_hz = {sample_rate_hz:g} gives "
            f"{n:.3g} output samples: allowed at least {MIN_OUTPUT_SAMPLES} "
            f"({MIN_OUTPUT_SAMPLES / sample_rate_hz:.3g} s)"
        )
    total = (duration_s + settle_time_s) * sample_rate_hz
    if total > MAX_OUTPUT_SAMPLES:
        raise ConfigError(
            f"{duration_name} + solver.settle_time_s = {duration_s + settle_time_s:.4g} s at "
            f"solver.sample_rate_hz = {sample_rate_hz:g} is {total:.3g} output samples: allowed at most "
            f"{MAX_OUTPUT_SAMPLES:.3g} (the states, stored 4 times as fast, would need about 4 GB)"
        )


def require_dynamics(config: GearboxConfig, command: str):
    """ConfigError unless `config` has the gearbox dynamics that `command` (simulate, validate,
    sweep) needs."""
    if not config.is_gearbox:
        raise ConfigError(_NO_DYNAMICS.format(command=command))


_NO_DYNAMICS = (
    "{command} needs the dynamics sections [driver], [load], 3 [[shaft]], 4 [[bearing]] and 2 [[stage]]; "
    "this config has [material] and [[stage]] only (enough for mesh)"
)


def _require_each(section, key, got, names):
    for name in names:
        if got.count(name) != 1:
            raise ConfigError(f"[[{section}]] {key} = {name!r} must appear exactly once (has {got.count(name)})")


# ----------------------------------------------------------------------------- loading
def preset_names():
    return sorted(p.name[:-5] for p in resources.files("gearbox_mbs.presets").iterdir() if p.name.endswith(".toml"))


def load_preset_data(name: str) -> dict:
    if name not in preset_names():
        raise ConfigError(f"--preset {name!r}: unknown preset, allowed one of {', '.join(preset_names())}")
    text = resources.files("gearbox_mbs.presets").joinpath(f"{name}.toml").read_text()
    return tomllib.loads(text)


MAX_CONFIG_BYTES = 10**7
# Nesting a config needs is 4 deep ([[stage]] > driver > ...); far deeper is no config, and would
# exhaust Python's recursion in the readers and writers after the TOML parser.
MAX_CONFIG_DEPTH = 32
TOML_INTEGER = (-(2**63), 2**63 - 1)  # TOML's integers are 64-bit (toml.io, v1.0.0, Integer)


def load_file_data(path) -> dict:
    """The mapping in the TOML file `path`; ConfigError naming the file when it is missing, not
    a regular file (a FIFO is refused before it is opened), larger than MAX_CONFIG_BYTES,
    unreadable, not UTF-8 text, not valid TOML, nested deeper than MAX_CONFIG_DEPTH or holding an
    integer outside TOML's 64-bit range."""
    label = f"CONFIG {str(path)!r}"
    text = read_text(path, label, MAX_CONFIG_BYTES, "a TOML config (a few kB)")
    if not text.strip():
        raise ConfigError(f"{label}: empty file, allowed a TOML config with [material] and [[stage]]")
    return parse_toml(text, label)


def parse_toml(text: str, label: str) -> dict:
    """The mapping of the TOML `text` (of the file `label` names), its numbers and nesting
    within the limits of `load_file_data`; ConfigError otherwise."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{label}: not valid TOML: {_toml_reason(str(e))}") from None
    except RecursionError:
        raise ConfigError(
            f"{label}: nested deeper than the TOML reader can follow; allowed {MAX_CONFIG_DEPTH} levels"
        ) from None
    except ValueError as e:  # an integer of more digits than Python converts (sys.int_info)
        raise ConfigError(f"{label}: not valid TOML: {str(e).splitlines()[0][:80]}") from None
    check_plain_data(data, label)
    return data


def check_plain_data(data, label: str) -> None:
    """ConfigError unless the mapping `data` nests at most MAX_CONFIG_DEPTH deep and every
    integer in it lies in TOML_INTEGER. Iterative, so no depth exhausts the stack."""
    stack = [(data, "", 0)]
    while stack:
        node, name, depth = stack.pop()
        if depth > MAX_CONFIG_DEPTH:
            raise ConfigError(
                f"{label}: {name or 'the config'} is nested {depth} deep; allowed {MAX_CONFIG_DEPTH} levels"
            )
        if isinstance(node, dict):
            stack.extend((v, f"{name}.{k}" if name else str(k), depth + 1) for k, v in node.items())
        elif isinstance(node, list):
            stack.extend((v, f"{name}[{i}]", depth + 1) for i, v in enumerate(node))
        elif isinstance(node, int) and not isinstance(node, bool) and not TOML_INTEGER[0] <= node <= TOML_INTEGER[1]:
            digits = len(str(abs(node))) if abs(node) < 10**4000 else "thousands of"
            raise ConfigError(
                f"{label}: {name} is an integer of {digits} digits; allowed 64-bit integers "
                f"({TOML_INTEGER[0]}..{TOML_INTEGER[1]}), or a float such as 1e30"
            )


def _toml_reason(message):
    """tomllib's 'Reason (at line 3, column 5)' as 'line 3, column 5: Reason'."""
    reason, sep, where = message.partition(" (at ")
    return f"{where.rstrip(')')}: {reason}" if sep else message


def _source_data(path, preset) -> dict:
    if path is not None and preset is not None:
        raise ConfigError("CONFIG and --preset: give one, not both")
    return load_file_data(path) if path is not None else load_preset_data(preset or DEFAULT_PRESET)


def require_dynamics_sections(path, preset, command):
    """ConfigError unless the config file `path` (or the preset) has dynamics sections, checked
    on the file before any value: a command's flags may still replace the file's values."""
    data = _source_data(path, preset)
    if not any(key in data for key in DYNAMICS_SECTIONS):
        raise ConfigError(_NO_DYNAMICS.format(command=command))


def load_config(path=None, preset=None, overrides=None) -> GearboxConfig:
    """Config from a TOML file, a preset name, or the default preset; `overrides` maps
    dotted keys (e.g. "wear.severity", "stage.0.face_width_mm") to values applied first."""
    data = _source_data(path, preset)
    for key, value in (overrides or {}).items():
        set_dotted(data, key, value)
    return parse_config(data)


def set_dotted(data: dict, key: str, value):
    """Set a dotted key in a config mapping: "load.torque_nm", "stage.1.helix_angle_deg"
    (array entries by 0-based index), "bearing.gear2.radial_stiffness_n_m" (by name).
    ConfigError when a part is empty or a part before the last names a value, not a table."""
    parts = key.split(".")
    if not all(part.strip() for part in parts):
        raise ConfigError(f"{key!r}: not a config key (empty part), allowed dotted keys such as load.torque_nm")
    node = data
    for i, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            node = _list_entry(node, part, key)
        elif isinstance(node, dict):
            node = node.setdefault(part, {})
        if not isinstance(node, (dict, list)):
            raise ConfigError(
                f"{key}: {'.'.join(parts[: i + 1])} is a value, not a table; allowed keys "
                f"{'.'.join(parts[: i + 1])}=... or shorter"
            )
    if not isinstance(node, dict):
        raise ConfigError(f"{key}: not a config key (names an array, not a key in a table)")
    node[parts[-1]] = value


def _list_entry(node, part, key):
    if part.isdigit() and len(part) <= 9 and int(part) < len(node):
        return node[int(part)]
    for entry in node:
        if isinstance(entry, dict) and part in (entry.get("name"), entry.get("gear")):
            return entry
    raise ConfigError(f"{key}: no entry {part!r} (allowed a 0-based index below {len(node)} or an entry's name)")


def to_toml(data: dict) -> str:
    """Serialise a config mapping (tables, arrays of tables, scalars) to TOML text."""
    return tomli_w.dumps(data)
