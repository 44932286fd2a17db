"""Campbell diagram: natural frequencies of the linearised gearbox against input speed, the
shaft and mesh order lines, and where they cross (docs/model.md, "Campbell diagram").

At each input speed the plant is rebuilt at that speed's operating point (the load model gives
the torque, the mesh tables are loaded by it), each mesh is linearised at the mean over its
table of the tangent stiffness dN/dTE at the static TE, and the undamped modes of
M^-1 (K + K_mesh) and the damped modes of the first-order system with all its damping are taken
from the variant's linearized matrices (gearbox_mbs/models/modes.py, the same as summary.json's).
The lumped model has no gyroscopic terms (planar gears, axial masses): its lines move with speed
only through the load.

The 3D kinds (rigid3d, flexible, on the ground or the housing) are linearized in the housing
frame with the gyroscopic matrix of every spinning part at that speed (models.stationary): the
natural frequencies are the undamped gyroscopic modes, each labelled a forward whirl, a
backward whirl or not a whirl mode (models.whirl), and the damped modes carry the gyroscopic
matrix with the damping. `critical_speeds` lists where a mode crosses an order line with its
whirl label and its margin to the operating speed.
"""

from __future__ import annotations

import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gearbox_mbs.config import GearboxConfig, require_dynamics, to_toml
from gearbox_mbs.errors import ConfigError
from gearbox_mbs.models.kinds import variant
from gearbox_mbs.models.modes import (
    RIGID_SHAPE_SHARE,
    damped_modes,
    rigid_body_basis,
    rigid_share,
    tangent_mesh_stiffness_n_m,
    undamped_frequencies_hz,
)
from gearbox_mbs.models.whirl import NONE, gyroscopic_modes
from gearbox_mbs.plant import gearbox_plant
from gearbox_mbs.progress import Progress
from gearbox_mbs.results.dirs import commit_dir, make_temp_dir
from gearbox_mbs.results.files import csv_text, write_json
from gearbox_mbs.topology import DRIVER

MAX_SPEEDS = 1000  # a Campbell diagram of more speeds than this is a typing error (0.2 s each)


@dataclass
class CampbellDiagram:
    """`speeds_rpm` (n,) input speeds; `frequencies_hz` (n, modes) undamped natural frequencies,
    ascending per speed, rigid-body mode excluded; `mesh_stiffness_n_m` (n, 2) the linearised
    stiffness of each stage; `driver_torque_nm` (n,) the input torque of each operating point;
    `orders` {label: order of the input shaft}; `kind`, `coordinates`: the model kind
    linearised and its number of coordinates; `damped` (n,) per speed the damped modes and
    overdamped poles of the same linearization with all its damping and the gyroscopic matrix
    (models.modes.damped_modes); `whirl` (n, modes) per speed and mode "forward", "backward"
    or "none" and `whirl_ratio` (n, modes) its kappa (models.whirl; all "none" and 0 for the
    lumped model, which has no spinning inertia on a lateral coordinate); `gyroscopic`: whether
    the linearization had spinning parts (the 3D kinds, in the housing frame)."""

    speeds_rpm: np.ndarray
    frequencies_hz: np.ndarray
    mesh_stiffness_n_m: np.ndarray
    driver_torque_nm: np.ndarray
    orders: dict
    kind: str = "lumped"
    coordinates: int = 18
    damped: list = field(default_factory=list)
    whirl: list = field(default_factory=list)
    whirl_ratio: np.ndarray | None = None
    gyroscopic: bool = False


def shaft_and_mesh_orders(config: GearboxConfig, harmonics=3) -> dict:
    """Orders of the input shaft (cycles per input revolution) of the lines a gearbox makes:
    the shaft rates `fr1` (input, 1), `fr2` (intermediate, z1/z2), `fr3` (output, z1 z3/(z2 z4))
    and the mesh harmonics `{n}fm1` = n z1, `{n}fm2` = n z1 z3 / z2, n = 1..harmonics."""
    s1, s2 = config.stages
    z1, z2, z3, z4 = s1.driver.teeth, s1.driven.teeth, s2.driver.teeth, s2.driven.teeth
    orders = {"fr1": 1.0, "fr2": z1 / z2, "fr3": z1 * z3 / (z2 * z4)}
    for n in range(1, harmonics + 1):
        orders[f"{n}fm1"] = float(n * z1)
        orders[f"{n}fm2"] = n * z1 * z3 / z2
    return orders


