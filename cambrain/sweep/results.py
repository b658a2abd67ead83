"""Sweep results files: one row per run, CSV or Parquet (chosen by the file's suffix).

Columns come in a fixed order: the swept keys, ``seed``, the
:class:`~cambrain.core.types.RunResult` fields in their declared order, then the
``selected:<behaviour>`` counts (in the scenario's behaviour order: the order in which
they first appear), so a sweep resumed from its own file writes the same file as one that
ran uninterrupted, whichever rows came first. Files are replaced
atomically: a reader, or a crash, sees the old file or the new.

Reading back gives typed rows: Parquet keeps its types; a CSV cell is read as an int, a
float, ``True``/``False`` or None (empty) where it is one, and the swept keys' labels stay
strings.
"""

from __future__ import annotations

import csv
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import attrs

from cambrain.core.atomic import atomic_open
from cambrain.core.errors import CambrainError
from cambrain.core.types import RunResult

SUFFIXES = (".csv", ".parquet")
#: RunResult fields that are not columns (nested, or not a run's outcome)
_NOT_COLUMNS = ("selections", "recording")
_RESULT_FIELDS = tuple(f.name for f in attrs.fields(RunResult) if f.name not in _NOT_COLUMNS)


def results_format(path: str | Path) -> str:
    """``"csv"`` or ``"parquet"`` by the suffix; CambrainError for any other."""
    suffix = Path(path).suffix.lower()
    if suffix not in SUFFIXES:
        raise CambrainError(f"--out {path}: a results file ends in .csv or .parquet, "
                            f"not '{suffix or 'no suffix'}'")
    return suffix[1:]


def flat_row(params: dict[str, str], seed: int, result: dict[str, Any]) -> dict[str, Any]:
    """A row: the swept values and the seed, then the result's fields (a result field never
    hides a swept value), selections as ``selected:<behaviour>``."""
    row: dict[str, Any] = {**params, "seed": seed}
    flat = {k: v for k, v in result.items() if k not in _NOT_COLUMNS}
    flat.update({f"selected:{k}": v for k, v in result.get("selections", {}).items()})
    row.update((k, v) for k, v in flat.items() if k not in row)
    return row


def columns(rows: Iterable[dict[str, Any]], keys: Sequence[str]) -> list[str]:
    """The canonical column order of these rows (see the module docstring)."""
    present = dict.fromkeys(k for r in rows for k in r)
    first = [k for k in dict.fromkeys((*keys, "seed", *_RESULT_FIELDS)) if k in present]
    return first + [k for k in present if k not in first]


def write_results(path: str | Path, rows: Sequence[dict[str, Any]],
                  keys: Sequence[str] = ()) -> None:
    """All rows, atomically, as CSV or Parquet by ``path``'s suffix; ``keys``: the swept
    keys (their columns come first; by default those of no known field, in row order)."""
    fmt = results_format(path)
    fields = columns(rows, keys)
    if fmt == "csv":
        with atomic_open(Path(path), "w") as f:
            writer = csv.DictWriter(f, fieldnames=fields)
            writer.writeheader()
            writer.writerows(rows)
        return
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({name: _arrow_column([r.get(name) for r in rows], pa)
                      for name in fields})
    with atomic_open(Path(path), "wb") as f:
        pq.write_table(table, f)


def _arrow_column(values: list[Any], pa: Any) -> Any:
    """One column, typed by its values: strings if any value is one (the others written as
    text), floats if ints and floats mix, else what the values are."""
    present = [v for v in values if v is not None]
    if any(isinstance(v, str) for v in present):
        return pa.array([None if v is None else str(v) for v in values], pa.string())
    if present and all(isinstance(v, bool) for v in present):
        return pa.array(values, pa.bool_())
    if any(isinstance(v, float) for v in present):
        return pa.array([None if v is None else float(v) for v in values], pa.float64())
    if present and all(isinstance(v, int) for v in present):
        return pa.array(values, pa.int64())
    return pa.array(values)


def read_results(path: str | Path, keys: Sequence[str] = ()) -> list[dict[str, Any]]:
    """The rows of a results file, typed (see the module docstring); ``keys``: the swept
    keys, whose CSV labels stay strings. CambrainError names the file if it cannot be read."""
    path = Path(path)
    fmt = results_format(path)
    try:
        if fmt == "parquet":
            import pyarrow.parquet as pq

            return pq.read_table(path).to_pylist()
        with path.open(newline="", encoding="utf-8") as f:
            return [{k: (v if k in keys else _cell(v)) for k, v in row.items()}
                    for row in csv.DictReader(f)]
    except CambrainError:
        raise
    except Exception as exc:  # csv, pyarrow and the file system raise many kinds
        raise CambrainError(f"results file {path}: cannot be read ({type(exc).__name__}: "
                            f"{str(exc)[:200]})") from None


_INT = re.compile(r"-?[0-9]+")


def _cell(text: str | None) -> Any:
    """A CSV cell as the value it was written from (``str()`` of an int, float, bool)."""
    if text is None or text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    if _INT.fullmatch(text):
        return int(text)
    try:
        value = float(text)
    except ValueError:
        return text
    return value if repr(value) == text else text  # "1e5" was written as a string
