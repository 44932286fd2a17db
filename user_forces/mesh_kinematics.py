"""Kinematics of one helical mesh: transmission error, its gradient and rate, the map from the
mesh forces to the generalized forces, and the mesh power (docs/model.md, "Mesh kinematics").

Every user of the mesh geometry (the Exudyn connector, the static state, the mesh signals and
the power balance) reads it from here; the hand-written reference model keeps its own copy on
purpose and is pinned to this one by a test. Pure Python and numpy, no Exudyn.

Coordinates of a mesh, this order everywhere ("the 8 gear coordinates"), SI units:
q = [x1, y1, theta1, z1, x2, y2, theta2, z2] (m, m, rad, m; gear 1 = driver, 2 = driven), the
velocities v in the same order (m/s, rad/s). Each theta is positive in its own gear's direction
of rotation; n (line of action) and e_t (the driver's surface velocity at the contact, normal to
n) are unit vectors in the housing x-y plane, z is axial.

- TE = r_b1 theta1 - r_b2 theta2 + (d1 - d2).n + tan(b_b) (z1 - z2) = g.q, g the TE gradient;
  the TE rate is g.v (the gradient is constant);
- roll position s = r_b1 theta1 (m), by which the mesh tables are indexed;
- sliding velocity (v1 - v2).e_t = h.v (m/s), h the friction direction;
- forces: normal force N (along +n on the driven gear, -n on the driver), axial thrust
  N tan(b_b), friction force F (along +e_t on the driver, -e_t on the driven gear), friction
  torques T1, T2 (each positive in its gear's direction of rotation). Generalized forces:
  Q = -N g + F h + T1 e_theta1 + T2 e_theta2, so that the power the mesh does on the gears is
  Q.v = -N (TE rate) + F (sliding velocity) + T1 omega1 + T2 omega2.

Back flanks (docs/model.md, "Backlash and back-flank contact"): the other side of the teeth
meets along the line of action mirrored across the normal to the line of centres u,
n_b = n - 2 (n.u) u, with e_t_b = e_t - 2 (e_t.u) u (`MeshKinematics.back_flank`). Its TE_b is
the same projection with n_b; the back flanks touch at the deflection -b - TE_b > 0 (b the
backlash) and push the driver forward: with N_b >= 0 their generalized forces are those of
`back_flank().generalized_forces` at the normal force -N_b, and the power they take is
N_b d(-b - TE_b)/dt. The axial term is the same: the helicoid of either flank turns an axial
shift into the same rotation, while the thrust reverses with N.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

N_MESH_COORDINATES = 8
THETA_1, THETA_2 = 2, 6  # angle slots of the driver and driven gear in q


class MeshPower(NamedTuple):
    """Powers of one mesh (W), scalars or arrays of one shape.

    contact_w: N x TE rate, the power taken into the mesh springs and damper (elastic and
    damping parts together); friction_loss_w: minus the power of the friction force and torques
    on the gears (a loss is positive). The power the mesh does on the gears is
    -(contact_w + friction_loss_w)."""

    contact_w: float | np.ndarray
    friction_loss_w: float | np.ndarray


@dataclass(frozen=True)
class MeshKinematics:
    """The geometry that maps the 8 gear coordinates of a mesh to TE and back (module docstring).

    base_radius_1_m, base_radius_2_m: base radii of the driver and driven gear (m, > 0);
    tan_base_helix: tan of the base helix angle (-, finite, 0 = spur; its sign is the hand);
    line_of_action: unit vector n (2,); sliding_direction: unit vector e_t (2,), normal to n;
    line_of_centres: unit vector u (2,) from the driver's centre to the driven gear's, or None
    (then the back flanks are not available).
    """

    base_radius_1_m: float
    base_radius_2_m: float
    tan_base_helix: float
    line_of_action: tuple
    sliding_direction: tuple
    line_of_centres: tuple | None = None

    def __post_init__(self):
        for name in ("base_radius_1_m", "base_radius_2_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value}: allowed values > 0 (m)")
        if not math.isfinite(self.tan_base_helix):
            raise ValueError(f"tan_base_helix = {self.tan_base_helix}: allowed finite values")
        for name in ("line_of_action", "sliding_direction", "line_of_centres"):
            vec = getattr(self, name)
            if vec is None and name == "line_of_centres":
                continue
            if len(vec) != 2 or abs(math.hypot(*vec) - 1.0) > 1e-9:
                raise ValueError(f"{name} = {vec}: allowed a unit vector (2 floats) in the x-y plane")
            object.__setattr__(self, name, (float(vec[0]), float(vec[1])))
        (nx, ny), (ex, ey) = self.line_of_action, self.sliding_direction
        if abs(nx * ex + ny * ey) > 1e-9:
            raise ValueError("sliding_direction: allowed only perpendicular to line_of_action")
        object.__setattr__(self, "base_radius_1_m", float(self.base_radius_1_m))
        object.__setattr__(self, "base_radius_2_m", float(self.base_radius_2_m))
        object.__setattr__(self, "tan_base_helix", float(self.tan_base_helix))

    def back_flank(self) -> MeshKinematics:
        """The kinematics of the back flanks: the same gears on the mirrored line of action
        n_b = n - 2 (n.u) u and sliding direction e_t_b = e_t - 2 (e_t.u) u (module docstring).
        Its `transmission_error` is TE_b; its generalized forces and power take the normal
        force -N_b."""
        if self.line_of_centres is None:
            raise ValueError("line_of_centres: needed for the back flanks, got None")
        ux, uy = self.line_of_centres
        (nx, ny), (ex, ey) = self.line_of_action, self.sliding_direction
        n_u, e_u = nx * ux + ny * uy, ex * ux + ey * uy
        return MeshKinematics(
            self.base_radius_1_m,
            self.base_radius_2_m,
            self.tan_base_helix,
            (nx - 2.0 * n_u * ux, ny - 2.0 * n_u * uy),
            (ex - 2.0 * e_u * ux, ey - 2.0 * e_u * uy),
            self.line_of_centres,
        )

    @property
    def te_gradient(self) -> np.ndarray:
        """dTE/dq (8,): TE = g.q and TE rate = g.v (m/m, m/rad)."""
        (nx, ny), tb = self.line_of_action, self.tan_base_helix
        return np.array([nx, ny, self.base_radius_1_m, tb, -nx, -ny, -self.base_radius_2_m, -tb])

    @property
    def friction_direction(self) -> np.ndarray:
        """h (8,): sliding velocity (v1 - v2).e_t = h.v, and the friction force F enters the
        generalized forces as F h."""
        ex, ey = self.sliding_direction
        return np.array([ex, ey, 0.0, 0.0, -ex, -ey, 0.0, 0.0])

    def transmission_error(self, q) -> float | np.ndarray:
        """TE (m) for coordinates q (8,) or (8, n) (m, rad); a float or (n,). Given velocities
        (m/s, rad/s) instead, the same projection is the TE rate (m/s)."""
        return self.te_gradient @ np.asarray(q, dtype=float)

    def te_rate(self, v) -> float | np.ndarray:
        """TE rate (m/s) for velocities v (8,) or (8, n) (m/s, rad/s)."""
        return self.transmission_error(v)

    def roll_position(self, q) -> float | np.ndarray:
        """Roll position s = r_b1 theta1 (m) for q (8,) or (8, n)."""
        return self.base_radius_1_m * np.asarray(q, dtype=float)[THETA_1]

    def sliding_velocity(self, v) -> float | np.ndarray:
        """(v1 - v2).e_t (m/s) for velocities v (8,) or (8, n)."""
        return self.friction_direction @ np.asarray(v, dtype=float)

    def axial_thrust(self, normal_force_n) -> float | np.ndarray:
        """Axial thrust N tan(b_b) (N) on the driven gear along +z (on the driver along -z) for
        the normal force N (N), scalar or array."""
        return np.multiply(normal_force_n, self.tan_base_helix)

    def generalized_forces(
        self, normal_force_n, friction_force_n, friction_torque_1_nm, friction_torque_2_nm
    ) -> np.ndarray:
        """Q (8,) or (8, n) (N, N m) on [x1, y1, theta1, z1, x2, y2, theta2, z2] for N, F (N)
        and T1, T2 (N m), each a scalar or an (n,) array."""
        n_t, fr = np.asarray(normal_force_n, dtype=float), np.asarray(friction_force_n, dtype=float)
        g, h = self.te_gradient, self.friction_direction
        shape = (N_MESH_COORDINATES,) + (1,) * n_t.ndim
        out = -g.reshape(shape) * n_t + h.reshape(shape) * fr
        out[THETA_1] += friction_torque_1_nm
        out[THETA_2] += friction_torque_2_nm
        return out

    def mesh_power(self, v, normal_force_n, friction_force_n, friction_torque_1_nm, friction_torque_2_nm) -> MeshPower:
        """MeshPower (W) at velocities v (8,) or (8, n) (m/s, rad/s) for the mesh forces N, F (N)
        and T1, T2 (N m), scalars or (n,)."""
        v = np.asarray(v, dtype=float)
        friction = (
            np.multiply(friction_force_n, self.sliding_velocity(v))
            + np.multiply(friction_torque_1_nm, v[THETA_1])
            + np.multiply(friction_torque_2_nm, v[THETA_2])
        )
        return MeshPower(np.multiply(normal_force_n, self.te_rate(v)), -friction)

    def flank_generalized_forces(
        self, flank, normal_force_n, friction_force_n, friction_torque_1_nm, friction_torque_2_nm
    ):
        """As `generalized_forces`, with `flank` (scalar or (n,): 1 drive, 0 apart, -1 back, as
        `HelicalMeshForce.flanks` gives it) saying along which line of action each sample's
        forces act; N >= 0 on either flank."""
        back = np.asarray(flank) < 0
        n_t, fr = np.asarray(normal_force_n, dtype=float), np.asarray(friction_force_n, dtype=float)
        out = self.generalized_forces(
            np.where(back, 0.0, n_t), np.where(back, 0.0, fr), friction_torque_1_nm, friction_torque_2_nm
        )
        if np.any(back):
            out += self.back_flank().generalized_forces(np.where(back, -n_t, 0.0), np.where(back, fr, 0.0), 0.0, 0.0)
        return out

    def flank_mesh_power(
        self, v, flank, normal_force_n, friction_force_n, friction_torque_1_nm, friction_torque_2_nm
    ) -> MeshPower:
        """As `mesh_power`, per sample on the flank `flank` (see `flank_generalized_forces`):
        contact_w is then N times the rate of the loaded flank's deflection."""
        back = np.asarray(flank) < 0
        n_t, fr = np.asarray(normal_force_n, dtype=float), np.asarray(friction_force_n, dtype=float)
        drive = self.mesh_power(
            v, np.where(back, 0.0, n_t), np.where(back, 0.0, fr), friction_torque_1_nm, friction_torque_2_nm
        )
        if not np.any(back):
            return drive
        rear = self.back_flank().mesh_power(v, np.where(back, -n_t, 0.0), np.where(back, fr, 0.0), 0.0, 0.0)
        return MeshPower(drive.contact_w + rear.contact_w, drive.friction_loss_w + rear.friction_loss_w)

    def force_function(self, evaluate: Callable, back_evaluate: Callable | None = None, backlash_m=None) -> Callable:
        """The hot-path closure f(q, v) -> list of 8 generalized forces (N, N m).

        q, v: sequences of 8 plain floats (the order of the module docstring). `evaluate` is
        `HelicalMeshForce.evaluate(roll_position_m, te_m, te_rate_m_s)` returning (N, damping
        part of N, F, T1, T2). The closure is `generalized_forces` at `transmission_error`,
        `te_rate` and `roll_position` written out on the coefficients as plain floats: it runs
        several times per time step, where numpy on 8 scalars would cost several times more.
        With `back_evaluate` (the back flank's `HelicalMeshForce.evaluate`) and `backlash_m`
        (m), the forces are those of `HelicalMeshForce.flanks` on this kinematics.
        """
        if back_evaluate is not None:
            return _flank_force_function(self, evaluate, back_evaluate, backlash_m)
        rb1, rb2, tb = self.base_radius_1_m, self.base_radius_2_m, self.tan_base_helix
        (nx, ny), (ex, ey) = self.line_of_action, self.sliding_direction

        def forces(q, v):
            x1, y1, th1, z1, x2, y2, th2, z2 = q
            vx1, vy1, w1, vz1, vx2, vy2, w2, vz2 = v
            te = rb1 * th1 - rb2 * th2 + (x1 - x2) * nx + (y1 - y2) * ny + tb * (z1 - z2)
            te_rate = rb1 * w1 - rb2 * w2 + (vx1 - vx2) * nx + (vy1 - vy2) * ny + tb * (vz1 - vz2)
            n_t, _, fr, tq1, tq2 = evaluate(rb1 * th1, te, te_rate)
            fx = n_t * nx - fr * ex
            fy = n_t * ny - fr * ey
            fz = n_t * tb
            return [-fx, -fy, -n_t * rb1 + tq1, -fz, fx, fy, n_t * rb2 + tq2, fz]

        return forces


