"""What a CoDi module file may hold and what a module may cost, stated once.

A module's cost is known from its file before anything is grown: growth costs about
``cells x growth steps`` cell updates once, when the behaviour is built (``cambrain check``
builds it); signalling costs ``cells x io.steps_per_action`` cell updates every control
step. Each is bounded here so that a module that passes ``check`` builds in about a second
and steps in about 0.1 s at worst (measured: a growth step of 16,384 cells about 0.6 ms, a
signalling step about 50 ns per cell):

* the file: at most :data:`MAX_FILE_BYTES`, JSON nested at most :data:`MAX_DEPTH` deep;
* the CA-space: 2-D or 3-D, at most :data:`MAX_CELLS` cells (128 x 128, 25 x 25 x 25;
  the shipped modules are 12 x 12);
* growth: at most :func:`growth_cap` steps, i.e. ``cells x steps <= MAX_GROWTH_WORK``. A
  space of up to 4,096 cells (64 x 64, 16 x 16 x 16) is never cut short, because growth
  that changes a cell every step reaches its fixed point within ``cells`` steps; a larger
  module still growing at the cap (a serpentine axon, say) is refused, not run half-grown;
* signalling: ``1 <= io.steps_per_action <= MAX_STEPS_PER_ACTION`` and
  ``cells x io.steps_per_action <= MAX_SIGNAL_WORK``.

:class:`Fields` reads one JSON object strictly (one type per key, ranges, unknown keys
refused) and raises :class:`FieldProblem` with the key path, for :mod:`.module_file`.
"""

from __future__ import annotations

import difflib
import json
import math
from collections.abc import Iterable, Mapping
from typing import Any

#: bytes: a module file larger is refused before it is parsed
MAX_FILE_BYTES = 1 << 20
#: levels of JSON arrays and objects (a module file needs 4: ``io.inputs[i][axis]``)
MAX_DEPTH = 32
#: cells of a CA-space (128 x 128 in 2-D, 25 x 25 x 25 in 3-D)
MAX_CELLS = 16_384
#: cells x growth steps (one growth step of MAX_CELLS cells takes about 0.6 ms)
MAX_GROWTH_WORK = 1 << 24
#: signalling steps per control step (the window over which output spikes are counted)
MAX_STEPS_PER_ACTION = 1024
#: cells x signalling steps per control step (about 0.1 s per control step at 50 ns a cell)
MAX_SIGNAL_WORK = 1 << 21
#: all the CoDi modules of one scenario together: signalling work per control step (twice
#: the largest module; about 0.3 s a step at worst on this project's machines) and growth
#: work at build (four of the largest growths)
SCENARIO_SIGNAL_WORK = 2 * MAX_SIGNAL_WORK
SCENARIO_GROWTH_WORK = 4 * MAX_GROWTH_WORK
#: input cells of a module file: one per value of the reading it takes; the module file
#: format fixes the Khepera's ring of 8 for now (a bound module is also checked against the
#: backend's declared reading, so another robot's reading size is refused by name)
N_SENSORS = 8


