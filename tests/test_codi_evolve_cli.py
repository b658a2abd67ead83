"""``cambrain evolve`` end to end: JSON summary, module file, plot, and --resume after a kill."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from cambrain.evolution.checkpoint import load_checkpoint
from cambrain.plugins.codi import load_module

ARGS = ["avoid_obstacle", "--population", "8", "--generations", "6", "--seed", "4",
        "--chunk", "4", "--param", "steps=30", "--param", "starts=2"]


def evolve(*extra, cwd):
    return subprocess.run([sys.executable, "-m", "cambrain.cli", "evolve", *ARGS, *extra],
                          capture_output=True, text=True, cwd=cwd, timeout=300)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    cwd = tmp_path_factory.mktemp("full")
    out = evolve("--json", "--out", "full.json", "--plot", "curve.png", cwd=cwd)
    assert out.returncode == 0, out.stderr
    return cwd, json.loads(out.stdout)


def test_summary_module_and_plot(uninterrupted):
    cwd, summary = uninterrupted
    assert summary["seed"] == 4 and len(summary["best_per_generation"]) == 6
    assert summary["best_fitness"] == summary["best_per_generation"][-1]
    module = load_module(cwd / "full.json")
    assert module.made["task"] == "avoid_obstacle" and module.made["seed"] == 4
    assert module.made["command"].startswith("cambrain evolve avoid_obstacle")
    assert module.made["fitness"] == pytest.approx(summary["best_fitness"])
    assert (cwd / "curve.png").stat().st_size > 10_000


def test_resume_after_a_kill_reaches_the_same_result(uninterrupted, tmp_path):
    _, full = uninterrupted
    ckpt = tmp_path / "run.ckpt.npz"
    proc = subprocess.Popen([sys.executable, "-m", "cambrain.cli", "evolve", *ARGS,
                             "--checkpoint", str(ckpt), "--out", "part.json"], cwd=tmp_path,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if ckpt.exists() and load_checkpoint(ckpt)[1]["generation"] >= 2:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    generation = load_checkpoint(ckpt)[1]["generation"]
    assert 2 <= generation <= 6
    out = evolve("--resume", str(ckpt), "--out", "resumed.json", "--json", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    resumed = json.loads(out.stdout)
    assert resumed["best_per_generation"] == full["best_per_generation"]
    assert resumed["mean_per_generation"] == full["mean_per_generation"]
    a = load_module(tmp_path / "resumed.json").chromosome.segments()
    b = load_module(uninterrupted[0] / "full.json").chromosome.segments()
    assert np.array_equal(a, b)


def test_bad_task_and_params_exit_2(tmp_path):
    out = subprocess.run([sys.executable, "-m", "cambrain.cli", "evolve", "juggling"],
                         capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 2 and "unknown task kind 'juggling'" in out.stderr
    assert "avoid_obstacle" in out.stderr and "Traceback" not in out.stderr
    out = evolve("--param", "space=[2, 2]", cwd=tmp_path)
    assert out.returncode == 2 and "--param space[0]: 2 is out of range: expected value >= 4" \
        in out.stderr
    out = evolve("--param", "colour=red", cwd=tmp_path)
    assert out.returncode == 2 and "unknown parameter 'colour'" in out.stderr
    out = evolve("--resume", "nope.npz", cwd=tmp_path)
    assert out.returncode == 2 and "no checkpoint" in out.stderr
    out = evolve("--workers", "0", cwd=tmp_path)
    assert out.returncode == 2 and "--workers must be >= 1" in out.stderr


def test_resume_needs_only_the_checkpoint(uninterrupted, tmp_path):
    """The checkpoint holds the GA settings and task parameters; contradicting flags fail."""
    cwd, full = uninterrupted
    ckpt = cwd / "runs" / "avoid_obstacle-seed4.ckpt.npz"
    out = subprocess.run([sys.executable, "-m", "cambrain.cli", "evolve", "avoid_obstacle",
                          "--resume", str(ckpt), "--out", str(tmp_path / "m.json"), "--json"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["best_per_generation"] == full["best_per_generation"]
    made = load_module(tmp_path / "m.json").made
    assert made["command"] == "cambrain evolve " + " ".join(ARGS) + \
        " --json --out full.json --plot curve.png"
    out = subprocess.run([sys.executable, "-m", "cambrain.cli", "evolve", "avoid_obstacle",
                          "--resume", str(ckpt), "--population", "10"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "made with population = 8, not 10" in out.stderr



def test_resume_refuses_a_checkpoint_from_another_training_arena(uninterrupted, monkeypatch):
    """The checkpoint carries a fingerprint of the arena: editing the training room (or the
    scenario file) makes an old checkpoint a different task."""
    import attrs

    from cambrain.evolution.ga import Evolution
    from cambrain.plugins.codi import tasks

    cwd, _ = uninterrupted
    ckpt = cwd / "runs" / "avoid_obstacle-seed4.ckpt.npz"
    task = tasks.AvoidObstacle(steps=30, starts=2)
    Evolution.resume(task, ckpt)  # the same room: fine
    monkeypatch.setattr(tasks, "TRAINING_ARENA",
                        attrs.evolve(tasks.TRAINING_ARENA, obstacles=()))
    with pytest.raises(ValueError, match=r"task parameters arena_sha = '\w+' \(given: '\w+'\)$"):
        Evolution.resume(task, ckpt)


def test_a_second_run_does_not_overwrite_the_first(uninterrupted):
    """The same command again: refused, naming --resume and --force; nothing is touched."""
    cwd, _ = uninterrupted
    files = [cwd / "runs" / "avoid_obstacle-seed4.ckpt.npz", cwd / "full.json"]
    before = [f.read_bytes() for f in files]
    out = evolve("--out", "full.json", "--json", cwd=cwd)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert "avoid_obstacle-seed4.ckpt.npz exists" in out.stderr, out.stderr
    assert "--resume" in out.stderr and "--force" in out.stderr
    assert [f.read_bytes() for f in files] == before
