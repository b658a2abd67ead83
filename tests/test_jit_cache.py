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
from cambrain.plugins.codi import IOMapping, grow, random_chromosomes
from cambrain.plugins.codi.compiled import CompiledNetwork
from cambrain.plugins.codi.gather import GatherNetwork
rng = np.random.default_rng(3)
grown = grow(random_chromosomes(rng, 2, (12, 12), 0.1), IOMapping.default((12, 12)))
spikes = rng.random((16, 2, 8)) < 0.4
a, b = CompiledNetwork(grown).step(16, spikes), GatherNetwork(grown).step(16, spikes)
assert (a == b).all()
from cambrain.plugins.codi import kernels
print("cached" if kernels.signal_steps._cache.__class__.__name__ != "NullCache" else "memory")
"""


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
    done = subprocess.run([sys.executable, "-W", "error::UserWarning", "-c", SCRIPT],
                          env=env, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "memory"
