"""``cambrain.sweep``, the Python API under ``cambrain sweep``: the grid, the executors
(a real Dask ``LocalCluster`` on loopback), CSV and Parquet results, and resuming a sweep
killed outright (``SIGKILL`` of a real ``cambrain sweep`` process)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from cambrain.core import CambrainError
from cambrain.sweep import (
    NOT_RUN,
    GridValue,
    Sweep,
    read_results,
    run_sweep,
    summarise,
    write_results,
)

from .conftest import ARENAS, ROOT

PROGRAMMED = ARENAS / "simple-programmed.toml"
#: 2 configurations x 4 seeds
SMALL = Sweep.of(PROGRAMMED, range(4), {"arbiter.kind": ["priority", "random"]}, steps=60)


def test_the_grid_expands_combination_major_then_seed():
    sweep = Sweep.of(PROGRAMMED, range(2), {"arbiter.kind": ["priority", "random"],
                                           "backend.max_speed": [60, 70.5]}, steps=5)
    assert sweep.keys == ("arbiter.kind", "backend.max_speed") and sweep.count() == 8
    jobs = sweep.jobs()
    assert [(tuple(j.params.values()), j.seed) for j in jobs[:3]] == [
        (("priority", "60"), 0), (("priority", "60"), 1), (("priority", "70.5"), 0)]
    assert {j.scenario.max_steps for j in jobs} == {5}
    assert GridValue.of("masm") == GridValue("masm", '"masm"')
    assert GridValue.of([800, 800]) == GridValue("[800, 800]", "[800, 800]")


def test_bad_input_fails_before_any_run(tmp_path):
    with pytest.raises(CambrainError, match=r"scenario\.dt"):
        run_sweep(Sweep.of(PROGRAMMED, range(2), {"scenario.dt": [-1]}), out=tmp_path / "r.csv")
    assert not (tmp_path / "r.csv").exists()
    with pytest.raises(CambrainError, match=r"--steps sets scenario\.max_steps"):
        Sweep.of(PROGRAMMED, range(2), {"scenario.max_steps": [5]}, steps=5).check()
    with pytest.raises(CambrainError, match=r"\.csv or \.parquet"):
        run_sweep(SMALL, out=tmp_path / "r.txt")


@pytest.fixture(scope="module")
def inline():
    return run_sweep(SMALL)


def test_in_process_rows_and_summary(inline):
    assert [(r["arbiter.kind"], r["seed"]) for r in inline.rows] == [
        (k, s) for k in ("priority", "random") for s in range(4)]
    assert inline.stopped is None and not inline.failed
    summary = inline.summary()
    assert [(s["arbiter.kind"], s["runs"]) for s in summary] == [("priority", 4), ("random", 4)]
    assert summary == summarise(inline.rows, ("arbiter.kind",))


def test_a_dask_local_cluster_gives_the_same_rows(inline):
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        on_dask = run_sweep(SMALL, dask=cluster.scheduler_address)
    assert on_dask.rows == inline.rows


def test_a_local_pool_gives_the_same_rows(inline):
    on_pool = run_sweep(SMALL, workers=2)
    assert on_pool.rows == inline.rows
    # the runs' CPU time is counted where they ran: the pool's workers are the
    # forkserver's children, which getrusage(RUSAGE_CHILDREN) here never sees
    assert inline.cpu_seconds > 0 and on_pool.cpu_seconds > 0.3 * inline.cpu_seconds


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_results_files_read_back_as_the_rows(inline, tmp_path, suffix):
    path = tmp_path / f"r{suffix}"
    result = run_sweep(SMALL, out=path)
    back = read_results(path, SMALL.keys)
    columns = list(back[0])
    assert columns[:3] == ["arbiter.kind", "seed", "scenario"]
    assert [c for c in columns if c.startswith("selected:")] == [
        f"selected:{b}" for b in inline.sweep.jobs()[0].scenario.behaviors]
    assert back == [{c: r.get(c) for c in columns} for r in result.rows]
    assert isinstance(back[0]["alive"], bool) and isinstance(back[0]["steps"], int)
    magic = path.read_bytes()[:4]
    assert (magic == b"PAR1") == (suffix == ".parquet")


def test_an_unfinished_row_has_only_the_values_and_the_seed(tmp_path):
    rows = [{"k": "a", "seed": 0, "scenario": "s", "steps": 3, "alive": True,
             "stop_reason": "max_steps", "battery_min": None, "distance": 1.5},
            {"k": "b", "seed": 0, "stop_reason": NOT_RUN}]
    for suffix in (".csv", ".parquet"):
        write_results(tmp_path / f"r{suffix}", rows, ("k",))
        back = read_results(tmp_path / f"r{suffix}", ("k",))
        assert back[1] == {"k": "b", "seed": 0, "scenario": None, "steps": None, "alive": None,
                           "stop_reason": NOT_RUN, "distance": None, "battery_min": None}
        assert back[0]["distance"] == 1.5 and back[0]["battery_min"] is None


def test_resume_refuses_the_file_of_another_sweep(tmp_path):
    path = tmp_path / "r.csv"
    run_sweep(SMALL, out=path)
    other = Sweep.of(PROGRAMMED, range(4), {"arbiter.kind": ["priority", "vote"]}, steps=60)
    with pytest.raises(CambrainError, match=r"row 6 \(seed 0, arbiter.kind=random\) is not a "
                                            "run of this sweep"):
        run_sweep(other, out=path, resume=True)
    longer = Sweep.of(PROGRAMMED, range(4), {"arbiter.kind": ["priority", "random"]}, steps=70)
    with pytest.raises(CambrainError, match="another scenario or --steps"):
        run_sweep(longer, out=path, resume=True)


def test_resume_of_a_finished_sweep_runs_nothing(tmp_path):
    path = tmp_path / "r.parquet"
    first = run_sweep(SMALL, out=path)
    before = path.read_bytes()
    again = run_sweep(SMALL, out=path, resume=True)
    assert again.resumed == 8 and again.rows == read_results(path, SMALL.keys)
    assert path.read_bytes() == before and len(first.rows) == 8


#: long enough that the results file is rewritten several times before it ends
KILLED = ("--seeds", "0:6", "--steps", "2500", "--set", "arbiter.kind=priority,random")


def _sweep_process(out, *extra):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen([sys.executable, "-m", "cambrain.cli", "sweep", str(PROGRAMMED),
                             *KILLED, "--out", str(out), *extra], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _finished(path):
    try:
        return [r for r in read_results(path, ("arbiter.kind",))
                if r["stop_reason"] != NOT_RUN]
    except (CambrainError, KeyError):
        return []


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_a_sweep_killed_midway_and_resumed_writes_the_uninterrupted_file(tmp_path, suffix):
    reference = tmp_path / f"whole{suffix}"
    run_sweep(Sweep.of(PROGRAMMED, range(6), {"arbiter.kind": ["priority", "random"]},
                       steps=2500), out=reference)
    out = tmp_path / f"killed{suffix}"
    proc = _sweep_process(out)
    deadline = time.monotonic() + 300
    while proc.poll() is None and len(_finished(out)) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=60)
    kept = len(_finished(out))
    assert proc.returncode == -signal.SIGKILL and 2 <= kept < 12, (proc.returncode, kept)
    again = _sweep_process(out, "--resume", "--json")
    stdout, stderr = again.communicate(timeout=600)
    assert again.returncode == 0, stderr
    assert json.loads(stdout)["resumed"] == kept
    assert out.read_bytes() == reference.read_bytes()
