"""The declared contracts (issue 10, part 1): a backend's spec is what everything reads.

- no Khepera number is written outside the Khepera plugins (the grep criterion, as a test);
- a reading added to a test backend's spec (and nothing else) is seen by a threshold
  proposition and by the rerun recording read back from disk;
- propositions, the vote arbiter and modules are checked against the spec at build;
- run metrics come from the facts the spec marks, and ``close()`` ends every run.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
from pathlib import Path

import attrs
import numpy as np
import pytest

from cambrain.core import (
    Action,
    BackendSpec,
    Fact,
    History,
    Percept,
    Reading,
    Registry,
    ScenarioError,
    build,
    hookimpl,
    load_scenario,
    parse_scenario,
    run_scenario,
)
from cambrain.core.interfaces import Backend, Closable
from cambrain.core.metrics import RunMetrics
from tests.plugin_fixtures import PointRobot, PointRobotPlugin, point_scenario_raw
from tests.test_rerun_recording import read_recording

ROOT = Path(__file__).resolve().parent.parent
SIMPLE = ROOT / "arenas" / "simple.toml"

# --- the grep criterion ---------------------------------------------------------------

#: Numbers that describe the Khepera: the IR and light reading limits, the speed limit, the
#: body radius and the sensor poses' coordinates.
KHEPERA_NUMBERS = re.compile(
    r"(?<![\w.])(1023(\.0)?|500\.0|80\.0|27\.5|17\.5|24\.5|23\.0|9\.5)(?![\w.])"
    r"|(?<![\w.])50(\.0)?\W{1,4}500(\.0)?(?![\w.])")  # the light range, 50..500
#: Where they may be written: the Khepera plugins (the serial one speaks its protocol).
KHEPERA_HOMES = ("cambrain/plugins/khepera/", "cambrain/plugins/khepera_serial/")
#: Files another branch is changing now (issue 10 leaves them for that round); each still
#: holds Khepera numbers, listed in the report. Remove an entry when its file is fixed.
NOT_YET: tuple[str, ...] = ()


def _source_files():
    for path in sorted((ROOT / "cambrain").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        if not rel.startswith(KHEPERA_HOMES) and rel not in NOT_YET:
            yield rel, path
    yield from ((p.relative_to(ROOT).as_posix(), p)
                for p in sorted((ROOT / "examples").rglob("*.py")))


def test_khepera_numbers_are_written_only_in_the_khepera_plugins():
    found = []
    for rel, path in _source_files():
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if KHEPERA_NUMBERS.search(line):
                found.append(f"{rel}:{n}: {line.strip()}")
    assert not found, "Khepera numbers outside the Khepera plugins:\n" + "\n".join(found)


def test_the_grep_pattern_finds_what_it_is_meant_to_find():
    for line in ("IR_MAX = 1023.0", "x / 1023", "max_speed: float = 80.0", "(9.5, 23.0, 90.0)",
                 "ROBOT_RADIUS = 27.5", "dark=500.0", "light 50..500", "(50.0, 500.0)"):
        assert KHEPERA_NUMBERS.search(line), line
    for line in ("n = 10230", "v1023", "speed = 50.0", "0.5", "step 500", "1e-9"):
        assert not KHEPERA_NUMBERS.search(line), line


# --- a reading added to one backend ---------------------------------------------------

def _sonar_scenario(steps: int = 60, bound: float = 150.0) -> dict:
    raw = point_scenario_raw(steps=steps)
    raw["backend"] = {"kind": "sonar-point"}
    raw["robot"]["start"] = {"at": [500, 300], "heading": -90}  # toward the bottom wall
    raw["sensors"]["wall_near"] = {"kind": "threshold", "reading": "sonar", "below": bound}
    return raw


def test_a_new_reading_is_seen_by_a_threshold_proposition_and_the_recording(tmp_path):
    from cambrain.plugins.rerun import RerunLogger

    registry = Registry(extra=[PointRobotPlugin()])
    sc = parse_scenario(_sonar_scenario())
    history, path = History(), tmp_path / "sonar.rrd"
    result = run_scenario(sc, observers=[history, RerunLogger(str(path))], registry=registry)
    assert result.steps == 60 and result.error is None
    near = [p["wall_near"] for p in history.propositions]
    assert near[0] == 0.0 and 1.0 in near  # it drives from 300 mm to the wall
    rec = read_recording(path)
    sonar = rec["sensors/sonar/0"].scalars()
    assert len(sonar) == 60 and sonar[0] > sonar[-1]
    np.testing.assert_array_equal(rec["propositions/wall_near"].scalars(), near)
    # a step's propositions are read on the percept the step starts from
    np.testing.assert_array_equal(sonar[:-1] < 150.0, np.array(near[1:]) == 1.0)


def test_the_plain_point_robot_has_no_sonar_and_a_proposition_on_it_is_refused():
    raw = _sonar_scenario()
    raw["backend"] = {"kind": "point"}
    with pytest.raises(ScenarioError) as err:
        build(parse_scenario(raw), Registry(extra=[PointRobotPlugin()]))
    assert err.value.key == "sensors.wall_near.reading"
    assert "reading 'sonar' is not declared by the backend (it has: ir, light)" in str(err.value)


def test_a_bound_outside_the_declared_range_is_refused_at_build():
    with pytest.raises(ScenarioError) as err:
        build(parse_scenario(_sonar_scenario(bound=5000.0)), Registry(extra=[PointRobotPlugin()]))
    assert err.value.key == "sensors.wall_near.below"
    assert "below 5000 is outside reading 'sonar''s range 0..2000 mm" in str(err.value)


def test_a_threshold_index_beyond_the_declared_size_is_refused():
    raw = _sonar_scenario()
    raw["sensors"]["wall_near"]["index"] = [0, 1]
    with pytest.raises(ScenarioError, match=r"0\.\.0 of reading 'sonar'"):
        build(parse_scenario(raw), Registry(extra=[PointRobotPlugin()]))


# --- the spec itself ----------------------------------------------------------------

def test_a_reading_maps_onto_a_gymnasium_box():
    ir = Reading("ir", 8, 0, 100, dtype="int64", unit="adc", salient="high")
    assert (ir.shape, ir.low, ir.high, np.dtype(ir.dtype)) == ((8,), 0.0, 100.0, np.int64)
    np.testing.assert_allclose(ir.stimulus([0, 50, 100, 200]), [0, 0.5, 1, 1])
    light = attrs.evolve(ir, name="light", salient="low")
    np.testing.assert_allclose(light.stimulus([0, 50, 100]), [1, 0.5, 0])
    action = Action(40.0)
    assert action.low.tolist() == [-40.0, -40.0] and action.high.tolist() == [40.0, 40.0]


@pytest.mark.parametrize("bad, match", [
    ({"low": 5, "high": 5}, "must be <"),
    ({"name": "two words"}, "identifier"),
    ({"poses": [[0, 0, 0]]}, "1 poses for 8 values"),
    ({"salient": "middle"}, "salient"),
])
def test_a_malformed_reading_is_refused(bad, match):
    with pytest.raises(ValueError, match=match):
        Reading(**{"name": "ir", "shape": (8,), "low": 0, "high": 1, **bad})


def test_a_spec_names_each_reading_and_fact_once():
    r = Reading("ir", 1, 0, 1)
    with pytest.raises(ValueError, match="twice"):
        BackendSpec(readings=(r, r), action=Action(1.0))
    with pytest.raises(ValueError, match="twice"):
        BackendSpec(readings=(r,), action=Action(1.0), facts=(Fact("a"), Fact("a")))


def test_the_khepera_declares_its_readings_action_facts_and_geometry():
    run = build(load_scenario(SIMPLE))
    spec = run.backend.spec()
    assert isinstance(run.backend, Backend)
    assert spec.reading_names == ("ir", "light") and spec.max_speed == run.max_speed
    ir = spec.reading("ir")
    assert ir.shape == (8,) and ir.poses.shape == (8, 3) and ir.reach > 0
    percept = run.backend.reset(1)
    assert sorted(percept.readings) == ["ir", "light"]
    for r in spec.readings:
        values = percept.readings[r.name]
        assert values.shape == r.shape and values.dtype == np.dtype(r.dtype)
        assert (values >= r.low).all() and (values <= r.high).all()
    assert sorted(percept.info) == sorted(spec.fact_names)
    assert set(run.backend.geometry()) == {g.name for g in spec.geometry}
    assert spec.counted() == {"collided": "collisions", "recharged": "recharges"}
    np.testing.assert_allclose(ir.poses, run.backend.geometry()["ir_sensors"])


def test_percept_readings_are_read_only_and_the_old_keywords_are_deprecated(monkeypatch):
    import cambrain.core.types

    monkeypatch.setattr(cambrain.core.types, "_warned", False)  # it warns once per process
    p = Percept({"ir": np.zeros(3)}, battery=1.0, battery_max=2.0)
    with pytest.raises(ValueError):
        p.readings["ir"][0] = 1.0
    with pytest.warns(DeprecationWarning, match="readings="):
        old = Percept(ir=[1, 2], light=[3, 4], battery=1.0, battery_max=1.0)
    assert old.readings["ir"].tolist() == [1, 2] and old.readings["light"].tolist() == [3, 4]


# --- action limits: the vote arbiter -------------------------------------------------

def _vote(*sets: str) -> list[str]:
    return [sys.executable, "-m", "cambrain.cli", "check", str(SIMPLE),
            "--set", "arbiter.kind=vote", "--set", "backend.max_speed=40",
            "--set", "behaviors.going_straight.speed=30", *sets]


def test_the_vote_arbiter_takes_the_backends_speed_limit():
    """Before: check said ok and the run died at step 1 (the vote grid went to 80 mm/s)."""
    done = subprocess.run(_vote(), capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    argv = _vote()
    argv[3:5] = ["run", str(SIMPLE), "--no-rerun", "--json", "--steps", "50"]
    run = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert '"steps": 50' in run.stdout and '"error": null' in run.stdout


def test_a_vote_max_speed_beyond_the_robot_is_refused_at_check():
    done = subprocess.run(_vote("--set", "arbiter.max_speed=80"), capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 2
    assert "arbiter" in done.stderr and "max_speed 80.0 mm/s is beyond the robot's +-40" \
        in done.stderr


# --- metrics and close() -------------------------------------------------------------

@attrs.define
class BumpyRobot(PointRobot):
    """Reports ``bump`` every third step and declares it as the collisions counter; declares
    ``recharged`` without ``counts`` (so no recharges are counted); counts its close()."""

    closed: int = 0

    def spec(self) -> BackendSpec:
        base = super().spec()
        return attrs.evolve(base, facts=(Fact("bump", "flag", counts="collisions"),
                                         Fact("recharged", "battery"),
                                         *(f for f in base.facts if f.name.startswith("in_"))))

    def _percept(self, recharged: float) -> Percept:
        p = super()._percept(recharged=1.0)
        info = {k: v for k, v in p.info.items() if k.startswith("in_")}
        info.update(bump=1.0 if round(self.t / self.dt) % 3 == 0 else 0.0, recharged=1.0)
        return attrs.evolve(p, info=info)

    def close(self) -> None:
        self.closed += 1


class BumpyPlugin:
    made: list = []

    @hookimpl
    def cambrain_register_backends(self, register):
        def make(**kw):
            robot = BumpyRobot(**kw)
            self.made.append(robot)
            return robot
        register("bumpy", make)


def test_metrics_count_the_facts_the_spec_marks_and_the_run_closes_the_backend():
    raw = point_scenario_raw(steps=30)
    raw["backend"] = {"kind": "bumpy"}
    plugin = BumpyPlugin()
    result = run_scenario(parse_scenario(raw), registry=Registry(extra=[PointRobotPlugin(),
                                                                       plugin]))
    assert result.steps == 30
    assert result.collisions == 10  # bump turns on at steps 3, 6, ... 30 (from 0 at reset)
    assert result.recharges == 0  # recharged is declared without 'counts'
    assert math.isfinite(result.distance) and result.distance > 0
    robot = plugin.made[-1]
    assert isinstance(robot, Closable) and robot.closed == 1


def test_a_fact_that_counts_no_runresult_counter_is_refused():
    spec = BackendSpec(readings=(), action=Action(1.0), facts=(Fact("x", counts="scenario"),))
    with pytest.raises(ValueError, match="not a counter"):
        RunMetrics(spec)


def test_a_backend_without_a_spec_is_refused_by_name():
    class Plugin:
        @hookimpl
        def cambrain_register_backends(self, register):
            register("nospec", lambda **kw: _Wrapper(PointRobot(**kw)))

    raw = point_scenario_raw()
    raw["backend"] = {"kind": "nospec"}
    with pytest.raises(ScenarioError, match="backend kind 'nospec' declares no spec"):
        build(parse_scenario(raw), Registry(extra=[Plugin()]))


class _Wrapper:
    """A backend of the old contract: everything but spec()."""

    def __init__(self, inner):
        self.inner = inner

    def reset(self, seed):
        return self.inner.reset(seed)

    def step(self, command):
        return self.inner.step(command)

    @property
    def alive(self):
        return self.inner.alive

    def geometry(self):
        return self.inner.geometry()


# --- modules read the spec -------------------------------------------------------------

def _context(spec: BackendSpec, base_dir: Path = ROOT):
    from cambrain.core import Arena, BuildContext, RobotSpec

    return BuildContext(arena=Arena(1000, 1000), robot=RobotSpec(100, 100, 0.0), dt=0.1,
                        seed=1, base_dir=base_dir, spec=spec)


def test_braitenberg_weights_from_the_declared_poses_are_the_khepera_baselines():
    """The weights the modules had written out for the Khepera's ring, derived now."""
    from cambrain.plugins.khepera.spec import khepera_spec
    from cambrain.plugins.programmed.braitenberg import AvoidObstacle, FollowLight

    avoid, follow = AvoidObstacle(), FollowLight()
    avoid.bind(_context(khepera_spec()))
    follow.bind(_context(khepera_spec()))
    np.testing.assert_allclose(avoid._weights, [0.5, 0.8, 1.0, -1.0, -0.8, -0.5, 0.0, 0.0])
    assert avoid._front.tolist() == [False, True, True, True, True, False, False, False]
    left, right, back = follow._sides
    np.testing.assert_allclose(left, [0.5, 1.0, 1.0, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(right, [0, 0, 0, 1.0, 1.0, 0.5, 0, 0])
    assert back.tolist() == [False] * 6 + [True, True]


def test_a_codi_module_scales_its_inputs_by_the_declared_range():
    """The same module on a backend whose IR reads twice as high acts the same on doubled
    readings: the scale is the spec's, not a number in the codi plugin."""
    from cambrain.plugins.codi.behavior import CoDiModule
    from cambrain.plugins.khepera.spec import khepera_spec

    khepera = khepera_spec()
    doubled = attrs.evolve(khepera, readings=(
        attrs.evolve(khepera.reading("ir"), high=2 * khepera.reading("ir").high),
        khepera.reading("light")))
    commands = []
    for spec, scale in ((khepera, 1), (doubled, 2)):
        module = CoDiModule("avoid_obstacle")
        module.bind(_context(spec))
        module.reset(np.random.default_rng(0))
        ir = np.array([0, 100, 400, 900, 1000, 300, 0, 0]) * scale
        p = Percept({"ir": ir, "light": np.full(8, 500)}, battery=1.0, battery_max=1.0)
        commands.append([module.act(p) for _ in range(5)])
    assert commands[0] == commands[1]
    assert module.max_speed == khepera.max_speed  # the backend's limit by default