def campbell_diagram(config: GearboxConfig, speeds_rpm, severity=None, progress=False) -> CampbellDiagram:
    """The Campbell diagram of `config` at input speeds `speeds_rpm` (rpm, (n,), > 0); `severity`
    overrides [wear] severity (0..1). About 0.2 s per speed (the mesh tables are rebuilt);
    `progress`: the speeds done on stderr (gearbox_mbs.progress)."""
    require_dynamics(config, "campbell")
    speeds = np.asarray(speeds_rpm, dtype=float)
    chosen = variant(config)
    freqs, stiff, torque, damped, labels, ratios, coordinates, spinning = [], [], [], [], [], [], 18, False
    with Progress("campbell", speeds.size, "speeds", enabled=progress) as shown:
        for rpm in speeds.tolist():
            plant = gearbox_plant(config, severity, input_speed_rad_s=rpm * math.pi / 30)
            k = [tangent_mesh_stiffness_n_m(m) for m in plant.meshes]
            st = chosen.stationary_matrices(plant, k)
            m, kk, g = st.mass, st.stiffness, st.gyroscopic
            coordinates = len(m)
            if np.any(g):
                spinning = True
                modes = gyroscopic_modes(m, kk, g, st.pairs)
                f, w, r = modes.frequencies_hz, list(modes.whirl), modes.whirl_ratio
            else:
                f = undamped_frequencies_hz(m, kk)
                w, r = [NONE] * len(f), np.zeros(len(f))
            damped.append(damped_modes(m, kk, st.damping + g))
            freqs.append(f)
            labels.append(w)
            ratios.append(r)
            stiff.append(k)
            torque.append(plant.operating["driver_torque_nm"])
            shown.advance()
    orders = shaft_and_mesh_orders(config)
    n = min(len(f) for f in freqs)
    if not chosen.kind.keeps_all_modes:
        # A 3D kind has modes far above any order line (tilts, beam elements): keep those up to
        # twice the highest order line at the top speed, the same number at every speed.
        ceiling = 2.0 * max(orders.values()) * speeds[-1] / 60.0
        n = max(1, min(n, int(np.count_nonzero(freqs[-1] <= ceiling))))
        for d in damped:
            d["damped_modes"] = [x for x in d["damped_modes"] if x["frequency_hz"] <= ceiling]
    return CampbellDiagram(
        speeds,
        np.array([f[:n] for f in freqs]),
        np.array(stiff),
        np.array(torque),
        orders,
        config.model.kind,
        coordinates,
        damped,
        [w[:n] for w in labels],
        np.array([r[:n] for r in ratios]),
        spinning,
    )


def order_crossings(speeds_rpm, frequencies_hz, orders) -> list:
    """Where each mode's frequency line meets each order line f = order x speed / 60.

    speeds_rpm (n,) increasing; frequencies_hz (n, modes) Hz; orders {label: order}. Between
    two speeds where f_mode - f_order changes sign the crossing is interpolated linearly.
    Returns dicts {speed_rpm, frequency_hz, mode (1-based, ascending frequency), order_label,
    order}, sorted by speed."""
    v = np.asarray(speeds_rpm, dtype=float)
    f = np.asarray(frequencies_hz, dtype=float)
    if v.ndim != 1 or f.ndim != 2 or f.shape[0] != v.size or v.size < 2 or np.any(np.diff(v) <= 0):
        raise ValueError("speeds_rpm (n >= 2, increasing) and frequencies_hz (n, modes) do not fit")
    out = []
    for label, order in orders.items():
        line = order * v / 60.0
        d = f - line[:, None]
        for j in range(f.shape[1]):
            for i in range(v.size - 1):
                a, b = d[i, j], d[i + 1, j]
                if a == 0.0 or a * b < 0.0 or (b == 0.0 and i == v.size - 2):
                    x = 0.0 if a == 0.0 else (1.0 if b == 0.0 else a / (a - b))
                    speed = v[i] + x * (v[i + 1] - v[i])
                    out.append(
                        {
                            "speed_rpm": float(speed),
                            "frequency_hz": float(order * speed / 60.0),
                            "mode": j + 1,
                            "order_label": label,
                            "order": float(order),
                        }
                    )
    return sorted(out, key=lambda c: (c["speed_rpm"], c["mode"]))


