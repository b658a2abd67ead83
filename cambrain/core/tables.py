"""A small typed reader over TOML tables that knows the key path of every value.

cattrs was tried for this, but its messages lose the failing field inside validators and
it silently truncates floats to ints; a scenario user needs ``arena.lamps[0].reach: ...``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

from .errors import ScenarioError
from .limits import MAX_PARAMETER, join_key, key_part

_MISSING = object()


_SHOWN = 60  # characters of a value shown in a message


def show(value: Any) -> str:
    """A value as a message shows it: its repr, shortened if long."""
    text = repr(value)
    return text if len(text) <= _SHOWN else f"{text[:_SHOWN - 4]} ...{text[-1]}"


def describe(value: Any) -> str:
    """``string 'fast'``, ``list [300, 400, 50]``: the type in words and the value."""
    for t, name in ((bool, "boolean"), (int, "integer"), (float, "number"), (str, "string"),
                    (list, "list"), (Mapping, "table")):
        if isinstance(value, t):
            return f"{name} {show(dict(value) if t is Mapping else value)}"
    return type(value).__name__


class Table:
    """Read keys of one table; ``finish()`` rejects keys nobody asked for."""

    def __init__(self, data: Any, path: str) -> None:
        if not isinstance(data, Mapping):
            raise ScenarioError(f"expected a table, got {describe(data)}", key=path or None)
        self.data = dict(data)
        self.path = path
        self.seen: set[str] = set()

    def key(self, name: str) -> str:
        return join_key(self.path, name)

    def has(self, name: str) -> bool:
        return name in self.data

    def raw(self, name: str, default: Any = _MISSING) -> Any:
        self.seen.add(name)
        if name not in self.data:
            if default is _MISSING:
                raise ScenarioError("required key is missing", key=self.key(name))
            return default
        return self.data[name]

    def number(self, name: str, default: Any = _MISSING, *, integer: bool = False,
               min: float | None = None, max: float | None = None,
               min_exclusive: bool = False) -> Any:
        value = self.raw(name, default)
        if value is default and default is not _MISSING:
            return value
        return check_number(value, self.key(name), integer=integer, min=min, max=max,
                            min_exclusive=min_exclusive)

    def string(self, name: str, default: Any = _MISSING, choices: tuple[str, ...] = ()) -> Any:
        value = self.raw(name, default)
        if value is default and default is not _MISSING:
            return value
        if not isinstance(value, str):
            raise ScenarioError(f"expected a string, got {describe(value)}", key=self.key(name))
        if choices and value not in choices:
            raise ScenarioError(f"'{value}' is not one of: {', '.join(choices)}",
                                key=self.key(name))
        return value

    def boolean(self, name: str, default: Any = _MISSING) -> Any:
        value = self.raw(name, default)
        if not isinstance(value, bool):
            raise ScenarioError(f"expected true or false, got {describe(value)}",
                                key=self.key(name))
        return value

    def names(self, name: str) -> tuple[str, ...]:
        value = self.raw(name, [])
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise ScenarioError(f"expected a list of names, got {describe(value)}",
                                key=self.key(name))
        if len(set(value)) != len(value):
            raise ScenarioError(f"names are repeated in {value}", key=self.key(name))
        return tuple(value)

    def numbers(self, name: str, length: int, default: Any = _MISSING, **limits: Any) -> Any:
        value = self.raw(name, default)
        if value is default and default is not _MISSING:
            return value
        return check_numbers(value, self.key(name), length, **limits)

    def table(self, name: str, default: Any = _MISSING) -> Table:
        value = self.raw(name, default)
        return Table(value, self.key(name))

    def rest(self) -> dict[str, Any]:
        """All keys not read so far (component parameters), checked to be plain data."""
        out = {k: v for k, v in self.data.items() if k not in self.seen}
        for k, v in out.items():
            check_plain(v, self.key(k))
        self.seen.update(out)
        return out

    def finish(self, allowed_hint: str = "") -> None:
        extra = [k for k in self.data if k not in self.seen]
        if extra:
            allowed = ", ".join(sorted(self.seen))
            hint = allowed_hint or (f"allowed keys: {allowed}" if allowed else "no keys allowed")
            raise ScenarioError(f"unknown key '{key_part(extra[0])}' ({hint})",
                                key=self.key(extra[0]))


def check_number(value: Any, key: str, *, integer: bool = False, min: float | None = None,
                 max: float | None = None, min_exclusive: bool = False) -> Any:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        want = "an integer" if integer else "a number"
        raise ScenarioError(f"expected {want}, got {describe(value)}", key=key)
    if integer and not isinstance(value, int):
        raise ScenarioError(f"expected an integer, got {describe(value)}", key=key)
    if isinstance(value, float) and not math.isfinite(value):
        raise ScenarioError(f"{value} is not allowed: expected a finite number", key=key)
    rng = _range_text(min, max, min_exclusive)
    if min is not None and (value < min or (min_exclusive and value == min)):
        raise ScenarioError(f"{value} is out of range: expected {rng}", key=key)
    if max is not None and value > max:
        raise ScenarioError(f"{value} is out of range: expected {rng}", key=key)
    return int(value) if integer else float(value)


def check_numbers(value: Any, key: str, length: int, **limits: Any) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != length:
        raise ScenarioError(f"expected a list of {length} numbers, got {describe(value)}", key=key)
    return tuple(check_number(v, f"{key}[{i}]", **limits) for i, v in enumerate(value))


def check_plain(value: Any, key: str) -> None:
    """A component parameter: finite floats within +-MAX_PARAMETER, lists, tables."""
    if isinstance(value, float) and not math.isfinite(value):
        raise ScenarioError(f"{value} is not allowed: expected a finite number", key=key)
    if isinstance(value, float) and abs(value) > MAX_PARAMETER:
        raise ScenarioError(f"{value} is out of range: a parameter's number must lie within "
                            f"+-{MAX_PARAMETER:g}", key=key)
    if isinstance(value, list):
        for i, v in enumerate(value):
            check_plain(v, f"{key}[{i}]")
    elif isinstance(value, dict):
        for k, v in value.items():
            check_plain(v, join_key(key, k))


def _num(value: float) -> str:
    """A bound as a message shows it: integers exactly, floats short (1e+09, 0.001)."""
    return str(value) if isinstance(value, int) else f"{value:g}"


def _range_text(lo: float | None, hi: float | None, lo_exclusive: bool) -> str:
    if lo is not None and hi is not None:
        return f"{_num(lo)} {'<' if lo_exclusive else '<='} value <= {_num(hi)}"
    if lo is not None:
        return f"value {'>' if lo_exclusive else '>='} {_num(lo)}"
    if hi is not None:
        return f"value <= {_num(hi)}"
    return "a number"


def one_of(table: Table, shapes: Mapping[str, Callable[[Any, str], Any]]) -> Any:
    """A table holding exactly one of several keys (``{ box = [...] }`` or ``{ circle = ... }``)."""
    present = [k for k in shapes if table.has(k)]
    if len(present) != 1:
        raise ScenarioError(f"expected exactly one of: {', '.join(shapes)}", key=table.path)
    name = present[0]
    out = shapes[name](table.raw(name), table.key(name))
    table.finish(f"allowed: one of {', '.join(shapes)}")
    return out
