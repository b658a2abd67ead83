"""Built-in goal kinds: real-valued motivations computed from the percept."""

from __future__ import annotations

import attrs

from cambrain.core import Params, Percept
from cambrain.core.converters import number
from cambrain.core.limits import MAX_PARAMETER
from cambrain.core.validation import Number

Strength = Number(0.0, MAX_PARAMETER)


class BatteryDeficitParams(Params):
    scale: Strength = 1.0


class BatteryBelowGoalParams(Params):
    fraction: Number(0.0, 1.0, description="of the battery's capacity")
    scale: Number(-MAX_PARAMETER, MAX_PARAMETER) = 1.0


class ConstantParams(Params):
    strength: Strength


@attrs.frozen
class BatteryDeficit:
    """The paper's "Full battery": c = (m - n) / m, stronger the emptier the battery."""

    scale: float = attrs.field(default=1.0, converter=number)

    def __attrs_post_init__(self) -> None:
        if self.scale < 0:
            raise ValueError(f"scale must be >= 0, got {self.scale}")

    def strength(self, percept: Percept) -> float:
        m, n = percept.battery_max, percept.battery
        return self.scale * max(m - n, 0.0) / m if m > 0 else 0.0


@attrs.frozen
class BatteryBelowGoal:
    """The paper's "Not zero battery": full strength once the battery falls below a fraction."""

    fraction: float = attrs.field(converter=number)
    scale: float = attrs.field(default=1.0, converter=number)

    def __attrs_post_init__(self) -> None:
        if not 0.0 <= self.fraction <= 1.0:
            raise ValueError(f"fraction must be in [0, 1], got {self.fraction}")

    def strength(self, percept: Percept) -> float:
        return self.scale if percept.battery_fraction < self.fraction else 0.0


@attrs.frozen
class Constant:
    """A goal of fixed strength (a standing motivation, e.g. to explore)."""

    strength_: float = attrs.field(alias="strength", converter=number)

    def __attrs_post_init__(self) -> None:
        if not self.strength_ >= 0:
            raise ValueError(f"strength must be >= 0, got {self.strength_}")

    def strength(self, percept: Percept) -> float:
        return self.strength_
