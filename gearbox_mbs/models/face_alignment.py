"""Each mesh's misalignment across the face from the 3D kinds' static deflection
(`[model] mesh_misalignment = "static"`; docs/model.md, "Face-load distribution").

The static state of the rigid3d or flexible build without meshes under the static mesh loads
(the state a run starts from) tilts and bends the shafts. A gear's flank at axial offset z from
its face centre moves with its node's tilt as rigid3d_coordinates maps it, so the TE at the
face's two ends differs by the relative misalignment of the two gears in the plane of action:
f_beta = -(TE(+b/2) - TE(-b/2)), the separation at the +z end minus that at the -z end
(user_forces.face_load). The mesh tables are then rebuilt with that separation across the face.

The static loads act at the face centre (uniform load): the moment of a face load that the
mismatch shifts to one end is not fed back (ISO 6336-1 computes the deflection part of F_beta_x
the same way), and a slowly varying part is not followed: the tables hold the static mismatch.
"""

from __future__ import annotations

import numpy as np

from gearbox_mbs.models.rigid3d_coordinates import mesh_point_coordinates
from gearbox_mbs.plant import GearboxPlant


def mesh_mismatch_m(kinematics, driver_node, driven_node, face_width_m) -> float:
    """f_beta (m) of one mesh: `kinematics` its user_forces.mesh_kinematics.MeshKinematics,
    `driver_node`, `driven_node` each gear's (q6 (6,), GearFrame) at the static state,
    `face_width_m` b (m); both faces are taken to span the same axial interval."""
    te = []
    for end in (0.5, -0.5):
        points = []
        for q6, frame in (driver_node, driven_node):
            shifted = frame._replace(axial_offset_m=frame.axial_offset_m + end * face_width_m)
            points.append(mesh_point_coordinates(np.asarray(q6, dtype=float), np.zeros(6), shifted)[0])
        te.append(kinematics.transmission_error(np.concatenate(points)))
    return -float(te[0] - te[1])


def static_gear_nodes(plant: GearboxPlant) -> list:
    """Per gear (q6, GearFrame) at the static state of the plant's 3D kind (rigid3d on the
    ground or housing, flexible on the ground: its housed build's extra housing deflection
    is not included)."""
    from gearbox_mbs.models.kinds import housed

    kind = plant.config.model.kind
    if kind == "rigid3d":
        from gearbox_mbs.models.rigid3d_shafts import static_gear_nodes as nodes

        return nodes(plant, housed=housed(plant.config))
    if kind == "flexible":
        from gearbox_mbs.models.flexible import static_gear_nodes as nodes

        return nodes(plant)
    raise ValueError(f"model.kind = {kind!r}: no tilting gears, no static misalignment")


def static_mismatches_m(plant: GearboxPlant) -> tuple:
    """(f_beta per mesh) (m), stage order: mesh_mismatch_m at the plant's 3D static state."""
    nodes = static_gear_nodes(plant)
    return tuple(
        mesh_mismatch_m(
            mesh.kinematics, nodes[mesh.driver], nodes[mesh.driven], mesh.stage_mesh.stage.geometry.face_width_m
        )
        for mesh in plant.meshes
    )


def aligned_plant(plant: GearboxPlant, rebuild) -> GearboxPlant:
    """`plant` with its mesh tables carrying the static misalignment when the config asks for it
    (`[model] mesh_misalignment = "static"`), else `plant` itself. `rebuild(mismatches)` builds
    the plant again with those system mismatches (m, one per mesh; gearbox_plant's
    mesh_mismatches_m). The static state is that of the uniformly loaded face: the rebuilt plant's
    own static state follows from its new tables."""
    if plant.config.model.mesh_misalignment != "static":
        return plant
    return rebuild(static_mismatches_m(plant))
