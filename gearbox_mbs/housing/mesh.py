"""Geometry of the housing: a parametric box meshed into 8-node hexahedra, or a mesh read from
an Abaqus input file, and the quality checks of any mesh (docs/model.md, "Housing"; "Housing
meshes of tetrahedra and quadratic elements").

The housing frame is the gearbox's: x along the shafts, y horizontal, z vertical (up), origin
at the lower corner of the box, metres. Elements use Abaqus's node orders (housing.elements):
a C3D8's nodes 1-4 the face at natural coordinate zeta = -1 counter-clockwise seen from +zeta,
nodes 5-8 above them.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from gearbox_mbs.housing.elements import ELEMENTS, HEX8_CORNERS
from gearbox_mbs.input_files import read_text


@dataclass(frozen=True)
class HousingMesh:
    """Nodes (n, 3) in m and elements (e, m) as 0-based node indices in Abaqus order, all of one
    `cell_type` (meshio's name: "tetra", "tetra10", "hexahedron" (C3D8, our C3D8I), "hexahedron20")."""

    nodes: np.ndarray
    elements: np.ndarray
    cell_type: str = "hexahedron"

    @property
    def dofs(self) -> int:
        return 3 * len(self.nodes)


def grid_lines(length_m, wall_m, element_size_m, through_m=()):
    """Coordinates (m, sorted) of the grid planes along one edge of the box.

    Planes at both outer faces and both inner wall faces, at every coordinate of `through_m`
    (seat and foot centres, so that their patches hold nodes), the gaps between them divided
    evenly into elements no longer than `element_size_m`. A `through_m` plane closer than a
    quarter element to another is dropped: it would make a sliver element.
    """
    fixed = sorted({0.0, wall_m, length_m - wall_m, length_m})
    for c in sorted(through_m):
        if 0.0 < c < length_m and min(abs(c - f) for f in fixed) > 0.25 * element_size_m:
            fixed = sorted([*fixed, float(c)])
    lines = [fixed[0]]
    for a, b in zip(fixed[:-1], fixed[1:]):
        n = max(1, math.ceil((b - a) / element_size_m - 1e-9))
        lines.extend(np.linspace(a, b, n + 1)[1:])
    return np.array(lines)


def box_housing_mesh(outer_m, wall_m, element_size_m, through_m=((), (), ())):
    """A closed box housing (six walls of thickness `wall_m`) as a hexahedral mesh.

    outer_m: (length x, width y, height z) of the outside, m; wall_m: wall thickness, m;
    element_size_m: largest element edge, m; through_m: per axis, coordinates (m) the grid must
    pass through (grid_lines). Each wall has at least one element through its thickness; the
    elements' incompatible modes (housing.fe) carry the walls' bending.
    """
    outer = np.asarray(outer_m, dtype=float)
    if outer.shape != (3,) or np.any(outer <= 0):
        raise ValueError(f"outer_m = {outer_m!r}: allowed three lengths > 0 (m)")
    if not 0 < wall_m < 0.5 * outer.min():
        raise ValueError(f"wall_m = {wall_m!r}: allowed (0, half the smallest outer dimension) m")
    if not element_size_m > 0:
        raise ValueError(f"element_size_m = {element_size_m!r}: allowed > 0 m")
    axes = [grid_lines(outer[k], wall_m, element_size_m, through_m[k]) for k in range(3)]
    shape = tuple(len(a) for a in axes)
    centres = [0.5 * (a[1:] + a[:-1]) for a in axes]
    cx, cy, cz = np.meshgrid(*centres, indexing="ij")
    inside = np.ones(cx.shape, dtype=bool)
    for c, length in zip((cx, cy, cz), outer):
        inside &= (c > wall_m) & (c < length - wall_m)
    i, j, k = np.nonzero(~inside)
    corners = HEX8_CORNERS.astype(int)
    offsets = (corners + 1) // 2  # 0/1 per axis, C3D8 order
    grid_index = np.ravel_multi_index(
        (i[:, None] + offsets[:, 0], j[:, None] + offsets[:, 1], k[:, None] + offsets[:, 2]), shape
    )
    used, elements = np.unique(grid_index, return_inverse=True)
    gx, gy, gz = np.unravel_index(used, shape)
    nodes = np.column_stack([axes[0][gx], axes[1][gy], axes[2][gz]])
    return HousingMesh(nodes, elements.reshape(-1, 8))


def block_mesh(size_m, divisions):
    """A solid block (x, y, z edges `size_m` (3,) m) cut into `divisions` (3,) equal hexahedra
    per edge: the geometry of the element checks (a cantilever, a bar)."""
    axes = [np.linspace(0.0, float(a), int(n) + 1) for a, n in zip(size_m, divisions)]
    shape = tuple(len(a) for a in axes)
    i, j, k = (c.ravel() for c in np.meshgrid(*(np.arange(n - 1) for n in shape), indexing="ij"))
    offsets = (HEX8_CORNERS.astype(int) + 1) // 2
    elements = np.ravel_multi_index(
        (i[:, None] + offsets[:, 0], j[:, None] + offsets[:, 1], k[:, None] + offsets[:, 2]), shape
    )
    gx, gy, gz = np.meshgrid(*axes, indexing="ij")
    return HousingMesh(np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()]), elements)


