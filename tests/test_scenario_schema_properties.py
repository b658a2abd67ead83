"""Hypothesis: scenarios made within the format's stated limits parse, with the values they
were given; each of several independent bad values gets its own located error, all in one
ScenarioError, never a traceback."""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cambrain.core import ScenarioError, limits, parse_scenario

BASE = tomllib.loads((Path(__file__).parent.parent / "arenas" / "simple.toml").read_text())


def finite(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


#: key path -> a strategy of values the format accepts there
VALID = {
    ("scenario", "seed"): st.integers(0, 2**63 - 1),
    ("scenario", "max_steps"): st.integers(1, limits.MAX_STEPS),
    ("scenario", "dt"): finite(*limits.DT),
    ("robot", "start", "heading"): finite(*limits.HEADING),
    ("arena", "lamps", 0, "reach"): finite(*limits.REACH),
    ("robot", "battery", "cost_per_step"): finite(0.0, limits.MAX_BATTERY),
    ("behaviors", "going_straight", "gain"): finite(0.0, limits.MAX_GAIN),
    ("behaviors", "going_straight", "priority"): finite(-limits.MAX_PRIORITY,
                                                        limits.MAX_PRIORITY),
    ("goals", "full_battery", "protected"): st.booleans(),
}

#: TOML integers are 64-bit; a larger one is refused before anything else (limits.INT64)
integers = st.integers(*limits.INT64)
not_a_number = st.one_of(st.text(max_size=5), st.booleans(), st.lists(integers, max_size=2),
                         st.dictionaries(st.sampled_from("ab"), integers, max_size=1))
#: key path -> a strategy of values the format refuses there, each on its own
BAD = {
    ("scenario", "seed"): st.one_of(st.integers(limits.INT64[0], -1), finite(-5.0, 5.0),
                                    not_a_number),
    ("scenario", "max_steps"): st.one_of(st.integers(limits.MAX_STEPS + 1, 2**62),
                                         st.integers(limits.INT64[0], 0), not_a_number),
    ("scenario", "dt"): st.one_of(finite(1.5, 1e9), finite(-1e9, 1e-4), not_a_number),
    ("robot", "start", "heading"): st.one_of(finite(361.0, 1e12), finite(-1e12, -361.0),
                                             not_a_number),
    ("arena", "lamps", 0, "reach"): st.one_of(finite(-1e12, 0.5), finite(1.1e7, 1e12),
                                              not_a_number),
    ("behaviors", "going_straight", "gain"): st.one_of(finite(-1e12, -1e-3),
                                                       finite(2e6, 1e12), not_a_number),
    ("goals", "full_battery", "protected"): st.one_of(integers, st.text(max_size=4)),
    ("arena", "obstacles", 1, "box"): st.lists(finite(1.0, 50.0), min_size=0, max_size=3),
    ("scenario", "nme"): integers,
    ("robot", "battery", "colour"): st.text(max_size=3),
}


def key_of(path: tuple) -> str:
    key = ""
    for part in path:
        key = f"{key}[{part}]" if isinstance(part, int) else f"{key}.{part}" if key else part
    return key


def put(raw: dict, path: tuple, value: object) -> None:
    node = raw
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.fixed_dictionaries({k: v for k, v in VALID.items()}))
def test_values_within_the_limits_parse_as_given(values):
    raw = copy.deepcopy(BASE)
    for path, value in values.items():
        put(raw, path, value)
    s = parse_scenario(raw)
    assert s.seed == values[("scenario", "seed")]
    assert s.max_steps == values[("scenario", "max_steps")]
    assert s.dt == values[("scenario", "dt")]
    assert math.isclose(s.robot.heading, math.radians(values[("robot", "start", "heading")]))
    assert s.arena.lamps[0].reach == values[("arena", "lamps", 0, "reach")]
    assert s.behaviors["going_straight"].gain == values[("behaviors", "going_straight",
                                                          "gain")]
    assert s.goals["full_battery"].protected is values[("goals", "full_battery",
                                                         "protected")]


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_each_mutation_gets_one_error_at_its_key(data):
    paths = data.draw(st.lists(st.sampled_from(sorted(BAD, key=str)), min_size=1,
                               max_size=len(BAD), unique=True))
    raw = copy.deepcopy(BASE)
    for path in paths:
        put(raw, path, data.draw(BAD[path], label=key_of(path)))
    try:
        parse_scenario(raw)
    except ScenarioError as exc:
        found = [e.key for e in exc.errors]
    else:
        raise AssertionError(f"accepted with bad values at {paths}")
    wanted = {key_of(p) for p in paths}
    assert len(found) == len(paths), (found, wanted)
    for key in found:  # an error may sit at the bad value's key or inside it ([i])
        assert any(key == w or key.startswith(f"{w}[") or key.startswith(f"{w}.")
                   for w in wanted), (key, wanted)
