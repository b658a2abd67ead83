"""The paper's network with the shipped modules, unchanged, in two arenas written for this
test (tests/arenas/unseen_*.toml): other sizes than the evaluation arenas, a corridor, the
lamp elsewhere. No module was evolved or tuned in them, and nothing was chosen by how it
did in them (issue 13: the controllers must work in arenas they were not made for); the
network, mirrored modules included, is arenas/simple.toml's. Each run is long enough
that the robot dies of its first battery unless it finds the recharge area and charges
there."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from cambrain.core import History, load_scenario, run_scenario

from .conftest import ARENAS, ROOT

UNSEEN = sorted((ROOT / "tests" / "arenas").glob("unseen_*.toml"))
SEEDS = (1, 2, 3, 4, 5)
STEPS = 4000  # the battery lasts 2,500 steps
NETWORK = ("sensors", "goals", "behaviors", "arbiter")


def _tables(path) -> dict:
    return tomllib.loads(path.read_text())


def test_the_unseen_arenas_are_new_rooms_with_the_shipped_network():
    assert len(UNSEEN) == 2
    simple = _tables(ARENAS / "simple.toml")
    known = [load_scenario(p).arena for p in [*ARENAS.glob("*.toml"),
                                              *(ARENAS / "training").glob("*.toml")]]
    sizes = {(a.width, a.height) for a in known}
    lamps = {(lamp.x, lamp.y) for a in known for lamp in a.lamps}
    for path in UNSEEN:
        raw = _tables(path)
        for table in NETWORK:  # the same network and modules, unchanged
            assert raw[table] == simple[table], (path.name, table)
        arena = load_scenario(path).arena
        assert (arena.width, arena.height) not in sizes, path.name
        assert {(lamp.x, lamp.y) for lamp in arena.lamps}.isdisjoint(lamps), path.name
        assert not set(arena.obstacles) & {o for a in known for o in a.obstacles}, path.name


@pytest.fixture(scope="module", params=UNSEEN, ids=lambda p: p.stem)
def runs(request):
    out = []
    for seed in SEEDS:
        scenario = load_scenario(request.param, [f"scenario.seed={seed}",
                                                 f"scenario.max_steps={STEPS}"])
        history = History()
        out.append((run_scenario(scenario, observers=[history]), history))
    return request.param, out


def test_the_shipped_controllers_recharge_in_most_seeds(runs):
    path, results = runs
    recharged = []
    for seed, (result, history) in zip(SEEDS, results, strict=True):
        assert result.stop_reason in ("max_steps", "battery_empty"), (seed, result)
        battery = np.r_[2500.0, history.battery]
        charged = np.flatnonzero(np.diff(battery) > 0)
        if len(charged):
            assert {history.selected[i] for i in charged} == {"recharging_battery"}
            recharged.append(seed)
        else:  # never at the charger: the first battery is the last
            assert not result.alive and result.steps == 2500, (seed, result)
    assert len(recharged) > len(SEEDS) // 2, (path.name, recharged)
