"""``cambrain sweep``: a grid of seeds and values, one CSV row per run."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys

from cambrain.cli import main, output, sweep_cmd
from cambrain.core import run as core_run

from .conftest import ARENAS
from .plugin_fixtures import registry_with_breaks_down


def sweep(*args, cwd):
    return subprocess.run([sys.executable, "-m", "cambrain.cli", "sweep",
                           str(ARENAS / "simple-programmed.toml"), *args],
                          capture_output=True, text=True, cwd=cwd, timeout=300)


def test_sweep_grid_csv_and_summary(tmp_path):
    out = sweep("--seeds", "0:3", "--steps", "150", "--set", "arbiter.kind=priority,random",
                "--out", "r.csv", "--json", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    rows = list(csv.DictReader((tmp_path / "r.csv").open()))
    assert len(rows) == len(data["runs"]) == 6
    assert {(r["arbiter.kind"], r["seed"]) for r in rows} == {
        (k, str(s)) for k in ("priority", "random") for s in range(3)}
    assert all(r["steps"] == "150" for r in rows)
    assert [s["runs"] for s in data["summary"]] == [3, 3]


def test_sweep_is_the_same_on_a_process_pool(tmp_path):
    a = sweep("--seeds", "5:7", "--steps", "100", "--out", "a.csv", "--json", cwd=tmp_path)
    b = sweep("--seeds", "5:7", "--steps", "100", "--out", "b.csv", "--json", "--workers", "2",
              cwd=tmp_path)
    assert a.returncode == b.returncode == 0, (a.stderr, b.stderr)
    assert json.loads(a.stdout)["runs"] == json.loads(b.stdout)["runs"]


def test_sweep_bad_input_exit_2(tmp_path):
    out = sweep("--seeds", "3", cwd=tmp_path)
    assert out.returncode == 2 and "--seeds must look like A:B" in out.stderr
    out = sweep("--seeds", "0:2", "--set", "scenario.dt=-1,0.1", cwd=tmp_path)
    assert out.returncode == 2 and "scenario.dt" in out.stderr


def sweep_simple(*args, cwd):
    """A short sweep of the paper's arena, two seeds, 20 steps, a wide table."""
    env = {**os.environ, "COLUMNS": "200"}
    return subprocess.run([sys.executable, "-m", "cambrain.cli", "sweep",
                           str(ARENAS / "simple.toml"), "--seeds", "0:2", "--steps", "20",
                           *args], capture_output=True, text=True, cwd=cwd, timeout=300, env=env)


def test_sweep_failed_runs_are_counted_warned_and_exit_1(tmp_path, monkeypatch, capsys):
    """In-process (the CLI with a test plugin added to the registry runs are built with)."""
    reg = registry_with_breaks_down()
    monkeypatch.setattr(core_run, "default_registry", lambda: reg)
    monkeypatch.setattr(sweep_cmd, "default_registry", lambda: reg)
    monkeypatch.setattr(output.console, "width", 200)
    monkeypatch.chdir(tmp_path)
    args = ["sweep", str(ARENAS / "simple-programmed.toml"), "--seeds", "0:2", "--steps", "20",
            "--set", "behaviors.going_straight.kind=go_straight,breaks_down", "--out", "r.csv"]
    assert main(args) == 1
    out, err = capsys.readouterr()
    warnings = [line for line in err.splitlines() if line.strip()]
    assert len(warnings) == 1, err
    assert warnings[0].startswith("warning: 2 of 4 runs failed")
    assert "seed 0, behaviors.going_straight.kind=breaks_down" in warnings[0]
    assert "behaviour 'going_straight' failed at step" in warnings[0] and "overheated" in err
    header = next(line for line in out.splitlines() if "runs" in line)
    assert "errors" in header.split("┃")[3]
    rows = {line.split("│")[1].strip(): [c.strip() for c in line.split("│")[2:-1]]
            for line in out.splitlines() if line.startswith("│")}
    assert rows["go_straight"][:4] == ["2", "0", "100%", "20"]
    assert rows["breaks_down"] == ["2", "2", "0%", "-", "-", "-"]  # no means of cut-short runs
    csv_rows = list(csv.DictReader((tmp_path / "r.csv").open()))
    assert [r["stop_reason"] for r in csv_rows] == ["max_steps"] * 2 + ["error"] * 2

    assert main([*args[:-3], "behaviors.going_straight.kind=breaks_down", "--json"]) == 1
    out, err = capsys.readouterr()
    assert err.count("warning:") == 1
    [summary] = json.loads(out)["summary"]
    assert summary["runs"] == summary["errors"] == 2 and summary["alive"] == 0
    assert summary["mean_steps"] is None


