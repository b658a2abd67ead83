"""Shared fixtures: the shipped arenas and a fresh registry per test that needs one."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
ARENAS = ROOT / "arenas"


@pytest.fixture(scope="session", autouse=True)
def _kernels_compiled() -> None:
    """Compile (or load from numba's disk cache) the kernels a run uses, once, before any
    test: a clean clone has no cache, and the tests that hold a command to a time bar
    (tests/hostile, 10 s) must measure the command, not the first compilation of about
    ten kernels (8-12 s on two loaded cores), whatever order the tests run in."""
    import numpy as np

    from cambrain.core import build, load_scenario

    run = build(load_scenario(ARENAS / "simple.toml", ["scenario.max_steps=2"]))
    run.run()  # the backend's and the arbiter's kernels
    percept = run.backend.reset(1)
    for behavior in run.behaviors:  # every behaviour's, whether the 2 steps chose it or not
        behavior.module.reset(np.random.default_rng(0))
        behavior.module.act(percept)


@pytest.fixture
def simple_path() -> Path:
    return ARENAS / "simple.toml"


@pytest.fixture
def simple_raw(simple_path) -> dict:
    return tomllib.loads(simple_path.read_text())
