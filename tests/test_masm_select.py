"""``MaesNetwork.select``, a control step in one kernel call, equals encoding and cycling.

The arbiter of every scenario run calls ``select``; these tests hold it to ``run(encode(...))``
on the numpy path (links cached per truth vector) and on the compiled path through
:class:`Cycle` objects: the same winner, cycles, activations, threshold and executable
modules every step, the same state after it, ties broken by the same rng draws.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.core import Behavior, MotorCommand, Situation
from cambrain.plugins.masm import MaesNetwork, MasmArbiter

from .test_masm_properties import cycles, networks


def nets(lists, params, seed):
    return [MaesNetwork.from_lists(lists, **params, seed=seed, compiled=c)
            for c in (True, True, False)]


@settings(max_examples=300, deadline=None)
@given(net=networks(max_modules=10), seed=st.integers(0, 2**16),
       retention=st.sampled_from([0.0, 0.5, 0.9]), max_cycles=st.integers(1, 6))
def test_select_equals_run_of_encode_on_both_paths(net, seed, retention, max_cycles):
    lists, params, situations = net
    fast, slow, numpy_net = nets(lists, {**params, "retention": retention}, seed)
    for state, goals, protected in cycles(situations):
        win, k, acts, threshold, executable = fast.select(state, goals, protected,
                                                          max_cycles)
        acts, executable = acts.copy(), executable.copy()
        for other in (slow, numpy_net):
            c, cycles_run = other.run(other.encode(state, goals, protected), max_cycles)
            assert (win, k, threshold) == (c.index, cycles_run, c.threshold)
            assert np.array_equal(acts, c.activations.array)
            assert np.array_equal(executable, c.executable)
            assert np.array_equal(fast.activations.array, other.activations.array)
            assert fast.threshold == other.threshold


def test_ties_are_broken_by_the_networks_rng():
    """Two identical modules tie every time they win: the draws match the cycle path's."""
    lists = {"a": (["p"], ["g"], []), "b": (["p"], ["g"], [])}
    fast, slow, _ = nets(lists, {"names": ["p", "g"]}, 11)
    picks = []
    for _ in range(40):
        win = fast.select({"p": 1.0}, {"g": 1.0}, {}, 5)[0]
        c, _ = slow.run(slow.encode({"p": 1.0}, {"g": 1.0}), 5)
        assert win == c.index
        picks.append(win)
    assert set(picks) == {0, 1}  # both won: the rng chose, not the order


@pytest.mark.parametrize(("state", "goals", "message"), [
    ({"nope": 1.0}, {}, "unknown name 'nope' in state"),
    ({"p": 1.0}, {"nope": 1.0}, "unknown name 'nope' in goals"),
    ({"p": 1.0}, {"g": -1.0}, "goals strength of 'g' must be finite and >= 0, got -1.0"),
    ({"p": 1.0}, {"g": math.nan}, "goals strength of 'g' must be finite and >= 0, got nan"),
    ({"p": 1.0}, {"g": math.inf}, "goals strength of 'g' must be finite and >= 0, got inf"),
])
def test_bad_situations_are_refused_as_encode_refuses_them(state, goals, message):
    net = MaesNetwork.from_lists({"a": (["p"], ["g"], [])}, names=["p", "g"])
    before = (net.activations.array, net.threshold)
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        net.select(state, goals, {}, 3)
    assert np.array_equal(net.activations.array, before[0]) and net.threshold == before[1]
    assert net.select({"p": 1.0}, {"g": 1.0}, {}, 3)[0] == 0  # still works afterwards


class Still:
    def act(self, percept):
        return MotorCommand.stop()


def test_arbiter_traces_equal_the_numpy_networks():
    """The arbiter over the compiled network (``select`` in one call) and over the numpy
    network (``select`` falls back to encode and run): the same decisions and traces,
    including steps that time out and hold the previous behaviour."""
    behaviors = tuple(Behavior(name, Still(), pre, add, dele) for name, pre, add, dele in [
        ("charge", ("home",), ("full",), ()), ("seek", ("far",), ("home",), ()),
        ("roam", ("free",), (), ("home",)), ("flee", ("close",), ("free",), ())])
    fast, slow = (MasmArbiter(theta=7.0, max_cycles=1) for _ in range(2))
    for arb in (fast, slow):
        arb.prepare(behaviors, ("home", "far", "free", "close"), ("full",))
        arb.reset(np.random.default_rng(5))
    p = slow.params
    slow.network = MaesNetwork.from_lists(
        {b.name: (b.preconditions, b.add_list, b.delete_list) for b in behaviors},
        pi=p.pi, theta=p.theta, phi=p.phi, gamma=p.gamma, delta=p.delta, decay=p.decay,
        seed=np.random.default_rng(5), names=("home", "far", "free", "close", "full"),
        compiled=False)
    rng = np.random.default_rng(3)
    held = stopped = 0
    for step in range(400):
        state = {n: float(v) for n, v in zip(("home", "far", "free", "close"),
                                             rng.random(4) < 0.5, strict=True)}
        situation = Situation(step, None, state, {"full": float(rng.random())}, {})
        a, b = fast.decide(situation, behaviors), slow.decide(situation, behaviors)
        assert a.active == b.active and a.trace == b.trace
        held += int(a.trace["held"])
        stopped += int(a.trace["timed_out"] and not a.trace["held"])
    assert held > 0 and stopped > 0  # both ways of timing out ran
