"""What a learned or hand-written controller sees of a percept, and what it answers.

One definition serves two users, so that a policy trained in the Gymnasium environment
(``cambrain.gym``, an optional extra) runs unchanged as a ``policy`` behaviour under an
arbiter (a built-in plugin that must work without gymnasium), hence its place in the core:

- an **observation** is a dict with one array per reading the backend's spec declares
  (the reading's shape and dtype, a fresh copy: a caller may keep or change it) and
  ``battery``: the battery fraction ``battery / battery_max`` as an array of shape (1,)
  in [0, 1] (every percept carries the scenario's battery; none is a reading);
- an **action** is (left, right) wheel speeds, in ``"fraction"`` units (each in [-1, 1],
  times the spec's ``max_speed``: the symmetric, normalised range learners expect; the
  default) or in ``"mm/s"`` (each in [-max_speed, max_speed]). An action beyond the range
  is clipped to it, as learning libraries clip a policy's samples; a NaN or a wrong shape
  is refused.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import attrs
import numpy as np

from .spec import BackendSpec, Reading
from .types import MotorCommand, Percept

#: The observation key of the battery fraction.
BATTERY = "battery"
#: The units an action may be given in.
ACTION_UNITS = ("fraction", "mm/s")


def check_units(units: Any) -> str:
    """``units`` if it is one of :data:`ACTION_UNITS`; a ValueError saying which are."""
    if units not in ACTION_UNITS:
        raise ValueError(f"action_units must be one of {', '.join(map(repr, ACTION_UNITS))}, "
                         f"got {units!r}")
    return units


@attrs.frozen(eq=False)
class Field:
    """One array of an observation: ``shape``, ``low``, ``high``, numpy ``dtype``."""

    name: str
    shape: tuple[int, ...]
    low: float
    high: float
    dtype: np.dtype


def _field(reading: Reading) -> Field:
    return Field(reading.name, reading.shape, reading.low, reading.high,
                 np.dtype(reading.dtype))


@attrs.frozen(eq=False)
class ObservationLayout:
    """The fields of an observation and of an action, read from a backend's spec."""

    fields: tuple[Field, ...]
    max_speed: float
    units: str = attrs.field(default="fraction", converter=check_units)

    @classmethod
    def from_spec(cls, spec: BackendSpec, units: str = "fraction") -> ObservationLayout:
        if BATTERY in spec.reading_names:
            raise ValueError(f"the backend declares a reading called '{BATTERY}', which is "
                             "the observation's battery fraction; rename the reading")
        battery = Field(BATTERY, (1,), 0.0, 1.0, np.dtype("float64"))
        return cls((*map(_field, spec.readings), battery), spec.max_speed, units)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fields)

    @property
    def action_high(self) -> float:
        """The largest wheel speed an action may give, in the action's units."""
        return 1.0 if self.units == "fraction" else self.max_speed

    def observe(self, percept: Percept) -> dict[str, np.ndarray]:
        """One percept's observation (fresh arrays, the declared dtypes)."""
        out = {f.name: np.array(percept.readings[f.name], dtype=f.dtype)
               for f in self.fields[:-1]}
        out[BATTERY] = np.array([percept.battery_fraction], dtype=np.float64)
        return out

    def observe_batch(self, readings: Mapping[str, np.ndarray],
                      battery_fraction: np.ndarray) -> dict[str, np.ndarray]:
        """N robots' observations: ``readings[name]`` [N, *shape], fractions [N]."""
        out = {f.name: np.array(readings[f.name], dtype=f.dtype) for f in self.fields[:-1]}
        out[BATTERY] = np.asarray(battery_fraction, dtype=np.float64).reshape(-1, 1).copy()
        return out

    def wheel_speeds(self, actions: Any) -> np.ndarray:
        """Actions [..., 2] in the layout's units -> wheel speeds [..., 2] in mm/s, clipped
        to +-max_speed; a ValueError for a wrong shape or a value that is not finite."""
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"an action must be numbers (left, right), got "
                             f"{_short(actions)}") from None
        if a.ndim == 0 or a.shape[-1] != 2:
            raise ValueError(f"an action must be (left, right): shape (2,), got shape "
                             f"{a.shape}")
        if not np.isfinite(a).all():
            raise ValueError(f"an action must be finite numbers, got {_short(actions)}")
        scale = self.max_speed if self.units == "fraction" else 1.0
        return np.clip(a * scale, -self.max_speed, self.max_speed)

    def command(self, action: Any) -> MotorCommand:
        """One action -> the MotorCommand the backend is stepped with."""
        speeds = self.wheel_speeds(action)
        if speeds.shape != (2,):
            raise ValueError(f"an action must be (left, right): shape (2,), got shape "
                             f"{speeds.shape}")
        return MotorCommand(float(speeds[0]), float(speeds[1]))


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."
