"""Errors found while building a scenario name the full key, the value and what is allowed."""

from __future__ import annotations

import math

import pytest

from cambrain.core import (
    BuildContext,
    Registry,
    ScenarioError,
    build,
    default_registry,
    hookimpl,
    load_scenario,
)
from cambrain.core.factories import instantiate
from cambrain.core.scenario import RESERVED_BEHAVIOR_KEYS, apply_overrides
from cambrain.plugins.khepera import MAX_SPEED

from .conftest import ARENAS

SIMPLE = ARENAS / "simple.toml"
PROGRAMMED = ARENAS / "simple-programmed.toml"


def build_error(path, overrides) -> ScenarioError:
    with pytest.raises(ScenarioError) as e:
        build(load_scenario(path, overrides))
    assert e.value.file == str(path)
    assert "\n" not in str(e.value)
    return e.value


# --- 1. changing a kind drops the old kind's parameters --------------------------------------

def test_changing_the_arbiter_kind_drops_the_old_kinds_parameters():
    scenario = load_scenario(SIMPLE, ["arbiter.kind=priority"])
    assert scenario.arbiter.kind == "priority" and scenario.arbiter.params == {}
    build(scenario)  # the masm parameters (pi, theta, ...) no longer get in the way


def test_later_overrides_add_parameters_to_the_new_kind():
    scenario = load_scenario(SIMPLE, ["arbiter.kind=vote", "arbiter.width=3"])
    assert scenario.arbiter.params == {"width": 3}
    e = build_error(SIMPLE, ["arbiter.kind=vote", "arbiter.foo=1"])
    assert e.key == "arbiter" and "unknown parameter 'foo'" in str(e)


def test_a_parameter_set_before_the_kind_change_is_kept():
    scenario = load_scenario(PROGRAMMED, ["arbiter.resolution=3", "arbiter.kind=vote"])
    assert scenario.arbiter.params == {"resolution": 3}


def test_parameters_the_new_kind_also_takes_are_kept():
    scenario = load_scenario(SIMPLE, ["sensors.near_recharge.kind=fact_above"])
    assert scenario.sensors["near_recharge"].params == {"fact": "distance_to_light",
                                                         "value": 800}
    build(scenario)
    raw = apply_overrides(  # without a registry to ask, the file's parameters are dropped
        {"sensors": {"s": {"kind": "fact_below", "fact": "x", "value": 1}}},
        ["sensors.s.kind=fact_above"])
    assert raw["sensors"]["s"] == {"kind": "fact_above"}


def test_setting_the_same_kind_keeps_the_parameters():
    scenario = load_scenario(SIMPLE, ["arbiter.kind=masm"])
    assert scenario.arbiter.params["pi"] == 4.5


def test_a_behaviour_keeps_its_network_keys_but_not_its_module_parameters():
    scenario = load_scenario(SIMPLE, ["behaviors.following_light.kind=follow_light",
                                      "behaviors.following_light.gain=2.0"])
    b = scenario.behaviors["following_light"]
    assert b.kind == "follow_light" and b.params == {}  # 'module' was the codi kind's
    assert b.preconditions == ("light_low", "near_recharge") and b.add == ("in_recharge_area",)
    assert b.gain == 2.0
    build(scenario)


def test_every_network_key_of_a_behaviour_survives_a_kind_change():
    table = {"kind": "codi", "module": "follow_light", "preconditions": ["light_low"],
             "add": ["in_recharge_area"], "delete": ["light_low"], "priority": 2, "gain": 0.5}
    assert set(table) - {"module"} == set(RESERVED_BEHAVIOR_KEYS)
    raw = apply_overrides({"behaviors": {"b": table}}, ["behaviors.b.kind=go_straight"])
    expected = {k: v for k, v in table.items() if k != "module"}
    assert raw["behaviors"]["b"] == {**expected, "kind": "go_straight"}