# An .inp file larger than this is refused unread: the largest mesh allowed (housing.config
# MAX_NODES nodes, about as many elements) takes a few MB of text.
MAX_INP_BYTES = 50 * 10**6
MAX_ID = 2**31 - 1  # node and element labels: positive 32-bit integers, as Abaqus and meshio write them
# An element whose smallest Jacobian (at its corners and integration points) is below this
# fraction of its mean (volume / reference volume), or of a regular element's of its longest
# edge, is degenerate (a collapsed edge or face, a sliver): its stiffness matrix would be
# singular or nearly so.
MIN_JACOBIAN_RATIO = 1e-6
# The Abaqus solid types read, by the geometry they have: the suffixes (H hybrid, I incompatible
# modes, M modified, R reduced integration) name Abaqus formulations; the housing uses its own
# (housing.fe) for each geometry.
ABAQUS_TYPES = {
    **dict.fromkeys(("C3D4", "C3D4H"), "tetra"),
    **dict.fromkeys(("C3D10", "C3D10H", "C3D10I", "C3D10M", "C3D10MH"), "tetra10"),
    **dict.fromkeys(("C3D8", "C3D8H", "C3D8I", "C3D8IH", "C3D8R", "C3D8RH"), "hexahedron"),
    **dict.fromkeys(("C3D20", "C3D20H", "C3D20R", "C3D20RH"), "hexahedron20"),
}
ALLOWED_ABAQUS = "C3D4, C3D10, C3D8, C3D20 (and their H, I, M, R variants)"


def read_abaqus_inp(path, unit_m=1e-3, key="housing.mesh_file"):
    """A mesh from an Abaqus input file: `*NODE` lines `id, x, y, z` and `*ELEMENT, TYPE=...`
    lines `id, n1, ..., nm` (continuation lines allowed) of one solid type of ABAQUS_TYPES;
    other keywords are skipped. Coordinates are multiplied by `unit_m` (m per file unit; 1e-3
    for mm).

    The file is read bounded (gearbox_mbs.input_files: a regular file of at most MAX_INP_BYTES;
    ConfigError naming `key` otherwise); a byte-order mark, CRLF line ends and blank lines are
    accepted. ValueError names the file and line of anything it cannot read, and the mesh is
    checked whole (`check_mesh`) before it is returned."""
    text = read_text(path, f"{key} = {str(path)!r}", MAX_INP_BYTES, f"an Abaqus .inp file of {ALLOWED_ABAQUS} elements")
    nodes, elements, section, pending = {}, [], None, []
    element_ids = set()
    cell_type, type_name, width = None, None, 9
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("**"):
            continue
        if line.startswith("*"):
            if pending:
                raise ValueError(
                    f"{path}:{number}: element {pending[0]} has {len(pending) - 1} nodes, {type_name} needs {width - 1}"
                )
            keyword = line.split(",")[0].strip().upper()
            options = {
                k.strip().upper(): v.strip().upper()
                for k, _, v in (part.partition("=") for part in line.split(",")[1:])
            }
            if keyword == "*NODE":
                section = "node"
            elif keyword == "*ELEMENT":
                given = options.get("TYPE")
                if given not in ABAQUS_TYPES:
                    raise ValueError(f"{path}:{number}: element type {given}: allowed {ALLOWED_ABAQUS}")
                if cell_type is not None and ABAQUS_TYPES[given] != cell_type:
                    raise ValueError(
                        f"{path}:{number}: element type {given} after {type_name}: allowed one element geometry per "
                        "mesh (mixed meshes are not read)"
                    )
                cell_type, type_name = ABAQUS_TYPES[given], given
                width = ELEMENTS[cell_type].nodes + 1
                section = "element"
            else:
                section = None
            continue
        if section is None:
            continue
        try:
            values = [float(v) for v in re.split(r"[,\s]+", line.rstrip(",")) if v]
        except ValueError:
            raise ValueError(f"{path}:{number}: not a list of numbers: {line[:40]!r}") from None
        if section == "node":
            if len(values) < 4:
                raise ValueError(f"{path}:{number}: a node needs id, x, y, z")
            node_id = _label(values[0], path, number, "node id")
            if not all(math.isfinite(v) for v in values[1:4]):
                raise ValueError(f"{path}:{number}: node {node_id} at {values[1:4]}: allowed finite coordinates")
            if node_id in nodes:
                raise ValueError(f"{path}:{number}: node {node_id} defined twice; allowed each node id once")
            nodes[node_id] = values[1:4]
        else:
            pending.extend(_label(v, path, number, "element id or node") for v in values)
            while len(pending) >= width:
                if pending[0] in element_ids:
                    raise ValueError(
                        f"{path}:{number}: element {pending[0]} defined twice; allowed each element id once"
                    )
                element_ids.add(pending[0])
                elements.append(pending[:width])
                pending = pending[width:]
    if pending:
        raise ValueError(f"{path}: the last element has {len(pending) - 1} nodes, {type_name} needs {width - 1}")
    if not nodes or not elements:
        raise ValueError(f"{path}: no *NODE or no *ELEMENT, TYPE=C3D8 (or other solid) data")
    ids = np.array(sorted(nodes))
    position = {node_id: i for i, node_id in enumerate(ids)}
    try:
        connectivity = np.array([[position[n] for n in e[1:]] for e in elements])
    except KeyError as missing:
        raise ValueError(f"{path}: an element uses node {missing.args[0]}, which no *NODE defines") from None
    mesh = HousingMesh(np.array([nodes[i] for i in ids]) * unit_m, connectivity, cell_type)
    check_mesh(mesh, path, node_ids=ids, element_ids=[e[0] for e in elements])
    return mesh


