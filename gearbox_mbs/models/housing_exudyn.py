"""The reduced housing in an Exudyn system: one ObjectGenericODE2 holding the Craig-Bampton
mass, stiffness and damping over the seats' nodes and a node of the modal amplitudes
(docs/exudyn_notes.md, "Housing"). ObjectFFRFreducedOrder is not used: with its frame held by
constraints it gave wrong accelerations under RK44 without an error.

Each seat is a NodeRigidBodyRxyz at the seat's centre, so a bearing attaches to it with a
MarkerNodeRigid like to any rigid body; its 6 coordinates are the seat's displacement (m) and
its small rotation (rad, Tait-Bryan angles, equal to the rotation vector to first order, which
is all a linear housing needs).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gearbox_mbs.exudyn_import import MarkerNodeRigid, NodeGenericODE2, NodeRigidBodyRxyz, ObjectGenericODE2, exu
from gearbox_mbs.housing.reduction import ReducedHousing


@dataclass(frozen=True)
class ExudynHousing:
    """Exudyn numbers of the housing: `seat_nodes` and `seat_markers` {seat name: number}, the
    modal node (None without modes) and the GenericODE2 object; `nodes` in coordinate order."""

    seat_nodes: dict
    seat_markers: dict
    modal_node: int | None
    body: int
    nodes: tuple


def add_housing(mbs, reduced: ReducedHousing, name="housing", initial_coordinates=None) -> ExudynHousing:
    """Add `reduced` to `mbs` at rest, at its reference configuration or at the reduced
    coordinates `initial_coordinates` (n,) (m, rad, modal; e.g. static_deflection). Seat
    points from the linked model; housing frame = Exudyn's global frame."""
    seat_nodes, seat_markers = {}, {}
    points = reduced.linked.seat_points_m
    q0 = np.zeros(reduced.mass.shape[0]) if initial_coordinates is None else np.asarray(initial_coordinates, float)
    for k, seat in enumerate(reduced.seat_names):
        node = mbs.AddNode(
            NodeRigidBodyRxyz(
                name=f"{name}_seat_{seat}",
                referenceCoordinates=[*map(float, points[seat]), 0.0, 0.0, 0.0],
                initialCoordinates=q0[6 * k : 6 * k + 6].tolist(),
                initialVelocities=[0.0] * 6,
            )
        )
        seat_nodes[seat] = node
        seat_markers[seat] = mbs.AddMarker(MarkerNodeRigid(nodeNumber=node))
    n_modes = reduced.mass.shape[0] - reduced.interface_coordinates
    modal = None
    if n_modes:
        modal = mbs.AddNode(
            NodeGenericODE2(
                name=f"{name}_modes",
                numberOfODE2Coordinates=n_modes,
                referenceCoordinates=[0.0] * n_modes,
                initialCoordinates=q0[reduced.interface_coordinates :].tolist(),
                initialCoordinates_t=[0.0] * n_modes,
            )
        )
    nodes = (*seat_nodes.values(), *(() if modal is None else (modal,)))
    body = mbs.AddObject(
        ObjectGenericODE2(
            name=f"{name}_body",
            nodeNumbers=list(nodes),
            massMatrix=sparse_matrix(reduced.mass),
            stiffnessMatrix=np.ascontiguousarray(reduced.stiffness),
            dampingMatrix=np.ascontiguousarray(reduced.damping),
        )
    )
    return ExudynHousing(seat_nodes, seat_markers, modal, body, nodes)


def sparse_matrix(matrix) -> exu.MatrixContainer:
    """`matrix` (n, n) as an Exudyn MatrixContainer of its nonzero triplets: a solver with a
    sparse system matrix copies only those at every stage."""
    rows, cols = np.nonzero(matrix)
    container = exu.MatrixContainer()
    container.SetWithSparseMatrix(np.column_stack([rows, cols, matrix[rows, cols]]), *matrix.shape)
    return container


def static_deflection(reduced: ReducedHousing, seat_loads):
    """Reduced coordinates (n,) of the housing at rest under `seat_loads` (6 s,) (N, N m per
    seat, seat order; housing_accelerations' layout): K q = f."""
    f = np.zeros(reduced.mass.shape[0])
    f[: reduced.interface_coordinates] = seat_loads
    return np.linalg.solve(reduced.stiffness, f)


def housing_coordinates(mbs, housing: ExudynHousing):
    """Indices (n,) of the housing's reduced coordinates in Exudyn's ODE2 vector, in the
    reduced model's order (call after mbs.Assemble())."""
    index = []
    for node in housing.nodes:
        start = mbs.GetNodeODE2Index(node)
        count = len(mbs.GetNodeOutput(node, exu.OutputVariableType.Coordinates))
        index.extend(range(start, start + count))
    return np.array(index)


def housing_energy(reduced: ReducedHousing, q, v):
    """(strain J, kinetic J) of the housing, mounts included, at reduced coordinates `q` and
    rates `v` (..., n): 1/2 q K q and 1/2 v M v."""
    strain = 0.5 * np.einsum("...i,ij,...j->...", q, reduced.stiffness, q)
    kinetic = 0.5 * np.einsum("...i,ij,...j->...", v, reduced.mass, v)
    return strain, kinetic


def housing_dissipation_power(reduced: ReducedHousing, v):
    """Power (W) the housing's modal damping dissipates at rates `v` (..., n): v C v."""
    return np.einsum("...i,ij,...j->...", v, reduced.damping, v)


def housing_accelerations(reduced: ReducedHousing, q, v, seat_loads):
    """Accelerations (..., n) of the reduced coordinates from stored states: M^-1 (f - K q - C v).

    q, v (..., n) reduced coordinates and rates; seat_loads (..., 6 s): the forces (N) and
    moments (N m) the bearings put on the seats, 6 per seat in seat order (x, y, z, then about
    x, y, z). The modes take no external load: the bearings act on the seats only.
    """
    rhs = -(q @ reduced.stiffness.T) - v @ reduced.damping.T
    rhs[..., : reduced.interface_coordinates] += seat_loads
    return np.linalg.solve(reduced.mass, rhs.reshape(-1, rhs.shape[-1]).T).T.reshape(rhs.shape)
