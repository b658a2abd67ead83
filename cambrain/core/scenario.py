"""Scenario files (``arenas/*.toml``): parse, override, validate. A scenario is data only."""

from __future__ import annotations

import copy
import math
import sys
import tomllib
from collections.abc import Callable, Container, Iterable, Mapping
from pathlib import Path
from typing import Any

import attrs

from .arena import Arena, BatterySpec, Box, Circle, Lamp, RobotSpec, Shape
from .errors import ScenarioError
from .limits import (
    ARENA_SIZE,
    COMPONENT_NAME,
    COMPONENT_NAME_RULE,
    DT,
    FILE_NAME,
    FILE_NAME_RULE,
    HEADING,
    MAX_BATTERY,
    MAX_DEPTH,
    MAX_ENTRIES,
    MAX_FILE_BYTES,
    MAX_GAIN,
    MAX_PRIORITY,
    MAX_STEPS,
    MIN_SHAPE,
    REACH,
    InputRefused,
    check_text_depth,
    decode_text,
    document_problem,
    read_bounded,
)
from .tables import Table, check_numbers, describe, one_of, show

MAX_STEPS_LIMIT = MAX_STEPS  # the name run.py imports
#: Keys of a behaviour table that belong to the scenario format (the network's lists),
#: not to the behaviour's module; every other key is a module parameter.
RESERVED_BEHAVIOR_KEYS = ("kind", "preconditions", "add", "delete", "priority", "gain")
#: Keys of a goal table that are not parameters of the goal kind.
RESERVED_GOAL_KEYS = ("kind", "protected")


def non_parameter_keys(table_key: str) -> tuple[str, ...]:
    """The keys of the table at ``table_key`` that are not parameters of its kind."""
    parts = table_key.split(".")
    if len(parts) == 2 and parts[0] == "behaviors":
        return RESERVED_BEHAVIOR_KEYS
    if len(parts) == 2 and parts[0] == "goals":
        return RESERVED_GOAL_KEYS
    return ("kind",)


@attrs.frozen
class ComponentSpec:
    kind: str
    params: dict[str, Any] = attrs.field(factory=dict)
    key: str = ""


@attrs.frozen
class GoalSpec:
    kind: str
    protected: bool = False
    params: dict[str, Any] = attrs.field(factory=dict)
    key: str = ""


@attrs.frozen
class BehaviorSpec:
    name: str
    kind: str
    preconditions: tuple[str, ...] = ()
    add: tuple[str, ...] = ()
    delete: tuple[str, ...] = ()
    priority: float | None = None
    gain: float = 1.0
    params: dict[str, Any] = attrs.field(factory=dict)
    key: str = ""


@attrs.frozen
class Scenario:
    name: str
    seed: int
    max_steps: int
    dt: float
    backend: ComponentSpec
    arena: Arena
    robot: RobotSpec
    sensors: dict[str, ComponentSpec]
    goals: dict[str, GoalSpec]
    behaviors: dict[str, BehaviorSpec]
    arbiter: ComponentSpec
    path: Path | None = None
    raw: dict[str, Any] = attrs.field(factory=dict, repr=False)

    @property
    def base_dir(self) -> Path:
        return self.path.parent if self.path else Path.cwd()

    def with_overrides(self, overrides: Iterable[str] | Mapping[str, Any]) -> Scenario:
        """A new scenario with ``key.path=value`` overrides applied to this one's data."""
        raw = apply_overrides(self.raw, overrides, _registry_accepts(None))
        return parse_scenario(raw, path=self.path)


def load_scenario(path: str | Path, overrides: Iterable[str] | Mapping[str, Any] | None = None,
                  registry: Any = None) -> Scenario:
    """Read, override and validate a scenario file. Raises :class:`ScenarioError`."""
    path = Path(path)
    raw = read_toml(path)
    try:
        raw = apply_overrides(raw, overrides or (), _registry_accepts(registry))
        scenario = parse_scenario(raw, path=path)
        if registry is not None:
            check_kinds(scenario, registry)
    except ScenarioError as exc:
        raise exc.located(file=str(path)) from None
    return scenario


