"""A batched backend (the backend contract's N-robot form) as a fleet, with the core's battery.

The backend's batched form is found in the registry (category ``batched_backends``, under
the single backend's kind). A batch has no battery (energy belongs to the core), so the
fleet keeps one core :class:`~cambrain.core.battery.Battery` per robot and runs it as a
single backend does: each step costs, and a robot stopped inside the battery's region
recharges; the spec's ``recharged`` fact, if it declares one, reports what was added.

A vector environment resets each robot when its episode ends, so the batch must reset some
of its robots and leave the others' state and noise alone: ``reset(starts, seeds,
mask=)``. A batch without it is not used (the vector env steps single backends instead).
"""

from __future__ import annotations

import inspect
from collections.abc import Sequence
from typing import Any

import numpy as np

from cambrain.core import Registry, Scenario
from cambrain.core.battery import Battery, stopped
from cambrain.core.interfaces import Closable

from .fleet import FleetStep

#: The fact a batched fleet fills from its battery model, if the spec declares it.
RECHARGED = "recharged"


def takes_mask(batch: Any) -> bool:
    """Whether a batched backend can reset some of its robots (``reset(..., mask=)``)."""
    try:
        return "mask" in inspect.signature(batch.reset).parameters
    except (TypeError, ValueError):
        return False


class BatchedFleet:
    """A batched backend of N robots, with the core's battery per robot."""

    def __init__(self, batch: Any, scenario: Scenario, n: int) -> None:
        self.batch, self.n = batch, n
        robot = scenario.robot
        self.start = np.tile([robot.x, robot.y, robot.heading], (n, 1))
        self.batteries = [Battery(robot.battery) for _ in range(n)]
        self.region = scenario.arena.regions.get(robot.battery.region)
        self.fill_recharged = RECHARGED in batch.spec().fact_names
        self._seeds = [0] * n
        self._t0 = np.zeros(n)

    def reset(self, mask: np.ndarray, seeds: Sequence[int]) -> FleetStep:
        idx = np.flatnonzero(mask)
        for i, seed in zip(idx, seeds, strict=True):
            self._seeds[i] = int(seed)
            self.batteries[i].reset()
        if len(idx) == self.n:
            step = self.batch.reset(self.start, list(self._seeds))
        else:
            step = self.batch.reset(self.start, list(self._seeds), mask=mask)
        every = len(step.pose) == self.n  # all N rows, or the M reset ones
        self._t0[idx] = step.time
        return self._convert(step, idx if every else slice(None), idx, np.zeros(len(idx)))

    def step(self, commands: np.ndarray, mask: np.ndarray) -> FleetStep:
        step = self.batch.step(np.where(mask[:, None], commands, 0.0))
        recharged = np.zeros(self.n)
        for i in np.flatnonzero(mask):
            x, y = step.pose[i, :2].tolist()
            inside = self.region is not None and self.region.contains(x, y)
            recharged[i] = self.batteries[i].step(stopped(*commands[i].tolist()), inside)
        every = np.arange(self.n)
        return self._convert(step, every, every, recharged)

    def _convert(self, step: Any, rows: Any, idx: np.ndarray,
                 recharged: np.ndarray) -> FleetStep:
        facts = {k: np.array(v[rows], dtype=np.float64) for k, v in step.facts.items()}
        if self.fill_recharged:
            facts[RECHARGED] = recharged
        batteries = [self.batteries[i] for i in idx]
        return FleetStep(
            readings={k: np.array(v[rows]) for k, v in step.readings.items()},
            battery=np.array([b.level / b.spec.max if b.spec.max > 0 else 0.0
                              for b in batteries]),
            facts=facts, alive=np.array([b.alive for b in batteries], dtype=bool),
            pose=np.array(step.pose[rows], dtype=np.float64),
            time=float(step.time) - self._t0[idx])

    def close(self) -> None:
        if isinstance(self.batch, Closable):
            self.batch.close()


def batched_backend(scenario: Scenario, registry: Registry) -> Any | None:
    """The scenario's backend in its batched form, if a plugin registers one for its kind
    (registry category ``batched_backends``); None otherwise."""
    kind = scenario.backend.kind
    if kind not in registry.known("batched_backends"):
        return None
    factory = registry.factory("batched_backends", kind)
    return factory(arena=scenario.arena, dt=scenario.dt, seed=scenario.seed,
                   **scenario.backend.params)
