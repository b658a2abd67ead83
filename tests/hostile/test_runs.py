"""Hostile output paths and run/sweep flags: every one refused with exit 2 and one clear
line before any work, and ``--json`` valid JSON even for extreme values that are allowed.

(Signals, kills and concurrent runs are in tests/test_run_faults.py.)
"""

from __future__ import annotations

import json
import os

import pytest

from tests.conftest import ARENAS

from .harness import HostileCase, assert_refused, cambrain, run_case

SIMPLE = str(ARENAS / "simple.toml")
PROGRAMMED = str(ARENAS / "simple-programmed.toml")
RUN = ("run", SIMPLE, "--steps", "5")
SWEEP = ("sweep", PROGRAMMED, "--steps", "5")
A_FILE = (("blocker", "a file, not a folder\n"),)

CASES = [
    HostileCase("run --rerun under a regular file", (*RUN, "--rerun", "blocker/out.rrd"),
                A_FILE, expect=("cannot write the recording blocker/out.rrd", "--rerun")),
    HostileCase("run --rerun deep under a regular file",
                (*RUN, "--rerun", "blocker/a/b/out.rrd"), A_FILE,
                expect=("cannot write the recording blocker/a/b/out.rrd",)),
    HostileCase("run --rerun to a folder named .rrd", (*RUN, "--rerun", "old.rrd"),
                (("old.rrd/keep", ""),), expect=("old.rrd", "is a folder")),
    HostileCase("run default recording when runs is a file", RUN, (("runs", "a file\n"),),
                expect=("cannot write the recording runs/simple-seed1.rrd", "--no-rerun")),
    HostileCase("run --rerun in a folder that cannot be made",
                (*RUN, "--rerun", "/proc/cambrain-nope/out.rrd"),
                expect=("cannot write the recording /proc/cambrain-nope/out.rrd",)),
    HostileCase("run --rerun with a file name too long",
                (*RUN, "--rerun", "x" * 300 + ".rrd"), expect=("file name too long",)),
    HostileCase("run --rerun to a non-rrd file", (*RUN, "--rerun", "out.txt"),
                expect=("--rerun must be 'spawn'", "out.txt")),
    HostileCase("run --rerun to an http URL", (*RUN, "--rerun", "http://localhost:9876"),
                expect=("--rerun must be 'spawn'",)),
    HostileCase("run --plot to a folder", (*RUN, "--no-rerun", "--plot", "fig.png"),
                (("fig.png/keep", ""),), expect=("--plot fig.png", "is a folder")),
    HostileCase("run --plot under a regular file",
                (*RUN, "--no-rerun", "--plot", "blocker/fig.png"), A_FILE,
                expect=("--plot blocker/fig.png", "cannot write there")),
    HostileCase("run --plot in a folder that cannot be made",
                (*RUN, "--no-rerun", "--plot", "/proc/cambrain-nope/fig.png"),
                expect=("--plot /proc/cambrain-nope/fig.png", "cannot write there")),
    HostileCase("run --plot with an unknown format", (*RUN, "--no-rerun", "--plot", "fig.xyz"),
                expect=("--plot fig.xyz", "cannot write '.xyz' files", "png")),
    HostileCase("run --plot without a suffix", (*RUN, "--no-rerun", "--plot", "figure"),
                expect=("--plot figure", "no suffix")),
    HostileCase("sweep --out is a folder", (*SWEEP, "--seeds", "0:2", "--out", "res"),
                (("res/keep", ""),), expect=("--out res", "is a folder")),
    HostileCase("sweep --out under a regular file",
                (*SWEEP, "--seeds", "0:2", "--out", "blocker/r.csv"), A_FILE,
                expect=("--out blocker/r.csv", "cannot write there")),
    HostileCase("sweep --out in a folder that cannot be made",
                (*SWEEP, "--seeds", "0:2", "--out", "/proc/cambrain-nope/r.csv"),
                expect=("--out /proc/cambrain-nope/r.csv", "cannot write there")),
    HostileCase("sweep --seeds with a dash", (*SWEEP, "--seeds", "0-5"),
                expect=("--seeds must look like A:B", "0-5")),
    HostileCase("sweep --seeds reversed", (*SWEEP, "--seeds", "5:2"),
                expect=("--seeds 5:2", "0 <= A < B")),
    HostileCase("sweep --seeds empty range", (*SWEEP, "--seeds", "3:3"),
                expect=("--seeds 3:3", "0 <= A < B")),
    HostileCase("sweep --seeds negative", (*SWEEP, "--seeds=-1:3"),
                expect=("--seeds -1:3", "0 <= A < B")),
    HostileCase("sweep --seeds not numbers", (*SWEEP, "--seeds", "a:b"),
                expect=("--seeds must look like A:B", "a:b")),
    HostileCase("sweep --seeds three parts", (*SWEEP, "--seeds", "0:1:2"),
                expect=("--seeds must look like A:B",)),
    HostileCase("sweep --seeds empty", (*SWEEP, "--seeds", ""),
                expect=("--seeds must look like A:B",)),
    HostileCase("sweep --seeds float", (*SWEEP, "--seeds", "0:2.5"),
                expect=("--seeds must look like A:B", "0:2.5")),
    HostileCase("sweep --workers 0", (*SWEEP, "--seeds", "0:2", "--workers", "0"),
                expect=("--workers must be >= 1",)),
    HostileCase("sweep --set without values", (*SWEEP, "--seeds", "0:2", "--set",
                                                "arbiter.kind="),
                expect=("arbiter.kind=", "has no values")),
    HostileCase("sweep --set without =", (*SWEEP, "--seeds", "0:2", "--set", "arbiter.kind"),
                expect=("must look like key.path=v1,v2",)),
    HostileCase("sweep --steps with a swept max_steps",
                (*SWEEP, "--seeds", "0:2", "--set", "scenario.max_steps=5,6"),
                expect=("--steps sets scenario.max_steps",)),
]


