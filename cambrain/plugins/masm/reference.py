"""A plain-loop implementation of the same MASM formulas, for checking and benchmarking.

It follows the formulas of DESIGN section 6 term by term over Python sets and dicts, with
the interpretations documented in :mod:`cambrain.plugins.masm.network` (no self-links,
conflictor capped per pair, mutual conflict: only the stronger inhibits).  It is
deliberately unoptimised: it is the readable definition the vectorised network is
tested against.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from .links import normalise_lists


class ReferenceCycle:
    """Same fields as :class:`cambrain.plugins.masm.network.Cycle` (plain dict)."""

    def __init__(self, selected: str | None, activations: dict[str, float],
                 threshold: float) -> None:
        self.selected, self.activations, self.threshold = selected, activations, threshold


class ReferenceNetwork:
    """Maes's network, one Python loop per formula."""

    def __init__(self, lists: Mapping[str, Sequence[Iterable[str]]], *, pi: float = 4.5,
                 theta: float = 3.0, phi: float = 1.2, gamma: float = 0.8,
                 delta: float = 1.0, decay: float = 0.9, retention: float = 0.0,
                 seed: int = 0) -> None:
        lists = normalise_lists(lists)
        self.modules = list(lists)
        self.c = {x: set(v[0]) for x, v in lists.items()}
        self.a_list = {x: set(v[1]) for x, v in lists.items()}
        self.d = {x: set(v[2]) for x, v in lists.items()}
        self.pi, self.theta0, self.phi, self.gamma, self.delta = pi, theta, phi, gamma, delta
        self.decay, self.retention, self.seed = decay, retention, seed
        self.reset()

    def reset(self) -> None:
        self.activations = {x: 0.0 for x in self.modules}
        self.threshold = self.theta0
        self.rng = np.random.default_rng(self.seed)

    def _count(self, lists: dict[str, set[str]], j: str) -> int:
        return sum(1 for x in self.modules if j in lists[x])

    def cycle(self, state: Mapping[str, object], goals: Mapping[str, float] | None = None,
              protected: Mapping[str, float] | None = None) -> ReferenceCycle:
        goals, protected = goals or {}, protected or {}
        S = {j for j, v in state.items() if v >= 0.5}
        G = {j: g for j, g in goals.items() if g > 0}
        R = {j: g for j, g in protected.items() if g > 0}
        c, add, d = self.c, self.a_list, self.d
        M = lambda j: self._count(c, j)  # noqa: E731
        A = lambda j: self._count(add, j)  # noqa: E731
        U = lambda j: self._count(d, j)  # noqa: E731
        prev = self.activations
        executable = {x: c[x] <= S for x in self.modules}
        new = {}
        for x in self.modules:
            value = prev[x]
            value += sum(self.phi / M(j) / len(c[x]) for j in S & c[x])
            value += sum(self.gamma * g / A(j) / len(add[x]) for j, g in G.items()
                         if j in add[x])
            value -= sum(self.delta * g / U(j) / len(d[x]) for j, g in R.items() if j in d[x])
            new[x] = value
        for x in self.modules:
            for y in self.modules:
                if x == y:
                    continue
                if not executable[x]:  # backward: x's false preconditions that y adds
                    new[y] += prev[x] * sum(1.0 / A(j) / len(add[y])
                                            for j in c[x] & add[y] if j not in S)
                else:  # forward: x's false add-list names that y needs
                    new[y] += prev[x] * (self.phi / self.gamma) * sum(
                        1.0 / M(j) / len(c[y]) for j in add[x] & c[y] if j not in S)
        for x in self.modules:
            for y in self.modules:
                if x == y:
                    continue
                k = sum(1.0 / U(j) / len(d[y]) for j in c[x] & d[y] & S)
                if k == 0:
                    continue
                y_conflicts_x = bool(c[y] & d[x] & S)
                if prev[x] < prev[y] and y_conflicts_x:
                    continue
                new[y] -= min(prev[y], prev[x] * (self.delta / self.gamma) * k)
        for x in self.modules:
            new[x] = max(new[x], 0.0)
        total = sum(new.values())
        if total > 0:
            for x in self.modules:
                new[x] = new[x] / total * (self.pi * len(self.modules))
        seen = dict(new)
        threshold = self.threshold
        candidates = [x for x in self.modules if executable[x] and new[x] >= threshold]
        selected = None
        if candidates:
            best = max(new[x] for x in candidates)
            winners = [x for x in candidates if new[x] == best]
            selected = winners[0] if len(winners) == 1 else winners[
                self.rng.integers(len(winners))]
            new[selected] = new[selected] * self.retention
            self.threshold = self.theta0
        else:
            self.threshold = threshold * self.decay
        self.activations = new
        return ReferenceCycle(selected, seen, threshold)
