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


class CompiledTopology:
    """Static arrays of one topology and parameters, and the scratch a cycle needs."""

    def __init__(self, topology: Topology, params: MasmParameters) -> None:
        n = self.n = topology.n
        self.params = params
        self.pre = _rows(topology.pre, n)
        self.add = _rows(topology.add, n)
        self.dele = _rows(topology.dele, n)
        bw, fw, cf = topology.backward, topology.forward, topology.conflict
        self.backward = (bw.src, bw.dst, bw.name, bw.weight)
        self.forward = (fw.src, fw.dst, fw.name, fw.weight * (params.phi / params.gamma))
        keys = cf.src * n + cf.dst
        pairs, inverse = np.unique(keys, return_inverse=True)
        order = np.argsort(inverse.ravel(), kind="stable")  # by pair, triple order within
        ptr = np.zeros(pairs.size + 1, np.intp)
        np.cumsum(np.bincount(inverse.ravel(), minlength=pairs.size), out=ptr[1:])
        src, dst = np.divmod(pairs, n)
        mirror_key = dst * n + src  # the pair (y, x) of each pair (x, y), if there is one
        mirror = np.searchsorted(pairs, mirror_key)
        found = np.zeros(pairs.size, bool)
        inside = mirror < pairs.size
        found[inside] = pairs[mirror[inside]] == mirror_key[inside]
        self.pairs = (src.astype(np.intp), dst.astype(np.intp), ptr,
                      cf.name[order].astype(np.intp), cf.weight[order].astype(np.float64),
                      np.where(found, mirror, -1).astype(np.intp))
        self.conflict_scale = params.delta / params.gamma
        self._no_strengths = np.zeros(len(topology.names))
        self._spread = np.zeros(n)
        self._pair_on = np.zeros(pairs.size, bool)
        self._candidates = np.zeros(n)

    def encode(self, truth: np.ndarray, goals: np.ndarray | None,
               protected: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """(executable, external input) of each module in this situation."""
        executable, external = np.empty(self.n, bool), np.empty(self.n)
        p = self.params
        kernels.encode(truth, self._no_strengths if goals is None else goals,
                       self._no_strengths if protected is None else protected,
                       goals is not None, protected is not None, *self.pre, *self.add,
                       *self.dele, p.phi, p.gamma, p.delta, executable, external)
        executable.setflags(write=False)  # shared by every Cycle of this situation
        return executable, external

    def cycle(self, prev: np.ndarray, external: np.ndarray, truth: np.ndarray,
              executable: np.ndarray, threshold: float) -> tuple[np.ndarray, int, float, int]:
        """(new activations, winner or -1, its activation, ties) of one cycle."""
        a = np.empty(self.n)
        win, best, ties = kernels.cycle(
            prev, external, truth, executable, *self.backward, *self.forward, *self.pairs,
            self.conflict_scale, self.params.pi, threshold, a, self._spread, self._pair_on,
            self._candidates)
        return a, win, best, ties

    def winners(self, best: float) -> np.ndarray:
        """The modules tied at ``best`` in the last cycle (for the rng to choose from)."""
        return np.flatnonzero(self._candidates == best)
