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
from .kernels import packed_steps
from .signalling import Network, checked_spikes


class FusedNetwork(Network):
    """``Network`` with ``step`` by the fused kernel; the state layout is the same."""

    def __init__(self, grown: Grown, threshold: int = 2) -> None:
        super().__init__(grown, threshold)
        N, W = math.prod(grown.space), self.words
        index = np.arange(N).reshape(1, *grown.space)
        nb = Neighbours(grown.ndim, grown.torus)
        self._neighbour = np.ascontiguousarray(np.stack(
            [nb.pull(index, d, fill=-1).reshape(-1) for d in range(self.D)], -1)).astype(
                np.int64)
        self._cell_links = np.stack(self._cell_link).reshape(self.D, W, N)
        self._neuron_links = np.stack(self._neuron_link).reshape(self.D, W, N)
        self._neuron_sign = np.stack([self._exc_neuron, self._inh_neuron]).reshape(2, W, N)
        io = grown.io
        if io is not None:
            self._in_flat = flat_cells(io.inputs, grown.space)
            self._out_flat = flat_cells(io.outputs, grown.space)
            self._in_sign = np.stack([self._exc_in, self._inh_in]).reshape(2, W, -1)
        else:
            self._in_flat = self._out_flat = np.zeros(0, np.intp)
            self._in_sign = np.zeros((2, W, 0), np.uint64)

    def step(self, n: int = 1, inputs: np.ndarray | None = None) -> np.ndarray:
        W, N = self.words, math.prod(self.grown.space)
        if inputs is not None:
            spikes = checked_spikes(inputs, n, self.population, self.n_inputs,
                                    self.grown.io is not None)
            packed, cells = pack(np.moveaxis(spikes, 1, 0)), self._in_flat  # [W, n, n_in]
        else:
            packed, cells = np.zeros((W, n, 0), np.uint64), np.zeros(0, np.intp)
        out = np.zeros((n, W, self.n_outputs), np.uint64)
        if n:
            self._E, self._I = np.ascontiguousarray(self._E), np.ascontiguousarray(self._I)
            self._acc = np.ascontiguousarray(self._acc)  # reshaped views must share memory
            exc, inh = self._E.reshape(W, N), self._I.reshape(W, N)
            exc2, inh2 = np.empty_like(exc), np.empty_like(inh)
            flip = packed_steps(exc, inh, exc2, inh2, self._acc.reshape(5, W, N),
                                self._neighbour,
                                self._cell_links, self._neuron_links, self._neuron_sign,
                                cells.astype(np.int64), self._in_sign, packed,
                                self._out_flat.astype(np.int64), out, self.threshold)
            if flip:
                self._E, self._I = exc2.reshape(self._E.shape), inh2.reshape(self._I.shape)
        return unpack(out, self.population, axis=1)
