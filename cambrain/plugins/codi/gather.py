"""The signalling phase for small populations: the same rule as :mod:`.signalling`, as
index gathers over each cell's wired neighbours.

The bit-packed :class:`~.signalling.Network` updates 64 modules with one word operation,
but a step is about 200 numpy calls whatever the population; a single module (a behaviour
in a run) pays all of them for one bit in 64. Here the static wiring is compiled once into
index arrays (for every cell and face, the flat index of the neighbour it listens to, or
of an always-silent slot), so one step is about 15 numpy calls that gather
``population x cells x faces`` one-byte codes. Each cell holds a 2-bit code, bit 0
excitatory and bit 1 inhibitory, as the two channels of the packed network; accumulators
are int8. Both give the same spikes, cell for cell (``tests/test_codi_gather.py``); a run
steps this state with the compiled kernel of :mod:`.compiled`, and :func:`network` picks
that or the packed engine for a population.
"""

from __future__ import annotations

import math

import numpy as np

from .directions import Neighbours, n_directions
from .growth import INPUT, NEURON, Grown
from .signalling import (
    ACC_FLOOR,
    Network,
    check_state_shapes,
    check_threshold,
    checked_accumulators,
    checked_spikes,
    listens,
)

#: what a child dendrite's code adds to its neuron's accumulator: silent 0, excitatory +1,
#: inhibitory -1, both channels +1 - 1 = 0 (as the packed network's add, then subtract)
_NET = np.array([0, 1, -1, 0], dtype=np.int8)
EXC, INH = np.uint8(1), np.uint8(2)

#: The compiled per-cell kernel (:mod:`.compiled`) costs about 3-5 ns per cell of every
#: module and step; the fused bit-packed kernel (:mod:`.fused`) about 20-40 ns per cell for
#: up to 64 modules at once: the per-cell kernel is the faster up to about 12 modules
#: (measured 1..64 modules of 12 x 12, 32 x 32, 12 x 12 x 12; docs/performance.md, CoDi).
COMPILED_MAX_POPULATION = 12


def network(grown: Grown, threshold: int = 2) -> Network | GatherNetwork:
    """The faster signalling engine for this population (per cell for a few modules,
    bit-packed and fused for more); all engines follow the same rule."""
    from .compiled import CompiledNetwork  # imports this module
    from .fused import FusedNetwork

    if grown.population <= COMPILED_MAX_POPULATION:
        return CompiledNetwork(grown, threshold)
    return FusedNetwork(grown, threshold)


def flat_cells(cells: tuple[tuple[int, ...], ...], space: tuple[int, ...]) -> np.ndarray:
    """Flat C-order indices of I/O cells (an empty tuple of cells is allowed)."""
    return np.array([np.ravel_multi_index(c, space) for c in cells], dtype=np.intp)


