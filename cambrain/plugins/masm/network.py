"""Maes's spreading-activation network (Maes 1989, as Kim & Cho use it), vectorised.

One :meth:`MaesNetwork.cycle` computes, from the previous cycle's activations a:

    a <- max(0, a + inS + inG - outR + received - taken);  a <- a * pi / mean(a)

and selects the most active executable module at or above the threshold theta
(ties by the seeded rng); the winner's activation is reset to 0 (or kept in part, with the
non-default ``retention``) and theta restored, or,
without a winner, theta decays by 10 %.

Interpretations (where Maes 1989 and the brief leave room):

* The propositions S come only from ``state`` (a value counts as true when >= 0.5, so
  booleans and cambrain's [0, 1] sensor values both work); goals only from ``goals``.  A
  name in an add list that is a goal is "not in S" unless the caller also passes it as a
  proposition.  Missing propositions are false; unknown names are an error.
* Links join *different* modules: a module neither feeds nor inhibits itself (a module
  that deletes its own precondition, like Maes's pick-up modules, is not self-inhibited).
* Backward spreading has coefficient 1 (in units where gamma is the goal coefficient),
  forward phi/gamma, conflictor delta/gamma.  Every module, executable or not, inhibits
  the modules that delete its true preconditions ("Every module decreases the activation
  level of modules that undo its true conditions", Maes).  When both of a pair conflict,
  only the stronger inhibits (both when exactly equal).  The amount taken from y by each x
  is capped at y's previous activation; the sum over all x is then clamped at 0.
* Protected goals take energy with their own strength g_j from ``protected``.
* Normalisation scales all activations to mean pi unless they are all 0.  The threshold
  a cycle selects against is the one before that cycle's decay or restoration.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from itertools import chain

import attrs
import numpy as np

from .compiled import CompiledTopology
from .links import StateLinks, Topology, normalise_lists
from .params import MasmParameters

_CACHE_LIMIT = 256  # truth vectors whose reduced links are kept
_SMALL = 16  # mappings up to this size are encoded by a plain loop
#: Networks up to this size cycle by the compiled kernels by default (their cost does not
#: depend on whether the situation changed); see docs/performance.md, MASM.
COMPILED_MAX_MODULES = 1_000_000


class ActivationView(Mapping[str, float]):
    """A read-only ``name -> activation`` mapping over one cycle's activation vector."""

    __slots__ = ("_array", "_index", "_names")

    def __init__(self, names: tuple[str, ...], index: Mapping[str, int],
                 array: np.ndarray) -> None:
        self._names, self._index, self._array = names, index, array

    def __getitem__(self, name: str) -> float:
        return float(self._array[self._index[name]])

    def __iter__(self) -> Iterator[str]:
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)

    @property
    def array(self) -> np.ndarray:
        """The activations in module order (a copy)."""
        return self._array.copy()

    def __repr__(self) -> str:
        return f"ActivationView({dict(self)!r})"


@attrs.frozen(eq=False, slots=True)
class Cycle:
    """The outcome of one cycle: the selected module (or None), the activations after
    normalisation and before the winner's reset, and the threshold selected against."""

    selected: str | None
    index: int
    activations: ActivationView
    threshold: float
    executable: np.ndarray


@attrs.frozen(eq=False, slots=True)
class Inputs:
    """A situation encoded for the network: its links and the external input per module
    (inS + inG - outR).  Encode once per control step, then cycle as often as needed.
    A compiled network keeps the truth vector and the executable modules instead of the
    reduced links (``links`` is None), which its cycle derives as it goes."""

    links: StateLinks | None
    external: np.ndarray
    truth: np.ndarray | None = None
    executable: np.ndarray | None = None


