"""Mesh stiffness after ISO 6336-1:2006, method B (clause 9).

An empirical, independent estimate of the same quantity the potential-energy slices compute:
the single-pair stiffness c' and the mean mesh stiffness c_gamma per unit face width. It is
used as a cross-check of the slice model and in `gearbox-mbs mesh` output.

Units: inputs SI (m, rad); outputs in ISO's own units, N/(mm um) for stiffness per unit face
width and mm um / N for the flexibility q' (1 N/(mm um) = 1e9 N/m per metre of face width).
"""

from __future__ import annotations

import math

__all__ = [
    "ISO6336_Q_COEFFICIENTS",
    "LOW_LOAD_LIMIT_N_MM",
    "blank_factor",
    "equivalent_teeth",
    "face_load_factor",
    "iso6336_stiffness",
    "low_load_factor",
    "specific_load_n_mm",
]

# C1..C9 of ISO 6336-1:2006 eq. (72) (mm um / N), for the minimum flexibility q' of a tooth pair.
ISO6336_Q_COEFFICIENTS = (
    0.04723,
    0.15551,
    0.25791,
    -0.00635,
    -0.11654,
    -0.00193,
    -0.24188,
    0.00529,
    0.00182,
)

# Correction factor C_M of ISO 6336-1 (theoretical vs. measured stiffness of solid gears).
_C_M = 0.8

# ISO 6336-1 method B: below this specific load F_t K_A / b (N/mm) the single-pair stiffness
# is reduced by (F_t K_A / b / 100)^0.25 (fewer asperities and less of the flank in contact).
LOW_LOAD_LIMIT_N_MM = 100.0


def specific_load_n_mm(tangential_force_n, face_width_m, application_factor=1.0):
    """ISO's specific load F_t K_A / b in N per mm of face width.

    Parameters
    ----------
    tangential_force_n : float
        Nominal transverse tangential force at the reference cylinder F_t (N), > 0.
    face_width_m : float
        Face width b (m), > 0.
    application_factor : float
        K_A (dimensionless), >= 1; 1 when the dynamics are modelled rather than factored in.

    Returns
    -------
    float
        F_t K_A / b (N/mm).

    Raises
    ------
    ValueError
        Naming the argument that is out of range.
    """
    if not (math.isfinite(tangential_force_n) and tangential_force_n > 0.0):
        raise ValueError(f"tangential_force_n must be finite and > 0, got {tangential_force_n!r}")
    if not face_width_m > 0.0:
        raise ValueError(f"face_width_m must be > 0, got {face_width_m!r}")
    if not application_factor >= 1.0:
        raise ValueError(f"application_factor must be >= 1, got {application_factor!r}")
    return tangential_force_n * application_factor / (face_width_m * 1e3)


def low_load_factor(specific_load):
    """ISO 6336-1 method B low-load factor of c': (w / 100)^0.25 below w = 100 N/mm, else 1.

    Parameters
    ----------
    specific_load : float
        F_t K_A / b (N/mm), > 0 (see `specific_load_n_mm`).

    Returns
    -------
    float
        Factor on c' and c_gamma (dimensionless), in (0, 1].

    Raises
    ------
    ValueError
        If specific_load is not finite and positive.
    """
    if not (math.isfinite(specific_load) and specific_load > 0.0):
        raise ValueError(f"specific_load must be finite and > 0, got {specific_load!r}")
    return min(1.0, (specific_load / LOW_LOAD_LIMIT_N_MM) ** 0.25)


def equivalent_teeth(teeth, helix_angle_rad, normal_pressure_angle_rad):
    """Virtual (equivalent spur) number of teeth z_n = z / (cos^2(beta_b) cos(beta)).

    Parameters
    ----------
    teeth : int or float
        Number of teeth z.
    helix_angle_rad : float
        Reference helix angle beta (rad).
    normal_pressure_angle_rad : float
        Normal pressure angle alpha_n (rad).

    Returns
    -------
    float
        z_n (dimensionless).
    """
    beta_b = math.asin(math.sin(helix_angle_rad) * math.cos(normal_pressure_angle_rad))
    return teeth / (math.cos(beta_b) ** 2 * math.cos(helix_angle_rad))