def read_toml(path: Path) -> dict[str, Any]:
    """A TOML file's document, read within the stated limits (:mod:`.limits`): at most
    ``MAX_FILE_BYTES`` of UTF-8 from a regular file, nested at most ``MAX_DEPTH`` deep."""
    try:
        text = decode_text(read_bounded(path, MAX_FILE_BYTES))
        check_text_depth(text)
    except OSError as exc:
        raise ScenarioError(f"cannot read scenario file: {exc.strerror or exc}",
                            file=str(path)) from None
    except InputRefused as exc:
        raise ScenarioError(f"this scenario file {exc}", file=str(path)) from None
    raw = _loads(text, str(path))
    problem = document_problem(raw)
    if problem is not None:
        raise ScenarioError(problem[1], key=problem[0] or None, file=str(path))
    return raw


def _loads(text: str, file: str | None = None) -> dict:
    """``tomllib.loads``; whatever it raises becomes one ScenarioError."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"TOML syntax error: {exc}", file=file) from None
    except RecursionError:  # a construct the depth scan does not see; never a traceback
        raise ScenarioError(f"nested too deeply: the limit is {MAX_DEPTH} levels",
                            file=file) from None
    except ValueError as exc:  # Python refuses integers of more than 4,300 digits
        detail = str(exc)
        if "integer string conversion" in detail:
            detail = (f"an integer of more than {sys.get_int_max_str_digits()} digits; "
                      f"expected a 64-bit integer")
        raise ScenarioError(f"TOML value error: {detail}", file=file) from None


#: the registry category of each kind-carrying table of a scenario
CATEGORIES = {"backend": "backends", "arbiter": "arbiters", "behaviors": "behaviors",
              "sensors": "sensors", "goals": "goals"}


def _registry_accepts(registry: Any) -> Callable[[str, Any], Container[str] | None]:
    """``accepts`` for :func:`apply_overrides` from a plugin registry (the default one if
    None): the parameters a kind's factory takes, everything for ``**kwargs``."""
    from .factories import accepted_parameters
    from .registry import default_registry

    def accepts(table: str, kind: Any) -> Container[str] | None:
        reg = registry if registry is not None else default_registry()
        category = CATEGORIES.get(table.split(".")[0])
        if category is None or not isinstance(kind, str) or kind not in reg.known(category):
            return None
        return accepted_parameters(reg.factory(category, kind))

    return accepts


def parse_override(item: str) -> tuple[str, Any]:
    """``a.b=value``: the value is read as TOML (numbers, booleans, lists), else as a string.

    The value is held to the limits of a scenario file (size, nesting depth, 64-bit
    integers). See :func:`apply_overrides` for what setting a ``kind`` does to the rest of
    its table.
    """
    if "=" not in item:
        raise ScenarioError(f"override {show(item)} must look like key.path=value")
    key, text = item.split("=", 1)
    key = key.strip()
    parts = key.split(".")
    if not key or any(not part for part in parts):
        raise ScenarioError(f"override {show(item)} has an empty key")
    if len(parts) > MAX_DEPTH:
        raise ScenarioError(f"override key has {len(parts)} parts; the limit is {MAX_DEPTH}",
                            key=key if len(key) <= 60 else f"{key[:56]} ...")
    if len(text) > MAX_FILE_BYTES:
        raise ScenarioError(f"override value is {len(text):,} characters; the limit is "
                            f"{MAX_FILE_BYTES:,}", key=key)
    line = f"v = {text}"
    try:
        check_text_depth(line, MAX_DEPTH, offset=len(parts) - 1)
    except InputRefused as exc:
        raise ScenarioError(f"override value {exc}", key=key) from None
    try:
        document = _loads(line)
        # one value only: 'x=1\n[scenario]...' is text, not a way to set other keys
        value = document["v"] if len(document) == 1 else text
    except ScenarioError as exc:
        if not exc.detail.startswith("TOML syntax error"):
            raise ScenarioError(exc.detail, key=key) from None
        value = text
    problem = document_problem(value, key, len(parts) - 1)
    if problem is not None:
        raise ScenarioError(problem[1], key=problem[0])
    return key, value


