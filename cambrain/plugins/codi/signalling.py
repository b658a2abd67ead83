"""The signalling phase, bit-parallel over the population (64 modules per uint64 word).

Each cell carries two 1-bit channels, excitatory and inhibitory, so that a spike keeps
the sign of the neuron (or input) that emitted it through axons and ORing dendrites.
One synchronous step, every cell reading its neighbours' previous values:

* an axon copies the signal of its parent (the neighbour at its gate);
* a dendrite ORs, per channel, the signals of its adjacent axon cells and of its child
  dendrites (dendrites whose gate points at it), and so passes them towards its neuron;
* a neuron adds +1 for each child dendrite carrying an excitatory bit and -1 for each
  carrying an inhibitory bit to its accumulator (clamped below at -8); when the
  accumulator reaches the threshold (``acc >= threshold``, default 2) the neuron fires
  (its own channel bit is set for one step, read by its axon children) and resets to 0;
* an input cell emits its externally given spike; blank cells carry nothing.

The static wiring ("cell p listens to its neighbour in direction d") is computed once,
when the network is compiled from a :class:`Grown` structure; a step is then a few dozen
word-wide AND/OR/XOR operations. Accumulators are bit-sliced: 5 two's-complement bit
planes, added to with ripple-carry over the planes.
"""

from __future__ import annotations

import numpy as np

from .bitpack import n_words, pack, unpack
from .directions import Neighbours, n_directions, opposite
from .growth import AXON, DENDRITE, INPUT, NEURON, Grown

ACC_BITS = 5
ACC_FLOOR = -(1 << (ACC_BITS - 2))  # -8
MAX_THRESHOLD = 1 << (ACC_BITS - 2)  # keeps threshold - 1 + 6 inputs below 2**(ACC_BITS-1)


def listens(grown: Grown) -> tuple[np.ndarray, np.ndarray]:
    """Static wiring, ``bool [D, P, *space]`` each: does cell p take the signal of its
    neighbour at direction d? (axon / dendrite receivers, neuron receivers)."""
    nb = Neighbours(grown.ndim, grown.torus)
    ct, gate = grown.cell_type, grown.gate
    is_ax, is_de, is_ne = ct == AXON, ct == DENDRITE, ct == NEURON
    D = n_directions(grown.ndim)
    cell = np.zeros((D, *ct.shape), bool)
    neuron = np.zeros((D, *ct.shape), bool)
    for d in range(D):
        nt = nb.pull(ct, d)  # off-edge reads 0 = BLANK
        ng = nb.pull(gate, d)
        child_dendrite = (nt == DENDRITE) & (ng == opposite(d))
        cell[d] = (is_ax & (gate == d)) | (is_de & (gate != d) & ((nt == AXON) | child_dendrite))
        neuron[d] = is_ne & child_dendrite
    return cell, neuron


def check_threshold(threshold: int) -> int:
    if not 1 <= int(threshold) <= MAX_THRESHOLD:
        raise ValueError(f"threshold must be in 1..{MAX_THRESHOLD}, got {threshold}")
    return int(threshold)


def checked_spikes(inputs: np.ndarray, n: int, population: int, n_inputs: int,
                   has_io: bool) -> np.ndarray:
    """``inputs`` of ``step(n, inputs)`` as ``bool [n, P, n_inputs]``, or a clear error."""
    if not has_io:
        raise ValueError("this network has no input cells (grown without an IOMapping)")
    spikes = np.asarray(inputs, dtype=bool)
    if spikes.shape != (n, population, n_inputs):
        raise ValueError(f"inputs must have shape {(n, population, n_inputs)},"
                         f" got {spikes.shape}")
    return spikes


def checked_accumulators(accumulators: np.ndarray) -> np.ndarray:
    acc = np.asarray(accumulators, dtype=np.int64)
    if acc.min() < ACC_FLOOR or acc.max() >= MAX_THRESHOLD:
        raise ValueError(f"accumulators must be in [{ACC_FLOOR}, {MAX_THRESHOLD - 1}]")
    return acc


