"""Parameters declared, not guessed (issue 10, part 2): every kind's parameters are a
pydantic schema, a scenario is checked against the schemas of the kinds it names, every
problem of a file is reported at once, and ``cambrain schema`` exports the format."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest
from pydantic import BaseModel

from cambrain.cli import main
from cambrain.core import (
    Params,
    Registry,
    ScenarioError,
    ScenarioErrors,
    build,
    hookimpl,
    load_scenario,
)
from cambrain.core.json_schema import scenario_json_schema
from cambrain.core.params import check, derive
from cambrain.core.scenario import check_parameters
from cambrain.core.validation import Integer, Number
from tests.conftest import ARENAS

SIMPLE = ARENAS / "simple.toml"
SHIPPED = sorted(ARENAS.glob("**/*.toml"))

FIVE_PROBLEMS = {  # key -> (what the file says, a fragment of what the schema allows)
    "scenario.dt": ("5", "0.001 <= value <= 1"),
    "arena.lamps[0].reach": ('"far"', "expected a number, got string 'far'; allowed: "
                                      "1 <= value <= 1e+07 (mm)"),
    "sensors.light_low.reduce": ('"median"', "'median' is not one of: 'max', 'min', 'mean'"),
    "behaviors.going_straight": (None, "unknown parameter 'sped'"),
    "arbiter.pi": ("-1", "-1 is out of range: expected 0 < value <= 1e+12"),
}


def five_errors_file(tmp_path: Path) -> Path:
    text = SIMPLE.read_text()
    text = text.replace("dt = 0.1 ", "dt = 5 ", 1)
    text = text.replace("reach = 600 }", 'reach = "far" }', 1)
    text = text.replace('reduce = "min"', 'reduce = "median"', 1)
    text = text.replace('kind = "go_straight"', 'kind = "go_straight"\nsped = 50', 1)
    text = text.replace("pi = 4.5", "pi = -1", 1)
    path = tmp_path / "five.toml"
    path.write_text(text)
    return path


def test_one_check_reports_all_five_problems_of_a_file(tmp_path, capsys):
    path = five_errors_file(tmp_path)
    assert main(["check", str(path)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 5, lines
    for line, (key, (_, fragment)) in zip(lines, FIVE_PROBLEMS.items(), strict=True):
        assert line.startswith(f"error: {path}: key '{key}': "), line
        assert fragment in line, line
    assert "did you mean 'speed'?" in lines[3]


def test_run_stops_at_the_same_list(tmp_path, capsys):
    path = five_errors_file(tmp_path)
    assert main(["run", str(path), "--no-rerun", "--steps", "5"]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert [line.split("': ")[0] for line in captured.err.splitlines()] == [
        f"error: {path}: key '{key}" for key in FIVE_PROBLEMS]


def test_the_five_problems_are_one_scenario_errors_in_the_files_order(tmp_path):
    with pytest.raises(ScenarioErrors) as e:
        load_scenario(five_errors_file(tmp_path), registry=Registry())
    assert [p.key for p in e.value.errors] == list(FIVE_PROBLEMS)
    assert e.value.key == "scenario.dt"  # it reads as its first problem
    assert all(p.file == str(tmp_path / "five.toml") for p in e.value.errors)


def test_the_schema_is_draft_2020_12_and_every_shipped_arena_passes_it(capsys):
    jsonschema = pytest.importorskip("jsonschema")
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    assert SHIPPED
    for path in SHIPPED:
        errors = [e.message for e in validator.iter_errors(tomllib.loads(path.read_text()))]
        assert errors == [], path


@pytest.mark.parametrize("key, value", [
    (("arbiter", "pi"), -1.0),                     # a kind's bound
    (("arbiter", "colour"), 1),                    # a key the kind does not take
    (("sensors", "light_low", "reduce"), "median"),  # a kind's choices
    (("backend", "noise", "sonar"), 0.1),          # a nested table's keys
    (("scenario", "dt"), 5),                       # the format's own bound
    (("arena", "obstacles", 0, "box"), [1, 2, 3]),  # the format's list length
    (("behaviors", "bad name!"), {"kind": "go_straight"}),  # a component name
])
def test_a_bad_file_fails_the_schema_and_check(key, value, tmp_path, capsys):
    jsonschema = pytest.importorskip("jsonschema")
    schema = scenario_json_schema(Registry())
    raw = tomllib.loads(SIMPLE.read_text())
    node = raw
    for part in key[:-1]:
        node = node[part]
    node[key[-1]] = value
    assert list(jsonschema.Draft202012Validator(schema).iter_errors(raw))
    with pytest.raises(ScenarioError):
        load_scenario(_write(tmp_path, raw), registry=Registry())


def _write(tmp_path: Path, raw: dict) -> Path:
    """A document as TOML: JSON values are TOML inline values (strings, lists, tables)."""
    def value(v):
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{json.dumps(k)} = {value(x)}" for k, x in v.items()) + " }"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return json.dumps(v)
    lines = [f"{json.dumps(k)} = {value(v)}" for k, v in raw.items()]
    path = tmp_path / "s.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_the_schema_names_every_installed_kind_with_its_parameters():
    registry = Registry()
    defs = scenario_json_schema(registry)["$defs"]
    masm = next(k for k in defs["Arbiter"]["oneOf"] if k["properties"]["kind"] == {
        "const": "masm"})
    assert masm["properties"]["max_cycles"] == {
        "default": 20, "description": "cycles per control step", "maximum": 1000,
        "minimum": 1, "title": "Max Cycles", "type": "integer"}
    assert masm["additionalProperties"] is False
    for name, category in (("Backend", "backends"), ("Arbiter", "arbiters"),
                           ("Sensor", "sensors"), ("Goal", "goals"),
                           ("Behavior", "behaviors")):
        kinds = [k["properties"]["kind"]["const"] for k in defs[name]["oneOf"]]
        assert kinds == registry.known(category)
    behavior = defs["Behavior"]["oneOf"][0]["properties"]
    assert {"preconditions", "add", "delete", "priority", "gain"} <= set(behavior)


# -- declaring a schema ---------------------------------------------------------------------

class Drive:
    def __init__(self, speed=10.0, label="x"):
        self.speed, self.label = speed, label

    def reset(self, rng):
        pass

    def act(self, percept):
        raise AssertionError


class DriveParams(Params):
    speed: Number(0.0, 50.0) = 10.0
    label: str = "x"


def drive_typed(speed: float = 10.0, steps: int = 3, *, label: str = "x") -> Drive:
    return Drive(speed, label)


def drive_open(speed: float = 1.0, **extra: object) -> Drive:
    return Drive(speed)


def registry_with(**kinds: tuple) -> Registry:
    class P:
        @hookimpl
        def cambrain_register_behaviors(self, register):
            for kind, args in kinds.items():
                register(kind, *args)
    return Registry(extra=[P()])


def built_error(registry: Registry, override: str) -> ScenarioError:
    with pytest.raises(ScenarioError) as e:
        build(load_scenario(SIMPLE, ["behaviors.going_straight.kind=drive", override],
                            registry=registry), registry)
    return e.value


def test_a_schema_given_to_register_is_the_kinds():
    registry = registry_with(drive=(Drive, DriveParams))
    assert registry.schema("behaviors", "drive") is DriveParams
    e = built_error(registry, "behaviors.going_straight.speed=70")
    assert e.key == "behaviors.going_straight.speed"
    assert e.detail == "70 is out of range: expected 0 <= value <= 50"


def test_a_params_attribute_on_the_factory_declares_it_too():
    class WithParams(Drive):
        Params = DriveParams

    registry = registry_with(drive=(WithParams,))
    assert registry.schema("behaviors", "drive") is DriveParams


def test_an_undeclared_kind_gets_a_schema_from_its_signature():
    schema = derive(drive_typed)
    assert list(schema.model_fields) == ["speed", "steps", "label"]
    values, errors = check(schema, {"speed": "fast", "steps": 2.5, "lable": "y"}, "b")
    assert values == {}
    assert [(e.key, e.detail) for e in errors] == [
        ("b.speed", "expected a number, got string 'fast'; allowed: -1e+12 <= value <= 1e+12"),
        ("b.steps", "expected an integer, got number 2.5"),
        ("b", "unknown parameter 'lable' (this kind accepts: speed, steps, label); did you "
              "mean 'label'?"),
    ]
    assert check(schema, {"steps": 4}, "b") == ({"steps": 4}, [])


def test_kwargs_allow_any_further_key_and_a_builtin_factory_any_key():
    values, errors = check(derive(drive_open), {"speed": 2, "colour": "red"}, "b")
    assert errors == [] and values == {"speed": 2.0, "colour": "red"}
    assert check(derive(dict), {"anything": 1}, "b") == ({"anything": 1}, [])


def test_register_refuses_a_params_that_is_not_a_model():
    registry = registry_with(drive=(Drive, {"speed": float}))
    assert "drive" not in registry.known("behaviors")
    assert "params is a pydantic model class" in str(registry.failures[0])


def test_the_factory_gets_the_validated_values_of_the_given_keys_only():
    seen = {}

    class Probe(Drive):
        def __init__(self, **kwargs):
            seen.update(kwargs)
            super().__init__(**kwargs)

    class ProbeParams(Params):
        speed: Number(0.0, 50.0) = 10.0
        label: str = "x"

    registry = registry_with(drive=(Probe, ProbeParams))
    build(load_scenario(SIMPLE, ["behaviors.going_straight.kind=drive",
                                 "behaviors.going_straight.speed=7"], registry=registry),
          registry)
    assert seen == {"speed": 7.0} and isinstance(seen["speed"], float)


def test_every_built_in_kind_declares_its_schema():
    registry = Registry(entry_points=False)
    for category, kinds in registry.kinds.items():
        for kind, info in kinds.items():
            assert isinstance(info.params, type) and issubclass(info.params, BaseModel), \
                (category, kind)


class _Steps(Params):
    steps: Integer(1, 10) = 3


def test_a_nested_bad_key_is_named_with_its_full_path():
    _values, errors = check(_Steps, {"steps": [1]}, "task")
    assert [(e.key, e.detail) for e in errors] == [
        ("task.steps", "expected an integer, got list [1]; allowed: 1 <= value <= 10")]


def test_a_parsed_scenario_is_checked_against_a_registry_in_python(tmp_path):
    from cambrain.core import parse_scenario
    raw = tomllib.loads(five_errors_file(tmp_path).read_text())
    raw["scenario"]["dt"] = 0.1
    raw["arena"]["lamps"][0]["reach"] = 600
    with pytest.raises(ScenarioErrors) as e:
        check_parameters(parse_scenario(raw), Registry())
    assert [p.key for p in e.value.errors] == list(FIVE_PROBLEMS)[2:]