def pair_force_function(
    first: MeshKinematics,
    first_evaluate: Callable,
    second: MeshKinematics,
    second_evaluate: Callable,
    first_back: tuple | None = None,
    second_back: tuple | None = None,
) -> Callable:
    """The two-mesh hot-path closure f(q, v) -> list of 16 generalized forces (N, N m).

    q, v: sequences of 16 plain floats, the 8 gear coordinates of the `first` mesh then those
    of the `second` (m, rad and m/s, rad/s). The same arithmetic as `first.force_function(
    first_evaluate)` on q[:8] followed by `second.force_function(second_evaluate)` on q[8:],
    so the same forces to the last bit, without the slices and the list concatenation: a
    gearbox's connector calls this four times per time step. `first_back`, `second_back`:
    (back-flank evaluate, backlash_m) of each mesh (`MeshKinematics.force_function`), or None.
    """
    if first_back is not None or second_back is not None:
        return _flank_pair_force_function(first, first_evaluate, second, second_evaluate, first_back, second_back)
    a1, a2, at = first.base_radius_1_m, first.base_radius_2_m, first.tan_base_helix
    (anx, any_), (aex, aey) = first.line_of_action, first.sliding_direction
    b1, b2, bt = second.base_radius_1_m, second.base_radius_2_m, second.tan_base_helix
    (bnx, bny), (bex, bey) = second.line_of_action, second.sliding_direction

    def forces(q, v):
        x1, y1, th1, z1, x2, y2, th2, z2, x3, y3, th3, z3, x4, y4, th4, z4 = q
        vx1, vy1, w1, vz1, vx2, vy2, w2, vz2, vx3, vy3, w3, vz3, vx4, vy4, w4, vz4 = v
        te = a1 * th1 - a2 * th2 + (x1 - x2) * anx + (y1 - y2) * any_ + at * (z1 - z2)
        te_rate = a1 * w1 - a2 * w2 + (vx1 - vx2) * anx + (vy1 - vy2) * any_ + at * (vz1 - vz2)
        n_a, _, fr, tq1, tq2 = first_evaluate(a1 * th1, te, te_rate)
        fxa = n_a * anx - fr * aex
        fya = n_a * any_ - fr * aey
        fza = n_a * at
        ta1, ta2 = -n_a * a1 + tq1, n_a * a2 + tq2
        te = b1 * th3 - b2 * th4 + (x3 - x4) * bnx + (y3 - y4) * bny + bt * (z3 - z4)
        te_rate = b1 * w3 - b2 * w4 + (vx3 - vx4) * bnx + (vy3 - vy4) * bny + bt * (vz3 - vz4)
        n_b, _, fr, tq1, tq2 = second_evaluate(b1 * th3, te, te_rate)
        fxb = n_b * bnx - fr * bex
        fyb = n_b * bny - fr * bey
        fzb = n_b * bt
        return [
            -fxa,
            -fya,
            ta1,
            -fza,
            fxa,
            fya,
            ta2,
            fza,
            -fxb,
            -fyb,
            -n_b * b1 + tq1,
            -fzb,
            fxb,
            fyb,
            n_b * b2 + tq2,
            fzb,
        ]

    return forces


