"""The compiled MASM cycle gives the numpy path's activations and choices, bit for bit."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.plugins.masm import MaesNetwork
from cambrain.plugins.masm.kernels import pairwise_sum

from .test_masm_properties import cycles, networks


def pair(lists, params, seed=0):
    return (MaesNetwork.from_lists(lists, **params, seed=seed, compiled=True),
            MaesNetwork.from_lists(lists, **params, seed=seed, compiled=False))


@settings(max_examples=300, deadline=None)
@given(net=networks(max_modules=12), seed=st.integers(0, 2**16))
def test_compiled_cycle_equals_numpy_cycle(net, seed):
    """Random networks, parameters and changing or repeating situations: the same winner,
    activations, threshold and executable set every cycle (ties drawn from the same rng)."""
    lists, params, situations = net
    compiled, numpy_net = pair(lists, params, seed)
    assert compiled._compiled is not None and numpy_net._compiled is None
    for state, goals, protected in cycles(situations):
        a = compiled.cycle(state, goals, protected)
        b = numpy_net.cycle(state, goals, protected)
        assert a.selected == b.selected and a.threshold == b.threshold
        assert np.array_equal(a.activations.array, b.activations.array)
        assert np.array_equal(a.executable, b.executable)
        assert np.array_equal(compiled.activations.array, numpy_net.activations.array)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 700), seed=st.integers(0, 2**16), scale=st.floats(1e-3, 1e6))
def test_pairwise_sum_is_numpys_sum(n, seed, scale):
    a = np.random.default_rng(seed).random(n) * scale
    assert pairwise_sum(a, 0, n) == a.sum()


def test_random_large_network_same_on_both_paths():
    rng = np.random.default_rng(4)
    n, names = 300, [f"p{i}" for i in range(600)]
    pick = lambda k: list(rng.choice(names, k, replace=False))  # noqa: E731
    lists = {f"m{i}": (pick(rng.integers(1, 4)), pick(rng.integers(1, 4)),
                       pick(rng.integers(0, 3))) for i in range(n)}
    compiled, numpy_net = pair(lists, {"names": names})
    for _ in range(30):  # a new situation every cycle
        state = {j: bool(v) for j, v in zip(names, rng.random(600) < 0.5, strict=True)}
        goals = {j: 1.0 for j in names[:150]}
        a, b = compiled.cycle(state, goals), numpy_net.cycle(state, goals)
        assert a.selected == b.selected
        assert np.array_equal(a.activations.array, b.activations.array)