def apply_overrides(raw: dict[str, Any], overrides: Iterable[str] | Mapping[str, Any],
                    accepts: Callable[[str, Any], Container[str] | None] | None = None) -> dict:
    """A copy of ``raw`` with ``key.path=value`` overrides applied in order.

    Changing a component's kind starts its table afresh: when an override sets ``X.kind``
    to another kind than the table has, the parameters the file gave the old kind are
    dropped unless the new kind takes them too (``arbiter.kind=priority`` on a ``masm``
    arbiter forgets ``pi``, ``theta``...; ``fact_below`` -> ``fact_above`` keeps ``fact``
    and ``value``). ``accepts(table_key, kind)`` says which parameters a kind takes (None:
    not known, so drop them all); :func:`load_scenario` asks the plugin registry. Kept
    always: the keys of the scenario format (a behaviour's ``preconditions``, ``add``,
    ``delete``, ``priority``, ``gain``; a goal's ``protected``) and whatever an override
    set, before or after the kind. Setting a kind to the one the table has changes nothing.
    """
    raw = copy.deepcopy(raw)
    items = overrides.items() if isinstance(overrides, Mapping) else map(parse_override,
                                                                          overrides)
    items = list(items)
    overridden = {key for key, _ in items}
    for key, value in items:
        parts = key.split(".")
        node = raw
        for i, part in enumerate(parts[:-1]):
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                where = ".".join(parts[:i + 1])
                raise ScenarioError(f"cannot set '{key}': '{where}' is not a table", key=key)
            node = child
        if parts[-1] == "kind" and "kind" in node and node["kind"] != value:
            table = ".".join(parts[:-1])
            taken = accepts(table, value) if accepts is not None else None
            keep = set(non_parameter_keys(table))
            for name in [k for k in node if k not in keep]:
                if f"{table}.{name}" not in overridden and (taken is None or name not in taken):
                    del node[name]
        node[parts[-1]] = value
    return raw


def _box(value: Any, key: str) -> Box:
    x, y, w, h = check_numbers(value, key, 4)
    if w < MIN_SHAPE or h < MIN_SHAPE:
        raise ScenarioError(f"box width and height must be >= {MIN_SHAPE:g} mm, got {value}",
                            key=key)
    return Box(x, y, w, h)


def _circle(value: Any, key: str) -> Circle:
    x, y, r = check_numbers(value, key, 3)
    if r < MIN_SHAPE:
        raise ScenarioError(f"circle radius must be >= {MIN_SHAPE:g} mm, got {r}", key=key)
    return Circle(x, y, r)


SHAPES = {"box": _box, "circle": _circle}


def _shape(data: Any, key: str) -> Shape:
    return one_of(Table(data, key), SHAPES)


def _inside(shape: Shape, key: str, width: float, height: float) -> None:
    """A shape must lie inside the room (touching a wall is allowed)."""
    if isinstance(shape, Box):
        name, value = "box", [shape.x, shape.y, shape.width, shape.height]
        x0, y0, x1, y1 = shape.x, shape.y, shape.x + shape.width, shape.y + shape.height
    else:
        name, value = "circle", [shape.x, shape.y, shape.radius]
        x0, y0 = shape.x - shape.radius, shape.y - shape.radius
        x1, y1 = shape.x + shape.radius, shape.y + shape.radius
    if x0 < 0 or y0 < 0 or x1 > width or y1 > height:
        raise ScenarioError(f"{name} {_numbers_text(value)} reaches outside the arena "
                            f"(it spans x {x0:g}..{x1:g}, y {y0:g}..{y1:g}; the arena is "
                            f"x 0..{width:g}, y 0..{height:g})", key=f"{key}.{name}")


def _numbers_text(values: Iterable[float]) -> str:
    return f"[{', '.join(f'{v:g}' for v in values)}]"


