"""Batched sensor-to-wheel control: readings ``[P, n_inputs]`` in, wheel speeds ``[P, 2]`` out.

This is what a GA evaluates: grow a population once, then call :meth:`Controller.act`
every control step with the population's readings (from the backend's batched mode).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from cambrain.core.spec import BackendSpec, Reading

from . import kernels
from .gather import network
from .growth import Grown, grow
from .io_mapping import IOMapping, spike_trains
from .module_file import ModuleFile

if TYPE_CHECKING:
    from .mirror import Mirror

#: act_population's uniforms under deterministic coding (the kernel's argument, unread)
_NO_UNIFORMS = np.empty((0, 0, 0))


def _routes(mirror: Mirror | None, identity: np.ndarray,
            n: int) -> tuple[np.ndarray | None, int, int]:
    """``kernels.reading_steps``' routes for a module run through ``mirror`` (or not):
    (the right side's sensors, the left's, ``identity``, the mirror's permutation in one
    array, or None where the mirror's sides must be summed by numpy; the two sides'
    sizes); ``n`` inputs."""
    for name, perm in (("identity", identity), ("mirror.perm", getattr(mirror, "perm", None))):
        index = None if perm is None else np.asarray(perm)
        if index is not None and (index.shape != (n,) or not np.all((index >= 0) & (index < n))):
            raise ValueError(f"{name} must list {n} input indices in 0..{n - 1}, got {perm}")
    if mirror is None:
        return np.concatenate([identity, identity]).astype(np.int64), 0, 0
    if mirror.side_indices is None:
        return None, 0, 0
    right, left = mirror.side_indices
    return (np.concatenate([right, left, identity, mirror.perm]).astype(np.int64),
            len(right), len(left))


class Controller:
    """A grown population plus its I/O mapping; keeps signalling and rate-coding state.

    ``reading`` is the backend's declaration of the reading the inputs take (its range
    scales them) and ``max_speed`` the speed of a fully driven wheel (the backend's limit,
    ``spec.max_speed``, unless a module asks for less): both come from the backend's spec,
    so no robot's numbers are written here.
    """

    def __init__(self, grown: Grown, *, threshold: int = 2, max_speed: float | None,
                 reading: Reading | None) -> None:
        if grown.io is None:
            raise ValueError("a Controller needs a population grown with an IOMapping")
        self.io: IOMapping = grown.io
        if reading is None or max_speed is None:
            raise ValueError(f"the module's inputs take reading '{self.io.reading}': give the "
                             "controller the backend's declaration of it and its speed limit "
                             "(a scenario's backend spec)")
        if reading.name != self.io.reading:
            raise ValueError(f"the module's inputs take reading '{self.io.reading}', not "
                             f"'{reading.name}'")
        self.reading = reading
        if self.reading.size != len(self.io.inputs):
            raise ValueError(f"the module has {len(self.io.inputs)} inputs but reading "
                             f"'{self.reading.name}' has {self.reading.size} values")
        self.network = network(grown, threshold)
        self.max_speed = float(max_speed)
        if not 0 < self.max_speed < math.inf:
            raise ValueError(f"max_speed must be a number > 0, got {max_speed!r}")
        self.population = grown.population
        self.last_counts = np.zeros((self.population, self.network.n_outputs), np.int64)
        self._one_shape = (len(self.io.inputs),)  # one robot's reading
        self.reset()

    @classmethod
    def for_module(cls, module: ModuleFile, spec: BackendSpec, copies: int = 1,
                   max_speed: float | None = None) -> Controller:
        """A module file grown once and driving ``copies`` robots of the backend ``spec``
        declares (``max_speed``: default the spec's limit)."""
        grown = grow(module.chromosome, module.io, torus=module.torus)
        if copies != 1:
            grown = grown.take(np.zeros(copies, dtype=np.intp))
        return cls(grown, threshold=module.threshold,
                   max_speed=spec.max_speed if max_speed is None else max_speed,
                   reading=spec.reading(module.io.reading))

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Clear signals, accumulators and rate-coding phases; ``rng`` drives Bernoulli coding."""
        self.network.reset()
        self._phase = np.zeros((self.population, len(self.io.inputs)))
        self._phase_one = self._phase[0] if self.population else None  # act_one's, in place
        self._uniforms = np.empty((self.io.steps_per_action, len(self.io.inputs)))
        self._routes: tuple | None = None  # see _routes_for
        self._identity = np.arange(len(self.io.inputs))  # act_population's input order
        self._speed = np.full(6, np.nan)  # act_reading's speeds, and what maps counts to them
        self._rng = rng
        self.last_counts[:] = 0

    def stimulus_one(self, values: np.ndarray) -> np.ndarray:
        """``reading.stimulus`` of one robot's values ``[n_inputs]`` (a fresh array), by a
        compiled call instead of five array calls."""
        self._check_one(values)
        out = np.empty(len(self.io.inputs))
        spec = self.reading
        kernels.stimulus_of(values, spec.low, spec.high, spec.salient == "high", out)
        return out

    def act_one(self, stimulus: np.ndarray, perm: np.ndarray) -> tuple[float, float]:
        """One robot's wheel speeds (left, right) from its stimulus ``[n_inputs]`` (input i
        takes ``stimulus[perm[i]]``): :meth:`act` for a population of 1, in one compiled
        call and floats (the same spikes, counts and speeds, Bernoulli coding drawing the
        same uniforms from the same rng; ``tests/test_codi_controller_one.py``)."""
        io, net = self.io, self.network
        steps = io.steps_per_action
        if not self._compiled_one():
            return tuple(self._act_stimulus(stimulus[perm][None, :])[0].tolist())
        uniforms = None
        if io.coding == "bernoulli":  # spike_trains draws (steps, 1, n): the same numbers,
            uniforms = self._uniforms  # drawn in place (the kernel only reads them)
            self._rng.random(out=uniforms)
        counts = np.empty(net.n_outputs, np.int64)
        net.coded_step(stimulus, perm, io.input_rate, self._phase_one, steps, counts, uniforms)
        return self._speeds_one(counts, steps)

    def act_reading(self, values: np.ndarray, identity: np.ndarray,
                    mirror: Mirror | None = None) -> tuple[float, float]:
        """One robot's wheel speeds (left, right) from its raw reading ``values
        [n_inputs]``: input i takes value ``identity[i]``, or, when ``mirror`` is given
        and says the right side is the more stimulated, ``mirror.perm[i]`` with the
        wheels swapped back. That is :meth:`stimulus_one`, ``mirror.flipped_one`` and
        :meth:`act_one` in one compiled call, with the same speeds, counts and phases and
        the same uniforms drawn (``tests/test_codi_controller_one.py``); what a
        scenario's CoDi behaviour calls every step it acts (docs/performance.md).
        ``identity`` and ``mirror`` are read when first seen, keyed by the objects: pass
        new ones to change them, not the same ones edited in place."""
        self._check_one(values)
        io, net = self.io, self.network
        steps = io.steps_per_action
        bernoulli = io.coding == "bernoulli"
        routes = self._routes_for(mirror, identity)
        if routes[2] is None or not self._compiled_one():  # step by step, as act_one does
            stimulus = self.stimulus_one(values)
            if mirror is not None and mirror.flipped_one(stimulus):
                right, left = self.act_one(stimulus, mirror.perm)
                return left, right
            return self.act_one(stimulus, identity)
        if bernoulli:  # as act_one draws them
            self._rng.random(out=self._uniforms)
        counts = np.empty((1, net.n_outputs), np.int64)
        speed = self._speed_scale()
        spec = self.reading
        net.reading_step(values, spec.low, spec.high, spec.salient == "high", routes[2],
                         routes[3], routes[4], io.input_rate, self._phase_one,
                         self._uniforms, bernoulli, steps, counts, speed)
        self.last_counts = counts
        return speed.item(0), speed.item(1)

    def _routes_for(self, mirror: Mirror | None, identity: np.ndarray) -> tuple:
        """(mirror, identity, *:func:`_routes`), kept while the same objects are passed."""
        routes = self._routes
        if routes is None or routes[0] is not mirror or routes[1] is not identity:
            routes = self._routes = (mirror, identity,
                                     *_routes(mirror, identity, len(self.io.inputs)))
        return routes

    def _speed_scale(self) -> np.ndarray:
        """The kernels' speed array: [left, right, max_speed, silent, busy - silent,
        rate_full], the last four set when the speeds' mapping is first used."""
        speed, io = self._speed, self.io
        if speed.item(2) != self.max_speed:
            speed[2:] = self.max_speed, io.silent, io.busy - io.silent, io.rate_full
        return speed

    def _codable(self) -> bool:
        """Whether the kernels can code the inputs: a coding they know, and an rng for
        Bernoulli trials (else the array path says what is wrong)."""
        if self.io.coding == "bernoulli":
            return self._rng is not None
        return self.io.coding == "deterministic"

    def _compiled_one(self) -> bool:
        """Whether one robot's control step can be one compiled call: :meth:`_codable`,
        and a network ready for it (one module, no state set by hand)."""
        net = self.network
        return (self._codable() and hasattr(net, "one_step_ready")
                and net.one_step_ready(self.io.steps_per_action))

    def _check_one(self, values: np.ndarray) -> None:
        """One robot's raw reading must be an array of one value per input (the kernels
        index by it, unchecked)."""
        if getattr(values, "shape", None) != self._one_shape:
            raise ValueError(f"one robot's readings must be an array of shape "
                             f"{self._one_shape}, got {np.shape(values)}")

    def _speeds_one(self, counts: np.ndarray, steps: int) -> tuple[float, float]:
        """``IOMapping.speeds`` of one robot's output counts, in floats; the counts are
        kept as :attr:`last_counts`."""
        io = self.io
        self.last_counts = counts[None, :]
        full = io.rate_full
        left, right = counts.tolist()
        lo, span = io.silent, io.busy - io.silent
        return (self.max_speed * (lo + span * min(left / steps / full, 1.0)),
                self.max_speed * (lo + span * min(right / steps / full, 1.0)))

    def act_population(self, values: np.ndarray, mirror: Mirror | None = None) -> np.ndarray:
        """Raw readings ``values [P, n_inputs]`` -> wheel speeds ``[P, 2]``: :meth:`act`,
        or ``mirror.act(self, values)`` when ``mirror`` is given, in one compiled call
        where the engine has one (the bit-packed engine, a coding the kernel knows, an rng
        for Bernoulli trials, fewer than 8 sensors a side of the mirror), with the same
        speeds, counts, phases and uniforms drawn (``tests/test_codi_controller_population.py``);
        else by those calls. What an evolution's generation calls every step. ``mirror``
        is read when first seen, keyed by the object, as :meth:`act_reading` reads it."""
        io, net = self.io, self.network
        bernoulli = io.coding == "bernoulli"
        routes = self._routes_for(mirror, self._identity)
        ready = self._codable() and hasattr(net, "act_readings") and routes[2] is not None
        values = np.asarray(values, dtype=np.float64)
        if not ready or values.shape != self._phase.shape:  # there, act says what is wrong
            return self.act(values) if mirror is None else mirror.act(self, values)
        steps = io.steps_per_action
        uniforms = _NO_UNIFORMS
        if bernoulli:  # the kernel reads them unchecked
            uniforms = np.asarray(self._rng.random((steps, *self._phase.shape)), np.float64)
            if uniforms.shape != (steps, *self._phase.shape):
                raise ValueError(f"the rng gave uniforms of shape {uniforms.shape}, not "
                                 f"{(steps, *self._phase.shape)}")
        speed = self._speed_scale()
        counts = np.empty((self.population, net.n_outputs), np.int64)
        speeds = np.empty((self.population, 2))
        spec = self.reading
        net.act_readings(values, spec.low, spec.high, spec.salient == "high", routes[2],
                         routes[3], routes[4], io.input_rate, self._phase, uniforms,
                         bernoulli, steps, speed[2:], counts, speeds)
        self.last_counts = counts
        return speeds

    def act(self, readings: np.ndarray) -> np.ndarray:
        """Raw readings ``[P, n_inputs]`` (in the declared reading's range) -> speeds ``[P, 2]``."""
        r = np.asarray(readings, dtype=np.float64)
        if r.shape != self._phase.shape:
            raise ValueError(f"readings must have shape {self._phase.shape}, got {r.shape}")
        return self._act_stimulus(self.reading.stimulus(r))

    def _act_stimulus(self, stimulus: np.ndarray) -> np.ndarray:
        io = self.io
        spikes = spike_trains(stimulus, self._phase, io.steps_per_action,
                              io.input_rate, io.coding, self._rng)
        fired = self.network.step(io.steps_per_action, spikes)
        self.last_counts = fired.sum(axis=0)
        return io.speeds(self.last_counts, self.max_speed)