def test_sensor_goal_and_backend_kinds_start_afresh(simple_raw):
    raw = apply_overrides(simple_raw, ["sensors.obstacles_close.kind=in_region",
                                       "sensors.obstacles_close.region=recharge_area",
                                       "goals.not_zero_battery.kind=battery_deficit",
                                       "backend.kind=point"])
    assert raw["sensors"]["obstacles_close"] == {"kind": "in_region", "region": "recharge_area"}
    assert raw["goals"]["not_zero_battery"] == {"kind": "battery_deficit"}
    assert raw["backend"] == {"kind": "point"}
    raw = apply_overrides({"goals": {"g": {"kind": "battery_below", "fraction": 0.5,
                                           "protected": True}}}, {"goals.g.kind": "x"})
    assert raw["goals"]["g"] == {"kind": "x", "protected": True}


# --- 2. a parameter its converter refuses --------------------------------------------------

def test_a_value_of_the_wrong_type_names_the_parameter_the_value_and_the_type():
    e = build_error(PROGRAMMED, ['behaviors.going_straight.speed="fast"'])
    assert e.key == "behaviors.going_straight.speed"
    assert e.detail == ("expected a number, got string 'fast'; allowed: -1000 <= value <= "
                        "1000 (mm/s, within the backend's max_speed)")
    e = build_error(PROGRAMMED, ["behaviors.recharging_battery.until=[1, 2]"])
    assert e.key == "behaviors.recharging_battery.until"
    assert e.detail == ("expected a number, got list [1, 2]; allowed: 0 < value <= 1 "
                        "(battery fraction to charge to)")


def test_a_task_parameter_of_the_wrong_type():
    factory = default_registry().factory("tasks", "avoid_obstacle")
    with pytest.raises(ScenarioError) as e:
        instantiate(factory, {"steps": "abc"}, "task")
    assert e.value.key == "task.steps"
    assert e.value.detail == ("expected an integer, got string 'abc'; allowed: 1 <= value "
                              "<= 100,000 (steps per episode)")


def test_validator_messages_are_kept_under_the_parameters_key():
    e = build_error(PROGRAMMED, ["behaviors.recharging_battery.until=2"])
    assert e.key == "behaviors.recharging_battery.until"
    assert e.detail == ("2 is out of range: expected 0 < value <= 1 (battery fraction to "
                        "charge to)")
    factory = default_registry().factory("tasks", "avoid_obstacle")
    with pytest.raises(ScenarioError) as err:
        instantiate(factory, {"starts": 0, "steps": 10}, "task")
    assert err.value.key == "task.starts"
    assert err.value.detail == ("0 is out of range: expected 1 <= value <= 1,000 (episodes "
                                "per individual)")


# --- 3. an unknown key in a behaviour table ----------------------------------------------

def test_a_mistyped_behaviour_key_lists_the_scenario_formats_keys_too():
    e = build_error(PROGRAMMED, ['behaviors.recharging_battery.precondition=["light_low"]'])
    assert e.key == "behaviors.recharging_battery"
    assert "unknown parameter 'precondition'" in str(e)
    assert "until, resume, leave_speed" in str(e)
    for key in RESERVED_BEHAVIOR_KEYS[1:]:
        assert key in str(e)
    assert "did you mean 'preconditions'?" in str(e)


# --- 4. errors about the backend's inputs name the key they come from ----------------------

def test_a_bad_noise_amplitude_names_its_key():
    e = build_error(PROGRAMMED, ["backend.noise={ir=2}"])
    assert e.key == "backend.noise.ir" and "2 is out of range: expected 0 <= value <= 1" in str(e)
    e = build_error(PROGRAMMED, ["backend.noise={sonar=0.1}"])
    assert e.key == "backend.noise.sonar" and "unknown key 'sonar'" in str(e)
    assert "allowed keys: ir, light, rotation, translation, wheels" in str(e)


@pytest.mark.parametrize("at", [[320, 450], [990, 500]])  # in an obstacle; through a wall
def test_a_start_pose_the_robot_cannot_take_names_robot_start_at(at):
    e = build_error(PROGRAMMED, [f"robot.start.at={at}"])
    assert e.key == "robot.start.at"
    assert f"[{at[0]}, {at[1]}]" in str(e) and "overlaps a wall or obstacle" in str(e)


