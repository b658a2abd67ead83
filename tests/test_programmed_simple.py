"""The paper's two trivial modules: what they command, step after step."""

from __future__ import annotations

import math

import numpy as np

from cambrain.core import MotorCommand
from cambrain.core.types import Percept, Pose
from cambrain.plugins.programmed.simple import GoStraight, Recharge


def percept(battery: float) -> Percept:
    return Percept({"ir": np.zeros(8, np.int64)}, battery, 100.0, {}, Pose(0.0, 0.0, 0.0),
                   0.0)


def test_going_straight_commands_its_speed_and_follows_a_new_speed():
    g = GoStraight(speed=55.0)
    first = g.act(percept(50.0))
    assert first == MotorCommand(55.0, 55.0)
    assert g.act(percept(20.0)) == first  # the same command every step
    g.speed = -30.0  # attrs converts and validates on assignment
    assert g.act(percept(20.0)) == MotorCommand(-30.0, -30.0)
    assert g == GoStraight(speed=-30.0)  # the cached command is not part of equality
    g.speed = 0.0
    g.act(percept(20.0))
    g.speed = -0.0  # equal to 0.0, but a new value: its sign reaches the wheels
    assert math.copysign(1.0, g.act(percept(20.0)).left) == -1.0


def test_recharge_stops_until_full_then_leaves_until_below_resume():
    r = Recharge(until=0.9, resume=0.5, leave_speed=25.0)
    r.reset(np.random.default_rng(0))
    assert r.act(percept(40.0)) == MotorCommand.stop()
    assert r.act(percept(95.0)) == MotorCommand(25.0, 25.0)
    assert r.act(percept(60.0)) == MotorCommand(25.0, 25.0)  # hysteresis: above resume
    assert r.act(percept(45.0)) == MotorCommand.stop()
