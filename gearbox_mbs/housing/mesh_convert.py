"""The generated hexahedral meshes (the box, the block) as other element types: split into
tetrahedra, and given mid-edge nodes for the quadratic elements (docs/model.md, "Housing meshes
of tetrahedra and quadratic elements"). Imported meshes are used as read.
"""

from __future__ import annotations

import numpy as np

from gearbox_mbs.housing.elements import ELEMENTS
from gearbox_mbs.housing.mesh import HousingMesh

# Kuhn's split of a hexahedron into six tetrahedra around its diagonal from node 1 to node 7
# (C3D8 numbering, 0-based here 0 to 6). Every face is cut along the diagonal from its corner
# nearest node 1, so on a grid of hexahedra oriented alike the neighbours' cuts coincide and
# the tetrahedra conform.
_KUHN = np.array([[0, 1, 2, 6], [0, 2, 3, 6], [0, 3, 7, 6], [0, 7, 4, 6], [0, 4, 5, 6], [0, 5, 1, 6]])

_QUADRATIC = {"tetra": "tetra10", "hexahedron": "hexahedron20"}

# Box element choices ([housing] element) as the cell types they make from the hexahedral box.
BOX_ELEMENTS = {"C3D8I": "hexahedron", "C3D20": "hexahedron20", "C3D4": "tetra", "C3D10": "tetra10"}


def tetrahedral_mesh(mesh: HousingMesh) -> HousingMesh:
    """The 8-node hexahedra of `mesh` each split into six 4-node tetrahedra (C3D4 order, positive
    volume), same nodes. Conforming for meshes whose hexahedra are all oriented alike, as
    box_housing_mesh and block_mesh make them."""
    if mesh.cell_type != "hexahedron":
        raise ValueError(f"mesh.cell_type = {mesh.cell_type!r}: allowed 'hexahedron' to split into tetrahedra")
    tets = mesh.elements[:, _KUHN].reshape(-1, 4)
    x = mesh.nodes[tets]
    volume = np.einsum("ei,ei->e", np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]), x[:, 3] - x[:, 0])
    flip = volume < 0
    tets[flip] = tets[flip][:, [0, 2, 1, 3]]
    return HousingMesh(mesh.nodes, tets, "tetra")


def quadratic_mesh(mesh: HousingMesh) -> HousingMesh:
    """`mesh` of 4-node tetrahedra or 8-node hexahedra with a node at the middle of every edge:
    10-node tetrahedra or 20-node hexahedra (straight edges), the corner nodes first and as before."""
    if mesh.cell_type not in _QUADRATIC:
        raise ValueError(f"mesh.cell_type = {mesh.cell_type!r}: allowed {', '.join(map(repr, _QUADRATIC))}")
    edges = np.array(ELEMENTS[mesh.cell_type].edges)
    pairs = np.sort(mesh.elements[:, edges], axis=2)  # (e, edges, 2)
    unique, index = np.unique(pairs.reshape(-1, 2), axis=0, return_inverse=True)
    middles = 0.5 * (mesh.nodes[unique[:, 0]] + mesh.nodes[unique[:, 1]])
    mid_nodes = len(mesh.nodes) + index.reshape(len(mesh.elements), len(edges))
    elements = np.hstack([mesh.elements, mid_nodes])
    return HousingMesh(np.vstack([mesh.nodes, middles]), elements, _QUADRATIC[mesh.cell_type])


def as_element(mesh: HousingMesh, element: str) -> HousingMesh:
    """The hexahedral `mesh` as `element` (a key of BOX_ELEMENTS)."""
    cell_type = BOX_ELEMENTS[element]
    if cell_type.startswith("tetra"):
        mesh = tetrahedral_mesh(mesh)
    return quadratic_mesh(mesh) if cell_type in _QUADRATIC.values() else mesh
