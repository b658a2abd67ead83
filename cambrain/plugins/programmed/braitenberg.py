"""Braitenberg-style baselines for the two evolved modules: obstacle avoidance, light following.

They are the yardstick the evolved CoDi modules are compared with, so they are kept
simple and well-behaved rather than tuned to a particular arena.
"""

from __future__ import annotations

import attrs
import numpy as np

from cambrain.core import BuildContext, MotorCommand, Percept

from .simple import _speed

# Weights of the six front IR sensors (left to right) on the turning tendency.
_AVOID_WEIGHTS = np.array([0.5, 0.8, 1.0, -1.0, -0.8, -0.5, 0.0, 0.0])
# Weights of the light sensors: left side, right side.
_LIGHT_LEFT = np.array([0.5, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
_LIGHT_RIGHT = np.array([0.0, 0.0, 0.0, 1.0, 1.0, 0.5, 0.0, 0.0])


@attrs.define
class AvoidObstacle:
    """Slow down with the nearest front obstacle and turn away from the side that sees more;
    an obstacle dead ahead turns the robot right so it never stalls in symmetry."""

    speed: float = attrs.field(default=60.0, converter=float, validator=_speed)
    turn_gain: float = attrs.field(default=1.2, converter=float)  # ``gain`` is MASM's key

    def bind(self, context: BuildContext) -> None:
        context.check_speeds(self, "speed")

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def act(self, percept: Percept) -> MotorCommand:
        s = percept.ir / 1023.0
        turn = float(_AVOID_WEIGHTS @ s)
        front = float(s[1:5].max())
        if abs(turn) < 0.2 and front > 0.3:
            turn = 1.0
        forward = self.speed * (1.0 - front)
        left = np.clip(forward + self.speed * self.turn_gain * turn, -self.speed, self.speed)
        right = np.clip(forward - self.speed * self.turn_gain * turn, -self.speed, self.speed)
        return MotorCommand(float(left), float(right))


@attrs.define
class FollowLight:
    """Steer toward the brighter side (lower light readings are brighter); spin to search
    when the light is behind or not seen."""

    speed: float = attrs.field(default=60.0, converter=float, validator=_speed)
    dark: float = attrs.field(default=500.0, converter=float)

    def bind(self, context: BuildContext) -> None:
        context.check_speeds(self, "speed")

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def act(self, percept: Percept) -> MotorCommand:
        b = np.clip((self.dark - percept.light) / (self.dark - 50.0), 0.0, 1.0)
        left, right = float(_LIGHT_LEFT @ b), float(_LIGHT_RIGHT @ b)
        front, back = left + right, float(b[6] + b[7])
        if front < 1e-3 or back > front:
            return MotorCommand(self.speed * 0.5, -self.speed * 0.5)
        turn = (left - right) / front  # > 0: light on the left, turn left
        return MotorCommand(self.speed * (1.0 - turn), self.speed * (1.0 + turn)).scaled(
            1.0 / max(1.0, 1.0 + abs(turn)))
