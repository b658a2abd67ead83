"""The new-user docs cannot drift from the code: their tables are read and checked here.

``docs/khepera.md``: the sensor layout is the plugin's poses (and percept index i is the
sensor at that pose, through the real backend), the numbers are the constants they name,
the IR staircase and the light examples are what ``Sensing`` reads, every ``Percept`` field
and backend fact and ``[backend]`` key is documented with the code's defaults.
``docs/scenarios.md``: every key the parser reads (asked of the parser itself, through its
"allowed keys" message), its defaults, the limits of ``core/limits.py``, every parameter of
every built-in kind. ``docs/outputs.md``: every ``RunResult`` field and the sweep CSV's
columns, in order, from a real sweep. The picture script runs and draws both pictures.
"""

from __future__ import annotations

import importlib
import inspect
import math
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import attrs
import numpy as np
import pytest
from matplotlib.image import imread

from cambrain.core import Arena, Circle, Lamp, Percept, Registry, RunResult, ScenarioError
from cambrain.core import limits as core_limits
from cambrain.core.arena import RobotSpec
from cambrain.core.factories import accepted_parameters
from cambrain.core.gym_table import gym_table
from cambrain.core.registry import BUILTIN_PLUGINS
from cambrain.core.scenario import (
    RESERVED_BEHAVIOR_KEYS,
    RESERVED_GOAL_KEYS,
    load_scenario,
    parse_scenario,
)
from cambrain.plugins.khepera import KheperaBackend, Noise
from cambrain.plugins.khepera.robot import N_SENSORS, SENSOR_POSES_DEG

from .system import VULKAN_PACKAGE

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
SCRIPT = DOCS / "images" / "make_sensor_pictures.py"
SIMPLE = ROOT / "arenas" / "simple.toml"
PROGRAMMED = ROOT / "arenas" / "simple-programmed.toml"
TICKED = re.compile(r"`([^`]+)`")


def section(doc: str, heading: str) -> str:
    """The text under the ``## heading`` of ``docs/<doc>`` (up to the next ``## ``)."""
    text = (DOCS / doc).read_text()
    match = re.search(rf"^## {re.escape(heading)}\n(.*?)(?=^## |\Z)", text, re.M | re.S)
    assert match, f"docs/{doc} has no section '## {heading}'"
    return match.group(1)


def table(doc: str, heading: str) -> list[list[str]]:
    """The rows (cells stripped) of the first table in a section, without its header."""
    lines = []
    for line in section(doc, heading).splitlines():
        if line.startswith("|"):
            lines.append(line)
        elif lines:
            break
    rows = [[c.strip() for c in ln.strip().strip("|").split("|")] for ln in lines]
    assert len(rows) > 2, f"no table under '## {heading}' in docs/{doc}"
    return rows[2:]  # header and |---| line


def ticked(cell: str) -> list[str]:
    return TICKED.findall(cell)


def number(cell: str) -> float:
    return float(cell.replace(",", "").strip("`"))


