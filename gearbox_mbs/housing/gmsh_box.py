"""The box housing meshed by gmsh into unstructured tetrahedra, with bores through the end walls
at the seats (`[housing] mesher = "gmsh"`; docs/model.md, "Housing meshes of tetrahedra and
quadratic elements"). gmsh is an optional dependency (the `mesh` extra): without it the grid
mesher (housing.mesh.box_housing_mesh) is the only one.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from gearbox_mbs.housing.mesh import HousingMesh
from gearbox_mbs.housing.mesh_file import read_mesh_file


def gmsh_available() -> bool:
    """True when the gmsh Python package imports."""
    try:
        import gmsh  # noqa: F401
    except (ImportError, OSError):  # OSError: the wheel's shared library missing or broken
        return False
    return True


def gmsh_box_mesh(outer_m, wall_m, element_size_m, bores=(), quadratic=True) -> HousingMesh:
    """The closed box (outer (3,) m, six walls of `wall_m` m) less the bores, meshed by gmsh's
    OpenCASCADE kernel and Delaunay mesher into tetrahedra of edges up to `element_size_m` m:
    10-node (`quadratic`, mid-edge nodes on the bores' circles) or 4-node.

    bores: (x_m, y_m, z_m, radius_m) per bore, a cylinder along x through the end wall the point
    lies in (x within a wall thickness of x = 0 or x = length). Deterministic for one gmsh
    version (one thread). The mesh goes through a temporary .msh file and read_mesh_file, so it
    gets the quality checks of any mesh file."""
    import gmsh

    length, width, height = (float(v) for v in outer_m)
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        occ = gmsh.model.occ
        box = occ.addBox(0.0, 0.0, 0.0, length, width, height)
        cavity = occ.addBox(wall_m, wall_m, wall_m, length - 2 * wall_m, width - 2 * wall_m, height - 2 * wall_m)
        tools = [(3, cavity)]
        for x, y, z, radius in bores:
            start = -wall_m if x < 0.5 * length else length - 2 * wall_m  # through its wall, with margin
            tools.append((3, occ.addCylinder(start, y, z, 3 * wall_m, 0.0, 0.0, radius)))
        occ.cut([(3, box)], tools)
        occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMax", element_size_m)
        gmsh.option.setNumber("Mesh.MeshSizeMin", 0.0)
        gmsh.option.setNumber("Mesh.ElementOrder", 2 if quadratic else 1)
        gmsh.option.setNumber("Mesh.SecondOrderLinear", 0)  # mid-edge nodes on the curved bores
        gmsh.model.mesh.generate(3)
        with tempfile.TemporaryDirectory() as folder:
            path = Path(folder) / "housing.msh"
            gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
            gmsh.write(str(path))
            return read_mesh_file(path, unit_m=1.0, key="housing.mesher")
    finally:
        gmsh.finalize()
