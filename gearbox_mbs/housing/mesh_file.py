"""A housing mesh read from a file: Abaqus `.inp` by our own reader (housing.mesh, which names
the line of a fault and the file's labels), every other format meshio reads (Gmsh `.msh`, VTK
`.vtu` / `.vtk`, `.med`, `.xdmf`, ...) through meshio (docs/model.md, "Housing meshes of
tetrahedra and quadratic elements"; README, "[housing]").
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gearbox_mbs.housing.elements import ELEMENTS
from gearbox_mbs.housing.mesh import MAX_INP_BYTES, HousingMesh, check_mesh, read_abaqus_inp
from gearbox_mbs.input_files import read_bytes

# Cells of fewer dimensions than a solid (points, lines, faces: the surfaces and edges a mesher
# writes with the volume) carry no stiffness: skipped.
_LOWER = ("vertex", "line", "triangle", "quad", "polygon")
ALLOWED_FILES = "a mesh file meshio reads (.inp, .msh, .vtu, ...) of tetra, tetra10, hexahedron or hexahedron20 cells"


def _meshio_read(path):
    """meshio's Mesh of `path`, read by the readers of the formats its extension may hold.

    Not meshio.read: on a file its readers refuse, it prints their errors and calls
    sys.exit(1) (meshio 5.3, _helpers._read_file), where we owe a one-line refusal. So the
    readers are called here, from meshio's own table of them (private, hence the pinned
    meshio in pyproject.toml); ValueError names the file and the last reader's complaint."""
    import meshio  # only for files that are not .inp: the box and Abaqus files do without it
    from meshio._helpers import reader_map

    suffix = Path(path).suffix
    formats = meshio.extension_to_filetypes.get(suffix.lower(), [])
    if not formats:
        raise ValueError(f"{path}: extension {suffix or '(none)'!r} is no mesh format meshio reads")
    complaint = ""
    for name in formats:
        try:
            return reader_map[name](str(path))
        except Exception as error:  # meshio's readers raise many types on a malformed file
            complaint = f"{type(error).__name__}: {error}".splitlines()[0] if str(error) else type(error).__name__
    raise ValueError(f"{path}: meshio cannot read it as {' or '.join(formats)} ({complaint})")


def read_mesh_file(path, unit_m=1e-3, key="housing.mesh_file") -> HousingMesh:
    """The mesh in `path`, coordinates times `unit_m` (m per file unit). A `.inp` file goes to
    read_abaqus_inp; any other through meshio, after the same bounded read (a regular file of
    at most MAX_INP_BYTES; ConfigError naming `key` otherwise). Its solid cells must be of one
    type of housing.elements (several blocks of it are joined; cells of lower dimension are
    skipped). ValueError names the file and the fault, and the mesh is checked whole
    (check_mesh; an element's label there is its 1-based place among the file's solid cells,
    a node's its 1-based place among its points)."""
    if Path(path).suffix.lower() == ".inp":
        return read_abaqus_inp(path, unit_m, key)
    read_bytes(path, f"{key} = {str(path)!r}", MAX_INP_BYTES, ALLOWED_FILES)
    data = _meshio_read(path)
    points = np.asarray(data.points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"{path}: points of {points.shape[-1]} coordinates; allowed 3D points (x, y, z)")
    solids = [block for block in data.cells if not block.type.startswith(_LOWER)]
    if not solids:
        raise ValueError(f"{path}: no solid cells; allowed {', '.join(ELEMENTS)}")
    types = list(dict.fromkeys(block.type for block in solids))
    unknown = [t for t in types if t not in ELEMENTS]
    if unknown:
        raise ValueError(f"{path}: element type {unknown[0]}: allowed {', '.join(ELEMENTS)}")
    if len(types) > 1:
        raise ValueError(
            f"{path}: element types {' and '.join(types)}: allowed one element type per mesh "
            "(mixed meshes are not read)"
        )
    elements = np.vstack([np.asarray(block.data, dtype=np.int64) for block in solids])
    mesh = HousingMesh(points * unit_m, elements, types[0])
    check_mesh(mesh, path)
    return mesh