def _list_of_tables(table: Table, name: str) -> list[Table]:
    value = table.raw(name, [])
    if not isinstance(value, list):
        raise ScenarioError(f"expected a list of tables, got {describe(value)}",
                            key=table.key(name))
    _count(value, table.key(name))
    return [Table(v, f"{table.key(name)}[{i}]") for i, v in enumerate(value)]


def _count(entries: Any, key: str) -> None:
    if len(entries) > MAX_ENTRIES:
        raise ScenarioError(f"{len(entries)} entries; the limit is {MAX_ENTRIES}", key=key)


def check_name(name: str, key: str, *, file_name: bool = False) -> str:
    """A scenario name (part of a file name) or a component name (part of entity paths,
    CSV columns and ``--set`` keys) must follow its rule in :mod:`.limits`."""
    pattern, rule = (FILE_NAME, FILE_NAME_RULE) if file_name else (COMPONENT_NAME,
                                                                   COMPONENT_NAME_RULE)
    if not isinstance(name, str) or not pattern.fullmatch(name):
        what = describe(name) if not isinstance(name, str) else show(name)
        raise ScenarioError(f"name {what} is not allowed: use {rule}", key=key)
    return name


def _names_of(table: Table) -> list[str]:
    """The keys of a table of named components (sensors, goals, behaviours, regions)."""
    _count(table.data, table.path)
    for name in table.data:
        check_name(name, table.key(name))
    return list(table.data)


def _parse_arena(t: Table) -> Arena:
    width, height = t.numbers("size", 2, min=ARENA_SIZE[0], max=ARENA_SIZE[1])
    obstacles = []
    for ot in _list_of_tables(t, "obstacles"):
        shape = one_of(ot, SHAPES)
        _inside(shape, ot.path, width, height)
        obstacles.append(shape)
    lamps = []
    for lt in _list_of_tables(t, "lamps"):
        x, y = lt.numbers("at", 2)
        if not (0 <= x <= width and 0 <= y <= height):
            raise ScenarioError(f"lamp at [{x:g}, {y:g}] is outside the arena (x 0..{width:g}, "
                                f"y 0..{height:g})", key=lt.key("at"))
        reach = lt.number("reach", 250.0, min=REACH[0], max=REACH[1])
        lt.finish()
        lamps.append(Lamp(x, y, reach))
    regions_t = t.table("regions", {})
    regions = {}
    for name in _names_of(regions_t):
        shape = _shape(regions_t.raw(name), regions_t.key(name))
        _inside(shape, regions_t.key(name), width, height)
        regions[name] = shape
    t.finish()
    return Arena(width, height, tuple(obstacles), tuple(lamps), regions)


def _parse_robot(t: Table, arena: Arena) -> RobotSpec:
    start = t.table("start")
    x, y = start.numbers("at", 2)
    heading = start.number("heading", 0.0, min=HEADING[0], max=HEADING[1])
    start.finish()
    for coord, value, size in (("x", x, arena.width), ("y", y, arena.height)):
        if not 0 < value < size:
            raise ScenarioError(f"start {coord} = {value} is outside the arena (0..{size})",
                                key=start.key("at"))
    b = t.table("battery", {})
    amount: dict[str, Any] = {"min": 0.0, "max": MAX_BATTERY}
    initial = b.number("initial", 2500.0, min_exclusive=True, **amount)
    maximum = b.number("max", max(initial, 2500.0), min_exclusive=True, **amount)
    if initial > maximum:
        raise ScenarioError(f"initial battery {initial} is above max {maximum}",
                            key=b.key("initial"))
    battery = BatterySpec(
        initial=initial, max=maximum,
        cost_per_step=b.number("cost_per_step", 1.0, **amount),
        recharge_per_step=b.number("recharge_per_step", maximum, **amount),
        region=b.string("region", "recharge_area"),
    )
    b.finish()
    if battery.recharge_per_step > 0 and battery.region not in arena.regions:
        known = ", ".join(arena.regions) or "none defined"
        raise ScenarioError(f"recharge region {show(battery.region)} is not in arena.regions "
                            f"({known})", key=b.key("region"))
    t.finish()
    return RobotSpec(x, y, math.radians(heading), battery)


