"""Housing meshes read from files of the formats meshio reads, and the element quality checks of
every element type (docs/checks.md, "Housing meshes of tetrahedra and quadratic elements")."""

import warnings

import meshio
import numpy as np
import pytest

from gearbox_mbs import commands
from gearbox_mbs.config import load_preset_data, to_toml
from gearbox_mbs.housing.fe import assemble
from gearbox_mbs.housing.mesh import block_mesh
from gearbox_mbs.housing.mesh_convert import as_element
from gearbox_mbs.housing.mesh_file import read_mesh_file

STEEL = (206e9, 0.3, 7850.0)
BLOCK = block_mesh((0.04, 0.02, 0.02), (2, 1, 1))


def _write(path, nodes, cells, **kw):
    """`cells` [(meshio cell type, (e, m) 0-based)] with `nodes` (n, 3) in mm written by meshio."""
    meshio.write(path, meshio.Mesh(np.asarray(nodes) * 1e3, [(t, np.asarray(c)) for t, c in cells]), **kw)
    return path


@pytest.mark.parametrize("element", ["C3D10", "C3D20"])
@pytest.mark.parametrize(("suffix", "options"), [(".vtu", {}), (".msh", {"file_format": "gmsh22"}), (".inp", {})])
def test_quadratic_mesh_round_trips_through_meshio(tmp_path, element, suffix, options):
    # Written by meshio, read back by ours (an .inp by our own reader, which so agrees with
    # meshio's node order and its C3D10MH / C3D20RH names): the same nodes, elements and type,
    # and so the same matrices.
    mesh = as_element(BLOCK, element)
    path = _write(tmp_path / f"m{suffix}", mesh.nodes, [(mesh.cell_type, mesh.elements)], **options)
    back = read_mesh_file(path, unit_m=1e-3)
    assert back.cell_type == mesh.cell_type
    assert np.array_equal(back.elements, mesh.elements)
    assert np.allclose(back.nodes, mesh.nodes, rtol=0, atol=1e-15)
    m_a, k_a = assemble(mesh, *STEEL)
    m_b, k_b = assemble(back, *STEEL)
    assert abs(k_a - k_b).max() < 1e-12 * abs(k_a).max() and abs(m_a - m_b).max() < 1e-12 * abs(m_a).max()


def test_lower_dimensional_cells_are_skipped_and_blocks_joined(tmp_path):
    # What a mesher writes: the solid in two blocks plus its surface triangles.
    mesh = as_element(BLOCK, "C3D4")
    half = len(mesh.elements) // 2
    faces = mesh.elements[:, :3]
    cells = [("triangle", faces), ("tetra", mesh.elements[:half]), ("tetra", mesh.elements[half:])]
    back = read_mesh_file(_write(tmp_path / "m.vtu", mesh.nodes, cells))
    assert np.array_equal(back.elements, mesh.elements)


def _tet10():
    return as_element(BLOCK, "C3D10")


# A C3D10's mirror image: corners 2 and 3 swapped, and with them the edges 1-2 / 3-1 and 2-4 / 3-4.
TET10_MIRROR = [0, 2, 1, 3, 6, 5, 4, 7, 9, 8]


def _cases():
    """(name, nodes, [(type, elements)], message fragment) of bad meshes."""
    tet = _tet10()
    nodes, e = tet.nodes, tet.elements
    one = nodes[e[0]]  # the first element alone, its nodes 0..9
    flat = one.copy()
    flat[3] = one[:3].mean(axis=0)  # corner 4 moved into the face 1-2-3, its edges' middles with it
    for k, (a, b) in enumerate(((0, 3), (1, 3), (2, 3))):
        flat[7 + k] = 0.5 * (flat[a] + flat[b])
    moved = nodes.copy()
    moved[e[0, 4]] += 0.6 * (nodes[e[0, 1]] - nodes[e[0, 0]])  # mid-edge node 5 past corner 2
    nan = nodes.copy()
    nan[7, 1] = np.nan
    twice = e.copy()
    twice[2, 9] = twice[2, 8]
    extra = np.vstack([nodes, [[1.0, 1.0, 1.0]]])
    hexes = BLOCK
    return [
        ("inverted", one, [("tetra10", [TET10_MIRROR])], "element 1 is inverted"),
        ("flat", flat, [("tetra10", [np.arange(10)])], "element 1 is degenerate"),
        ("mid-node", moved, [("tetra10", e)], "element 1's node 5 lies"),
        ("nan", nan, [("tetra10", e)], "node 8 has a coordinate that is not finite"),
        ("twice", nodes, [("tetra10", twice)], "element 3 uses a node twice (a collapsed C3D10)"),
        ("unused", extra, [("tetra10", e)], f"node {len(extra)} belongs to no element"),
        (
            "mixed",
            np.vstack([hexes.nodes, nodes]),
            [("hexahedron", hexes.elements), ("tetra10", e + len(hexes.nodes))],
            "element types hexahedron and tetra10: allowed one element type per mesh",
        ),
        ("wedge", nodes[:6], [("wedge", [np.arange(6)])], "element type wedge: allowed tetra, tetra10"),
        ("surface", nodes[:3], [("triangle", [np.arange(3)])], "no solid cells"),
    ]


