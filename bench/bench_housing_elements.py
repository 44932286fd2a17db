"""The default housing meshed with each element type: its lowest fixed-interface frequencies and
what building it (mesh, matrices, links, Craig-Bampton) takes.

Run from the repository root:

    PYTHONPATH=. python bench/bench_housing_elements.py [--elements C3D8I,C3D10,...] [--modes N]
        [--mesher grid|gmsh] [--bore-radius-mm R] [--mesh-file F]

The default preset as `rigid3d` with `[housing] enabled = true` (its 6 seats, every shaft in
both end walls) and `element` set to each of
`--elements` in turn (default C3D8I, C3D20, C3D10; C3D4 locks in the walls' bending and is for
comparison only), meshed by `--mesher` (gmsh: C3D10 or C3D4, with bores of `--bore-radius-mm`);
with `--mesh-file` that file instead, in mm. Prints per mesh the element type,
nodes and elements, the lowest N fixed-interface frequencies (Hz), their ratio to the first
mesh's, and the build time (one build each; on a shared machine compare the frequencies, not the
times).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gearbox_mbs.config import load_preset_data, parse_config  # noqa: E402
from gearbox_mbs.housing.config import housing_spec  # noqa: E402
from gearbox_mbs.housing.model import housing_mesh, reduced_housing  # noqa: E402
from gearbox_mbs.topology import SHAFT_NAMES  # noqa: E402


def _spec(housing):
    data = load_preset_data("wind_turbine_rig")
    data["model"] = {"kind": "rigid3d"}
    data["housing"] = {"enabled": True, **housing}
    config = parse_config(data)
    return housing_spec(config.housing, config.stages, SHAFT_NAMES)  # the shafts' seats in both walls, as rigid3d


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--elements", default="C3D8I,C3D20,C3D10")
    p.add_argument("--modes", type=int, default=5)
    p.add_argument("--mesher", default="grid", choices=("grid", "gmsh"))
    p.add_argument("--bore-radius-mm", type=float, default=0.0)
    p.add_argument("--mesh-file", default=None)
    args = p.parse_args(argv)
    box = {"mesher": args.mesher, "bore_radius_mm": args.bore_radius_mm}
    cases = (
        [{"mesh_file": args.mesh_file}] if args.mesh_file else [{"element": e, **box} for e in args.elements.split(",")]
    )
    first = None
    for housing in cases:
        spec = _spec(housing)
        start = time.perf_counter()
        mesh = housing_mesh(spec)
        reduced = reduced_housing(spec, mesh)
        seconds = time.perf_counter() - start
        hz = reduced.fixed_interface_hz[: args.modes]
        first = hz if first is None else first
        label = f"{housing['element']} {args.mesher}" if "element" in housing else Path(housing["mesh_file"]).name
        print(
            f"{label:10s} {mesh.cell_type:12s} {len(mesh.nodes):6d} nodes {len(mesh.elements):6d} elements, "
            f"{len(reduced.fixed_interface_hz)} modes below {spec.cutoff_hz:g} Hz, built in {seconds:.1f} s"
        )
        print("   fixed-interface Hz: " + ", ".join(f"{f:.1f}" for f in hz))
        print("   ratio to the first: " + ", ".join(f"{r:.4f}" for r in hz / first[: len(hz)]))


if __name__ == "__main__":
    main()
