"""``Veer``: turn away from the side whose range reading ahead is the shortest.

It reads the range reading the backend declares (any reading of distances with sensor
poses, ``salient = "low"``), so it knows nothing of the pointbot's 16 rays: the side of a
ray is the sign of its declared axis angle.
"""

from __future__ import annotations

import attrs
import numpy as np

from cambrain.core import BuildContext, MotorCommand, Params, Percept
from cambrain.core.converters import number
from cambrain.core.validation import Number, Text


class VeerParams(Params):
    speed: Number(-1e5, 1e5, description="mm/s, within the backend's max_speed") = 60.0
    reading: Text = "range"


@attrs.define
class Veer:
    """Spin away from the nearer side at ``speed`` (mm/s); ``reading`` names the ranges."""

    speed: float = attrs.field(default=60.0, converter=number)
    reading: str = "range"
    _side: np.ndarray | None = attrs.field(default=None, init=False, repr=False)
    _ahead: np.ndarray | None = attrs.field(default=None, init=False, repr=False)

    def bind(self, context: BuildContext) -> None:
        context.check_speeds(self, "speed")
        reading = context.reading(self.reading)
        if reading is None or reading.poses is None:
            raise ValueError(f"reading '{self.reading}' must declare sensor poses")
        axis = (reading.poses[:, 2] + 180.0) % 360.0 - 180.0
        self._side = np.sign(axis)  # +1 left, -1 right, 0 straight ahead or behind
        self._ahead = np.flatnonzero(np.abs(axis) <= 90.0)
        if not len(self._ahead):
            raise ValueError(f"reading '{self.reading}' has no sensor looking ahead")

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def act(self, percept: Percept) -> MotorCommand:
        ranges = percept.readings[self.reading][self._ahead]
        nearest = int(self._ahead[np.argmin(ranges)])
        turn = -1.0 if self._side[nearest] >= 0 else 1.0  # obstacle left (or ahead): right
        return MotorCommand(-turn * self.speed, turn * self.speed)
