"""Precomputed mesh tables: what the dynamics reads at every mesh-force call.

For roll positions s = r_b1 theta_1 over one revolution of the worn gear (one mesh period when
nothing is worn), every slice in contact is reduced to its stiffness k, its wear gap g, its
friction factor mu*sign/cos(b_b) and its friction arms X1, X2. Sorting the slices of a position
by gap turns the contact nonlinearity sum k max(0, TE - g) into TE*K[j] - KG[j], where j, the
number of closed gaps, is one bisection: that is what makes a call cost microseconds.

The friction coefficient of each slice follows the instantaneous load: it is tabulated as
mu(r) = mu_0 + mu_1 (r - 1) in the mesh load ratio r = N_elastic / N_nominal, with mu_0 the law
at the quasi-static operating point and mu_1 its secant slope over r in LOAD_SPAN (the law is
smooth in the load: Hertz pressure ~ sqrt(r), film thickness ~ r^-0.1), so the mesh force stays
a few table sums (docs/model.md, "Friction and lubrication"). Without wear gaps every slice's
load is r times its nominal load, so r is exact; with gaps it is the mesh mean. The speeds stay
those of the operating point (their dynamic fluctuation is a fraction of a percent).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from user_forces.face_load import face_load_profile
from user_forces.friction import (
    clamp_to_xu_range,
    contact_kinematics,
    iso14179_mean_coefficient,
    xu_friction_coefficient,
)
from user_forces.geometry import StageGeometry
from user_forces.hertz_contact import effective_modulus, hertz_line_contact
from user_forces.lubrication import (
    Oil,
    blok_flash_temperature_k,
    central_film_thickness_m,
    eyring_film_coefficient,
    mean_arithmetic_roughness_m,
    mixed_friction_coefficient,
    roelands_index,
    solid_load_share,
    thermal_reduction_factor,
)
from user_forces.mesh_stiffness import SliceStiffnessTable, slice_contacts
from user_forces.surface_roughness import tooth_wear_depth_m, worn_composite_roughness_m

#: Load ratios whose friction coefficients give the secant slope mu_1 of the load-following law.
LOAD_SPAN = (0.8, 1.25)


#: Fixed-point passes of the film temperature (oil + Blok flash) in the mixed law: the traction
#: depends on it through ln(viscosity) only, so three passes settle mu to well under 0.1 %.
FILM_TEMPERATURE_PASSES = 3


@dataclass(frozen=True)
class FrictionSpec:
    """Friction law and lubricant, SI values unless the name says otherwise.

    `model`: "mixed" (load-sharing mixed EHL: Doleschel's asperity share with
    `boundary_coefficient`, Eyring film traction with a limiting shear stress at the film
    temperature; user_forces.lubrication), "xu" (Xu's EHL law alone, inputs clamped into its
    fitted domain), "iso14179" (ISO/TR 14179-2's mean coefficient on every contact point),
    "constant" (`coefficient`) or "none". `oil` the lubricant (viscosity law, alpha,
    conductivity, traction), `oil_temperature_c` the bulk (inlet) oil temperature,
    `roughness_m` composite RMS roughness S0 of the new flanks, `lubricant_factor` ISO's X_L,
    `roughness_growth` RMS roughness gained per unit wear depth (-), `wear_equivalent_depth_m`
    the depth standing for a flank fully lost to wear (user_forces.surface_roughness),
    `follow_load` False freezes mu at the operating point.
    """

    model: str = "mixed"
    coefficient: float = 0.05
    oil: Oil = field(default_factory=Oil)
    oil_temperature_c: float = 75.0
    roughness_m: float = 0.5e-6
    boundary_coefficient: float = 0.1
    lubricant_factor: float = 1.0
    roughness_growth: float = 0.0
    wear_equivalent_depth_m: float = 20e-6
    follow_load: bool = True

    @property
    def viscosity_pa_s(self):
        """Inlet dynamic viscosity at the oil temperature [Pa s]."""
        return float(self.oil.viscosity_pa_s(self.oil_temperature_c))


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
    `nominal_force_n` is the transverse nominal load the load ratio r is counted from;
    `load_following` says whether the tables carry the friction slope mu_1 (else mu is fixed).
    `lubrication` holds per-slice arrays (n_positions, n_pairs, n_slices) of the state at the
    operating point (see `_slice_friction`), NaN where a slice is not in contact.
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
    nominal_force_n: float = 0.0
    load_following: bool = False
    lubrication: dict = field(default_factory=dict)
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


def build_mesh_table(
    geom: StageGeometry,
    stiffness: SliceStiffnessTable,
    *,
    n_slices,
    operating: OperatingPoint,
    friction: FrictionSpec,
    youngs_modulus_pa,
    poisson_ratio,
    points_per_mesh_period=64,
    wear=None,
    worn_teeth=None,
    back_flank_phase_m=None,
    lead_gap_m=None,
):
    """Mesh table of one stage (see MeshTable). `wear` is a WearMap of the worn gear with
    `worn_teeth` teeth, or None; the table then spans one revolution of that gear. `lead_gap_m`
    (n_slices,) (m, or None) the slices' separation across the face (user_forces.face_load),
    added to their gaps.
    `back_flank_phase_m` (m) builds the table of the unworn back flanks instead, indexed by the
    same roll position s (`mesh_stiffness.slice_contacts`); its friction arms are those on the
    mirrored line of action, where the sliding reverses at the same pitch point."""
    periods = worn_teeth if wear is not None else 1
    n_pos = periods * points_per_mesh_period
    ds = geom.base_pitch_m / points_per_mesh_period
    s = np.arange(n_pos) * ds
    c = slice_contacts(
        s,
        geom,
        n_slices,
        wear=wear,
        worn_teeth=worn_teeth,
        back_flank_phase_m=back_flank_phase_m,
        lead_gap_m=lead_gap_m,
    )
    k = stiffness.slice_stiffness(c)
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
    roughness = _slice_roughness(friction, c, wear)
    iso_mu = iso14179_coefficient(geom, operating, friction, float(np.mean(roughness[active])) if active.any() else 0)
    mu, slope, state = _slice_friction(
        geom,
        c,
        k,
        slice_load_t,
        x1,
        x2,
        operating,
        friction,
        youngs_modulus_pa,
        poisson_ratio,
        active,
        roughness,
        iso_mu,
    )
    # The sign reverses at the pitch point; a slice astride it carries the stiffness-weighted mean.
    sign = np.where(c.weight > 0, stiffness.signed_share(c.u_low_m, c.u_high_m, geom.pitch_point_m), 0.0)
    fric = np.where(active, mu * sign / cos_bb, 0.0)
    fric_slope = np.where(active, slope * sign / cos_bb, 0.0)
    load_following = bool(np.any(fric_slope != 0.0))
    # mu_0 + mu_1 (r - 1) is stored as (mu_0 - mu_1) + mu_1 r: one product by r per call.
    fric_base = fric - fric_slope

    rows = []
    linear = bool(np.all(np.where(active, c.gap_m, 0.0) == 0.0))
    for p in range(n_pos):
        m = active[p].ravel()
        g = c.gap_m[p].ravel()[m]
        order = np.argsort(g, kind="stable")
        g = g[order]
        kk = k[p].ravel()[m][order]
        a1 = x1[p].ravel()[m][order]
        a2 = x2[p].ravel()[m][order]
        cols = [kk, kk * g]
        if load_following:
            # Gear 2's arm is X2 = N1N2 - X1, so its torque follows from the force and gear 1's
            # torque: two columns fewer to read per call.
            for f_col in (fric_base, fric_slope):
                ff = f_col[p].ravel()[m][order] * kk
                cols += [ff, ff * g, ff * a1, ff * a1 * g]
        else:
            ff = fric[p].ravel()[m][order] * kk
            cols += [ff, ff * g, ff * a1, ff * a1 * g, ff * a2, ff * a2 * g]
        rows.append((g.tolist(),) + tuple(np.concatenate(([0.0], np.cumsum(col))).tolist() for col in cols))
    coefficients = ()
    if linear:
        cols = [k]
        if load_following:
            for f_col in (fric_base, fric_slope):
                cols += [f_col * k, f_col * k * x1]
        else:
            cols += [fric * k, fric * k * x1, fric * k * x2]
        coefficients = tuple((np.where(active, col, 0.0).reshape(n_pos, -1).sum(axis=1)).tolist() for col in cols)
    normal = slice_load_t / cos_bb
    ff_n = np.where(active, mu * sign, 0.0) * normal
    return MeshTable(
        geometry=geom,
        position_step_m=ds,
        n_positions=n_pos,
        rows=rows,
        linear=linear,
        coefficients=coefficients,
        roll_positions_m=s,
        static_te_m=te0,
        loaded_stiffness_n_m=force_t / te0,
        unloaded_stiffness_n_m=np.where(active & (c.gap_m <= 0.0), k, 0.0).sum(axis=(1, 2)),
        friction_force_n=ff_n.sum(axis=(1, 2)),
        friction_torque_1_nm=(ff_n * x1).sum(axis=(1, 2)),
        friction_torque_2_nm=-(ff_n * x2).sum(axis=(1, 2)),
        worn_teeth=worn_teeth if wear is not None else None,
        nominal_force_n=force_t,
        load_following=load_following,
        lubrication={key: np.where(active, v, np.nan) for key, v in state.items()}
        | {
            "friction_coefficient": np.where(active, mu, np.nan),
            "normal_load_n": np.where(active, normal, np.nan),
            "x1_m": x1,
            "x2_m": x2,
        },
        info={
            "mean_friction_coefficient": float(mu[active].mean()) if active.any() else 0.0,
            "slices_per_position": float(active.sum(axis=(1, 2)).mean()),
            "iso14179_mean_coefficient": iso_mu,
            "face_load": face_load_profile(slice_load_t, geom.face_width_m / n_slices),
            # Every slice that can touch, whatever its gap: the stiffness of the aligned face.
            "contact_stiffness_n_m": float(np.where(active, k, 0.0).sum(axis=(1, 2)).mean()),
        },
    )


def _slice_roughness(friction: FrictionSpec, c, wear):
    """Composite roughness (m) per slice: S0, or the worn-flank law for the worn gear's teeth."""
    if wear is None or friction.roughness_growth == 0.0:
        return np.full(c.weight.shape, friction.roughness_m)
    depth = tooth_wear_depth_m(wear, friction.wear_equivalent_depth_m)
    return worn_composite_roughness_m(friction.roughness_m, depth, friction.roughness_growth)[c.tooth]


def iso14179_coefficient(geom: StageGeometry, operating: OperatingPoint, friction: FrictionSpec, roughness_m):
    """ISO/TR 14179-2's mean coefficient of the stage at the operating point (user_forces.friction):
    F_bt / b from the driver torque, the sum velocity and the normal-plane reduced radius at the
    pitch point, the inlet viscosity, Ra from the composite RMS `roughness_m` [m] (0: returns 0)."""
    omega1 = abs(operating.driver_speed_rad_s)
    if not (roughness_m > 0 and omega1 > 0 and operating.driver_torque_nm > 0):
        return 0.0
    x1 = geom.start_of_contact_m + geom.pitch_point_m
    a1, a2 = geom.roll_distances_m(np.array([geom.pitch_point_m]))
    n1n2 = float(a1[0] + a2[0])
    x2 = n1n2 - x1
    omega2 = omega1 * geom.gear1.teeth / geom.gear2.teeth
    radius = x1 * x2 / n1n2 / math.cos(geom.base_helix_angle_rad)
    return iso14179_mean_coefficient(
        operating.driver_torque_nm / geom.gear1.base_radius_m / geom.face_width_m,
        omega1 * x1 + omega2 * x2,
        radius,
        friction.viscosity_pa_s,
        float(mean_arithmetic_roughness_m(roughness_m)),
        friction.lubricant_factor,
    )


def _slice_friction(
    geom, c, k, slice_load_t, x1, x2, operating, friction, youngs_modulus_pa, poisson_ratio, active, roughness, iso_mu
):
    """(mu_0, mu_1, state) per slice: the coefficient at the operating point, its slope in the load
    ratio r (see the module docstring) and a dict of the lubrication state at the operating point:
    line load (N/m), max Hertz pressure (Pa), Hertz half-width (m), central film thickness (m,
    thermally reduced), its thermal factor, film ratio, composite roughness (m), asperity share,
    sliding and entrainment speeds (m/s), Blok flash temperature (K) of the final coefficient."""
    zeros = np.zeros_like(k)
    cos_bb = math.cos(geom.base_helix_angle_rad)
    w = geom.face_width_m / c.weight.shape[-1]
    line_length = np.maximum(c.weight, 1e-12) * w / cos_bb
    q = slice_load_t / cos_bb / line_length
    # A slice whose gap the nominal load leaves open still gets the mean line load of its
    # position, so it has a sensible friction coefficient once dynamics close the gap.
    loaded = active & (slice_load_t > 0)
    mean_q = np.where(loaded, q, 0.0).sum(axis=(1, 2)) / np.maximum(loaded.sum(axis=(1, 2)), 1)
    q = np.where(loaded, q, mean_q[:, None, None])
    q = np.where(active & (q > 0), q, 1.0)  # placeholder where nothing is evaluated
    omega1 = operating.driver_speed_rad_s
    omega2 = omega1 * geom.gear1.teeth / geom.gear2.teeth
    kin = contact_kinematics(np.maximum(x1, 0.0), np.maximum(x2, 0.0), omega1, omega2, geom.base_helix_angle_rad)
    radius = np.maximum(kin.effective_radius_m, 1e-9)
    e_star = effective_modulus(youngs_modulus_pa, poisson_ratio)
    oil, t_oil = friction.oil, friction.oil_temperature_c
    eta0 = friction.viscosity_pa_s
    phi_t = thermal_reduction_factor(
        kin.entrainment_velocity_m_s,
        kin.slide_to_roll,
        eta0,
        oil.temperature_viscosity_1_k(t_oil),
        oil.thermal_conductivity_w_mk,
    )
    ra = mean_arithmetic_roughness_m(roughness)
    z = float(roelands_index(eta0, oil.pressure_viscosity_1_pa))
    v1, v2 = kin.rolling_speed_1_m_s, kin.rolling_speed_2_m_s
    sliding = active & (kin.slide_to_roll != 0)

    def film(load_per_length):
        half_width, p0 = hertz_line_contact(load_per_length, radius, e_star)
        h_c = phi_t * central_film_thickness_m(
            kin.entrainment_velocity_m_s, eta0, oil.pressure_viscosity_1_pa, radius, load_per_length, e_star
        )
        return half_width, p0, h_c

    def law(load_per_length):
        half_width, p0, h_c = film(load_per_length)
        if friction.model == "xu":
            args, _ = clamp_to_xu_range(
                p0[sliding],
                kin.slide_to_roll[sliding],
                kin.entrainment_velocity_m_s[sliding],
                eta0,
                radius[sliding],
                roughness[sliding],
            )
            mu = zeros.copy()
            mu[sliding] = xu_friction_coefficient(*args)
            return mu
        if friction.model == "iso14179":
            return np.where(active, iso_mu * (load_per_length / q) ** 0.2, 0.0)
        xi = solid_load_share(h_c, ra)
        # Evaluated on the slices in contact only (about a third of the table): every step is
        # elementwise, so their values are those of the whole table's, at a third of the cost.
        p0_a, dv_a, h_a, xi_a, q_a, v1_a, v2_a, b_a = (
            np.broadcast_to(a, k.shape)[active]
            for a in (p0, kin.sliding_velocity_m_s, h_c, xi, load_per_length, v1, v2, half_width)
        )
        t_film = np.full(p0_a.shape, t_oil)
        for _ in range(FILM_TEMPERATURE_PASSES):
            mu_film = eyring_film_coefficient(p0_a, dv_a, h_a, oil.viscosity_pa_s(t_film), z, oil)
            mu_a = mixed_friction_coefficient(xi_a, mu_film, friction.boundary_coefficient)
            t_film = t_oil + blok_flash_temperature_k(mu_a, q_a, v1_a, v2_a, b_a)
        mu = zeros.copy()
        mu[active] = mu_a
        return mu

    half_width, p0, h_c = film(q)
    state = {
        "line_load_n_m": q,
        "max_pressure_pa": p0,
        "half_width_m": half_width,
        "central_film_thickness_m": h_c,
        "thermal_factor": phi_t,
        "film_ratio": h_c / roughness,
        "roughness_m": roughness,
        "solid_share": solid_load_share(h_c, ra),
        "sliding_velocity_m_s": kin.sliding_velocity_m_s,
        "entrainment_velocity_m_s": kin.entrainment_velocity_m_s,
    }
    slope = zeros
    if friction.model in ("none", "constant"):
        # The film is the lubricant's whatever the friction law; only the coefficient changes.
        mu0 = zeros if friction.model == "none" else np.where(active, friction.coefficient, 0.0)
    else:
        mu0 = law(q)
        if friction.follow_load:
            lo, hi = LOAD_SPAN
            slope = (law(hi * q) - law(lo * q)) / (hi - lo)
            # Bounded so that mu stays >= 0 for load ratios 0..3, the range dynamic meshes visit.
            slope = np.clip(slope, -0.5 * mu0, mu0)
    state["flash_temperature_k"] = blok_flash_temperature_k(mu0, q, v1, v2, half_width)
    return mu0, slope, state
