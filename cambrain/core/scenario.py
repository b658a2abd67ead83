"""Scenario files (``arenas/*.toml``): parse, override, validate. A scenario is data only."""

from __future__ import annotations

import copy
import math
import sys
import tomllib
from collections.abc import Callable, Container, Iterable, Mapping
from pathlib import Path
from typing import Annotated, Any

import attrs
from pydantic import TypeAdapter, ValidationError

from .arena import Arena, BatterySpec, Box, Circle, Lamp, RobotSpec
from .errors import ScenarioError, raise_all
from .limits import (
    MAX_DEPTH,
    MAX_FILE_BYTES,
    MAX_PARAMETER,
    MAX_STEPS,
    MIN_SHAPE,
    InputRefused,
    check_text_depth,
    decode_text,
    document_problem,
    join_key,
    read_bounded,
    walk,
)
from .scenario_model import (
    CATEGORIES,
    RESERVED_BEHAVIOR_KEYS,
    RESERVED_GOAL_KEYS,
    ArenaTable,
    BehaviorTable,
    Component,
    RobotTable,
    ScenarioFile,
    Shape,
)
from .validation import describe, problems, show, unknown_key

MAX_STEPS_LIMIT = MAX_STEPS  # the name run.py imports
__all__ = ["CATEGORIES", "RESERVED_BEHAVIOR_KEYS", "RESERVED_GOAL_KEYS", "BehaviorSpec",
           "ComponentSpec", "GoalSpec", "Scenario", "apply_overrides", "check_kinds",
           "check_parameters", "load_scenario", "parse_override", "parse_scenario",
           "read_toml"]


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
        scenario, errors = _parse(raw, path=path)
        if registry is not None:
            errors += _component_problems(raw, registry)
        raise_all(_one_per_key(errors))
    except ScenarioError as exc:
        raise exc.located(file=str(path)) from None
    assert scenario is not None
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


def _registry_accepts(registry: Any) -> Callable[[str, Any], Container[str] | None]:
    """``accepts`` for :func:`apply_overrides` from a plugin registry (the default one if
    None): the parameters a kind's factory takes, everything for ``**kwargs``."""
    from .params import accepted
    from .registry import default_registry

    def accepts(table: str, kind: Any) -> Container[str] | None:
        reg = registry if registry is not None else default_registry()
        category = CATEGORIES.get(table.split(".")[0])
        if category is None or not isinstance(kind, str) or kind not in reg.known(category):
            return None
        return accepted(reg.schema(category, kind))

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


def parse_scenario(raw: Mapping[str, Any], path: Path | None = None) -> Scenario:
    """Validate a parsed scenario mapping against the scenario format
    (:mod:`.scenario_model`, ``docs/scenarios``) and the relations between its keys.
    Raises a ScenarioError; a :class:`ScenarioErrors` if the file has several problems."""
    scenario, errors = _parse(raw, path)
    raise_all(errors)
    assert scenario is not None
    return scenario


def _parse(raw: Mapping[str, Any], path: Path | None = None
           ) -> tuple[Scenario | None, list[ScenarioError]]:
    """The scenario (None if any table is bad) and every problem found, in the file's order:
    each top-level table is validated on its own, so one bad table hides no other."""
    problem = document_problem(raw)
    if problem is not None:
        return None, [ScenarioError(problem[1], key=problem[0] or None)]
    if not isinstance(raw, Mapping):
        return None, [ScenarioError(f"expected a table, got {describe(raw)}")]
    errors: list[ScenarioError] = []
    tables: dict[str, Any] = {}
    for name, field in ScenarioFile.model_fields.items():
        if name not in raw:
            if field.is_required():
                errors.append(ScenarioError("required key is missing", key=name))
            else:
                tables[name] = field.get_default()
            continue
        try:
            tables[name] = _adapter(name).validate_python(raw[name])
        except ValidationError as exc:
            found = problems(exc, _annotation(name), name)
            if name == "behaviors" and raw[name] == {}:
                found = [ScenarioError("at least one behaviour is needed", key=name)]
            errors += found
    extra = [k for k in raw if k not in ScenarioFile.model_fields]
    checks = _Checks(tables, errors)
    checks.run()
    for k in extra:
        errors.append(ScenarioError(unknown_key(k, list(ScenarioFile.model_fields)),
                                    key=join_key("", k)))
    if errors:
        return None, errors
    return checks.scenario(raw, path), []


