"""The harness itself: a good scenario passes, a missing file is one clean refusal."""

from __future__ import annotations

import pytest

from tests.conftest import ARENAS

from .harness import HostileCase, cambrain, run_case

CASES = [
    HostileCase("scenario file does not exist", ("check", "nope.toml"), expect=("nope.toml",)),
]


def test_a_good_scenario_is_not_refused(tmp_path):
    answer = cambrain(["check", str(ARENAS / "simple.toml")], tmp_path)
    assert answer.code == 0, answer.describe()


@pytest.mark.parametrize("case", CASES, ids=str)
def test_refused(case, tmp_path):
    run_case(case, tmp_path)