@pytest.mark.parametrize("case", CASES, ids=str)
def test_refused(case, tmp_path):
    run_case(case, tmp_path)
    assert not list(tmp_path.rglob("*.partial")), "a refused run left a partial file"


def test_refusals_touch_nothing(tmp_path):
    """A refused sweep leaves an earlier results file as it was; a refused run writes no
    recording (it is refused before the run)."""
    (tmp_path / "r.csv").write_text("earlier\n")
    answer = cambrain([*SWEEP, "--seeds", "0:2", "--out", "r.csv", "--set",
                       "behaviors.going_straight.kind=go_straight,go_stright"], tmp_path)
    assert_refused(answer, "unknown behavior kind 'go_stright'")
    assert (tmp_path / "r.csv").read_text() == "earlier\n"
    answer = cambrain([*RUN, "--plot", "fig.xyz"], tmp_path)
    assert_refused(answer, "--plot fig.xyz")
    assert not (tmp_path / "runs").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_folder_is_refused_before_the_run(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        for argv, fragment in [((*RUN, "--rerun", "locked/new/out.rrd"), "locked/new/out.rrd"),
                               ((*RUN, "--rerun", "locked/out.rrd"), "locked/out.rrd"),
                               ((*RUN, "--no-rerun", "--plot", "locked/f.png"), "locked/f.png"),
                               ((*SWEEP, "--seeds", "0:1", "--out", "locked/r.csv"),
                                "locked/r.csv")]:
            assert_refused(cambrain(argv, tmp_path), fragment, "permission denied")
    finally:
        locked.chmod(0o700)


def _strict(text: str):
    def refuse(name: str):
        raise ValueError(f"not JSON: {name}")
    return json.loads(text, parse_constant=refuse)


@pytest.mark.parametrize("overrides", [
    ["robot.battery.initial=1e9", "robot.battery.max=1e9", "robot.battery.cost_per_step=0"],
    ["robot.battery.initial=1e9", "robot.battery.max=1e9", "robot.battery.cost_per_step=1e9"],
    ["robot.battery.initial=1e-9", "robot.battery.max=1e-9"],
])
def test_json_is_valid_for_extreme_allowed_values(tmp_path, overrides):
    sets = [a for o in overrides for a in ("--set", o)]
    answer = cambrain([*RUN, "--no-rerun", "--json", *sets], tmp_path, timeout=60)
    if answer.code == 2:  # the scenario engineer's bounds refused it: also a clean answer
        assert_refused(answer)
        return
    assert answer.code in (0, 1), answer.describe()
    data = _strict(answer.stdout)
    assert data["steps"] >= 0 and "Infinity" not in answer.stdout and "NaN" not in answer.stdout
