"""``retention``: the share of its activation a selected module keeps (Maes, the paper: 0).

Why it exists: with the winner reset to 0, two modules executable together take turns
whatever their inputs, so the paper's goals cannot make following light be chosen more
often at low battery (docs/results.md, "The goal effect"); keeping part of the activation
lets the module with more input win more often.
"""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.core import ScenarioError, build, load_scenario
from cambrain.plugins.masm import MaesNetwork
from cambrain.plugins.masm.reference import ReferenceNetwork

from .test_masm_properties import _conflict_near_tie, _margin_ok, cycles, networks

#: simple.toml's behaviours (the paper's Tables 3 and 4)
PAPER = {
    "recharging_battery": (["in_recharge_area"], ["full_battery", "not_zero_battery"], []),
    "avoiding_obstacle": (["obstacles_close"], ["nothing_around"], []),
    "following_light": (["light_low", "near_recharge"], ["in_recharge_area"], []),
    "going_straight": (["nothing_around"],
                       ["obstacles_close", "in_recharge_area", "near_recharge"], []),
}
#: in the ring around the recharge area: following light and going straight executable
RING = {"in_recharge_area": 0.0, "obstacles_close": 0.0, "near_recharge": 1.0,
        "light_low": 1.0, "nothing_around": 1.0}


def share_following(battery: float, steps: int = 300, **params: float) -> float:
    """P(following_light chosen) per control step in the ring, at ``battery`` (share of
    full), with the paper's goals (deficit, and below half)."""
    net = MaesNetwork.from_lists(PAPER, names=[*RING, "full_battery", "not_zero_battery"],
                                 seed=1, **params)
    goals = {"full_battery": 1.0 - battery, "not_zero_battery": float(battery < 0.5)}
    inputs = net.encode(RING, goals, {})
    chosen = [net.run(inputs, 20)[0].selected for _ in range(steps + 50)][50:]
    return chosen.count("following_light") / steps


@settings(max_examples=150, deadline=None)
@given(networks(), st.sampled_from([0.25, 0.5, 0.9]), st.booleans())
def test_vectorised_matches_reference_with_retention(case, retention, compiled):
    lists, params, situations = case
    net = MaesNetwork.from_lists(lists, **params, retention=retention, seed=5,
                                 compiled=compiled)
    ref = ReferenceNetwork(lists, **{k: v for k, v in params.items() if k != "names"},
                           retention=retention, seed=5)
    for state, goals, protected in cycles(situations):
        if _conflict_near_tie(net.activations, lists, state):
            break
        c, r = net.cycle(state, goals, protected), ref.cycle(state, goals, protected)
        for m in lists:
            assert c.activations[m] == pytest.approx(r.activations[m], rel=1e-9, abs=1e-9)
        if not _margin_ok(c, lists, state):
            break
        assert c.selected == r.selected
        if c.selected is not None:  # the winner keeps its share
            assert net.activations[c.selected] == pytest.approx(
                retention * c.activations[c.selected], rel=1e-12)


def test_with_the_winner_reset_two_executable_modules_take_turns_at_every_battery():
    for battery in (0.95, 0.5, 0.05):
        assert share_following(battery) == 0.5


def test_retention_lets_the_goal_make_following_light_win_more_at_low_battery():
    low, high = (share_following(b, retention=0.5, gamma=4.0) for b in (0.05, 0.95))
    assert low >= high + 0.2, (low, high)


def test_the_scenario_key_is_declared_and_checked():
    run = build(load_scenario("arenas/simple.toml", ["arbiter.retention=0.5"]))
    assert run.arbiter.params.retention == 0.5
    run.close()
    with pytest.raises(ScenarioError, match=r"'arbiter.retention': 1.5 .* < 1"):
        build(load_scenario("arenas/simple.toml", ["arbiter.retention=1.5"]))
