"""Face-load distribution: the separation across the face width (lead direction) that
misalignment and lead modifications add to each slice's gap, and the load per unit face width
it leaves (docs/model.md, "Face-load distribution").

Axial coordinate z (m) runs over the face from -b/2 to +b/2 along the plant's +z (the shafts'
axis); slice j of n covers [j b/n, (j+1) b/n] - b/2. Every separation here is transverse, along
the line of action in the plane of action, the direction the mesh's TE and slice gaps are
counted in (a helix deviation is measured in that direction: ISO 1328-1), so it adds to a
slice's wear gap as it is.

The mesh is a bed of slice springs: slice j carries k_j max(0, TE - g_j), the gapped-table
machinery of user_forces.mesh_tables, so the load per slice follows from the gaps alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from user_forces.mesh_stiffness import slice_contacts


@dataclass(frozen=True)
class LeadModification:
    """One gear's lead micro-geometry, SI: `crowning_m` C_beta, the height of a parabola over the
    face (0 at mid-face, C_beta at both ends); `end_relief_m` C_I, the depth of a linear relief at
    each end, over `end_relief_length_m` L_I from the end inward (0 at the relief's start)."""

    crowning_m: float = 0.0
    end_relief_m: float = 0.0
    end_relief_length_m: float = 0.0

    @property
    def is_zero(self) -> bool:
        return self.crowning_m == 0.0 and (self.end_relief_m == 0.0 or self.end_relief_length_m == 0.0)

    def separation_m(self, z_m, face_width_m):
        """Material removed (m) at axial positions z (m, any shape, in [-b/2, b/2])."""
        z = np.asarray(z_m, dtype=float)
        half = 0.5 * face_width_m
        out = self.crowning_m * (z / half) ** 2
        if self.end_relief_m > 0.0 and self.end_relief_length_m > 0.0:
            into = np.clip(np.abs(z) - (half - self.end_relief_length_m), 0.0, None)
            out = out + self.end_relief_m * into / self.end_relief_length_m
        return out


def slice_axial_positions_m(face_width_m, n_slices) -> np.ndarray:
    """(n_slices,) axial positions z (m) of the slice centres, -b/2 < z < b/2."""
    return (np.arange(n_slices) + 0.5) * face_width_m / n_slices - 0.5 * face_width_m


def lead_separation_m(face_width_m, n_slices, mismatch_m=0.0, driver=None, driven=None) -> np.ndarray | None:
    """(n_slices,) transverse separation (m) of each slice's flanks at its centre before load,
    the least of them 0; None when there is nothing to separate (the tables stay bit-identical).

    `mismatch_m` f_beta (m): the relative misalignment of the two gears in the plane of action,
    the separation at the face's +z end minus that at its -z end (linear across the face, the
    sign says which end opens); `driver`, `driven`: each gear's LeadModification (or None), whose
    removed material adds up.
    """
    mods = [m for m in (driver, driven) if m is not None and not m.is_zero]
    if mismatch_m == 0.0 and not mods:
        return None
    z = slice_axial_positions_m(face_width_m, n_slices)
    gap = mismatch_m * z / face_width_m
    for m in mods:
        gap = gap + m.separation_m(z, face_width_m)
    # A uniform separation is no lead effect, only a shift of the TE: the first contact stays at 0.
    return gap - gap.min()


def face_load_profile(slice_load_n, slice_width_m) -> dict:
    """The load along the face from per-slice loads (N) of shape (n_positions, n_pairs, n_slices)
    (NaN or 0 where a slice does not touch) at roll positions spanning whole mesh periods.

    Returns `load_per_width_n_m` (n_slices,), the load per unit face width (N/m) at each slice
    averaged over the positions (the mesh cycle); `face_load_factor` K_Hbeta = its maximum over
    its mean (ISO 6336-1's definition, on the cycle-averaged distribution); `loaded_face_fraction`
    the share of the face whose averaged load exceeds 1e-3 of the mean; `peak_face_load_factor`
    the largest instantaneous ratio over the positions (max over mean of one position's
    distribution, which the helical contact lines make uneven even when aligned).
    """
    per_slice = np.nansum(np.asarray(slice_load_n, dtype=float), axis=1)  # (n_positions, n_slices)
    mean_profile = per_slice.mean(axis=0) / slice_width_m
    mean = float(mean_profile.mean())
    instant = per_slice.max(axis=1) / np.maximum(per_slice.mean(axis=1), 1e-300)
    return {
        "load_per_width_n_m": mean_profile,
        "face_load_factor": float(mean_profile.max() / mean) if mean > 0 else float("nan"),
        "loaded_face_fraction": float(np.mean(mean_profile > 1e-3 * mean)) if mean > 0 else 0.0,
        "peak_face_load_factor": float(instant.max()),
    }


def cycle_mean_bed_n_m(geom, stiffness, n_slices, points_per_mesh_period=64) -> np.ndarray:
    """(n_slices,) N/m: each slice's stiffness summed over the tooth pairs and averaged over one
    mesh period of the unworn stage `geom` (StageGeometry) with its SliceStiffnessTable
    `stiffness`: the Winkler bed the cycle-mean face load rests on (c_gamma w per slice)."""
    s = np.arange(points_per_mesh_period) * geom.base_pitch_m / points_per_mesh_period
    contacts = slice_contacts(s, geom, n_slices)
    return np.where(contacts.weight > 0, stiffness.slice_stiffness(contacts), 0.0).sum(axis=1).mean(axis=0)


def bed_loads_n(bed_n_m, gap_m, force_n) -> np.ndarray:
    """(n,) loads (N) of springs `bed_n_m` (n,) N/m with gaps `gap_m` (n,) m that together carry
    `force_n` F > 0 (N): B max(0, delta - g), delta the common approach (the slices' static TE)."""
    bed, gap = np.asarray(bed_n_m, dtype=float), np.asarray(gap_m, dtype=float)
    order = np.argsort(gap, kind="stable")
    kc, kgc = np.cumsum(bed[order]), np.cumsum(bed[order] * gap[order])
    delta = (force_n + kgc) / kc
    closed = np.append(delta[:-1] <= gap[order][1:], True)
    j = int(np.argmax(closed))
    return bed * np.clip(delta[j] - gap, 0.0, None)


def face_moment_nm(bed_n_m, gap_m, face_width_m, force_n, mismatch_m) -> float:
    """Moment (N m) about mid-face, sum q_j z_j, of the bed's loads (bed_loads_n) with the gaps
    plus the linear separation mismatch_m z / b of a mismatch f_beta (m)."""
    z = slice_axial_positions_m(face_width_m, len(bed_n_m))
    q = bed_loads_n(bed_n_m, np.asarray(gap_m, dtype=float) + mismatch_m * z / face_width_m, force_n)
    return float(q @ z)


def self_aligned_mismatch_m(
    bed_n_m, gap_m, face_width_m, force_n, mismatch_m, tilt_stiffness_n, applied_moment_nm=0.0
) -> float:
    """The mismatch f (m) at which the face load's moment and the gears' elastic tilt agree.

    A load that the mismatch f0 = `mismatch_m` (m, the deflection with the load at mid-face)
    shifts to one end has a moment M(f) = face_moment_nm about mid-face, which tilts the gears
    further by (M - M_a) / k_t, k_t = `tilt_stiffness_n` (N m of moment per m of mismatch; 0:
    gears free to tilt) and M_a = `applied_moment_nm` (N m, the moment of the applied load
    about mid-face, F e for a load at axial offset e): f = f0 + (M(f) - M_a) / k_t, i.e.
    k_t (f - f0) = M(f) - M_a, increasing in f, solved by bisection to 1e-15 m. `gap_m` (n,) the
    other separations (lead modifications), `bed_n_m` (n,) N/m (cycle_mean_bed_n_m).
    """

    if tilt_stiffness_n == 0.0 and abs(applied_moment_nm) >= 0.5 * force_n * face_width_m:
        raise ValueError(
            f"applied_moment_nm = {applied_moment_nm:g}: a face load free to tilt balances at most F b / 2 = "
            f"{0.5 * force_n * face_width_m:g} N m"
        )

    def residual(f):
        return (
            tilt_stiffness_n * (f - mismatch_m)
            - face_moment_nm(bed_n_m, gap_m, face_width_m, force_n, f)
            + (applied_moment_nm)
        )

    step = max(abs(mismatch_m), 1e-6)
    low, high = mismatch_m - step, mismatch_m + step
    while residual(low) > 0.0:
        low -= 2.0 * (high - low)
    while residual(high) < 0.0:
        high += 2.0 * (high - low)
    while high - low > 1e-15:
        mid = 0.5 * (low + high)
        low, high = (mid, high) if residual(mid) < 0.0 else (low, mid)
    return 0.5 * (low + high)
