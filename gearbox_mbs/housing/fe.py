"""Linear finite elements of the housing: the 8-node hexahedron with incompatible modes, the
isoparametric 4- and 10-node tetrahedra and 20-node hexahedron, and their sparse mass and
stiffness matrices (docs/model.md, "Housing"; "Housing meshes of tetrahedra and quadratic
elements").

The stiffness is Wilson's hexahedron with Taylor's correction (Taylor, Beresford, Wilson 1976;
Abaqus's C3D8I): nine internal bubble modes 1 - xi^2, 1 - eta^2, 1 - zeta^2 per direction,
condensed per element. Without them one trilinear element through a wall's thickness locks in
shear and is several times too stiff in bending; with them it is exact for pure bending of a
rectangular element, and it still passes the patch test. The mass is consistent (trilinear
shape functions, 2x2x2 Gauss, exact for parallelepipeds). Degrees of freedom: node i's
displacements x, y, z are 3 i, 3 i + 1, 3 i + 2.

The other types are plain isoparametric elements (housing.elements: shape functions, node order,
quadrature): C3D4 and C3D10 with the 4-point rule for the stiffness (Abaqus's), C3D20 with full
3x3x3 Gauss (not the reduced 2x2x2 of C3D20R, whose hourglass modes a single element through a
wall would show); consistent masses, exact for straight-edged elements.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from gearbox_mbs.housing.elements import ELEMENTS, HEX8_CORNERS
from gearbox_mbs.housing.mesh import HousingMesh

_GAUSS = HEX8_CORNERS / np.sqrt(3.0)  # 2x2x2 points, weight 1 each
_HEX8 = ELEMENTS["hexahedron"]


def elasticity_matrix(youngs_modulus_pa, poisson_ratio):
    """Isotropic 6x6 D (Pa) in Voigt order xx, yy, zz, xy, yz, zx with engineering shears."""
    e, nu = youngs_modulus_pa, poisson_ratio
    lam = e * nu / ((1 + nu) * (1 - 2 * nu))
    mu = e / (2 * (1 + nu))
    d = np.zeros((6, 6))
    d[:3, :3] = lam
    d[np.arange(3), np.arange(3)] += 2 * mu
    d[np.arange(3, 6), np.arange(3, 6)] = mu
    return d


def _strain_matrices(dndx):
    """B (..., 6, 3 m) from shape-function gradients dndx (..., m, 3)."""
    shape = dndx.shape[:-2]
    m = dndx.shape[-2]
    b = np.zeros((*shape, 6, 3 * m))
    dx, dy, dz = dndx[..., 0], dndx[..., 1], dndx[..., 2]
    b[..., 0, 0::3], b[..., 1, 1::3], b[..., 2, 2::3] = dx, dy, dz
    b[..., 3, 0::3], b[..., 3, 1::3] = dy, dx
    b[..., 4, 1::3], b[..., 4, 2::3] = dz, dy
    b[..., 5, 0::3], b[..., 5, 2::3] = dz, dx
    return b


def hex8_matrices(coordinates_m, youngs_modulus_pa, poisson_ratio, density_kg_m3):
    """Element stiffness (e, 24, 24) N/m and consistent mass (e, 24, 24) kg of hexahedra with
    corner coordinates `coordinates_m` (e, 8, 3) m in C3D8 order (incompatible modes condensed)."""
    x = np.asarray(coordinates_m, dtype=float)
    _, dn = _HEX8.shape_functions(_GAUSS)  # (8 points, 8 nodes, 3)
    jac = np.einsum("gni,enj->egij", dn, x)  # J[i, j] = d x_j / d xi_i
    det = np.linalg.det(jac)
    if np.any(det <= 0):
        bad = int(np.nonzero((det <= 0).any(axis=1))[0][0])
        raise ValueError(f"coordinates_m: element {bad} is inverted or degenerate (C3D8 node order needed)")
    dndx = np.linalg.solve(jac[:, :, None, :, :], dn[None, :, :, :, None])[..., 0]  # (e, g, 8, 3)
    b = _strain_matrices(dndx)
    d = elasticity_matrix(youngs_modulus_pa, poisson_ratio)
    # Incompatible modes with Taylor's correction: gradients mapped by the centre Jacobian and
    # scaled by det J0 / det J, so that their strains integrate to zero over any element.
    jac0 = np.einsum("ni,enj->eij", _HEX8.shape_functions(np.zeros((1, 3)))[1][0], x)
    det0 = np.linalg.det(jac0)
    dbubble = np.zeros((8, 3, 3))
    dbubble[:, np.arange(3), np.arange(3)] = -2.0 * _GAUSS
    gx = np.linalg.solve(jac0[:, None, None, :, :], dbubble[None, :, :, :, None])[..., 0]  # (e, g, 3, 3)
    g = _strain_matrices(gx * (det0[:, None] / det)[:, :, None, None])
    w = det[:, :, None, None]
    k_uu = np.einsum("egki,kl,eglj->eij", b * w, d, b)
    k_ua = np.einsum("egki,kl,eglj->eij", b * w, d, g)
    k_aa = np.einsum("egki,kl,eglj->eij", g * w, d, g)
    k = k_uu - k_ua @ np.linalg.solve(k_aa, np.swapaxes(k_ua, 1, 2))
    n, _ = _HEX8.shape_functions(_GAUSS)  # (g, 8)
    m_scalar = density_kg_m3 * np.einsum("gi,gj,eg->eij", n, n, det)
    m = np.zeros_like(k)
    for c in range(3):
        m[:, c::3, c::3] = m_scalar
    return 0.5 * (k + np.swapaxes(k, 1, 2)), m


def isoparametric_matrices(coordinates_m, cell_type, youngs_modulus_pa, poisson_ratio, density_kg_m3):
    """Element stiffness (e, 3 m, 3 m) N/m and consistent mass (e, 3 m, 3 m) kg of `cell_type`
    elements ("tetra", "tetra10", "hexahedron20"; housing.elements) with node coordinates
    `coordinates_m` (e, m, 3) m in Abaqus order; the 8-node hexahedron is hex8_matrices'."""
    element = ELEMENTS[cell_type]
    x = np.asarray(coordinates_m, dtype=float)
    points, weights = element.stiffness_rule
    _, dn = element.shape_functions(points)
    jac = np.einsum("gni,enj->egij", dn, x)
    det = np.linalg.det(jac)
    if np.any(det <= 0):
        bad = int(np.nonzero((det <= 0).any(axis=1))[0][0])
        raise ValueError(f"coordinates_m: element {bad} is inverted or degenerate ({element.abaqus} node order needed)")
    dndx = np.linalg.solve(jac[:, :, None, :, :], dn[None, :, :, :, None])[..., 0]
    b = _strain_matrices(dndx)  # (e, g, 6, 3 m)
    db = np.einsum("kl,eglj->egkj", elasticity_matrix(youngs_modulus_pa, poisson_ratio), b)
    k = np.einsum("egki,egkj->eij", b * (det * weights)[:, :, None, None], db)
    points, weights = element.mass_rule
    n, dn = element.shape_functions(points)
    det = np.linalg.det(np.einsum("gni,enj->egij", dn, x))
    m_scalar = density_kg_m3 * np.einsum("gi,gj,eg->eij", n, n, det * weights)
    m = np.zeros_like(k)
    for c in range(3):
        m[:, c::3, c::3] = m_scalar
    return 0.5 * (k + np.swapaxes(k, 1, 2)), m