@pytest.mark.parametrize(("name", "nodes", "cells", "fragment"), _cases(), ids=[c[0] for c in _cases()])
def test_bad_meshes_are_refused_naming_file_element_and_fault(tmp_path, name, nodes, cells, fragment):
    path = _write(tmp_path / f"{name}.vtu", nodes, cells)
    with pytest.raises(ValueError) as raised:
        read_mesh_file(path)
    message = str(raised.value)
    assert f"{name}.vtu" in message and fragment in message and "\n" not in message


@pytest.mark.parametrize(
    ("element", "order"),
    # A C3D20's mirror: top and bottom faces swapped, with their edges; the vertical edges stay.
    [("C3D4", [0, 2, 1, 3]), ("C3D20", [4, 5, 6, 7, 0, 1, 2, 3, 12, 13, 14, 15, 8, 9, 10, 11, 16, 17, 18, 19])],
)
def test_mirrored_elements_of_each_type_are_inverted(tmp_path, element, order):
    mesh = as_element(BLOCK, element)
    path = _write(tmp_path / "m.vtu", mesh.nodes, [(mesh.cell_type, mesh.elements[:, order])])
    with pytest.raises(ValueError, match=r"m.vtu: element 1 is inverted .* allowed C3D(4|20) node order"):
        read_mesh_file(path)


def test_sliver_of_near_zero_volume_is_degenerate(tmp_path):
    # A tetrahedron of 20 mm edges whose fourth corner sits 1 nm above the face opposite it:
    # volume 1e-7 of a regular one's, its Jacobian positive everywhere, still refused.
    nodes = np.array([[0, 0, 0], [0.02, 0, 0], [0, 0.02, 0], [0.005, 0.005, 1e-9]])
    path = _write(tmp_path / "sliver.vtu", nodes, [("tetra", [[0, 1, 2, 3]])])
    with pytest.raises(ValueError, match="sliver.vtu: element 1 is degenerate"):
        read_mesh_file(path)


def test_unreadable_file_is_one_line(tmp_path):
    path = tmp_path / "junk.msh"
    path.write_text("$MeshFormat\nnot a mesh\n")
    with pytest.raises(ValueError, match="junk.msh: meshio cannot read it") as raised:
        read_mesh_file(path)
    assert "\n" not in str(raised.value)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        (
            "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 0, 0, 1\n5, 1, 1, 1\n*ELEMENT, TYPE=C3D4\n1, 1, 2, 3, 4\n"
            "*ELEMENT, TYPE=C3D8\n2, 1, 2, 3, 4, 5, 5, 5, 5\n",
            "element type C3D8 after C3D4: allowed one element geometry per mesh",
        ),
        (
            "*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 0, 0, 1\n*ELEMENT, TYPE=C3D4\n7, 1, 3, 2, 4\n",
            "element 7 is inverted",
        ),
        (
            "*NODE\n1, 0, 0, 0\n*ELEMENT, TYPE=C3D10\n1, 1, 1, 1\n1, 1, 1\n",
            "the last element has 6 nodes, C3D10 needs 10",
        ),
    ],
    ids=["mixed", "inverted-label", "short"],
)
def test_abaqus_files_of_the_new_types_name_line_or_label(tmp_path, text, fragment):
    path = tmp_path / "bad.inp"
    path.write_text(text)
    with pytest.raises(ValueError, match="bad.inp") as raised:
        read_mesh_file(path)
    assert fragment in str(raised.value)


def test_bad_mesh_file_in_the_config_is_one_line_exit_2(tmp_path, monkeypatch, capsys):
    mesh = _tet10()
    _write(tmp_path / "m.vtu", mesh.nodes, [("tetra10", mesh.elements[:, TET10_MIRROR])])
    data = load_preset_data("wind_turbine_rig_housed")
    data["housing"]["mesh_file"] = "m.vtu"
    (tmp_path / "c.toml").write_text(to_toml(data))
    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        code = commands.main(["simulate", "c.toml", "--out", "r"])
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(lines) == 1, lines
    assert "housing.mesh_file = 'm.vtu'" in lines[0] and "element 1 is inverted" in lines[0]
    assert not (tmp_path / "r").exists()


def test_element_key_with_a_mesh_file_is_refused(tmp_path, monkeypatch):
    from gearbox_mbs.config import parse_config
    from gearbox_mbs.errors import ConfigError

    mesh = as_element(BLOCK, "C3D20")
    _write(tmp_path / "m.vtu", mesh.nodes, [(mesh.cell_type, mesh.elements)])
    data = load_preset_data("wind_turbine_rig_housed")
    data["housing"].update(mesh_file=str(tmp_path / "m.vtu"), element="C3D10")
    with pytest.raises(ConfigError, match="housing.element = 'C3D10' with housing.mesh_file"):
        parse_config(data)
    data["housing"].pop("mesh_file")
    data["housing"]["element"] = "C3D27"
    with pytest.raises(ConfigError, match="housing.element = 'C3D27': allowed one of C3D8I, C3D20, C3D4, C3D10"):
        parse_config(data)
