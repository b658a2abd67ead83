"""The Khepera's batched backend, as the backend contract declares it
(:mod:`cambrain.core.batched`): the single backend's spec, robot i of a batch equal to a
single robot with the same start, commands and seed, facts as the spec names them."""

from __future__ import annotations

import numpy as np
import pytest

from cambrain.core import RobotSpec, default_registry, load_scenario
from cambrain.core.batched import BatchedBackend, make_batched
from cambrain.core.types import MotorCommand
from cambrain.plugins.khepera import KheperaBackend

from .conftest import ARENAS

ARENA = load_scenario(ARENAS / "simple.toml").arena
NOISE = {"ir": 0.1, "light": 0.05, "translation": 0.1, "rotation": 0.05}


def test_the_registry_gives_the_batched_khepera_with_the_single_backends_spec():
    batch = make_batched("khepera", arena=ARENA, noise=NOISE, max_speed=60.0)
    assert isinstance(batch, BatchedBackend)
    assert default_registry().factory("batched_backends", "khepera") is type(batch)
    single = KheperaBackend(ARENA, RobotSpec(100.0, 100.0, 0.0), noise=NOISE, max_speed=60.0)
    a, b = batch.spec(), single.spec()
    assert a.max_speed == b.max_speed == 60.0
    assert a.fact_names == b.fact_names and a.reading_names == b.reading_names
    for x, y in zip(a.readings, b.readings, strict=True):
        assert (x.shape, x.low, x.high, x.reach) == (y.shape, y.low, y.high, y.reach)
        assert np.array_equal(x.poses, y.poses)


def test_robot_i_of_a_batch_is_a_single_robot_with_its_seed():
    batch = make_batched("khepera", arena=ARENA, noise=NOISE)
    rng = np.random.default_rng(4)
    starts = batch.free_poses(3, rng, clearance=20.0)
    seeds = [11, 12, 13]
    commands = rng.uniform(-80, 80, (40, 3, 2))
    step = batch.reset(starts, seeds)
    steps = [step := batch.step(c) for c in commands]
    x, y, heading = starts[1]
    single = KheperaBackend(ARENA, RobotSpec(x, y, heading), noise=NOISE)
    single.reset(seeds[1])
    for c, s in zip(commands, steps, strict=True):
        p = single.step(MotorCommand(*c[1]))
        for name in ("ir", "light"):
            assert np.array_equal(p.readings[name], s.readings[name][1])
        assert [p.pose.x, p.pose.y, p.pose.heading] == s.pose[1].tolist()
        for fact in ("collided", "distance_to_light", "speed_left", "speed_right",
                     "in_recharge_area"):
            assert p.info[fact] == s.facts[fact][1], fact
    assert set(step.facts) == set(batch.spec().fact_names)
    assert not step.facts["recharged"].any()  # a batch has no battery


def test_a_reset_may_change_the_number_of_robots():
    batch = make_batched("khepera", arena=ARENA)
    rng = np.random.default_rng(0)
    assert batch.reset(batch.free_poses(2, rng)).n == 2
    step = batch.reset(batch.free_poses(5, rng))
    assert step.readings["ir"].shape == (5, 8) and step.pose.shape == (5, 3)
    with pytest.raises(ValueError, match="shape"):
        batch.reset(np.zeros((0, 3)))


def test_bad_parameters_are_refused_when_the_batch_is_made():
    with pytest.raises(ValueError, match=r"noise\.bogus"):
        make_batched("khepera", arena=ARENA, noise={"bogus": 1})

