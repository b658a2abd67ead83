"""What a backend declares about itself, in the spirit of Gymnasium's spaces.

A backend's :class:`BackendSpec` says what its percepts hold and what commands it takes, so
that everything downstream (propositions, modules, arbiters, logging, the checks at
``cambrain check``, a future Gymnasium environment) reads limits and shapes from it instead
of knowing the robot:

- ``readings``: one :class:`Reading` per named array of ``Percept.readings`` (name, shape,
  low, high, dtype, unit, which end is the strong stimulus, sensor poses if it has them).
  A reading maps directly onto ``gymnasium.spaces.Box(low, high, shape, dtype)``.
- ``action``: the wheel-speed limits (:class:`Action`), ``Box(-max_speed, max_speed, (2,))``.
- ``facts``: the keys of ``Percept.info`` (:class:`Fact`: unit and meaning); a fact may feed
  run metrics (``counts = "collisions"``: the run counts the episodes in which it is on;
  ``steps = "charging_steps"``: the run counts the steps in which it is on).
- ``geometry``: the keys of ``geometry()`` with their meaning (:class:`GeometryKey`).

The battery is not a reading: energy belongs to the core (the scenario's ``[robot.battery]``,
the ``battery_empty`` stop, battery goals), so every percept carries ``battery`` and
``battery_max`` (units of the scenario's battery) and no backend declares them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, Literal

import attrs
import numpy as np


def _poses(value: Any) -> np.ndarray | None:
    if value is None:
        return None
    arr = np.array(value, dtype=float).reshape(-1, 3)
    arr.setflags(write=False)
    return arr


def _shape(value: Any) -> tuple[int, ...]:
    return tuple(int(v) for v in (value if isinstance(value, Sequence) else (value,)))


@attrs.frozen(eq=False)
class Reading:
    """One named sensor array of ``Percept.readings``.

    ``shape``: the array's shape (``(8,)`` for a ring of 8 sensors); ``low``/``high``: the
    range every element stays in; ``dtype``: numpy dtype name; ``unit``: what a value
    measures (``"adc"`` for raw converter counts, ``"mm"``...); ``salient``: which end of
    the range is the strong stimulus (``"high"``: a close obstacle reads high, ``"low"``: a
    bright lamp reads low), so that a module can scale any reading to a stimulus in [0, 1];
    ``poses``: ``[n, 3]`` x forward, y left (mm), axis (degrees CCW) of each sensor in the
    robot frame, or None; ``reach``: how far a sensor sees (mm), or None.
    """

    name: str
    shape: tuple[int, ...] = attrs.field(converter=_shape)
    low: float = attrs.field(converter=float)
    high: float = attrs.field(converter=float)
    dtype: str = "float64"
    unit: str = ""
    description: str = ""
    salient: Literal["high", "low"] = "high"
    poses: np.ndarray | None = attrs.field(default=None, converter=_poses)
    reach: float | None = None

    def __attrs_post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"a reading's name must be an identifier, got {self.name!r}")
        if not self.low < self.high:
            raise ValueError(f"reading '{self.name}': low {self.low} must be < high {self.high}")
        if self.salient not in ("high", "low"):
            raise ValueError(f"reading '{self.name}': salient must be 'high' or 'low'")
        if self.poses is not None and len(self.poses) != self.size:
            raise ValueError(f"reading '{self.name}': {len(self.poses)} poses for "
                             f"{self.size} values")

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    def stimulus(self, values: np.ndarray) -> np.ndarray:
        """Values -> [0, 1], 1 at the salient end of the range."""
        v = np.asarray(values, dtype=np.float64)
        span = self.high - self.low
        r = (v - self.low) / span if self.salient == "high" else (self.high - v) / span
        return np.clip(r, 0.0, 1.0)

    def check_bound(self, value: float, what: str = "bound") -> None:
        """Refuse a threshold the reading can never cross (outside [low, high])."""
        if not self.low <= value <= self.high:
            raise ValueError(f"{what} {value:g} is outside reading '{self.name}''s range "
                             f"{self.low:g}..{self.high:g} {self.unit}".rstrip())


@attrs.frozen
class Action:
    """Wheel speeds in mm/s, each in [-max_speed, max_speed]."""

    max_speed: float = attrs.field(converter=float)
    unit: str = "mm/s"

    def __attrs_post_init__(self) -> None:
        if not self.max_speed > 0:
            raise ValueError(f"max_speed must be > 0, got {self.max_speed}")

    @property
    def low(self) -> np.ndarray:
        return np.full(2, -self.max_speed)

    @property
    def high(self) -> np.ndarray:
        return np.full(2, self.max_speed)


@attrs.frozen
class Fact:
    """A key of ``Percept.info``: a float, with its unit and meaning.

    ``counts``: the name of a ``RunResult`` counter that counts the episodes in which this
    fact is on (> 0), e.g. ``"collisions"`` for ``collided``; None for none. An episode is a
    stretch of consecutive steps in which this fact is on, or, with ``within``, in which
    the fact named ``within`` is on (``recharged`` within ``in_recharge_area``: a visit to
    the charger counts once however often it charged during the visit).
    ``steps``: the name of a ``RunResult`` counter that counts the steps in which this fact
    is on (``charging_steps`` for ``recharged``); None for none.
    """

    name: str
    unit: str = ""
    meaning: str = ""
    counts: str | None = None
    steps: str | None = None
    within: str | None = None


@attrs.frozen
class GeometryKey:
    """A key of the backend's ``geometry()`` and what its value is."""

    name: str
    meaning: str


#: The keys of ``geometry()`` the core and the rerun plugin understand; a backend declares
#: those it has (and may add its own).
STANDARD_GEOMETRY = {
    "walls": GeometryKey("walls", "list of [x0, y0, x1, y1] wall segments, mm (arena frame)"),
    "robot_radius": GeometryKey("robot_radius", "radius of the robot's round body, mm"),
    "wheel_base": GeometryKey("wheel_base", "distance between the wheels, mm"),
}


@attrs.frozen(eq=False)
class BackendSpec:
    """Everything a backend declares: readings, action, facts and geometry keys."""

    readings: tuple[Reading, ...] = attrs.field(converter=tuple)
    action: Action
    facts: tuple[Fact, ...] = attrs.field(default=(), converter=tuple)
    geometry: tuple[GeometryKey, ...] = attrs.field(default=(), converter=tuple)

    def __attrs_post_init__(self) -> None:
        for what, items in (("reading", self.readings), ("fact", self.facts),
                            ("geometry key", self.geometry)):
            names = [i.name for i in items]
            if len(set(names)) != len(names):
                raise ValueError(f"a backend spec names a {what} twice: {names}")

    @property
    def max_speed(self) -> float:
        return self.action.max_speed

    @property
    def reading_names(self) -> tuple[str, ...]:
        return tuple(r.name for r in self.readings)

    @property
    def fact_names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.facts)

    def reading(self, name: str) -> Reading:
        """The reading called ``name``; a ValueError naming the known ones if there is none."""
        for r in self.readings:
            if r.name == name:
                return r
        known = ", ".join(self.reading_names) or "none"
        raise ValueError(f"reading '{name}' is not declared by the backend (it has: {known})")

    def fact(self, name: str) -> Fact | None:
        return next((f for f in self.facts if f.name == name), None)

    def counted(self) -> Mapping[str, str]:
        """fact name -> RunResult counter, for the facts that feed a run metric."""
        return {f.name: f.counts for f in self.facts if f.counts}
