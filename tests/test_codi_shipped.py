"""The shipped evolved modules: provenance, and how well they do alone, run mirrored as
every arena runs them (docs/codi.md)."""

from __future__ import annotations

import numpy as np
import pytest

from cambrain.core import default_registry, load_scenario
from cambrain.plugins.codi import load_shipped, shipped_names
from cambrain.plugins.codi.assess import (
    assess,
    codi_policy,
    module_policy,
    random_codi,
    start_poses,
)
from cambrain.plugins.khepera.spec import khepera_spec

from .conftest import ARENAS, ROOT


@pytest.mark.parametrize("name", ["avoid_obstacle", "follow_light"])
def test_shipped_modules_record_how_they_were_made(name):
    assert name in shipped_names()
    made = load_shipped(name).made
    assert made["task"] == name and isinstance(made["seed"], int)
    assert made["command"].startswith(f"cambrain evolve {name}")
    assert made["fitness"] > 0


@pytest.fixture(scope="module")
def avoid_results():
    arena = load_scenario(ARENAS / "chaotic.toml").arena
    module = load_shipped("avoid_obstacle")
    n, steps = 20, 1000  # the figures of docs/codi.md
    poses = start_poses(arena, n, seed=0)
    baseline = default_registry().factory("behaviors", "avoid_obstacle")
    return {
        "evolved": assess("evolved", codi_policy(module, mirror=True), arena, poses, steps,
                          seed=0),
        "baseline": assess("baseline", module_policy(baseline), arena, poses, steps, seed=0),
        "random": assess("random", random_codi(module, seed=0, mirror=True), arena, poses,
                         steps, seed=0),
    }


def test_evolved_avoidance_rarely_touches_and_keeps_moving(avoid_results):
    """The Braitenberg baseline never touches here; the shipped module (docs/codi.md) is
    in contact on well under 0.5 % of steps, at about the baseline's forward speed."""
    evolved, baseline = avoid_results["evolved"], avoid_results["baseline"]
    assert evolved.collision_rate < 0.005, avoid_results  # under 0.5 % of steps in contact
    assert evolved.mean_speed > 0.75 * baseline.mean_speed  # it avoids by moving


# ahead on the left (45 deg, alone and with the 10-degree sensor), dead ahead (both front
# sensors), ahead on the right; > 0: turns right (away from the left), < 0: turns left
@pytest.mark.parametrize("sensors, way", [([1], 1), ([1, 2], 1), ([2, 3], 1), ([3, 4], -1),
                                          ([4], -1)])
def test_evolved_avoidance_turns_away_from_a_close_obstacle_ahead(sensors, way):
    """Mirrored, it turns on the spot away from the side an obstacle ahead is on (right for
    one dead ahead, as evolved). The round-4 module answers the 45-degree sensors; a front
    sensor alone it drives past (an obstacle ahead lights both front sensors together)."""
    module = load_shipped("avoid_obstacle")
    spec = khepera_spec()
    policy = codi_policy(module, mirror=True)(spec, 1)
    ir = np.full((1, 8), 3.0)
    ir[0, sensors] = 1023.0
    left, right = np.mean([policy({"ir": ir})[0] for _ in range(20)][5:], axis=0)
    free = np.mean([codi_policy(module, mirror=True)(spec, 1)({"ir": ir * 0})[0]
                    for _ in range(5)], axis=0)
    assert free[0] > 70 and free[1] > 70  # cruises when nothing is seen
    assert way * (left - right) > 100, (left, right)  # turns on the spot, away


def test_evolved_avoidance_beats_a_random_chromosome_by_far(avoid_results):
    evolved, rnd = avoid_results["evolved"], avoid_results["random"]
    assert evolved.fitness > 2 * rnd.fitness
    assert evolved.collision_rate < rnd.collision_rate / 5


def test_evolved_light_following_earns_more_than_random_chromosomes_where_it_runs():
    """Trained where Table 3 runs it (light low, lamp 450-800 mm away) with the hand-over
    of the network (docs/codi.md, round 3): on new starts of its own task it earns far
    more than random chromosomes. (Alone from 250-600 mm, where the network never runs
    it, it barely moves: it is not a stand-alone light seeker.)"""
    module = load_shipped("follow_light")
    params = {k: v for k, v in module.made["task_params"].items() if k != "arena_sha"}
    params["scenario"] = str(ROOT / params["scenario"])
    task = default_registry().factory("tasks", "follow_light")(**{**params, "starts": 6})
    genomes = np.concatenate([module.chromosome.segments(),
                              task.random_genomes(np.random.default_rng(5), 4)])
    shipped, *rnd = task.evaluate(genomes, seed=12345, stream=0)
    # the closeness term pays a robot that stays where it starts 0.1-0.5 a step
    assert shipped > max(rnd) + 0.2, (shipped, rnd)