def blank_factor(blank, *, name="blank"):
    """Gear blank factor C_R of ISO 6336-1 for one gear.

    C_R = 1 + ln(b_s/b) / (5 exp(s_R / (5 m_n))), with b_s/b clipped to [0.2, 1.2]
    (the range the formula was fitted on); C_R = 1 for a solid blank.

    Parameters
    ----------
    blank : None or dict
        None for a solid blank, else {"web_thickness_ratio": b_s/b, "rim_thickness_ratio":
        s_R/m_n} (both dimensionless, > 0).
    name : str
        Argument name used in error messages.

    Returns
    -------
    float
        C_R (dimensionless).
    """
    if blank is None:
        return 1.0
    try:
        web = float(blank["web_thickness_ratio"])
        rim = float(blank["rim_thickness_ratio"])
    except (KeyError, TypeError) as exc:
        raise ValueError(
            f"{name} must be None or a dict with 'web_thickness_ratio' and 'rim_thickness_ratio', got {blank!r}"
        ) from exc
    if not web > 0:
        raise ValueError(f"{name}['web_thickness_ratio'] must be > 0, got {web!r}")
    if not rim > 0:
        raise ValueError(f"{name}['rim_thickness_ratio'] must be > 0, got {rim!r}")
    web = min(max(web, 0.2), 1.2)
    return 1.0 + math.log(web) / (5.0 * math.exp(rim / 5.0))


