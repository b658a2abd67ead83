"""Khepera backend as the run loop sees it: registration, parameters, battery, percepts,
determinism, and batch/single equivalence."""

from __future__ import annotations

import numpy as np
import pytest

from cambrain.core import MotorCommand, ScenarioError, default_registry, load_scenario
from cambrain.core.arena import Arena, BatterySpec, Box, Circle, Lamp, RobotSpec
from cambrain.core.factories import instantiate
from cambrain.core.interfaces import Backend, BuildContext
from cambrain.plugins.khepera import (
    ROBOT_RADIUS,
    KheperaBackend,
    KheperaBatch,
    WorldArrays,
    random_free_poses,
)

ARENA = Arena(1000.0, 1000.0, obstacles=(Box(300, 400, 50, 200), Circle(700, 300, 40)),
              lamps=(Lamp(850, 850, 600),), regions={"recharge_area": Circle(850, 850, 150),
                                                     "corner": Box(0, 0, 200, 200)})
ROBOT = RobotSpec(150.0, 150.0, np.radians(45))
STOP, GO = MotorCommand(0.0, 0.0), MotorCommand(40.0, 40.0)


def backend(robot=ROBOT, **params) -> KheperaBackend:
    return KheperaBackend(arena=ARENA, robot=robot, dt=0.1, **params)


def test_registered_as_khepera_and_builds_from_simple_toml():
    factory = default_registry().factory("backends", "khepera")
    sc = load_scenario("arenas/simple.toml")
    b = factory(arena=sc.arena, robot=sc.robot, dt=sc.dt, **sc.backend.params)
    assert isinstance(b, Backend)
    assert b.max_speed == 80.0
    p = b.reset(sc.seed)
    assert p.readings["ir"].shape == (8,) and p.readings["light"].shape == (8,)
    assert set(p.info) >= {"collided", "distance_to_light", "in_recharge_area", "recharged",
                           "speed_left", "speed_right"}
    geo = b.geometry()
    assert {"walls", "obstacles", "lamps", "regions", "robot_radius", "ir_sensors"} <= set(geo)
    assert len(geo["ir_sensors"]) == 8


@pytest.mark.parametrize(("params", "message"), [
    ({"noise": {"ir": 2.0}}, "noise.ir"), ({"noise": {"sonar": 0.1}}, "unknown noise key"),
    ({"max_speed": -1}, "max_speed"), ({"ir_model": "laser"}, "ir_model"),
    ({"substeps": 0}, "substeps"), ({"wheel_base": float("nan")}, "wheel_base"),
    ({"physics": "box2d"}, "physics.*'chipmunk', 'kinematic'"),
])
def test_bad_parameters_give_scenario_errors(params, message):
    ctx = BuildContext(ARENA, ROBOT, 0.1, 0, base_dir=".")
    with pytest.raises(ScenarioError, match=message):
        instantiate(KheperaBackend, {"arena": ARENA, "robot": ROBOT, "dt": 0.1, **params},
                    "backend", ctx)
    with pytest.raises(ScenarioError, match="unknown parameter 'colour'"):
        instantiate(KheperaBackend, {"arena": ARENA, "robot": ROBOT, "dt": 0.1, "colour": 1},
                    "backend", ctx)


def test_start_inside_an_obstacle_is_rejected():
    with pytest.raises(ValueError, match="overlaps"):
        backend(robot=RobotSpec(320.0, 500.0, 0.0))


def test_battery_costs_one_per_step_and_dies_at_zero():
    b = backend(robot=RobotSpec(150.0, 150.0, 0.0, BatterySpec(initial=5, max=10)))
    levels = [b.reset(0).battery] + [b.step(GO).battery for _ in range(5)]
    assert levels == [5, 4, 3, 2, 1, 0]
    assert not b.alive


def test_recharge_only_when_stopped_inside_the_region_capped_at_max():
    spec = BatterySpec(initial=10, max=20, cost_per_step=1, recharge_per_step=5)
    inside = backend(robot=RobotSpec(850.0, 850.0, 0.0, spec))
    p = inside.reset(0)
    assert p.info["in_recharge_area"] == 1.0 and p.info["in_corner"] == 0.0
    p = inside.step(MotorCommand(5.0, 5.0))  # moving: no recharge
    assert p.battery == 9 and p.info["recharged"] == 0.0
    got = [(inside.step(STOP).battery, inside.step(STOP).info["recharged"]) for _ in range(3)]
    assert got[-1] == (20, 1.0)  # capped at max: 19 + 1
    assert all(level <= 20 for level, _ in got)
    outside = backend(robot=RobotSpec(150.0, 150.0, 0.0, spec))
    outside.reset(0)
    p = outside.step(STOP)
    assert p.battery == 9 and p.info["recharged"] == 0.0 and p.info["in_corner"] == 1.0


