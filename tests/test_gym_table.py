"""The ``[gym]`` table in the core scenario format: ``cambrain check`` validates it (with
the key path of each error, all at once with the file's other errors, its facts against
the built backend), ``cambrain schema`` shows it, ``cambrain run`` ignores it, and the
core needs neither gymnasium nor cambrain.gym for it."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib

import pytest

from cambrain.cli import main
from cambrain.core import ScenarioErrors, load_scenario
from cambrain.core.gym_table import GymTable
from tests.conftest import ARENAS

SIMPLE = ARENAS / "simple.toml"
GOOD = ('\n[gym]\nmax_steps = 500\nterminate_when = ["collided"]\naction_units = "mm/s"\n'
        '[gym.reward]\nalive = 0.5\nbattery = 2.0\nterminal = -10.0\n'
        'facts = { collided = -1.0 }\n')


def _file(tmp_path, extra: str, text: str | None = None):
    path = tmp_path / "gym.toml"
    path.write_text((text or SIMPLE.read_text()) + extra)
    return path


def test_a_good_gym_table_passes_check_and_run_ignores_it(tmp_path, capsys):
    path = _file(tmp_path, GOOD)
    assert main(["check", str(path)]) == 0
    assert main(["run", str(path), "--no-rerun", "--steps", "5"]) == 0
    scenario = load_scenario(path)
    assert scenario.max_steps == 20000  # the run's length is the scenario's, not gym's
    assert GymTable.model_validate(scenario.raw["gym"]).reward.facts == {"collided": -1.0}


def test_every_error_of_a_gym_table_is_reported_with_its_key_and_the_others_too(tmp_path,
                                                                                capsys):
    text = SIMPLE.read_text().replace("dt = 0.1 ", "dt = 5 ", 1)
    path = _file(tmp_path, '\n[gym]\nmax_steps = 0\nhorizon = 3\naction_units = "rpm"\n'
                 'terminate_when = "collided"\n[gym.reward]\nalive = "yes"\n'
                 'facts = { collided = 1e10 }\n', text)
    assert main(["check", str(path)]) == 2
    lines = capsys.readouterr().err.splitlines()
    expected = {
        "scenario.dt": "0.001 <= value <= 1",
        "gym.max_steps": "0 is out of range: expected 1 <= value <= 100,000,000 (steps)",
        "gym.terminate_when": "expected a list of strings, got string 'collided'",
        "gym.reward.alive": "expected a number, got string 'yes'; allowed: "
                            "-1e+09 <= value <= 1e+09",
        "gym.reward.facts.collided": "10000000000.0 is out of range: expected -1e+09 <= value <= "
                                     "1e+09",
        "gym.action_units": "'rpm' is not one of: 'fraction', 'mm/s'",
        "gym.horizon": "unknown key 'horizon' (allowed keys: action_units, max_steps, "
                       "reward, terminate_when)",
    }
    assert len(lines) == len(expected), lines
    for key, fragment in expected.items():
        line = next((x for x in lines if x.startswith(f"error: {path}: key '{key}': ")), None)
        assert line is not None, (key, lines)
        assert fragment in line, line
    with pytest.raises(ScenarioErrors) as err:
        load_scenario(path)
    assert {e.key for e in err.value.errors} == set(expected)


def test_check_refuses_a_fact_the_backend_does_not_have(tmp_path, capsys):
    path = _file(tmp_path, '\n[gym]\nterminate_when = ["colided"]\n'
                 '[gym.reward]\nfacts = { bumped = 1.0 }\n')
    assert main(["check", str(path)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith(f"error: {path}: key 'gym.terminate_when': 'colided' is not a "
                               "fact of the backend (its facts: collided, ")
    assert lines[1].startswith(f"error: {path}: key 'gym.reward.facts.bumped': 'bumped' is "
                               "not a fact")


def test_the_schema_shows_the_gym_table(tmp_path, capsys):
    jsonschema = pytest.importorskip("jsonschema")
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    gym = schema["$defs"][schema["properties"]["gym"]["$ref"].split("/")[-1]]
    assert set(gym["properties"]) == {"max_steps", "terminate_when", "reward", "action_units"}
    assert gym["additionalProperties"] is False
    validator = jsonschema.Draft202012Validator(schema)
    good = tomllib.loads(SIMPLE.read_text() + GOOD)
    assert list(validator.iter_errors(good)) == []
    for bad in ({"max_steps": 0}, {"horizon": 3}, {"reward": {"alive": "yes"}},
                {"action_units": "rpm"}):
        assert list(validator.iter_errors({**good, "gym": bad})), bad


def test_the_core_reads_a_gym_table_without_gymnasium_or_cambrain_gym(tmp_path):
    path = _file(tmp_path, GOOD)
    code = ("import sys; sys.modules['gymnasium'] = None\n"
            "from cambrain.core import load_scenario, default_registry, build\n"
            f"s = load_scenario({str(path)!r}, registry=default_registry())\n"
            "build(s)\n"
            "print(sorted(m for m in sys.modules if m.startswith(('cambrain.gym', "
            "'gymnasium'))))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "['gymnasium']"  # only the None placeholder: nothing imported it