# A mode crossing an order line within this fraction of the operating speed is a resonance
# risk: the usual separation margin of a gear drive's design review (API 613 asks for more at
# the mesh frequency; +-10 % is the common screening band).
SEPARATION_MARGIN = 0.10


def coordinate_names(n) -> list:
    """Names of the `n` coordinates of a linearised model: the lumped model's 18 (gear x, y, z,
    rotation, then the driver and load rotors, topology.dof's order); 'coordinate i' for a
    kind of another size (its own numbering)."""
    from gearbox_mbs.topology import GEAR_NAMES

    lumped = [f"{g} {a}" for g in GEAR_NAMES for a in ("x", "y", "z", "rotation")] + ["driver rotor", "load rotor"]
    return lumped if n == len(lumped) else [f"coordinate {i + 1}" for i in range(n)]


def named_operating_modes(config: GearboxConfig, severity=None) -> tuple:
    """(operating input speed in rpm, [{mode, frequency_hz, dominant, share}]) of `config` at its
    own operating point: each undamped mode (ascending, rigid-body modes left out by their shape
    as models.modes.undamped_frequencies_hz does, so numbered as in the diagram) with the
    coordinate holding the largest share of its kinetic energy (|phi_i|^2 M_ii over the sum)
    and that share (0..1)."""
    import scipy.linalg

    plant = gearbox_plant(config, severity)
    rpm = float(plant.speeds_rad_s[DRIVER]) * 30 / math.pi
    k = [tangent_mesh_stiffness_n_m(m) for m in plant.meshes]
    m, kk, _ = variant(config).linearized_matrices(plant, k)
    m, kk = np.asarray(m, dtype=float), np.asarray(kk, dtype=float)
    lam, phi = scipy.linalg.eig(kk, m)
    elastic = np.nonzero(rigid_share(phi, rigid_body_basis(kk)) < RIGID_SHAPE_SHARE)[0]
    f = np.sqrt(np.clip(lam.real, 0.0, None)) / (2 * math.pi)
    keep = elastic[np.argsort(f[elastic])]
    names = coordinate_names(len(m))
    modes = []
    for j, col in enumerate(keep):
        energy = np.abs(phi[:, col]) ** 2 * np.diag(m)
        i = int(np.argmax(energy))
        share = float(energy[i] / energy.sum()) if energy.sum() > 0 else 0.0
        modes.append({"mode": j + 1, "frequency_hz": float(f[col]), "dominant": names[i], "share": share})
    return rpm, modes


def crossing_margins(crossings, operating_rpm) -> list:
    """The crossings (order_crossings) each with `margin_percent`, its speed's distance from
    the operating speed in % of it (negative below), and `within_margin` (|margin| <=
    SEPARATION_MARGIN), sorted by |margin|."""
    out = []
    for c in crossings:
        margin = 100.0 * (c["speed_rpm"] - operating_rpm) / operating_rpm
        out.append({**c, "margin_percent": margin, "within_margin": abs(margin) <= 100 * SEPARATION_MARGIN})
    return sorted(out, key=lambda c: abs(c["margin_percent"]))


