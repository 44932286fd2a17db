"""The housing's hexahedron against closed forms (docs/checks.md, "Housing element"), and the
mesh generator and file reader (docs/model.md, "Housing")."""

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as la
import scipy.sparse.linalg as sla

from gearbox_mbs.housing.fe import assemble, hex8_matrices
from gearbox_mbs.housing.mesh import block_mesh, box_housing_mesh, read_abaqus_inp

STEEL = (206e9, 0.3, 7850.0)
DATA = Path(__file__).parent / "data"


def _clamped_modes(mesh, count):
    """Frequencies (Hz) and mode shapes of `mesh` clamped at x = 0."""
    mass, stiffness = assemble(mesh, *STEEL)
    clamped = np.nonzero(mesh.nodes[:, 0] < 1e-12)[0]
    free = np.setdiff1d(np.arange(mesh.dofs), (3 * clamped[:, None] + np.arange(3)).ravel())
    w2, shapes = sla.eigsh(stiffness[free][:, free], k=count, M=mass[free][:, free], sigma=0)
    full = np.zeros((mesh.dofs, count))
    full[free] = shapes
    return np.sqrt(w2) / (2 * np.pi), full


def test_cantilever_first_bending_frequency_against_euler_bernoulli():
    # 1 m x 50 mm x 50 mm steel cantilever, 20 x 1 x 1 elements: one element through the depth
    # is what a housing wall gets; Euler-Bernoulli f1 = 1.8751^2 / (2 pi) sqrt(E I / (rho A L^4)).
    # Tolerance 1 %: at L/h = 20 shear lowers f1 by ~0.2 % and the clamped section's Poisson
    # restraint raises it by a similar amount; a locking element (no incompatible modes) is
    # several times too stiff and fails.
    length, side = 1.0, 0.05
    frequencies, _ = _clamped_modes(block_mesh((length, side, side), (20, 1, 1)), 2)
    e, _, rho = STEEL
    expected = 1.875104**2 / (2 * np.pi) * np.sqrt(e * side**4 / 12 / (rho * side**2 * length**4))
    assert frequencies[0] == pytest.approx(expected, rel=0.01)
    assert frequencies[1] == pytest.approx(expected, rel=0.01)  # the square section's other plane


def test_bar_first_axial_frequency_against_closed_form():
    # Fixed-free bar: f = sqrt(E / rho) / (4 L). The axial mode is the one whose shape is mostly
    # x-displacement. Tolerance 1 %: lateral inertia (Rayleigh-Love) lowers it by
    # (nu pi r_g / (2 L))^2 ~ 0.01 %, 20 consistent-mass elements raise it by ~0.1 %.
    length, side = 1.0, 0.05
    mesh = block_mesh((length, side, side), (20, 1, 1))
    frequencies, shapes = _clamped_modes(mesh, 8)
    axial_share = np.sum(shapes[0::3] ** 2, axis=0) / np.sum(shapes**2, axis=0)
    axial = frequencies[np.argmax(axial_share)]
    assert axial_share.max() > 0.9
    assert axial == pytest.approx(np.sqrt(STEEL[0] / STEEL[2]) / (4 * length), rel=0.01)


def test_free_block_has_six_rigid_modes_and_its_mass():
    mesh = block_mesh((0.3, 0.1, 0.05), (3, 2, 1))
    mass, stiffness = assemble(mesh, *STEEL)
    w2 = la.eigh(stiffness.toarray(), mass.toarray(), eigvals_only=True)
    assert np.all(np.abs(w2[:6]) < 1e-6 * w2[6])
    assert w2[6] > 0
    # The consistent mass moves every node together: total mass = rho V in each direction.
    ones = np.zeros(mesh.dofs)
    ones[0::3] = 1.0
    assert ones @ mass @ ones == pytest.approx(STEEL[2] * 0.3 * 0.1 * 0.05, rel=1e-12)


