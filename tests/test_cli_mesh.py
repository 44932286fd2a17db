"""`gearbox-mbs mesh` end to end, as a user runs it (python -m gearbox_mbs, a fresh process)."""

import json

import pytest

from cli_runner import REPO, assert_one_line_error, run_cli
CONTRACT_KEYS = ("contact_ratio", "overlap_ratio", "base_pitch_m", "path_of_contact_m")
ISO_KEYS = ("c_prime_th", "c_prime", "c_gamma_alpha", "c_gamma_beta")
TVMS_KEYS = ("mean", "min", "max")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def run_mesh(*args, cwd=REPO):
    return run_cli("mesh", *args, cwd=cwd, timeout=120)


@pytest.mark.parametrize("stage", [1, 2])
def test_mesh_json_has_the_contracted_keys(stage):
    proc = run_mesh("--stage", stage, "--json")
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    for key in CONTRACT_KEYS:
        assert isinstance(report[key], float) and report[key] > 0
    for key in ISO_KEYS:
        assert 1.0 < report["iso6336"][key] < 100.0  # N/(mm um): steel gears are 10-25
    tv = report["tvms"]
    assert 0 < tv["min"] <= tv["mean"] <= tv["max"]
    assert 1e8 < tv["mean"] < 1e10  # N/m for these 40-50 mm wide stages
    # The preset's stage 1 is the worn one: the report carries the loaded worn stiffness.
    if stage == 1:
        assert report["loaded"]["wear"]["mean_n_m"] < report["loaded"]["unworn_mean_n_m"]
    else:
        assert report["loaded"]["wear"] is None


def test_mesh_text_output():
    proc = run_mesh("--stage", 1)
    assert proc.returncode == 0, proc.stderr
    assert "contact ratio eps_a" in proc.stdout and "c_gamma_alpha" in proc.stdout


def test_stage_out_of_range_is_one_line_exit_2():
    assert_one_line_error(run_mesh("--stage", 3), "--stage 3", "1..2")


def test_bad_toml_file_is_one_line_exit_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[material]\nyoungs_modulus_gpa = 206.0\n\n[[stage]]\nnormal_module_mm = 3.0\n"
                   "helix_angle_deg = 20.0\nface_width_mm = -50.0\n\n[stage.driver]\nteeth = 59\n"
                   "bore_diameter_mm = 60.0\n\n[stage.driven]\nteeth = 13\nprofile_shift = 0.35\n"
                   "bore_diameter_mm = 25.0\n")
    assert_one_line_error(run_mesh(bad, "--stage", 1), "face_width_mm", "allowed")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_tvms_csv_and_plot_write_exactly_those_files(tmp_path):
    proc = run_mesh("--stage", 1, "--tvms-csv", "tvms.csv", "--plot", "tvms.png", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tvms.csv", "tvms.png"]
    assert (tmp_path / "tvms.png").read_bytes()[:8] == PNG_MAGIC
    lines = (tmp_path / "tvms.csv").read_text().splitlines()
    header = lines.index("roll_position_m,mesh_stiffness_n_m")
    block1 = []
    for line in lines[header + 1:]:
        if not line or line.startswith("#"):
            break
        block1.append([float(v) for v in line.split(",")])
    assert len(block1) == 256  # one mesh period
    assert all(k > 1e8 for _, k in block1)
    # Stage 1 is the worn stage: a second block over one revolution of the 13-tooth gear.
    header2 = lines.index("roll_position_m,worn_gear_rotation_deg,loaded_stiffness_unworn_n_m,"
                          "loaded_stiffness_worn_n_m")
    block2 = [[float(v) for v in line.split(",")] for line in lines[header2 + 1:] if line]
    assert len(block2) == 13 * 64
    assert block2[-1][1] == pytest.approx(360.0 * (1 - 1 / (13 * 64)), rel=1e-6)
    assert sum(r[3] for r in block2) < sum(r[2] for r in block2)


def test_bad_output_directory_is_refused_and_nothing_written(tmp_path):
    proc = run_mesh("--stage", 1, "--plot", tmp_path / "x.png", "--tvms-csv", tmp_path / "missing" / "t.csv")
    assert_one_line_error(proc, "--tvms-csv", "does not exist")
    assert list(tmp_path.iterdir()) == []