def _label(value, path, number, what):
    """A node or element label as int: a whole number in 1..MAX_ID, else ValueError."""
    if not (math.isfinite(value) and value == math.floor(value) and 1 <= value <= MAX_ID):
        shown = f"{value:g}" if math.isfinite(value) else str(value)
        raise ValueError(f"{path}:{number}: {what} {shown}: allowed whole numbers 1..{MAX_ID}")
    return int(value)


def jacobians(mesh: HousingMesh) -> np.ndarray:
    """Determinants of the Jacobian dx/dxi (m^3 per unit natural volume) of every element at its
    check points (housing.elements: the corners, the integration points and the centre; a C3D8's
    8 corners and centre), (e, p): all positive for a valid element in its node order."""
    element = ELEMENTS[mesh.cell_type]
    _, dn = element.shape_functions(element.check_points)
    return np.linalg.det(np.einsum("pak,eai->epik", dn, mesh.nodes[mesh.elements]))


def mean_jacobians(mesh: HousingMesh) -> np.ndarray:
    """The mean Jacobian (e,) of every element, its volume (m^3) over the reference element's."""
    element = ELEMENTS[mesh.cell_type]
    points, weights = element.mass_rule
    _, dn = element.shape_functions(points)
    det = np.linalg.det(np.einsum("pak,eai->epik", dn, mesh.nodes[mesh.elements]))
    return det @ weights / weights.sum()


def longest_edges_m(mesh: HousingMesh) -> np.ndarray:
    """The longest corner-to-corner edge (m) of every element, (e,)."""
    corners = mesh.nodes[mesh.elements]
    edges = ELEMENTS[mesh.cell_type].edges
    return np.max([np.linalg.norm(corners[:, a] - corners[:, b], axis=1) for a, b in edges], axis=0)


# A mid-edge node farther than this fraction of its edge's length from the edge's middle is out
# of place: nodes in another program's order, or an edge folded back (a curved CAD surface moves
# them by a few per cent; quarter-point crack-tip elements, not a housing's, by 25 %).
MAX_MID_NODE_OFFSET = 0.25

# How a valid element's nodes run, for the refusal of an inverted one.
_NODE_ORDER = {
    "tetra": "nodes 1-2-3 counter-clockwise seen from node 4",
    "hexahedron": "nodes 5-8 above 1-4",
}


