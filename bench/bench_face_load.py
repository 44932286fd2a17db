"""The preset's face-load distribution from the static deflection, with and without lead
crowning on the intermediate shaft's pinion (stage 1's driven gear).

    PYTHONPATH=. python bench/bench_face_load.py [--json]

For lumped (its shafts bent as reduced beams), rigid3d (shaft_model unused) and flexible
(reduced shaft, and the full beam) with `[model] mesh_misalignment = "static"`, and a crowning
C_beta of 0, 5, 10, 20 um on the pinion: per stage the mismatch with the load at mid-face f0,
the self-aligned mismatch f the tables carry, K_Hbeta (cycle mean), ISO 6336-1's K_Hbeta of f
alone, the loaded share of the face, and the secant mesh stiffness (mean N/TE) against the
aligned face's. Figures, not assertions (tests/test_face_load.py checks).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from gearbox_mbs.config import load_config  # noqa: E402
from gearbox_mbs.mesh_setup import face_load_summary  # noqa: E402
from gearbox_mbs.models.face_alignment import aligned_plant  # noqa: E402
from gearbox_mbs.plant import gearbox_plant  # noqa: E402

CASES = (("lumped", "reduced"), ("rigid3d", "reduced"), ("flexible", "reduced"), ("flexible", "beam"))
CROWNINGS_UM = (0.0, 5.0, 10.0, 20.0)


def case(kind, shaft_model, crowning_um):
    """Per stage figures (dict) of one kind and pinion crowning."""
    base = {"model.kind": kind, "model.shaft_model": shaft_model}
    aligned = gearbox_plant(load_config(overrides=base))
    config = load_config(
        overrides=base | {"model.mesh_misalignment": "static", "stage.0.driven.lead_crowning_um": crowning_um}
    )
    plant = aligned_plant(gearbox_plant(config), lambda f: gearbox_plant(config, mesh_mismatches_m=f))
    out = {}
    for stage, mesh, flat in zip(("stage1", "stage2"), plant.meshes, aligned.meshes):
        s = face_load_summary(mesh.stage_mesh)
        out[stage] = {
            "uniform_load_mismatch_um": s["misalignment"]["uniform_load_mismatch_m"] * 1e6,
            "mismatch_um": s["mismatch_m"] * 1e6,
            "face_load_factor": s["face_load_factor"],
            "iso6336_face_load_factor": s["iso6336_face_load_factor"],
            "loaded_face_fraction": s["loaded_face_fraction"],
            "loaded_stiffness_n_um": mesh.stage_mesh.table.mean_stiffness_n_m / 1e6,
            "aligned_loaded_stiffness_n_um": flat.stage_mesh.table.mean_stiffness_n_m / 1e6,
        }
    return out


def main():
    rows = []
    for kind, shaft_model in CASES:
        for crown in CROWNINGS_UM:
            rows.append(
                {"kind": kind, "shaft_model": shaft_model, "pinion_crowning_um": crown} | case(kind, shaft_model, crown)
            )
    if "--json" in sys.argv:
        print(json.dumps(rows, indent=1))
        return
    print("kind      shaft    C_beta  stage  f0 um   f um   K_Hbeta  ISO(f)  loaded  secant N/TE N/um (aligned)")
    for r in rows:
        for stage in ("stage1", "stage2"):
            s = r[stage]
            print(
                f"{r['kind']:9s} {r['shaft_model']:8s} {r['pinion_crowning_um']:5.1f}   {stage[-1]}    "
                f"{s['uniform_load_mismatch_um']:6.2f} {s['mismatch_um']:6.2f}  {s['face_load_factor']:6.3f}  "
                f"{s['iso6336_face_load_factor']:6.3f}  {100 * s['loaded_face_fraction']:4.0f} %  "
                f"{s['loaded_stiffness_n_um']:6.1f} ({s['aligned_loaded_stiffness_n_um']:.1f})"
            )


if __name__ == "__main__":
    main()
