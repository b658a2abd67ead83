"""The ``masm`` arbiter: building from behaviours, the per-step cycle loop, the trace and
what happens when no module is selected within ``max_cycles``."""

from __future__ import annotations

import numpy as np
import pytest

from cambrain.core import (
    Behavior,
    MotorCommand,
    ScenarioError,
    Situation,
    default_registry,
    load_scenario,
)
from cambrain.core.factories import instantiate
from cambrain.plugins.masm import MasmArbiter

from .fixed_modules import PERCEPT, Fixed


def situation(props, goals=None, protected=None, step=0):
    return Situation(step, PERCEPT, props, goals or {}, protected or {})


def two_modules():
    """A needs b (true) and adds nothing; B needs q (never true) and serves a strong goal."""
    return [Behavior("A", Fixed(10, 10), ("b",), (), ()),
            Behavior("B", Fixed(-10, 10), ("q",), ("g",), ())]


def test_selected_behaviour_acts_and_trace_has_activations():
    behaviors = two_modules()
    arb = MasmArbiter(theta=1.0)
    arb.prepare(behaviors, ("b", "q"), ("g",))
    arb.reset(np.random.default_rng(0))
    d = arb.decide(situation({"b": 1.0, "q": 0.0}, {"g": 10.0}), behaviors)
    assert d.active == {"A": 1.0} and d.command == MotorCommand(10, 10)
    assert behaviors[0].module.calls == 1 and behaviors[1].module.calls == 0
    assert set(d.trace) >= {"activation/A", "activation/B", "threshold", "cycles",
                            "timed_out", "held"}
    assert d.trace["activation/A"] + d.trace["activation/B"] == pytest.approx(2 * 4.5)
    assert d.trace["threshold"] == 1.0 and d.trace["cycles"] == 1.0
    assert d.trace["timed_out"] == 0.0


def test_after_max_cycles_the_previous_behaviour_is_held_while_executable_else_stop():
    """Step 0: A wins (1.17 >= 1.0).  Step 1: A = 1.2 of a total 17.03 -> 0.63 < 1.0 and B is
    not executable: no selection in the one allowed cycle -> A (still executable) is held.
    Step 2: b false -> nothing executable, the previous one no longer applies -> stop."""
    behaviors = two_modules()
    arb = MasmArbiter(theta=1.0, max_cycles=1)
    arb.reset(np.random.default_rng(0))  # no prepare: built lazily in decide
    goals = {"g": 10.0}
    assert arb.decide(situation({"b": 1.0, "q": 0.0}, goals), behaviors).active == {"A": 1.0}
    held = arb.decide(situation({"b": 1.0, "q": 0.0}, goals), behaviors)
    assert held.active == {"A": 1.0} and held.command == MotorCommand(10, 10)
    assert held.trace["timed_out"] == 1.0 and held.trace["held"] == 1.0
    stopped = arb.decide(situation({"b": 0.0, "q": 0.0}, goals), behaviors)
    assert stopped.active == {} and stopped.command == MotorCommand(0, 0)
    assert stopped.trace["timed_out"] == 1.0 and stopped.trace["held"] == 0.0
    assert stopped.selected is None


def test_cycles_until_selection_within_one_step():
    behaviors = two_modules()
    arb = MasmArbiter(theta=1.0, max_cycles=50)
    arb.reset(np.random.default_rng(0))
    arb.decide(situation({"b": 1.0}, {"g": 10.0}), behaviors)
    d = arb.decide(situation({"b": 1.0}, {"g": 10.0}), behaviors)
    assert d.active == {"A": 1.0}
    assert d.trace["cycles"] > 1  # the threshold had to decay below A first
    assert d.trace["threshold"] < 1.0


def test_propositions_are_true_from_one_half():
    behaviors = [Behavior("A", Fixed(1, 1), ("p",), (), ())]
    arb = MasmArbiter(theta=1.0)
    arb.reset(np.random.default_rng(0))
    assert arb.decide(situation({"p": 0.49}), behaviors).active == {}
    assert arb.decide(situation({"p": 0.5}), behaviors).active == {"A": 1.0}


def test_same_seed_same_decisions():
    def run(seed):
        behaviors = [Behavior(n, Fixed(i, i), ("p",), (), ()) for i, n in enumerate("ABC")]
        arb = MasmArbiter()
        arb.prepare(behaviors, ("p",), ())
        arb.reset(np.random.default_rng(seed))
        return [arb.decide(situation({"p": 1.0}), behaviors).selected for _ in range(30)]
    assert run(7) == run(7)


@pytest.mark.parametrize("bad", [{"max_cycles": 0}, {"max_cycles": 2.5}, {"pi": -1},
                                 {"theta": "high"}])
def test_bad_parameters_raise_value_error(bad):
    with pytest.raises(ValueError):
        MasmArbiter(**bad)


def test_registered_and_bad_scenario_values_are_scenario_errors():
    registry = default_registry()
    assert "masm" in registry.known("arbiters")
    factory = registry.factory("arbiters", "masm")
    with pytest.raises(ScenarioError, match="max_cycles"):
        instantiate(factory, {"max_cycles": -3}, "arbiter", context=None)


def test_prepare_checks_the_scenario_lists(simple_path):
    scenario = load_scenario(simple_path, overrides=["arbiter.kind=masm"])
    behaviors = [Behavior(n, Fixed(0, 0), b.preconditions, b.add, b.delete)
                 for n, b in scenario.behaviors.items()]
    arb = MasmArbiter(**scenario.arbiter.params)
    arb.prepare(behaviors, tuple(scenario.sensors), tuple(scenario.goals))
    assert arb.network.modules == tuple(scenario.behaviors)
