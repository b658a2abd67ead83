"""The paper's network under MASM with the evolved modules (arenas/simple.toml).

Figure 11 of the paper: as the battery runs down the robot follows the light into the
recharge area and recharges there; it goes on living far beyond one battery (2500 steps).
The network can lose its way beyond near_recharge, where only going straight and avoiding
are executable (docs/codi.md); with the simulator's motion noise on and the modules run
mirrored (as in every arena now), with the round-3 modules (docs/codi.md), 30 of seeds 1-30
live 20,000 steps (18 with the round-1 modules mirrored, 21 unmirrored).
"""

from __future__ import annotations

import numpy as np
import pytest

from cambrain.core import History, load_scenario, run_scenario

from .conftest import ARENAS

SEEDS = (1, 2, 3, 4, 5, 6)
STEPS = 8000


@pytest.fixture(scope="module")
def runs():
    out = {}
    for seed in SEEDS:
        scenario = load_scenario(ARENAS / "simple.toml",
                                 [f"scenario.seed={seed}", f"scenario.max_steps={STEPS}"])
        history = History()
        out[seed] = (scenario, run_scenario(scenario, observers=[history]), history)
    return out


def test_the_robot_outlives_its_first_battery_and_mostly_lives_to_the_end(runs):
    battery = runs[1][0].robot.battery.initial
    for seed, (_, result, _) in runs.items():
        assert result.steps > battery and result.recharges >= 3, (seed, result)
        assert all(n > 0 for n in result.selections.values()), result.selections
    lived = [seed for seed, (_, result, _) in runs.items()
             if result.alive and result.steps == STEPS]
    assert len(lived) >= len(SEEDS) - 1, lived


def _charges(scenario, h):
    """Steps in which the battery rose, and the battery before each."""
    battery = np.r_[scenario.robot.battery.initial, h.battery]
    charged = np.flatnonzero(np.diff(battery) > 0)
    return charged, battery[charged]


def test_every_recharge_is_done_by_the_recharging_behaviour(runs):
    for _, (scenario, _, h) in runs.items():
        charged, _ = _charges(scenario, h)
        assert len(charged) > 0
        assert {h.selected[step] for step in charged} == {"recharging_battery"}


def test_low_battery_leads_to_following_light_then_recharging():
    """Figure 11: a recharge from below half a battery comes right after the robot followed
    the light. The shipped modules recharge before the battery is down to half in most
    runs from a full battery, so these start at 1,000 of 2,500."""
    seen = 0
    for seed in (1, 2, 3, 4):
        scenario = load_scenario(ARENAS / "simple.toml", [
            f"scenario.seed={seed}", "scenario.max_steps=3000", "robot.battery.initial=1000"])
        h = History()
        run_scenario(scenario, observers=[h])
        charged, before = _charges(scenario, h)
        for step in charged[before < 0.5 * scenario.robot.battery.max]:
            assert h.selected[step] == "recharging_battery"
            assert "following_light" in h.selected[max(0, step - 300):step], (seed, step)
            seen += 1
    assert seen >= 2


def test_masm_trace_and_reproducibility(runs):
    scenario, _, history = runs[1]
    short = scenario.with_overrides({"scenario.max_steps": 1500})
    a, b = History(), History()
    ra, rb = run_scenario(short, observers=[a]), run_scenario(short, observers=[b])
    assert ra.to_dict() == rb.to_dict() and np.array_equal(a.poses, b.poses)
    assert np.array_equal(a.poses, history.poses[:1500])  # a prefix of the long run
    activations = [t["activation/following_light"] for t in a.traces]
    assert max(activations) > 0 and "threshold" in a.traces[0]
