"""Bad scenario input must give one clear ScenarioError (file, key, value, what is allowed)."""

from __future__ import annotations

import copy
import json
import math
import os
import time

import pytest

from cambrain.core import (
    ScenarioError,
    build,
    default_registry,
    limits,
    load_scenario,
    parse_scenario,
)
from cambrain.core.scenario import apply_overrides, check_kinds, parse_override


def load_raw(raw):
    scenario = parse_scenario(raw)
    check_kinds(scenario, default_registry())
    return scenario


def with_change(raw, key, value):
    return apply_overrides(raw, {key: value})


def test_simple_arena_parses(simple_path):
    s = load_scenario(simple_path)
    assert s.name == "simple"
    assert list(s.behaviors) == ["recharging_battery", "avoiding_obstacle", "following_light",
                                 "going_straight"]
    assert s.behaviors["following_light"].preconditions == ("light_low", "near_recharge")
    assert s.goals["full_battery"].kind == "battery_deficit"
    assert s.sensors["obstacles_close"].params == {"reading": "ir", "reduce": "max", "above": 700}
    assert math.isclose(s.robot.heading, math.radians(45))
    assert s.arena.regions["recharge_area"].radius == 150


def test_toml_syntax_error_names_the_file(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text("[scenario\nname = 'x'\n")
    with pytest.raises(ScenarioError) as e:
        load_scenario(p)
    assert "broken.toml" in str(e.value) and "TOML syntax error" in str(e.value)
    assert "line 1" in str(e.value)


def test_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="cannot read scenario file"):
        load_scenario(tmp_path / "nope.toml")


@pytest.mark.parametrize("key, value, expected", [
    ("arbiter.kind", "telepathy", "unknown arbiter kind 'telepathy' (known kinds: "),
    ("behaviors.going_straight.kind", "fly", "unknown behavior kind 'fly'"),
    ("sensors.light_low.kind", "sixth_sense", "unknown sensor kind 'sixth_sense'"),
    ("goals.full_battery.kind", "world_peace", "unknown goal kind 'world_peace'"),
])
def test_unknown_kind_lists_known_kinds(simple_raw, key, value, expected):
    with pytest.raises(ScenarioError) as e:
        load_raw(with_change(simple_raw, key, value))
    assert expected in str(e.value)
    assert e.value.key == key
    category = {"arbiter": "arbiters", "behaviors": "behaviors", "sensors": "sensors",
                "goals": "goals"}[key.split(".")[0]]
    for known in default_registry().known(category):
        assert known in str(e.value)


def test_missing_key(simple_raw):
    raw = copy.deepcopy(simple_raw)
    del raw["scenario"]["name"]
    with pytest.raises(ScenarioError) as e:
        parse_scenario(raw)
    assert e.value.key == "scenario.name" and "required key is missing" in str(e.value)


def test_mistyped_key_is_named_with_the_allowed_keys(simple_raw):
    raw = with_change(simple_raw, "scenario.max_stepz", 10)
    with pytest.raises(ScenarioError) as e:
        parse_scenario(raw)
    assert e.value.key == "scenario.max_stepz"
    assert "max_steps" in str(e.value)


@pytest.mark.parametrize("key, value, fragment", [
    ("scenario.max_steps", 0, "out of range"),
    ("scenario.max_steps", 10**12, "out of range"),
    ("scenario.max_steps", 2.5, "expected an integer"),
    ("scenario.dt", math.nan, "nan is not allowed"),
    ("scenario.dt", -0.1, "out of range"),
    ("scenario.seed", "one", "expected an integer, got string 'one'"),
    ("arena.size", [1000], "expected a list of 2 numbers"),
    ("arena.size", [math.inf, 100], "inf is not allowed"),
    ("robot.start.at", [5000, 10], "outside the arena"),
    ("robot.battery.initial", -5, "out of range"),
    ("robot.battery.initial", 9999, "above max"),
    ("arena.lamps", [{"at": [1, 2], "reach": 0}], "out of range"),
    ("arena.obstacles", [{"box": [1, 2, 3]}], "expected a list of 4 numbers"),
    ("arena.obstacles", [{"box": [1, 2, 3, 4], "circle": [1, 2, 3]}], "exactly one of"),
    ("behaviors.going_straight.gain", -1.0, "out of range"),
])
def test_bad_values(simple_raw, key, value, fragment):
    with pytest.raises(ScenarioError) as e:
        parse_scenario(with_change(simple_raw, key, value))
    assert fragment in str(e.value)
    assert e.value.key is not None and e.value.key.startswith(key.split(".")[0])


