"""The ``cambrain`` command as a user meets it: exit codes, messages, JSON."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from cambrain.cli import main

ROOT = Path(__file__).resolve().parent.parent
SIMPLE = str(ROOT / "arenas" / "simple.toml")


def cambrain(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "cambrain.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


def test_check_ok(capsys):
    assert main(["check", SIMPLE]) == 0
    assert "ok" in capsys.readouterr().out


@pytest.mark.parametrize("args, fragment", [
    (["--set", "arbiter.kind=telepathy"], "unknown arbiter kind 'telepathy' (known kinds:"),
    (["--set", "scenario.max_steps=-1"], "key 'scenario.max_steps': -1 is out of range"),
    (["--set", "scenario.max_steps=1e15"], "expected an integer"),
    (["--set", "scenario.dt=nan"], "nan is not allowed"),
    (["--set", "behaviors.going_straight.add=['warp_drive']"], "'warp_drive' is not a defined"),
    (["--set", "scenario.naem=x"], "unknown key 'naem'"),
])
def test_bad_input_exit_2_without_traceback(args, fragment, capsys):
    assert main(["check", SIMPLE, *args]) == 2
    err = capsys.readouterr().err
    assert fragment in err and "simple.toml" in err
    assert "Traceback" not in err


def test_toml_syntax_error_via_subprocess(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[scenario]\nname = \n")
    out = cambrain("run", str(bad), "--no-rerun")
    assert out.returncode == 2
    assert "bad.toml" in out.stderr and "TOML syntax error" in out.stderr
    assert "Traceback" not in out.stderr


def test_run_json_prints_the_run_result(tmp_path):
    out = cambrain("run", SIMPLE, "--steps", "300", "--no-rerun", "--json", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["steps"] == 300 and data["stop_reason"] == "max_steps"
    assert set(data["selections"]) == {"recharging_battery", "avoiding_obstacle",
                                       "following_light", "going_straight"}
    assert sum(data["selections"].values()) == 300


def test_run_table_summary(tmp_path):
    out = cambrain("run", SIMPLE, "--steps", "200", "--seed", "5", "--no-rerun", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "steps survived" in out.stdout and "seed 5" in out.stdout
    assert "selected: going_straight" in out.stdout


def test_plugins_table(capsys, monkeypatch):
    from cambrain.cli import output
    monkeypatch.setattr(output.console, "width", 200)
    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    assert "cambrain.plugins.khepera" in out and "khepera" in out


# --- output for programs: JSON is always JSON -------------------------------------------------


def test_print_json_never_prints_nan_or_infinity(capsys):
    import math

    import numpy as np

    from cambrain.cli.output import print_json

    print_json({"a": math.inf, "b": -math.inf, "c": math.nan, "d": [1.5, np.float32("nan")],
                "e": np.float64(2.0), "f": np.int64(3), "g": np.array([1.0, np.inf]),
                "h": (True, np.bool_(False)), "i": Path("x/y"), 7: "key"})
    text = capsys.readouterr().out

    def refuse(name):
        raise ValueError(name)

    assert json.loads(text, parse_constant=refuse) == {
        "a": None, "b": None, "c": None, "d": [1.5, None], "e": 2.0, "f": 3,
        "g": [1.0, None], "h": [True, False], "i": "x/y", "7": "key"}


def test_a_run_result_that_never_stepped_is_valid_json(capsys):
    from cambrain.cli.output import print_json
    from cambrain.core import RunResult

    print_json(RunResult("s", 0).to_dict())  # battery_min is +inf until the first step
    assert json.loads(capsys.readouterr().out)["battery_min"] is None


# --- output for people: piped, nothing wraps --------------------------------------------------


def piped(*args, cwd):
    """The command with stdout and stderr pipes (not a terminal) and no COLUMNS, as under
    ``| cat``."""
    env = {k: v for k, v in os.environ.items() if k not in ("COLUMNS", "LINES")}
    return subprocess.run([sys.executable, "-m", "cambrain.cli", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=300, env=env)


def test_piped_check_prints_one_whole_line(tmp_path):
    folder = tmp_path / ("a-folder-with-a-name-long-enough-that-the-line-passes-80-columns" * 2)
    folder.mkdir()
    (folder / "arenas").symlink_to(ROOT / "arenas")
    path = str(folder / "arenas" / "simple.toml")
    out = piped("check", path, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    [line] = out.stdout.splitlines()
    assert line.startswith(f"ok {path}: scenario 'simple'") and len(line) > 160


def test_piped_plugins_listing_keeps_every_entry_on_one_line(tmp_path):
    out = piped("plugins", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    text = out.stdout
    for plugin in ("cambrain.plugins.propositions", "cambrain.plugins.arbiters",
                   "cambrain.plugins.programmed", "cambrain.plugins.khepera"):
        assert plugin in text, text
    assert any("in_region, threshold, fact_below, fact_above, battery_below" in line
               for line in text.splitlines()), text


def test_piped_run_table_and_recording_line(tmp_path):
    rec = "recordings/" + "a-long-name-for-a-recording-file-" * 3 + ".rrd"
    out = piped("run", str(ROOT / "arenas" / "simple-programmed.toml"), "--steps", "30",
                "--rerun", rec, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert f"recording: {rec}  (open it with: rerun {rec})" in lines
    table = [line for line in lines if line[:1] in "┌│└├"]
    assert len({len(line) for line in table}) == 1
    assert any("selected: recharging_battery" in line for line in table)


def test_piped_sweep_table_keeps_its_header_on_one_line(tmp_path):
    out = piped("sweep", str(ROOT / "arenas" / "simple-programmed.toml"), "--seeds", "0:1",
                "--steps", "10", "--set", "robot.battery.cost_per_step=1,2",
                "--set", "behaviors.going_straight.speed=40,50", "--out", "r.csv", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    header = next(line for line in out.stdout.splitlines() if line.startswith("┃"))
    cells = [c.strip() for c in header.split("┃")[1:-1]]
    assert cells == ["robot.battery.cost_per_step", "behaviors.going_straight.speed", "runs",
                     "errors", "alive", "mean steps", "mean recharges", "mean collisions"]
    assert "4 runs written to r.csv" in out.stdout


def test_a_terminal_still_wraps_to_its_width():
    from cambrain.cli.output import PIPE_WIDTH, _Console

    assert _Console(force_terminal=True, width=60).width == 60
    assert _Console(file=open(os.devnull, "w")).width == PIPE_WIDTH  # noqa: SIM115