def growth_cap(n_cells: int) -> int:
    """Growth steps a module of ``n_cells`` may take: all it can need up to 4,096 cells,
    ``MAX_GROWTH_WORK // n_cells`` beyond."""
    return max(1, min(n_cells, MAX_GROWTH_WORK // max(n_cells, 1)))


def space_problem(space: tuple[int, ...]) -> str | None:
    """Why a space (2-D or 3-D, sides >= 1 already checked) costs too much, or None."""
    cells = math.prod(space)
    if cells > MAX_CELLS:
        return (f"{' x '.join(map(str, space))} is {cells:,} cells; the limit is "
                f"{MAX_CELLS:,} (e.g. 128 x 128, or 25 x 25 x 25)")
    return None


def signal_problem(space: tuple[int, ...], steps_per_action: int) -> str | None:
    """Why signalling this space for ``steps_per_action`` steps per control step costs too
    much, or None."""
    cells = math.prod(space)
    if cells * steps_per_action > MAX_SIGNAL_WORK:
        return (f"{steps_per_action} signalling steps x {cells:,} cells = "
                f"{cells * steps_per_action:,} cell updates per control step; the limit is "
                f"{MAX_SIGNAL_WORK:,} (at most {MAX_SIGNAL_WORK // cells} steps for this space)")
    return None


class FieldProblem(ValueError):
    """One key of a JSON document is wrong; ``key`` is its path (``io.inputs[2]``)."""

    def __init__(self, key: str | None, message: str) -> None:
        self.key = key
        self.message = message
        super().__init__(f"key '{key}': {message}" if key else message)


_NAMES = ((bool, "boolean"), (int, "integer"), (float, "number"), (str, "string"),
          (list, "list"), (dict, "object"))


def describe(value: Any) -> str:
    """``string 'false'``, ``number 2.9``: a JSON value's type in words and the value,
    shortened (a value may be a megabyte of base64)."""
    if value is None:
        return "null"
    name = next((n for t, n in _NAMES if isinstance(value, t)), type(value).__name__)
    text = json.dumps(value, default=repr)
    return f"{name} {text if len(text) <= 40 else text[:34] + ' ...' + text[-1]}"


def join(path: str, name: str | int) -> str:
    if isinstance(name, int):
        return f"{path}[{name}]"
    return f"{path}.{name}" if path else name


_MISSING = object()


class Fields:
    """The keys of one JSON object, each read once with one type; :meth:`finish` refuses
    keys nobody read. Every problem is a :class:`FieldProblem` naming the key path, the
    value and what is allowed."""

    def __init__(self, data: Any, path: str = "") -> None:
        if not isinstance(data, dict):
            raise FieldProblem(path or None, f"{describe(data)} is not a JSON object "
                                             "({...})")
        self.data: Mapping[str, Any] = data
        self.path = path

    def key(self, name: str) -> str:
        return join(self.path, name)

    def check_keys(self, allowed: Iterable[str]) -> None:
        """Refuse a key outside ``allowed``, suggesting the nearest allowed one."""
        allowed = sorted(allowed)
        for name in self.data:
            if name not in allowed:
                near = difflib.get_close_matches(name, allowed, n=1)
                hint = f" (did you mean '{near[0]}'?)" if near else ""
                shown = json.dumps(name)
                shown = shown if len(shown) <= 40 else shown[:34] + ' ..."'
                raise FieldProblem(join(self.path, shown.strip('"')),
                                   f"unknown key{hint}; allowed: {', '.join(allowed)}")

    def raw(self, name: str, default: Any = _MISSING, wanted: str = "") -> Any:
        if name in self.data:
            return self.data[name]
        if default is _MISSING:
            raise FieldProblem(self.key(name), f"missing; expected {wanted}")
        return default

    def boolean(self, name: str, default: Any = _MISSING) -> bool:
        value = self.raw(name, default, "true or false")
        if not isinstance(value, bool):
            raise FieldProblem(self.key(name), f"{describe(value)} is not a boolean; "
                                               "allowed: true or false")
        return value

    def integer(self, name: str, lo: int, hi: int, default: Any = _MISSING) -> int:
        return check_integer(self.raw(name, default, f"an integer in {lo}..{hi}"),
                             self.key(name), lo, hi)

    def number(self, name: str, lo: float, hi: float, default: Any = _MISSING, *,
               lo_open: bool = False) -> float:
        """An integer or a finite float in ``[lo, hi]`` (``(lo, hi]`` with ``lo_open``)."""
        allowed = f"a number in {'(' if lo_open else '['}{lo}, {hi}]"
        value = self.raw(name, default, allowed)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise FieldProblem(self.key(name), f"{describe(value)} is not a number; "
                                               f"allowed: {allowed}")
        inside = (lo < value if lo_open else lo <= value) and value <= hi
        if not inside:  # also NaN
            raise FieldProblem(self.key(name), f"{describe(value)} is out of range; "
                                               f"allowed: {allowed}")
        return float(value)

    def choice(self, name: str, options: tuple[str, ...], default: Any = _MISSING) -> str:
        allowed = " or ".join(f'"{o}"' for o in options)
        value = self.raw(name, default, allowed)
        if not isinstance(value, str) or value not in options:
            raise FieldProblem(self.key(name), f"{describe(value)} is not allowed; "
                                               f"allowed: {allowed}")
        return value

    def string(self, name: str, default: Any = _MISSING) -> str:
        value = self.raw(name, default, "a string")
        if not isinstance(value, str):
            raise FieldProblem(self.key(name), f"{describe(value)} is not a string")
        return value

    def items(self, name: str, lengths: tuple[int, ...], what: str) -> list[Any]:
        """A list of one of ``lengths`` items (``what`` describes one)."""
        counts = " or ".join(map(str, lengths))
        value = self.raw(name, _MISSING, f"a list of {counts} {what}")
        return check_list(value, self.key(name), lengths, what)

    def child(self, name: str, default: Any = _MISSING) -> Fields:
        return Fields(self.raw(name, default, "a JSON object ({...})"), self.key(name))


def check_integer(value: Any, key: str, lo: int, hi: int) -> int:
    """An ``int`` in ``lo..hi``: a float (even 2.0), a boolean or a string is refused."""
    allowed = f"an integer in {lo}..{hi}"
    if isinstance(value, bool) or not isinstance(value, int):
        raise FieldProblem(key, f"{describe(value)} is not an integer; allowed: {allowed}")
    if not lo <= value <= hi:
        raise FieldProblem(key, f"{describe(value)} is out of range; allowed: {allowed}")
    return value


def check_list(value: Any, key: str, lengths: tuple[int, ...], what: str) -> list[Any]:
    counts = " or ".join(map(str, lengths))
    if not isinstance(value, list):
        raise FieldProblem(key, f"{describe(value)} is not a list; allowed: a list of "
                                f"{counts} {what}")
    if len(value) not in lengths:
        items = "1 item" if len(value) == 1 else f"{len(value)} items"
        raise FieldProblem(key, f"a list of {items}; allowed: {counts} {what}")
    return value