def test_sweep_without_failures_exits_0_with_no_warning(tmp_path):
    out = sweep_simple("--json", cwd=tmp_path)
    assert out.returncode == 0 and "warning" not in out.stderr, out.stderr
    assert json.loads(out.stdout)["summary"][0]["errors"] == 0


def test_sweep_lists_inline_tables_and_numbers(tmp_path):
    out = sweep_simple("--set", "arena.size=[1000,1000],[1200,1200]",
                       "--set", "backend.noise={ir=0.2, light=0.1},{}",
                       "--set", "robot.battery.cost_per_step=1,2", "--out", "r.csv", "--json",
                       cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    rows = list(csv.DictReader((tmp_path / "r.csv").open()))
    assert len(rows) == 16 and not any(r["error"] for r in rows)
    assert {r["arena.size"] for r in rows} == {"[1000, 1000]", "[1200, 1200]"}
    assert {r["backend.noise"] for r in rows} == {"{ir = 0.2, light = 0.1}", "{}"}
    # the numbers reach the scenario as numbers: 20 steps at 1 or 2 per step
    assert {(r["robot.battery.cost_per_step"], r["battery_final"]) for r in rows} == {
        ("1", "2480.0"), ("2", "2460.0")}
    assert len(json.loads(out.stdout)["summary"]) == 8


def test_sweep_list_and_table_values_reach_the_scenario(tmp_path):
    out = sweep_simple("--set", "arena.size=[1000,1000],[100,100]", cwd=tmp_path)
    assert out.returncode == 2 and "outside the arena" in out.stderr, out.stderr
    out = sweep_simple("--set", "backend.noise={ir=0.2},{bogus=1}", cwd=tmp_path)
    assert out.returncode == 2 and "backend" in out.stderr and "bogus" in out.stderr, out.stderr


def test_sweep_refuses_to_sweep_the_seed(tmp_path):
    out = sweep_simple("--set", "scenario.seed=5,6", cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    assert out.stderr.count("\n") == 1 and "--seeds" in out.stderr
    assert not (tmp_path / "results.csv").exists()


def test_sweep_help_names_the_defaults(tmp_path):
    out = subprocess.run([sys.executable, "-m", "cambrain.cli", "sweep", "--help"],
                         capture_output=True, text=True, timeout=60, cwd=tmp_path,
                         env={**os.environ, "COLUMNS": "200"})
    assert out.returncode == 0
    assert "scenario file" in out.stdout
    assert "default: results.csv; an existing file is overwritten" in out.stdout
    assert "elements of a TOML array" in out.stdout


def test_a_bad_value_is_refused_before_any_run(tmp_path):
    out = sweep("--seeds", "0:2", "--steps", "20000", "--out", "r.csv",
                "--set", "behaviors.going_straight.kind=go_straight,go_stright", cwd=tmp_path)
    assert out.returncode == 2 and "unknown behavior kind 'go_stright'" in out.stderr
    assert not (tmp_path / "r.csv").exists()  # nothing ran (a 20,000-step run would)
    out = sweep("--seeds", "0:1", "--set", "behaviors.going_straight.speed=60,500",
                cwd=tmp_path)
    assert out.returncode == 2 and "behaviors.going_straight.speed" in out.stderr


def test_steps_apply_to_every_run_even_when_the_scenario_table_is_swept(tmp_path):
    out = sweep("--seeds", "0:1", "--steps", "30", "--json",
                "--set", 'scenario={name="a"},{name="b"}', cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert [(r["scenario"], r["steps"]) for r in data["runs"]] == [
        ('{name = "a"}', 30), ('{name = "b"}', 30)]  # the swept value, not the result's name
    out = sweep("--seeds", "0:1", "--steps", "30", "--set", "scenario.max_steps=10,20",
                cwd=tmp_path)
    assert out.returncode == 2 and "sweep scenario.max_steps without --steps" in out.stderr
