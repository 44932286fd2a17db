"""The 3D variants' mesh hot path compiled with numba: `rigid3d_coordinates.shaft_adapted_function`'s
map from the gear nodes to the mesh closure and back, around the compiled mesh closure
(user_forces.mesh_force_compiled), in one compiled call.

Why: the 3D variants' mesh connector runs four or five times per RK4 step, and in plain Python
the adapter's map cost about twice the mesh physics it wraps (bench/bench_model_kinds.py,
docs/model.md, "Cost of the 3D variants"). The Python adapter stays the reference: the tests hold
this one to it within 1e-12 (relative to the largest force), and the static start, the
linearization and the outputs read the Python one.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from user_forces.mesh_force_compiled import compiled_forces, pack_meshes


@njit(cache=True)
def _adapted_forces(q, v, frames, slots, blob, n_coordinates):
    """Generalized forces (n_coordinates,) (N, N m) on the mesh object's coordinates q, v (m, rad,
    m/s, rad/s) for the gears described by `frames` (g, 5): spin sign, pitch point r_x, r_y (m),
    axial offset a (m), stationary (1.0) or spinning (0.0) frame; `slots` (g, 2): the first
    coordinate of the gear's body node and its spin coordinate; `blob` the packed meshes."""
    n = frames.shape[0]
    qc, vc = np.empty(4 * n), np.empty(4 * n)
    trig = np.empty((n, 4))
    for g in range(n):
        j, k = slots[g, 0], slots[g, 1]
        sign, rx, ry, a = frames[g, 0], frames[g, 1], frames[g, 2], frames[g, 3]
        if frames[g, 4] != 0.0:  # a stationary node's tilts are the housing frame's
            p0, w0 = 0.0, 0.0
        else:
            p0, w0 = q[j + 3], v[j + 3]
        p1, p2 = q[j + 4], q[j + 5]
        c, s = math.cos(p0), math.sin(p0)
        fy, fz = c * p1 - s * p2, s * p1 + c * p2
        dfy = c * v[j + 4] - s * v[j + 5] - w0 * fz
        dfz = s * v[j + 4] + c * v[j + 5] + w0 * fy
        i = 4 * g
        qc[i], qc[i + 1], qc[i + 2] = q[j + 1] + a * fz, q[j + 2] - a * fy, sign * q[k]
        qc[i + 3] = q[j] + fy * ry - fz * rx
        vc[i], vc[i + 1], vc[i + 2] = v[j + 1] + a * dfz, v[j + 2] - a * dfy, sign * v[k]
        vc[i + 3] = v[j] + dfy * ry - dfz * rx
        trig[g, 0], trig[g, 1], trig[g, 2], trig[g, 3] = c, s, fy, fz
    f = np.empty(4 * n)
    compiled_forces(qc, vc, blob, f)
    out = np.zeros(n_coordinates)
    for g in range(n):
        j, k = slots[g, 0], slots[g, 1]
        sign, rx, ry, a = frames[g, 0], frames[g, 1], frames[g, 2], frames[g, 3]
        c, s, fy, fz = trig[g, 0], trig[g, 1], trig[g, 2], trig[g, 3]
        i = 4 * g
        fx_, fy_, tq, fz_ = f[i], f[i + 1], f[i + 2], f[i + 3]
        m_y, m_z = ry * fz_ - a * fy_, a * fx_ - rx * fz_
        out[j] += fz_
        out[j + 1] += fx_
        out[j + 2] += fy_
        if frames[g, 4] == 0.0:
            out[j + 3] += fy * m_z - fz * m_y
        out[j + 4] += c * m_y + s * m_z
        out[j + 5] += c * m_z - s * m_y
        out[k] += sign * tq
    return out


def compiled_shaft_adapted_function(meshes, frames, body_slots, spin_slots, n_coordinates):
    """`rigid3d_coordinates.shaft_adapted_function` (same arguments, with the plant's `meshes`
    (gearbox_mbs.plant.Mesh, mesh order) instead of their closure) compiled: g(q, v) -> list of
    `n_coordinates` generalized forces (N, N m), q, v float64 arrays (n_coordinates,). The gears
    of `frames` are the meshes' (driver, driven) in mesh order, as the closure takes them."""
    table = np.array(
        [[f.spin_sign, f.pitch_point_m[0], f.pitch_point_m[1], f.axial_offset_m, float(f.stationary)] for f in frames]
    )
    slots = np.array([[j, k] for j, k in zip(body_slots, spin_slots)], dtype=np.int64)
    blob = pack_meshes(meshes)
    n = int(n_coordinates)

    def forces(q, v):
        # A list: Exudyn converts it several times faster than an array.
        return _adapted_forces(q, v, table, slots, blob, n).tolist()

    return forces