def test_patch_of_distorted_elements_carries_uniform_strain_exactly():
    # Taylor's correction keeps the patch test: a linear displacement field on distorted
    # elements has no out-of-balance internal force (K u = 0 at interior nodes).
    mesh = block_mesh((0.2, 0.2, 0.2), (2, 2, 2))
    nodes = mesh.nodes.copy()
    centre = np.all(np.isclose(nodes, 0.1), axis=1)
    nodes[centre] += [0.013, -0.02, 0.017]
    distorted = type(mesh)(nodes, mesh.elements)
    _, stiffness = assemble(distorted, *STEEL)
    strain = np.array([[1e-4, 2e-5, -3e-5], [0.0, -5e-5, 1e-5], [4e-5, 0.0, 2e-5]])
    u = (nodes @ strain.T).ravel()
    residual = (stiffness @ u).reshape(-1, 3)[centre]
    scale = np.abs(stiffness @ u).max()
    assert np.abs(residual).max() < 1e-9 * scale


def test_inverted_element_refused():
    corners = block_mesh((1.0, 1.0, 1.0), (1, 1, 1)).nodes
    with pytest.raises(ValueError, match="coordinates_m: element 0"):
        # Bottom and top faces swapped: the element's Jacobian is negative.
        hex8_matrices(corners[None, [4, 5, 6, 7, 0, 1, 2, 3]], *STEEL)


def test_box_mesh_walls_and_grid_planes():
    mesh = box_housing_mesh((0.3, 0.2, 0.25), 0.02, 0.05, through_m=((), (0.07,), ()))
    volume = 0.3 * 0.2 * 0.25 - 0.26 * 0.16 * 0.21
    mass, _ = assemble(mesh, *STEEL)
    ones = np.zeros(mesh.dofs)
    ones[2::3] = 1.0
    assert ones @ mass @ ones == pytest.approx(STEEL[2] * volume, rel=1e-12)
    assert np.any(np.isclose(mesh.nodes[:, 1], 0.07))
    edges = np.linalg.norm(mesh.nodes[mesh.elements[:, 1]] - mesh.nodes[mesh.elements[:, 0]], axis=1)
    assert edges.max() <= 0.05 + 1e-12


def test_abaqus_file_reads_as_the_block_it_describes():
    mesh = read_abaqus_inp(DATA / "housing_block.inp", unit_m=1e-3)
    block = block_mesh((0.04, 0.02, 0.01), (2, 1, 1))
    assert len(mesh.nodes) == 12 and mesh.elements.shape == (2, 8)
    m_file, k_file = assemble(mesh, *STEEL)
    # Same solid: same total mass and the same lowest free-free elastic frequency.
    w_file = la.eigh(k_file.toarray(), m_file.toarray(), eigvals_only=True)
    m_block, k_block = assemble(block, *STEEL)
    w_block = la.eigh(k_block.toarray(), m_block.toarray(), eigvals_only=True)
    assert w_file[6] == pytest.approx(w_block[6], rel=1e-9)
    assert m_file.sum() == pytest.approx(3 * STEEL[2] * 0.04 * 0.02 * 0.01, rel=1e-12)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("*NODE\n1, 0, 0, 0\n*ELEMENT, TYPE=C3D6\n1, 1, 1, 1, 1, 1, 1\n", "element type C3D6: allowed C3D4, C3D10"),
        ("*NODE\n1, 0, 0, 0\n*ELEMENT, TYPE=C3D8\n1, 1, 2, 3, 4, 5, 6, 7, 8\n", "which no \\*NODE defines"),
        ("*NODE\n1, 0, 0\n", "a node needs id, x, y, z"),
        ("*NODE\n1, 0, a, 0\n", "not a list of numbers"),
        ("*HEADING\nnothing\n", "no \\*NODE or no \\*ELEMENT"),
    ],
)
def test_abaqus_file_refusals_name_the_file(tmp_path, text, message):
    path = tmp_path / "bad.inp"
    path.write_text(text)
    with pytest.raises(ValueError, match=message) as raised:
        read_abaqus_inp(path)
    assert "bad.inp" in str(raised.value)