def test_undefined_proposition(simple_raw):
    raw = with_change(simple_raw, "behaviors.going_straight.preconditions", ["sky_is_blue"])
    with pytest.raises(ScenarioError) as e:
        parse_scenario(raw)
    assert "'sky_is_blue' is not a defined sensor" in str(e.value)
    assert "in_recharge_area" in str(e.value)
    assert e.value.key == "behaviors.going_straight.preconditions"


def test_goal_in_add_list_is_allowed_but_not_as_precondition(simple_raw):
    raw = with_change(simple_raw, "behaviors.going_straight.preconditions", ["full_battery"])
    with pytest.raises(ScenarioError, match="not a defined sensor"):
        parse_scenario(raw)


def test_unknown_recharge_region(simple_raw):
    raw = with_change(simple_raw, "robot.battery.region", "kitchen")
    with pytest.raises(ScenarioError, match="recharge region 'kitchen'"):
        parse_scenario(raw)


def test_bad_component_parameter_names_the_key(simple_raw):
    raw = with_change(simple_raw, "sensors.obstacles_close.reduce", "median")
    with pytest.raises(ScenarioError) as e:
        build(load_raw(raw))
    assert e.value.key == "sensors.obstacles_close.reduce"
    assert "median" in str(e.value) and "max" in str(e.value)


def test_unknown_component_parameter_lists_accepted_ones(simple_raw):
    raw = with_change(simple_raw, "behaviors.going_straight.sped", 50)
    with pytest.raises(ScenarioError) as e:
        build(load_raw(raw))
    assert "unknown parameter 'sped'" in str(e.value) and "speed" in str(e.value)


def test_build_errors_name_the_file_and_the_parameter(simple_path):
    with pytest.raises(ScenarioError) as e:
        build(load_scenario(simple_path, ["arbiter.pi=-1"]))
    assert e.value.key == "arbiter.pi" and e.value.file == str(simple_path)
    assert str(e.value).startswith(f"{simple_path}: key 'arbiter.pi': ")


def test_region_sensor_checks_the_arena(simple_raw):
    raw = with_change(simple_raw, "sensors.in_recharge_area.region", "garage")
    with pytest.raises(ScenarioError) as e:
        build(load_raw(raw))
    assert "garage" in str(e.value) and "recharge_area" in str(e.value)


def test_overrides_parse_toml_values():
    assert parse_override("scenario.seed=7") == ("scenario.seed", 7)
    assert parse_override("arena.size=[500, 600]") == ("arena.size", [500, 600])
    assert parse_override("arbiter.kind=masm") == ("arbiter.kind", "masm")
    assert parse_override("x.flag=true") == ("x.flag", True)
    with pytest.raises(ScenarioError):
        parse_override("no_equals_sign")
    with pytest.raises(ScenarioError):
        parse_override("a..b=1")


def test_override_applies_and_is_validated(simple_path):
    s = load_scenario(simple_path, ["scenario.seed=9", "scenario.max_steps=50"])
    assert (s.seed, s.max_steps) == (9, 50)
    with pytest.raises(ScenarioError) as e:
        load_scenario(simple_path, ["scenario.max_steps=-3"])
    assert "simple.toml" in str(e.value) and e.value.key == "scenario.max_steps"
    with pytest.raises(ScenarioError, match="is not a table"):
        load_scenario(simple_path, ["scenario.name.x=3"])


# --- reading a file within the stated limits (cambrain/core/limits.py) ---------------------

def test_special_files_are_refused_without_reading(tmp_path):
    os.mkfifo(tmp_path / "pipe")
    for path, kind in (("/dev/zero", "character device"), (tmp_path / "pipe", "FIFO"),
                       (tmp_path, "directory")):
        with pytest.raises(limits.InputRefused, match=kind):
            limits.read_bounded(path)


