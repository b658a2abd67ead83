"""The bit-packed engine for large populations, stepped by one fused compiled kernel.

:class:`~.signalling.Network` does a step as about 200 numpy calls over whole
``[words, *space]`` arrays, reading and writing every plane each time; the kernel
(:func:`.kernels.packed_steps`) visits each word of each cell once per step and keeps its
five accumulator planes in registers. Same state, same rule: ``Network`` stays the
reference (``tests/test_codi_gather.py`` compares them).
"""

from __future__ import annotations

import math

import numpy as np

from .bitpack import pack, unpack
from .directions import Neighbours
from .gather import flat_cells
from .growth import Grown
from .kernels import packed_act, packed_steps
from .signalling import Network, checked_spikes

#: Where in a 4 KiB page each array the kernel walks in step begins (64-byte lines,
#: 7 lines apart). Arrays of [W, N] words read and written at the same [w, c] whose
#: starts fall at the same place in a page make the CPU's loads wait on unrelated stores
#: (4K aliasing): wherever numpy happened to put them, 1.5e9 to 2.3e9 cell updates per
#: CPU-s from one process to the next on the same code.
_PAGE, _STAGGER = 4096, 7 * 64


def _apart(like: np.ndarray, slot: int) -> np.ndarray:
    """A C-contiguous copy of ``like`` that starts ``slot`` staggers into a page."""
    raw = np.empty(like.nbytes + _PAGE, np.uint8)
    skip = (slot * _STAGGER - raw.ctypes.data) % _PAGE
    out = raw[skip:skip + like.nbytes].view(like.dtype).reshape(like.shape)
    out[...] = like
    return out


class FusedNetwork(Network):
    """``Network`` with ``step`` by the fused kernel; the state layout is the same."""

    def __init__(self, grown: Grown, threshold: int = 2) -> None:
        super().__init__(grown, threshold)
        N, W = math.prod(grown.space), self.words
        self._staggered: tuple[np.ndarray, ...] | None = None  # see _stagger_state
        index = np.arange(N).reshape(1, *grown.space)
        nb = Neighbours(grown.ndim, grown.torus)
        self._neighbour = np.ascontiguousarray(np.stack(
            [nb.pull(index, d, fill=-1).reshape(-1) for d in range(self.D)], -1)).astype(
                np.int64)
        self._cell_links = _apart(np.stack(self._cell_link).reshape(self.D, W, N), 1)
        self._neuron_links = _apart(np.stack(self._neuron_link).reshape(self.D, W, N), 2)
        self._neuron_sign = _apart(
            np.stack([self._exc_neuron, self._inh_neuron]).reshape(2, W, N), 3)
        io = grown.io
        if io is not None:
            self._in_flat = flat_cells(io.inputs, grown.space)
            self._out_flat = flat_cells(io.outputs, grown.space)
            self._in_sign = np.stack([self._exc_in, self._inh_in]).reshape(2, W, -1)
        else:
            self._in_flat = self._out_flat = np.zeros(0, np.intp)
            self._in_sign = np.zeros((2, W, 0), np.uint64)
        self._in_cells = self._in_flat.astype(np.int64)
        self._out_cells = self._out_flat.astype(np.int64)

    def step(self, n: int = 1, inputs: np.ndarray | None = None) -> np.ndarray:
        W, N = self.words, math.prod(self.grown.space)
        if inputs is not None:
            spikes = checked_spikes(inputs, n, self.population, self.n_inputs,
                                    self.grown.io is not None)
            packed, cells = pack(np.moveaxis(spikes, 1, 0)), self._in_cells  # [W, n, n_in]
        else:
            packed, cells = np.zeros((W, n, 0), np.uint64), np.zeros(0, np.int64)
        out = np.zeros((n, W, self.n_outputs), np.uint64)
        if n:
            self._stagger_state()
            exc, inh = self._E.reshape(W, N), self._I.reshape(W, N)
            exc2, inh2 = self._E2.reshape(W, N), self._I2.reshape(W, N)
            self._ended(packed_steps(exc, inh, exc2, inh2, self._acc.reshape(5, W, N),
                                     self._neighbour,
                                     self._cell_links, self._neuron_links, self._neuron_sign,
                                     cells, self._in_sign, packed,
                                     self._out_cells, out, self.threshold))
        return unpack(out, self.population, axis=1)

    def act_readings(self, values: np.ndarray, low: float, high: float, high_salient: bool,
                     routes: np.ndarray, n_right: int, n_left: int, rate: float,
                     phase: np.ndarray, uniforms: np.ndarray, bernoulli: bool, n: int,
                     scale: np.ndarray, counts: np.ndarray, speeds: np.ndarray) -> None:
        """A population's control step from raw readings to wheel speeds, by
        :func:`.kernels.packed_act` (see it for the arguments): what
        ``Mirror.act``/``Controller.act`` compute with :meth:`step`, in one call."""
        W, N = self.words, math.prod(self.grown.space)
        self._stagger_state()
        out = np.empty((n, W, self.n_outputs), np.uint64)
        self._ended(packed_act(
            values, low, high, high_salient, routes, n_right, n_left, rate, phase, uniforms,
            bernoulli, self._E.reshape(W, N), self._I.reshape(W, N), self._E2.reshape(W, N),
            self._I2.reshape(W, N), self._acc.reshape(5, W, N), self._neighbour,
            self._cell_links, self._neuron_links, self._neuron_sign, self._in_cells,
            self._in_sign, self._out_cells, out, self.threshold, scale, counts, speeds))

    def _ended(self, flip: int) -> None:
        """After the kernel: when it says so, the state ended in the other buffers."""
        if flip:
            self._E, self._E2 = self._E2, self._E
            self._I, self._I2 = self._I2, self._I
            self._staggered = (self._E, self._I, self._acc)

    def _stagger_state(self) -> None:
        """The channels, their second buffers and the accumulators (the five planes of
        one array), each array starting at its own place in a page (see
        :data:`_STAGGER`), copied there again when a reset or ``set_state`` has replaced
        them."""
        state = (self._E, self._I, self._acc)
        if self._staggered is not None and \
                all(a is b for a, b in zip(state, self._staggered, strict=True)):
            return
        self._E, self._I, self._acc = (_apart(a, k) for k, a in enumerate(state, 4))
        self._E2, self._I2 = _apart(self._E, 7), _apart(self._I, 8)
        self._staggered = (self._E, self._I, self._acc)
