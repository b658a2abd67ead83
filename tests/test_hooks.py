"""One test per hook of ``cambrain.core.hookspecs``, each through a real plugin object.

``test_every_hook_is_documented_and_tested`` keeps this file and docs/plugins.md in step
with the hookspecs.
"""

from __future__ import annotations

import inspect
import re
from pathlib import Path

import attrs
import numpy as np
import pytest

from cambrain.core import (
    Decision,
    MotorCommand,
    PluginError,
    Registry,
    StepRecord,
    build,
    hookimpl,
    hookspecs,
    parse_scenario,
)
from cambrain.core.registry import BUILTIN_PLUGINS

from .plugin_fixtures import PointRobotPlugin, point_scenario_raw

ROOT = Path(__file__).resolve().parent.parent
HOOKS = sorted(n for n, f in inspect.getmembers(hookspecs, inspect.isfunction)
               if n.startswith("cambrain_"))


def registry_with(*plugins) -> Registry:
    return Registry(builtins=BUILTIN_PLUGINS, entry_points=False,
                    extra=(PointRobotPlugin(), *plugins))


def run_point(registry, raw=None, observers=()):
    scenario = parse_scenario(raw or point_scenario_raw())
    built = build(scenario, registry)
    return built, built.run(observers)


def test_every_hook_is_documented_and_tested():
    docs = (ROOT / "docs" / "plugins.md").read_text()
    documented = set(re.findall(r"^## `?(cambrain_\w+)`?", docs, flags=re.M))
    tested = {n[len("test_"):] for n, _ in inspect.getmembers(
        __import__(__name__, fromlist=["x"]), inspect.isfunction) if n.startswith("test_")}
    assert HOOKS, "no hookspecs found"
    missing_docs = [h for h in HOOKS if h not in documented]
    missing_tests = [h for h in HOOKS if h not in tested]
    assert not missing_docs, f"hooks without a section in docs/plugins.md: {missing_docs}"
    assert not missing_tests, f"hooks without a test_<hook> here: {missing_tests}"


@attrs.define
class Spin:
    speed: float = 30.0

    def reset(self, rng):
        pass

    def act(self, percept):
        return MotorCommand(-self.speed, self.speed)


def test_cambrain_register_behaviors():
    class P:
        @hookimpl
        def cambrain_register_behaviors(self, register):
            register("spin", Spin)

    reg = registry_with(P())
    assert "spin" in reg.known("behaviors")
    raw = point_scenario_raw(steps=20)
    raw["behaviors"]["cruising"].update(kind="spin", speed=20.0)
    built, result = run_point(reg, raw)
    assert result.selections["cruising"] == 20
    assert built.behaviors[1].module.inner.speed == 20.0
    assert result.distance == pytest.approx(0.0, abs=1e-9)  # spinning in place


def test_cambrain_register_arbiters():
    class Last:
        def reset(self, rng):
            pass

        def decide(self, situation, behaviors):
            b = behaviors[-1]
            return Decision(b.module.act(situation.percept), {b.name: 1.0}, {"x": 1.0})

    class P:
        @hookimpl
        def cambrain_register_arbiters(self, register):
            register("last", Last)

    reg = registry_with(P())
    raw = point_scenario_raw(steps=30)
    raw["arbiter"] = {"kind": "last"}
    _, result = run_point(reg, raw)
    assert result.selections == {"turning": 0, "cruising": 30}


def test_cambrain_register_backends():
    reg = registry_with()
    assert "point" in reg.known("backends")
    built, result = run_point(reg, point_scenario_raw(steps=50))
    assert result.steps == 50 and result.stop_reason == "max_steps"
    # 50 steps at 60 mm/s for 0.1 s each, straight up from y = 100
    assert built.backend.pose[1] == pytest.approx(100 + 50 * 6.0)


def test_cambrain_register_sensors():
    @attrs.frozen
    class HighUp:
        y: float

        def value(self, percept):
            return 1.0 if percept.pose.y > self.y else 0.0

    class P:
        @hookimpl
        def cambrain_register_sensors(self, register):
            register("high_up", HighUp)

    reg = registry_with(P())
    raw = point_scenario_raw(steps=40)
    raw["sensors"]["high"] = {"kind": "high_up", "y": 200.0}
    seen = []

    class Watch:
        @hookimpl
        def cambrain_step(self, record):
            seen.append(record.situation.propositions["high"])

    run_point(reg, raw, [Watch()])
    assert seen[0] == 0.0 and seen[-1] == 1.0 and sorted(seen) == seen


def test_cambrain_register_goals():
    @attrs.frozen
    class Half:
        def strength(self, percept):
            return 0.5

    class P:
        @hookimpl
        def cambrain_register_goals(self, register):
            register("half", Half)

    reg = registry_with(P())
    raw = point_scenario_raw(steps=5)
    raw["goals"]["explore"] = {"kind": "half", "protected": True}
    got = []

    class Watch:
        @hookimpl
        def cambrain_step(self, record):
            got.append((record.situation.goals["explore"], record.situation.protected))

    run_point(reg, raw, [Watch()])
    assert got[0] == (0.5, {"explore": 0.5})


