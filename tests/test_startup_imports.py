"""What a run imports: the rerun SDK only when a run records, scipy.linalg never for the
kernels (both cost start-up time and memory; docs/performance.md, "A whole run")."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

PROBE = """
import sys
from cambrain.core import load_scenario, run_scenario
result = run_scenario(load_scenario(sys.argv[1]), max_steps=20)
assert result.steps == 20, result
print(sorted(m for m in ("rerun", "scipy.linalg", "numba") if m in sys.modules))
"""


def test_a_run_without_recording_imports_neither_rerun_nor_scipy_linalg():
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-c", PROBE, str(ROOT / "arenas" / "simple.toml")],
                          env=env, capture_output=True, text=True, check=True)
    assert done.stdout.split("\n")[-2] == "['numba']"


def test_a_programmed_run_does_not_load_numba():
    """Its only kernels would be the sensing's, which pay for numba only in long runs."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-c", PROBE,
                           str(ROOT / "arenas" / "simple-programmed.toml")],
                          env=env, capture_output=True, text=True, check=True)
    assert done.stdout.split("\n")[-2] == "[]"


def test_the_rerun_plugin_still_exports_its_names():
    import cambrain.plugins.rerun as plugin

    assert plugin.RerunLogger.__name__ == "RerunLogger"
    assert callable(plugin.run_blueprint) and callable(plugin.sink_kind)
    assert isinstance(plugin.DEFAULT_SINK, str)
