"""The results report end to end on a CI-sized spec: 2 cells x 3 seeds x 300 steps, real
sweeps of the real simulator, then markdown and PNGs in a tmp folder whose numbers are
checked against the rows they were made from."""

from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest
from matplotlib.image import imread

from cambrain.cli import main
from cambrain.core import load_scenario, run_scenario
from cambrain.report.build import build_report
from cambrain.report.cells import load_spec
from cambrain.report.observe import SelectionStats
from cambrain.report.run import run_cells
from cambrain.report.sweep import read_rows

from .conftest import ROOT

SPEC = """
[defaults]
seeds = 3
steps = 300

[conditions.simple]
scenario = "{root}/arenas/simple.toml"
label = "simple, short battery"
set = ["robot.battery.initial=220"]

[modules]
evolved = []

[arbiters]
masm = []
random = ["arbiter.kind=random"]

[detail]
conditions = ["simple"]
arbiters = ["masm", "random"]
battery_bins = 4
trajectory_seed = 2

[paper]
simple_steps = 4942
"""


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("report")
    spec_file = tmp / "results.toml"
    spec_file.write_text(SPEC.format(root=ROOT))
    (tmp / "discussion.md").write_text("<!-- a note to editors -->\nThe lamp is far.\n")
    spec = load_spec(spec_file)
    results = tmp / "results"
    said: list[str] = []
    counts = run_cells(spec, results, say=said.append)
    out = build_report(spec, results, tmp / "docs" / "results.md", say=said.append)
    return spec, results, out, counts


def test_every_cell_is_run_once_and_a_restart_skips_them(report):
    spec, results, _, counts = report
    assert counts == {"ran": 4, "skipped": 0}  # two sweeps and two detail runs
    assert run_cells(spec, results, say=lambda _: None) == {"ran": 0, "skipped": 4}


def test_the_survival_table_says_what_the_rows_say(report):
    _, results, out, _ = report
    text = out.read_text()
    for arbiter in ("masm", "random"):
        rows = read_rows(results / f"simple.evolved.{arbiter}.csv")
        assert [r["seed"] for r in rows] == [1, 2, 3]
        deaths = sum(r["stop_reason"] == "battery_empty" for r in rows)
        alive = sum(r["stop_reason"] == "max_steps" for r in rows)
        assert deaths + alive == 3
        line = next(x for x in text.splitlines()
                    if x.startswith(f"| simple, short battery | evolved | {arbiter} |"))
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[3:5] == ["3", str(deaths)]
        assert cells[6].startswith(f"{alive}/3 ")
        if deaths >= 2:  # the median is the second death
            assert cells[5].startswith(f"{sorted(r['steps'] for r in rows)[1]:,}")


def test_the_hand_written_part_follows_the_generated_verdicts(report):
    text = report[2].read_text()
    verdicts = text.index("| claim | paper / target | here | verdict |")
    assert text.index("The lamp is far.") > verdicts
    assert "a note to editors" not in text
    assert "| survival in the simple environment, battery 2500 (simple, short battery) | " \
           "one run: 4,942 steps |" in text


def test_the_pictures_are_written_and_drawn(report):
    _, _, out, _ = report
    shown = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", out.read_text())
    assert {"results/survival-simple.png", "results/goal-effect.png",
            "results/trajectory-simple.png"} <= set(shown)
    for name in shown:
        image = imread(out.parent / name)
        assert image.shape[0] > 200 and image[..., :3].std() > 0.02


def test_the_goal_statistics_are_the_real_runs_counts(report):
    _, results, out, _ = report
    detail = json.loads((results / "simple.detail.json").read_text())
    sweep = {r["seed"]: r for r in read_rows(results / "simple.evolved.masm.csv")}
    for run in detail["runs"]:  # the same runs as the sweep's, step for step
        stats, row = run["stats"], sweep[run["seed"]]
        assert sum(stats["steps"]) == run["steps"] == row["steps"]
        for name, chosen in zip(stats["behaviours"], stats["chosen"], strict=True):
            assert sum(chosen) == row[f"selected:{name}"]
    text = out.read_text()
    total = sum(sum(r["stats"]["steps"]) for r in detail["runs"])
    shares = next(x for x in text.splitlines() if x.startswith("| simple, short battery | ")
                  and x.count("%") == 4)
    i = detail["runs"][0]["stats"]["behaviours"].index("going_straight")
    straight = sum(sum(r["stats"]["chosen"][i]) for r in detail["runs"])
    assert f"{100 * straight / total:.1f} %" in shares
    with np.load(results / "simple.path.npz") as z:
        assert int(z["seed"]) == 2 and z["poses"].shape == (int(z["steps"]), 3)


def test_a_second_detail_arbiter_gets_its_own_statistics_beside_the_first(report):
    _, results, out, _ = report
    detail = json.loads((results / "simple.random.detail.json").read_text())
    assert detail["cell"] == "simple.evolved.random"
    sweep = {r["seed"]: r for r in read_rows(results / "simple.evolved.random.csv")}
    assert {r["seed"]: r["steps"] for r in detail["runs"]} == {
        s: r["steps"] for s, r in sweep.items()}
    rows = [x for x in out.read_text().splitlines()
            if x.startswith("| simple, short battery, random | ")]
    assert rows, "the variant's rows are labelled with its arbiter"


def test_build_alone_never_runs_a_simulation(report, tmp_path, monkeypatch):
    spec, results, _, _ = report
    copy = tmp_path / "results"
    shutil.copytree(results, copy)
    import cambrain.core.run as core_run

    def refuse(*args, **kwargs):
        raise AssertionError("build ran a simulation")

    monkeypatch.setattr(core_run.Run, "run", refuse)
    out = build_report(spec, copy, tmp_path / "again.md", say=lambda _: None)
    assert "| simple, short battery | evolved | masm |" in out.read_text()


def test_selection_stats_count_every_step_of_a_real_run():
    sc = load_scenario(ROOT / "arenas" / "simple.toml", ["scenario.seed=3"])
    stats = SelectionStats(5, "following_light", "going_straight")
    result = run_scenario(sc, [stats], max_steps=400)
    d = stats.to_dict()
    assert sum(d["steps"]) == result.steps == 400
    for name, chosen, both in zip(d["behaviours"], d["chosen"], d["chosen_executable"],
                                  strict=True):
        assert sum(chosen) == result.selections[name]
        assert sum(both) <= sum(chosen)
    assert all(c + r <= b for c, r, b in zip(d["both_chose"], d["both_rival"], d["both"],
                                             strict=True))


def test_report_build_without_results_is_one_clear_error(tmp_path, capsys):
    code = main(["report", "build", "--results", str(tmp_path / "nothing"), "--seeds", "2"])
    assert code == 2
    err = capsys.readouterr().err
    assert "no such folder" in err and "cambrain report run" in err


def test_a_spec_with_a_bad_sensitivity_parameter_is_refused(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(SPEC.format(root=ROOT) + '\n[sensitivity]\nparams = { rho = 1.0 }\n')
    assert main(["report", "run", "--spec", str(bad)]) == 2
    assert "rho" in capsys.readouterr().err
