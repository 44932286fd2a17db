"""The 3D kinds linearized in the stationary (housing) frame with their gyroscopic matrix
(docs/model.md, "Whirl in the stationary frame"): what the Campbell diagram of rigid3d and
flexible solves.

Exudyn's linearization of a spinning `NodeRigidBodyRxyz` (shaft along X, spin the first
Tait-Bryan angle psi0) is in the spinning frame: its tilts psi1, psi2 turn with the spin, and
its damping and stiffness carry the rotating frame's (J_p - 2 J_d) Omega and (J_p - J_d)
Omega^2 terms. Here every spinning node is linearized at psi0 = 0 and at rest, where psi1,
psi2 are the tilts about the housing's Y and Z axes, and the spin enters only as the
gyroscopic matrix of its angular momentum about X,

    G[theta_y_i, theta_z_j] = Omega M[psi0_i, psi0_j],  G[theta_z_i, theta_y_j] = -Omega M[psi0_i, psi0_j]

over the nodes spinning together (M's spin block: a rigid body's polar inertia; for a beam
the element's consistent polar inertia, Exudyn's linear interpolation of the rotations, plus
its gears'), plus the angular momentum of a further gear spinning on its own coordinate (a
shaft body's second gear). A Craig-Bampton shaft (models.reduced_shaft) is in the housing
frame already: its gyroscopic matrix, the beam's reduced by the same basis, is taken out of
its damping. The rotors keep their speed (the motor's and generator's slopes are taken
there); the bearings are the housing frame's spring-dampers.
"""

from __future__ import annotations

import numpy as np

from gearbox_mbs.exudyn_import import exu
from gearbox_mbs.models.whirl import StationaryLinearization, WhirlPair

SPIN, TILT_Y, TILT_Z = 3, 4, 5
RADIAL = (1, 2)  # Exudyn Y, Z of a node: the plant's x, y


def _set_state(mbs, q, v):
    for config in (exu.ConfigurationType.Initial, exu.ConfigurationType.Current):
        mbs.systemData.SetODE2Coordinates(q.tolist(), configuration=config)
        mbs.systemData.SetODE2Coordinates_t(v.tolist(), configuration=config)


def stationary_linearization(support, linearize, spinning, further=(), reduced=(), pairs=()) -> StationaryLinearization:
    """The StationaryLinearization of the assembled `support` (a build without meshes, with
    `mbs`): `spinning` lists the groups of Rxyz node numbers that spin together (one shaft's
    nodes, or one gear body); `further` (Rxyz node, ODE2 index of a spin coordinate): a gear
    carried by that node's tilts but spinning on a coordinate of its own (its polar inertia
    that coordinate's mass); `reduced` (ODE2 indices (r,), gyroscopic (r, r) per unit spin,
    ODE2 index of its spin): a housing-frame reduced shaft's body; `pairs`: further WhirlPairs
    (a reduced shaft's, reduced_pairs). `linearize(support)` returns (M, K, C) with the meshes
    (the variant's own, read at the support's current state). The support's state is changed:
    its spinning nodes put at psi0 = 0 and at rest."""
    mbs = support.mbs
    q = np.asarray(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Initial), dtype=float)
    v = np.asarray(mbs.systemData.GetODE2Coordinates_t(configuration=exu.ConfigurationType.Initial), dtype=float)
    groups = []
    for nodes in spinning:
        bases = [mbs.GetNodeODE2Index(n) for n in nodes]
        groups.append((bases, float(v[bases[0] + SPIN])))
        for b in bases:
            q[b + SPIN], v[b + SPIN] = 0.0, 0.0
    rates = {int(i): float(v[i]) for _, i in further}
    reduced_rates = [float(v[i]) for _, _, i in reduced]
    _set_state(mbs, q, v)
    m, k, c = linearize(support)
    g = np.zeros_like(m)
    pairs = list(pairs)
    for bases, omega in groups:
        spin = [b + SPIN for b in bases]
        ty, tz = [b + TILT_Y for b in bases], [b + TILT_Z for b in bases]
        g[np.ix_(ty, tz)] += omega * m[np.ix_(spin, spin)]
        g[np.ix_(tz, ty)] -= omega * m[np.ix_(spin, spin)]
        sense = float(np.sign(omega))
        for b in bases:
            pairs += [WhirlPair(b + RADIAL[0], b + RADIAL[1], sense), WhirlPair(b + TILT_Y, b + TILT_Z, sense)]
    for node, index in further:
        b = mbs.GetNodeODE2Index(node)
        momentum = m[index, index] * rates[int(index)]
        g[b + TILT_Y, b + TILT_Z] += momentum
        g[b + TILT_Z, b + TILT_Y] -= momentum
    for (index, gyro, _), omega in zip(reduced, reduced_rates):
        block = omega * np.asarray(gyro, dtype=float)
        ix = np.ix_(list(index), list(index))
        g[ix] += block
        c[ix] -= block
    return StationaryLinearization(m, k, c, g, tuple(pairs))


def reduced_body(mbs, beam):
    """(ODE2 indices, gyroscopic per unit spin, ODE2 index of a spin) of a Craig-Bampton shaft
    (models.flexible.ReducedRecord in `beam.reduced`) for stationary_linearization."""
    rec = beam.reduced
    index = []
    for n in rec.nodes_all:
        start = mbs.GetNodeODE2Index(n)
        index += range(start, start + int(np.size(mbs.GetNodeOutput(n, exu.OutputVariableType.Coordinates))))
    spin = next(
        mbs.GetNodeODE2Index(node) + list(cs).index(SPIN)
        for node, (_, cs) in zip(rec.interface_nodes, rec.shaft.interface)
        if SPIN in cs
    )
    return tuple(index), rec.shaft.gyroscopic, spin


def reduced_pairs(mbs, beam) -> list:
    """WhirlPairs of a Craig-Bampton shaft's interface nodes (`beam.reduced`): each node's
    radial translations, a gear node's tilts too, signed by the shaft's spin rate."""
    rec = beam.reduced
    v = np.asarray(mbs.systemData.GetODE2Coordinates_t(configuration=exu.ConfigurationType.Initial), dtype=float)
    sense = float(np.sign(v[reduced_body(mbs, beam)[2]]))
    pairs = []
    for node, (_, coordinates) in zip(rec.interface_nodes, rec.shaft.interface):
        at = {c: mbs.GetNodeODE2Index(node) + k for k, c in enumerate(coordinates)}
        for a, b in (RADIAL, (TILT_Y, TILT_Z)):
            if a in at and b in at:
                pairs.append(WhirlPair(at[a], at[b], sense))
    return pairs
