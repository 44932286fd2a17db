"""The box housing meshed three ways (the hexahedral grid, its tetrahedral split, gmsh's
unstructured tetrahedra with bores) gives one housing (docs/checks.md, "Housing meshes of
tetrahedra and quadratic elements")."""

from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse.linalg as sla

from gearbox_mbs.housing.fe import assemble
from gearbox_mbs.housing.gmsh_box import gmsh_available
from gearbox_mbs.housing.mesh import box_housing_mesh, nodes_within
from gearbox_mbs.housing.mesh_convert import as_element
from gearbox_mbs.housing.model import housing_mesh
from tests.housing_cases import IRON, OUTER_M, WALL_M, small_housing_spec

needs_gmsh = pytest.mark.skipif(not gmsh_available(), reason="gmsh is not installed (extra `mesh`)")


def _free_modes_hz(mesh, count=5):
    """The lowest `count` elastic frequencies (Hz) of the free mesh (no seats, no feet): the
    elements' own answer on the housing's geometry, without the rigid patches, whose tied area
    depends on which nodes a mesh puts inside a radius."""
    mass, stiffness = assemble(mesh, *IRON)
    shift = (2 * np.pi * 50.0) ** 2  # below the first elastic mode: the 6 rigid ones factorise
    w2 = sla.eigsh((stiffness + shift * mass).tocsc(), k=6 + count, M=mass.tocsc(), sigma=0, return_eigenvectors=False)
    return np.sqrt(np.clip(np.sort(w2) - shift, 0.0, None))[6:] / (2 * np.pi)


@pytest.mark.slow
def test_box_as_tetrahedra_has_the_modes_of_the_box_as_hexahedra():
    # The free box at 60 mm elements, one element through the 15 mm walls, as C3D8I hexahedra
    # and as C3D10 tetrahedra (six per hexahedron). Measured: the C3D10 box's first 5 elastic
    # modes lie 2.1-3.9 % below the C3D8I box's (1.2-2.0 % at 40 mm: both converge from above,
    # on the C3D20 grid's values, docs/checks.md); tolerance 5 %, the coarse grid's
    # discretisation error.
    grid = box_housing_mesh(OUTER_M, WALL_M, 0.06)
    hexes, tets = (_free_modes_hz(as_element(grid, e)) for e in ("C3D8I", "C3D10"))
    assert np.max(np.abs(tets / hexes - 1)) < 0.05


@needs_gmsh
@pytest.mark.slow
def test_gmsh_box_has_the_volume_of_its_geometry_and_its_bores():
    # Box less cavity less the bore at the input shaft's seat. The quadratic tetrahedra's
    # curved faces follow the bore's circle closely (measured 1.2e-6 of the volume at 60 mm
    # elements); 1e-4 still fails a bore left uncut (0.3 % of the volume).
    spec = replace(small_housing_spec(element_size_m=0.06), mesher="gmsh", element="C3D10", bore_radius_m=0.025)
    seats = [s for s in spec.seats if s.name.startswith("input")]
    spec = replace(spec, seats=tuple(seats))
    mesh = housing_mesh(spec)
    assert mesh.cell_type == "tetra10"
    inner = np.array(OUTER_M) - 2 * WALL_M
    volume = np.prod(OUTER_M) - np.prod(inner) - len(seats) * np.pi * 0.025**2 * WALL_M
    mass, _ = assemble(mesh, *IRON)
    assert mass.sum() / 3 == pytest.approx(IRON[2] * volume, rel=1e-4)
    # The bores are open: no node within them, and the seat's patch holds the bore's surface.
    for seat in seats:
        radial = np.linalg.norm(mesh.nodes[:, 1:] - np.array(seat.point_m[1:]), axis=1)
        in_wall = np.abs(mesh.nodes[:, 0] - seat.point_m[0]) <= 0.5 * WALL_M + 1e-9
        assert radial[in_wall].min() == pytest.approx(0.025, rel=1e-6)
        patch = nodes_within(mesh, seat.point_m, seat.radius_m)
        assert np.sum(np.isclose(radial[patch], 0.025, rtol=1e-6)) >= 8


@needs_gmsh
@pytest.mark.slow
def test_gmsh_box_has_the_modes_of_the_grid_box():
    # An independent mesh of the same geometry (gmsh's unstructured C3D10, no bores) against
    # the grid's C3D10 at the same 60 mm edge: 5 % as above.
    spec = replace(small_housing_spec(element_size_m=0.06), mesher="gmsh", element="C3D10")
    unstructured = _free_modes_hz(housing_mesh(spec))
    grid = _free_modes_hz(as_element(box_housing_mesh(OUTER_M, WALL_M, 0.06), "C3D10"))
    assert np.max(np.abs(unstructured / grid - 1)) < 0.05
