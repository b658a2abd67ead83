"""N robots of one scenario, reset one by one and stepped together: what the vector env steps.

Two ways to have them, with one interface (:class:`Fleet`): the scenario's batched backend
(:class:`cambrain.gym.batched.BatchedFleet`), or, for a backend without a batched form,
N single backends in lockstep (:class:`LockstepFleet`).

Either way robot i depends only on its start, its commands and its seed, so robot i of a
fleet equals the single environment reset with the same seed (the batched backend
guarantees this of its robots).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import attrs
import numpy as np

from cambrain.core import Backend, MotorCommand
from cambrain.core.interfaces import Closable
from cambrain.core.types import Percept


@attrs.frozen(eq=False)
class FleetStep:
    """What M robots sense: readings [M, *shape], battery fraction [M], facts [M],
    alive [M] bool, pose [M, 3] (x, y mm, heading rad), time [M] s."""

    readings: dict[str, np.ndarray]
    battery: np.ndarray
    facts: dict[str, np.ndarray]
    alive: np.ndarray
    pose: np.ndarray
    time: np.ndarray


class Fleet(Protocol):
    n: int

    def reset(self, mask: np.ndarray, seeds: Sequence[int]) -> FleetStep:
        """Reset the robots where ``mask`` [N] is True with ``seeds`` (one per such robot,
        in order); returns their first observation (M rows)."""

    def step(self, commands: np.ndarray, mask: np.ndarray) -> FleetStep:
        """Drive the robots where ``mask`` is True with ``commands`` [N, 2] (mm/s); returns
        N rows (the rows of the robots not driven are meaningless: the caller resets them)."""

    def close(self) -> None: ...


def _stack(percepts: Sequence[Percept], alive: Sequence[bool]) -> FleetStep:
    return FleetStep(
        readings={k: np.stack([p.readings[k] for p in percepts]) for k in percepts[0].readings},
        battery=np.array([p.battery_fraction for p in percepts]),
        facts={k: np.array([p.info[k] for p in percepts], dtype=np.float64)
               for k in percepts[0].info},
        alive=np.array(alive, dtype=bool),
        pose=np.array([[p.pose.x, p.pose.y, p.pose.heading] for p in percepts]),
        time=np.array([p.time for p in percepts]))


class LockstepFleet:
    """N single backends stepped one after the other in each call."""

    def __init__(self, backends: Sequence[Backend]) -> None:
        self.backends = list(backends)
        self.n = len(self.backends)
        self._last: list[Percept | None] = [None] * self.n

    def reset(self, mask: np.ndarray, seeds: Sequence[int]) -> FleetStep:
        idx = np.flatnonzero(mask)
        for i, seed in zip(idx, seeds, strict=True):
            self._last[i] = self.backends[i].reset(int(seed))
        return self._gather(idx)

    def step(self, commands: np.ndarray, mask: np.ndarray) -> FleetStep:
        for i in np.flatnonzero(mask):
            left, right = commands[i]
            self._last[i] = self.backends[i].step(MotorCommand(left, right))
        return self._gather(np.arange(self.n))

    def _gather(self, idx: np.ndarray) -> FleetStep:
        return _stack([self._last[i] for i in idx], [self.backends[i].alive for i in idx])

    def close(self) -> None:
        for b in self.backends:
            if isinstance(b, Closable):
                b.close()
