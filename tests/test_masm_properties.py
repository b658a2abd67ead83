"""Hypothesis invariants of the MASM network over generated networks and situations.

``networks`` and ``cycles`` are also used by test_masm_reference.py.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.plugins.masm import MaesNetwork

PROPS = [f"p{i}" for i in range(7)]
GOALS = [f"g{i}" for i in range(3)]


# 0 (the link switched off) or a real coefficient: a tiny one like 5e-324 only tests in
# which order two float codes underflow (the normalisation to pi then blows 0 vs 5e-324
# up to 0 vs 1)
coefficient = st.one_of(st.just(0.0), st.floats(1e-3, 3.0))


@st.composite
def networks(draw, max_modules: int = 7):
    """(lists, params, situations): a random network and a few situations to cycle on.

    ``params`` includes ``names``, every proposition and goal the situations use."""
    props = PROPS[: draw(st.integers(1, len(PROPS)))]
    goals = GOALS[: draw(st.integers(0, len(GOALS)))]
    names = props + goals
    n = draw(st.integers(1, max_modules))
    subset = lambda pool, k: st.lists(st.sampled_from(pool), max_size=k, unique=True)  # noqa: E731
    lists = {f"m{i}": (draw(subset(props, 3)), draw(subset(names, 3)), draw(subset(names, 2)))
             for i in range(n)}
    params = {
        "pi": draw(st.floats(0.5, 10.0)),
        "theta": draw(st.floats(0.1, 10.0)),
        "phi": draw(coefficient),
        "gamma": draw(st.floats(0.1, 3.0)),
        "delta": draw(coefficient),
        "names": names,
    }
    strength = st.floats(0.0, 1.0, allow_subnormal=False)
    situations = []
    for _ in range(draw(st.integers(1, 4))):
        state = {p: draw(st.booleans()) for p in props}
        g = {j: draw(strength) for j in goals}
        protected = {j: g[j] for j in goals if draw(st.booleans())}
        situations.append((state, g, protected, draw(st.integers(1, 4))))
    return lists, params, situations


def cycles(situations):
    """Every (state, goals, protected) to cycle on, in order."""
    for state, goals, protected, repeat in situations:
        for _ in range(repeat):
            yield state, goals, protected


EXAMPLES = settings(max_examples=250, deadline=None)


def executable(lists, state, module):
    return all(state.get(p, False) for p in lists[module][0])


@EXAMPLES
@given(networks())
def test_activation_threshold_and_selection_invariants(case):
    lists, params, situations = case
    net = MaesNetwork.from_lists(lists, **params, seed=1)
    for state, goals, protected in cycles(situations):
        before = net.threshold
        c = net.cycle(state, goals, protected)
        acts = c.activations.array
        assert np.all(acts >= 0.0)
        if acts.any():
            assert acts.mean() == pytest.approx(params["pi"], rel=1e-9)
        assert c.threshold == before
        runnable = [m for m in lists if executable(lists, state, m)]
        eligible = [m for m in runnable if c.activations[m] >= c.threshold]
        if c.selected is None:
            assert not eligible
            assert net.threshold == pytest.approx(0.9 * before, rel=1e-12)
            assert np.array_equal(net.activations.array, acts)
        else:
            assert c.selected in eligible
            assert c.activations[c.selected] == max(c.activations[m] for m in eligible)
            assert net.threshold == params["theta"]
            assert net.activations[c.selected] == 0.0
            others = [m for m in lists if m != c.selected]
            assert all(net.activations[m] == c.activations[m] for m in others)


def _margin_ok(c, lists, state, rel=1e-7):
    """True when the winner (if any) is clear of the runner-up and of the threshold."""
    acts = [c.activations[m] for m in lists if executable(lists, state, m)]
    if not acts:
        return True
    acts.sort(reverse=True)
    scale = max(1.0, acts[0])
    if abs(acts[0] - c.threshold) < rel * scale:
        return False
    return len(acts) < 2 or acts[0] - acts[1] > rel * scale


def _conflict_near_tie(activations, lists, state, rel=1e-9):
    """True when two mutually conflicting modules have nearly equal activations: the
    "only the stronger inhibits" rule is discontinuous there, so one rounding step
    (a different summation order) may flip which of them inhibits."""
    true = {j for j, v in state.items() if v}
    for x in lists:
        for y in lists:
            if x < y and set(lists[x][0]) & set(lists[y][2]) & true \
                    and set(lists[y][0]) & set(lists[x][2]) & true:
                ax, ay = activations[x], activations[y]
                if ax != 0.0 and abs(ax - ay) <= rel * max(abs(ax), abs(ay)):
                    return True
    return False


def _permuted(lists, rng):
    order = list(lists)
    rng.shuffle(order)
    out = {}
    for m in order:
        out[m] = tuple(list(rng.permutation(entry)) if entry else [] for entry in lists[m])
    return out


@EXAMPLES
@given(networks(), st.integers(0, 2**32 - 1))
def test_result_independent_of_listing_order(case, perm_seed):
    lists, params, situations = case
    rng = np.random.default_rng(perm_seed)
    a = MaesNetwork.from_lists(lists, **params, seed=0)
    b = MaesNetwork.from_lists(_permuted(lists, rng), **params, seed=0)
    for state, goals, protected in cycles(situations):
        if _conflict_near_tie(a.activations, lists, state):
            break
        shuffled = dict(sorted(state.items(), key=lambda kv: rng.random()))
        ca = a.cycle(state, goals, protected)
        cb = b.cycle(shuffled, dict(reversed(goals.items())), protected)
        for m in lists:
            assert cb.activations[m] == pytest.approx(ca.activations[m], rel=1e-9, abs=1e-9)
        if not _margin_ok(ca, lists, state):
            break  # a near-tie may go either way; later cycles are no longer comparable
        assert ca.selected == cb.selected


@EXAMPLES
@given(networks(), st.integers(0, 1000))
def test_same_inputs_same_outputs(case, seed):
    lists, params, situations = case
    a = MaesNetwork.from_lists(lists, **params, seed=seed)
    b = MaesNetwork.from_lists(lists, **params, seed=seed)
    for _ in range(2):
        for state, goals, protected in cycles(situations):
            ca, cb = a.cycle(state, goals, protected), b.cycle(state, goals, protected)
            assert ca.selected == cb.selected and ca.threshold == cb.threshold
            assert np.array_equal(ca.activations.array, cb.activations.array)
        a.reset()
        b.reset()
