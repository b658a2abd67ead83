"""Evolution task parameters that train modules where the paper's network uses them:
follow_light from where Table 3 runs it, avoid_obstacle in narrow places, handed over
like the network hands over, and paid for leaving; training and validation arenas are not
evaluation ones, and the shipped modules were trained in training arenas."""

from __future__ import annotations

import numpy as np
import pytest

from cambrain.core import load_scenario
from cambrain.core.batched import BatchStep, make_batched
from cambrain.plugins.codi import load_shipped
from cambrain.plugins.codi.tasks import AvoidObstacle, FollowLight
from cambrain.plugins.khepera.world import WorldArrays

from .conftest import ARENAS

TRAINING = sorted((ARENAS / "training").glob("*.toml"))
VALIDATION = sorted((ARENAS / "validation").glob("*.toml"))
#: every arena a shipped module is judged in: the three conditions and the unseen arenas
EVALUATION = [*(ARENAS / f"{n}.toml" for n in ("simple", "noisy", "chaotic")),
              *sorted((ARENAS.parent / "tests" / "arenas").glob("unseen_*.toml"))]


def _apart(path, others) -> None:
    arena = load_scenario(path).arena
    for other in others:
        assert arena != other, path
        shared = set(arena.obstacles) & set(other.obstacles)
        assert len(shared) <= 1, (path, shared)


def test_training_and_validation_arenas_are_not_evaluation_arenas():
    assert len(TRAINING) >= 2 and len(VALIDATION) >= 2 and len(EVALUATION) == 5
    evaluation = [load_scenario(p).arena for p in EVALUATION]
    training = [load_scenario(p).arena for p in TRAINING]
    for path in [*TRAINING, *VALIDATION]:
        _apart(path, evaluation)
    for path in VALIDATION:  # the arenas that chose among candidates were not trained in
        _apart(path, training)


@pytest.mark.parametrize("name", ["avoid_obstacle", "follow_light"])
def test_the_shipped_modules_were_trained_in_a_training_arena(name):
    """Each shipped module's file records the room it was evolved in: a file of
    arenas/training (the built-in room shares simple.toml's four obstacles), with the
    arena it had then (its hash)."""
    made = load_shipped(name).made["task_params"]
    path = ARENAS.parent / made["scenario"]
    assert path in TRAINING, made["scenario"]
    assert made["arena_sha"] == AvoidObstacle(scenario=str(path)).describe()["arena_sha"]


def test_follow_light_starts_where_table3_runs_it():
    task = FollowLight(scenario=str(ARENAS / "training" / "lamp-room.toml"), starts=12,
                       start_near=450, start_far=800)
    room = task.room()
    arena = room.arena
    poses = task.start_poses(room, np.random.default_rng(3))
    lamp = arena.lamps[0]
    d = np.hypot(poses[:, 0] - lamp.x, poses[:, 1] - lamp.y)
    assert np.all((d > 450) & (d < 800)) and np.any(d > lamp.reach)  # beyond its reach too
    batch = make_batched("khepera", arena=arena, noise={"ir": 0.0, "light": 0.0})
    light = batch.reset(poses).readings["light"]
    # light_low (min light > 400) holds at nearly every start: facing the lamp, the light
    # is not low until about 467 mm, so a few starts just inside that band see it
    assert np.mean(light.min(axis=1) > 400) >= 0.75


def test_follow_light_defaults_keep_the_old_band():
    task = FollowLight(starts=6)
    room = task.room()
    lamp = room.arena.lamps[0]
    poses = task.start_poses(room, np.random.default_rng(0))
    d = np.hypot(poses[:, 0] - lamp.x, poses[:, 1] - lamp.y)
    assert np.all((d > 0.4 * lamp.reach) & (d < 0.9 * lamp.reach))


def step(n: int = 1, ir=None, speeds=None, pose=None, distance=None, collided=None
         ) -> BatchStep:
    """A batch step made by hand, with the Khepera's readings and facts."""
    ir = np.zeros((n, 8)) if ir is None else ir
    speeds = np.zeros((n, 2)) if speeds is None else speeds
    facts = {"collided": np.zeros(n) if collided is None else collided,
             "distance_to_light": np.full(n, 1e9) if distance is None else distance,
             "speed_left": speeds[:, 0], "speed_right": speeds[:, 1]}
    return BatchStep({"ir": ir, "light": np.full((n, 8), 500.0)},
                     np.zeros((n, 3)) if pose is None else pose, facts)


def test_follow_light_fitness_range_pays_beyond_the_reach():
    room = FollowLight().room()
    obs = step(distance=np.array([700.0]))
    start = np.zeros((1, 3))
    assert FollowLight().step_fitness(obs, room, start)[0] == 0.0
    assert FollowLight(fitness_range=900).step_fitness(obs, room, start)[0] == \
        pytest.approx(2 / 9)
    home = step(distance=np.array([100.0]))
    assert FollowLight(fitness_range=900, goal_bonus=1.0).step_fitness(home, room, start)[0] \
        == pytest.approx(1 + 8 / 9)


def test_avoid_starts_in_narrow_places():
    task = AvoidObstacle(scenario=str(ARENAS / "training" / "passages.toml"), starts=16,
                         start_clearance_max=70)
    room = task.room()
    poses = task.start_poses(room, np.random.default_rng(1))
    clear = WorldArrays.from_arena(room.arena).clearance(poses[:, :2])
    assert np.all(clear < 70) and np.all(clear >= 47.5)


def test_handoff_drives_straight_unless_an_obstacle_is_close():
    task = AvoidObstacle(handoff=700, handoff_speed=60)
    ir = np.zeros((3, 8))
    ir[1, 2], ir[2, 5] = 900, 600
    obs = step(3, ir=ir)
    speeds = np.array([[-80.0, 80.0]] * 3)
    out = task.drive(speeds, obs)
    assert out.tolist() == [[60, 60], [-80, 80], [60, 60]]
    assert AvoidObstacle().drive(speeds, obs) is speeds


def test_escape_pays_for_leaving_the_start_not_for_turning_on_the_spot():
    task = AvoidObstacle(escape=0.5, escape_distance=200)
    starts = np.array([[100.0, 100.0, 0.0]] * 2)
    obs = step(2, speeds=np.array([[-40.0, 40.0], [-40.0, 40.0]]),
               pose=np.array([[100.0, 100.0, 1.0], [400.0, 100.0, 1.0]]))
    spin_here, spin_away = task.step_fitness(obs, task.room(), starts)
    assert spin_here == 0.0 and spin_away == pytest.approx(0.5)


def test_the_new_parameters_reach_the_checkpoint_description():
    d = AvoidObstacle(escape=0.5, handoff=700).describe()
    assert d["escape"] == 0.5 and d["handoff"] == 700


def test_turn_away_pays_for_turning_from_the_nearer_side_and_charges_for_turning_into_it():
    task = AvoidObstacle(turn_away=1.0)
    ir = np.zeros((2, 8))
    ir[:, 1] = 1023.0  # an obstacle 45 degrees to the left
    right, left = np.array([[80.0, -80.0]]), np.array([[-80.0, 80.0]])
    obs = step(2, ir=ir, speeds=np.r_[right, left])
    away, into = task.step_fitness(obs, task.room(), np.zeros((2, 3)))
    assert away == pytest.approx(1.0) and into == pytest.approx(-1.0)
