"""Face-load distribution (docs/checks.md, "Face-load distribution"): the slices' separation
across the face from misalignment, crowning and end relief on the gapped slice tables, against
ISO 6336-1's K_Hbeta of a linear mismatch and the closed forms of a uniform spring bed; zero
micro-geometry leaves the tables as they were; the static mismatch's geometry."""

import copy
import math

import numpy as np
import pytest

from gearbox_mbs.config import ConfigError, load_preset_data, parse_config
from gearbox_mbs.models.face_alignment import mesh_mismatch_m
from gearbox_mbs.models.rigid3d_coordinates import GearFrame
from user_forces.face_load import (
    LeadModification,
    bed_loads_n,
    cycle_mean_bed_n_m,
    lead_separation_m,
    self_aligned_mismatch_m,
    slice_axial_positions_m,
)
from user_forces.iso6336 import face_load_factor
from user_forces.mesh_kinematics import MeshKinematics
from user_forces.mesh_stiffness import slice_stiffness_table
from user_forces.mesh_tables import FrictionSpec, OperatingPoint, build_mesh_table

# Enough slices that the contact edge and the slice-centre sampling cost about 1 % (80 slices
# of 0.625 mm on the preset's 50 mm face); friction off, the load share is the same without it.
SLICES = 80
TORQUE_NM = 300.0


@pytest.fixture(scope="module")
def stage1():
    config = parse_config(load_preset_data("wind_turbine_rig"))
    g = config.stages[0].geometry
    table = slice_stiffness_table(
        g, youngs_modulus_pa=config.material.youngs_modulus_pa, poisson_ratio=0.3, n_slices=SLICES
    )
    kw = {
        "n_slices": SLICES,
        "operating": OperatingPoint(TORQUE_NM, 21.0),
        "friction": FrictionSpec(model="none"),
        "youngs_modulus_pa": config.material.youngs_modulus_pa,
        "poisson_ratio": 0.3,
    }

    def build(lead_gap_m=None):
        return build_mesh_table(g, table, lead_gap_m=lead_gap_m, **kw)

    aligned = build()
    force = TORQUE_NM / g.gear1.base_radius_m
    c_gamma = aligned.info["contact_stiffness_n_m"] / g.face_width_m
    build.bed = cycle_mean_bed_n_m(g, table, SLICES)
    return g, build, aligned, force, c_gamma


@pytest.mark.parametrize("mismatch_um", [5.0, 24.0, -60.0])
def test_face_load_factor_against_iso6336(stage1, mismatch_um):
    """ISO 6336-1's K_Hbeta of a linear mismatch F_beta_y on uniform springs c_gamma: 1 + F c b /
    (2 F_m) up to 2, sqrt(2 F c b / F_m) beyond, with c_gamma the table's own mean stiffness per
    unit width. The slice centres span b (1 - 1/n) of the face, so the sampled mismatch is that
    share of F_beta_y; the helical contact lines vary the stiffness along the face within a mesh
    period, which the cycle mean smooths. Tolerance: 0.5 % with the whole face loaded (the
    cycle-mean bed is uniform there), 3 % beyond (the contact edge falls inside a slice: w/L
    = 0.625 mm / 19 mm at 60 um). The loaded length counts the farthest the contact reaches in
    the mesh period: the TE varies over it by ptp(TE), which moves the edge by ptp(TE) b / F_beta_y,
    plus a slice at each edge."""
    g, build, _, force, c_gamma = stage1
    f = mismatch_um * 1e-6
    table = build(lead_separation_m(g.face_width_m, SLICES, f))
    got = table.info["face_load"]["face_load_factor"]
    iso = face_load_factor(f * (1.0 - 1.0 / SLICES), c_gamma, g.face_width_m, force)
    tolerance = 0.005 if iso <= 2.0 else 0.03
    assert got == pytest.approx(iso, rel=tolerance)
    # The loaded length ISO's second branch implies, sqrt(2 F_m b / (c_gamma F_beta_y)), to a slice.
    loaded = table.info["face_load"]["loaded_face_fraction"] * g.face_width_m
    expected = min(g.face_width_m, math.sqrt(2.0 * force * g.face_width_m / (c_gamma * abs(f))))
    spread = np.ptp(table.static_te_m) * g.face_width_m / abs(f)
    assert abs(loaded - expected) <= spread + 2.0 * g.face_width_m / SLICES