def test_a_file_over_the_limit_is_refused_before_it_is_parsed(tmp_path):
    p = tmp_path / "big.toml"
    p.write_bytes(b"[" * 101)  # not TOML, but the size is refused first
    with pytest.raises(limits.InputRefused, match="101 bytes; the limit is 100 bytes"):
        limits.read_bounded(p, limit=100)
    assert limits.read_bounded(p, limit=101) == b"[" * 101


def test_proc_files_are_read_although_they_say_size_0():
    data = limits.read_bounded("/proc/self/status")
    assert b"Name:" in data
    with pytest.raises(limits.InputRefused, match="larger than the limit of 10 bytes"):
        limits.read_bounded("/proc/self/status", limit=10)


@pytest.mark.parametrize("data, fragment", [
    ("x = 1\n".encode("utf-16"), "UTF-16 (byte-order mark at offset 0)"),
    ("x = 1\n".encode("utf-16-le"), "UTF-16 without a byte-order mark (NUL byte at offset 1)"),
    (b"x = 1\n\x00\x01\x02", "binary, not text (NUL byte at offset 6)"),
    (b"x = 1\n# \xc3\x28", "byte 0xc3 at offset 8 (line 2)"),
])
def test_text_that_is_not_utf8_is_refused_with_the_offset(data, fragment):
    with pytest.raises(limits.InputRefused) as e:
        limits.decode_text(data)
    assert fragment in str(e.value)


def test_a_utf8_byte_order_mark_is_dropped():
    assert limits.decode_text(b"\xef\xbb\xbfx = 1") == "x = 1"


def test_deep_nesting_is_refused_before_tomllib_recurses(tmp_path):
    p = tmp_path / "deep.toml"
    p.write_text("x = " + "[" * 5000 + "]" * 5000)
    with pytest.raises(ScenarioError) as e:
        load_scenario(p)
    assert "deep.toml" in str(e.value) and "5000 deep; the limit is 32" in str(e.value)


