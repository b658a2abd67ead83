"""Printing for people (rich tables) and for programs (JSON), and checks of output paths.

On a terminal, rich wraps to the terminal's width. Piped or redirected (``| cat``, a file,
a test's capture), nothing is wrapped: a line is written whole and a table takes the width
its cells need, so that ``grep`` and ``cut`` see what a person would.

``--json`` output is always valid JSON: NaN and +-Infinity (which ``json`` would write as
the non-JSON words ``NaN`` and ``Infinity``) are printed as ``null``; numpy scalars and
arrays as numbers and lists; anything else as its ``str``.
"""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console, ConsoleDimensions
from rich.markup import escape
from rich.table import Table

from cambrain.core import CambrainError
from cambrain.core.atomic import replaceable, why_not_writable

#: Columns of a console that is not a terminal: wide enough that no line ever wraps.
PIPE_WIDTH = 10_000


class _Console(Console):
    """A rich Console that wraps only on a terminal (see the module docstring)."""

    @property
    def size(self) -> ConsoleDimensions:
        size = super().size
        if self._width is not None or self.is_terminal:  # a width set by hand wins
            return size
        return ConsoleDimensions(PIPE_WIDTH, size.height)

    @size.setter
    def size(self, new_size: tuple[int, int]) -> None:
        Console.size.fset(self, new_size)  # type: ignore[attr-defined]


console = _Console()
err_console = _Console(stderr=True)


def check_writable(path: str | Path, flag: str) -> Path:
    """Fail before the work, not after it: ``path`` must not be a folder, and its folder must
    exist (it is made) and take new files. CambrainError names the flag and the path."""
    out = Path(path)
    if out.is_dir():
        raise CambrainError(f"{flag} {path}: is a folder; give a file name")
    try:
        out = replaceable(out)
    except CambrainError as exc:
        raise CambrainError(f"{flag} {exc}") from None
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".probe", dir=out.parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise CambrainError(f"{flag} {path}: cannot write there: "
                            f"{why_not_writable(out, exc)}") from None
    return out


def check_plot_path(path: str, flag: str = "--plot") -> Path:
    """Fail before a long run, not after it: a format matplotlib cannot write, or a folder
    that cannot be made or written."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    formats = FigureCanvasAgg(Figure()).get_supported_filetypes()
    out = Path(path)
    suffix = out.suffix.lower().lstrip(".")
    if suffix not in formats:
        raise CambrainError(f"{flag} {path}: cannot write '{out.suffix or 'no suffix'}' files "
                            f"(use one of: {', '.join(sorted(formats))})")
    return check_writable(out, flag)


def json_ready(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None (and numpy made plain)."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [json_ready(v) for v in value]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    return value


def print_json(data: Any) -> None:
    """``data`` as JSON on stdout; never NaN or Infinity (they become null)."""
    json.dump(json_ready(data), sys.stdout, indent=2, sort_keys=False, default=str,
              allow_nan=False)
    sys.stdout.write("\n")


def result_table(result: Any) -> Table:
    t = Table(title=escape(f"{result.scenario} (seed {result.seed})"), show_header=False)
    t.add_column("what", style="bold")
    t.add_column("value", justify="right")
    t.add_row("steps survived", str(result.steps))
    t.add_row("stopped because", result.stop_reason)
    t.add_row("alive at the end", "yes" if result.alive else "no")
    t.add_row("recharges (visits that charged)", str(result.recharges))
    t.add_row("charging steps", str(result.charging_steps))
    t.add_row("collisions", str(result.collisions))
    # metres here for people; RunResult.distance (JSON, CSV) is in mm (docs/outputs.md)
    t.add_row("distance travelled", f"{result.distance / 1000:.2f} m")
    t.add_row("battery min / mean / final",
              f"{result.to_dict()['battery_min'] or 0:.0f} / {result.battery_mean:.0f} / "
              f"{result.battery_final:.0f}")
    total = max(sum(result.selections.values()), 1)
    for name, count in result.selections.items():
        t.add_row(escape(f"selected: {name}"), f"{count} ({100 * count / total:.1f} %)")
    if result.error:
        t.add_row("error", escape(result.error), style="red")
    return t