@pytest.mark.parametrize("crowning_over_threshold", [0.5, 3.0])
def test_crowning_against_the_parabolic_gap(stage1, crowning_over_threshold):
    """A crowning C_beta on uniform springs c (per unit width) under F: gap C (2z/b)^2. The whole
    face carries load while F >= 2 c C b / 3, then K_Hbeta = 1 + c C b / (3 F); below it the
    contact reaches |z| <= a, a = (3 F b^2 / (16 c C))^(1/3), and K_Hbeta = 4 c C a^2 / b / F.
    Tolerance: the slice centres sample the parabola to (1 - 1/n)^2 of its height at the ends
    (2.5 % of C at 80 slices, 1 % of K here), the contact edge to a slice on each side."""
    g, build, _, force, c = stage1
    b = g.face_width_m
    crown = crowning_over_threshold * 3.0 * force / (2.0 * c * b)
    table = build(lead_separation_m(b, SLICES, driver=LeadModification(crowning_m=crown)))
    fl = table.info["face_load"]
    if crowning_over_threshold < 1.0:
        expected, length = 1.0 + c * crown * b / (3.0 * force), b
    else:
        a = (3.0 * force * b * b / (16.0 * c * crown)) ** (1.0 / 3.0)
        expected, length = 4.0 * c * crown * a * a / b / force, 2.0 * a
    assert fl["face_load_factor"] == pytest.approx(expected, rel=0.02)
    assert abs(fl["loaded_face_fraction"] * b - length) <= 2.0 * b / SLICES


def test_end_relief_drops_the_load_linearly(stage1):
    """An end relief C_I over L_I at the whole face's contact: the load per unit width falls by
    c C_I / L_I per metre into the relief (uniform springs), and not at all outside it.
    Tolerance: the cycle-mean load of the unrelieved middle is not flat but rippled along the face
    (the helical lines' stiffness and the TE vary together over the mesh period); that ripple
    over the relief length bounds the error of a fitted slope."""
    g, build, _, force, c = stage1
    b, relief, length = g.face_width_m, 2e-6, 10e-3
    mod = LeadModification(end_relief_m=relief, end_relief_length_m=length)
    q = build(lead_separation_m(b, SLICES, driven=mod)).info["face_load"]["load_per_width_n_m"]
    z = (np.arange(SLICES) + 0.5) * b / SLICES - 0.5 * b
    inside = z > 0.5 * b - length + b / SLICES
    slope = np.polyfit(z[inside], q[inside], 1)[0]
    middle = np.abs(z) < 0.5 * b - length - b / SLICES
    ripple = np.ptp(q[middle])
    assert ripple < 0.02 * q[middle].mean()
    assert abs(slope + c * relief / length) <= ripple / length


@pytest.mark.parametrize("offset_over_face", [1.0 / 12.0, 1.0 / 3.0])
def test_rigid_pinion_free_to_tilt_on_its_mesh_foundation(stage1, offset_over_face):
    """The pinion as a rigid body free to tilt on the mesh's Winkler foundation (the cycle-mean
    slice bed, c per unit width) under F at axial offset e: the face load is linear, F/b + 12 F e
    z / b^3, while |e| <= b/6; beyond, triangular over 3 (b/2 - e) with the peak 2 F / (3 (b/2 -
    e)) per unit width (the kern of a rectangular footing). Tolerance: 2e-3 with the whole face
    loaded (the bed is uniform to 0.1 %: the loads follow it, and the tilt that balances the
    moment once more), a slice width over the loaded length beyond (the contact edge falls
    inside a slice)."""
    g, build, _, force, _ = stage1
    b, w, bed = g.face_width_m, g.face_width_m / SLICES, build.bed
    e = offset_over_face * b
    z = slice_axial_positions_m(b, SLICES)
    f = self_aligned_mismatch_m(bed, np.zeros(SLICES), b, force, 0.0, 0.0, applied_moment_nm=force * e)
    q = bed_loads_n(bed, f * z / b, force) / w
    assert q.sum() * w == pytest.approx(force, rel=1e-12)
    if e <= b / 6.0:
        assert q == pytest.approx(force / b + 12.0 * force * e * z / b**3, rel=2e-3)
    else:
        length = 3.0 * (0.5 * b - e)
        assert q.max() == pytest.approx(2.0 * force / length, rel=w / length)
        assert np.count_nonzero(q) * w == pytest.approx(length, abs=w)