@pytest.mark.parametrize("unit", ['"\\', "'", '"', '"""\\', "'''x", "#[", "[{"])
def test_the_depth_scan_is_linear_on_a_megabyte_of_unclosed_strings(unit):
    """Every scanned character is consumed once (a quadratic scan took half an hour)."""
    text = unit * (limits.MAX_FILE_BYTES // len(unit))
    start = time.monotonic()
    limits.nesting_depth(text)
    limits.nesting_depth(text, toml=False)
    assert time.monotonic() - start < 10.0


def test_json_nesting_counts_brackets_only():
    assert limits.nesting_depth('[[{"a.b": [1.5]}]]', toml=False) == 4
    assert limits.nesting_depth("[[[1]]]", toml=False) == 3
    assert limits.nesting_depth("[[[1]]]") == 0  # in TOML a line starting '[' is a header


def test_nesting_at_the_limit_is_read(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text("[extra]\nv = " + "[" * 31 + "]" * 31 + "\n")  # extra, v: 1 + 31 = 32
    with pytest.raises(ScenarioError) as e:
        load_scenario(p)
    assert "required key is missing" in str(e.value)  # read fine; 'scenario' is missing


def test_override_values_and_keys_are_held_to_the_depth_limit():
    # the value of a.b sits at level 2, so its innermost of 4998 arrays at level 4999
    with pytest.raises(ScenarioError, match="4999 deep; the limit is 32") as e:
        parse_override("a.b=" + "[" * 4998 + "]" * 4998)
    assert e.value.key == "a.b"
    with pytest.raises(ScenarioError, match="override key has 40 parts; the limit is 32"):
        parse_override(".".join("k" * 40) + "=1")
    with pytest.raises(ScenarioError, match="41 deep; the limit is 32"):  # a.b {k1..k39}
        parse_override("a.b={" + ".".join("k" * 40) + " = 1}")
    assert parse_override("a.b=[[1]]") == ("a.b", [[1]])


def test_an_override_value_is_one_value():
    """Text that parses as more than ``v = ...`` is a string, not more keys."""
    assert parse_override('a.b=1\n[arbiter]\nkind = "x"') == ("a.b", '1\n[arbiter]\nkind = "x"')


def test_integers_must_be_64_bit(simple_raw):
    with pytest.raises(ScenarioError, match="expected a 64-bit integer") as e:
        parse_scenario(with_change(simple_raw, "backend.seedling", 2**63))
    assert e.value.key == "backend.seedling"
    with pytest.raises(ScenarioError, match="64-bit"):
        parse_override("scenario.seed=" + "9" * 5000)


def test_odd_keys_are_quoted_in_messages(simple_raw):
    raw = with_change(simple_raw, "scenario", {**simple_raw["scenario"], "a\nb": 1})
    with pytest.raises(ScenarioError) as e:
        parse_scenario(raw)
    assert "\n" not in str(e.value) and 'scenario."a\\nb"' in str(e.value)


# --- geometry inside the room --------------------------------------------------------------

@pytest.mark.parametrize("key, value, fragment", [
    ("arena.obstacles", [{"box": [990, 10, 20, 20]}], "box [990, 10, 20, 20] reaches outside"),
    ("arena.obstacles", [{"circle": [20, 500, 30]}], "spans x -10..50"),
    ("arena.obstacles", [{"box": [10, -1, 20, 20]}], "the arena is x 0..1000, y 0..1000"),
    ("arena.lamps", [{"at": [1000.5, 10]}], "lamp at [1000.5, 10] is outside the arena"),
    ("arena.regions", {"recharge_area": {"circle": [850, 850, 151]}}, "spans x 699..1001"),
    ("arena.obstacles", [{"box": [10, 10, 0.5, 20]}], ">= 1 mm"),
])
def test_shapes_must_lie_inside_the_room(simple_raw, key, value, fragment):
    with pytest.raises(ScenarioError) as e:
        parse_scenario(with_change(simple_raw, key, value))
    assert fragment in str(e.value)
    assert e.value.key.startswith(key)


def test_shapes_may_touch_the_walls(simple_raw):
    raw = with_change(simple_raw, "arena.obstacles", [{"box": [0, 0, 1000, 10]},
                                                      {"circle": [500, 960, 40]}])
    raw = with_change(raw, "arena.lamps", [{"at": [1000, 1000]}])
    assert len(parse_scenario(raw).arena.obstacles) == 2


def test_a_start_inside_an_obstacle_is_refused_at_check_not_at_step_0(simple_raw):
    raw = with_change(simple_raw, "robot.start.at", [320, 500])  # inside the first box
    with pytest.raises(ScenarioError) as e:
        build(load_raw(raw))
    assert e.value.key == "robot.start.at" and "overlaps" in str(e.value)


# --- numbers that stay finite through a run ------------------------------------------------

@pytest.mark.parametrize("key, at_limit, over", [
    ("robot.battery", {"initial": 1e9, "max": 1e9}, {"initial": 1e9, "max": 1.1e9}),
    ("robot.battery.cost_per_step", 1e9, 1e308),
    ("robot.battery.recharge_per_step", 0, -1),
    ("robot.start.heading", -360, -360.5),
    ("scenario.dt", 1.0, 1.01),
    ("scenario.dt", 0.001, 0.0009),
    ("arena.lamps", [{"at": [5, 5], "reach": 1e7}], [{"at": [5, 5], "reach": 1.1e7}]),
    ("arena.lamps", [{"at": [5, 5], "reach": 1}], [{"at": [5, 5], "reach": 5e-324}]),
    ("behaviors.going_straight.gain", 1e6, 1e6 + 1),
    ("behaviors.going_straight.priority", -1e9, -2e9),
    ("arbiter.pi", 1e12, 1.5e12),
])
def test_numbers_are_bounded(simple_raw, key, at_limit, over):
    parse_scenario(with_change(simple_raw, key, at_limit))
    with pytest.raises(ScenarioError, match="out of range"):
        parse_scenario(with_change(simple_raw, key, over))


@pytest.mark.parametrize("key, value, fragment", [
    ("scenario.max_steps", 2.9, "expected an integer, got number 2.9"),
    ("scenario.seed", True, "expected an integer, got boolean True"),
    ("goals.full_battery.protected", "false", "expected true or false, got string 'false'"),
    ("goals.full_battery.protected", 1, "expected true or false, got integer 1"),
    ("robot.start.heading", "45", "expected a number, got string '45'"),
    ("arena.size", [1000, True], "expected a number, got boolean True"),
    ("robot.battery.cost_per_step", math.inf, "inf is not allowed"),
])
def test_types_are_not_converted_leniently(simple_raw, key, value, fragment):
    with pytest.raises(ScenarioError) as e:
        parse_scenario(with_change(simple_raw, key, value))
    assert fragment in str(e.value) and e.value.key == key + ("[1]" if key == "arena.size"
                                                              else "")


# --- names safe as file names and entity paths ---------------------------------------------

@pytest.mark.parametrize("name, ok", [
    ("simple", True), ("simple-programmed", True), ("run_2.v3", True), ("_x", True),
    ("9lives", True), ("n" * 64, True), ("n" * 65, False), ("", False), ("..", False),
    (".hidden", False), ("-x", False), ("a/b", False), ("a\x00b", False), ("a b", False),
    ("café", False), ("../../x", False),
])
def test_scenario_names(simple_raw, name, ok):
    raw = with_change(simple_raw, "scenario.name", name)
    if ok:
        assert parse_scenario(raw).name == name
    else:
        with pytest.raises(ScenarioError, match="is not allowed: use 1-64 letters"):
            parse_scenario(raw)


@pytest.mark.parametrize("table", ["behaviors", "sensors", "goals", "arena.regions"])
@pytest.mark.parametrize("name", ["a/b", "a.b", "", "a b", "1st", "x" * 65, "é"])
def test_component_names(simple_raw, table, name):
    raw = copy.deepcopy(simple_raw)
    node = raw
    for part in table.split("."):
        node = node[part]
    first = next(iter(node))
    node[name] = node.pop(first)
    with pytest.raises(ScenarioError, match="starting with a letter or '_'") as e:
        parse_scenario(raw)
    assert e.value.key.startswith(table)


# --- check: what passes does not fail at step 0 --------------------------------------------

def breaking_scenario(after: int):
    from tests.plugin_fixtures import (
        PointRobotPlugin,
        point_scenario_raw,
        registry_with_breaks_down,
    )
    registry = registry_with_breaks_down()
    registry.add(PointRobotPlugin(), "point")
    raw = point_scenario_raw()
    raw["behaviors"]["cruising"] = {"kind": "breaks_down", "after": after}
    return build(parse_scenario(raw), registry)


def test_check_takes_step_0_of_every_behaviour():
    from cambrain.cli.check_cmd import dry_step
    from cambrain.core.run import StepFailure
    with pytest.raises(StepFailure) as e:  # 'cruising' would not be selected at step 0
        dry_step(breaking_scenario(after=0))
    assert "behaviour 'cruising' failed at step 0: RuntimeError: motor driver" in str(e.value)
    dry_step(breaking_scenario(after=1))  # one act at step 0, as in a run: passes


def test_check_refuses_a_step_0_failure_in_one_line(monkeypatch, tmp_path, capsys):
    from cambrain.cli import check_cmd, main
    from tests.plugin_fixtures import (
        PointRobotPlugin,
        point_scenario_raw,
        registry_with_breaks_down,
    )

    def registry():
        reg = registry_with_breaks_down()
        reg.add(PointRobotPlugin(), "point")
        return reg

    raw = point_scenario_raw()
    raw["behaviors"]["cruising"] = {"kind": "breaks_down", "after": 0}
    path = tmp_path / "breaks.toml"
    path.write_text("\n".join(f"{k} = {_inline(v)}" for k, v in raw.items()))
    monkeypatch.setattr(check_cmd, "default_registry", registry)
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "breaks.toml" in err and "dry run of step 0" in err


def _inline(value):
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_inline(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_inline(v) for v in value) + "]"
    return json.dumps(value)


def test_check_never_drives_the_wheels_and_closes_the_backend():
    """A robot on a serial port must not move during ``check``, and its port is closed."""
    from cambrain.cli.check_cmd import dry_step
    from cambrain.core import MotorCommand, Registry, hookimpl
    from tests.plugin_fixtures import PointRobot, point_scenario_raw

    log = []

    class ClosingPoint(PointRobot):
        def step(self, command):
            log.append(command)
            return super().step(command)

        def close(self):
            log.append("closed")

    class Plugin:
        @hookimpl
        def cambrain_register_backends(self, register):
            register("closing_point", ClosingPoint)

    registry = Registry()
    registry.add(Plugin(), "closing_point")
    raw = point_scenario_raw()
    raw["backend"]["kind"] = "closing_point"
    dry_step(build(parse_scenario(raw), registry))
    assert log == [MotorCommand(0.0, 0.0), "closed"]
