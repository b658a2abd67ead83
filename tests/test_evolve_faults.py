"""Faults during ``cambrain evolve``, for real: kill -9, SIGTERM, Ctrl-C, lost Dask workers and
a lost Dask scheduler. Every run is tiny; each test checks what is left behind (processes,
the checkpoint) and that the run can be resumed to the uninterrupted result."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import psutil
import pytest

from cambrain.evolution.checkpoint import CheckpointError, load_checkpoint

from .conftest import ARENAS
from .net import unavailable
from .system import default_signals

#: About half a second a generation: a signal sent after generation 1 finds the run busy.
SHORT = ["avoid_obstacle", "--population", "8", "--generations", "8", "--seed", "2",
         "--chunk", "4", "--param", "steps=150", "--param", "starts=1"]


def long_run(generations: int = 500) -> list[str]:
    """SHORT, but long enough to be still running whenever a test strikes."""
    return [*SHORT[:4], str(generations), *SHORT[5:]]


def cli(*args: str, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cambrain.cli", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout)


def start(*args: str, cwd: Path) -> subprocess.Popen:
    """The CLI in a session of its own (so a test can clean up the whole group)."""
    return subprocess.Popen([sys.executable, "-m", "cambrain.cli", *args], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=default_signals)


@contextlib.contextmanager
def cleanup(*procs: subprocess.Popen) -> Iterator[None]:
    try:
        yield
    finally:
        for proc in procs:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGKILL)
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.communicate(timeout=20)


def generation(ckpt: Path) -> int:
    try:
        return load_checkpoint(ckpt)[1]["generation"]
    except CheckpointError:  # not written yet
        return -1


def wait_for(what: str, ready, proc: subprocess.Popen, seconds: float = 120) -> None:
    deadline = time.monotonic() + seconds
    while not ready():
        if proc.poll() is not None:
            pytest.fail(f"exited {proc.returncode} before {what}: {proc.stderr.read()}")
        assert time.monotonic() < deadline, f"gave up waiting for {what}"
        time.sleep(0.05)


def pool_workers(pid: int) -> list[psutil.Process]:
    """The pool's workers: children of the forkserver, which is a child of ``pid``."""
    try:
        children = psutil.Process(pid).children()
    except psutil.NoSuchProcess:
        return []
    servers = [c for c in children if "forkserver" in " ".join(_cmdline(c))]
    return [w for s in servers for w in _children(s)]


def _cmdline(p: psutil.Process) -> list[str]:
    with contextlib.suppress(psutil.Error):
        return p.cmdline()
    return []


def _children(p: psutil.Process) -> list[psutil.Process]:
    with contextlib.suppress(psutil.Error):
        return p.children()
    return []


def alive(processes: list[psutil.Process]) -> list[psutil.Process]:
    out = []
    for p in processes:
        with contextlib.suppress(psutil.NoSuchProcess):
            if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                out.append(p)
    return out


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory) -> dict:
    cwd = tmp_path_factory.mktemp("full")
    out = cli("evolve", *SHORT, "--json", cwd=cwd)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


# --- workers die with their parent ----------------------------------------------------------
@pytest.mark.parametrize("command", ["evolve", "sweep"])
def test_kill_9_leaves_no_worker_behind(command, tmp_path):
    args = (["evolve", *long_run(), "--workers", "2"] if command == "evolve" else
            ["sweep", str(ARENAS / "simple.toml"), "--seeds", "0:8", "--steps", "200000",
             "--workers", "2", "--out", "r.csv"])
    proc = start(*args, cwd=tmp_path)
    with cleanup(proc):
        wait_for("two pool workers", lambda: len(pool_workers(proc.pid)) >= 2, proc)
        time.sleep(0.5)  # the workers are busy now
        everyone = psutil.Process(proc.pid).children(recursive=True)
        assert len(everyone) >= 3  # forkserver and two workers at least
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        deadline = time.monotonic() + 5
        while alive(everyone) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = alive(everyone)
        assert not left, f"left behind: {[(p.pid, _cmdline(p)) for p in left]}"