class GatherNetwork:
    """A grown population compiled for signalling by gathers; the API of ``Network``."""

    def __init__(self, grown: Grown, threshold: int = 2) -> None:
        self.threshold = check_threshold(threshold)
        self.grown = grown
        self.population = P = grown.population
        self.D = D = n_directions(grown.ndim)
        self._n = N = math.prod(grown.space)
        # flat index of each cell's neighbour per face; off the edge: the silent slot N
        index = np.arange(N).reshape(1, *grown.space)
        nb = Neighbours(grown.ndim, grown.torus)
        neighbour = np.stack([nb.pull(index, d, fill=N)[0].ravel() for d in range(D)], -1)
        base = (np.arange(P) * (N + 1))[:, None, None]
        cell, neuron = (np.moveaxis(w.reshape(D, P, N), 0, -1) for w in listens(grown))
        silent = base + N
        self._cell_src = np.where(cell, base + neighbour, silent)      # [P, N, D]
        self._neuron_src = np.where(neuron, base + neighbour, silent)  # [P, N, D]
        ct = grown.cell_type.reshape(P, N)
        inh = grown.inhibitory.reshape(P, N)
        self._neuron_code = np.where(ct == NEURON, np.where(inh, INH, EXC), 0).astype(np.uint8)
        io = grown.io
        self.n_inputs = len(io.inputs) if io else 0
        self.n_outputs = len(io.outputs) if io else 0
        if io is not None:
            self._in = flat_cells(io.inputs, grown.space)
            self._out = flat_cells(io.outputs, grown.space)
            in_code = np.where(inh[:, self._in], INH, EXC)
            self._in_code = np.where(ct[:, self._in] == INPUT, in_code, 0).astype(np.uint8)
        self.reset()

    @property
    def cells(self) -> int:
        """Cell updates per step (population x cells)."""
        return self.population * self._n

    def reset(self) -> None:
        """Silence every cell and zero every accumulator."""
        self._code = np.zeros((self.population, self._n + 1), np.uint8)  # last: silent slot
        self._acc = np.zeros((self.population, self._n), np.int8)

    def step(self, n: int = 1, inputs: np.ndarray | None = None) -> np.ndarray:
        """``n`` synchronous steps; ``inputs`` ``bool [n, P, n_in]`` or None (silent);
        returns ``bool [n, P, n_out]``, which output neurons fired at each step."""
        if inputs is not None:
            spikes = checked_spikes(inputs, n, self.population, self.n_inputs,
                                    self.grown.io is not None)
            codes = spikes * self._in_code  # [n, P, n_in] uint8
        out = np.zeros((n, self.population, self.n_outputs), bool)
        for k in range(n):
            self._step(None if inputs is None else codes[k])
            if self.n_outputs:
                out[k] = self._code[:, self._out] != 0
        return out

    def _step(self, in_codes: np.ndarray | None) -> None:
        """One synchronous step; given inputs replace the input cells' own values."""
        flat = self._code.reshape(-1)
        new = np.bitwise_or.reduce(flat[self._cell_src], axis=-1)
        acc = self._acc
        acc += _NET[flat[self._neuron_src]].sum(axis=-1, dtype=np.int8)
        np.maximum(acc, ACC_FLOOR, out=acc)
        fire = acc >= self.threshold
        acc[fire] = 0
        new |= fire * self._neuron_code
        if in_codes is not None:
            new[:, self._in] = in_codes
        self._code[:, :-1] = new

    # -- state, unpacked (tests, plots, debugging) -------------------------------------

    def _shaped(self, a: np.ndarray) -> np.ndarray:
        return a.reshape(self.population, *self.grown.space)

    def excitatory(self) -> np.ndarray:
        """``bool [P, *space]``: cells carrying an excitatory bit."""
        return self._shaped((self._code[:, :-1] & EXC) != 0)

    def inhibitory(self) -> np.ndarray:
        """``bool [P, *space]``: cells carrying an inhibitory bit."""
        return self._shaped((self._code[:, :-1] & INH) != 0)

    def fired(self) -> np.ndarray:
        """``bool [P, *space]``: neurons that fired in the last step."""
        return (self.excitatory() | self.inhibitory()) & (self.grown.cell_type == NEURON)

    def accumulators(self) -> np.ndarray:
        """``int8 [P, *space]``: neuron accumulators."""
        return self._shaped(self._acc.copy())

    def set_state(self, excitatory: np.ndarray | None = None,
                  inhibitory: np.ndarray | None = None,
                  accumulators: np.ndarray | None = None) -> None:
        """Overwrite parts of the state (``[P, *space]`` arrays), e.g. to inject a spike."""
        P = self.population
        check_state_shapes((P, *self.grown.space), excitatory, inhibitory, accumulators)
        if excitatory is not None:
            e = np.asarray(excitatory, bool).reshape(P, -1)
            self._code[:, :-1] = (self._code[:, :-1] & ~EXC) | (e * EXC)
        if inhibitory is not None:
            i = np.asarray(inhibitory, bool).reshape(P, -1)
            self._code[:, :-1] = (self._code[:, :-1] & ~INH) | (i * INH)
        if accumulators is not None:
            # C order: the compiled engines step flat views of it (a copy would be lost)
            self._acc = np.ascontiguousarray(
                checked_accumulators(accumulators).reshape(P, -1), dtype=np.int8)