def iso6336_stiffness(
    *,
    teeth_1,
    teeth_2,
    profile_shift_1,
    profile_shift_2,
    helix_angle_rad,
    normal_pressure_angle_rad,
    face_width_m,
    transverse_contact_ratio,
    rack_dedendum_coefficient=1.25,
    blank_1=None,
    blank_2=None,
    tangential_force_n=None,
    application_factor=1.0,
):
    """Single-pair and mesh stiffness of an external gear pair, ISO 6336-1:2006 method B.

    Parameters
    ----------
    teeth_1, teeth_2 : int
        Numbers of teeth of pinion and wheel (>= 5; external gears only).
    profile_shift_1, profile_shift_2 : float
        Normal profile shift coefficients x1, x2 (dimensionless).
    helix_angle_rad : float
        Reference helix angle beta (rad), 0 <= beta < 45 deg.
    normal_pressure_angle_rad : float
        Normal pressure angle alpha_n of the basic rack (rad), in (0, 45 deg).
    face_width_m : float
        Common face width b (m), > 0. Method B values are per unit face width, so b only
        enters through the validity check here.
    transverse_contact_ratio : float
        eps_alpha (dimensionless), >= 1.
    rack_dedendum_coefficient : float
        Basic rack dedendum h_fP / m_n (dimensionless), in (0, 2].
    blank_1, blank_2 : None or dict
        None for a solid blank, else {"web_thickness_ratio": b_s/b, "rim_thickness_ratio":
        s_R/m_n}; see `blank_factor`.
    tangential_force_n : float, optional
        Nominal tangential force at the reference cylinder F_t (N), > 0: adds the low-load
        values (see Returns).
    application_factor : float
        K_A (dimensionless), >= 1, used with `tangential_force_n`.

    Returns
    -------
    dict
        "z_n1", "z_n2": virtual numbers of teeth; "q_prime": minimum flexibility of a tooth
        pair (mm um / N); "c_prime_th": theoretical single-pair stiffness 1/q';
        "c_prime": single-pair stiffness c'_th C_M C_R C_B cos(beta); "c_gamma_alpha":
        mean mesh stiffness c' (0.75 eps_alpha + 0.25); "c_gamma_beta": 0.85 c_gamma_alpha
        (stiffnesses in N/(mm um), ISO's units); "C_M", "C_R", "C_B": the factors.
        With `tangential_force_n` also "specific_load_n_mm" (F_t K_A / b, N/mm),
        "low_load_factor", "c_prime_low_load" = c' times it and "c_gamma_alpha_low_load".

    Raises
    ------
    ValueError
        Naming the argument, for input outside the range of the method.
    """
    for name, z in (("teeth_1", teeth_1), ("teeth_2", teeth_2)):
        try:
            ok = math.isfinite(float(z)) and float(z) == int(z) and z >= 5
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ValueError(f"{name} must be an integer >= 5, got {z!r}")
    for name, x in (("profile_shift_1", profile_shift_1), ("profile_shift_2", profile_shift_2)):
        if not -3.0 <= x <= 3.0:
            raise ValueError(f"{name} must be in [-3, 3], got {x!r}")
    if not 0.0 <= helix_angle_rad < math.radians(45.0):
        raise ValueError(f"helix_angle_rad must be in [0, 45 deg), got {helix_angle_rad!r}")
    if not 0.0 < normal_pressure_angle_rad < math.radians(45.0):
        raise ValueError(f"normal_pressure_angle_rad must be in (0, 45 deg), got {normal_pressure_angle_rad!r}")
    if not face_width_m > 0.0:
        raise ValueError(f"face_width_m must be > 0, got {face_width_m!r}")
    if not 1.0 <= transverse_contact_ratio < 5.0:
        raise ValueError(f"transverse_contact_ratio must be in [1, 5), got {transverse_contact_ratio!r}")
    if not 0.0 < rack_dedendum_coefficient <= 2.0:
        raise ValueError(f"rack_dedendum_coefficient must be in (0, 2], got {rack_dedendum_coefficient!r}")

    z_n1 = equivalent_teeth(teeth_1, helix_angle_rad, normal_pressure_angle_rad)
    z_n2 = equivalent_teeth(teeth_2, helix_angle_rad, normal_pressure_angle_rad)
    c1, c2, c3, c4, c5, c6, c7, c8, c9 = ISO6336_Q_COEFFICIENTS
    x1, x2 = profile_shift_1, profile_shift_2
    q_prime = c1 + c2 / z_n1 + c3 / z_n2 + c4 * x1 + c5 * x1 / z_n1 + c6 * x2 + c7 * x2 / z_n2 + c8 * x1**2 + c9 * x2**2
    c_prime_th = 1.0 / q_prime

    c_r1 = blank_factor(blank_1, name="blank_1")
    c_r2 = blank_factor(blank_2, name="blank_2")
    # ISO: the webbed gear governs (even if its clipped b_s/b = 1.2 gives C_R > 1); of two
    # webbed gears the less stiff one (smaller C_R).
    if blank_1 is None and blank_2 is None:
        c_r = 1.0
    elif blank_1 is None:
        c_r = c_r2
    elif blank_2 is None:
        c_r = c_r1
    else:
        c_r = min(c_r1, c_r2)
    alpha_n_deg = math.degrees(normal_pressure_angle_rad)
    c_b = (1.0 + 0.5 * (1.2 - rack_dedendum_coefficient)) * (1.0 - 0.02 * (20.0 - alpha_n_deg))
    c_prime = c_prime_th * _C_M * c_r * c_b * math.cos(helix_angle_rad)
    c_gamma_alpha = c_prime * (0.75 * transverse_contact_ratio + 0.25)
    out = {
        "z_n1": z_n1,
        "z_n2": z_n2,
        "q_prime": q_prime,
        "c_prime_th": c_prime_th,
        "c_prime": c_prime,
        "c_gamma_alpha": c_gamma_alpha,
        "c_gamma_beta": 0.85 * c_gamma_alpha,
        "C_M": _C_M,
        "C_R": c_r,
        "C_B": c_b,
    }
    if tangential_force_n is not None:
        w = specific_load_n_mm(tangential_force_n, face_width_m, application_factor)
        f = low_load_factor(w)
        out.update(
            specific_load_n_mm=w,
            low_load_factor=f,
            c_prime_low_load=c_prime * f,
            c_gamma_alpha_low_load=c_gamma_alpha * f,
        )
    return out


def face_load_factor(mismatch_m, mesh_stiffness_per_width_n_m2, face_width_m, force_n):
    """ISO 6336-1:2006 method C's face-load factor K_Hbeta of a linear mismatch.

    `mismatch_m` F_beta_y (m, its magnitude counts), `mesh_stiffness_per_width_n_m2` c_gamma
    (N/m per m of face width), `face_width_m` b (m), `force_n` F_m (N, along the same direction
    as the stiffness). A bed of uniform springs under a linear gap: 1 + F_beta_y c_gamma b /
    (2 F_m) while the whole face carries load (that value <= 2), else sqrt(2 F_beta_y c_gamma b
    / F_m), the load then reaching only over the length sqrt(2 F_m b / (c_gamma F_beta_y)).
    """
    x = abs(mismatch_m) * mesh_stiffness_per_width_n_m2 * face_width_m / force_n
    k = 1.0 + 0.5 * x
    return k if k <= 2.0 else math.sqrt(2.0 * x)
