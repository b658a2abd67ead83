"""Fuzz: broken scenario files get a clean answer from ``cambrain check``, and what passes
``check`` runs.

Hypothesis writes real files (random bytes; ``arenas/simple.toml`` mutated as data, with
keys deleted, values of other types, huge, NaN, negative and deeply nested values, unknown
keys and kinds; the file's text cut, spliced with bytes or nested 5,000 deep) and calls the
real CLI in-process. The bar: exit 0, or exit 2 with one to three lines starting
``error:`` and no traceback; and a file that passes ``check`` runs 5 steps with exit 0 and
prints JSON without NaN or Infinity; numpy's RuntimeWarnings (overflow, NaN) are errors.
"""

from __future__ import annotations

import copy
import json
import math
import tempfile
import tomllib
import warnings
from dataclasses import dataclass
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cambrain.cli import main
from tests.conftest import ARENAS

SIMPLE = ARENAS / "simple.toml"
BASE_TEXT = SIMPLE.read_text()
BASE = tomllib.loads(BASE_TEXT)
FUZZ = settings(max_examples=60, deadline=None, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])


@dataclass(frozen=True)
class Deep:
    """A value nested ``depth`` arrays deep, written as text (a list object that deep
    would exhaust the test's own stack when printed)."""

    depth: int
    inner: object = 1


def toml_value(value: object) -> str:
    """A value as inline TOML (tables inline, strings JSON-escaped, which TOML reads)."""
    if isinstance(value, Deep):
        return "[" * value.depth + toml_value(value.inner) + "]" * value.depth
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)  # repr gives inf, -inf, 1e+308
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {toml_value(v)}"
                               for k, v in value.items()) + "}"
    raise TypeError(type(value))


def to_toml(raw: dict) -> str:
    return "".join(f"{json.dumps(str(k))} = {toml_value(v)}\n" for k, v in raw.items())


text = st.text(st.characters(blacklist_categories=("Cs",)), max_size=8)  # TOML: no surrogates
scalars = st.one_of(
    st.integers(-10**6, 10**6), st.integers(-2**70, 2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e308, -1e308, 1e-300, 2.9, 1e9 + 1, 2**63 - 1, math.nan]),
    st.booleans(), text,
    st.sampled_from(["khepera", "priority", "blend", "masm", "ir", "light", "max", "codi",
                     "go_straight", "recharge_area", "../..", "", "a/b", "\x00"]))
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(text, inner, max_size=3)),
    max_leaves=8)


def paths(node: object, prefix: tuple = ()) -> list[tuple]:
    out = []
    if isinstance(node, dict):
        items = node.items()
    elif isinstance(node, list):
        items = enumerate(node)
    else:
        return out
    for k, v in items:
        out.append((*prefix, k))
        out += paths(v, (*prefix, k))
    return out


def _at(node: object, path: tuple) -> object:
    for part in path:
        node = node[part]
    return node


ALL_PATHS = paths(BASE)
KEYS = sorted({p[-1] for p in ALL_PATHS if isinstance(p[-1], str)})


@st.composite
def mutated(draw: st.DrawFn) -> dict:
    """simple.toml's document with 1-4 keys deleted, replaced or added."""
    raw = copy.deepcopy(BASE)
    for _ in range(draw(st.integers(1, 4))):
        path = draw(st.sampled_from(ALL_PATHS))
        parent = raw
        try:
            for part in path[:-1]:
                parent = parent[part]
            action = draw(st.sampled_from(["replace", "delete", "add", "nest"]))
            if action == "replace":
                parent[path[-1]] = draw(values)
            elif action == "delete":
                del parent[path[-1]]
            elif action == "nest":  # deeper than any limit: refused, never a RecursionError
                parent[path[-1]] = Deep(draw(st.sampled_from([28, 33, 200, 5000])),
                                        draw(scalars))
            elif isinstance(parent, dict):
                name = draw(st.one_of(st.sampled_from(KEYS), text.filter(bool)))
                parent[name] = draw(values)
        except (KeyError, IndexError, TypeError):
            continue
    return raw


NUMBER_PATHS = [p for p in ALL_PATHS if p[-1] != "seed" and isinstance(
    _at(BASE, p), (int, float)) and not isinstance(_at(BASE, p), bool)]