@pytest.fixture(scope="module")
def pictures():
    """The picture script as a module: its sensing helpers are what the pictures show."""
    spec = importlib.util.spec_from_file_location("make_sensor_pictures", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# -- docs/khepera.md ------------------------------------------------------------------------

def test_sensor_layout_table_is_the_plugins_poses():
    rows = table("khepera.md", "Sensor layout")
    assert [int(r[0]) for r in rows] == list(range(N_SENSORS))
    documented = np.array([[number(r[3]), number(r[4]), number(r[2])] for r in rows])
    np.testing.assert_array_equal(documented, SENSOR_POSES_DEG)


def _backend(obstacles=(), lamps=()) -> KheperaBackend:
    arena = Arena(1000.0, 1000.0, tuple(obstacles), tuple(lamps))
    return KheperaBackend(arena, RobotSpec(500.0, 500.0, 0.0),
                          noise={"ir": 0.0, "light": 0.0, "wheels": 0.0})


@pytest.mark.parametrize("index", range(N_SENSORS))
def test_percept_index_is_the_sensor_at_the_documented_pose(index):
    """An obstacle (a lamp) on sensor i's documented axis is seen most by percept.readings["ir"][i]
    (light[i]), through the real backend: the table's index is the percept's index."""
    row = table("khepera.md", "Sensor layout")[index]
    angle, x, y = math.radians(number(row[2])), number(row[3]), number(row[4])
    axis = np.array([math.cos(angle), math.sin(angle)])
    at = np.array([500.0 + x, 500.0 + y])
    ir = _backend(obstacles=[Circle(*(at + 15.0 * axis), 5.0)]).reset(0).readings["ir"]
    assert ir[index] == ir.max() > 0 and np.sum(ir == ir.max()) == 1, ir
    light = _backend(lamps=[Lamp(*(at + 100.0 * axis), 250.0)]).reset(0).readings["light"]
    assert light[index] == light.min() < 500 and np.sum(light == light.min()) == 1, light


def _code_value(path: str):
    """``robot.ROBOT_RADIUS`` (in the Khepera plugin) or a full dotted path; an attrs
    class's field gives its default."""
    parts = path.split(".")
    if parts[0] != "cambrain":
        parts = ["cambrain", "plugins", "khepera", *parts]
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for i, name in enumerate(parts[cut:]):
            if attrs.has(obj) and i == len(parts[cut:]) - 1:
                return getattr(attrs.fields(obj), name).default
            obj = getattr(obj, name)
        return obj
    raise AssertionError(f"no module for {path}")


def test_numbers_table_is_the_code():
    rows = table("khepera.md", "Numbers")
    assert len(rows) >= 10
    for quantity, value, _unit, code in rows:
        (path,) = ticked(code)
        assert number(value) == pytest.approx(float(_code_value(path)), rel=1e-12), quantity


def _ir_rows():
    for distances, reading in table("khepera.md", "IR proximity"):
        if "and more" in distances:
            lo = number(distances.split()[0])
            yield (lo, lo + 1.0, 100.0), number(reading)
        else:
            lo, hi = (number(d) for d in distances.split("-"))
            yield (lo, (lo + hi) / 2, hi), number(reading)


def test_ir_staircase_is_what_the_sensing_reads(pictures):
    rows = list(_ir_rows())
    assert len(rows) == 6
    for distances, reading in rows:
        got = pictures.ir_against_wall("khepera", np.array(distances))
        np.testing.assert_allclose(got, reading, err_msg=f"at {distances} mm")


def test_ir_models_documented():
    text = section("khepera.md", "IR proximity")
    from cambrain.plugins.khepera.params import IR_MODELS
    for model in IR_MODELS:
        assert f'ir_model = "{model}"' in text


def test_light_examples_are_what_the_sensing_reads(pictures):
    rows = table("khepera.md", "Ambient light")
    assert len(rows) >= 4
    for reach, distance, angle, reading in rows:
        got = pictures.light_from_lamp(number(reach), number(distance), number(angle))
        assert got == pytest.approx(number(reading)), (reach, distance, angle)


def test_percept_fields_are_documented():
    rows = table("khepera.md", "The `Percept`")
    assert [ticked(r[0])[0] for r in rows] == [f.name for f in attrs.fields(Percept)]


def test_backend_facts_are_documented():
    backend = KheperaBackend(load_scenario(SIMPLE).arena, RobotSpec(150.0, 150.0, 0.0))
    regions = list(backend.arena.regions)
    rows = table("khepera.md", "The `Percept`")  # the first table is the Percept's
    facts_text = section("khepera.md", "The `Percept`").split("| fact |", 1)[1]
    documented = []
    for line in facts_text.splitlines():
        if line.startswith("|") and not line.startswith("|---"):
            for name in ticked(line.split("|")[1]):
                documented += [f"in_{r}" for r in regions] if name == "in_<region>" else [name]
    assert rows and sorted(documented) == sorted(backend.spec().fact_names)


def test_backend_table_is_the_factory():
    rows = {ticked(r[0])[0]: r for r in table("khepera.md", "The `[backend]` table")}
    params = accepted_parameters(KheperaBackend) - {"arena", "robot", "dt"}
    assert set(rows) == params | {"kind"}
    defaults = {n: p.default for n, p in inspect.signature(KheperaBackend).parameters.items()}
    defaults["noise"] = attrs.asdict(Noise())
    for name, (_, _, default, _) in rows.items():
        if name in ("kind", "substeps"):
            continue
        value = tomllib.loads(f"v = {default.strip('`')}")["v"]
        assert value == defaults[name], name


# -- docs/scenarios.md ----------------------------------------------------------------------

def _allowed_keys(raw: dict, path: str) -> set[str]:
    """The keys the parser reads in the table at ``path``, from its own message about an
    unknown key there (so the list is the code's, not a copy)."""
    node = raw
    for part in filter(None, re.split(r"\.|\[(\d+)\]", path)):
        node = node[int(part)] if part.isdigit() else node[part]
    node["zz_unknown"] = 1
    with pytest.raises(ScenarioError) as info:
        parse_scenario(raw)
    match = re.search(r"allowed keys: ([^)]*)\)", str(info.value))
    assert match, str(info.value)
    return set(match.group(1).split(", "))


def _documented_keys() -> list[str]:
    return [ticked(r[0])[0] for r in table("scenarios.md", "Every key")]


@pytest.mark.parametrize("path", ["", "scenario", "arena", "arena.lamps[0]", "robot",
                                  "robot.start", "robot.battery"])
def test_every_key_the_parser_reads_is_documented(path):
    raw = tomllib.loads(SIMPLE.read_text())
    allowed = _allowed_keys(raw, path)
    doc_path = path.replace("[0]", "[i]")
    prefix = f"{doc_path}." if doc_path else ""
    children = {k[len(prefix):].split(".")[0].split("[")[0] for k in _documented_keys()
                if k.startswith(prefix)}
    if path == "robot":
        children = {"start", "battery"} & children  # documented as robot.start.at, ...
    assert children == allowed, f"docs/scenarios.md keys under '{path}'"


def test_behaviour_and_goal_format_keys_are_documented():
    keys = _documented_keys()
    assert {k.split(".")[-1] for k in keys if k.startswith("behaviors.<name>.")} == \
        set(RESERVED_BEHAVIOR_KEYS) - {"kind"}
    assert {k.split(".")[-1] for k in keys if k.startswith("goals.<name>.")} == \
        set(RESERVED_GOAL_KEYS) - {"kind"}


def _minimal_raw() -> dict:
    """arenas/simple.toml without any key that has a default."""
    raw = tomllib.loads(SIMPLE.read_text())
    for key in ("seed", "max_steps", "dt"):
        del raw["scenario"][key]
    del raw["arena"]["lamps"][0]["reach"]
    del raw["robot"]["start"]["heading"]
    del raw["robot"]["battery"]
    for table_ in (*raw["behaviors"].values(), *raw["goals"].values()):
        for key in ("gain", "protected"):
            table_.pop(key, None)
    return raw


DEFAULT_OF = {
    "scenario.seed": lambda s: s.seed,
    "scenario.max_steps": lambda s: s.max_steps,
    "scenario.dt": lambda s: s.dt,
    "arena.lamps[i].reach": lambda s: s.arena.lamps[0].reach,
    "robot.start.heading": lambda s: s.robot.heading,
    "robot.battery.initial": lambda s: s.robot.battery.initial,
    "robot.battery.cost_per_step": lambda s: s.robot.battery.cost_per_step,
    "robot.battery.region": lambda s: s.robot.battery.region,
    "goals.<name>.protected": lambda s: next(iter(s.goals.values())).protected,
    "behaviors.<name>.gain": lambda s: next(iter(s.behaviors.values())).gain,
    "gym.action_units": lambda s: gym_table(s.raw).action_units,
    "gym.reward.alive": lambda s: gym_table(s.raw).reward.alive,
    "gym.reward.battery": lambda s: gym_table(s.raw).reward.battery,
    "gym.reward.terminal": lambda s: gym_table(s.raw).reward.terminal,
}


def test_documented_defaults_are_the_parsers():
    scenario = parse_scenario(_minimal_raw())
    checked = set()
    for row in table("scenarios.md", "Every key"):
        key, default = ticked(row[0])[0], row[2].strip("`")
        try:
            value = tomllib.loads(f"v = {default}")["v"]
        except tomllib.TOMLDecodeError:
            continue  # (required), none, prose
        if isinstance(value, list | dict):
            continue
        assert key in DEFAULT_OF, f"a default documented for {key}: add it to DEFAULT_OF"
        assert DEFAULT_OF[key](scenario) == value, key
        checked.add(key)
    assert checked == set(DEFAULT_OF)
    assert scenario.robot.battery.max == 2500 and scenario.robot.battery.recharge_per_step \
        == scenario.robot.battery.max  # "the larger of initial and 2500", "max"


def test_limits_table_is_core_limits():
    rows = table("scenarios.md", "Limits")
    assert len(rows) >= 10
    for name, value, *_ in rows:
        (constant,) = ticked(name)
        code = getattr(core_limits, constant)
        if ".." in value:
            assert tuple(number(v) for v in value.split("..")) == tuple(map(float, code))
        else:
            assert number(value) == float(code), constant


def test_every_parameter_of_every_builtin_kind_is_documented():
    registry = Registry(builtins=BUILTIN_PLUGINS, entry_points=False)
    rows = {(r[0], ticked(r[1])[0]): r[2] for r in table("scenarios.md",
                                                          "Parameters of the built-in kinds")}
    expected = set()
    for category in ("backends", "sensors", "goals", "behaviors", "arbiters"):
        for kind in registry.known(category):
            expected.add((category, kind))
            params = (accepted_parameters(registry.factory(category, kind)) or set()) \
                - {"arena", "robot", "dt"}
            cell = rows.get((category, kind))
            assert cell is not None, f"{category} kind {kind} is not in docs/scenarios.md"
            missing = params - set(ticked(cell))
            assert not missing, f"{category} {kind}: parameters not documented: {missing}"
    assert set(rows) == expected


# -- docs/outputs.md ------------------------------------------------------------------------

def test_run_result_fields_are_documented():
    rows = table("outputs.md", "`RunResult`")
    assert [ticked(r[0])[0] for r in rows] == [f.name for f in attrs.fields(RunResult)]


def test_default_recording_path_is_documented():
    from cambrain.plugins.rerun import logger_for_cli
    scenario = load_scenario(SIMPLE)
    rows = table("outputs.md", "Where each output goes")
    (default,) = [ticked(r[2])[0] for r in rows if r[1] == "rerun recording"]
    assert logger_for_cli(scenario, None).sink == default.replace(
        "<scenario.name>", scenario.name).replace("<N>", str(scenario.seed))


def test_sweep_csv_columns_are_documented_in_order(tmp_path):
    out = tmp_path / "sweep.csv"
    proc = subprocess.run(
        [sys.executable, "-m", "cambrain.cli", "sweep", str(PROGRAMMED), "--seeds", "0:1",
         "--steps", "3", "--set", "arbiter.kind=priority", "--out", str(out)],
        capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    header = out.read_text().splitlines()[0].split(",")
    rows = table("outputs.md", "Sweep CSV")
    assert [r[0] for r in rows] == ["`<KEY>`", "`seed`", "`scenario` ... `battery_final`",
                                    "`selected:<behaviour>`"]
    result_fields = ticked(rows[2][2])
    behaviours = list(load_scenario(PROGRAMMED).behaviors)
    assert header == ["arbiter.kind", "seed", *result_fields,
                      *[f"selected:{b}" for b in behaviours]]
    assert set(result_fields) == {f.name for f in attrs.fields(RunResult)} - {
        "seed", "selections", "recording"}


# -- the pictures and the README ------------------------------------------------------------

def test_picture_script_draws_both_pictures(tmp_path):
    proc = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path)], capture_output=True,
                          text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    for name in ("khepera-sensors.png", "khepera-readings.png"):
        image = imread(tmp_path / name)
        assert image.shape[0] > 300 and image.shape[1] > 300
        assert image[..., :3].std() > 0.05  # something is drawn
        assert (DOCS / "images" / name).is_file()
        assert f"images/{name}" in (DOCS / "khepera.md").read_text()


def test_every_picture_the_docs_show_exists():
    for doc in [ROOT / "README.md", *DOCS.glob("*.md")]:
        for target in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", doc.read_text()):
            assert (doc.parent / target).is_file(), f"{doc.name}: {target}"


def test_readme_lists_every_doc_and_the_system_package():
    readme = (ROOT / "README.md").read_text()
    docs_list = readme.split("## Documentation", 1)[1].split("\n## ", 1)[0]
    for doc in DOCS.glob("*.md"):
        assert f"`docs/{doc.name}`" in docs_list, f"README does not list docs/{doc.name}"
    packages = readme.split("### System packages", 1)[1].split("\n#", 1)[0]
    assert f"`{VULKAN_PACKAGE}`" in packages and "tests/test_rerun_viewer.py" in packages
    assert "pip install -e . && cambrain run arenas/simple.toml\n" in readme
    install = ('-e ".[test,gym]" -e examples/cambrain-wander -e examples/cambrain-pointbot')
    assert f"pip install {install} && python -m pytest -q\n" in readme
    # CI installs what the README's test command installs, then runs that command
    ci = (ROOT / ".ci" / "run").read_text()
    assert f"pip install -q {install}\n" in ci and "\npython -m pytest -q\n" in ci