def _flank_force_function(kin: MeshKinematics, evaluate: Callable, back_evaluate: Callable, backlash_m) -> Callable:
    """`MeshKinematics.force_function` with back-flank contact: the drive flank first, the back
    flank (deflection -b - TE_b, TE_b = TE + (d1 - d2).(n_b - n)) only when the drive flank
    carries no normal force."""
    rb1, rb2, tb = kin.base_radius_1_m, kin.base_radius_2_m, kin.tan_base_helix
    (nx, ny), (ex, ey) = kin.line_of_action, kin.sliding_direction
    rear = kin.back_flank()
    (bnx, bny), (bex, bey) = rear.line_of_action, rear.sliding_direction
    dnx, dny, b = bnx - nx, bny - ny, float(backlash_m)

    def forces(q, v):
        x1, y1, th1, z1, x2, y2, th2, z2 = q
        vx1, vy1, w1, vz1, vx2, vy2, w2, vz2 = v
        te = rb1 * th1 - rb2 * th2 + (x1 - x2) * nx + (y1 - y2) * ny + tb * (z1 - z2)
        te_rate = rb1 * w1 - rb2 * w2 + (vx1 - vx2) * nx + (vy1 - vy2) * ny + tb * (vz1 - vz2)
        n_t, _, fr, tq1, tq2 = evaluate(rb1 * th1, te, te_rate)
        if n_t == 0.0 and -b - te - (x1 - x2) * dnx - (y1 - y2) * dny > 0.0:
            deflection = -b - te - (x1 - x2) * dnx - (y1 - y2) * dny
            rate = -te_rate - (vx1 - vx2) * dnx - (vy1 - vy2) * dny
            n_b, _, fr, tq1, tq2 = back_evaluate(rb1 * th1, deflection, rate)
            fx = -n_b * bnx - fr * bex
            fy = -n_b * bny - fr * bey
            fz = -n_b * tb
            return [-fx, -fy, n_b * rb1 + tq1, -fz, fx, fy, -n_b * rb2 + tq2, fz]
        fx = n_t * nx - fr * ex
        fy = n_t * ny - fr * ey
        fz = n_t * tb
        return [-fx, -fy, -n_t * rb1 + tq1, -fz, fx, fy, n_t * rb2 + tq2, fz]

    return forces