numbers = st.one_of(
    st.floats(-1e4, 1e4), st.floats(allow_nan=False, allow_infinity=False),
    st.integers(-10**4, 10**4), st.integers(-2**63, 2**63 - 1),
    st.sampled_from([0, 0.0, -0.0, 1, 1e-300, 5e-324, 1e12, 1e12 + 1, 1e9, 2.9]))


@st.composite
def numbers_changed(draw: st.DrawFn) -> dict:
    """simple.toml's document with 1-3 numbers replaced by any number: what survives
    ``check`` must run (battery, geometry, dt, heading, speeds, thresholds, MASM...)."""
    raw = copy.deepcopy(BASE)
    for path in draw(st.lists(st.sampled_from(NUMBER_PATHS), min_size=1, max_size=3)):
        parent = _at(raw, path[:-1])
        parent[path[-1]] = draw(numbers)
    return raw


def nested_text(depth: int) -> str:
    return "[" * depth + "]" * depth


@st.composite
def broken_text(draw: st.DrawFn) -> bytes:
    """simple.toml's text cut short, spliced with bytes, or with a deep value appended."""
    data = BASE_TEXT.encode()
    action = draw(st.sampled_from(["cut", "splice", "deep", "utf16", "bom"]))
    at = draw(st.integers(0, len(data)))
    if action == "cut":
        return data[:at]
    if action == "splice":
        return data[:at] + draw(st.binary(min_size=1, max_size=8)) + data[at:]
    if action == "deep":
        return data + f"\n[extra]\nv = {nested_text(draw(st.integers(1, 6000)))}\n".encode()
    if action == "utf16":
        return BASE_TEXT.encode(draw(st.sampled_from(["utf-16", "utf-16-le", "utf-16-be"])))
    return b"\xef\xbb\xbf" + data


def answer(argv: list[str], capsys) -> tuple[int, str, str]:
    """The CLI's exit status, stdout and stderr; a numeric RuntimeWarning (overflow,
    division by zero, NaN) is an error, not a line printed past the bar."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            code = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def assert_refusal(err: str) -> None:
    """An exit-2 answer: one ``error:`` line per problem (1-3 lines when a message wraps
    onto a second line, as a load failure's note does)."""
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines and lines[0].startswith("error: "), err
    assert len(lines) <= 3 or all(line.startswith("error: ") for line in lines), err


def assert_clean(data: bytes, capsys) -> None:
    """``check`` answers 0 or an exit 2 of one line per problem; if 0, a 5-step run
    succeeds."""
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzzed.toml"
        path.write_bytes(data)
        code, out, err = answer(["check", str(path)], capsys)
        assert "Traceback" not in err + out
        assert code in (0, 2), (code, err)
        if code == 2:
            assert_refusal(err)
            return
        code, out, err = answer(["run", str(path), "--no-rerun", "--steps", "5", "--json"],
                                capsys)
        assert code == 0, (err, out)
        result = json.loads(out, parse_constant=_no_constants)
        assert result["steps"] >= 1


def _no_constants(name: str) -> None:
    raise AssertionError(f"--json printed {name}, which is not JSON")


@FUZZ
@given(st.binary(max_size=600))
def test_random_bytes_get_a_clean_answer(capsys, data):
    assert_clean(data, capsys)


@settings(FUZZ, max_examples=150)
@given(mutated())
def test_mutated_scenarios_get_a_clean_answer_and_what_passes_runs(capsys, raw):
    assert_clean(to_toml(raw).encode(), capsys)


@settings(FUZZ, max_examples=100)
@given(numbers_changed())
def test_changed_numbers_are_refused_or_run(capsys, raw):
    assert_clean(to_toml(raw).encode(), capsys)


@FUZZ
@given(broken_text())
def test_broken_text_gets_a_clean_answer(capsys, data):
    assert_clean(data, capsys)


@FUZZ
@given(st.sampled_from(ALL_PATHS), values)
def test_set_overrides_get_a_clean_answer(capsys, path, value):
    """Any ``--set key=value`` on a good file: exit 0 and a run, or a clean exit 2."""
    key = ".".join(str(p) for p in path if isinstance(p, str))
    code, _, err = answer(["check", str(SIMPLE), "--set", f"{key}={toml_value(value)}"],
                            capsys)
    assert "Traceback" not in err and code in (0, 2), (code, err)
    if code == 2:
        assert_refusal(err)