# Elements per batch of the assembly: the element matrices of a batch of 20-node hexahedra take
# about 60 MB, where all of a 60000-node mesh's at once would take gigabytes.
_BATCH = 2000


def assemble(mesh: HousingMesh, youngs_modulus_pa, poisson_ratio, density_kg_m3):
    """Global (M kg, K N/m) as scipy CSR matrices (3 n, 3 n) of the mesh's n nodes, any
    element type of housing.elements (the 8-node hexahedron as C3D8I)."""
    per = 3 * mesh.elements.shape[1]
    shape = (mesh.dofs, mesh.dofs)
    mass, stiffness = sp.csr_matrix(shape), sp.csr_matrix(shape)
    for start in range(0, len(mesh.elements), _BATCH):
        elements = mesh.elements[start : start + _BATCH]
        x = mesh.nodes[elements]
        if mesh.cell_type == "hexahedron":
            k_e, m_e = hex8_matrices(x, youngs_modulus_pa, poisson_ratio, density_kg_m3)
        else:
            k_e, m_e = isoparametric_matrices(x, mesh.cell_type, youngs_modulus_pa, poisson_ratio, density_kg_m3)
        dofs = (3 * elements[:, :, None] + np.arange(3)).reshape(len(elements), per)
        rows = np.repeat(dofs, per, axis=1).ravel()
        cols = np.tile(dofs, (1, per)).ravel()
        mass = mass + sp.csr_matrix((m_e.ravel(), (rows, cols)), shape=shape)
        stiffness = stiffness + sp.csr_matrix((k_e.ravel(), (rows, cols)), shape=shape)
    return mass, stiffness