def critical_speeds(diagram: CampbellDiagram, crossings: list, operating_rpm=None) -> list:
    """The critical-speed table: each crossing (order_crossings) of a mode with an order line
    (each shaft's 1x, mesh orders 1-3 of each stage) with the mode's `whirl` label and
    `whirl_ratio` at the grid speed nearest the crossing and, given `operating_rpm`, its
    `margin_percent` from it (negative below) and `within_margin` (crossing_margins); sorted
    by speed."""
    v = diagram.speeds_rpm
    out = []
    for c in crossings:
        i = int(np.argmin(np.abs(v - c["speed_rpm"])))
        j = c["mode"] - 1
        out.append({**c, "whirl": diagram.whirl[i][j], "whirl_ratio": float(diagram.whirl_ratio[i, j])})
    if operating_rpm is not None:
        out = sorted(crossing_margins(out, operating_rpm), key=lambda c: (c["speed_rpm"], c["mode"]))
    return out


def operating_whirl(config: GearboxConfig, severity=None) -> dict:
    """The gyroscopic modes at `config`'s own operating point against the same linearization
    without spin (G = 0): {operating_speed_rpm, max_shift_percent, modes: [{mode, frequency_hz,
    frequency_without_spin_hz, shift_percent, whirl, whirl_ratio}]} (ascending, rigid-body
    modes left out); modes empty and the shift 0 for a kind without spinning inertia."""
    plant = gearbox_plant(config, severity)
    rpm = float(plant.speeds_rad_s[DRIVER]) * 30 / math.pi
    st = variant(config).stationary_matrices(plant, [tangent_mesh_stiffness_n_m(m) for m in plant.meshes])
    if not np.any(st.gyroscopic):
        return {"operating_speed_rpm": rpm, "max_shift_percent": 0.0, "modes": []}
    spun = gyroscopic_modes(st.mass, st.stiffness, st.gyroscopic, st.pairs)
    still = gyroscopic_modes(st.mass, st.stiffness, np.zeros_like(st.gyroscopic))
    n = min(len(spun.frequencies_hz), len(still.frequencies_hz))
    shift = 100.0 * (spun.frequencies_hz[:n] / still.frequencies_hz[:n] - 1.0)
    modes = [
        {
            "mode": j + 1,
            "frequency_hz": float(spun.frequencies_hz[j]),
            "frequency_without_spin_hz": float(still.frequencies_hz[j]),
            "shift_percent": float(shift[j]),
            "whirl": spun.whirl[j],
            "whirl_ratio": float(spun.whirl_ratio[j]),
        }
        for j in range(n)
    ]
    return {"operating_speed_rpm": rpm, "max_shift_percent": float(np.max(np.abs(shift))), "modes": modes}


def runup_range_rpm(config: GearboxConfig):
    """[start, end] input speeds (rpm) of the config's converter ramp, None unless [operating]
    mode is speed_ramp."""
    op = config.operating
    if op.mode != "speed_ramp":
        return None
    return sorted([op.start_speed_rad_s * 30 / math.pi, op.end_speed_rad_s * 30 / math.pi])


def speed_grid(text_or_triple) -> np.ndarray:
    """Input speeds (rpm) from "START:STOP:N" (or a (start, stop, n) triple): N evenly spaced
    speeds, 0 < START < STOP <= 1e5 rpm, N whole in [2, MAX_SPEEDS]. ConfigError naming
    --speeds-rpm otherwise."""
    allowed = f"allowed START:STOP:N with 0 < START < STOP <= 1e5 rpm and N whole in [2, {MAX_SPEEDS}]"
    if isinstance(text_or_triple, str):
        parts = text_or_triple.split(":")
        try:
            start, stop, n = (float(p) for p in parts)
        except ValueError:
            raise ConfigError(f"--speeds-rpm {text_or_triple!r}: {allowed}") from None
    else:
        start, stop, n = text_or_triple
    ok = all(math.isfinite(x) for x in (start, stop, n)) and 0 < start < stop <= 1e5
    if not ok or n != math.floor(n) or not 2 <= n <= MAX_SPEEDS:
        raise ConfigError(f"--speeds-rpm {text_or_triple!r}: {allowed}")
    return np.linspace(start, stop, int(n))


