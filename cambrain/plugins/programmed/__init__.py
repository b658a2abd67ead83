"""Hand-written behaviour modules: recharge, go straight, Braitenberg baselines."""

from __future__ import annotations

from cambrain.core import hookimpl

from .braitenberg import AvoidObstacle, AvoidObstacleParams, FollowLight, FollowLightParams
from .simple import GoStraight, GoStraightParams, Recharge, RechargeParams


@hookimpl
def cambrain_register_behaviors(register):
    register("recharge", Recharge, params=RechargeParams)
    register("go_straight", GoStraight, params=GoStraightParams)
    register("avoid_obstacle", AvoidObstacle, params=AvoidObstacleParams)
    register("follow_light", FollowLight, params=FollowLightParams)
