"""Braitenberg-style baselines for the two evolved modules: obstacle avoidance, light following.

They are the yardstick the evolved CoDi modules are compared with, so they are kept
simple and well-behaved rather than tuned to a particular arena.
"""

from __future__ import annotations

import attrs
import numpy as np

from cambrain.core import BuildContext, MotorCommand, ParameterError, Params, Percept, Reading
from cambrain.core.converters import number, optional_number
from cambrain.core.limits import MAX_PARAMETER
from cambrain.core.validation import Number, schema_validator

from .simple import Speed


class AvoidObstacleParams(Params):
    speed: Speed = 60.0
    turn_gain: Number(-MAX_PARAMETER, MAX_PARAMETER, description="how hard it turns") = 1.2


class FollowLightParams(Params):
    speed: Speed = 60.0
    dark: Number(-MAX_PARAMETER, MAX_PARAMETER,
                 description="a light reading counted as no light") | None = None

# Turning weight of a sensor by the angle of its axis from straight ahead (degrees): the
# modules derive their weights from the sensor poses the backend declares, so any ring of
# sensors with poses works (on the Khepera's ring this gives 0.5, 0.8, 1.0 for the avoider).
_AVOID_PROFILE = (np.array([0.0, 45.0, 90.0]), np.array([1.0, 0.8, 0.5]))
_LIGHT_PROFILE = (np.array([0.0, 45.0, 90.0]), np.array([1.0, 1.0, 0.5]))
_FRONT = 45.0  # degrees: a sensor this close to straight ahead watches the way


def _reading(context: BuildContext | None, name: str) -> Reading:
    """The backend's declaration of reading ``name`` (its range and sensor poses)."""
    reading = None if context is None else context.reading(name)
    if reading is None:
        raise ValueError(f"this module reads '{name}' as the backend declares it: bind it "
                         "with a build context that carries the backend's spec")
    if reading.poses is None or len(reading.shape) != 1:
        raise ValueError(f"reading '{name}' declares no sensor poses; this module steers "
                         "by where its sensors point")
    return reading


def _side_weights(reading: Reading, profile: tuple[np.ndarray, np.ndarray]
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Weights of the left-side and right-side sensors looking ahead (|axis| <= 90 deg),
    the mask of the front sensors and of those looking back."""
    y, axis = reading.poses[:, 1], (reading.poses[:, 2] + 180) % 360 - 180  # in [-180, 180)
    ahead = np.abs(axis) <= 90.0
    w = np.where(ahead, np.interp(np.abs(axis), *profile), 0.0)
    return (np.where(y > 0, w, 0.0), np.where(y < 0, w, 0.0),
            np.abs(axis) <= _FRONT, ~ahead)


@attrs.define
class AvoidObstacle:
    """Slow down with the nearest front obstacle and turn away from the side that sees more;
    an obstacle dead ahead turns the robot right so it never stalls in symmetry. Reads
    ``ir`` (any ring with poses), scaled by its declared range."""

    speed: float = attrs.field(default=60.0, converter=number,
                               validator=schema_validator(AvoidObstacleParams))
    turn_gain: float = attrs.field(default=1.2, converter=number,  # ``gain`` is MASM's key
                                   validator=schema_validator(AvoidObstacleParams))
    _ir: Reading | None = attrs.field(default=None, init=False, repr=False)
    _weights: np.ndarray = attrs.field(default=None, init=False, repr=False)
    _front: np.ndarray = attrs.field(default=None, init=False, repr=False)

    def bind(self, context: BuildContext | None) -> None:
        if context is not None:
            context.check_speeds(self, "speed")
        self._ir = _reading(context, "ir")
        left, right, self._front, _ = _side_weights(self._ir, _AVOID_PROFILE)
        self._weights = left - right

    def reset(self, rng: np.random.Generator) -> None:
        if self._ir is None:
            self.bind(None)

    def act(self, percept: Percept) -> MotorCommand:
        s = self._ir.stimulus(percept.readings["ir"])
        turn = float(self._weights @ s)
        front = float(s[self._front].max())
        if abs(turn) < 0.2 and front > 0.3:
            turn = 1.0
        forward = self.speed * (1.0 - front)
        left = np.clip(forward + self.speed * self.turn_gain * turn, -self.speed, self.speed)
        right = np.clip(forward - self.speed * self.turn_gain * turn, -self.speed, self.speed)
        return MotorCommand(float(left), float(right))


@attrs.define
class FollowLight:
    """Steer toward the brighter side; spin to search when the light is behind or not seen.
    Reads ``light`` (any ring with poses): a reading at ``dark`` (default: the dark end of its
    declared range) is no light, one at the bright end full light."""

    speed: float = attrs.field(default=60.0, converter=number,
                               validator=schema_validator(FollowLightParams))
    dark: float | None = attrs.field(default=None, converter=optional_number,
                                     validator=schema_validator(FollowLightParams))
    _light: Reading | None = attrs.field(default=None, init=False, repr=False)
    _sides: tuple = attrs.field(default=None, init=False, repr=False)

    def bind(self, context: BuildContext | None) -> None:
        if context is not None:
            context.check_speeds(self, "speed")
        light = _reading(context, "light")
        if self.dark is not None:
            bright = light.low if light.salient == "low" else light.high
            if self.dark == bright:
                raise ParameterError(f"dark must differ from the bright end {bright:g} of "
                                     "reading 'light'", key="dark")
            light = attrs.evolve(light, low=min(bright, self.dark), high=max(bright, self.dark))
        self._light = light
        left, right, _, back = _side_weights(light, _LIGHT_PROFILE)
        self._sides = (left, right, back)

    def reset(self, rng: np.random.Generator) -> None:
        if self._light is None:
            self.bind(None)

    def act(self, percept: Percept) -> MotorCommand:
        b = self._light.stimulus(percept.readings["light"])
        wl, wr, back_mask = self._sides
        left, right = float(wl @ b), float(wr @ b)
        front, back = left + right, float(b[back_mask].sum())
        if front < 1e-3 or back > front:
            return MotorCommand(self.speed * 0.5, -self.speed * 0.5)
        turn = (left - right) / front  # > 0: light on the left, turn left
        return MotorCommand(self.speed * (1.0 - turn), self.speed * (1.0 + turn)).scaled(
            1.0 / max(1.0, 1.0 + abs(turn)))
