"""Hypothesis: any generated scenario table is accepted or raises ScenarioError, nothing else."""

from __future__ import annotations

import copy
import json
import tomllib
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cambrain.core import ScenarioError, build, default_registry, limits, parse_scenario
from cambrain.core.arena import Box
from cambrain.core.scenario import check_kinds

BASE = tomllib.loads((Path(__file__).parent.parent / "arenas" / "simple.toml").read_text())

scalars = st.one_of(
    st.integers(-10**6, 10**13), st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(), st.text(max_size=8), st.sampled_from(["khepera", "priority", "ir", "max"]))
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=8)


def paths(node, prefix=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield (*prefix, k)
            yield from paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield (*prefix, i)
            yield from paths(v, (*prefix, i))


ALL_PATHS = list(paths(BASE))


@st.composite
def mutated(draw):
    raw = copy.deepcopy(BASE)
    for _ in range(draw(st.integers(1, 4))):
        path = draw(st.sampled_from(ALL_PATHS))
        parent = raw
        try:
            for part in path[:-1]:
                parent = parent[part]
            action = draw(st.sampled_from(["replace", "delete", "add"]))
            if action == "replace":
                parent[path[-1]] = draw(values)
            elif action == "delete":
                del parent[path[-1]]
            elif isinstance(parent, dict):
                parent[draw(st.text(min_size=1, max_size=6))] = draw(values)
        except (KeyError, IndexError, TypeError):
            continue
    return raw


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_loader_accepts_or_raises_scenario_error(raw):
    try:
        scenario = parse_scenario(raw)
        check_kinds(scenario, default_registry())
        build(scenario)
    except ScenarioError as exc:
        assert str(exc)  # a message for people, never empty


# --- the limits hold for every accepted scenario -------------------------------------------

def _toml(value):
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml(v)}" for k, v in value.items()) + "}"
    return repr(value)


def _depth(value):
    """Containers on the deepest path (a scalar: 0)."""
    if isinstance(value, list | dict):
        items = value.values() if isinstance(value, dict) else value
        return 1 + max((_depth(v) for v in items), default=0)
    return 0


tricky_text = st.text(st.sampled_from('[]{}"\'#\\ab\n'), max_size=6).filter(
    lambda s: "\n" not in s)
plain = st.recursive(
    st.one_of(st.integers(-5, 5), st.booleans(), tricky_text),
    lambda inner: st.one_of(st.lists(inner, max_size=3),
                            st.dictionaries(st.sampled_from("abc"), inner, max_size=2)),
    max_leaves=12)


@settings(max_examples=300, deadline=None)
@given(plain)
def test_the_depth_scan_agrees_with_the_parser(value):
    """Brackets inside strings never count; every array and inline table does."""
    text = f"v = {_toml(value)}\n# a comment with [[[ and {{{{\n"
    assert tomllib.loads(text)["v"] == value
    assert limits.nesting_depth(text) == _depth(value)
    assert limits.document_problem({"v": value}) is None  # nothing here is over a limit


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated())
def test_accepted_scenarios_stay_within_the_limits(raw):
    try:
        s = parse_scenario(raw)
    except ScenarioError:
        return
    b = s.robot.battery
    assert 0 < b.initial <= b.max <= limits.MAX_BATTERY
    assert 0 <= b.cost_per_step <= limits.MAX_BATTERY
    assert 0 <= b.recharge_per_step <= limits.MAX_BATTERY
    assert limits.DT[0] <= s.dt <= limits.DT[1]
    assert limits.FILE_NAME.fullmatch(s.name)
    for name in (*s.sensors, *s.goals, *s.behaviors, *s.arena.regions):
        assert limits.COMPONENT_NAME.fullmatch(name)
    for shape in (*s.arena.obstacles, *s.arena.regions.values()):
        assert_inside(shape, s.arena)


def assert_inside(shape, arena):
    if isinstance(shape, Box):
        box = (shape.x, shape.y, shape.x + shape.width, shape.y + shape.height)
    else:
        r = shape.radius
        box = (shape.x - r, shape.y - r, shape.x + r, shape.y + r)
    assert 0 <= box[0] <= box[2] <= arena.width and 0 <= box[1] <= box[3] <= arena.height


coordinates = st.floats(-200, 1200, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(st.one_of(
    st.tuples(st.just("box"), st.lists(coordinates, min_size=4, max_size=4)),
    st.tuples(st.just("circle"), st.lists(coordinates, min_size=3, max_size=3))))
def test_an_obstacle_is_accepted_exactly_when_it_lies_inside_the_room(shape):
    kind, numbers = shape
    raw = copy.deepcopy(BASE)
    raw["arena"]["obstacles"] = [{kind: numbers}]
    if kind == "box":
        x, y, w, h = numbers
        inside = w >= 1 and h >= 1 and x >= 0 and y >= 0 and x + w <= 1000 and y + h <= 1000
    else:
        x, y, r = numbers
        inside = r >= 1 and x - r >= 0 and y - r >= 0 and x + r <= 1000 and y + r <= 1000
    try:
        parse_scenario(raw)
        accepted = True
    except ScenarioError as exc:
        assert exc.key.startswith("arena.obstacles[0]")
        accepted = False
    assert accepted == inside