def _component(t: Table) -> ComponentSpec:
    kind = t.string("kind")
    return ComponentSpec(kind, t.rest(), key=t.path)


def parse_scenario(raw: Mapping[str, Any], path: Path | None = None) -> Scenario:
    """Validate a parsed scenario mapping (see ``docs/scenarios``), within the stated
    limits of :mod:`.limits`."""
    problem = document_problem(raw)
    if problem is not None:
        raise ScenarioError(problem[1], key=problem[0] or None)
    root = Table(raw, "")
    meta = root.table("scenario")
    name = check_name(meta.string("name"), meta.key("name"), file_name=True)
    seed = meta.number("seed", 0, integer=True, min=0, max=2**63 - 1)
    max_steps = meta.number("max_steps", 20000, integer=True, min=1, max=MAX_STEPS)
    dt = meta.number("dt", 0.1, min=DT[0], max=DT[1])
    meta.finish()

    backend = _component(root.table("backend"))
    arena = _parse_arena(root.table("arena"))
    robot = _parse_robot(root.table("robot"), arena)

    sensors_t = root.table("sensors", {})
    sensors = {n: _component(sensors_t.table(n)) for n in _names_of(sensors_t)}
    sensors_t.seen.update(sensors)

    goals_t = root.table("goals", {})
    goals = {}
    for n in _names_of(goals_t):
        gt = goals_t.table(n)
        kind = gt.string("kind")
        protected = gt.boolean("protected", False)
        goals[n] = GoalSpec(kind, protected, gt.rest(), key=gt.path)
    clash = set(sensors) & set(goals)
    if clash:
        raise ScenarioError(f"'{sorted(clash)[0]}' is both a sensor and a goal",
                            key=f"goals.{sorted(clash)[0]}")

    behaviors_t = root.table("behaviors")
    if not behaviors_t.data:
        raise ScenarioError("at least one behaviour is needed", key="behaviors")
    behaviors = {n: _behavior(behaviors_t.table(n), n, sensors, goals)
                 for n in _names_of(behaviors_t)}

    arbiter = _component(root.table("arbiter"))
    root.finish()
    return Scenario(name, seed, max_steps, dt, backend, arena, robot, sensors, goals, behaviors,
                    arbiter, path, dict(raw))


def _behavior(bt: Table, name: str, sensors: Mapping[str, Any],
              goals: Mapping[str, Any]) -> BehaviorSpec:
    spec = BehaviorSpec(
        name=name,
        kind=bt.string("kind"),
        preconditions=bt.names("preconditions"),
        add=bt.names("add"),
        delete=bt.names("delete"),
        priority=bt.number("priority", None, min=-MAX_PRIORITY, max=MAX_PRIORITY),
        gain=bt.number("gain", 1.0, min=0.0, max=MAX_GAIN),
        params=bt.rest(),
        key=bt.path,
    )
    for field, names, allowed in (("preconditions", spec.preconditions, sensors),
                                  ("add", spec.add, {**sensors, **goals}),
                                  ("delete", spec.delete, {**sensors, **goals})):
        for p in names:
            if p not in allowed:
                what = "sensor" if field == "preconditions" else "sensor or goal"
                defined = ", ".join(allowed) or "none"
                raise ScenarioError(f"{show(p)} is not a defined {what} (defined: {defined})",
                                    key=f"{bt.path}.{field}")
    return spec


def check_kinds(scenario: Scenario, registry: Any) -> None:
    """Every kind the scenario names must be usable: registered by exactly one plugin.
    If not, say which kinds exist, which plugins claim it twice, or which failed to load."""
    checks = [("backends", scenario.backend), ("arbiters", scenario.arbiter)]
    checks += [("sensors", s) for s in scenario.sensors.values()]
    checks += [("goals", g) for g in scenario.goals.values()]
    checks += [("behaviors", b) for b in scenario.behaviors.values()]
    for category, spec in checks:
        problem = registry.unavailable(category, spec.kind)
        if problem is not None:
            raise ScenarioError(problem, key=f"{spec.key}.kind")