_ADAPTERS: dict[str, TypeAdapter[Any]] = {}


def _adapter(name: str) -> TypeAdapter[Any]:
    if name not in _ADAPTERS:
        _ADAPTERS[name] = TypeAdapter(_annotation(name))
    return _ADAPTERS[name]


def _annotation(name: str) -> Any:
    """A top-level key's type, with its field's constraints (``max_length``...)."""
    field = ScenarioFile.model_fields[name]
    return Annotated[(field.annotation, *field.metadata)] if field.metadata else \
        field.annotation


class _Checks:
    """What relates the keys of a scenario: shapes inside the room, references to defined
    names, the battery's amounts. Each check runs when the tables it reads are valid."""

    def __init__(self, tables: dict[str, Any], errors: list[ScenarioError]) -> None:
        self.t, self.errors = tables, errors
        self.arena: Arena | None = None
        self.robot: RobotSpec | None = None

    def error(self, message: str, key: str) -> None:
        self.errors.append(ScenarioError(message, key=key))

    def run(self) -> None:
        t = self.t
        for name in ("backend", "arbiter"):
            if name in t:
                self.plain(t[name], name)
        for table in ("sensors", "goals", "behaviors"):
            for n, c in (t.get(table) or {}).items():
                self.plain(c, f"{table}.{n}")
        if "arena" in t:
            self.arena = self.room(t["arena"])
        if "robot" in t and self.arena is not None:
            self.robot = self.body(t["robot"], self.arena)
        sensors, goals = t.get("sensors"), t.get("goals")
        if sensors is not None and goals is not None:
            clash = sorted(set(sensors) & set(goals))
            if clash:
                self.error(f"'{clash[0]}' is both a sensor and a goal", f"goals.{clash[0]}")
        for n, b in (t.get("behaviors") or {}).items():
            if sensors is not None and goals is not None:
                self.lists(b, f"behaviors.{n}", sensors, goals)

    def plain(self, table: Component, key: str) -> None:
        """A component parameter: any float within +-MAX_PARAMETER (the kind may bound it
        further; its schema is checked once the registry is known)."""
        for k, v in (table.model_extra or {}).items():
            for where, item, _ in walk(v, join_key(key, k)):
                if isinstance(item, float) and abs(item) > MAX_PARAMETER:
                    self.error(f"{item!r} is out of range: a parameter's number must lie "
                               f"within +-{MAX_PARAMETER:g}", where)

    def shape(self, table: Shape, key: str) -> Shape | None:
        given = [n for n in ("box", "circle") if getattr(table, n) is not None]
        if len(given) != 1:
            self.error("expected exactly one of: box, circle", key)
            return None
        if table.box is not None:
            x, y, w, h = table.box
            if w < MIN_SHAPE or h < MIN_SHAPE:
                self.error(f"box width and height must be >= {MIN_SHAPE:g} mm, got "
                           f"{_numbers_text(table.box)}", f"{key}.box")
                return None
            return Box(x, y, w, h)
        x, y, r = table.circle
        if r < MIN_SHAPE:
            self.error(f"circle radius must be >= {MIN_SHAPE:g} mm, got {r:g}", f"{key}.circle")
            return None
        return Circle(x, y, r)

    def inside(self, shape: Box | Circle, key: str, width: float, height: float) -> bool:
        """A shape must lie inside the room (touching a wall is allowed)."""
        if isinstance(shape, Box):
            name, value = "box", [shape.x, shape.y, shape.width, shape.height]
            x0, y0, x1, y1 = shape.x, shape.y, shape.x + shape.width, shape.y + shape.height
        else:
            name, value = "circle", [shape.x, shape.y, shape.radius]
            x0, y0 = shape.x - shape.radius, shape.y - shape.radius
            x1, y1 = shape.x + shape.radius, shape.y + shape.radius
        if x0 < 0 or y0 < 0 or x1 > width or y1 > height:
            self.error(f"{name} {_numbers_text(value)} reaches outside the arena (it spans "
                       f"x {x0:g}..{x1:g}, y {y0:g}..{y1:g}; the arena is x 0..{width:g}, "
                       f"y 0..{height:g})", f"{key}.{name}")
            return False
        return True

    def room(self, t: ArenaTable) -> Arena | None:
        width, height = t.size
        ok = True
        obstacles = []
        for i, table in enumerate(t.obstacles):
            shape = self.shape(table, f"arena.obstacles[{i}]")
            ok = ok and shape is not None and self.inside(shape, f"arena.obstacles[{i}]",
                                                          width, height)
            obstacles.append(shape)
        lamps = []
        for i, lamp in enumerate(t.lamps):
            x, y = lamp.at
            if not (0 <= x <= width and 0 <= y <= height):
                self.error(f"lamp at [{x:g}, {y:g}] is outside the arena (x 0..{width:g}, "
                           f"y 0..{height:g})", f"arena.lamps[{i}].at")
                ok = False
            lamps.append(Lamp(x, y, lamp.reach))
        regions = {}
        for name, table in t.regions.items():
            key = join_key("arena.regions", name)
            shape = self.shape(table, key)
            ok = ok and shape is not None and self.inside(shape, key, width, height)
            regions[name] = shape
        return Arena(width, height, tuple(obstacles), tuple(lamps), regions) if ok else None

    def body(self, t: RobotTable, arena: Arena) -> RobotSpec | None:
        x, y = t.start.at
        ok = True
        for coord, value, size in (("x", x, arena.width), ("y", y, arena.height)):
            if not 0 < value < size:
                self.error(f"start {coord} = {value:g} is outside the arena (0..{size:g})",
                           "robot.start.at")
                ok = False
                break
        b = t.battery
        maximum = b.max if b.max is not None else max(b.initial, 2500.0)
        if b.initial > maximum:
            self.error(f"initial battery {b.initial:g} is above max {maximum:g}",
                       "robot.battery.initial")
            ok = False
        recharge = maximum if b.recharge_per_step is None else b.recharge_per_step
        if recharge > 0 and b.region not in arena.regions:
            known = ", ".join(arena.regions) or "none defined"
            self.error(f"recharge region {show(b.region)} is not in arena.regions ({known})",
                       "robot.battery.region")
            ok = False
        if not ok:
            return None
        battery = BatterySpec(initial=b.initial, max=maximum, cost_per_step=b.cost_per_step,
                              recharge_per_step=recharge, region=b.region)
        return RobotSpec(x, y, math.radians(t.start.heading), battery)

    def lists(self, b: BehaviorTable, key: str, sensors: Mapping[str, Any],
              goals: Mapping[str, Any]) -> None:
        for field, allowed in (("preconditions", sensors), ("add", {**sensors, **goals}),
                               ("delete", {**sensors, **goals})):
            names = getattr(b, field)
            if len(set(names)) != len(names):
                self.error(f"names are repeated in {names}", f"{key}.{field}")
                continue
            for p in names:
                if p not in allowed:
                    what = "sensor" if field == "preconditions" else "sensor or goal"
                    defined = ", ".join(allowed) or "none"
                    self.error(f"{show(p)} is not a defined {what} (defined: {defined})",
                               f"{key}.{field}")
                    break

    def scenario(self, raw: Mapping[str, Any], path: Path | None) -> Scenario:
        t = self.t
        meta = t["scenario"]
        sensors = {n: _spec(c, f"sensors.{n}") for n, c in t["sensors"].items()}
        goals = {n: GoalSpec(g.kind, g.protected, dict(g.model_extra or {}), key=f"goals.{n}")
                 for n, g in t["goals"].items()}
        behaviors = {n: BehaviorSpec(
            name=n, kind=b.kind, preconditions=tuple(b.preconditions), add=tuple(b.add),
            delete=tuple(b.delete), priority=b.priority, gain=b.gain,
            params=dict(b.model_extra or {}), key=f"behaviors.{n}")
            for n, b in t["behaviors"].items()}
        assert self.arena is not None and self.robot is not None
        return Scenario(meta.name, meta.seed, meta.max_steps, meta.dt,
                        _spec(t["backend"], "backend"), self.arena, self.robot, sensors,
                        goals, behaviors, _spec(t["arbiter"], "arbiter"), path, dict(raw))


