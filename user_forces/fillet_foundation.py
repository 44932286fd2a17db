"""Fillet-foundation (gear body) compliance of one tooth, after Sainsot et al. (2004).

The tooth is not clamped in a rigid body: the rim under the tooth root deforms too. Sainsot,
Velex and Duverger ("Contribution of gear body to tooth deflections - a new bidimensional
analytical formula", J. Mech. Des. 126, 2004) fitted that deflection from finite elements as

    1/k_f = cos^2(beta) / (E w) * [L* (u_f/S_f)^2 + M* (u_f/S_f) + P* (1 + Q* tan^2(beta))]

with L*, M*, P*, Q* polynomials in h_fi = r_f / r_int and theta_f (MODEL.md section 3).
The formula is a plane-strain fit: it carries E, not E / (1 - nu^2), by construction.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "SAINSOT_COEFFICIENTS",
    "sainsot_coefficients",
    "fillet_foundation_compliance",
]

# Rows: X in (L*, M*, P*, Q*); columns A..F of
#   X(h_fi, theta_f) = A/theta_f^2 + B h_fi^2 + C h_fi/theta_f + D/theta_f + E h_fi + F
# Values as printed in Sainsot et al. 2004, Table 1 (restated in MODEL.md section 3).
SAINSOT_COEFFICIENTS: dict[str, tuple[float, float, float, float, float, float]] = {
    "L": (-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045),
    "M": (60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086),
    "P": (-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236),
    "Q": (-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904),
}


def sainsot_coefficients(h_fi, theta_f_rad):
    """Sainsot's dimensionless coefficients L*, M*, P*, Q*.

    Parameters
    ----------
    h_fi : float or array_like
        Root radius over bore radius, r_f / r_int (dimensionless, > 1).
    theta_f_rad : float or array_like
        Half tooth angle at the root circle (rad), broadcastable with `h_fi`.

    Returns
    -------
    dict
        Keys "L", "M", "P", "Q", each an ndarray of the broadcast shape (dimensionless).
    """
    h = np.asarray(h_fi, dtype=float)
    th = np.asarray(theta_f_rad, dtype=float)
    out = {}
    for name, (a, b, c, d, e, f) in SAINSOT_COEFFICIENTS.items():
        out[name] = a / th**2 + b * h**2 + c * h / th + d / th + e * h + f
    return out


def fillet_foundation_compliance(
    load_angle_rad,
    u_f_m,
    s_f_m,
    theta_f_rad,
    root_radius_m,
    bore_radius_m,
    youngs_modulus_pa,
    width_m,
):
    """Fillet-foundation compliance 1/k_f of one tooth slice (m/N).

    Parameters
    ----------
    load_angle_rad : array_like
        Load angle beta (rad): angle between the line of action and the normal to the tooth
        centre line at the contact point; any shape.
    u_f_m : array_like
        Distance (m) from the root chord (the line of S_f) to the point where the load line
        crosses the tooth centre line, broadcastable with `load_angle_rad`.
    s_f_m : float
        Tooth thickness at the root circle (m), the chord between the two fillet ends.
    theta_f_rad : float
        Half tooth angle at the root circle (rad).
    root_radius_m : float
        Root (dedendum) circle radius r_f (m).
    bore_radius_m : float
        Bore radius r_int (m), 0 < r_int < r_f.
    youngs_modulus_pa : float
        Young's modulus E (Pa).
    width_m : float
        Slice width w (m).

    Returns
    -------
    ndarray
        Compliance (m/N), of the broadcast shape of `load_angle_rad` and `u_f_m`.

    Raises
    ------
    ValueError
        If a radius, thickness, angle, modulus or width is not positive, or r_int >= r_f.
    """
    for name, value in (
        ("s_f_m", s_f_m),
        ("theta_f_rad", theta_f_rad),
        ("root_radius_m", root_radius_m),
        ("bore_radius_m", bore_radius_m),
        ("youngs_modulus_pa", youngs_modulus_pa),
        ("width_m", width_m),
    ):
        if not np.all(np.asarray(value) > 0):
            raise ValueError(f"{name} must be > 0, got {value!r}")
    if not bore_radius_m < root_radius_m:
        raise ValueError(
            f"bore_radius_m must be < root_radius_m ({root_radius_m!r}), got {bore_radius_m!r}"
        )
    beta = np.asarray(load_angle_rad, dtype=float)
    ratio = np.asarray(u_f_m, dtype=float) / s_f_m
    c = sainsot_coefficients(root_radius_m / bore_radius_m, theta_f_rad)
    bracket = c["L"] * ratio**2 + c["M"] * ratio + c["P"] * (1.0 + c["Q"] * np.tan(beta) ** 2)
    return np.cos(beta) ** 2 / (youngs_modulus_pa * width_m) * bracket
