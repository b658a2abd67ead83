"""The Khepera's batched backend (backend contract: :mod:`cambrain.core.batched`).

Registered as batched backend kind ``khepera``: a :class:`KheperaBatch` behind the core's
``BatchedBackend`` protocol, so that evolution tasks and assessments get it through the
registry. It declares the single backend's spec (readings ``ir`` and ``light``, wheel speeds
within ``max_speed``, the same facts); the batch is rebuilt when a reset asks for another
number of robots.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from cambrain.core.arena import Arena, Box, Circle
from cambrain.core.batched import BatchStep
from cambrain.core.spec import BackendSpec

from . import params
from .batch import KheperaBatch
from .poses import random_free_poses
from .robot import MAX_SPEED, WHEEL_BASE
from .spec import khepera_spec


class KheperaBatchedBackend:
    """N simulated Kheperas; the factory registered as batched backend kind ``khepera``."""

    def __init__(self, arena: Arena, dt: float = 0.1, seed: int = 0,
                 noise: params.Noise | Mapping[str, Any] | None = None,
                 max_speed: float = MAX_SPEED, wheel_base: float = WHEEL_BASE,
                 ir_model: str = "khepera", substeps: int | None = None,
                 physics: str = "chipmunk") -> None:
        self.arena, self.seed = arena, seed
        self._options = {"dt": dt, "noise": noise, "max_speed": max_speed,
                         "wheel_base": wheel_base, "ir_model": ir_model, "substeps": substeps,
                         "physics": physics}
        self.batch = self._make(1)  # refuses bad parameters now, not at the first reset
        self.dt = self.batch.dt
        self._spec = khepera_spec(arena.regions, self.batch.max_speed,
                                  self.batch.sensing.ir_range)
        self._regions = [(f"in_{name}", shape) for name, shape in arena.regions.items()]

    def _make(self, n: int) -> KheperaBatch:
        return KheperaBatch(self.arena, n, seed=self.seed, **self._options)

    def spec(self) -> BackendSpec:
        return self._spec

    def free_poses(self, n: int, rng: np.random.Generator,
                   clearance: float = 5.0) -> np.ndarray:
        return random_free_poses(self.arena, n, rng, clearance=clearance)

    def clearance(self, xy: np.ndarray) -> np.ndarray:
        return self.batch.world.clearance(xy)

    def reset(self, starts: np.ndarray,
              seeds: Sequence[int | np.random.SeedSequence] | None = None,
              mask: np.ndarray | None = None) -> BatchStep:
        """All robots (a new batch if N changes), or with ``mask`` ([N] bool) only those
        where it is True, the others going on untouched; the step has the reset rows."""
        starts = np.asarray(starts, float)
        n = len(starts) if starts.ndim == 2 else 0
        if n < 1:
            raise ValueError(f"starts must be an array of shape (N, 3), N >= 1; got shape "
                             f"{starts.shape}")
        if n != self.batch.n:
            if mask is not None:
                raise ValueError(f"a reset of some robots (mask=) keeps the batch's "
                                 f"{self.batch.n} robots; got {n} starts")
            self.batch = self._make(n)
        obs = self.batch.reset(starts, seeds, mask=mask)
        return self._step(obs.ir, obs.light, obs.pose, obs.collided, obs.distance_to_light,
                          obs.wheel_speeds, obs.time)

    def step(self, commands: np.ndarray) -> BatchStep:
        return self._step(*self.batch.step_arrays(commands))

    def close(self) -> None:
        """Nothing to release (a pymunk space is freed with the object)."""

    def _step(self, ir: np.ndarray, light: np.ndarray, pose: np.ndarray,
              collided: np.ndarray, distance: np.ndarray, wheels: np.ndarray,
              time: float) -> BatchStep:
        facts = {"collided": collided.astype(np.float64),
                 "distance_to_light": np.asarray(distance, np.float64),
                 "recharged": np.zeros(len(pose)),  # a batch has no battery
                 "speed_left": wheels[:, 0].copy(), "speed_right": wheels[:, 1].copy()}
        for key, shape in self._regions:
            facts[key] = _inside(shape, pose[:, 0], pose[:, 1]).astype(np.float64)
        return BatchStep({"ir": ir, "light": light}, pose, facts, time)


def _inside(shape: Any, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``shape.contains`` for many points at once (the same comparisons)."""
    if isinstance(shape, Box):
        return ((shape.x <= x) & (x <= shape.x + shape.width)
                & (shape.y <= y) & (y <= shape.y + shape.height))
    if isinstance(shape, Circle):
        return np.hypot(x - shape.x, y - shape.y) <= shape.radius
    return np.array([shape.contains(a, b) for a, b in zip(x.tolist(), y.tolist(),
                                                         strict=True)], bool)
