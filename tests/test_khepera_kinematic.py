"""The kinematic physics engine (``physics = "kinematic"``) against chipmunk's: the same
trajectories in free space, close ones in contact, walls that hold in a wedge and at full
speed, the compiled kernel equal to its Python source, and the option wherever the
Khepera's parameters are taken (scenarios, batches, evolution tasks)."""

from __future__ import annotations

import numpy as np
import pytest

from cambrain.core import History, load_scenario, run_scenario
from cambrain.core.arena import Arena, Box, Circle
from cambrain.plugins.codi.tasks import AvoidObstacle
from cambrain.plugins.khepera import (
    ROBOT_RADIUS,
    KheperaBatch,
    WorldArrays,
    kinematic,
    random_free_poses,
)
from cambrain.plugins.khepera.sensing import fine_grid

from .conftest import ARENAS

QUIET = {"ir": 0.0, "light": 0.0}
ROOM = Arena(1000.0, 1000.0, obstacles=(
    Box(300, 400, 50, 200), Box(550, 120, 160, 40), Circle(700, 300, 40), Circle(250, 800, 50)))


def drive(physics, arena, starts, commands, **options):
    batch = KheperaBatch(arena, len(starts), noise=options.pop("noise", QUIET),
                         physics=physics, **options)
    batch.reset(starts)
    obs = [batch.step(c) for c in commands]
    return np.array([o.pose for o in obs]), np.array([o.collided for o in obs])


