"""Precomputed mesh tables: what the dynamics reads at every mesh-force call.

For roll positions s = r_b1 theta_1 over one revolution of the worn gear (one mesh period when
nothing is worn), every slice in contact is reduced to its stiffness k, its wear gap g, its
friction factor mu*sign/cos(b_b) and its friction arms X1, X2. Sorting the slices of a position
by gap turns the contact nonlinearity sum k max(0, TE - g) into TE*K[j] - KG[j], where j, the
number of closed gaps, is one bisection: that is what makes a call cost microseconds.

The friction coefficient of each slice is frozen at the quasi-static operating point (the load
share and rolling speeds at the nominal torque and speed): Xu's law varies little with the small
dynamic load and speed fluctuations, and freezing it keeps the call cheap.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .friction import contact_kinematics, friction_sign, xu_friction_coefficient
from .geometry import StageGeometry
from .hertz_contact import effective_modulus, hertz_line_contact
from .mesh_stiffness import SliceStiffnessTable, slice_contacts


@dataclass(frozen=True)
class FrictionSpec:
    """Friction law: `model` "xu", "constant" or "none"; SI values."""

    model: str = "xu"
    coefficient: float = 0.05
    viscosity_pa_s: float = 0.02
    roughness_m: float = 0.5e-6


@dataclass(frozen=True)
class OperatingPoint:
    """Nominal torque on the driver (N m) and its speed (rad/s), for the quasi-static load share."""

    driver_torque_nm: float
    driver_speed_rad_s: float


@dataclass
class MeshTable:
    """Tables of one mesh over `n_positions` roll positions spaced `position_step_m` apart.

    Array attributes (n_positions,) for plots and checks: `roll_positions_m`, `static_te_m` (the
    transverse TE carrying the nominal load there), `loaded_stiffness_n_m` (secant stiffness at
    that TE), `unloaded_stiffness_n_m` (slices with closed gaps only), `friction_force_n` and
    `friction_torque_1_nm`, `friction_torque_2_nm` at the static TE.
    `rows[p]` holds, for the evaluator, the sorted gaps and the cumulative sums.
    """

    geometry: StageGeometry
    position_step_m: float
    n_positions: int
    rows: list
    linear: bool
    coefficients: tuple  # (K, F, T1, T2) per position when every gap is zero
    roll_positions_m: np.ndarray
    static_te_m: np.ndarray
    loaded_stiffness_n_m: np.ndarray
    unloaded_stiffness_n_m: np.ndarray
    friction_force_n: np.ndarray
    friction_torque_1_nm: np.ndarray
    friction_torque_2_nm: np.ndarray
    worn_teeth: int | None
    info: dict = field(default_factory=dict)

    @property
    def roll_period_m(self):
        return self.position_step_m * self.n_positions

    @property
    def mean_stiffness_n_m(self):
        """Mean loaded mesh stiffness over the table (N/m)."""
        return float(np.mean(self.loaded_stiffness_n_m))


def _static_te(g_sorted, k_sorted, force):
    """TE (m) at which sum k max(0, TE - g) = force, gaps sorted ascending."""
    kc = np.cumsum(k_sorted)
    kgc = np.cumsum(k_sorted * g_sorted)
    for j in range(len(g_sorted)):
        te = (force + kgc[j]) / kc[j]
        if j + 1 == len(g_sorted) or te <= g_sorted[j + 1]:
            return te
    return math.inf


def build_mesh_table(geom: StageGeometry, stiffness: SliceStiffnessTable, *, n_slices, operating: OperatingPoint,
                     friction: FrictionSpec, youngs_modulus_pa, poisson_ratio, points_per_mesh_period=64,
                     wear=None, worn_teeth=None):
    """Mesh table of one stage (see MeshTable). `wear` is a WearMap of the worn gear with
    `worn_teeth` teeth, or None; the table then spans one revolution of that gear."""
    periods = worn_teeth if wear is not None else 1
    n_pos = periods * points_per_mesh_period
    ds = geom.base_pitch_m / points_per_mesh_period
    s = np.arange(n_pos) * ds
    c = slice_contacts(s, geom, n_slices, wear=wear, worn_teeth=worn_teeth)
    k = c.weight * stiffness.at(c.u_m)
    x1, x2 = geom.roll_distances_m(c.u_m)
    cos_bb = math.cos(geom.base_helix_angle_rad)
    force_t = operating.driver_torque_nm / geom.gear1.base_radius_m
    active = (c.weight > 0) & np.isfinite(c.gap_m)

    k2 = k.reshape(n_pos, -1)
    g2 = np.where(active, c.gap_m, np.inf).reshape(n_pos, -1)
    te0 = np.empty(n_pos)
    for p in range(n_pos):
        m = np.isfinite(g2[p])
        if not m.any():
            te0[p] = math.inf
            continue
        order = np.argsort(g2[p][m], kind="stable")
        te0[p] = _static_te(g2[p][m][order], k2[p][m][order], force_t)
    if not np.all(np.isfinite(te0)):
        raise ValueError("wear leaves no tooth in contact at some mesh position: severity too high for this stage")

    slice_load_t = k * np.clip(te0[:, None, None] - np.where(active, c.gap_m, np.inf), 0.0, None)
    mu = _friction_coefficients(geom, c, k, slice_load_t, x1, x2, operating, friction, youngs_modulus_pa,
                                poisson_ratio, active)
    sign = friction_sign(x1, geom.start_of_contact_m + geom.pitch_point_m)
    fric = np.where(active, mu * sign / cos_bb, 0.0)

    rows = []
    linear = bool(np.all(np.where(active, c.gap_m, 0.0) == 0.0))
    for p in range(n_pos):
        m = active[p].ravel()
        g = c.gap_m[p].ravel()[m]
        order = np.argsort(g, kind="stable")
        g = g[order]
        kk = k[p].ravel()[m][order]
        ff = fric[p].ravel()[m][order] * kk
        a1 = x1[p].ravel()[m][order]
        a2 = x2[p].ravel()[m][order]
        cols = [kk, kk * g, ff, ff * g, ff * a1, ff * a1 * g, ff * a2, ff * a2 * g]
        rows.append((g.tolist(),) + tuple(np.concatenate(([0.0], np.cumsum(col))).tolist() for col in cols))
    coefficients = ()
    if linear:
        coefficients = tuple((np.where(active, col, 0.0).reshape(n_pos, -1).sum(axis=1)).tolist()
                             for col in (k, fric * k, fric * k * x1, fric * k * x2))
    normal = slice_load_t / cos_bb
    ff_n = (np.where(active, mu * sign, 0.0) * normal)
    return MeshTable(
        geometry=geom, position_step_m=ds, n_positions=n_pos, rows=rows, linear=linear,
        coefficients=coefficients, roll_positions_m=s, static_te_m=te0,
        loaded_stiffness_n_m=force_t / te0,
        unloaded_stiffness_n_m=np.where(active & (c.gap_m <= 0.0), k, 0.0).sum(axis=(1, 2)),
        friction_force_n=ff_n.sum(axis=(1, 2)), friction_torque_1_nm=(ff_n * x1).sum(axis=(1, 2)),
        friction_torque_2_nm=-(ff_n * x2).sum(axis=(1, 2)), worn_teeth=worn_teeth if wear is not None else None,
        info={"mean_friction_coefficient": float(mu[active].mean()) if active.any() else 0.0,
              "slices_per_position": float(active.sum(axis=(1, 2)).mean())},
    )


def _friction_coefficients(geom, c, k, slice_load_t, x1, x2, operating, friction, youngs_modulus_pa, poisson_ratio,
                           active):
    if friction.model == "none":
        return np.zeros_like(k)
    if friction.model == "constant":
        return np.full_like(k, friction.coefficient)
    cos_bb = math.cos(geom.base_helix_angle_rad)
    w = geom.face_width_m / c.weight.shape[-1]
    line_length = np.maximum(c.weight, 1e-12) * w / cos_bb
    q = slice_load_t / cos_bb / line_length
    # A slice whose gap the nominal load leaves open still gets the mean line load of its
    # position, so it has a sensible friction coefficient once dynamics close the gap.
    loaded = active & (slice_load_t > 0)
    mean_q = np.where(loaded, q, 0.0).sum(axis=(1, 2)) / np.maximum(loaded.sum(axis=(1, 2)), 1)
    q = np.where(loaded, q, mean_q[:, None, None])
    omega1 = operating.driver_speed_rad_s
    omega2 = omega1 * geom.gear1.teeth / geom.gear2.teeth
    kin = contact_kinematics(np.maximum(x1, 0.0), np.maximum(x2, 0.0), omega1, omega2, geom.base_helix_angle_rad)
    e_star = effective_modulus(youngs_modulus_pa, poisson_ratio)
    _, p0 = hertz_line_contact(np.maximum(q, 0.0), np.maximum(kin.effective_radius_m, 1e-9), e_star)
    mu = xu_friction_coefficient(p0, kin.slide_to_roll, kin.entrainment_velocity_m_s, friction.viscosity_pa_s,
                                 np.maximum(kin.effective_radius_m, 1e-9), friction.roughness_m)
    return np.where(active, mu, 0.0)
