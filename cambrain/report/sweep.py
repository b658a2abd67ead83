"""The one place the report runs a sweep: :func:`sweep_cell`, over ``cambrain.sweep``'s
``run_sweep`` (resumable, so a cell interrupted half-way goes on where it stopped). The
caller gets one dict per run (``seed``, then ``RunResult``'s fields and
``selected:<behaviour>`` counts), the CPU seconds of the runs it ran (and how many rows it
resumed instead), and the CSV at ``out``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from cambrain.sweep import GridValue, Sweep, read_results, run_sweep

#: result fields that are text whatever they look like
_TEXT = ("scenario", "stop_reason", "error")


def sweep_cell(scenario: str, sets: Sequence[str], seeds: range, steps: int, out: Path,
               workers: int | None = None) -> tuple[list[dict[str, Any]], float, int]:
    """Run ``scenario`` with the fixed overrides ``sets`` (``key=value``) for every seed,
    ``steps`` steps each: (the rows, also written to ``out`` (CSV); the CPU seconds of the
    runs done now; how many rows were resumed from ``out``, whose CPU time is not known)."""
    grid = tuple((key, (GridValue(text, text),)) for key, text in map(_split, sets))
    result = run_sweep(Sweep(scenario, seeds, grid, steps), out=out, resume=True,
                       workers=workers)
    if result.stopped:
        raise KeyboardInterrupt
    return ([{k: v for k, v in row.items() if k not in dict(grid)} for row in result.rows],
            result.cpu_seconds, result.resumed)


def _split(item: str) -> tuple[str, str]:
    key, _, text = item.partition("=")
    return key.strip(), text


def read_rows(path: Path, drop: Sequence[str] = ()) -> list[dict[str, Any]]:
    """A sweep CSV's rows with numbers, booleans and None typed back (swept keys dropped)."""
    rows = read_results(path, keys=(*drop, *_TEXT))
    return [{k: v for k, v in row.items() if k not in drop} for row in rows]