def test_self_alignment_on_a_tilt_spring(stage1):
    """A mismatch f0 found with the load at mid-face, on a tilt spring k_t (N m per m of
    mismatch), the whole face loaded: the load's moment -c f b^2 / 12 tilts the gears back to
    f = f0 k_t / (k_t + c b^2 / 12). Tolerance 1e-3 (bed uniform to 0.1 %)."""
    g, build, _, force, _ = stage1
    b, bed = g.face_width_m, build.bed
    c = bed.sum() / b
    k_t, f0 = 5e6, 3e-6
    f = self_aligned_mismatch_m(bed, np.zeros(SLICES), b, force, f0, k_t)
    assert f == pytest.approx(f0 * k_t / (k_t + c * b * b / 12.0), rel=1e-3)


def test_no_lead_separation_leaves_the_tables_bit_identical(stage1):
    """Zero micro-geometry and zero mismatch give no lead separation at all (so the config path
    builds the tables exactly as before), and an explicit zero separation the same rows."""
    g, build, aligned, _, _ = stage1
    zero = LeadModification(crowning_m=0.0, end_relief_m=0.0, end_relief_length_m=0.0)
    assert lead_separation_m(g.face_width_m, SLICES, 0.0, zero, zero) is None
    table = build(np.zeros(SLICES))
    assert table.rows == aligned.rows
    assert table.coefficients == aligned.coefficients
    assert np.array_equal(table.static_te_m, aligned.static_te_m)


def test_lead_separation_shapes():
    """Mismatch: linear, its sign opening the +z end; crowning: C (2z/b)^2; the least gap 0."""
    b, n = 0.05, 10
    z = (np.arange(n) + 0.5) * b / n - 0.5 * b
    gap = lead_separation_m(b, n, 10e-6)
    assert np.allclose(gap, 10e-6 * (z / b + 0.45), atol=1e-18)
    assert np.argmax(lead_separation_m(b, n, -10e-6)) == 0
    crowned = lead_separation_m(b, n, driven=LeadModification(crowning_m=4e-6))
    assert np.allclose(crowned, 4e-6 * ((2 * z / b) ** 2 - (1 / n) ** 2), atol=1e-18)


def test_mismatch_is_the_tilt_across_the_plane_of_action():
    """A gear tilted by phi about the normal p of the plane of action (in the transverse plane,
    perpendicular to the line of action n) moves its flank along n by phi z: the mismatch is
    phi b; tilted about n itself, its flank moves along the axis only, with no mismatch. Plain
    geometry (tolerance: rounding)."""
    n = (math.cos(0.35), math.sin(0.35))
    kin = MeshKinematics(0.03, 0.12, math.tan(0.2), n, (-n[1], n[0]), (1.0, 0.0))
    frame = GearFrame(1.0, (0.01, 0.02), 0.0, stationary=True)
    still = (np.zeros(6), frame)
    b, phi = 0.05, 1e-4
    for axis, expected in (((-n[1], n[0]), phi * b), (n, 0.0)):
        # q6 = [X (axial), Y (plant x), Z (plant y), spin, phi about plant x, phi about plant y]
        q6 = np.array([0.0, 0.0, 0.0, 0.0, phi * axis[0], phi * axis[1]])
        got = mesh_mismatch_m(kin, (q6, frame), still, b)
        assert abs(abs(got) - expected) < 1e-12 * b


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("lead_crowning_um", -1.0, r"stage\[0\]\.driver\.lead_crowning_um"),
        ("end_relief_um", 5.0, r"end_relief_um = 5 with end_relief_length_mm = 0"),
        ("end_relief_length_mm", 30.0, r"end_relief_length_mm = 30"),
    ],
)
def test_bad_micro_geometry_is_refused_in_one_line(key, value, message):
    data = copy.deepcopy(load_preset_data("wind_turbine_rig"))
    data["stage"][0]["driver"][key] = value
    if key == "end_relief_length_mm":
        data["stage"][0]["driver"]["end_relief_um"] = 5.0
    with pytest.raises(ConfigError, match=message) as e:
        parse_config(data)
    assert "\n" not in str(e.value)


def test_lumped_static_misalignment_needs_beam_shafts():
    """The lumped kind's static mismatch bends every shaft as a beam: a shaft without its beam
    geometry is refused, naming the key."""
    data = copy.deepcopy(load_preset_data("wind_turbine_rig"))
    data.setdefault("model", {})["mesh_misalignment"] = "static"
    parse_config(data)
    del data["shaft"][0]["diameter_mm"], data["shaft"][0]["length_mm"]
    with pytest.raises(ConfigError, match=r"shaft\[0\]\.diameter_mm and length_mm are missing"):
        parse_config(data)