class MaesNetwork:
    """Competence modules linked by their precondition, add and delete lists."""

    def __init__(self, topology: Topology, params: MasmParameters,
                 seed: int | np.random.Generator | None = 0, *,
                 compiled: bool | None = None) -> None:
        """``compiled``: cycle with the compiled kernels (None: for networks of up to
        :data:`COMPILED_MAX_MODULES` modules) or with numpy and a cache of reduced links
        per truth vector; both give the same activations, bit for bit."""
        self.topology = topology
        self.params = params
        self._seed = seed
        if compiled is None:
            compiled = topology.n <= COMPILED_MAX_MODULES
        self._compiled = CompiledTopology(topology, params) if compiled else None
        self._cache: dict[bytes, StateLinks] = {}
        self._key_cache: dict[str, tuple[tuple[object, ...], np.ndarray]] = {}
        self._select_keys: tuple[tuple[object, ...], ...] | None = None
        self.reset()

    @classmethod
    def from_lists(cls, lists: Mapping[str, Sequence[Iterable[str]]], *,
                   pi: float = 4.5, theta: float = 3.0, phi: float = 1.2, gamma: float = 0.8,
                   delta: float = 1.0, decay: float = 0.9, retention: float = 0.0,
                   seed: int | np.random.Generator | None = 0,
                   names: Iterable[str] = (), compiled: bool | None = None) -> MaesNetwork:
        """Build from ``{module: (preconditions, add_list, delete_list)}``.

        ``names``: further known propositions / goals that appear in no list.  ``seed``
        seeds the tie-breaking rng (a Generator is used as is).
        """
        params = MasmParameters(pi=pi, theta=theta, phi=phi, gamma=gamma, delta=delta,
                                decay=decay, retention=retention)
        return cls(Topology(normalise_lists(lists), names), params, seed, compiled=compiled)

    # -- state -------------------------------------------------------------------------

    @property
    def modules(self) -> tuple[str, ...]:
        return self.topology.modules

    @property
    def names(self) -> tuple[str, ...]:
        """Every known proposition / goal name, in vector order."""
        return self.topology.names

    @property
    def activations(self) -> ActivationView:
        """The activations now (after the last cycle's winner reset)."""
        return ActivationView(self.topology.modules, self.topology.module_index,
                              self._a.copy())

    @property
    def threshold(self) -> float:
        return self._threshold

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """All activations to 0, threshold to theta; the rng to ``rng`` if given, else
        re-seeded from the constructor's seed (a Generator seed is kept as it is)."""
        self._a = np.zeros(self.topology.n)
        self._threshold = float(self.params.theta)
        if rng is not None:
            self._rng = rng
        elif isinstance(self._seed, np.random.Generator):
            self._rng = self._seed
        else:
            self._rng = np.random.default_rng(self._seed)

    # -- encoding ----------------------------------------------------------------------

    def _unknown(self, name: object, where: str) -> ValueError:
        known = ", ".join(self.topology.names)
        return ValueError(f"unknown name {name!r} in {where}; known: {known}")

    def _indices(self, keys: tuple[object, ...], where: str) -> np.ndarray:
        """Vector positions of ``keys``; the last answer per ``where`` is kept, so that
        mappings with the same keys in the same order (every control step) cost a
        tuple comparison rather than a loop over names."""
        cached = self._key_cache.get(where)
        if cached is not None and cached[0] == keys:
            return cached[1]
        index = self.topology.index
        for name in keys:
            if name not in index:
                raise self._unknown(name, where)
        positions = np.fromiter((index[k] for k in keys), dtype=np.intp, count=len(keys))
        self._key_cache[where] = (keys, positions)
        return positions

    def _values(self, values: Mapping[str, object], where: str) -> tuple[np.ndarray, np.ndarray]:
        positions = self._indices(tuple(values), where)
        try:
            vec = np.fromiter(values.values(), dtype=np.float64, count=len(positions))
        except (TypeError, ValueError):
            raise ValueError(f"{where} values must be numbers, got {dict(values)!r}") from None
        return positions, vec

    def _strengths(self, values: Mapping[str, float], where: str) -> np.ndarray:
        out = np.zeros(len(self.topology.names))
        if len(values) <= _SMALL:
            index = self.topology.index
            for name, value in values.items():
                i = index.get(name)
                if i is None:
                    raise self._unknown(name, where)
                value = float(value)
                if not 0.0 <= value < math.inf:
                    raise ValueError(f"{where} strength of {name!r} must be finite and >= 0, "
                                     f"got {value}")
                out[i] = value
            return out
        positions, vec = self._values(values, where)
        if not np.all((vec >= 0.0) & (vec < math.inf)):
            k = int(np.flatnonzero(~((vec >= 0.0) & (vec < math.inf)))[0])
            name = self.topology.names[positions[k]]
            raise ValueError(f"{where} strength of {name!r} must be finite and >= 0, "
                             f"got {vec[k]}")
        out[positions] = vec
        return out

    def encode(self, state: Mapping[str, object],
               goals: Mapping[str, float] | None = None,
               protected: Mapping[str, float] | None = None) -> Inputs:
        """Turn name mappings into vectors (see the module docstring for truth)."""
        truth = np.zeros(len(self.topology.names), dtype=bool)
        if len(state) <= _SMALL:  # a Python loop beats array building for a few names
            index = self.topology.index
            for name, value in state.items():
                i = index.get(name)
                if i is None:
                    raise self._unknown(name, "state")
                if value >= 0.5:
                    truth[i] = True
        else:
            positions, values = self._values(state, "state")
            truth[positions] = values >= 0.5
        g = self._strengths(goals, "goals") if goals else None
        r = self._strengths(protected, "protected") if protected else None
        if self._compiled is not None:  # truth is ours: no copy needed
            executable, external = self._compiled.encode(truth, g, r)
            return Inputs(None, external, truth, executable)
        return self.encode_arrays(truth, g, r)

    def encode_arrays(self, truth: np.ndarray, goals: np.ndarray | None = None,
                      protected: np.ndarray | None = None) -> Inputs:
        """The fast path: vectors over :attr:`names` (truth bool; strengths >= 0)."""
        if self._compiled is not None:
            truth = np.array(truth, dtype=bool)  # a copy: the caller may change theirs
            goals = None if goals is None else np.asarray(goals, np.float64)
            protected = None if protected is None else np.asarray(protected, np.float64)
            executable, external = self._compiled.encode(truth, goals, protected)
            return Inputs(None, external, truth, executable)
        key = truth.tobytes()
        links = self._cache.get(key)
        if links is None:
            if len(self._cache) >= _CACHE_LIMIT:
                self._cache.clear()
            p = self.params
            links = self.topology.links_for(truth, p.phi, p.gamma, p.delta)
            self._cache[key] = links
        external = links.state_input
        n = self.topology.n
        if goals is not None:
            external = external + self.params.gamma * self.topology.add.spread(goals, n)
        if protected is not None:
            external = external - self.params.delta * self.topology.dele.spread(protected, n)
        return Inputs(links, external)

    # -- cycling -----------------------------------------------------------------------

    def cycle(self, state: Mapping[str, object], goals: Mapping[str, float] | None = None,
              protected: Mapping[str, float] | None = None) -> Cycle:
        """One cycle of spreading, normalisation and selection."""
        return self.cycle_encoded(self.encode(state, goals, protected))

    def cycle_encoded(self, inputs: Inputs) -> Cycle:
        """One cycle on pre-encoded inputs (see :meth:`encode`)."""
        if inputs.links is None:
            return self._cycle_compiled(inputs)
        links = inputs.links
        prev = self._a
        a = prev + inputs.external
        if links.spreads:
            a += np.bincount(links.spread_dst, prev[links.spread_src] * links.spread_weight,
                             minlength=a.size)
        if links.conflicts:
            xa = prev[links.conflict_src]
            ya = prev[links.conflict_dst]
            take = np.minimum(ya, xa * links.conflict_weight)
            take[links.conflict_mutual & (xa < ya)] = 0.0
            a -= np.bincount(links.conflict_dst, take, minlength=a.size)
        np.maximum(a, 0.0, out=a)
        total = a.sum()
        if total > 0.0:
            a /= total  # before scaling, so that tiny totals cannot overflow
            a *= self.params.pi * a.size

        threshold = self._threshold
        candidates = np.where(links.executable & (a >= threshold), a, -1.0)
        win = int(candidates.argmax())
        best = candidates[win]
        seen = ActivationView(self.topology.modules, self.topology.module_index, a.copy())
        if best < 0.0:
            self._threshold = threshold * self.params.decay
            self._a = a
            return Cycle(None, -1, seen, threshold, links.executable)
        if np.count_nonzero(candidates == best) > 1:
            winners = np.flatnonzero(candidates == best)
            win = int(winners[self._rng.integers(winners.size)])
        a[win] *= self.params.retention
        self._a = a
        self._threshold = float(self.params.theta)
        return Cycle(self.topology.modules[win], win, seen, threshold, links.executable)

    def _cycle_compiled(self, inputs: Inputs) -> Cycle:
        """:meth:`cycle_encoded` by the compiled kernel (the same steps and sums)."""
        compiled = self._compiled
        if compiled is None:
            raise ValueError("these inputs were encoded by a compiled network")
        threshold = self._threshold
        a, win, best, ties = compiled.cycle(self._a, inputs.external, inputs.truth,
                                            inputs.executable, threshold)
        seen = ActivationView(self.topology.modules, self.topology.module_index, a.copy())
        if win < 0:
            self._threshold = threshold * self.params.decay
            self._a = a
            return Cycle(None, -1, seen, threshold, inputs.executable)
        if ties > 1:
            winners = compiled.winners(best)
            win = int(winners[self._rng.integers(winners.size)])
        a[win] *= self.params.retention
        self._a = a
        self._threshold = float(self.params.theta)
        return Cycle(self.topology.modules[win], win, seen, threshold, inputs.executable)

    def select(self, state: Mapping[str, object], goals: Mapping[str, float],
               protected: Mapping[str, float],
               max_cycles: int) -> tuple[int, int, np.ndarray, float, np.ndarray]:
        """A control step, as ``run(encode(state, goals, protected), max_cycles)`` does it:
        (winner index or -1, cycles, the last cycle's activations, the threshold it
        selected against, the executable modules). The arrays are the network's own
        buffers, valid until the next call: copy what you keep.

        The compiled network does it in one kernel call (encoding included): the arbiter's
        step costs about a third of encoding and cycling through :class:`Cycle` objects
        (docs/performance.md, MASM)."""
        compiled = self._compiled
        if compiled is None or max_cycles < 1:
            cycle, cycles = self.run(self.encode(state, goals, protected), max_cycles)
            return (cycle.index, cycles, cycle.activations.array, cycle.threshold,
                    cycle.executable)
        keys = (tuple(state), tuple(goals), tuple(protected))
        if keys != self._select_keys:
            where = [self._indices(k, w) for k, w in zip(keys, ("state", "goals", "protected"),
                                                        strict=True)]
            self._select_where = np.concatenate(where).astype(np.int64)
            self._select_counts = np.array([len(k) for k in keys], np.int64)
            self._select_use = np.array([len(keys[1]) > 0, len(keys[2]) > 0])
            self._select_keys = keys
        try:
            values = np.fromiter(chain(state.values(), goals.values(), protected.values()),
                                 np.float64, len(self._select_where))
        except (TypeError, ValueError):  # not numbers
            values = None
        result = None if values is None else compiled.select(
            values, self._select_where, self._select_counts, self._select_use, self._a,
            self._threshold, max_cycles)
        if result is None or result[0] == -2:  # nothing changed: encode says what is wrong
            self.encode(state, goals, protected)
            raise ValueError(f"bad situation values: {dict(state)}, {dict(goals)}, "
                             f"{dict(protected)}")
        win, ties, cycles, self._threshold, threshold = result
        if ties > 1:  # the rng chooses among the tied, as cycle_encoded does
            winners = compiled.winners(compiled.seen[win])
            win = int(winners[self._rng.integers(winners.size)])
            self._a[win] *= self.params.retention
            self._threshold = float(self.params.theta)
        return win, cycles, compiled.seen, threshold, compiled.executable

    def run(self, inputs: Inputs, max_cycles: int) -> tuple[Cycle, int]:
        """Cycle until a module is selected or ``max_cycles`` ran: (last cycle, cycles)."""
        if max_cycles < 1:
            raise ValueError(f"max_cycles must be >= 1, got {max_cycles}")
        for k in range(1, max_cycles + 1):
            c = self.cycle_encoded(inputs)
            if c.selected is not None:
                return c, k
        return c, max_cycles
