"""Fuzzing module files: whatever is written, loading answers a valid module or one
ModuleFileError that names the file, never another exception; a module that loads also
grows within its cap (or is refused so) and steps.

Inputs: random bytes and text, and the shipped obstacle avoider mutated: keys deleted,
values replaced by any JSON (NaN and Infinity included), by huge or negative numbers, by
the wrong type, or by arrays nested thousands deep; its text truncated or a byte flipped.
"""

from __future__ import annotations

import base64
import copy
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cambrain.core import Arena, BuildContext, Percept, RobotSpec
from cambrain.plugins.codi import CoDiModule, ModuleFile, load_module
from cambrain.plugins.codi.module_file import ModuleFileError
from cambrain.plugins.khepera.spec import khepera_spec

SHIPPED = json.loads((Path(__file__).resolve().parent.parent /
                      "cambrain/plugins/codi/shipped/avoid_obstacle.json").read_text())
NEST = "@@nest@@"
FUZZ = settings(max_examples=300, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])

scalars = (st.none() | st.booleans() | st.integers() | st.integers(-2**70, 2**70)
           | st.floats() | st.text(max_size=12))
json_values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4)
                           | st.dictionaries(st.text(max_size=6), inner, max_size=3),
                           max_leaves=8)
huge = st.sampled_from([0, -1, 1, 2, 7, 9, 25, 129, 4097, 10**4, 10**6, 2**31, 2**63, 10**30,
                        1e308, -1e308, 2.5, 12.0])


def paths(value: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path of a JSON document (the chromosome data and made's text included)."""
    out = [prefix] if prefix else []
    if isinstance(value, dict):
        for k, v in value.items():
            out += paths(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out += paths(v, (*prefix, i))
    return out


def swap_type(value: Any) -> Any:
    """The same content as another JSON type: 2 -> "2", true -> "true", [..] -> {..}."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int | float):
        return str(value) if isinstance(value, int) else [value]
    if isinstance(value, str):
        return {"value": value}
    if isinstance(value, list):
        return {str(i): v for i, v in enumerate(value)}
    return list(value.values()) if isinstance(value, dict) else 0


@st.composite
def mutated_shipped(draw: st.DrawFn) -> str:
    d = copy.deepcopy(SHIPPED)
    nest = 0
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(paths(d)))
        parent = d
        for part in path[:-1]:
            parent = parent[part]
        op = draw(st.sampled_from(["delete", "replace", "huge", "swap", "nest"]))
        if op == "delete":
            del parent[path[-1]]
        elif op == "replace":
            parent[path[-1]] = draw(json_values)
        elif op == "huge":
            parent[path[-1]] = draw(huge)
        elif op == "swap":
            parent[path[-1]] = swap_type(parent[path[-1]])
        else:
            parent[path[-1]] = NEST
            nest = draw(st.integers(2, 5000))
    if draw(st.booleans()):
        d[draw(st.text(min_size=1, max_size=8))] = draw(json_values)  # maybe an unknown key
    text = json.dumps(d, indent=draw(st.sampled_from([None, 1, 2])))
    return text.replace(json.dumps(NEST), "[" * nest + "]" * nest)


@st.composite
def damaged_text(draw: st.DrawFn) -> bytes:
    raw = json.dumps(SHIPPED, indent=2).encode()
    at = draw(st.integers(0, len(raw) - 1))
    if draw(st.booleans()):
        return raw[:at]  # truncated
    return raw[:at] + bytes([raw[at] ^ draw(st.integers(1, 255))]) + raw[at + 1:]


def context(base_dir: Path) -> BuildContext:
    return BuildContext(arena=Arena(1000, 1000), robot=RobotSpec(100, 100, 0.0), dt=0.1,
                        seed=1, base_dir=base_dir, spec=khepera_spec(max_speed=1000.0))


def answers_cleanly(folder: Path, content: bytes | str) -> ModuleFile | None:
    """Write, load, and if it loads, build the behaviour and take one step."""
    path = folder / "m.json"
    path.write_bytes(content.encode() if isinstance(content, str) else content)
    try:
        module = load_module(path)
    except ModuleFileError as exc:
        assert str(path) in str(exc) and len(str(exc).splitlines()) == 1
        return None
    behaviour = CoDiModule(str(path))
    try:
        behaviour.bind(context(folder))
    except ModuleFileError as exc:  # growth cut at its cap
        assert str(path) in str(exc) and "still growing" in str(exc)
        return module
    behaviour.reset(np.random.default_rng(0))
    cmd = behaviour.act(Percept({"ir": np.full(8, 900.0), "light": np.full(8, 100.0)},
                                battery=1, battery_max=1))
    assert math.isfinite(cmd.left) and math.isfinite(cmd.right)
    return module


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


def test_the_unmutated_module_loads_and_steps(folder):
    assert answers_cleanly(folder, json.dumps(SHIPPED)) is not None


@FUZZ
@given(st.binary(max_size=3000))
def test_random_bytes(folder, content):
    answers_cleanly(folder, content)


@FUZZ
@given(st.text(max_size=300).map(lambda t: "{" + t))
def test_random_text(folder, content):
    answers_cleanly(folder, content)


@FUZZ
@given(mutated_shipped())
def test_mutated_shipped_module(folder, content):
    answers_cleanly(folder, content)


@FUZZ
@given(damaged_text())
def test_truncated_or_flipped_module(folder, content):
    answers_cleanly(folder, content)


@st.composite
def odd_valid_module(draw: st.DrawFn) -> str:
    """A module file that follows every rule, in odd shapes: sides of 1, a torus of 2, any
    segment bytes, any threshold and coding. It must load, grow and step."""
    ndim = draw(st.sampled_from([2, 3]))
    space = draw(st.lists(st.integers(1, 6), min_size=ndim, max_size=ndim)
                 .filter(lambda s: math.prod(s) >= 10))
    cells = draw(st.lists(st.tuples(*[st.integers(0, s - 1) for s in space]), min_size=10,
                          max_size=10, unique=True))
    faces = (1 << 2 * ndim) - 1
    segments = draw(st.lists(st.integers(0, 255), min_size=math.prod(space),
                             max_size=math.prod(space)))
    data = bytes(s & (0b11000000 | faces) for s in segments)
    io = {"inputs": [list(c) for c in cells[:8]], "outputs": [list(c) for c in cells[8:]],
          "reading": draw(st.sampled_from(["ir", "light"])),
          "steps_per_action": draw(st.integers(1, 64)),
          "input_rate": draw(st.floats(1e-6, 1.0)),
          "coding": draw(st.sampled_from(["deterministic", "bernoulli"])),
          "rate_full": draw(st.floats(1e-6, 1.0)), "silent": draw(st.floats(-1, 1)),
          "busy": draw(st.floats(-1, 1))}
    return json.dumps({"format": "cambrain.codi.module", "version": 1, "space": space,
                       "torus": draw(st.booleans()), "threshold": draw(st.integers(1, 8)),
                       "io": io, "chromosome": {"data": base64.b64encode(data).decode()}})


@FUZZ
@given(odd_valid_module())
def test_a_module_that_follows_the_rules_loads_and_steps(folder, content):
    assert answers_cleanly(folder, content) is not None
