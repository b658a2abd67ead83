"""Run metrics, computed in one place from what the backend declares.

:class:`RunMetrics` watches every step of a run and writes the metric fields of
:class:`~cambrain.core.types.RunResult`: ``distance`` (mm, from the ground-truth pose),
``battery_min``/``battery_mean``/``battery_final`` (from ``Percept.battery``) and the
counters that the backend's facts feed (:class:`~cambrain.core.spec.Fact`):

- ``counts``: episodes in which the fact is on. The Khepera's ``collided`` feeds
  ``collisions`` (a stretch of steps in contact counts once); its ``recharged`` feeds
  ``recharges`` with ``within = "in_recharge_area"``: one count per visit to the charger
  (a stretch of steps with the robot inside the recharge region) in which the battery
  received charge at least once, however many separate charging steps the visit held.
- ``steps``: steps in which the fact is on (``recharged`` feeds ``charging_steps``).

A backend that does not declare such a fact leaves its counter at 0; the loop itself knows
no fact by name.
"""

from __future__ import annotations

import math

import attrs

from .spec import BackendSpec, Fact
from .types import Percept, RunResult

#: The RunResult fields a fact may count.
COUNTERS = tuple(f.name for f in attrs.fields(RunResult)
                 if f.type in (int, "int") and f.name not in ("steps", "seed"))


def recharged_fact(meaning: str, region_fact: str | None) -> Fact:
    """The ``recharged`` fact every battery-model backend declares (battery added this
    step): it feeds ``recharges`` (visits to the charger that refilled the battery, a visit
    being a stretch of steps in which ``region_fact`` is on) and ``charging_steps``.
    ``region_fact``: the backend's ``in_<recharge region>`` fact, or None if it has none
    (then a visit is a stretch of consecutive charging steps)."""
    return Fact("recharged", "battery", meaning, counts="recharges", steps="charging_steps",
                within=region_fact)


@attrs.define
class _Episodes:
    """One ``counts`` counter: has the episode going on been counted yet."""

    fact: str
    within: str
    counter: str
    counted: bool = False


class RunMetrics:
    """Per-run accumulator; ``start(percept)`` at reset, ``step(percept)`` after each step."""

    def __init__(self, spec: BackendSpec) -> None:
        declared = set(spec.fact_names)
        episodes, steps = [], []
        for fact in spec.facts:
            for counter in (fact.counts, fact.steps):
                if counter is not None and counter not in COUNTERS:
                    raise ValueError(f"fact '{fact.name}' counts '{counter}', which is not a "
                                     f"counter of RunResult (one of: {', '.join(COUNTERS)})")
            if fact.within is not None and fact.within not in declared:
                raise ValueError(f"fact '{fact.name}' counts episodes within "
                                 f"'{fact.within}', which the backend does not declare")
            if fact.counts:
                episodes.append(_Episodes(fact.name, fact.within or fact.name, fact.counts))
            if fact.steps:
                steps.append((fact.name, fact.steps))
        self._episodes = tuple(episodes)
        self._steps = tuple(steps)
        self._counts = dict.fromkeys([e.counter for e in episodes] +
                                     [c for _, c in steps], 0)
        self._x = self._y = 0.0
        self.distance = 0.0
        self.battery_min = math.inf
        self.battery_mean = 0.0
        self.battery_final = 0.0
        self.steps = 0

    def start(self, percept: Percept) -> None:
        self._x, self._y = percept.pose.x, percept.pose.y

    def step(self, percept: Percept) -> None:
        info, counts = percept.info, self._counts
        for e in self._episodes:
            on = info.get(e.fact, 0.0) > 0
            if not (on or info.get(e.within, 0.0) > 0):  # no episode (any more)
                e.counted = False
            elif on and not e.counted:
                counts[e.counter] += 1
                e.counted = True
        for fact, counter in self._steps:
            if info.get(fact, 0.0) > 0:
                counts[counter] += 1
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
