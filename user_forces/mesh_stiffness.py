"""Sliced mesh stiffness of a helical pair (the paper's Eqs. 1-2), SI units.

The face width is cut into `n_slices` thin spur slices. A slice centred at z sees the contact
position u = D - z tan(b_b) of its tooth pair, and its stiffness is the potential-energy
series of Hertz, both gears' bending, shear, axial compression and fillet foundation,
read from a per-stage table against u computed once. Each slice's stiffness is the integral
of the stiffness per unit face width over its exact clipped share of the contact line (the part
of the slice's line segment that lies on the loaded path), so a slice enters and leaves the
path continuously and the sum over slices is the integral over the whole contact line whatever
the slice count (docs/model.md, "Slice integration"): the slices matter only where wear gives
each its own gap.

Wear enters as a transverse separation per slice (wear depth / cos b_b): a slice carries load
only once the transmission error closes its gap; an infinite depth (the `seed` model's lost
zone) removes that part of the flank from contact altogether.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from user_forces.contact_lines import pair_leading_ends
from user_forces.geometry import StageGeometry
from user_forces.tooth_compliance import hertz_stiffness, tooth_slice_compliance


@dataclass(frozen=True)
class SliceStiffnessTable:
    """Stiffness of one slice in contact versus path position u.

    profile_positions_m: (n,) u from 0 to L_CD; stiffness_n_m: (n,) N/m for a slice of width
    `slice_width_m`; also the compliance parts (m/N) for plots and checks.
    """

    profile_positions_m: np.ndarray
    stiffness_n_m: np.ndarray
    slice_width_m: float
    compliance_parts: dict

    def at(self, u_m):
        """Slice stiffness (N/m) at path positions u (m), linear in u, clipped to the path."""
        return np.interp(u_m, self.profile_positions_m, self.stiffness_n_m)

    def integral(self, u_m):
        """Antiderivative (N) of `at` from u = 0 to u (m, any shape, inside [0, L_CD]): exact for
        the piecewise-linear table."""
        u = np.asarray(u_m, dtype=float)
        x, k = self.profile_positions_m, self.stiffness_n_m
        nodes = np.concatenate(([0.0], np.cumsum(0.5 * (k[1:] + k[:-1]) * np.diff(x))))
        j = np.clip(np.searchsorted(x, u, side="right") - 1, 0, x.size - 2)
        d = u - x[j]
        slope = (k[j + 1] - k[j]) / (x[j + 1] - x[j])
        return nodes[j] + d * (k[j] + 0.5 * slope * d)

    def mean_over(self, low_m, high_m):
        """Mean slice stiffness (N/m) over path intervals [low, high] (m, same shapes); `at(low)`
        where an interval is shorter than 1e-9 L_CD (a point: the spur limit, or no share)."""
        low, high = np.asarray(low_m, dtype=float), np.asarray(high_m, dtype=float)
        span = high - low
        point = span <= 1e-9 * self.profile_positions_m[-1]
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = (self.integral(high) - self.integral(low)) / np.where(point, 1.0, span)
        return np.where(point, self.at(low), mean)

    def slice_stiffness(self, contacts):
        """Stiffness (N/m) of every slice of `contacts` (SliceContacts): its loaded fraction times
        the mean stiffness over its clipped share [u_low_m, u_high_m] of the contact line, i.e. the
        integral of the stiffness per unit face width over that share."""
        return contacts.weight * self.mean_over(contacts.u_low_m, contacts.u_high_m)

    def signed_share(self, low_m, high_m, pitch_m):
        """Stiffness-weighted mean of the friction sign (+1 before the pitch point u = `pitch_m`,
        -1 after it, user_forces.friction.friction_sign) over path intervals [low, high] (m): a
        slice crossing the pitch point reverses its friction continuously, not at once."""
        low, high = np.asarray(low_m, dtype=float), np.asarray(high_m, dtype=float)
        mid = np.clip(pitch_m, low, high)
        total = self.integral(high) - self.integral(low)
        before = self.integral(mid) - self.integral(low)
        point = (high - low) <= 1e-9 * self.profile_positions_m[-1]
        with np.errstate(invalid="ignore", divide="ignore"):
            share = (2.0 * before - total) / np.where(point, 1.0, total)
        return np.where(point, np.sign(pitch_m - low), share)


def tooth_outline(gear, geom: StageGeometry) -> dict:
    """Keyword arguments of `tooth_compliance.tooth_root_geometry` (teeth, radii in m, the
    transverse pressure angle in rad, the pitch tooth thickness in m) for `gear`, one GearGeometry
    of the stage `geom`: the outline every tooth-compliance function of that gear is built on."""
    return {
        "teeth": gear.teeth,
        "base_radius_m": gear.base_radius_m,
        "pitch_radius_m": gear.pitch_radius_m,
        "transverse_pressure_angle_rad": geom.transverse_pressure_angle_rad,
        "pitch_tooth_thickness_m": gear.pitch_tooth_thickness_m,
        "tip_radius_m": gear.tip_radius_m,
        "root_radius_m": gear.root_radius_m,
        "root_fillet_radius_m": gear.root_fillet_radius_m,
    }


def slice_stiffness_table(
    geom: StageGeometry, *, youngs_modulus_pa, poisson_ratio, n_slices, n_profile=121, gear_body="local"
):
    """Per-slice stiffness of the pair along the path of contact (computed once per stage).

    Returns a SliceStiffnessTable over n_profile points of u in [0, L_CD]; `gear_body` as in
    `fillet_foundation.fillet_foundation_compliance`.
    """
    w = geom.face_width_m / n_slices
    u = np.linspace(0.0, geom.path_of_contact_m, n_profile)
    x1, x2 = geom.roll_distances_m(u)
    parts = {}
    total = 1.0 / hertz_stiffness(youngs_modulus_pa, poisson_ratio, w) * np.ones_like(u)
    parts["hertz"] = total.copy()
    for name, gear, x in (("gear1", geom.gear1, x1), ("gear2", geom.gear2, x2)):
        c = tooth_slice_compliance(
            np.sqrt(gear.base_radius_m**2 + x**2),
            **tooth_outline(gear, geom),
            bore_radius_m=gear.bore_radius_m,
            youngs_modulus_pa=youngs_modulus_pa,
            poisson_ratio=poisson_ratio,
            width_m=w,
            gear_body=gear_body,
        )
        for key in ("bending", "shear", "axial", "fillet"):
            parts[f"{name}_{key}"] = np.asarray(c[key])
        total = total + np.asarray(c["total"])
    return SliceStiffnessTable(u, 1.0 / total, w, parts)


@dataclass(frozen=True)
class SliceContacts:
    """Every slice of every tooth pair that can touch, at a set of roll positions.

    Arrays of shape (n_positions, n_pairs, n_slices): path position u (m) of the middle of the
    slice's loaded share (of the slice centre, clipped to the path, where it has none), loaded
    `weight` (0..1, the exact fraction of the slice's width on the loaded path), transverse
    `gap_m` (m, from wear; inf where nothing is loaded), `tooth` (index of the worn gear's tooth
    in that pair) and the loaded share itself, the path interval [`u_low_m`, `u_high_m`] (m; a
    point in the spur limit).
    """

    u_m: np.ndarray
    weight: np.ndarray
    gap_m: np.ndarray
    tooth: np.ndarray
    u_low_m: np.ndarray
    u_high_m: np.ndarray


def slice_contacts(
    roll_position_m,
    geom: StageGeometry,
    n_slices,
    wear=None,
    worn_teeth=None,
    n_sub=8,
    back_flank_phase_m=None,
    lead_gap_m=None,
):
    """Slices in contact at roll positions s = r_b1 theta_1 (m), shape (n_positions,).

    A slice of width w = b / n_slices covers the path interval of length w tan(b_b) that its
    contact line crosses; its loaded share is that interval clipped to the path [0, L_CD] and,
    with `wear` (a user_forces.wear.WearMap of the worn gear, `worn_teeth` its tooth count),
    to the part not lost to wear (an infinite depth, allowed only as a zone at the start of the
    profile: the `seed` "one_ended" map; its edge lies midway between the profile points). The
    gap is the mean finite wear depth over the share (`n_sub` midpoints, depth linear along the
    profile) / cos(b_b). With `back_flank_phase_m` = c (m, `user_forces.backlash.
    back_flank_phase_m`) the slices are those of the back flanks, unworn: a slice at drive-path
    position u touches at back-path position c - u of the mirrored line of action, and the
    positions are on that path. `lead_gap_m` (n_slices,) (m, or None) adds each slice's
    transverse separation across the face (user_forces.face_load.lead_separation_m: misalignment,
    crowning, end relief) to its gap, the same on every tooth pair.
    """
    s = np.atleast_1d(np.asarray(roll_position_m, dtype=float))
    tan_bb = float(np.tan(geom.base_helix_angle_rad))
    b, length = geom.face_width_m, geom.path_of_contact_m
    ends = pair_leading_ends(
        s,
        base_pitch_m=geom.base_pitch_m,
        path_of_contact_m=length,
        face_width_m=b,
        base_helix_angle_rad=geom.base_helix_angle_rad,
    )
    n_pairs = ends.shape[-1]
    w = b / n_slices
    z_low = np.arange(n_slices) * w
    d = ends[:, :, None]
    # The slice's line segment on the path (drive-path coordinates), lower end first.
    low, high = d - (z_low + w) * tan_bb, d - z_low * tan_bb
    if back_flank_phase_m is not None:
        if wear is not None:
            raise ValueError("wear: allowed only on the drive flanks (back_flank_phase_m is given)")
        low, high = back_flank_phase_m - high, back_flank_phase_m - low
    pair_number = np.floor(s / geom.base_pitch_m).astype(np.int64)[:, None] - np.arange(n_pairs)[None, :]
    tooth = np.zeros(pair_number.shape, dtype=np.int64) if wear is None else np.mod(pair_number, worn_teeth)
    tooth3 = np.broadcast_to(tooth[:, :, None], low.shape)
    sl = np.broadcast_to(np.arange(n_slices)[None, None, :], low.shape)
    lo = np.maximum(low, 0.0)
    if wear is not None:
        lost_end, finite_depth = _lost_zones(wear)
        lo = np.maximum(lo, lost_end[tooth3, sl])
    hi = np.minimum(high, length)
    if tan_bb < 1e-12:  # spur: the segment is a point, the slice all on or all off the path
        weight = ((low >= lo) & (low <= hi)).astype(float)
        hi = lo = np.clip(low, 0.0, length)
    else:
        weight = np.clip((hi - lo) / (w * tan_bb), 0.0, 1.0)
        hi = np.maximum(hi, lo)
    loaded = weight > 0.0
    centre = np.clip(0.5 * (low + high), 0.0, length)
    lo, hi = np.where(loaded, lo, centre), np.where(loaded, hi, centre)
    if wear is None:
        gap = np.zeros(weight.shape)
    else:
        prof = np.asarray(wear.profile_positions_m)
        u_sub = lo[..., None] + (hi - lo)[..., None] * ((np.arange(n_sub) + 0.5) / n_sub)
        # Linear interpolation along the profile of each (tooth, slice) depth row.
        x = np.clip(np.interp(u_sub, prof, np.arange(prof.size, dtype=float)), 0.0, prof.size - 1.0)
        j = np.minimum(np.floor(x).astype(np.int64), prof.size - 2)
        a = x - j
        k3, s3 = tooth3[..., None], sl[..., None]
        depth = (1.0 - a) * finite_depth[k3, j, s3] + a * finite_depth[k3, j + 1, s3]
        gap = depth.mean(axis=-1)
    gap = gap / np.cos(geom.base_helix_angle_rad)
    if lead_gap_m is not None:
        gap = gap + np.asarray(lead_gap_m, dtype=float)
    gap = np.where(loaded, gap, np.inf)
    return SliceContacts(0.5 * (lo + hi), weight, gap, tooth3.copy(), lo, hi)


def _lost_zones(wear):
    """(edge (n_teeth, n_slices) m, depth (n_teeth, n_profile, n_slices) m) of a WearMap: the
    path position below which each tooth's slice is lost (-inf: nowhere, inf: everywhere) and the
    depth with its lost zone filled by the first finite depth, for interpolation. ValueError when
    an infinite depth is not part of a zone at the start of the profile."""
    depth = np.asarray(wear.depth_m)
    prof = np.asarray(wear.profile_positions_m)
    lost = np.isinf(depth)
    leading = np.cumprod(lost, axis=1).astype(bool)
    if np.any(lost & ~leading):
        raise ValueError("wear.depth_m: infinite depths (contact lost) allowed only at the start of the profile")
    n_lost = leading.sum(axis=1)
    mids = np.concatenate(([-np.inf], 0.5 * (prof[1:] + prof[:-1]), [np.inf]))
    first = np.take_along_axis(depth, np.minimum(n_lost, prof.size - 1)[:, None, :], axis=1)
    first = np.where(np.isfinite(first), first, 0.0)
    return mids[n_lost], np.where(leading, first, depth)


def mesh_stiffness(
    roll_position_m,
    geom: StageGeometry,
    table: SliceStiffnessTable,
    n_slices,
    wear=None,
    worn_teeth=None,
    transmission_error_m=None,
    lead_gap_m=None,
):
    """Mesh stiffness K(s) (N/m) along the transverse line of action at roll positions s (m).

    Without `transmission_error_m` it is the sum over slices in contact with a closed gap
    (gap 0: unworn, the paper's Eq. 1). With it (scalar or (n_positions,), m), it is the secant
    stiffness N/TE of the slices whose wear gap that TE closes: the loaded stiffness. `lead_gap_m` as in
    slice_contacts.
    """
    c = slice_contacts(roll_position_m, geom, n_slices, wear=wear, worn_teeth=worn_teeth, lead_gap_m=lead_gap_m)
    k = table.slice_stiffness(c)
    if transmission_error_m is None:
        return np.where(c.gap_m <= 0.0, k, 0.0).sum(axis=(1, 2))
    te = np.broadcast_to(np.asarray(transmission_error_m, dtype=float), (c.u_m.shape[0],))[:, None, None]
    force = (k * np.clip(te - c.gap_m, 0.0, None)).sum(axis=(1, 2))
    return force / te[:, 0, 0]
