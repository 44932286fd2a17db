"""The reference elements of the housing's meshes: node layout, shape functions and their
derivatives, quadrature rules and edges of the 4- and 10-node tetrahedra and the 8- and 20-node
hexahedra (docs/model.md, "Housing meshes of tetrahedra and quadratic elements").

Node orders are Abaqus's (C3D4, C3D10, C3D8, C3D20), which are also VTK's and meshio's: the
corners first, a tetrahedron's nodes 1-2-3 counter-clockwise seen from node 4, a hexahedron's
face zeta = -1 (nodes 1-4) counter-clockwise seen from +zeta and nodes 5-8 above it; then the
mid-edge nodes in the order of EDGES. The cell types are named as meshio names them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# The corners of the reference hexahedron [-1, 1]^3 in C3D8 order (xi, eta, zeta).
HEX8_CORNERS = np.array(
    [[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1], [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]],
    dtype=float,
)
# The corners of the reference tetrahedron (origin, then the unit points on xi, eta, zeta).
TET4_CORNERS = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)

# Corner pairs of the edges, in the order of the mid-edge nodes of the quadratic elements.
TET_EDGES = ((0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3))
HEX_EDGES = ((0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7))


def _hex_gauss(n):
    """The n x n x n Gauss-Legendre rule on [-1, 1]^3: points (n^3, 3), weights (n^3,)."""
    x, w = np.polynomial.legendre.leggauss(n)
    grid = np.stack(np.meshgrid(x, x, x, indexing="ij"), axis=-1).reshape(-1, 3)
    weights = np.einsum("i,j,k->ijk", w, w, w).ravel()
    return grid, weights


def _tet_conical(n):
    """A conical-product (collapsed Gauss-Legendre) rule on the reference tetrahedron, n points
    per direction: exact for polynomials of total degree 2 n - 3 (Stroud 1971, Approximate
    calculation of multiple integrals). Points (n^3, 3), weights (n^3,), summing to 1/6."""
    x, w = np.polynomial.legendre.leggauss(n)
    x, w = 0.5 * (x + 1.0), 0.5 * w
    u, v, s = (a.ravel() for a in np.meshgrid(x, x, x, indexing="ij"))
    wu, wv, ws = (a.ravel() for a in np.meshgrid(w, w, w, indexing="ij"))
    points = np.column_stack([u, v * (1 - u), s * (1 - u) * (1 - v)])
    return points, wu * wv * ws * (1 - u) ** 2 * (1 - v)


# The 4-point rule of degree 2 on the tetrahedron: what Abaqus's C3D10 integrates its stiffness
# with; exact for a straight-edged C3D10's stiffness and a C3D4's mass.
_A, _B = 0.5854101966249685, 0.1381966011250105
TET_4_POINTS = np.array([[_B, _B, _B], [_A, _B, _B], [_B, _A, _B], [_B, _B, _A]])
TET_4_WEIGHTS = np.full(4, 1.0 / 24.0)


def _tet4(points):
    """N (g, 4) and dN/d(xi, eta, zeta) (g, 4, 3) of the linear tetrahedron."""
    xi, eta, zeta = points.T
    n = np.column_stack([1.0 - xi - eta - zeta, xi, eta, zeta])
    dn = np.broadcast_to(np.array([[-1, -1, -1], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float), (len(points), 4, 3))
    return n, dn.copy()


def _tet10(points):
    """N (g, 10) and dN (g, 10, 3) of the quadratic tetrahedron, from the barycentric L_i:
    corners L_i (2 L_i - 1), mid-edge nodes 4 L_i L_j."""
    l, dl = _tet4(points)
    corners = l * (2 * l - 1)
    dcorners = (4 * l - 1)[:, :, None] * dl
    i, j = np.array(TET_EDGES).T
    edges = 4 * l[:, i] * l[:, j]
    dedges = 4 * (l[:, j, None] * dl[:, i] + l[:, i, None] * dl[:, j])
    return np.hstack([corners, edges]), np.concatenate([dcorners, dedges], axis=1)


def _hex8(points):
    """N (g, 8) and dN (g, 8, 3) of the trilinear hexahedron."""
    factors = 1.0 + HEX8_CORNERS[None] * points[:, None]  # (g, 8, 3)
    n = np.prod(factors, axis=2) / 8.0
    dn = np.stack([HEX8_CORNERS[None, :, k] * np.prod(np.delete(factors, k, axis=2), axis=2) for k in range(3)], -1)
    return n, dn / 8.0


_HEX20_MID = np.array([0.5 * (HEX8_CORNERS[a] + HEX8_CORNERS[b]) for a, b in HEX_EDGES])


def _hex20(points):
    """N (g, 20) and dN (g, 20, 3) of the 20-node serendipity hexahedron: corners
    (1 + xi xi_a)(1 + eta eta_a)(1 + zeta zeta_a)(xi xi_a + eta eta_a + zeta zeta_a - 2) / 8,
    mid-edge nodes (1 - xi^2)(1 + eta eta_a)(1 + zeta zeta_a) / 4 on an edge along xi (likewise
    along eta, zeta)."""
    c = HEX8_CORNERS[None]
    p = points[:, None]
    factors = 1.0 + c * p  # (g, 8, 3)
    s = np.sum(c * p, axis=2)  # (g, 8)
    corners = np.prod(factors, axis=2) * (s - 2.0) / 8.0
    dcorners = np.stack(
        [
            c[..., k] / 8.0 * np.prod(np.delete(factors, k, axis=2), axis=2) * (s - 1.0 + c[..., k] * p[..., k])
            for k in range(3)
        ],
        axis=-1,
    )
    m = _HEX20_MID[None]
    along = m == 0  # the edge's direction: its factor is 1 - x^2
    f = np.where(along, 1.0 - p**2, 1.0 + m * p)  # (g, 12, 3)
    df = np.where(along, -2.0 * p, m)
    edges = np.prod(f, axis=2) / 4.0
    dedges = np.stack([df[..., k] * np.prod(np.delete(f, k, axis=2), axis=2) / 4.0 for k in range(3)], axis=-1)
    return np.hstack([corners, edges]), np.concatenate([dcorners, dedges], axis=1)


@dataclass(frozen=True)
class ReferenceElement:
    """One element type: `cell_type` (meshio's name), `abaqus` (its Abaqus type), `nodes` per
    element, `corners` (the first `corners` nodes), natural coordinates of its nodes (nodes, 3),
    `shape` (points (g, 3) -> N (g, nodes), dN/dxi (g, nodes, 3)), the stiffness and mass
    quadratures (points, weights), the points where the Jacobian is checked on read, the
    corner pairs of its edges and `regular_jacobian`: det J of the element with all edges of
    unit length (the cube; the regular tetrahedron), the scale of the degenerate-element test."""

    cell_type: str
    abaqus: str
    nodes: int
    corners: int
    natural: np.ndarray
    shape: object
    stiffness_rule: tuple
    mass_rule: tuple
    check_points: np.ndarray
    edges: tuple
    regular_jacobian: float

    def shape_functions(self, points):
        """(N (g, nodes), dN/dxi (g, nodes, 3)) at natural `points` (g, 3)."""
        return self.shape(np.asarray(points, dtype=float))


_TET10_NATURAL = np.vstack([TET4_CORNERS, [0.5 * (TET4_CORNERS[a] + TET4_CORNERS[b]) for a, b in TET_EDGES]])
_TET_CHECK = np.vstack([TET4_CORNERS, TET_4_POINTS, [[0.25, 0.25, 0.25]]])
_HEX_GAUSS2 = _hex_gauss(2)
_HEX_GAUSS3 = _hex_gauss(3)
# det J of the regular tetrahedron of unit edge on the reference one (6 V = 1 / sqrt 2) and of
# the unit cube on [-1, 1]^3 (V / 8).
_TET_REGULAR, _HEX_REGULAR = 1.0 / np.sqrt(2.0), 1.0 / 8.0

ELEMENTS = {
    e.cell_type: e
    for e in (
        ReferenceElement(
            "tetra",
            "C3D4",
            4,
            4,
            TET4_CORNERS,
            _tet4,
            (TET_4_POINTS, TET_4_WEIGHTS),
            (TET_4_POINTS, TET_4_WEIGHTS),
            _TET_CHECK[[0, 1, 2, 3, 8]],
            TET_EDGES,
            _TET_REGULAR,
        ),  # fmt: skip
        ReferenceElement(
            "tetra10",
            "C3D10",
            10,
            4,
            _TET10_NATURAL,
            _tet10,
            (TET_4_POINTS, TET_4_WEIGHTS),
            _tet_conical(4),
            _TET_CHECK,
            TET_EDGES,
            _TET_REGULAR,
        ),  # fmt: skip
        ReferenceElement(
            "hexahedron",
            "C3D8",
            8,
            8,
            HEX8_CORNERS,
            _hex8,
            _HEX_GAUSS2,
            _HEX_GAUSS2,
            np.vstack([HEX8_CORNERS, np.zeros((1, 3))]),
            HEX_EDGES,
            _HEX_REGULAR,
        ),  # fmt: skip
        ReferenceElement(
            "hexahedron20",
            "C3D20",
            20,
            8,
            np.vstack([HEX8_CORNERS, _HEX20_MID]),
            _hex20,
            _HEX_GAUSS3,
            _HEX_GAUSS3,
            np.vstack([HEX8_CORNERS, _HEX_GAUSS3[0]]),
            HEX_EDGES,
            _HEX_REGULAR,
        ),  # fmt: skip
    )
}