def test_cambrain_register_tasks():
    class Task:
        def __init__(self, steps=10):
            self.steps = steps

    class P:
        @hookimpl
        def cambrain_register_tasks(self, register):
            register("count_to_ten", Task)

    reg = registry_with(P())
    assert reg.factory("tasks", "count_to_ten")(steps=3).steps == 3
    info = next(i for i in reg.plugins() if i.kinds.get("tasks") == ("count_to_ten",))
    assert "cambrain_register_tasks" in info.hooks


def test_cambrain_register_batched_backends():
    """A batched form of the point robot, under its kind name; tasks get it through the
    registry (``make_batched``) and it declares the single robot's spec."""
    from cambrain.core.batched import BatchedBackend, BatchStep, make_batched
    from tests.plugin_fixtures import PointRobot

    class PointBatch:
        def __init__(self, arena, dt=0.1, seed=0, max_speed=80.0):
            self.dt, self.arena = dt, arena
            self._spec = PointRobot(arena, None, dt, max_speed).spec()

        def spec(self):
            return self._spec

        def free_poses(self, n, rng, clearance=5.0):
            return np.column_stack([rng.uniform(10, 90, (n, 2)), np.zeros(n)])

        def clearance(self, xy):
            return np.full(len(xy), 10.0)

        def reset(self, starts, seeds=None):
            self.pose = np.array(starts, float)
            return self._step()

        def step(self, commands):
            v = np.clip(commands, -self._spec.max_speed, self._spec.max_speed).mean(axis=1)
            self.pose[:, 0] += v * self.dt
            return self._step()

        def close(self):
            pass

        def _step(self):
            n = len(self.pose)
            return BatchStep({r.name: np.zeros((n, *r.shape)) for r in self._spec.readings},
                             self.pose.copy(), {f: np.zeros(n) for f in self._spec.fact_names})

    class P:
        @hookimpl
        def cambrain_register_batched_backends(self, register):
            register("point", PointBatch)

    reg = registry_with(P())
    batch = make_batched("point", arena=parse_scenario(point_scenario_raw()).arena,
                         registry=reg, max_speed=40.0)
    assert isinstance(batch, BatchedBackend) and batch.spec().max_speed == 40.0
    step = batch.reset(batch.free_poses(3, np.random.default_rng(0)))
    step = batch.step(np.full((3, 2), 100.0))
    assert set(step.readings) == {"ir", "light"} and step.n == 3
    assert "khepera" in reg.known("batched_backends")
    with pytest.raises(PluginError, match=r"unknown batched_backend kind 'sonar'.*khepera"):
        make_batched("sonar", arena=batch.arena, registry=reg)


def test_cambrain_run_started():
    started = []

    class Watch:
        @hookimpl
        def cambrain_run_started(self, run):
            started.append((run.scenario.name, run.backend.pose[:2], len(run.behaviors)))

    run_point(registry_with(), observers=[Watch()])
    assert started == [("point", [500.0, 100.0], 2)]


def test_cambrain_step():
    records: list[StepRecord] = []

    class Watch:
        @hookimpl
        def cambrain_step(self, record):
            records.append(record)

    _, result = run_point(registry_with(), point_scenario_raw(steps=25), [Watch()])
    assert [r.step for r in records] == list(range(25))
    assert records[-1].percept.battery == result.battery_final == 1000 - 25
    assert all(r.decision.selected == "cruising" for r in records)


def test_cambrain_run_finished():
    finished = []

    class Watch:
        @hookimpl
        def cambrain_run_finished(self, run, result):
            finished.append((result.steps, result.stop_reason, result.alive))

    # a battery of 30 steps empties before the step budget
    run_point(registry_with(), point_scenario_raw(steps=100, battery=30), [Watch()])
    assert finished == [(30, "battery_empty", False)]


def test_observers_are_removed_after_the_run():
    reg = registry_with()
    calls = []

    class Watch:
        @hookimpl
        def cambrain_step(self, record):
            calls.append(record.step)

    run_point(reg, point_scenario_raw(steps=3), [Watch()])
    run_point(reg, point_scenario_raw(steps=3))
    assert calls == [0, 1, 2]


def test_random_streams_are_seeded_per_behavior():
    draws = []

    @attrs.define
    class Noisy:
        rng: np.random.Generator | None = None

        def reset(self, rng):
            self.rng = rng

        def act(self, percept):
            draws.append(self.rng.random())
            return MotorCommand(10, 10)

    class P:
        @hookimpl
        def cambrain_register_behaviors(self, register):
            register("noisy", Noisy)

    raw = point_scenario_raw(steps=5)
    raw["behaviors"]["cruising"]["kind"] = "noisy"
    run_point(registry_with(P()), raw)
    first = list(draws)
    draws.clear()
    run_point(registry_with(P()), raw)
    assert first == draws and len(set(first)) == 5