def _flank_pair_force_function(first, first_evaluate, second, second_evaluate, first_back, second_back):
    """`pair_force_function` with back-flank contact on both meshes (`_flank_force_function`'s
    arithmetic, written out for the two meshes); a mesh without `*_back` has no back flank."""
    if first_back is None or second_back is None:
        one = first.force_function(first_evaluate, *(first_back or (None, None)))
        two = second.force_function(second_evaluate, *(second_back or (None, None)))
        return lambda q, v: one(q[:8], v[:8]) + two(q[8:], v[8:])
    a1, a2, at = first.base_radius_1_m, first.base_radius_2_m, first.tan_base_helix
    (anx, any_), (aex, aey) = first.line_of_action, first.sliding_direction
    (abnx, abny), (abex, abey) = first.back_flank().line_of_action, first.back_flank().sliding_direction
    adx, ady = abnx - anx, abny - any_
    first_back_evaluate, ab = first_back[0], float(first_back[1])
    b1, b2, bt = second.base_radius_1_m, second.base_radius_2_m, second.tan_base_helix
    (bnx, bny), (bex, bey) = second.line_of_action, second.sliding_direction
    (bbnx, bbny), (bbex, bbey) = second.back_flank().line_of_action, second.back_flank().sliding_direction
    bdx, bdy = bbnx - bnx, bbny - bny
    second_back_evaluate, bb = second_back[0], float(second_back[1])

    def forces(q, v):
        x1, y1, th1, z1, x2, y2, th2, z2, x3, y3, th3, z3, x4, y4, th4, z4 = q
        vx1, vy1, w1, vz1, vx2, vy2, w2, vz2, vx3, vy3, w3, vz3, vx4, vy4, w4, vz4 = v
        te = a1 * th1 - a2 * th2 + (x1 - x2) * anx + (y1 - y2) * any_ + at * (z1 - z2)
        te_rate = a1 * w1 - a2 * w2 + (vx1 - vx2) * anx + (vy1 - vy2) * any_ + at * (vz1 - vz2)
        n_a, _, fr, tq1, tq2 = first_evaluate(a1 * th1, te, te_rate)
        if n_a == 0.0 and -ab - te - (x1 - x2) * adx - (y1 - y2) * ady > 0.0:
            deflection = -ab - te - (x1 - x2) * adx - (y1 - y2) * ady
            rate = -te_rate - (vx1 - vx2) * adx - (vy1 - vy2) * ady
            n_b, _, fr, tq1, tq2 = first_back_evaluate(a1 * th1, deflection, rate)
            fxa = -n_b * abnx - fr * abex
            fya = -n_b * abny - fr * abey
            fza = -n_b * at
            ta1, ta2 = n_b * a1 + tq1, -n_b * a2 + tq2
        else:
            fxa = n_a * anx - fr * aex
            fya = n_a * any_ - fr * aey
            fza = n_a * at
            ta1, ta2 = -n_a * a1 + tq1, n_a * a2 + tq2
        te = b1 * th3 - b2 * th4 + (x3 - x4) * bnx + (y3 - y4) * bny + bt * (z3 - z4)
        te_rate = b1 * w3 - b2 * w4 + (vx3 - vx4) * bnx + (vy3 - vy4) * bny + bt * (vz3 - vz4)
        n_c, _, fr, tq1, tq2 = second_evaluate(b1 * th3, te, te_rate)
        if n_c == 0.0 and -bb - te - (x3 - x4) * bdx - (y3 - y4) * bdy > 0.0:
            deflection = -bb - te - (x3 - x4) * bdx - (y3 - y4) * bdy
            rate = -te_rate - (vx3 - vx4) * bdx - (vy3 - vy4) * bdy
            n_b, _, fr, tq1, tq2 = second_back_evaluate(b1 * th3, deflection, rate)
            fxb = -n_b * bbnx - fr * bbex
            fyb = -n_b * bbny - fr * bbey
            fzb = -n_b * bt
            tb1, tb2 = n_b * b1 + tq1, -n_b * b2 + tq2
        else:
            fxb = n_c * bnx - fr * bex
            fyb = n_c * bny - fr * bey
            fzb = n_c * bt
            tb1, tb2 = -n_c * b1 + tq1, n_c * b2 + tq2
        return [
            -fxa,
            -fya,
            ta1,
            -fza,
            fxa,
            fya,
            ta2,
            fza,
            -fxb,
            -fyb,
            tb1,
            -fzb,
            fxb,
            fyb,
            tb2,
            fzb,
        ]

    return forces
