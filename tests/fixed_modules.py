"""A module that always gives the same command, and a neutral percept, for arbiter tests."""

from __future__ import annotations

from cambrain.core import MotorCommand, Percept

PERCEPT = Percept({"ir": [0] * 8, "light": [500] * 8}, battery=1.0, battery_max=1.0)


class Fixed:
    """Always the same command; counts its calls."""

    def __init__(self, left: float, right: float) -> None:
        self.command, self.calls = MotorCommand(left, right), 0

    def reset(self, rng):
        pass

    def act(self, percept):
        self.calls += 1
        return self.command