def check_mesh(mesh: HousingMesh, path="mesh", node_ids=None, element_ids=None) -> None:
    """ValueError naming the first fault of `mesh` (read from `path`; `node_ids`, `element_ids`:
    the file's labels of its nodes and elements, for the message; default 1-based indices): a
    coordinate that is not finite, an element using a node twice, a node no element uses (its
    stiffness would be zero, the reduction singular), a quadratic element's mid-edge node
    farther than MAX_MID_NODE_OFFSET of its edge from the edge's middle, an element inverted (nodes in the mirror
    order: negative Jacobian everywhere) or degenerate (collapsed, folded or a sliver: a Jacobian
    at a check point at or below MIN_JACOBIAN_RATIO of the element's mean or of a regular
    element's of its longest edge)."""
    element = ELEMENTS[mesh.cell_type]
    name = element.abaqus
    node_ids = np.arange(1, len(mesh.nodes) + 1) if node_ids is None else np.asarray(node_ids)
    element_ids = np.arange(1, len(mesh.elements) + 1) if element_ids is None else np.asarray(element_ids)
    bad = np.nonzero(~np.all(np.isfinite(mesh.nodes), axis=1))[0]
    if bad.size:
        raise ValueError(f"{path}: node {node_ids[bad[0]]} has a coordinate that is not finite; allowed finite numbers")
    ordered = np.sort(mesh.elements, axis=1)
    repeated = np.nonzero(np.any(ordered[:, 1:] == ordered[:, :-1], axis=1))[0]
    if repeated.size:
        raise ValueError(
            f"{path}: element {element_ids[repeated[0]]} uses a node twice (a collapsed {name}); allowed "
            f"{element.nodes} distinct nodes"
        )
    unused = np.setdiff1d(np.arange(len(mesh.nodes)), mesh.elements.ravel())
    if unused.size:
        raise ValueError(
            f"{path}: node {node_ids[unused[0]]} belongs to no element ({unused.size} such nodes); "
            f"allowed only nodes of the {name} elements"
        )
    if element.nodes > element.corners:
        x = mesh.nodes[mesh.elements]
        edges = np.array(element.edges)
        middle = 0.5 * (x[:, edges[:, 0]] + x[:, edges[:, 1]])
        length = np.linalg.norm(x[:, edges[:, 0]] - x[:, edges[:, 1]], axis=2)
        offset = np.linalg.norm(x[:, element.corners :] - middle, axis=2) / np.maximum(length, 1e-300)
        off = np.nonzero(np.any(offset > MAX_MID_NODE_OFFSET, axis=1))[0]
        if off.size:
            k = int(np.argmax(offset[off[0]]))
            a, b = (int(c) + 1 for c in edges[k])
            raise ValueError(
                f"{path}: element {element_ids[off[0]]}'s node {element.corners + k + 1} lies "
                f"{offset[off[0], k]:.2g} of its edge from the middle of nodes {a}-{b} ({off.size} such elements); "
                f"allowed within {MAX_MID_NODE_OFFSET:g} ({name} node order)"
            )
    det = jacobians(mesh)
    inverted = np.nonzero(np.all(det < 0, axis=1))[0]
    if inverted.size:
        order = _NODE_ORDER["tetra" if element.corners == 4 else "hexahedron"]
        raise ValueError(
            f"{path}: element {element_ids[inverted[0]]} is inverted (negative volume: its nodes in the mirror "
            f"order, {inverted.size} such elements); allowed {name} node order, {order}"
        )
    scale = np.maximum(np.abs(mean_jacobians(mesh)), element.regular_jacobian * longest_edges_m(mesh) ** 3)
    degenerate = np.nonzero(np.min(det, axis=1) <= MIN_JACOBIAN_RATIO * np.maximum(scale, 1e-300))[0]
    if degenerate.size:
        shape = "convex hexes" if element.corners == 8 else "tetrahedra of non-zero volume"
        raise ValueError(
            f"{path}: element {element_ids[degenerate[0]]} is degenerate (flat, folded, twisted or a sliver: a "
            f"Jacobian at or below {MIN_JACOBIAN_RATIO:g} of its mean or of a regular element's of its longest edge, "
            f"{degenerate.size} such elements); allowed {shape}"
        )


def nodes_within(mesh: HousingMesh, centre_m, radius_m):
    """Indices of the nodes within `radius_m` (m) of the point `centre_m` (3,) m."""
    return np.nonzero(np.linalg.norm(mesh.nodes - np.asarray(centre_m), axis=1) <= radius_m)[0]


def nearest_node(mesh: HousingMesh, point_m):
    """(index, distance in m) of the node nearest `point_m` (3,) m."""
    d = np.linalg.norm(mesh.nodes - np.asarray(point_m), axis=1)
    i = int(np.argmin(d))
    return i, float(d[i])