def check_state_shapes(shape: tuple[int, ...], *arrays: np.ndarray | None) -> None:
    """``set_state`` takes whole ``[P, *space]`` arrays: anything else would scramble cells."""
    for name, a in zip(("excitatory", "inhibitory", "accumulators"), arrays, strict=True):
        if a is not None and np.shape(a) != shape:
            raise ValueError(f"{name} must have shape {shape}, got {np.shape(a)}")


class Network:
    """A grown population compiled for signalling; keeps its signalling state.

    ``step(n, inputs)`` runs ``n`` synchronous steps; ``inputs`` is ``bool [n, P, n_in]``
    (spikes at the I/O mapping's input cells, None = silent) and the result is
    ``bool [n, P, n_out]``: which output neurons fired at each step.
    """

    def __init__(self, grown: Grown, threshold: int = 2) -> None:
        self.threshold = check_threshold(threshold)
        self.grown = grown
        self.population = grown.population
        self.words = n_words(grown.population)
        self.D = n_directions(grown.ndim)
        self._nb = Neighbours(grown.ndim, grown.torus)
        cell, neuron = listens(grown)
        self._cell_link = [pack(c) for c in cell]
        self._neuron_link = [pack(n) for n in neuron]
        is_ne = grown.cell_type == NEURON
        self._exc_neuron = pack(is_ne & ~grown.inhibitory)
        self._inh_neuron = pack(is_ne & grown.inhibitory)
        io = grown.io
        self._in_idx = (slice(None), *io.index(io.inputs)) if io else None
        self._out_idx = (slice(None), *io.index(io.outputs)) if io else None
        self.n_inputs = len(io.inputs) if io else 0
        self.n_outputs = len(io.outputs) if io else 0
        if io is not None:
            in_cells = grown.cell_type[self._in_idx] == INPUT
            inh = grown.inhibitory[self._in_idx]
            self._exc_in, self._inh_in = pack(in_cells & ~inh), pack(in_cells & inh)
        shape = (self.words, *grown.space)
        self._sE = [np.zeros(shape, np.uint64) for _ in range(self.D)]
        self._sI = [np.zeros(shape, np.uint64) for _ in range(self.D)]
        self._nE, self._nI = np.zeros(shape, np.uint64), np.zeros(shape, np.uint64)
        self._t = [np.zeros(shape, np.uint64) for _ in range(3)]
        self.reset()

    @property
    def cells(self) -> int:
        """Cell updates per step (population x cells)."""
        return self.population * int(np.prod(self.grown.space))

    def reset(self) -> None:
        """Silence every cell and zero every accumulator."""
        shape = (self.words, *self.grown.space)
        self._E = np.zeros(shape, np.uint64)
        self._I = np.zeros(shape, np.uint64)
        self._acc = np.zeros((ACC_BITS, *shape), np.uint64)

    # -- one step ---------------------------------------------------------------------

    def step(self, n: int = 1, inputs: np.ndarray | None = None) -> np.ndarray:
        packed = None
        if inputs is not None:
            spikes = checked_spikes(inputs, n, self.population, self.n_inputs,
                                    self._in_idx is not None)
            packed = pack(np.moveaxis(spikes, 1, 0))  # [W, n, n_in]
        out = np.zeros((n, self.words, self.n_outputs), np.uint64)
        for k in range(n):
            self._step(None if packed is None else packed[:, k])
            if self._out_idx is not None:
                out[k] = self._E[self._out_idx] | self._I[self._out_idx]
        return unpack(out, self.population, axis=1)

    def _step(self, spikes: np.ndarray | None) -> None:
        nb, D = self._nb, self.D
        sE, sI, nE, nI = self._sE, self._sI, self._nE, self._nI
        t0 = self._t[0]
        for d in range(D):
            nb.pull(self._E, d, sE[d])
            nb.pull(self._I, d, sI[d])
        cl = self._cell_link
        np.bitwise_and(cl[0], sE[0], out=nE)
        np.bitwise_and(cl[0], sI[0], out=nI)
        for d in range(1, D):
            nE |= np.bitwise_and(cl[d], sE[d], out=t0)
            nI |= np.bitwise_and(cl[d], sI[d], out=t0)
        nl = self._neuron_link
        for d in range(D):
            self._add(np.bitwise_and(nl[d], sE[d], out=t0))
        for d in range(D):
            self._sub(np.bitwise_and(nl[d], sI[d], out=t0))
        fire = self._fire()
        nE |= np.bitwise_and(fire, self._exc_neuron, out=t0)
        nI |= np.bitwise_and(fire, self._inh_neuron, out=t0)
        if spikes is not None:
            nE[self._in_idx] = spikes & self._exc_in
            nI[self._in_idx] = spikes & self._inh_in
        self._E, self._nE = nE, self._E
        self._I, self._nI = nI, self._I

    def _add(self, c: np.ndarray) -> None:
        """acc += c (one bit per module and cell), ripple-carry over the planes.

        ``c`` is a scratch buffer and is clobbered."""
        a, t = self._acc, self._t[1]
        for k in range(ACC_BITS):
            np.bitwise_and(a[k], c, out=t)
            a[k] ^= c
            c, t = t, c

    def _sub(self, b: np.ndarray) -> None:
        """acc -= b, ripple-borrow over the planes (``b`` is clobbered)."""
        a, t = self._acc, self._t[1]
        for k in range(ACC_BITS):
            np.bitwise_not(a[k], out=t)
            t &= b
            a[k] ^= b
            b, t = t, b

    def _fire(self) -> np.ndarray:
        """Clamp at the floor, find acc >= threshold, reset those to 0; returns the mask."""
        a = self._acc
        sign, t, fire = a[ACC_BITS - 1], self._t[1], self._t[2]
        low = ACC_BITS - 2
        np.bitwise_not(a[low], out=t)
        t &= sign  # acc < ACC_FLOOR
        a[low] |= t
        np.bitwise_not(t, out=t)
        for k in range(low):
            a[k] &= t
        # unsigned compare of the low planes with the threshold, MSB first
        eq = np.bitwise_not(sign, out=self._t[0])
        fire[...] = 0
        for k in range(low, -1, -1):
            if (self.threshold >> k) & 1:
                eq &= a[k]
            else:
                fire |= np.bitwise_and(eq, a[k], out=t)
                np.bitwise_not(a[k], out=t)
                eq &= t
        fire |= eq
        np.bitwise_not(fire, out=t)
        for k in range(ACC_BITS):
            a[k] &= t
        return fire

    # -- state, unpacked (tests, plots, debugging) -------------------------------------

    def excitatory(self) -> np.ndarray:
        """``bool [P, *space]``: cells carrying an excitatory bit."""
        return unpack(self._E, self.population)

    def inhibitory(self) -> np.ndarray:
        return unpack(self._I, self.population)

    def fired(self) -> np.ndarray:
        """``bool [P, *space]``: neurons that fired in the last step."""
        return (self.excitatory() | self.inhibitory()) & (self.grown.cell_type == NEURON)

    def accumulators(self) -> np.ndarray:
        """``int8 [P, *space]``: neuron accumulators."""
        value = np.zeros((self.population, *self.grown.space), np.int16)
        for k in range(ACC_BITS):
            bit = unpack(self._acc[k], self.population).astype(np.int16)
            value += bit * (-(1 << k) if k == ACC_BITS - 1 else (1 << k))
        return value.astype(np.int8)

    def set_state(self, excitatory: np.ndarray | None = None,
                  inhibitory: np.ndarray | None = None,
                  accumulators: np.ndarray | None = None) -> None:
        """Overwrite parts of the state (``[P, *space]`` arrays), e.g. to inject a spike."""
        check_state_shapes((self.population, *self.grown.space), excitatory, inhibitory,
                           accumulators)
        if excitatory is not None:
            self._E = pack(excitatory)
        if inhibitory is not None:
            self._I = pack(inhibitory)
        if accumulators is not None:
            acc = checked_accumulators(accumulators)
            two = acc & ((1 << ACC_BITS) - 1)
            self._acc = np.stack([pack((two >> k) & 1) for k in range(ACC_BITS)])
