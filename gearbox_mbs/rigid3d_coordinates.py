"""The coordinate adapter between a 3D rigid gear and the mesh closure (docs/model.md, "The
rigid3d variant").

A gear of the rigid3d variant is an Exudyn `NodeRigidBodyRxyz` with its shaft along global X:
node coordinates q6 = [X, Y, Z, psi0, psi1, psi2] (m, rad; displacements from the reference
at the origin), A = Rx(psi0) Ry(psi1) Rz(psi2), psi0 the spin. The plant's axes map to
Exudyn's as (x, y, z) = (Y, Z, X), both right-handed. The mesh closure
(user_forces/mesh_kinematics.py) wants each gear's (x, y, theta, z): theta = s psi0 with s = +1
when the gear's shaft turns counter-clockwise seen from +z (plant theta is positive in each
shaft's own sense), and x, y, z the displacement of the point where the mesh force acts, which
a tilted gear moves as phi x r:

- phi = Rx(psi0) (0, psi1, psi2): the tilt as a rotation vector in the housing frame (its Y and
  Z components, the tilts about plant x and y), first order in the tilt, exact in the spin;
- r = (a, r_x, r_y): the force's point of action relative to the gear's centre, a the axial
  offset of the face-width centre (0 for a gear whose body is the disc), (r_x, r_y) the
  operating pitch point (plant.pitch_points).

The velocities are the time derivatives of that map (J q6_t) and the closure's forces go back
as J^T f: the in-plane forces and the axial thrust on the translations, the torque on the spin,
and the moment r x F onto (psi0, psi1, psi2) through G = d phi / d psi (G-transpose), so the
mesh does on the node exactly the power the closure computes (tests/test_rigid3d.py).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

NODE_COORDINATES = 6


class GearFrame(NamedTuple):
    """How one gear's node maps to the mesh closure: `spin_sign` s (+1 or -1), `pitch_point_m`
    (r_x, r_y) (m, plant x-y) and `axial_offset_m` a (m, along the shaft, +X)."""

    spin_sign: float
    pitch_point_m: tuple
    axial_offset_m: float = 0.0


def tilt_vector(q6):
    """(phi_x, phi_y) (rad): the gear's tilt about plant x and y (Exudyn Y and Z), first order in
    the tilt, for node coordinates q6 (6,) or (6, n); floats or (n,) arrays."""
    q6 = np.asarray(q6, dtype=float)
    c, s = np.cos(q6[3]), np.sin(q6[3])
    return c * q6[4] - s * q6[5], s * q6[4] + c * q6[5]


def tilt_rate(q6, v6):
    """(d phi_x/dt, d phi_y/dt) (rad/s) for node coordinates q6 and velocities v6 (6,) or (6, n)."""
    q6, v6 = np.asarray(q6, dtype=float), np.asarray(v6, dtype=float)
    c, s = np.cos(q6[3]), np.sin(q6[3])
    fy, fz = tilt_vector(q6)
    return c * v6[4] - s * v6[5] - v6[3] * fz, s * v6[4] + c * v6[5] + v6[3] * fy


def mesh_point_coordinates(q6, v6, frame: GearFrame):
    """The closure's (x, y, theta, z) (m, m, rad, m) and their rates (m/s, rad/s) of one gear,
    each an array (4,) or (4, n), for node coordinates q6 and velocities v6 (6,) or (6, n)."""
    q6, v6 = np.asarray(q6, dtype=float), np.asarray(v6, dtype=float)
    (rx, ry), a, sign = frame.pitch_point_m, frame.axial_offset_m, frame.spin_sign
    fy, fz = tilt_vector(q6)
    dfy, dfz = tilt_rate(q6, v6)
    q = np.array([q6[1] + a * fz, q6[2] - a * fy, sign * q6[3], q6[0] + fy * ry - fz * rx])
    v = np.array([v6[1] + a * dfz, v6[2] - a * dfy, sign * v6[3], v6[0] + dfy * ry - dfz * rx])
    return q, v


def node_forces(q6, forces4, frame: GearFrame) -> np.ndarray:
    """Generalized forces (6,) or (6, n) (N, N m) on the node coordinates q6 (6,) or (6, n) of the
    closure's forces (fx, fy, torque, fz) (N, N m, N) (4,) or (4, n) on that gear: J^T f."""
    q6, f = np.asarray(q6, dtype=float), np.asarray(forces4, dtype=float)
    (rx, ry), a, sign = frame.pitch_point_m, frame.axial_offset_m, frame.spin_sign
    c, s = np.cos(q6[3]), np.sin(q6[3])
    fy, fz = tilt_vector(q6)
    big_x, big_y, big_z = f[3], f[0], f[1]  # Exudyn X, Y, Z components of the force
    m_y = ry * big_x - a * big_z  # moment (r x F) about Exudyn Y and Z, r = (a, rx, ry)
    m_z = a * big_y - rx * big_x
    return np.array([big_x, big_y, big_z, sign * f[2] - fz * m_y + fy * m_z, c * m_y + s * m_z, -s * m_y + c * m_z])


def adapted_force_function(closure, frames) -> callable:
    """The hot-path closure g(q, v) -> list of 6 n generalized forces (N, N m) on n gear nodes.

    `closure(q, v)`: the mesh closure over the gears' (x, y, theta, z), 4 n plain floats in gear
    order (mesh_connector.connector_forces); `frames`: one GearFrame per gear, same order. q, v:
    6 n plain floats, the nodes' coordinates and velocities in that order. Equal to
    `node_forces` of `mesh_point_coordinates` written out on plain floats: it runs four times
    per time step."""
    consts = [(f.spin_sign, f.pitch_point_m[0], f.pitch_point_m[1], f.axial_offset_m) for f in frames]
    cos, sin = math.cos, math.sin

    def forces(q, v):
        qc, vc, trig = [], [], []
        for k, (sign, rx, ry, a) in enumerate(consts):
            x, y, z, p0, p1, p2 = q[6 * k : 6 * k + 6]
            vx, vy, vz, w0, w1, w2 = v[6 * k : 6 * k + 6]
            c, s = cos(p0), sin(p0)
            fy, fz = c * p1 - s * p2, s * p1 + c * p2
            dfy, dfz = c * w1 - s * w2 - w0 * fz, s * w1 + c * w2 + w0 * fy
            qc += (y + a * fz, z - a * fy, sign * p0, x + fy * ry - fz * rx)
            vc += (vy + a * dfz, vz - a * dfy, sign * w0, vx + dfy * ry - dfz * rx)
            trig.append((c, s, fy, fz))
        f = closure(qc, vc)
        out = []
        for k, ((sign, rx, ry, a), (c, s, fy, fz)) in enumerate(zip(consts, trig)):
            fx_, fy_, tq, fz_ = f[4 * k : 4 * k + 4]
            m_y, m_z = ry * fz_ - a * fy_, a * fx_ - rx * fz_
            out += (fz_, fx_, fy_, sign * tq - fz * m_y + fy * m_z, c * m_y + s * m_z, -s * m_y + c * m_z)
        return out

    return forces
