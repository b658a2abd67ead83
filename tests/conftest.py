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
    from cambrain.core import load_scenario, run_scenario

    run_scenario(load_scenario(ARENAS / "simple.toml", ["scenario.max_steps=2"]))


@pytest.fixture
def simple_path() -> Path:
    return ARENAS / "simple.toml"


@pytest.fixture
def simple_raw(simple_path) -> dict:
    return tomllib.loads(simple_path.read_text())
