"""The housing's tetrahedra and quadratic hexahedra against closed forms and against scikit-fem
(docs/checks.md, "Housing meshes of tetrahedra and quadratic elements")."""

import numpy as np
import pytest
import scipy.linalg as la
import scipy.sparse.linalg as sla

from gearbox_mbs.housing.elements import ELEMENTS, HEX8_CORNERS
from gearbox_mbs.housing.fe import assemble, isoparametric_matrices
from gearbox_mbs.housing.mesh import HousingMesh, block_mesh, check_mesh
from gearbox_mbs.housing.mesh_convert import as_element, quadratic_mesh, tetrahedral_mesh

STEEL = (206e9, 0.3, 7850.0)
NEW = ("C3D4", "C3D10", "C3D20")


@pytest.mark.parametrize("cell_type", list(ELEMENTS))
def test_shape_functions_interpolate_their_nodes(cell_type):
    # N_a(x_b) = delta_ab, sum N = 1 anywhere, and dN the derivative of N (central differences,
    # step 1e-6: truncation ~1e-12, rounding ~1e-10 on values of order 1).
    element = ELEMENTS[cell_type]
    n, _ = element.shape_functions(element.natural)
    assert np.allclose(n, np.eye(element.nodes), atol=1e-14)
    points = np.random.default_rng(3).uniform(0.0, 0.3, (6, 3))
    n, dn = element.shape_functions(points)
    assert np.allclose(n.sum(axis=1), 1.0, atol=1e-14)
    h = 1e-6
    numeric = np.stack(
        [
            (element.shape_functions(points + h * e)[0] - element.shape_functions(points - h * e)[0]) / (2 * h)
            for e in np.eye(3)
        ],
        axis=-1,
    )
    assert np.allclose(dn, numeric, atol=1e-8)


@pytest.mark.parametrize("element", NEW)
def test_patch_of_distorted_elements_carries_uniform_strain_exactly(element):
    # The patch test: a linear displacement field on a patch of distorted (straight-edged)
    # elements leaves no out-of-balance force at the interior nodes (K u = 0 there). The
    # isoparametric elements reproduce linear fields and their quadratures integrate a
    # straight-edged element's stiffness exactly, so only rounding remains.
    hexes = block_mesh((0.2, 0.2, 0.2), (2, 2, 2))
    nodes = hexes.nodes.copy()
    centre = np.all(np.isclose(nodes, 0.1), axis=1)
    nodes[centre] += [0.013, -0.02, 0.017]
    mesh = as_element(HousingMesh(nodes, hexes.elements), element)
    check_mesh(mesh)
    _, stiffness = assemble(mesh, *STEEL)
    strain = np.array([[1e-4, 2e-5, -3e-5], [0.0, -5e-5, 1e-5], [4e-5, 0.0, 2e-5]])
    u = (mesh.nodes @ strain.T).ravel()
    interior = np.all((mesh.nodes > 1e-9) & (mesh.nodes < 0.2 - 1e-9), axis=1)
    assert interior.sum() >= 1
    residual = (stiffness @ u).reshape(-1, 3)[interior]
    assert np.abs(residual).max() < 1e-9 * np.abs(stiffness @ u).max()


def _skfem_matrices(cell_type, corners):
    """scikit-fem's stiffness and mass (dense) of one element on `corners` (its vertices)."""
    import skfem
    from skfem.helpers import dot
    from skfem.models.elasticity import lame_parameters, linear_elasticity

    e, nu, rho = STEEL

    @skfem.BilinearForm
    def mass(u, v, _):
        return rho * dot(u, v)

    if cell_type.startswith("tetra"):
        mesh = skfem.MeshTet(corners.T, np.arange(4)[:, None])
        base = skfem.ElementTetP1() if cell_type == "tetra" else skfem.ElementTetP2()
    else:
        mesh = skfem.MeshHex(corners.T, skfem.MeshHex().t)
        base = skfem.ElementHexS2()
    basis = skfem.Basis(mesh, skfem.ElementVector(base), intorder=4)
    return skfem.asm(linear_elasticity(*lame_parameters(e, nu)), basis).toarray(), skfem.asm(mass, basis).toarray()


@pytest.mark.parametrize("cell_type", ["tetra", "tetra10", "hexahedron20"])
def test_element_matrices_match_scikit_fem(cell_type):
    # An independent implementation of the same element (scikit-fem's Lagrange P1 / P2
    # tetrahedra and serendipity hexahedron, its own quadrature of order 4) on a skewed
    # element: the matrices' spectra agree (a spectrum does not depend on how each code numbers
    # its degrees of freedom). Straight-edged (a parallelepiped hexahedron), where both
    # quadratures are exact: agreement to rounding, 1e-12 relative.
    skew = np.array([[0.1, 0.02, 0.01], [0.0, 0.08, 0.015], [0.005, 0.0, 0.06]])
    if cell_type.startswith("tetra"):
        corners = ELEMENTS["tetra"].natural @ skew.T
        linear = HousingMesh(corners, np.arange(4)[None], "tetra")
        theirs_corners = corners
    else:
        import skfem

        cube = skfem.MeshHex().p.T  # scikit-fem's unit cube: its own vertex order
        theirs_corners = cube @ skew.T
        order = [int(np.argmin(np.linalg.norm(cube - (c + 1) / 2, axis=1))) for c in HEX8_CORNERS]
        linear = HousingMesh(theirs_corners, np.array([order]), "hexahedron")
    mesh = linear if cell_type == "tetra" else quadratic_mesh(linear)
    k, m = isoparametric_matrices(mesh.nodes[mesh.elements], cell_type, *STEEL)
    k_ref, m_ref = _skfem_matrices(cell_type, theirs_corners)
    for mine, theirs in ((k[0], k_ref), (m[0], m_ref)):
        a, b = np.linalg.eigvalsh(mine), np.linalg.eigvalsh(theirs)
        assert np.abs(a - b).max() < 1e-12 * np.abs(b).max()