def _spec(table: Component, key: str) -> ComponentSpec:
    return ComponentSpec(table.kind, dict(table.model_extra or {}), key=key)


def _numbers_text(values: Iterable[float]) -> str:
    return f"[{', '.join(f'{v:g}' for v in values)}]"


def _one_per_key(errors: list[ScenarioError]) -> list[ScenarioError]:
    """The first problem found at each key (the format's and a kind's schema may both
    refuse one value)."""
    seen: set[str | None] = set()
    out = []
    for e in errors:
        if e.key is None or e.key not in seen:
            out.append(e)
            seen.add(e.key)
    return out


def _components(raw: Mapping[str, Any]) -> list[tuple[str, str, Mapping[str, Any]]]:
    """(category, key, table) of every component table of a document that has one."""
    out = []
    for name, category in CATEGORIES.items():
        value = raw.get(name)
        if not isinstance(value, Mapping):
            continue
        if name in ("backend", "arbiter"):
            out.append((category, name, value))
        else:
            out += [(category, join_key(name, n), t) for n, t in value.items()
                    if isinstance(t, Mapping)]
    order = ["backends", "sensors", "goals", "behaviors", "arbiters"]  # as the file's tables
    return sorted(out, key=lambda c: order.index(c[0]))


def _component_problems(raw: Mapping[str, Any], registry: Any) -> list[ScenarioError]:
    """Every component's kind must be usable, and its parameters valid for that kind's
    schema; one error per problem, for every component whose ``kind`` is a string."""
    from .params import check
    from .registry import BACKEND_INPUTS

    errors: list[ScenarioError] = []
    for category, key, table in _components(raw):
        kind = table.get("kind")
        if not isinstance(kind, str):
            continue  # the format's own check said so
        problem = registry.unavailable(category, kind)
        if problem is not None:
            errors.append(ScenarioError(problem, key=f"{key}.kind"))
            continue
        reserved = non_parameter_keys(key)
        params = {k: v for k, v in table.items() if k not in reserved}
        if category == "backends":
            for name in [n for n in BACKEND_INPUTS if n in params]:
                errors.append(ScenarioError(f"the backend gets its {name} from "
                                            f"'{BACKEND_INPUTS[name]}'; set it there",
                                            key=f"{key}.{name}"))
                del params[name]
        errors += check(registry.schema(category, kind), params, key, reserved[1:])[1]
    return errors


def check_parameters(scenario: Scenario, registry: Any) -> None:
    """Every kind of a parsed scenario usable and its parameters valid (all problems at
    once, a :class:`ScenarioErrors` for several)."""
    raise_all(_component_problems(scenario.raw, registry))


def check_kinds(scenario: Scenario, registry: Any) -> None:
    """Every kind the scenario names must be usable: registered by exactly one plugin.
    If not, say which kinds exist, which plugins claim it twice, or which failed to load."""
    checks = [("backends", scenario.backend), ("arbiters", scenario.arbiter)]
    checks += [("sensors", s) for s in scenario.sensors.values()]
    checks += [("goals", g) for g in scenario.goals.values()]
    checks += [("behaviors", b) for b in scenario.behaviors.values()]
    errors = [ScenarioError(problem, key=f"{spec.key}.kind") for category, spec in checks
              if (problem := registry.unavailable(category, spec.kind)) is not None]
    raise_all(errors)
