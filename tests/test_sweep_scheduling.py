"""How a sweep shares its cases out: worker count and order (docs/checks.md, parallel sweeps).

No timings are asserted: the cases are replaced by a stub that records what it was given.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from gearbox_mbs.config import load_config
from gearbox_mbs.jobs import sweep

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def cores(monkeypatch):
    """Pretend this process may run on `n` cores (its CPU affinity)."""

    def pretend(n):
        monkeypatch.setattr(os, "sched_getaffinity", lambda pid: set(range(n)), raising=False)

    return pretend


@pytest.fixture
def stub_cases(monkeypatch):
    """Replace the cases by a stub and record the pool size and the order of the cases."""
    seen = {"jobs": [], "order": []}

    def make_pool(executor, jobs):
        seen["jobs"].append(jobs)
        return None  # run in this process, in the order given

    def run_case(spec):
        seen["order"].append(spec["overrides"].get("wear.severity"))
        return {"case": spec["name"], "severity": None, "status": "failed", "error": "stub"}

    monkeypatch.setattr(sweep, "_make_pool", make_pool)
    monkeypatch.setattr(sweep, "run_case", run_case)
    return seen


@pytest.mark.parametrize(("n_cores", "n_cases", "expected"), [(6, 4, 4), (6, 10, 6), (1, 5, 1), (3, 0, 1)])
def test_default_jobs_is_the_available_cores_capped_by_the_cases(cores, n_cores, n_cases, expected):
    cores(n_cores)
    assert sweep.available_cores() == n_cores
    assert sweep.default_jobs(n_cases) == expected


def test_available_cores_falls_back_to_cpu_count_without_affinity(monkeypatch):
    monkeypatch.delattr(os, "sched_getaffinity", raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 3)
    assert sweep.available_cores() == 3
    monkeypatch.setattr(os, "cpu_count", lambda: None)  # "undeterminable", as documented
    assert sweep.available_cores() == 1


@pytest.mark.slow
@pytest.mark.parametrize(("n_cores", "jobs", "expected"), [(8, None, 3), (2, None, 2), (8, 5, 3), (8, 2, 2)])
def test_run_sweep_starts_no_more_workers_than_cases(cores, stub_cases, tmp_path, n_cores, jobs, expected):
    cores(n_cores)
    sweep.run_sweep(severities=[0.0, 0.1, 0.2], duration_s=0.05, jobs=jobs, out=tmp_path / "s", progress=False)
    assert stub_cases["jobs"] == [expected]


@pytest.mark.slow
def test_cases_are_run_longest_first(stub_cases, tmp_path):
    sweep.run_sweep(severities=[0.0, 0.2, 0.1, 0.05], duration_s=0.05, jobs=1, out=tmp_path / "s", progress=False)
    assert stub_cases["order"] == [0.2, 0.1, 0.05, 0.0]


def test_case_cost_ranks_longer_runs_and_smaller_steps_before_severity():
    def cost(**overrides):
        return sweep.case_cost(load_config(None, None, overrides))

    assert cost(**{"solver.duration_s": 2.0}) > cost(**{"solver.duration_s": 1.0, "wear.severity": 0.2})
    assert cost(**{"wear.severity": 0.2}) > cost(**{"wear.severity": 0.1})
    fine = cost(**{"solver.time_step_s": 5e-6, "solver.duration_s": 1.0})
    assert fine > cost(**{"solver.time_step_s": 1e-5, "solver.duration_s": 1.5})
    # rigid3d costs 1.7x lumped per simulated second (README, "Cost of each variant, one table"):
    # 1.2 s simulated with the settling rank above 1.8 s of lumped and below 2.2 s; flexible,
    # 5.2x, above rigid3d's 2.04 s and below 6.6 s.
    rigid = cost(**{"model.kind": "rigid3d", "solver.duration_s": 1.0})
    assert cost(**{"solver.duration_s": 1.6}) < rigid < cost(**{"solver.duration_s": 2.0})
    flexible = cost(**{"model.kind": "flexible", "solver.duration_s": 1.0})
    assert rigid < flexible < cost(**{"solver.duration_s": 6.4})


def test_longest_first_keeps_the_given_order_of_equal_costs():
    specs = [{"name": n, "cost": c} for n, c in [("a", (1.0, 0.0)), ("b", (2.0, 0.0)), ("c", (1.0, 0.0))]]
    assert [s["name"] for s in sweep.longest_first(specs)] == ["b", "a", "c"]


@pytest.mark.slow
def test_a_worker_runs_openblas_on_one_thread():
    # In a child process: the setting is process-wide and must not slow the other tests.
    code = """
import ctypes, numpy, scipy.linalg
from gearbox_mbs.jobs import sweep
maps = open('/proc/self/maps').read().split(chr(10))
libs = sorted({line.split()[-1] for line in maps if 'openblas' in line.rsplit('/', 1)[-1].lower()})
getters = []
for path in libs:
    lib = ctypes.CDLL(path)
    names = [n for n in sweep._OPENBLAS_SETTERS if hasattr(lib, n)]
    getters += [getattr(lib, names[0].replace('_set_', '_get_'))] if names else []
print(sweep.single_thread_blas(), len(getters), *[g() for g in getters])
"""
    if not Path("/proc/self/maps").exists():
        pytest.skip("no /proc/self/maps: single_thread_blas sets nothing here")
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    set_count, found, *threads = map(int, p.stdout.split())
    if found == 0:
        pytest.skip("numpy and scipy use no OpenBLAS here")
    assert set_count == found and threads == [1] * found