def campbell_summary(diagram: CampbellDiagram, crossings: list, operating=None) -> dict:
    """summary.json of the campbell command (README, `gearbox-mbs campbell`); `operating` a
    dict {operating_speed_rpm, runup_range_rpm, modes} (named_operating_modes, runup_range_rpm)
    added with the crossings' separation margins from the operating speed."""
    extra = {}
    if operating:
        extra = {
            **operating,
            "separation_margin_percent": 100 * SEPARATION_MARGIN,
            "crossing_margins": crossing_margins(crossings, operating["operating_speed_rpm"]),
        }
    return {
        **extra,
        "status": "ok",
        "model": {
            "kind": diagram.kind,
            "coordinates": diagram.coordinates,
            "linearisation": (
                "housing frame, tangent mesh stiffness; natural frequencies undamped with the gyroscopic matrix, "
                "damped modes with all damping and it"
                if diagram.gyroscopic
                else "tangent mesh stiffness; natural frequencies undamped, damped modes with all damping"
            ),
        },
        "speeds_rpm": diagram.speeds_rpm.tolist(),
        "natural_frequencies_hz": diagram.frequencies_hz.tolist(),
        "mesh_stiffness_n_m": {
            "stage1": diagram.mesh_stiffness_n_m[:, 0].tolist(),
            "stage2": diagram.mesh_stiffness_n_m[:, 1].tolist(),
        },
        "driver_torque_nm": diagram.driver_torque_nm.tolist(),
        "damped_modes": [d["damped_modes"] for d in diagram.damped],
        "overdamped_poles_1_s": [d["overdamped_poles_1_s"] for d in diagram.damped],
        "orders": diagram.orders,
        "crossings": crossings,
        "whirl": diagram.whirl,
        "whirl_ratio": diagram.whirl_ratio.tolist(),
        "critical_speeds": critical_speeds(diagram, crossings, (operating or {}).get("operating_speed_rpm")),
    }


def write_campbell_directory(out_dir, diagram: CampbellDiagram, crossings: list, config_data: dict, summary: dict):
    """Write campbell.csv, crossings.csv, critical_speeds.csv and .json (the summary's
    critical_speeds), campbell.png, summary.json, config.toml and report.html (gearbox_mbs.report.envelope) into the
    folder `out_dir` (replaced whole, results.dirs rules, kind "campbell"). Returns its Path."""
    from gearbox_mbs.report.envelope import write_campbell_report

    out = Path(out_dir)
    tmp = make_temp_dir(out, "campbell")
    try:
        (tmp / "config.toml").write_text(to_toml(config_data))
        modes = diagram.frequencies_hz.shape[1]
        header = ["speed_rpm", "driver_torque_nm", "stage1_mesh_stiffness_n_m", "stage2_mesh_stiffness_n_m"]
        header += [f"mode{j + 1}_hz" for j in range(modes)]
        rows = [
            [v, t, *k, *f]
            for v, t, k, f in zip(
                diagram.speeds_rpm.tolist(),
                diagram.driver_torque_nm.tolist(),
                diagram.mesh_stiffness_n_m.tolist(),
                diagram.frequencies_hz.tolist(),
            )
        ]
        (tmp / "campbell.csv").write_text(csv_text(header, rows))
        keys = ["speed_rpm", "frequency_hz", "mode", "order_label", "order"]
        (tmp / "crossings.csv").write_text(csv_text(keys, [[c[k] for k in keys] for c in crossings]))
        table = summary["critical_speeds"]
        keys = ["speed_rpm", "frequency_hz", "mode", "whirl", "whirl_ratio", "order_label", "order"]
        keys += [k for k in ("margin_percent", "within_margin") if table and k in table[0]]
        (tmp / "critical_speeds.csv").write_text(csv_text(keys, [[c[k] for k in keys] for c in table]))
        write_json(tmp / "critical_speeds.json", table)
        write_json(tmp / "summary.json", summary)
        write_campbell_report(tmp, diagram, summary, to_toml(config_data))
        commit_dir(tmp, out, "--out", "campbell")
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out
