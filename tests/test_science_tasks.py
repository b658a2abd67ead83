"""follow_light trained handed over as the paper's network hands over (``handoff``)."""

from __future__ import annotations

import numpy as np

from cambrain.core.batched import BatchStep
from cambrain.plugins.codi.tasks import FollowLight


def Obs(light, ir, distance_to_light):
    """A batched step with the readings and the fact the hand-over looks at."""
    return BatchStep(readings={"light": light, "ir": ir}, pose=np.zeros((len(light), 3)),
                     facts={"distance_to_light": distance_to_light})


def test_handoff_gives_the_module_the_wheels_only_where_table3_runs_it():
    task = FollowLight(handoff=400)
    module = np.array([[10.0, -10.0]] * 5)
    light = np.full((5, 8), 500.0)
    light[1, 2] = 300.0                     # 1: the lamp is seen: going straight
    ir = np.zeros((5, 8))
    light[2, 2], ir[2, 0] = 300.0, 900.0   # 2: seen, an obstacle close: avoiding
    d = np.array([600.0, 600.0, 600.0, 900.0, 100.0])  # 3: beyond near_recharge; 4: home
    speeds = task.drive(module, Obs(light, ir, d))
    assert speeds.tolist() == [[10, -10], [60, 60], [60, -60], [60, 60], [0, 0]]


def test_without_handoff_the_module_always_drives():
    module = np.array([[10.0, -10.0]])
    obs = Obs(np.full((1, 8), 50.0), np.zeros((1, 8)), np.array([900.0]))
    assert FollowLight().drive(module, obs).tolist() == [[10, -10]]
