"""Parameters of the built-in plugins that bound the cost or the soundness of a step."""

from __future__ import annotations

import pytest

from tests.conftest import ARENAS

from .harness import HostileCase, run_case

SIMPLE = str(ARENAS / "simple.toml")

CASES = [
    HostileCase("masm max_cycles beyond its bound", (
        "check", SIMPLE, "--set", "arbiter.max_cycles=10000000000"), expect=("1..1000",)),
    HostileCase("wheel base of 1e-300 mm", (
        "check", SIMPLE, "--set", "backend.wheel_base=1e-300"), expect=("wheel_base", "mm")),
    HostileCase("a speed that would tunnel through walls", (
        "check", SIMPLE, "--set", "backend.max_speed=9000", "--set", "backend.substeps=10"),
        expect=("per substep", "walls")),
    HostileCase("a 100 kB kind name is shortened in its message", (
        "check", SIMPLE, "--set", "arbiter.kind=" + "x" * 100_000), expect=("unknown arbiter",)),
    HostileCase("sweep --set nested 5000 deep", (
        "sweep", SIMPLE, "--seeds", "0:2", "--set", "arena.size=" + "[" * 5000),
        expect=("5002 deep",)),
]


@pytest.mark.parametrize("case", CASES, ids=str)
def test_refused(case, tmp_path):
    answer = run_case(case, tmp_path)
    assert len(answer.stderr) < 1000