# --- SIGTERM and Ctrl-C keep a resumable checkpoint -----------------------------------------
@pytest.mark.parametrize(("sig", "code"), [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_keeps_the_last_generation_and_says_how_to_resume(sig, code, uninterrupted,
                                                                   tmp_path):
    ckpt = tmp_path / "run.ckpt.npz"
    proc = start("evolve", *SHORT, "--checkpoint", str(ckpt), cwd=tmp_path)
    with cleanup(proc):
        wait_for("generation 1", lambda: generation(ckpt) >= 1, proc)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    assert proc.returncode == code, err
    assert "Traceback" not in err and len(err.strip().splitlines()) <= 3, err
    assert f"--resume {ckpt}" in err and "keeps generation" in err, err
    out = cli("evolve", "avoid_obstacle", "--resume", str(ckpt), "--json", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    resumed = json.loads(out.stdout)
    assert resumed["best_per_generation"] == uninterrupted["best_per_generation"]
    assert resumed["mean_per_generation"] == uninterrupted["mean_per_generation"]


def test_sigterm_with_workers_stops_them_too(tmp_path):
    ckpt = tmp_path / "run.ckpt.npz"
    proc = start("evolve", *long_run(), "--workers", "2", "--checkpoint", str(ckpt),
                 cwd=tmp_path)
    with cleanup(proc):
        wait_for("generation 1", lambda: generation(ckpt) >= 1, proc)
        workers = pool_workers(proc.pid)
        assert workers
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    assert proc.returncode == 143, err
    assert "Traceback" not in err and f"--resume {ckpt}" in err, err
    assert not alive(workers)
    assert generation(ckpt) >= 1


# --- Dask: a run that loses its workers or its scheduler says so, and can resume -----------
@contextlib.contextmanager
def dask_cluster(tmp_path: Path) -> Iterator[tuple[str, subprocess.Popen, subprocess.Popen]]:
    """``dask scheduler`` (which picks its own port) and one ``dask worker`` process, each
    in a session of its own so that it can be killed with all its children."""
    info = tmp_path / "scheduler.json"
    sched = subprocess.Popen(["dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
                              "--no-dashboard", "--scheduler-file", str(info)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             start_new_session=True)
    worker = subprocess.Popen(["dask", "worker", "--scheduler-file", str(info),
                               "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
                               "--host", "127.0.0.1"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)
    try:
        from distributed import Client

        deadline = time.monotonic() + 60
        address = None
        while address is None:
            if sched.poll() is not None:
                unavailable(f"dask scheduler exited with {sched.returncode}")
            assert time.monotonic() < deadline, "the dask scheduler wrote no scheduler file"
            with contextlib.suppress(OSError, ValueError, KeyError):
                address = json.loads(info.read_text())["address"]
            time.sleep(0.2)
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(1, timeout=60)
        yield address, sched, worker
    finally:
        for p in (worker, sched):
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=20)


@pytest.mark.parametrize("lose", ["workers", "scheduler"])
def test_a_dask_run_that_loses_its_cluster_says_so_and_can_resume(lose, uninterrupted,
                                                                  tmp_path):
    ckpt = tmp_path / "run.ckpt.npz"
    bound = 3.0
    with dask_cluster(tmp_path) as (address, sched, worker):
        proc = start("evolve", *SHORT, "--dask", address, "--dask-timeout", str(bound),
                     "--checkpoint", str(ckpt), cwd=tmp_path)
        with cleanup(proc):
            wait_for("generation 1", lambda: generation(ckpt) >= 1, proc)
            os.killpg((worker if lose == "workers" else sched).pid, signal.SIGKILL)
            struck = time.monotonic()
            _, err = proc.communicate(timeout=60)
            took = time.monotonic() - struck
    assert proc.returncode == 2, err
    assert "Traceback" not in err and len(err.strip().splitlines()) <= 3, err
    what = "no workers for 3 s" if lose == "workers" else "scheduler"
    assert f"--dask {address}" in err and what in err, err
    assert f"--resume {ckpt}" in err, err
    # the bound: lost_after + one poll + one question to the scheduler (+ exit)
    assert took < bound + 1 + 5 + 10, took
    out = cli("evolve", "avoid_obstacle", "--resume", str(ckpt), "--json", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["best_per_generation"] == uninterrupted["best_per_generation"]


def test_a_scheduler_that_is_not_there_leaves_nothing_in_the_way(tmp_path):
    """A run that cannot start writes no checkpoint, so the retry is not refused."""
    out = cli("evolve", *SHORT, "--dask", "tcp://127.0.0.1:9", "--dask-timeout", "1",
              cwd=tmp_path, timeout=60)
    assert out.returncode == 2 and "cannot reach the scheduler" in out.stderr, out.stderr
    assert not list(tmp_path.rglob("*.npz"))
