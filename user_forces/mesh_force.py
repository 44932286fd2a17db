"""The helical mesh force from transmission error, its rate and the mesh position.

This is the hot path of the dynamics (several calls per time step), so it works on plain
Python floats and lists from a MeshTable and does no numpy on scalars. Conventions:
- roll position s = r_b1 theta_1 (m), theta_1 positive in gear 1's direction of rotation;
- TE (m) along the transverse line of action, positive when the teeth are pressed together:
  TE = r_b1 theta_1 - r_b2 theta_2 + (translations along the line of action) (+ axial term);
- returned forces act on gear 2 along the line of action (N_t >= 0) and on gear 1 opposite;
  the friction force acts on gear 1 along its surface velocity at the contact (perpendicular
  to the line of action), on gear 2 opposite; friction torques are about each gear's own axis,
  positive in that gear's direction of rotation.
"""
from __future__ import annotations

import math
from bisect import bisect_right

import numpy as np
from scipy.interpolate import CubicSpline

from .mesh_tables import MeshTable


def periodic_cubic_coefficients(values):
    """Per-interval coefficients (c0, c1, c2, c3) of the periodic C2 cubic spline through
    `values` (n,) sampled at unit spacing: on [i, i+1), v(i + a) = c0 + a (c1 + a (c2 + a c3)).

    Why not linear interpolation: its slope jumps at every table point, which drops RK4 to
    first order (the gear accelerations converge as h, not h^4); the spline passes through the
    same samples and leaves only the contact events the table itself resolves. Returns (n, 4).
    """
    y = np.asarray(values, dtype=float)
    n = len(y)
    spline = CubicSpline(np.arange(n + 1), np.append(y, y[0]), bc_type="periodic")
    return spline.c[::-1].T.copy()


class HelicalMeshForce:
    """Normal, damping and friction forces of one helical mesh, read from a MeshTable.

    `damping_ns_m` is the mesh damping coefficient c (N s/m) on the TE rate, active while the
    teeth touch; the total normal force is never negative (no adhesion). Between table
    positions a table without gaps is read through a periodic C2 cubic spline
    (`periodic_cubic_coefficients`), a gapped one linearly.
    """

    def __init__(self, table: MeshTable, damping_ns_m: float):
        self.table = table
        self.damping_ns_m = float(damping_ns_m)
        self._inv_step = 1.0 / table.position_step_m
        self._n = table.n_positions
        self._rows = table.rows
        if table.linear:
            cubic = np.hstack([periodic_cubic_coefficients(c) for c in table.coefficients])
            self._cubic = [tuple(row) for row in cubic.tolist()]
        self.evaluate = self._evaluate_linear if table.linear else self._evaluate_gapped

    def _evaluate_linear(self, roll_position_m, te_m, te_rate_m_s):
        """(N_t, damping part of N_t, friction force, friction torque 1, friction torque 2) in N, N m.

        roll_position_m, te_m in m; te_rate_m_s in m/s; all plain floats.
        """
        if te_m <= 0.0:
            return 0.0, 0.0, 0.0, 0.0, 0.0
        f = roll_position_m * self._inv_step
        fl = math.floor(f)
        a = f - fl
        k0, k1, k2, k3, f0, f1, f2, f3, p0, p1, p2, p3, q0, q1, q2, q3 = self._cubic[int(fl) % self._n]
        elastic = te_m * (k0 + a * (k1 + a * (k2 + a * k3)))
        damp = self.damping_ns_m * te_rate_m_s
        if elastic + damp < 0.0:
            damp = -elastic
        return (elastic + damp, damp, te_m * (f0 + a * (f1 + a * (f2 + a * f3))),
                te_m * (p0 + a * (p1 + a * (p2 + a * p3))), -te_m * (q0 + a * (q1 + a * (q2 + a * q3))))

    def _evaluate_gapped(self, roll_position_m, te_m, te_rate_m_s):
        """As `_evaluate_linear`, for tables whose slices have wear gaps."""
        f = roll_position_m * self._inv_step
        fl = math.floor(f)
        a = f - fl
        i0 = int(fl) % self._n
        i1 = i0 + 1 if i0 + 1 < self._n else 0
        g0, k0, kg0, f0, fg0, p0, pg0, q0, qg0 = self._rows[i0]
        g1, k1, kg1, f1, fg1, p1, pg1, q1, qg1 = self._rows[i1]
        j0 = bisect_right(g0, te_m)
        j1 = bisect_right(g1, te_m)
        if j0 == 0 and j1 == 0:
            return 0.0, 0.0, 0.0, 0.0, 0.0
        b = 1.0 - a
        elastic = b * (te_m * k0[j0] - kg0[j0]) + a * (te_m * k1[j1] - kg1[j1])
        fric = b * (te_m * f0[j0] - fg0[j0]) + a * (te_m * f1[j1] - fg1[j1])
        tq1 = b * (te_m * p0[j0] - pg0[j0]) + a * (te_m * p1[j1] - pg1[j1])
        tq2 = b * (te_m * q0[j0] - qg0[j0]) + a * (te_m * q1[j1] - qg1[j1])
        damp = self.damping_ns_m * te_rate_m_s
        if elastic + damp < 0.0:
            damp = -elastic
        return elastic + damp, damp, fric, tq1, -tq2
