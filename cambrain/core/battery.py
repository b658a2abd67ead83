"""The paper's battery: a fixed cost per step, refilled while stopped in the recharge area.

It belongs to the scenario (``[robot.battery]``), not to a robot, so every backend runs
the same model: the simulator, a real Khepera (which reports no battery, so the level is
kept by the step count) and the example backends.
"""

from __future__ import annotations

import attrs

from .arena import BatterySpec

STOPPED_SPEED = 1e-6  # mm/s: both commanded wheel speeds below this count as stopped


def stopped(left: float, right: float) -> bool:
    """Whether a command stops the robot, as the battery model means it."""
    return abs(left) < STOPPED_SPEED and abs(right) < STOPPED_SPEED


@attrs.define
class Battery:
    """The level of one robot's battery; ``constant`` keeps the initial level (a robot
    whose energy is not modelled)."""

    spec: BatterySpec
    level: float = 0.0
    constant: bool = False

    def reset(self) -> None:
        self.level = self.spec.initial

    def step(self, stopped: bool, in_region: bool) -> float:
        """Pay one step; recharge (capped at max) if stopped inside the region.

        Returns the amount recharged this step.
        """
        if self.constant:
            return 0.0
        self.level = max(self.level - self.spec.cost_per_step, 0.0)
        if not (stopped and in_region and self.spec.recharge_per_step > 0):
            return 0.0
        before = self.level
        self.level = min(self.level + self.spec.recharge_per_step, self.spec.max)
        return self.level - before

    @property
    def alive(self) -> bool:
        return self.level > 0.0
