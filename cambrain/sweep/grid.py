"""The values a sweep runs over: seeds, and a grid of scenario keys -> values.

A swept value is a :class:`GridValue`: the label rows and tables show, and the override
text the scenario loader reads (as ``cambrain run --set key=text`` would). Python values
become TOML text (:func:`toml_text`); the CLI's ``--set key=v1,v2`` text is read by
:func:`parse_grid`.
"""

from __future__ import annotations

import datetime
import math
import re
import tomllib
from collections.abc import Sequence
from typing import Any

import attrs

from cambrain.core.errors import CambrainError
from cambrain.core.limits import InputRefused, check_text_depth
from cambrain.core.validation import show

#: The most runs one sweep may have (seeds x combinations of values): counted before any
#: run is enumerated, so ``--seeds 0:1000000000000`` is refused at once.
MAX_RUNS = 100_000

_SEED_MESSAGE = ("--set '{item}': sweep sets scenario.seed itself; choose the seeds with "
                 "--seeds A:B")


@attrs.frozen
class GridValue:
    """One value of a swept key: ``label`` for rows and tables, ``text`` for the loader."""

    label: str
    text: str

    @classmethod
    def of(cls, value: Any) -> GridValue:
        """A Python (TOML) value; a string is its own label, anything else its TOML text."""
        if isinstance(value, GridValue):
            return value
        text = toml_text(value)
        return cls(value if isinstance(value, str) else text, text)


Grid = tuple[tuple[str, tuple[GridValue, ...]], ...]


def run_count(seeds: Sequence[int], grid: Grid) -> int:
    """The number of runs, or CambrainError if it is above :data:`MAX_RUNS`."""
    combos = math.prod(len(values) for _, values in grid)
    n = len(seeds) * combos
    if n > MAX_RUNS:
        raise CambrainError(f"sweep: {len(seeds):,} seeds x {combos:,} combinations of --set "
                            f"values = {n:,} runs; at most {MAX_RUNS:,} runs are allowed")
    return n


def parse_seeds(text: str) -> range:
    """``A:B`` -> ``range(A, B)``."""
    try:
        a, b = (int(x) for x in text.split(":"))
    except ValueError:
        raise CambrainError(f"--seeds must look like A:B (e.g. 0:20), got '{text}'") from None
    if not 0 <= a < b:
        raise CambrainError(f"--seeds {text}: need 0 <= A < B")
    return range(a, b)


def parse_grid(items: list[str]) -> list[tuple[str, list[tuple[str, str]]]]:
    """``key=v1,v2`` -> ``(key, [(label, override text), ...])`` for each --set.

    The right-hand side is read as the elements of a TOML array; if it is not valid TOML it
    is split on commas. The override text goes to the usual ``key=value`` override parsing;
    the label is what the results and the table show.
    """
    grid: list[tuple[str, list[tuple[str, str]]]] = []
    for item in items:
        if "=" not in item:
            raise CambrainError(f"--set '{item}' must look like key.path=v1,v2")
        key, text = item.split("=", 1)
        key = key.strip()
        if key in (k for k, _ in grid):
            raise CambrainError(f"--set {key}=... is given twice; list all its values in one "
                                f"--set")
        if key == "scenario.seed":
            raise CambrainError(_SEED_MESSAGE.format(item=item))
        try:
            check_text_depth(f"v = [{text}]", offset=len(key.split(".")) - 1)
        except InputRefused as exc:
            raise CambrainError(f"--set {show(key)}: the value {exc}") from None
        try:
            parsed = tomllib.loads(f"v = [{text}]")["v"]
        except tomllib.TOMLDecodeError:
            values = [(v.strip(), v.strip()) for v in text.split(",")]
        else:
            if key == "scenario" and any(isinstance(v, dict) and "seed" in v for v in parsed):
                raise CambrainError(_SEED_MESSAGE.format(item=item))
            values = [(v if isinstance(v, str) else toml_text(v), toml_text(v)) for v in parsed]
        if not values:
            raise CambrainError(f"--set '{item}' has no values")
        grid.append((key, values))
    return grid


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def toml_text(value: Any) -> str:
    """A value parsed from TOML, written back as TOML (inline form)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return repr(value) if math.isfinite(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, datetime.date | datetime.time):
        return value.isoformat()
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_text(v) for v in value) + "]"
    if isinstance(value, dict):
        items = (f"{k if _BARE_KEY.fullmatch(k) else _toml_string(k)} = {toml_text(v)}"
                 for k, v in value.items())
        return "{" + ", ".join(items) + "}"
    raise TypeError(f"not a TOML value: {value!r}")


def _toml_string(s: str) -> str:
    out = []
    for ch in s:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'
