"""The same seed evolves the same population in-process, on a process pool and on Dask.

Real executors only: a local process pool, a Dask ``LocalCluster`` with worker processes
on loopback, and ``dask scheduler`` / ``dask worker`` started as separate processes.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np
import pytest

from cambrain.core.executors import InlineExecutor, make_executor, parallelism
from cambrain.evolution.ga import Evolution, GAConfig
from cambrain.plugins.codi.tasks import AvoidObstacle

TASK = AvoidObstacle(steps=25, starts=2)
CONFIG = GAConfig(population=8, generations=2, seed=11, chunk=4, mutation_rate=0.05)


def evolve_with(executor):
    return Evolution(TASK, CONFIG).run(executor)


@pytest.fixture(scope="module")
def inline_result():
    with InlineExecutor() as ex:
        return evolve_with(ex)


def assert_same(a, b):
    assert np.array_equal(a.population, b.population)
    assert np.array_equal(a.fitness, b.fitness)


def test_inline_is_deterministic(inline_result):
    with make_executor() as ex:
        assert_same(evolve_with(ex), inline_result)
    assert inline_result.fitness.std() > 0  # the networks really differ


def test_process_pool_gives_the_same_population(inline_result):
    with make_executor(workers=2) as ex:
        assert_same(evolve_with(ex), inline_result)


def test_dask_local_cluster_gives_the_same_population(inline_result):
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, \
            make_executor(dask=cluster.scheduler_address) as ex:
        assert parallelism(ex) == 2  # a group of chunks per worker thread
        assert_same(evolve_with(ex), inline_result)


def test_dask_scheduler_and_worker_processes(inline_result, tmp_path):
    """``dask scheduler`` and ``dask worker`` as separate processes, as on a cluster;
    the CLI evolves against them."""
    # the scheduler takes a free port itself and reports it in the file: no port race
    info = tmp_path / "scheduler.json"
    sched = subprocess.Popen(["dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
                              "--no-dashboard", "--scheduler-file", str(info)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = subprocess.Popen(["dask", "worker", "--scheduler-file", str(info),
                               "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
                               "--host", "127.0.0.1"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        from distributed import Client

        deadline = time.monotonic() + 60
        address = None
        while address is None:
            assert sched.poll() is None, f"dask scheduler exited with {sched.returncode}"
            assert time.monotonic() < deadline, "the dask scheduler wrote no scheduler file"
            try:
                address = json.loads(info.read_text())["address"]
            except (OSError, ValueError, KeyError):  # not there yet, or half written
                time.sleep(0.2)
        assert address.startswith("tcp://127.0.0.1:"), address
        with Client(address, timeout="30s") as client:
            while not client.scheduler_info()["workers"]:
                assert time.monotonic() < deadline, "the dask worker did not connect"
                time.sleep(0.2)
        with make_executor(dask=address) as ex:
            assert_same(evolve_with(ex), inline_result)
        out = tmp_path / "m.json"
        cli = subprocess.run(
            [sys.executable, "-m", "cambrain.cli", "evolve", "avoid_obstacle",
             "--population", "8", "--generations", "2", "--seed", "11", "--chunk", "4",
             "--mutation", "0.05", "--param", "steps=25", "--param", "starts=2",
             "--dask", address, "--out", str(out), "--checkpoint", str(tmp_path / "c.npz"),
             "--json"], capture_output=True, text=True, timeout=180)
        assert cli.returncode == 0, cli.stderr
        summary = json.loads(cli.stdout)
        assert summary["best_fitness"] == pytest.approx(float(inline_result.fitness.max()))
        assert out.exists()
    finally:
        for p in (worker, sched):
            p.terminate()
        for p in (worker, sched):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


# --- failures: an interrupted pool stops at once, a lost cluster says so ---------------------
def _sleep(seconds):
    import time as t

    t.sleep(seconds)
    return seconds


def test_leaving_a_pool_by_an_exception_kills_its_busy_workers():
    """Ctrl-C or SIGTERM raise in the main process: the pool must not wait a minute for
    its running jobs, and no worker may outlive the block."""
    import psutil

    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt), make_executor(workers=2) as ex:
        futures = [ex.submit(_sleep, 60) for _ in range(2)]
        while not all(f.running() for f in futures):
            time.sleep(0.05)
        workers = [psutil.Process(p.pid) for p in ex._processes.values()]
        raise KeyboardInterrupt
    assert time.monotonic() - start < 30
    assert workers and not any(p.is_running() and p.status() != psutil.STATUS_ZOMBIE
                               for p in workers)


def test_a_dask_cluster_without_workers_fails_the_pending_work():
    """All workers gone (the cluster scaled to none): the waiting future fails with
    ClusterLost after ``lost_after`` seconds, instead of waiting for ever."""
    from distributed import LocalCluster

    from cambrain.core.executors import ClusterLost

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster, \
            make_executor(dask=cluster.scheduler_address, lost_after=1.0) as ex:
        assert ex.submit(_sleep, 0).result(timeout=30) == 0
        cluster.scale(0)
        start = time.monotonic()
        future = ex.submit(_sleep, 0)
        with pytest.raises(ClusterLost, match="no workers for 1 s"):
            future.result(timeout=30)
        assert time.monotonic() - start < 1.0 + 1.0 + 5.0 + 5.0
        with pytest.raises(ClusterLost):
            ex.submit(_sleep, 0)  # and it stays lost
