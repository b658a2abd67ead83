"""Run metrics, computed in one place from what the backend declares.

:class:`RunMetrics` watches every step of a run and writes the metric fields of
:class:`~cambrain.core.types.RunResult`: ``distance`` (mm, from the ground-truth pose),
``battery_min``/``battery_mean``/``battery_final`` (from ``Percept.battery``) and one counter
per fact that the backend's spec marks with ``counts`` (the Khepera's ``collided`` feeds
``collisions``, its ``recharged`` feeds ``recharges``): the counter grows each step the fact
turns on (was <= 0 the step before, is > 0 now). A backend that does not declare such a fact
leaves its counter at 0; the loop itself knows no fact by name.
"""

from __future__ import annotations

import math

import attrs

from .spec import BackendSpec
from .types import Percept, RunResult

#: The RunResult fields a fact may count.
COUNTERS = tuple(f.name for f in attrs.fields(RunResult)
                 if f.type in (int, "int") and f.name not in ("steps", "seed"))


class RunMetrics:
    """Per-run accumulator; ``start(percept)`` at reset, ``step(percept)`` after each step."""

    def __init__(self, spec: BackendSpec) -> None:
        counted = spec.counted()
        for fact, counter in counted.items():
            if counter not in COUNTERS:
                raise ValueError(f"fact '{fact}' counts '{counter}', which is not a counter "
                                 f"of RunResult")
        self._counted = tuple(counted.items())
        self._was = dict.fromkeys(counted, False)
        self._counts = dict.fromkeys(counted.values(), 0)
        self._x = self._y = 0.0
        self.distance = 0.0
        self.battery_min = math.inf
        self.battery_mean = 0.0
        self.battery_final = 0.0
        self.steps = 0

    def start(self, percept: Percept) -> None:
        self._x, self._y = percept.pose.x, percept.pose.y

    def step(self, percept: Percept) -> None:
        info, was, counts = percept.info, self._was, self._counts
        for fact, counter in self._counted:
            on = info.get(fact, 0.0) > 0
            if on and not was[fact]:
                counts[counter] += 1
            was[fact] = on
        pose = percept.pose
        self.distance += math.hypot(pose.x - self._x, pose.y - self._y)
        self._x, self._y = pose.x, pose.y
        battery = percept.battery
        self.steps += 1
        if battery < self.battery_min:
            self.battery_min = battery
        self.battery_final = battery
        # a running mean stays finite where a sum of large batteries would overflow
        self.battery_mean += (battery - self.battery_mean) / self.steps

    def write(self, result: RunResult) -> None:
        """Copy the metrics into ``result`` (any time: a stopped run keeps its partial counts)."""
        for counter, n in self._counts.items():
            setattr(result, counter, n)
        result.distance = self.distance
        result.battery_min = self.battery_min
        result.battery_mean = self.battery_mean
        result.battery_final = self.battery_final
