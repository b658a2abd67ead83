"""Compiled kernels work where numba cannot write a cache (a read-only installation)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import cambrain

SCRIPT = """
import numpy as np
from cambrain.core.arena import Arena, Box, Lamp
from cambrain.plugins.codi import IOMapping, grow, kernels, random_chromosomes
from cambrain.plugins.codi.compiled import CompiledNetwork
from cambrain.plugins.codi.gather import GatherNetwork
from cambrain.plugins.khepera.sensing import NumpySensing, Sensing
from cambrain.plugins.khepera.world import WorldArrays
from cambrain.plugins.masm import MaesNetwork
rng = np.random.default_rng(3)
grown = grow(random_chromosomes(rng, 2, (12, 12), 0.1), IOMapping.default((12, 12)))
spikes = rng.random((16, 2, 8)) < 0.4
a, b = CompiledNetwork(grown).step(16, spikes), GatherNetwork(grown).step(16, spikes)
assert (a == b).all()
world = WorldArrays.from_arena(Arena(500.0, 500.0, (Box(100.0, 100.0, 50.0, 50.0),),
                                     (Lamp(300.0, 300.0, 200.0),)))
poses = np.array([[90.0, 120.0, 0.1], [250.0, 250.0, 2.0]])
assert np.array_equal(Sensing(world).ir_raw(poses), NumpySensing(world).ir_raw(poses))
assert np.array_equal(Sensing(world).light_raw(poses)[0], NumpySensing(world).light_raw(poses)[0])
lists = {f"m{i}": ([f"p{i}"], [f"p{i + 1}"], [f"p{i + 2}"]) for i in range(200)}
names = [f"p{i}" for i in range(203)]
cycles = [MaesNetwork.from_lists(lists, names=names, compiled=c).cycle(
    dict.fromkeys(names[::3], True), {"p202": 1.0}) for c in (True, False)]
assert np.array_equal(cycles[0].activations.array, cycles[1].activations.array)
print("cached" if kernels.signal_steps._cache.__class__.__name__ != "NullCache" else "memory")
"""


def run(env: dict[str, str], cwd: Path) -> str:
    done = subprocess.run([sys.executable, "-W", "error::UserWarning", "-c", SCRIPT],
                          env=env, cwd=cwd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout.strip()


def test_kernels_reload_from_the_disk_cache(tmp_path: Path):
    """Compiled in one process, loaded from the cache in the next (a self-recursive kernel,
    for one, compiles and runs but crashes when reloaded)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "cache")
    assert run(env, tmp_path) == "cached"
    assert any((tmp_path / "cache").rglob("*.nbi"))
    assert run(env, tmp_path) == "cached"


def test_kernels_compile_in_memory_when_no_cache_can_be_written(tmp_path: Path):
    """Every place numba could cache in is blocked, the way a read-only install (or a
    root-owned site-packages, for a user) blocks it: a file where each directory would go.
    (Root may write anywhere, so permissions alone could not test this.)"""
    tree = tmp_path / "site"
    shutil.copytree(Path(cambrain.__file__).parent, tree / "cambrain",
                    ignore=shutil.ignore_patterns("__pycache__"))
    for package in (tree / "cambrain").rglob("__init__.py"):
        (package.parent / "__pycache__").write_text("not a directory")
    blocked = tmp_path / "blocked"
    blocked.write_text("not a directory")
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(PYTHONPATH=str(tree), HOME=str(blocked), XDG_CACHE_HOME=str(blocked),
               PYTHONDONTWRITEBYTECODE="1")
    assert run(env, tmp_path) == "memory"
