"""Batched sensor-to-wheel control: readings ``[P, 8]`` in, wheel speeds ``[P, 2]`` out.

This is what a GA evaluates: grow a population once, then call :meth:`Controller.act`
every control step with the population's readings (from the backend's batched mode).
"""

from __future__ import annotations

import numpy as np

from .gather import network
from .growth import Grown, grow
from .io_mapping import IOMapping, spike_trains
from .module_file import ModuleFile


class Controller:
    """A grown population plus its I/O mapping; keeps signalling and rate-coding state."""

    def __init__(self, grown: Grown, *, threshold: int = 2, max_speed: float = 80.0) -> None:
        if grown.io is None:
            raise ValueError("a Controller needs a population grown with an IOMapping")
        self.io: IOMapping = grown.io
        self.network = network(grown, threshold)
        self.max_speed = float(max_speed)
        self.population = grown.population
        self.last_counts = np.zeros((self.population, self.network.n_outputs), np.int64)
        self.reset()

    @classmethod
    def for_module(cls, module: ModuleFile, copies: int = 1,
                   max_speed: float = 80.0) -> Controller:
        """A module file grown once and driving ``copies`` robots."""
        grown = grow(module.chromosome, module.io, torus=module.torus)
        if copies != 1:
            grown = grown.take(np.zeros(copies, dtype=np.intp))
        return cls(grown, threshold=module.threshold, max_speed=max_speed)

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Clear signals, accumulators and rate-coding phases; ``rng`` drives Bernoulli coding."""
        self.network.reset()
        self._phase = np.zeros((self.population, len(self.io.inputs)))
        self._rng = rng
        self.last_counts[:] = 0

    def act(self, readings: np.ndarray) -> np.ndarray:
        """Raw readings ``[P, n_inputs]`` (IR 0..1023 or light 50..500) -> speeds ``[P, 2]``."""
        r = np.asarray(readings, dtype=np.float64)
        if r.shape != self._phase.shape:
            raise ValueError(f"readings must have shape {self._phase.shape}, got {r.shape}")
        io = self.io
        spikes = spike_trains(io.stimulus(r), self._phase, io.steps_per_action,
                              io.input_rate, io.coding, self._rng)
        fired = self.network.step(io.steps_per_action, spikes)
        self.last_counts = fired.sum(axis=0)
        return io.speeds(self.last_counts, self.max_speed)
