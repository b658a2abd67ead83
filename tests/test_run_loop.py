"""Failures during a run stop it cleanly: named component, step, partial result kept."""

from __future__ import annotations

import math

import attrs
import pytest

from cambrain.core import MotorCommand, Registry, build, hookimpl, parse_scenario
from cambrain.core.registry import BUILTIN_PLUGINS

from .plugin_fixtures import PointRobotPlugin, point_scenario_raw


@attrs.define
class FailAt:
    """Drives straight, then misbehaves at step ``at`` in the way ``how`` says."""

    at: int = 10
    how: str = "raise"
    count: int = 0

    def reset(self, rng):
        self.count = 0

    def act(self, percept):
        self.count += 1
        if self.count > self.at:
            if self.how == "raise":
                raise RuntimeError("motor driver on fire")
            if self.how == "nan":
                return MotorCommand(math.nan, 0.0)
            if self.how == "fast":
                return MotorCommand(5000.0, 5000.0)
            if self.how == "ctrl-c":
                raise KeyboardInterrupt
            return "forward"
        return MotorCommand(40.0, 40.0)


class Faulty:
    @hookimpl
    def cambrain_register_behaviors(self, register):
        register("fail_at", FailAt)


@attrs.frozen
class NanSensor:
    def value(self, percept):
        return math.nan


class NanSensorPlugin:
    @hookimpl
    def cambrain_register_sensors(self, register):
        register("nan", lambda: NanSensor())


def make_registry():
    return Registry(builtins=BUILTIN_PLUGINS, entry_points=False,
                    extra=[PointRobotPlugin(), Faulty(), NanSensorPlugin()])


def run_failing(how, at=10):
    raw = point_scenario_raw(steps=100)
    raw["behaviors"]["cruising"].update(kind="fail_at", at=at, how=how)
    finished = []

    class Watch:
        @hookimpl
        def cambrain_run_finished(self, run, result):
            finished.append(result.steps)

    result = build(parse_scenario(raw), make_registry()).run([Watch()])
    return result, finished


@pytest.mark.parametrize("how, fragment", [
    ("raise", "RuntimeError: motor driver on fire"),
    ("nan", "finite"),
    ("fast", "beyond the robot's +-80.0 mm/s"),
    ("string", "not a MotorCommand"),
])
def test_faulty_behaviour_stops_the_run_at_its_step(how, fragment):
    result, finished = run_failing(how, at=10)
    assert result.stop_reason == "error"
    assert result.steps == 10 and finished == [10]
    assert "behaviour 'cruising' failed at step 10" in result.error
    assert fragment in result.error
    assert result.selections["cruising"] == 10


def test_ctrl_c_keeps_the_partial_result():
    result, finished = run_failing("ctrl-c", at=7)
    assert result.stop_reason == "interrupted" and result.steps == 7 and finished == [7]


def test_nan_sensor_is_named():
    raw = point_scenario_raw(steps=10)
    raw["sensors"]["broken"] = {"kind": "nan"}
    result = build(parse_scenario(raw), make_registry()).run()
    assert result.stop_reason == "error" and result.steps == 0
    assert "sensor 'broken' failed at step 0" in result.error


def test_result_to_dict_is_json_ready():
    import json
    raw = point_scenario_raw(steps=12)
    result = build(parse_scenario(raw), make_registry()).run()
    d = json.loads(json.dumps(result.to_dict()))
    assert d["steps"] == 12 and d["stop_reason"] == "max_steps"
    assert d["battery_final"] == 1000 - 12 and d["battery_min"] == 1000 - 12
    assert d["distance"] == pytest.approx(12 * 6.0)


def test_an_arbiter_command_beyond_the_robot_is_refused():
    from cambrain.core import Decision

    class TooFast:
        def reset(self, rng):
            pass

        def decide(self, situation, behaviors):
            return Decision(MotorCommand(500.0, 500.0), {}, {})

    class P:
        @hookimpl
        def cambrain_register_arbiters(self, register):
            register("too_fast", TooFast)

    raw = point_scenario_raw(steps=10)
    raw["arbiter"] = {"kind": "too_fast"}
    reg = make_registry()
    reg.add(P())
    result = build(parse_scenario(raw), reg).run()
    assert result.stop_reason == "error" and result.steps == 0
    assert "arbiter 'too_fast' failed at step 0" in result.error


@attrs.define
class BadReset:
    """A behaviour module (or arbiter) whose reset fails; it never gets to act."""

    def reset(self, rng):
        raise RuntimeError("calibration lost")

    def act(self, percept):
        return MotorCommand(40.0, 40.0)

    def decide(self, situation, behaviors):
        raise AssertionError("never reached")


class BadResetPlugin:
    @hookimpl
    def cambrain_register_behaviors(self, register):
        register("bad_reset", BadReset)

    @hookimpl
    def cambrain_register_arbiters(self, register):
        register("bad_reset", BadReset)


@pytest.mark.parametrize("override, what", [
    ("behaviors.going_straight.kind=bad_reset", "behaviour 'going_straight'"),
    ("arbiter.kind=bad_reset", "arbiter 'bad_reset'"),
])
def test_a_failing_reset_stops_the_run_like_a_failing_step(override, what):
    from cambrain.core import Registry, load_scenario, run_scenario

    from .conftest import ARENAS

    finished = []

    class Watch:
        @hookimpl
        def cambrain_run_finished(self, run, result):
            finished.append(result.stop_reason)

    scenario = load_scenario(ARENAS / "simple-programmed.toml", [override])
    result = run_scenario(scenario, [Watch()], Registry(extra=[BadResetPlugin()]))
    assert result.stop_reason == "error" and result.steps == 0 and finished == ["error"]
    assert result.error == f"{what} failed at reset: RuntimeError: calibration lost"


def test_an_observer_with_a_misspelt_hook_is_named():
    from cambrain.core import CambrainError

    class Typo:
        @hookimpl
        def cambrain_stpe(self, record):
            pass

    built = build(parse_scenario(point_scenario_raw(steps=3)), make_registry())
    with pytest.raises(CambrainError, match=r"observer Typo: .*cambrain_stpe"):
        built.run([Typo()])


def test_observers_see_their_run_only_and_plugins_see_every_run():
    """Observers go to the run, not to the shared plugin manager; an installed plugin's
    ``cambrain_step`` still sees every run's steps."""
    every: list[int] = []

    class Installed:
        @hookimpl
        def cambrain_step(self, record):
            every.append(record.step)

    class Mine:
        def __init__(self):
            self.steps: list[int] = []

        @hookimpl
        def cambrain_step(self, record):
            self.steps.append(record.step)
            assert self not in registry.pm.get_plugins()

    registry = make_registry()
    registry.add(Installed())
    a, b = Mine(), Mine()
    build(parse_scenario(point_scenario_raw(steps=4)), registry).run([a])
    build(parse_scenario(point_scenario_raw(steps=6)), registry).run([b])
    assert a.steps == [0, 1, 2, 3] and b.steps == list(range(6))
    assert every == [*range(4), *range(6)]
