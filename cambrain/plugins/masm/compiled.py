"""A :class:`~.links.Topology` laid out for the compiled cycle of :mod:`.kernels`.

Lists become rows per module (in list order) and the conflictor triples become the
(sender, receiver) pairs ``np.unique`` would find, in its sorted order, each with its
triples' names and weights in triple order, so that every sum runs in the numpy path's
order.
"""

from __future__ import annotations

import numpy as np

from . import kernels
from .links import Entries, Topology
from .params import MasmParameters


def _rows(entries: Entries, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Entries grouped per module (they are built module by module, so already sorted)."""
    ptr = np.zeros(n + 1, np.intp)
    np.cumsum(np.bincount(entries.module, minlength=n), out=ptr[1:])
    return ptr, entries.name.astype(np.intp), entries.weight.astype(np.float64)


def _packed(arrays: list[np.ndarray], dtype: type) -> tuple[np.ndarray, np.ndarray]:
    """One array of all ``arrays`` and the offsets [len + 1] that slice them out again."""
    offsets = np.zeros(len(arrays) + 1, np.int64)
    np.cumsum([len(a) for a in arrays], out=offsets[1:])
    return np.concatenate([np.asarray(a, dtype) for a in arrays]), offsets


class CompiledTopology:
    """Static arrays of one topology and parameters, and the scratch a cycle needs."""

    def __init__(self, topology: Topology, params: MasmParameters) -> None:
        n = self.n = topology.n
        self.params = params
        pre, add, dele = (_rows(e, n) for e in (topology.pre, topology.add, topology.dele))
        bw, fw, cf = topology.backward, topology.forward, topology.conflict
        keys = cf.src * n + cf.dst
        pairs, inverse = np.unique(keys, return_inverse=True)
        inverse = inverse.ravel()
        order = np.argsort(inverse, kind="stable")  # by pair, triple order within
        pair_ptr = np.zeros(pairs.size + 1, np.intp)
        np.cumsum(np.bincount(inverse, minlength=pairs.size), out=pair_ptr[1:])
        src, dst = np.divmod(pairs, n)
        mirror_key = dst * n + src  # the pair (y, x) of each pair (x, y), if there is one
        mirror = np.searchsorted(pairs, mirror_key)
        found = np.zeros(pairs.size, bool)
        inside = mirror < pairs.size
        found[inside] = pairs[mirror[inside]] == mirror_key[inside]
        # order: kernels.PRE_PTR ... PAIR_MIRROR and kernels.PRE_W ... PAIR_W
        self.ints, self.io = _packed(
            [pre[0], pre[1], add[0], add[1], dele[0], dele[1], bw.src, bw.dst, bw.name,
             fw.src, fw.dst, fw.name, src, dst, pair_ptr, cf.name[order],
             np.where(found, mirror, -1)], np.int64)
        self.floats, self.fo = _packed(
            [pre[2], add[2], dele[2], bw.weight, fw.weight * (params.phi / params.gamma),
             cf.weight[order]], np.float64)
        self.values = np.array([params.phi, params.gamma, params.delta,
                                params.delta / params.gamma, params.pi])
        self._strengths = np.zeros((2, len(topology.names)))
        self._scratch = np.zeros(2 * n + pairs.size)
        # select()'s buffers, reused every control step (see MaesNetwork.select)
        self._truth = np.zeros(len(topology.names), bool)
        self._executable, self._external = np.zeros(n, bool), np.zeros(n)
        self._state = np.array([0.0, params.theta, params.decay, params.retention, 0.0])
        self.seen = np.zeros(n)

    def encode(self, truth: np.ndarray, goals: np.ndarray | None,
               protected: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """(executable, external input) of each module in this situation."""
        executable, external = np.empty(self.n, bool), np.empty(self.n)
        strengths = self._strengths
        use = np.array([goals is not None, protected is not None])
        if goals is not None:
            strengths[0] = goals
        if protected is not None:
            strengths[1] = protected
        kernels.encode(truth, strengths, use, self.ints, self.io, self.floats, self.fo,
                       self.values, executable, external)
        executable.setflags(write=False)  # shared by every Cycle of this situation
        return executable, external

    def cycle(self, prev: np.ndarray, external: np.ndarray, truth: np.ndarray,
              executable: np.ndarray, threshold: float) -> tuple[np.ndarray, int, float, int]:
        """(new activations, winner or -1, its activation, ties) of one cycle."""
        a = np.empty(self.n)
        win, best, ties = kernels.cycle(prev, external, truth, executable, self.ints, self.io,
                                        self.floats, self.fo, self.values, threshold, a,
                                        self._scratch)
        return a, win, best, ties

    def select(self, values: np.ndarray, where: np.ndarray, counts: np.ndarray,
               use: np.ndarray, prev: np.ndarray, threshold: float,
               max_cycles: int) -> tuple[int, int, int, float, float]:
        """One control step by :func:`.kernels.select`, ``prev`` updated in place:
        (winner, ties, cycles, threshold after, threshold the last cycle selected
        against); :attr:`seen` holds that cycle's activations, :attr:`executable` the
        situation's executable modules."""
        state = self._state
        state[kernels.THRESHOLD] = threshold
        win, ties, cycles = kernels.select(
            values, where, counts, self._truth, self._strengths, use, self.ints, self.io,
            self.floats, self.fo, self.values, state, prev, self.seen, self._scratch,
            self._executable, self._external, max_cycles)
        return win, ties, cycles, float(state[kernels.THRESHOLD]), float(state[kernels.SEEN])

    @property
    def executable(self) -> np.ndarray:
        """The modules executable in the situation of the last :meth:`select`."""
        return self._executable

    def winners(self, best: float) -> np.ndarray:
        """The modules tied at ``best`` in the last cycle (for the rng to choose from)."""
        return np.flatnonzero(self._scratch[self.n:2 * self.n] == best)