def test_percept_facts():
    b = backend(noise={"wheels": 0.1})
    p = b.reset(0)
    assert p.info["distance_to_light"] == pytest.approx(np.hypot(700, 700))
    p = b.step(MotorCommand(60.0, 30.0))
    assert 54.0 <= p.info["speed_left"] < 66.0 and 27.0 <= p.info["speed_right"] < 33.0
    assert p.time == pytest.approx(0.1)
    assert all(0 <= v <= 1023 for v in p.readings["ir"])
    assert all(50 <= v <= 500 for v in p.readings["light"])
    no_lamp = KheperaBackend(Arena(500.0, 500.0), RobotSpec(250.0, 250.0, 0.0))
    assert no_lamp.reset(0).info["distance_to_light"] >= 1e9


def percept_trace(seed: int, steps: int = 150) -> list:
    b = backend(noise={"ir": 0.1, "light": 0.05, "wheels": 0.1})
    rng = np.random.default_rng(123)
    out = [b.reset(seed)]
    for _ in range(steps):
        out.append(b.step(MotorCommand(*rng.uniform(-80, 80, 2))))
    return [(p.readings["ir"].tolist(), p.readings["light"].tolist(), p.pose, dict(p.info),
             p.battery) for p in out]


def test_same_seed_same_percepts_bit_for_bit():
    assert percept_trace(7) == percept_trace(7)
    assert percept_trace(7) != percept_trace(8)


def test_reset_restarts_identically():
    b = backend(noise={"wheels": 0.1})
    first = [b.reset(3).pose] + [b.step(GO).pose for _ in range(50)]
    second = [b.reset(3).pose] + [b.step(GO).pose for _ in range(50)]
    assert first == second


def test_batch_robot_equals_single_robot_with_same_seed():
    n = 6
    rng = np.random.default_rng(4)
    starts = random_free_poses(ARENA, n, rng)
    starts[0] = [60.0, 500.0, np.pi]  # one robot drives straight into the west wall
    seeds = [11 + i for i in range(n)]
    commands = rng.uniform(-80, 80, (120, n, 2))
    commands[:, 0] = 80.0
    noise = {"ir": 0.1, "light": 0.05, "wheels": 0.1}
    batch = KheperaBatch(ARENA, n, noise=noise)
    obs = [batch.reset(starts, seeds=seeds)] + [batch.step(c) for c in commands]
    for i in range(n):
        single = KheperaBatch(ARENA, 1, noise=noise)
        mine = [single.reset(starts[i:i + 1], seeds=[seeds[i]])]
        mine += [single.step(c[i:i + 1]) for c in commands]
        for a, b in zip(obs, mine, strict=True):
            np.testing.assert_array_equal(a.pose[i], b.pose[0])  # bit for bit
            np.testing.assert_array_equal(a.ir[i], b.ir[0])
            np.testing.assert_array_equal(a.light[i], b.light[0])
            assert a.collided[i] == b.collided[0]
    assert any(o.collided[0] for o in obs)


def test_batch_observation_shapes():
    batch = KheperaBatch(ARENA, 3, seed=1)
    batch.reset(random_free_poses(ARENA, 3, np.random.default_rng(0)))
    obs = batch.step(np.full((3, 2), 20.0))
    assert obs.ir.shape == obs.light.shape == (3, 8) and obs.ir.dtype.kind == "i"
    assert obs.pose.shape == (3, 3) and obs.wheel_speeds.shape == (3, 2)
    assert obs.collided.dtype == bool and obs.distance_to_light.shape == (3,)


def test_random_free_poses_are_free_and_seeded():
    a = random_free_poses(ARENA, 200, np.random.default_rng(9), clearance=10.0)
    b = random_free_poses(ARENA, 200, np.random.default_rng(9), clearance=10.0)
    np.testing.assert_array_equal(a, b)
    world = WorldArrays.from_arena(ARENA)
    assert (world.clearance(a[:, :2]) >= ROBOT_RADIUS + 10.0).all()
    assert np.all(np.abs(a[:, 2]) <= np.pi)


def test_backend_percepts_equal_the_batch_robot():
    noise = {"ir": 0.1, "light": 0.05, "wheels": 0.1}
    b = backend(noise=noise)
    batch = KheperaBatch(ARENA, 1, noise=noise)
    rng = np.random.default_rng(5)
    p, o = b.reset(9), batch.reset(b.start, seeds=[9])
    for step in range(300):
        assert p.readings["ir"].tolist() == o.ir[0].tolist()
        assert p.readings["light"].tolist() == o.light[0].tolist()
        assert (p.pose.x, p.pose.y, p.pose.heading) == tuple(o.pose[0].tolist())
        assert p.info["collided"] == float(o.collided[0])
        left, right = rng.uniform(-80, 80, 2) if step % 10 else (80.0, 80.0)
        p, o = b.step(MotorCommand(left, right)), batch.step(np.array([[left, right]]))
