"""Run metrics mean what docs/outputs.md says: ``recharges`` counts visits to the charger
that refilled the battery, ``charging_steps`` the steps in which the battery was charged."""

from __future__ import annotations

import attrs
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cambrain.core import MotorCommand, Percept, Registry, build, hookimpl, parse_scenario
from cambrain.core.metrics import RunMetrics, recharged_fact
from cambrain.core.registry import BUILTIN_PLUGINS
from cambrain.core.spec import Action, BackendSpec, Fact, Reading
from cambrain.core.types import RunResult

#: (steps, left, right) mm/s: into the recharge area, stop 3, creep on, stop 2 (the same
#: visit), out of the area, back in (reversing), stop 4, out again.
SCRIPT = [(30, 80, 80), (3, 0, 0), (5, 80, 80), (2, 0, 0), (20, 80, 80),
          (20, -80, -80), (4, 0, 0), (20, -80, -80)]


@attrs.define
class Scripted:
    """Drives the wheel speeds of ``SCRIPT``, one segment after the other."""

    script: list = attrs.field(factory=lambda: list(SCRIPT))
    step: int = 0

    def reset(self, rng):
        self.step = 0

    def act(self, percept):
        self.step += 1
        n = self.step
        for steps, left, right in self.script:
            if n <= steps:
                return MotorCommand(left, right)
            n -= steps
        return MotorCommand.stop()


class ScriptPlugin:
    @hookimpl
    def cambrain_register_behaviors(self, register):
        register("scripted", Scripted)


class Tally:
    """Counts from the percepts themselves, independently of RunMetrics."""

    def __init__(self):
        self.charging = self.visits = 0
        self._counted = False

    @hookimpl
    def cambrain_step(self, record):
        info = record.percept.info
        inside = info["in_recharge_area"] > 0
        if not inside:
            self._counted = False
        if info["recharged"] > 0:
            self.charging += 1
            if inside and not self._counted:
                self.visits += 1
                self._counted = True


def scripted_scenario() -> dict:
    return {
        "scenario": {"name": "two-visits", "seed": 1, "dt": 0.1,
                     "max_steps": sum(s for s, _, _ in SCRIPT)},
        "backend": {"kind": "khepera", "noise": {"ir": 0.0, "light": 0.0}},
        "arena": {"size": [1000, 1000],
                  "regions": {"recharge_area": {"circle": [500, 500, 100]}}},
        "robot": {"start": {"at": [300, 500], "heading": 0},
                  "battery": {"initial": 500, "max": 2500, "cost_per_step": 1,
                              "recharge_per_step": 10}},
        "sensors": {"in_recharge_area": {"kind": "in_region", "region": "recharge_area"}},
        "goals": {"full_battery": {"kind": "battery_deficit"}},
        "behaviors": {"driving": {"kind": "scripted"}},
        "arbiter": {"kind": "priority"},
    }


def test_two_visits_to_the_charger_count_two_recharges_and_every_charging_step():
    registry = Registry(builtins=BUILTIN_PLUGINS, entry_points=False, extra=[ScriptPlugin()])
    tally = Tally()
    result = build(parse_scenario(scripted_scenario()), registry).run([tally])
    assert result.stop_reason == "max_steps"
    assert result.recharges == 2
    assert result.charging_steps == 3 + 2 + 4
    assert (tally.visits, tally.charging) == (result.recharges, result.charging_steps)
    assert result.battery_final == 500 - result.steps + 10 * result.charging_steps
    assert result.to_dict()["charging_steps"] == 9


def _spec(*facts: Fact) -> BackendSpec:
    return BackendSpec(readings=(Reading("r", (1,), 0.0, 1.0),), action=Action(1.0),
                       facts=facts)


def _percept(**info: float) -> Percept:
    return Percept({"r": [0.0]}, battery=1.0, battery_max=1.0, info=info)


steps = st.lists(st.tuples(st.booleans(), st.booleans()), max_size=60)


@given(steps)
def test_recharges_count_region_stretches_that_charged(trace):
    """Any trace of (inside, charged): one recharge per stretch inside the region with a
    charging step in it; charging_steps counts every charging step (also outside)."""
    metrics = RunMetrics(_spec(recharged_fact("", "in_area"), Fact("in_area")))
    for inside, charged in trace:
        metrics.step(_percept(in_area=float(inside), recharged=1.0 if charged else 0.0))
    result = _result(metrics)
    stretches, current = [], None
    for inside, charged in trace:
        on = inside or charged
        if not on:
            current = None
            continue
        if current is None:
            current = []
            stretches.append(current)
        current.append(charged)
    assert result.recharges == sum(any(s) for s in stretches)
    assert result.charging_steps == sum(c for _, c in trace)


@given(st.lists(st.booleans(), max_size=60))
def test_without_a_region_a_stretch_of_charging_steps_is_one_recharge(trace):
    metrics = RunMetrics(_spec(recharged_fact("", None)))
    for charged in trace:
        metrics.step(_percept(recharged=float(charged)))
    starts = sum(1 for i, c in enumerate(trace) if c and (i == 0 or not trace[i - 1]))
    result = _result(metrics)
    assert (result.recharges, result.charging_steps) == (starts, sum(trace))


def _result(metrics: RunMetrics) -> RunResult:
    result = RunResult("t", 0)
    metrics.write(result)
    return result


@pytest.mark.parametrize("fact, message", [
    (Fact("x", counts="nonsense"), "counts 'nonsense', which is not a counter of RunResult"),
    (Fact("x", steps="scenario"), "counts 'scenario', which is not a counter"),
    (Fact("x", counts="recharges", within="in_nowhere"),
     "within 'in_nowhere', which the backend does not declare"),
])
def test_a_fact_that_feeds_no_real_counter_is_refused(fact, message):
    with pytest.raises(ValueError, match=message):
        RunMetrics(_spec(fact))
