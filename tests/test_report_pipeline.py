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
        rates = sorted(1000 * r["recharges"] / r["steps"] for r in rows)
        assert cells[7].startswith(f"{rates[1]:.2f} (")  # the median of three runs


def test_the_cost_is_the_runs_own_cpu_time(report):
    _, results, out, _ = report
    text = out.read_text()
    for meta in sorted(results.glob("*.json")):
        cost = json.loads(meta.read_text())
        assert cost["run_cpu_seconds"] > 0 and cost["wall_seconds"] > 0, meta.name
        line = next(x for x in text.splitlines() if x.startswith(f"| `{cost['id']}` |"))
        assert f"| {cost['run_cpu_seconds']:,.1f} |" in line
    assert "not measured" not in text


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


@pytest.mark.parametrize("table, said", [
    ("params = { rho = 1.0 }", "rho"),
    ('conditions = ["simple", "nowhere"]', "'nowhere' is not one of the conditions"),
    ("conditions = 5", "sensitivity.conditions must be a list of condition names, got 5"),
])
def test_a_spec_with_a_bad_sensitivity_table_is_refused(tmp_path, capsys, table, said):
    bad = tmp_path / "bad.toml"
    bad.write_text(SPEC.format(root=ROOT) + f"\n[sensitivity]\n{table}\n")
    assert main(["report", "run", "--spec", str(bad)]) == 2
    assert said in capsys.readouterr().err


#: going straight alone, besides recharging (as reports/results.toml's [alone] tables)
ALONE = ("'behaviors={recharging_battery={kind=\"recharge\","
         "preconditions=[\"in_recharge_area\"]},going_straight={kind=\"go_straight\"}}'")

SENSITIVITY_SPEC = """
[defaults]
seeds = 2
steps = 200

[conditions.full]
scenario = "{root}/arenas/simple.toml"
label = "full battery"

[conditions.short]
scenario = "{root}/arenas/simple.toml"
label = "short battery"
set = ["robot.battery.initial=120"]

[modules]
evolved = []

[arbiters]
masm = []
random = ["arbiter.kind=random"]

[alone.going_straight]
set = [{alone}, "arbiter.kind=priority"]

[sensitivity]
conditions = ["full", "short"]
params = {{ pi = 4.5 }}
factors = [0.5, 1.0, 2.0]

[detail]
conditions = ["full"]
battery_bins = 4
"""


@pytest.fixture(scope="module")
def sensitivity_report(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sensitivity")
    spec_file = tmp / "results.toml"
    spec_file.write_text(SENSITIVITY_SPEC.format(root=ROOT, alone=ALONE))
    spec = load_spec(spec_file)
    run_cells(spec, tmp / "results", say=lambda _: None)
    return spec, tmp / "results", build_report(spec, tmp / "results", tmp / "results.md",
                                               say=lambda _: None).read_text()


def test_sensitivity_runs_in_each_condition_named(sensitivity_report):
    spec, results, text = sensitivity_report
    assert spec.sensitivity_conditions == ("full", "short")
    for cond, label in (("full", "full battery"), ("short", "short battery")):
        for f in ("0.5", "2"):
            rows = read_rows(results / f"{cond}.pi.x{f}.csv")
            assert [r["seed"] for r in rows] == [1, 2]
        assert f"## Sensitivity to MASM's parameters ({label}, evolved modules)" in text
        assert f"results/sensitivity-{cond}.png" in text
    # 120 units of battery last 120 steps: every run of the short condition dies (a floor),
    # every run of the full one lives 200 steps (a ceiling): neither can show a fall
    short = next(x for x in text.splitlines()
                 if x.startswith("| MASM is robust around the paper's parameters (short"))
    assert "x1: 0/2 alive" in short and "a floor" in short and short.endswith("| n/a |")
    full = next(x for x in text.splitlines()
                if x.startswith("| MASM is robust around the paper's parameters (full"))
    assert "a ceiling" in full and full.endswith("| n/a |")


def test_a_goal_claim_without_low_battery_steps_is_said_to_be_untestable(sensitivity_report):
    # 200 steps never take a 2,500 battery below half: the claim's row says so
    text = sensitivity_report[2]
    row = next(x for x in text.splitlines()
               if x.startswith("| goals make following light be chosen more often at low "
                               "battery (full battery) |"))
    assert "never executable below half a battery" in row and row.endswith(
        "| not testable here |")


def test_the_shipped_spec_loads_and_every_cell_is_a_valid_scenario():
    spec = load_spec(ROOT / "reports" / "results.toml")
    assert spec.full and (spec.seeds, spec.steps) == (100, 20000)
    assert set(spec.conditions) == {"simple", "chaotic", "noisy", "simple-250"}
    assert set(spec.sensitivity) == {"pi", "theta", "gamma", "phi", "delta"}
    assert {0.5, 0.75, 1.5, 2.0} <= set(spec.factors)
    groups = {c.group for c in spec.cells}
    assert groups == {"survival", "alone", "sensitivity"}
    for cell in spec.cells:  # every override names a real key with an allowed value
        load_scenario(ROOT / cell.scenario, list(cell.sets))
    for key, _, _ in spec.detail_keys():
        assert spec.detail_cell(key) in {c.id for c in spec.cells}


def test_modules_alone_are_run_and_judged_against_masm(sensitivity_report):
    _, results, text = sensitivity_report
    for cond, label in (("full", "full battery"), ("short", "short battery")):
        rows = read_rows(results / f"{cond}.alone.going_straight.csv")
        alive = sum(r["stop_reason"] == "max_steps" for r in rows)
        line = next(x for x in text.splitlines()
                    if x.startswith(f"| {label} | going_straight alone |"))
        assert f"| {alive}/2 " in line
        assert f"results/alone-{cond}.png" in text
    # two seeds cannot tell MASM from either rival: the target row says so, and "missed"
    row = next(x for x in text.splitlines() if x.startswith(
        "| *target*: MASM outlives each module alone and random (full) |"))
    assert "outlives 0 of 2 (not distinguishable from random, going_straight alone)" in row
    assert row.endswith("| missed |")
