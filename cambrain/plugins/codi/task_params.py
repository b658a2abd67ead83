"""The parameter schemas of the evolution tasks ``avoid_obstacle`` and ``follow_light``
(``cambrain evolve TASK --param KEY=VALUE``); the tasks themselves are in :mod:`.tasks`.
What relates two parameters (a space within the cell limit, enough free starts) the task
checks when it is made."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from cambrain.core import Params
from cambrain.core.limits import MAX_PARAMETER
from cambrain.core.validation import Flag, Integer, Number, Text, one_of

from .limits import MAX_STEPS_PER_ACTION

#: Steps of one episode and episodes per individual: the cost of one evaluation.
MAX_STEPS = 100_000
MAX_STARTS = 1_000

Fraction = Number(0.0, 1.0)
NonNegative = Number(0.0, MAX_PARAMETER)
Any_ = Number(-MAX_PARAMETER, MAX_PARAMETER)


class CoDiTaskParams(Params):
    space: Annotated[list[Integer(4)], Field(min_length=2, max_length=3,
                                             description="CA-space sizes, 2-D or 3-D")] = [12, 12]
    steps: Integer(1, MAX_STEPS, description="steps per episode") = 300
    starts: Integer(1, MAX_STARTS, description="episodes per individual") = 3
    steps_per_action: Integer(1, MAX_STEPS_PER_ACTION) = 12
    neuron_density: Fraction = 0.04
    inhibitory_fraction: Fraction = 0.3
    threshold: Integer(1) = 2
    noise_ir: Fraction = 0.10
    noise_light: Fraction = 0.05
    noise_translation: Fraction = 0.0
    noise_rotation: Fraction = 0.0
    max_speed: Number(1.0, MAX_PARAMETER, description="mm/s (default: the backend's)") | None = None
    input_rate: Fraction = 1.0
    busy_speed: Any_ = -1.0
    collision_penalty: NonNegative = 3.0
    scenario: Text | None = None
    mirror: Flag = Field(False, description="train the module as `mirror = true` runs it")
    coding: one_of("deterministic", "bernoulli") = "deterministic"
    physics: one_of("chipmunk", "kinematic") | None = Field(None, description=(
        "the batched backend's physics engine (its `physics` parameter; default: the "
        "backend's own, chipmunk for khepera)"))


class AvoidObstacleParams(CoDiTaskParams):
    crossed: Flag = True
    collision_penalty: NonNegative = 100.0
    escape: NonNegative = 0.0
    escape_distance: Number(1.0, MAX_PARAMETER, description="mm") = 200.0
    start_clearance_max: NonNegative = 0.0
    handoff: NonNegative = 0.0
    turn_away: NonNegative = 0.0
    handoff_speed: Any_ = 60.0


class FollowLightParams(CoDiTaskParams):
    start_near: NonNegative = 0.0
    start_far: NonNegative = 0.0
    fitness_range: NonNegative = 0.0
    goal_bonus: NonNegative = 0.0
    goal_radius: NonNegative = 150.0
    handoff: NonNegative = 0.0
    handoff_distance: NonNegative = 800.0
    handoff_speed: Any_ = 60.0
    handoff_obstacle: Any_ = 700.0
