"""The paper's network (arenas/simple.toml, Kim & Cho Tables 3 and 4) under MASM.

Each case keeps only the propositions the case is about, so that the choice follows from
the formulas without ties; e.g. in the recharge area with a low battery:
cycle 1: inS(recharging) = 1.2, inG(recharging) = 0.8 * (0.8 + 1.0) / 2 = 0.72 -> 1.92,
the largest of all, and recharging_battery is executable.
"""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from cambrain.core import Behavior, MotorCommand, Percept, Situation
from cambrain.plugins.masm import MaesNetwork, MasmArbiter

from .conftest import ARENAS
from .fixed_modules import Fixed

RAW = tomllib.loads((ARENAS / "simple.toml").read_text())
LISTS = {name: (b.get("preconditions", []), b.get("add", []), b.get("delete", []))
         for name, b in RAW["behaviors"].items()}
NAMES = [*RAW["sensors"], *RAW["goals"]]
LOW_BATTERY = {"full_battery": 0.8, "not_zero_battery": 1.0}


def selections(state, goals, cycles=12):
    net = MaesNetwork.from_lists(LISTS, pi=4.5, theta=3.0, gamma=0.8, phi=1.2, delta=1.0,
                                 names=NAMES, seed=0)
    return [net.cycle(state, goals).selected for _ in range(cycles)]


def test_recharges_in_the_recharge_area_with_a_low_battery():
    chosen = selections({"in_recharge_area": True, "near_recharge": True,
                         "nothing_around": True}, LOW_BATTERY)
    assert chosen[0] == "recharging_battery"
    assert set(chosen) <= {"recharging_battery", "going_straight"}


def test_follows_the_light_when_it_is_dim_and_the_charger_near():
    chosen = selections({"light_low": True, "near_recharge": True,
                         "in_recharge_area": False}, LOW_BATTERY)
    assert chosen[:5] == ["following_light"] * 5
    assert set(chosen) <= {"following_light", None}


@pytest.mark.parametrize("extra", [{}, {"near_recharge": True}])
def test_avoids_obstacles_when_close(extra):
    chosen = selections({"obstacles_close": True, **extra}, LOW_BATTERY)
    assert chosen[0] == "avoiding_obstacle"
    assert set(chosen) <= {"avoiding_obstacle", None}
    assert chosen.count("avoiding_obstacle") >= len(chosen) - 3

def test_the_arbiter_drives_the_paper_network():
    behaviors = [Behavior(name, Fixed(i, i), *map(tuple, lists))
                 for i, (name, lists) in enumerate(LISTS.items())]
    arbiter = MasmArbiter(pi=4.5, theta=3.0, gamma=0.8, phi=1.2, delta=1.0)
    arbiter.prepare(behaviors, tuple(RAW["sensors"]), tuple(RAW["goals"]))
    arbiter.reset(np.random.default_rng(0))
    props = dict.fromkeys(RAW["sensors"], 0.0) | {"in_recharge_area": 1.0,
                                                    "near_recharge": 1.0, "nothing_around": 1.0}
    percept = Percept({"ir": [0] * 8, "light": [60] * 8}, battery=500, battery_max=2500)
    d = arbiter.decide(Situation(0, percept, props, LOW_BATTERY, {}), behaviors)
    assert d.active == {"recharging_battery": 1.0}
    assert d.command == MotorCommand(0, 0)  # Fixed(0, 0): the first behaviour's module
