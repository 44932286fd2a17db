"""Each mesh's misalignment across the face from the static deflection (`[model]
mesh_misalignment = "static"`; docs/model.md, "Face-load distribution"): the 3D kinds' own, the
lumped kind's from its shafts bent as beams on their bearings (the flexible kind's machinery).

The static state of the rigid3d or flexible build without meshes under the static mesh loads
(the state a run starts from) tilts and bends the shafts. A gear's flank at axial offset z from
its face centre moves with its node's tilt as rigid3d_coordinates maps it, so the TE at the
face's two ends differs by the relative misalignment of the two gears in the plane of action:
f_beta = -(TE(+b/2) - TE(-b/2)), the separation at the +z end minus that at the -z end
(user_forces.face_load).

Those static loads act at mid-face. The load the mismatch moves towards one end has a moment
about mid-face that tilts the gears back: the same static system under a couple of each mesh's
contact force gives the compliance C_ij (m of mismatch of mesh i per N m on mesh j), and the
mismatch the tables carry solves f_i = f0_i + sum_j C_ij M_j(f_j), M_j the moment of mesh j's
face load on its cycle-mean slice bed (user_forces.face_load.self_aligned_mismatch_m), by
fixed-point passes over the meshes. A slowly varying part is not followed: the tables hold the
static mismatch.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from gearbox_mbs.errors import ConfigError
from gearbox_mbs.models.rigid3d_coordinates import mesh_point_coordinates
from gearbox_mbs.plant import GearboxPlant
from gearbox_mbs.topology import SHAFT_NAMES
from user_forces.face_load import cycle_mean_bed_n_m, face_moment_nm, lead_separation_m, self_aligned_mismatch_m

#: What bends, per kind, in the summaries' words.
SOURCES = {"lumped": "every shaft a beam", "rigid3d": "rigid shafts on their bearings", "flexible": "flexible kind"}

#: Fixed-point passes over the meshes (the intermediate shaft couples them) and their tolerance (m).
ALIGNMENT_PASSES = 50
ALIGNMENT_TOLERANCE_M = 1e-12


def mesh_mismatch_m(kinematics, driver_node, driven_node, face_width_m) -> float:
    """f_beta (m) of one mesh: `kinematics` its user_forces.mesh_kinematics.MeshKinematics,
    `driver_node`, `driven_node` each gear's (q6 (6,), GearFrame), `face_width_m` b (m); both
    faces are taken to span the same axial interval."""
    te = []
    for end in (0.5, -0.5):
        points = []
        for q6, frame in (driver_node, driven_node):
            shifted = frame._replace(axial_offset_m=frame.axial_offset_m + end * face_width_m)
            points.append(mesh_point_coordinates(np.asarray(q6, dtype=float), np.zeros(6), shifted)[0])
        te.append(kinematics.transmission_error(np.concatenate(points)))
    return -float(te[0] - te[1])


def static_gear_states(plant: GearboxPlant) -> list:
    """The static gear states (static, then one per mesh with a unit couple:
    rigid3d_shafts.static_gear_states) of the plant's kind: rigid3d's on the ground or housing,
    flexible's on the ground (its housed build's extra housing deflection is not included); the
    lumped kind, whose gears do not tilt, takes those of the flexible kind with every shaft a
    beam (their [[shaft]] geometry, on their bearings: the shafts' bending under the same static
    mesh loads)."""
    from gearbox_mbs.models.kinds import housed

    kind = plant.config.model.kind
    if kind == "lumped":
        from gearbox_mbs.models.flexible import static_gear_states as states

        model = dataclasses.replace(plant.config.model, kind="flexible", flexible_shafts=tuple(SHAFT_NAMES))
        return states(dataclasses.replace(plant, config=dataclasses.replace(plant.config, model=model)))
    if kind == "rigid3d":
        from gearbox_mbs.models.rigid3d_shafts import static_gear_states as states

        return states(plant, housed=housed(plant.config))
    if kind == "flexible":
        from gearbox_mbs.models.flexible import static_gear_states as states

        return states(plant)
    raise ValueError(f"model.kind = {kind!r}: no static misalignment for it")


def _mismatches(plant: GearboxPlant, gears) -> np.ndarray:
    return np.array(
        [
            mesh_mismatch_m(
                mesh.kinematics, gears[mesh.driver], gears[mesh.driven], mesh.stage_mesh.stage.geometry.face_width_m
            )
            for mesh in plant.meshes
        ]
    )


def static_misalignment(plant: GearboxPlant) -> dict:
    """Per mesh (stage order) arrays: `uniform_load_m` f0 (m), the static mismatch with the loads
    at mid-face; `compliance_m_per_nm` C (n_meshes, n_meshes), the mismatch of mesh i per N m of
    face-load moment on mesh j; `mismatch_m` the self-aligned mismatch (module docstring), each
    stage's own mesh_misalignment_um added to f0 first."""
    states = static_gear_states(plant)
    f0 = _mismatches(plant, states[0])
    compliance = np.array([_mismatches(plant, s) - f0 for s in states[1:]]).T
    given = np.array([mesh.stage_mesh.stage.mesh_misalignment_m for mesh in plant.meshes])
    beds, gaps, forces = [], [], []
    for mesh in plant.meshes:
        sm = mesh.stage_mesh
        st, g = sm.stage, sm.stage.geometry
        beds.append(cycle_mean_bed_n_m(g, sm.stiffness, st.slices))
        lead = lead_separation_m(g.face_width_m, st.slices, 0.0, st.driver.lead, st.driven.lead)
        gaps.append(np.zeros(st.slices) if lead is None else lead)
        forces.append(sm.table.nominal_force_n)
    base = f0 + given
    f = base.copy()
    for _ in range(ALIGNMENT_PASSES):
        previous = f.copy()
        for i, mesh in enumerate(plant.meshes):
            b = mesh.stage_mesh.stage.geometry.face_width_m
            others = sum(
                compliance[i, j]
                * face_moment_nm(
                    beds[j], gaps[j], plant.meshes[j].stage_mesh.stage.geometry.face_width_m, forces[j], f[j]
                )
                for j in range(len(f))
                if j != i
            )
            f[i] = self_aligned_mismatch_m(beds[i], gaps[i], b, forces[i], base[i] + others, 1.0 / compliance[i, i])
        if np.max(np.abs(f - previous)) < ALIGNMENT_TOLERANCE_M:
            break
    else:
        # Contracting while the meshes' cross compliance times their bed's c b^2 / 12 stays below
        # 1 (0.15 on the preset); beyond, the self-aligned state is not this iteration's to find.
        raise ConfigError(
            "model.mesh_misalignment = 'static': the meshes' self-aligned mismatches do not settle on this gearbox "
            "(its shafts couple them too strongly); allowed 'none' here, with [[stage]] mesh_misalignment_um"
        )
    return {"uniform_load_m": f0, "compliance_m_per_nm": compliance, "mismatch_m": f}


def aligned_plant(plant: GearboxPlant, rebuild) -> GearboxPlant:
    """`plant` with its mesh tables carrying the static misalignment when the config asks for it
    (`[model] mesh_misalignment = "static"`), else `plant` itself. `rebuild(mismatches)` builds
    the plant again with those system mismatches (m, one per mesh, added to each stage's own:
    gearbox_plant's mesh_mismatches_m); each rebuilt StageMesh's `misalignment` records the
    figures of static_misalignment."""
    if plant.config.model.mesh_misalignment != "static":
        return plant
    found = static_misalignment(plant)
    given = np.array([mesh.stage_mesh.stage.mesh_misalignment_m for mesh in plant.meshes])
    out = rebuild(tuple(float(x) for x in found["mismatch_m"] - given))
    for i, mesh in enumerate(out.meshes):
        mesh.stage_mesh.misalignment = {
            "source": f"static deflection ({SOURCES[plant.config.model.kind]}), self-aligned",
            "uniform_load_mismatch_m": float(found["uniform_load_m"][i]),
            "compliance_m_per_nm": float(found["compliance_m_per_nm"][i, i]),
        }
    return out
