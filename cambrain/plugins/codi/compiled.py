"""The signalling engine a run uses: :class:`~.gather.GatherNetwork`'s rule and state,
stepped by the compiled kernel of :mod:`.kernels`.

The gather engine stays the reference (it is what ``tests/test_codi_gather.py`` compares
with the bit-packed one, and this with both). After ``set_state`` the first step is the
gather engine's, because a state set by hand may put codes or accumulators on cells the
compiled lists never visit (blank cells, which one step silences).
"""

from __future__ import annotations

import numpy as np

from . import kernels
from .gather import GatherNetwork
from .growth import Grown
from .kernels import compressed
from .signalling import ACC_FLOOR, checked_spikes


class CompiledNetwork(GatherNetwork):
    """A grown population stepped by one compiled call per ``step(n)``; the API of ``Network``."""

    def __init__(self, grown: Grown, threshold: int = 2) -> None:
        super().__init__(grown, threshold)
        self._one_key: int | None = None  # see _one_buffers
        self._flat_views: tuple[np.ndarray, ...] | None = None  # see _flat
        P, N = self.population, self._n
        cell_base = (np.arange(P) * (N + 1))[:, None]
        silent = np.repeat(cell_base[:, 0] + N, N)
        flat_cell = (cell_base + np.arange(N)).reshape(-1)  # cell (acc) index -> code index
        relay, relay_ptr, relay_src = compressed(self._cell_src.reshape(P * N, -1), silent)
        rows, ptr, neuron_src = compressed(self._neuron_src.reshape(P * N, -1), silent)
        neurons = np.flatnonzero(self._neuron_code.reshape(-1))  # every neuron, even unwired
        listened = np.zeros(P * N, np.intp)
        listened[rows] = np.diff(ptr)
        neuron_ptr = np.zeros(len(neurons) + 1, np.intp)
        np.cumsum(listened[neurons], out=neuron_ptr[1:])
        # rows are ascending and a subset of neurons: their sources stay in the same order
        if self.grown.io is not None:
            self._in_flat = (cell_base + self._in).reshape(-1)
            out_flat = (cell_base + self._out).reshape(-1)
            in_code = self._in_code.reshape(-1)
        else:
            self._in_flat = out_flat = np.zeros(0, np.intp)
            in_code = np.zeros(0, np.uint8)
        degree = np.diff(relay_ptr)
        single = degree == 1  # relays that copy one neighbour's code
        many_ptr = np.zeros(np.count_nonzero(~single) + 1, np.intp)
        np.cumsum(degree[~single], out=many_ptr[1:])
        owner = np.repeat(np.arange(len(relay)), degree)  # the relay of each source
        # in the order of kernels.ONE ... OUTPUTS
        parts = [flat_cell[relay[single]], relay_src[relay_ptr[:-1][single]],
                 flat_cell[relay[~single]], many_ptr, relay_src[~single[owner]],
                 flat_cell[neurons], neurons, neuron_ptr, neuron_src, self._in_flat, out_flat]
        self._wo = np.zeros(len(parts) + 1, np.int64)
        np.cumsum([len(p) for p in parts], out=self._wo[1:])
        self._wiring = np.concatenate(parts).astype(np.int64)
        self._codes = np.concatenate([self._neuron_code.reshape(-1)[neurons], in_code,
                                      np.zeros(len(relay) + len(neurons), np.uint8)])

    def reset(self) -> None:
        super().reset()
        self._dirty = False

    def set_state(self, excitatory: np.ndarray | None = None,
                  inhibitory: np.ndarray | None = None,
                  accumulators: np.ndarray | None = None) -> None:
        super().set_state(excitatory, inhibitory, accumulators)
        self._dirty = True

    def one_step_ready(self, n: int) -> bool:
        """Whether :meth:`coded_step` can run ``n`` steps: one module, not set by hand."""
        return self.population == 1 and not self._dirty and self.grown.io is not None \
            and n >= 1

    def coded_step(self, stimulus: np.ndarray, perm: np.ndarray, rate: float,
                   phase: np.ndarray, n: int, counts: np.ndarray,
                   uniforms: np.ndarray | None = None) -> bool:
        """One module's control step in one compiled call: ``stimulus[perm]`` rate-coded
        deterministically (``phase`` [n_in] updated in place), or by Bernoulli trials
        against ``uniforms`` [n, n_in] when given; ``n`` steps, the outputs' spike counts
        into ``counts``; the same as ``spike_trains`` then :meth:`step`.
        False (nothing done) where that path must run instead: a population other
        than 1, or a state set by hand (whose first step is the gather engine's)."""
        if not self.one_step_ready(n):
            return False
        spikes, out, code, acc = self._one_buffers(n)
        if uniforms is None:
            kernels.coded_steps(stimulus, perm, rate, phase, spikes, code, acc, self._wiring,
                                self._wo, self._codes, out, self.threshold, ACC_FLOOR, counts)
        else:
            kernels.drawn_steps(stimulus, perm, rate, uniforms, spikes, code, acc,
                                self._wiring, self._wo, self._codes, out, self.threshold,
                                ACC_FLOOR, counts)
        return True

    def reading_step(self, values: np.ndarray, low: float, high: float, high_salient: bool,
                     routes: np.ndarray, n_right: int, n_left: int, rate: float,
                     phase: np.ndarray, uniforms: np.ndarray, bernoulli: bool, n: int,
                     counts: np.ndarray, speed: np.ndarray) -> bool:
        """:meth:`coded_step` from a raw reading and on to the wheel speeds, by
        :func:`.kernels.reading_steps` (see it for ``routes``, the mirror's sides and the
        two permutations, and ``speed``): the stimulus, the side test, the coding
        (``uniforms`` [n, n_in] when ``bernoulli``, else ``phase`` updated in place), ``n``
        steps, the counts [1, n_out] and the speeds. Returns whether the inputs were taken
        through the mirror. Only where :meth:`one_step_ready` says so."""
        code, acc = self._flat()
        return kernels.reading_steps(values, low, high, high_salient, routes, n_right,
                                     n_left, rate, phase, uniforms, bernoulli, n, code, acc,
                                     self._wiring, self._wo, self._codes, self.threshold,
                                     ACC_FLOOR, counts, speed)

    def _flat(self) -> tuple[np.ndarray, np.ndarray]:
        """Flat views of the codes and accumulators, made again when a reset or
        ``set_state`` replaces the arrays."""
        code, acc, views = self._code, self._acc, self._flat_views
        if views is None or views[0] is not code or views[1] is not acc:
            views = self._flat_views = (code, acc, code.reshape(-1), acc.reshape(-1))
        return views[2], views[3]

    def _one_buffers(self, n: int) -> tuple[np.ndarray, ...]:
        """coded_step's scratch for ``n`` steps, made again only when ``n`` changes (a
        run's module calls it every time it acts), and the flat views of :meth:`_flat`."""
        if self._one_key != n:
            self._one = (np.empty((n, len(self._in_flat)), bool),
                         np.empty((n, self.n_outputs), bool))
            self._one_key = n
        return (*self._one, *self._flat())

    def step(self, n: int = 1, inputs: np.ndarray | None = None) -> np.ndarray:
        """``n`` synchronous steps; ``inputs`` ``bool [n, P, n_in]`` or None (silent);
        returns ``bool [n, P, n_out]``, which output neurons fired at each step."""
        P = self.population
        out = np.empty((n, P, self.n_outputs), bool)
        if inputs is not None:
            spikes = checked_spikes(inputs, n, P, self.n_inputs, self.grown.io is not None)
        if not n:
            return out
        if self._dirty:
            out[0] = GatherNetwork.step(self, 1, None if inputs is None else spikes[:1])[0]
            self._dirty = False
            if n == 1:
                return out
            done = 1
        else:
            done = 0
        if inputs is None:  # input cells (never wired: growth makes them INPUT) go silent
            spikes = np.zeros((n - done, len(self._in_flat)), bool)
        else:
            spikes = spikes[done:].reshape(n - done, -1)
        kernels.signal_steps(self._code.reshape(-1), self._acc.reshape(-1), self._wiring,
                             self._wo, self._codes, spikes, out[done:].reshape(n - done, -1),
                             self.threshold, ACC_FLOOR)
        return out