@pytest.mark.parametrize("element", NEW)
def test_free_element_has_six_rigid_modes_and_its_mass(element):
    mesh = as_element(block_mesh((0.3, 0.1, 0.05), (2, 1, 1)), element)
    mass, stiffness = assemble(mesh, *STEEL)
    w2 = la.eigh(stiffness.toarray(), mass.toarray(), eigvals_only=True)
    assert np.all(np.abs(w2[:6]) < 1e-6 * w2[6])
    ones = np.zeros(mesh.dofs)
    ones[0::3] = 1.0
    assert ones @ mass @ ones == pytest.approx(STEEL[2] * 0.3 * 0.1 * 0.05, rel=1e-12)


LENGTH, SIDE = 1.0, 0.05


def _cantilever(element, along):
    """Clamped at x = 0: (lowest bending frequency Hz, mean tip-face deflection m under 1 kN
    in z shared equally by the tip face's nodes) of the LENGTH x SIDE x SIDE steel bar,
    `along` elements along it, 1 through the section (a C3D4 or C3D10 bar: six tetrahedra in
    each of those hexahedra)."""
    mesh = as_element(block_mesh((LENGTH, SIDE, SIDE), (along, 1, 1)), element)
    mass, stiffness = assemble(mesh, *STEEL)
    clamped = np.nonzero(mesh.nodes[:, 0] < 1e-12)[0]
    free = np.setdiff1d(np.arange(mesh.dofs), (3 * clamped[:, None] + np.arange(3)).ravel())
    k, m = stiffness[free][:, free].tocsc(), mass[free][:, free].tocsc()
    w2 = sla.eigsh(k, k=1, M=m, sigma=0, return_eigenvectors=False)
    tip = np.nonzero(mesh.nodes[:, 0] > LENGTH - 1e-12)[0]
    force = np.zeros(mesh.dofs)
    force[3 * tip + 2] = 1e3 / len(tip)
    u = np.zeros(mesh.dofs)
    u[free] = sla.spsolve(k, force[free])
    return float(np.sqrt(w2[0]) / (2 * np.pi)), float(u[3 * tip + 2].mean())


E, NU, RHO = STEEL
I_SECTION, AREA = SIDE**4 / 12, SIDE**2
SHEAR_AREA = AREA * 10 * (1 + NU) / (12 + 11 * NU)  # Cowper's shear coefficient of a square section
G = E / (2 * (1 + NU))
# Euler-Bernoulli f1 (1.8751^2 / 2 pi sqrt(EI / rho A L^4)) and Timoshenko's tip deflection
# P L^3 / (3 E I) + P L / (k G A) for P = 1 kN.
F1_HZ = 1.875104**2 / (2 * np.pi) * np.sqrt(E * I_SECTION / (RHO * AREA * LENGTH**4))
TIP_M = 1e3 * LENGTH**3 / (3 * E * I_SECTION) + 1e3 * LENGTH / (G * SHEAR_AREA)


@pytest.mark.parametrize("element", ["C3D10", "C3D20"])
def test_cantilever_frequency_and_deflection_converge_on_the_beam_values(element):
    # The fully clamped root face also stops the section's Poisson contraction; one element
    # length resolves that local stiffening, so the error falls as the element length (measured
    # for C3D20 at 5, 10, 20 elements along: tip deflection -3.8, -1.8, -1.0 %, f1 +2.5, +1.0,
    # +0.5 %). Checked: each halving reduces the error, the 20-element values lie within 1.5 %
    # of the beam's, and the first-order extrapolation 2 x(20) - x(10) within 0.5 % (what is
    # left: shear and rotary inertia lower f1 by ~0.2 % against Euler-Bernoulli at L/h = 20,
    # and the 3D solid is not a beam near the root).
    coarse, fine = _cantilever(element, 10), _cantilever(element, 20)
    for k, exact in enumerate((F1_HZ, TIP_M)):
        assert abs(fine[k] / exact - 1) < abs(coarse[k] / exact - 1)
        assert fine[k] == pytest.approx(exact, rel=0.015)
        assert 2 * fine[k] - coarse[k] == pytest.approx(exact, rel=0.005)


def test_linear_tetrahedra_lock_in_bending():
    # Why the box's default is C3D8I and tetrahedral housings want C3D10: the constant-strain
    # tetrahedron on the same bar is far too stiff (f1 +90 % at 20 x 1 x 1; asserted > +30 %).
    frequency, _ = _cantilever("C3D4", 20)
    assert frequency > 1.3 * F1_HZ


def test_tetrahedral_split_conforms_and_fills_the_block():
    hexes = block_mesh((0.3, 0.2, 0.1), (3, 2, 2))
    tets = tetrahedral_mesh(hexes)
    check_mesh(tets)
    # Conforming: every interior triangle is shared by exactly two tetrahedra, every boundary
    # one lies on the block's surface.
    faces = np.sort(tets.elements[:, [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]].reshape(-1, 3), axis=1)
    unique, counts = np.unique(faces, axis=0, return_counts=True)
    assert set(counts) <= {1, 2}
    centroids = tets.nodes[unique[counts == 1]].mean(axis=1)
    on_surface = np.any(np.isclose(centroids, 0.0) | np.isclose(centroids, [0.3, 0.2, 0.1]), axis=1)
    assert on_surface.all()
    mass, _ = assemble(tets, *STEEL)
    assert mass.sum() == pytest.approx(3 * STEEL[2] * 0.3 * 0.2 * 0.1, rel=1e-12)
