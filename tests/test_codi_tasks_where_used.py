"""Evolution task parameters that train modules where the paper's network uses them:
follow_light from where Table 3 runs it, avoid_obstacle in narrow places, handed over
like the network hands over, and paid for leaving; training arenas are not evaluation ones."""

from __future__ import annotations

import attrs
import numpy as np
import pytest

from cambrain.core import load_scenario
from cambrain.plugins.codi.tasks import AvoidObstacle, FollowLight
from cambrain.plugins.khepera import KheperaBatch
from cambrain.plugins.khepera.world import WorldArrays

from .conftest import ARENAS

TRAINING = sorted((ARENAS / "training").glob("*.toml"))
EVALUATION = [ARENAS / f"{n}.toml" for n in ("simple", "noisy", "chaotic")]


def test_training_arenas_are_not_evaluation_arenas():
    assert len(TRAINING) >= 2
    evaluation = [load_scenario(p).arena for p in EVALUATION]
    for path in TRAINING:
        arena = load_scenario(path).arena
        for other in evaluation:
            assert arena != other, path
            shared = set(arena.obstacles) & set(other.obstacles)
            assert len(shared) <= 1, (path, shared)


def test_follow_light_starts_where_table3_runs_it():
    task = FollowLight(scenario=str(ARENAS / "training" / "lamp-room.toml"), starts=12,
                       start_near=450, start_far=800)
    arena = task.arena()
    poses = task.start_poses(arena, np.random.default_rng(3))
    lamp = arena.lamps[0]
    d = np.hypot(poses[:, 0] - lamp.x, poses[:, 1] - lamp.y)
    assert np.all((d > 450) & (d < 800)) and np.any(d > lamp.reach)  # beyond its reach too
    batch = KheperaBatch(arena, len(poses), noise={"ir": 0.0, "light": 0.0})
    light = batch.reset(poses).light
    # light_low (min light > 400) holds at nearly every start: facing the lamp, the light
    # is not low until about 467 mm, so a few starts just inside that band see it
    assert np.mean(light.min(axis=1) > 400) >= 0.75


def test_follow_light_defaults_keep_the_old_band():
    task = FollowLight(starts=6)
    arena = task.arena()
    lamp = arena.lamps[0]
    poses = task.start_poses(arena, np.random.default_rng(0))
    d = np.hypot(poses[:, 0] - lamp.x, poses[:, 1] - lamp.y)
    assert np.all((d > 0.4 * lamp.reach) & (d < 0.9 * lamp.reach))


def test_follow_light_fitness_range_pays_beyond_the_reach():
    arena = FollowLight().arena()
    obs = attrs.make_class("Obs", ["distance_to_light", "collided"])(
        np.array([700.0]), np.array([False]))
    start = np.zeros((1, 3))
    assert FollowLight().step_fitness(obs, arena, start)[0] == 0.0
    assert FollowLight(fitness_range=900).step_fitness(obs, arena, start)[0] == \
        pytest.approx(2 / 9)
    home = attrs.evolve(obs, distance_to_light=np.array([100.0]))
    assert FollowLight(fitness_range=900, goal_bonus=1.0).step_fitness(home, arena, start)[0] \
        == pytest.approx(1 + 8 / 9)


def test_avoid_starts_in_narrow_places():
    task = AvoidObstacle(scenario=str(ARENAS / "training" / "passages.toml"), starts=16,
                         start_clearance_max=70)
    arena = task.arena()
    poses = task.start_poses(arena, np.random.default_rng(1))
    clear = WorldArrays.from_arena(arena).clearance(poses[:, :2])
    assert np.all(clear < 70) and np.all(clear >= 47.5)


def test_handoff_drives_straight_unless_an_obstacle_is_close():
    task = AvoidObstacle(handoff=700, handoff_speed=60)
    ir = np.zeros((3, 8))
    ir[1, 2], ir[2, 5] = 900, 600
    obs = attrs.make_class("Obs", ["ir"])(ir)
    speeds = np.array([[-80.0, 80.0]] * 3)
    out = task.drive(speeds, obs)
    assert out.tolist() == [[60, 60], [-80, 80], [60, 60]]
    assert AvoidObstacle().drive(speeds, obs) is speeds


def test_escape_pays_for_leaving_the_start_not_for_turning_on_the_spot():
    task = AvoidObstacle(escape=0.5, escape_distance=200)
    Obs = attrs.make_class("Obs", ["wheel_speeds", "ir", "collided", "pose"])
    starts = np.array([[100.0, 100.0, 0.0]] * 2)
    obs = Obs(np.array([[-40.0, 40.0], [-40.0, 40.0]]), np.zeros((2, 8)),
              np.zeros(2, bool), np.array([[100.0, 100.0, 1.0], [400.0, 100.0, 1.0]]))
    spin_here, spin_away = task.step_fitness(obs, None, starts)
    assert spin_here == 0.0 and spin_away == pytest.approx(0.5)


def test_the_new_parameters_reach_the_checkpoint_description():
    d = AvoidObstacle(escape=0.5, handoff=700).describe()
    assert d["escape"] == 0.5 and d["handoff"] == 700


def test_turn_away_pays_for_turning_from_the_nearer_side_and_charges_for_turning_into_it():
    task = AvoidObstacle(turn_away=1.0)
    Obs = attrs.make_class("Obs", ["wheel_speeds", "ir", "collided", "pose"])
    ir = np.zeros((2, 8))
    ir[:, 1] = 1023.0  # an obstacle 45 degrees to the left
    right, left = np.array([[80.0, -80.0]]), np.array([[-80.0, 80.0]])
    obs = Obs(np.r_[right, left], ir, np.zeros(2, bool), np.zeros((2, 3)))
    away, into = task.step_fitness(obs, None, np.zeros((2, 3)))
    assert away == pytest.approx(1.0) and into == pytest.approx(-1.0)
