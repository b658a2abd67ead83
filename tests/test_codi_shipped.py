"""The shipped evolved modules: provenance, and how well they do alone (docs/codi.md)."""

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

from .conftest import ARENAS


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
        "evolved": assess("evolved", codi_policy(module), arena, poses, steps, seed=0),
        "baseline": assess("baseline", module_policy(baseline), arena, poses, steps, seed=0),
        "random": assess("random", random_codi(module, seed=0), arena, poses, steps, seed=0),
    }


def test_evolved_avoidance_collides_no_more_than_twice_the_baseline(avoid_results):
    evolved, baseline = avoid_results["evolved"], avoid_results["baseline"]
    assert evolved.collision_rate <= 2 * baseline.collision_rate, avoid_results


def test_evolved_avoidance_rarely_touches_and_keeps_moving(avoid_results):
    evolved, baseline = avoid_results["evolved"], avoid_results["baseline"]
    assert evolved.collision_rate < 0.01, avoid_results  # under 1 % of steps in contact
    assert evolved.mean_speed > baseline.mean_speed  # it avoids by moving, not by stopping


# 45 deg left, both front sensors (what an obstacle dead ahead lights), 10 and 45 deg right
@pytest.mark.parametrize("sensors", [[1], [2, 3], [3], [4]])
def test_evolved_avoidance_turns_away_from_a_close_obstacle_ahead_or_aside(sensors):
    """The module shipped before ignored the left sensors and grazed what they saw."""
    module = load_shipped("avoid_obstacle")
    spec = khepera_spec()
    policy = codi_policy(module)(spec, 1)
    ir = np.full((1, 8), 3.0)
    ir[0, sensors] = 1023.0
    left, right = np.mean([policy({"ir": ir})[0] for _ in range(20)][5:], axis=0)
    free = np.mean([codi_policy(module)(spec, 1)({"ir": ir * 0})[0] for _ in range(5)],
                   axis=0)
    assert free[0] > 70 and free[1] > 70  # cruises when nothing is seen
    assert left - right > 100, (left, right)  # turns on the spot, right (no stalling)


def test_evolved_avoidance_beats_a_random_chromosome_by_far(avoid_results):
    evolved, rnd = avoid_results["evolved"], avoid_results["random"]
    assert evolved.fitness > 2 * rnd.fitness
    assert evolved.collision_rate < rnd.collision_rate / 5


def test_evolved_light_following_reaches_the_lamp_from_most_starts():
    arena = load_scenario(ARENAS / "simple.toml").arena
    lamp = arena.lamps[0]
    cand = start_poses(arena, 200, seed=3)
    d = ((cand[:, 0] - lamp.x) ** 2 + (cand[:, 1] - lamp.y) ** 2) ** 0.5
    poses = cand[(d > 250) & (d < lamp.reach)][:10]
    module = load_shipped("follow_light")
    evolved = assess("evolved", codi_policy(module), arena, poses, 500, seed=3)
    rnd = assess("random", random_codi(module, seed=3), arena, poses, 500, seed=3)
    assert evolved.reached >= 0.6, evolved
    assert evolved.reached > rnd.reached