@pytest.mark.parametrize("key, value, shown", [
    ("arena.size", "[1000]", "got list [1000]"),
    ("arena.obstacles", "[{box = [300, 400, 50]}]", "got list [300, 400, 50]"),
    ("backend.noise", "[0.1]", "expected a table, got list [0.1]"),
])
def test_list_values_are_shown(key, value, shown):
    with pytest.raises(ScenarioError) as e:
        build(load_scenario(PROGRAMMED, [f"{key}={value}"]))
    assert shown in str(e.value)


# --- 6. speeds beyond the robot ------------------------------------------------------------

def test_the_build_context_carries_the_backends_max_speed():
    scenario = load_scenario(PROGRAMMED)
    ctx = BuildContext(scenario.arena, scenario.robot, 0.1, 0, base_dir=".")
    assert ctx.max_speed == math.inf  # a backend that does not say
    seen = []

    class Probe:
        def bind(self, context):
            seen.append(context.max_speed)

        def reset(self, rng):
            pass

        def act(self, percept):
            raise AssertionError

    class P:
        @hookimpl
        def cambrain_register_behaviors(self, register):
            register("probe", Probe)

    build(load_scenario(PROGRAMMED, ["behaviors.going_straight.kind=probe",
                                     "backend.max_speed=70"]), Registry(extra=[P()]))
    assert seen == [70.0]


@pytest.mark.parametrize("behavior, param", [
    ("going_straight", "speed"), ("avoiding_obstacle", "speed"),
    ("following_light", "speed"), ("recharging_battery", "leave_speed"),
])
def test_a_speed_beyond_the_robot_is_refused_at_build_time(behavior, param):
    key = f"behaviors.{behavior}.{param}"
    e = build_error(PROGRAMMED, [f"{key}=500"])
    assert e.key == key
    assert "500.0 mm/s" in str(e) and f"+-{MAX_SPEED}" in str(e)
    e = build_error(PROGRAMMED, [f"{key}=-81"])
    assert e.key == key and "-81.0 mm/s" in str(e)
    build(load_scenario(PROGRAMMED, [f"{key}={MAX_SPEED}"]))


def test_the_limit_is_the_backends_own():
    e = build_error(PROGRAMMED, ["backend.max_speed=50", "behaviors.going_straight.speed=45",
                                 "behaviors.avoiding_obstacle.speed=60"])
    assert e.key == "behaviors.avoiding_obstacle.speed" and "+-50.0 mm/s" in str(e)
    e = build_error(PROGRAMMED, ["backend.max_speed=50"])  # a default speed (60) too fast
    assert e.key == "behaviors.avoiding_obstacle.speed"


@pytest.mark.parametrize("override, key, fragment", [
    ("sensors.in_recharge_area.region=3", "sensors.in_recharge_area.region",
     "expected a string, got integer 3"),
    ("sensors.near_recharge.value=abc", "sensors.near_recharge.value",
     "expected a number, got string 'abc'; allowed: -1e+12 <= value <= 1e+12"),
    ("backend.dt=0.5", "backend.dt", "gets its dt from 'scenario.dt'"),
    ("behaviors.avoiding_obstacle.max_speed=abc", "behaviors.avoiding_obstacle.max_speed",
     "expected a number, got string 'abc'; allowed: 0 < value <= 1e+12 (mm/s of a fully "
     "driven wheel; default: the backend's limit)"),
    ("behaviors.avoiding_obstacle.module=nope", "behaviors.avoiding_obstacle.module",
     "module 'nope' is neither a shipped module"),
])
def test_more_messages_name_the_parameter(override, key, fragment):
    e = build_error(SIMPLE, [override])
    assert e.key == key and fragment in str(e), str(e)


def test_the_braitenberg_turn_gain_is_a_parameter_and_gain_stays_masms():
    scenario = load_scenario(PROGRAMMED, ["behaviors.avoiding_obstacle.turn_gain=2",
                                          "behaviors.avoiding_obstacle.gain=0.5"])
    avoid = next(b for b in build(scenario).behaviors if b.name == "avoiding_obstacle")
    assert avoid.gain == 0.5 and avoid.module.inner.turn_gain == 2.0