@pytest.mark.slow
def test_static_misalignment_of_the_preset():
    """The preset's mismatches from the static deflection: the reduced shaft's within 1 % of the
    full beam's (the issue's bound on the reduced shaft's forced response; measured 0.14 % on
    stage 1, 0.7 % on stage 2), the rigid shafts' far smaller (only
    the bearings give), the couple compliances reciprocal, and the plant rebuilt with the
    self-aligned mismatch loads the face unevenly."""
    from gearbox_mbs.config import load_config
    from gearbox_mbs.models.face_alignment import aligned_plant, static_misalignment
    from gearbox_mbs.plant import gearbox_plant

    def misalignment(**overrides):
        return static_misalignment(gearbox_plant(load_config(overrides=overrides)))

    reduced = misalignment(**{"model.kind": "flexible"})
    beam = misalignment(**{"model.kind": "flexible", "model.shaft_model": "beam"})
    rigid = misalignment(**{"model.kind": "rigid3d"})
    for key in ("uniform_load_m", "mismatch_m"):
        assert reduced[key] == pytest.approx(beam[key], rel=0.01)
        assert np.all(np.abs(rigid[key]) < 0.1 * np.abs(reduced[key]))
    # Maxwell-Betti: the couple M_j works on f_j / b_j, so C_ij / b_i = C_ji / b_j. Exact (1e-9,
    # measured 1e-11) for the reduced shaft, whose node tilts are the housing frame's; the
    # variants that read a node's tilt in its spinning frame at the static spin angle are
    # reciprocal only to 2 % (measured: rigid3d 6e-4, the full beam 1.0 %).
    widths = np.array([0.05, 0.04])  # the preset's face widths (m)
    for found, tolerance in ((reduced, 1e-9), (beam, 0.02), (rigid, 0.02)):
        c = found["compliance_m_per_nm"] / widths[:, None]
        assert c[0, 1] == pytest.approx(c[1, 0], rel=tolerance)
        assert np.all(np.diag(c) > 0)
    # The lumped kind's: the flexible kind's with every shaft a beam, on the same static loads (the
    # two plants differ only in the beams' hub springs in torsion: measured 3e-6).
    lumped = misalignment(**{"model.kind": "lumped"})
    all_beams = misalignment(**{"model.kind": "flexible", "model.flexible_shafts": ["input", "intermediate", "output"]})
    assert lumped["mismatch_m"] == pytest.approx(all_beams["mismatch_m"], rel=1e-4)
    config = load_config(overrides={"model.kind": "flexible", "model.mesh_misalignment": "static"})
    plant = aligned_plant(gearbox_plant(config), lambda f: gearbox_plant(config, mesh_mismatches_m=f))
    sm = plant.meshes[0].stage_mesh
    assert sm.mismatch_m == pytest.approx(reduced["mismatch_m"][0], rel=1e-9)
    assert sm.misalignment["uniform_load_mismatch_m"] == pytest.approx(reduced["uniform_load_m"][0], rel=1e-12)
    assert sm.table.info["face_load"]["face_load_factor"] > 1.5


@pytest.mark.slow  # the whole mesh report, about 2 s
def test_mesh_report_gives_the_face_load():
    """`gearbox-mbs mesh --json` at an operating point: face_load with K_Hbeta, the load per slice
    and ISO's K_Hbeta of the same mismatch; with the whole face loaded they agree to the slice
    centres' share of the mismatch, 1 - 1/n (5 % at the preset's 20 slices, so 3 % on K_Hbeta)."""
    import json

    from gearbox_mbs.jobs.mesh import mesh_report

    data = load_preset_data("wind_turbine_rig")
    stage = copy.deepcopy(data["stage"][0]) | {"mesh_misalignment_um": 5.0}
    config = parse_config({"material": data["material"], "stage": [stage]})
    report = json.loads(json.dumps(mesh_report(config, 1, operating=OperatingPoint(TORQUE_NM, 21.0))))
    fl = report["face_load"]
    assert fl["mismatch_m"] == pytest.approx(5e-6)
    assert len(fl["load_per_width_n_m"]) == len(fl["slice_positions_m"]) == stage["slices"]
    assert fl["loaded_face_fraction"] == 1.0
    assert fl["face_load_factor"] == pytest.approx(fl["iso6336_face_load_factor"], rel=0.03)
    assert fl["face_load_factor"] < fl["iso6336_face_load_factor"]
    # The load per slice carries the stage's tangential load along the line of action.
    width = config.stages[0].geometry.face_width_m / stage["slices"]
    force = TORQUE_NM / config.stages[0].geometry.gear1.base_radius_m
    assert sum(fl["load_per_width_n_m"]) * width == pytest.approx(force, rel=1e-9)