def held_commands(rng, steps, n, limit=120.0, hold=10):
    """Random wheel speeds held for ``hold`` steps (beyond max_speed too: clamped)."""
    return np.repeat(rng.uniform(-limit, limit, (steps // hold, n, 2)), hold, axis=0)


@pytest.mark.parametrize("speed", [80.0, 400.0])
def test_free_space_trajectories_are_chipmunks_to_rounding(speed):
    # chipmunk moves a body by the velocity of the substep before, and its drive joints
    # pull that toward the command within their force limits (which act at 400 mm/s): the
    # kinematic engine does the same, so without contacts the poses agree to the last bits
    # (chipmunk's solver gives the body its velocity give or take a unit in the last place)
    rng = np.random.default_rng(3)
    arena = Arena(200000.0, 200000.0)
    starts = np.column_stack([rng.uniform(99000, 101000, (12, 2)), rng.uniform(-3, 3, 12)])
    commands = held_commands(rng, 300, 12, limit=1.5 * speed, hold=7)
    a, ca = drive("chipmunk", arena, starts, commands, noise={"wheels": 0.2},
                  max_speed=speed)
    b, cb = drive("kinematic", arena, starts, commands, noise={"wheels": 0.2},
                  max_speed=speed)
    np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-9)
    assert (a == b).mean() > 0.5
    assert not ca.any() and not cb.any()


@pytest.mark.parametrize(("start", "commands", "flags"), [
    ([ROBOT_RADIUS, 300.0, 0.0], [[0.0, 0.0]] * 3, [0, 0, 0]),  # on the wall, at rest
    ([ROBOT_RADIUS, 300.0, np.pi / 2], [[60.0, 60.0]] * 3, [0, 0, 0]),  # along it
    ([ROBOT_RADIUS, 300.0, 0.0], [[60.0, 60.0]] * 3, [0, 0, 0]),  # away from it
    ([ROBOT_RADIUS + 3.0, 300.0, np.pi], [[60.0, 60.0]] * 3 + [[0.0, 0.0]] * 2
     + [[-60.0, -60.0]] * 2, [1, 1, 1, 1, 1, 1, 0]),  # into it, stopped there, backing off
    ([500.0 - 40.0 - ROBOT_RADIUS, 500.0, 0.0], [[0.0, 0.0]] * 2 + [[30.0, 30.0]] * 2,
     [0, 0, 1, 1]),  # on the disc at rest, then into it
])
def test_contacts_begin_and_end_as_chipmunks_do(start, commands, flags):
    arena = Arena(1000.0, 1000.0, obstacles=(Circle(500, 500, 40),))
    for physics in ("chipmunk", "kinematic"):
        _, collided = drive(physics, arena, np.array([start]), np.array(commands)[:, None])
        assert collided[:, 0].astype(int).tolist() == flags, physics


def test_in_contact_trajectories_stay_close_to_chipmunks():
    rng = np.random.default_rng(0)
    n = 60
    starts = random_free_poses(ROOM, n, rng)
    commands = held_commands(np.random.default_rng(1), 400, n)
    a, ca = drive("chipmunk", ROOM, starts, commands)
    b, cb = drive("kinematic", ROOM, starts, commands)
    assert ca.mean() > 0.05  # robots did meet the walls and obstacles
    assert (ca == cb).mean() > 0.99
    gap = np.hypot(*(a[..., :2] - b[..., :2]).transpose(2, 0, 1))
    assert np.median(gap[99]) < 0.1 and gap[99].max() < 2.0  # after 100 steps (10 s)
    # chipmunk lets a robot sink into a wall; the kinematic engine stops it at the surface
    world = WorldArrays.from_arena(ROOM)
    depth = world.clearance(b.reshape(-1, 3)[:, :2]) - ROBOT_RADIUS
    assert depth.min() > -1e-9
    assert (world.clearance(a.reshape(-1, 3)[:, :2]) - ROBOT_RADIUS).min() < -0.1


@pytest.mark.parametrize(("gap", "speed"), [("corner", 80.0), ("corner", 5000.0),
                                            ("disc", 80.0), ("disc", 5000.0)])
def test_a_robot_driven_into_a_gap_narrower_than_itself_stays_out(gap, speed):
    # 50 mm between a box corner and a wall (as in arenas/training/passages.toml), or
    # between a disc and a box, for a robot 55 mm wide: pushed to and fro between the two,
    # it stops where it touches both, and never overlaps them or squeezes through, even
    # at 5 mm a substep
    if gap == "corner":  # the box reaches the left wall, the wall box the top wall
        arena = Arena(400.0, 400.0, obstacles=(Box(0, 100, 150, 30), Box(200, 0, 30, 400)))
        through = 100.0  # the robot's centre below the box: through the gap
    else:  # the disc overlaps the left wall, the box reaches the right one
        arena = Arena(400.0, 400.0, obstacles=(Circle(125.0 - 66.5, 130, 66.5),
                                               Box(175, 100, 225, 60)))
        through = 80.0
    world = WorldArrays.from_arena(arena)
    n = 16
    rng = np.random.default_rng(5)
    starts = np.column_stack([rng.uniform(145, 165, n), rng.uniform(230, 260, n),
                              rng.uniform(-1.9, -1.3, n)])
    steps = 200 if speed < 1000 else 20
    commands = speed * (np.tile([1.0, 0.99], (steps, n, 1))
                        + rng.uniform(-0.04, 0.04, (steps, n, 2)))
    poses, collided = drive("kinematic", arena, starts, commands, max_speed=speed,
                            noise={"translation": 0.1, "rotation": 0.05})
    depth = world.clearance(poses.reshape(-1, 3)[:, :2]) - ROBOT_RADIUS
    assert depth.min() > -1e-6
    assert collided[-5:].any(axis=0).mean() > 0.5  # most are pressed in the gap at the end
    assert (poses[..., 1] > through).all()


@pytest.mark.parametrize("speed", [500.0, 2000.0])
def test_full_speed_never_tunnels_through_a_thin_wall(speed):
    # at most 5 mm of travel per substep (params.MAX_TRAVEL_PER_SUBSTEP)
    arena = Arena(3000.0, 1000.0, obstacles=(Box(1500, 0, 1, 1000),))
    starts = np.array([[1400.0, y, 0.0] for y in (100.0, 500.0, 900.0)]
                      + [[1300.0, 500.0, 0.4], [1300.0, 500.0, -0.4]])
    substeps = int(np.ceil(speed * 0.1 / 5.0))
    commands = np.full((60, len(starts), 2), speed)
    poses, collided = drive("kinematic", arena, starts, commands, max_speed=speed,
                            substeps=substeps)
    assert (poses[..., 0] <= 1500.0 - ROBOT_RADIUS + 1e-9).all()
    assert collided[-10:].all()


def test_the_compiled_kernel_is_its_python_source_bit_for_bit():
    # no fast-math, no reordering: the kernel does the IEEE operations it is written with
    rng = np.random.default_rng(9)
    n = 25
    world = KheperaBatch(ROOM, n, physics="kinematic").physics
    world.reset(random_free_poses(ROOM, n, rng))
    for wheels in held_commands(rng, 60, n, hold=3):
        state = world._state.copy()
        compiled, interpreted = np.zeros(n, bool), np.zeros(n, bool)
        kinematic.drive_steps(world._state, wheels, *world._args, compiled)
        kinematic.drive_steps.py_func(state, wheels, *world._args, interpreted)
        assert np.array_equal(world._state, state) and np.array_equal(compiled, interpreted)
    assert world._state[:, 3].any()  # some robots were in contact


def test_the_broad_phase_grid_is_made_once_per_geometry_and_read_only():
    a, b = WorldArrays.from_arena(ROOM), WorldArrays.from_arena(ROOM)
    ga, gb = fine_grid(a, 40.0), fine_grid(b, 40.0)
    assert ga is gb
    assert fine_grid(a, 41.0) is not ga
    with pytest.raises(ValueError, match="read-only"):
        ga[1][0][0] = 1
    with pytest.raises(ValueError):  # on an immutable buffer: it cannot be made writable
        ga[0].setflags(write=True)


def test_a_scenario_runs_on_the_kinematic_engine():
    sc = load_scenario(ARENAS / "chaotic.toml", ["scenario.max_steps=600",
                                                   "backend.physics=kinematic"])
    history = History()
    result = run_scenario(sc, observers=[history])
    assert result.steps == 600
    again = History()
    assert run_scenario(sc, observers=[again]).to_dict() == result.to_dict()
    assert np.array_equal(history.poses, again.poses)  # deterministic


def test_an_evolution_task_trains_on_the_physics_it_names():
    task = AvoidObstacle(steps=60, starts=2, physics="kinematic")
    assert task.describe()["physics"] == "kinematic"
    assert "physics" not in AvoidObstacle(steps=60, starts=2).describe()  # old checkpoints
    # naming the default is the default: it resumes a run that left it out
    assert AvoidObstacle(steps=60, starts=2, physics="chipmunk").describe() == \
        AvoidObstacle(steps=60, starts=2).describe()
    assert task.room().backend.batch.physics_name == "kinematic"
    genomes = task.random_genomes(np.random.default_rng(0), 4)
    fitness = task.evaluate(genomes, seed=1, stream=0)
    assert fitness.shape == (4,) and np.isfinite(fitness).all()
    assert np.array_equal(fitness, task.evaluate(genomes, seed=1, stream=0))
    with pytest.raises(ValueError, match="physics"):
        AvoidObstacle(physics="box2d")
