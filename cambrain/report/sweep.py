"""The one place the report runs a sweep: :func:`sweep_cell`.

With the public sweep API (``cambrain.sweep``, branch ``api``) it calls ``run_sweep``
(resumable, so a cell interrupted half-way goes on where it stopped); without it, today's
``cambrain sweep`` command in a child process, whose CSV is read back with typed cells.
Either way the caller gets one dict per run (``seed``, then ``RunResult``'s fields and
``selected:<behaviour>`` counts) and the CSV at ``out``.
"""

from __future__ import annotations

import csv
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from cambrain.core import CambrainError


def sweep_cell(scenario: str, sets: Sequence[str], seeds: range, steps: int, out: Path,
               workers: int | None = None) -> list[dict[str, Any]]:
    """Run ``scenario`` with the fixed overrides ``sets`` (``key=value``) for every seed,
    ``steps`` steps each; the rows are also written to ``out`` (CSV)."""
    try:
        from cambrain.sweep import GridValue, Sweep, run_sweep  # type: ignore[import-not-found]
    except ImportError:
        return _sweep_command(scenario, sets, seeds, steps, out, workers)
    grid = tuple((key, (GridValue(text, text),)) for key, text in map(_split, sets))
    result = run_sweep(Sweep(scenario, seeds, grid, steps), out=out, resume=True,
                       workers=workers)
    if result.stopped:
        raise KeyboardInterrupt
    return [{k: v for k, v in row.items() if k not in dict(grid)} for row in result.rows]


def _split(item: str) -> tuple[str, str]:
    key, _, text = item.partition("=")
    return key.strip(), text


def _sweep_command(scenario: str, sets: Sequence[str], seeds: range, steps: int, out: Path,
                   workers: int | None) -> list[dict[str, Any]]:
    cmd = [sys.executable, "-m", "cambrain.cli", "sweep", scenario,
           "--seeds", f"{seeds.start}:{seeds.stop}", "--steps", str(steps),
           "--out", str(out), "--json"]
    for item in sets:  # one value per key: written as a one-element TOML array
        cmd += ["--set", item]
    if workers and workers > 1:
        cmd += ["--workers", str(workers)]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode in (130, 143):
        raise KeyboardInterrupt
    if done.returncode == 2 or not out.is_file():
        raise CambrainError(f"cambrain sweep {scenario} {' '.join(sets)} failed: "
                            f"{done.stderr.strip() or done.stdout.strip()}")
    return read_rows(out, drop=[_split(s)[0] for s in sets])


def read_rows(path: Path, drop: Sequence[str] = ()) -> list[dict[str, Any]]:
    """A sweep CSV's rows with numbers, booleans and None typed back (swept keys dropped)."""
    with open(path, newline="", encoding="utf-8") as f:
        return [{k: _typed(k, v) for k, v in row.items() if k not in drop}
                for row in csv.DictReader(f)]


_TEXT = ("scenario", "stop_reason", "error")


def _typed(key: str, value: str) -> Any:
    if value == "":
        return None
    if key in _TEXT:
        return value
    if value in ("True", "False"):
        return value == "True"
    for kind in (int, float):
        try:
            return kind(value)
        except ValueError:
            pass
    return value
