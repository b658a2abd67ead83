"""Printing for people (rich tables) and for programs (JSON)."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from cambrain.core import CambrainError

console = Console()
err_console = Console(stderr=True)


def check_plot_path(path: str, flag: str = "--plot") -> Path:
    """Fail before a long run, not after it: a format matplotlib cannot write, or a folder
    that cannot be made."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    formats = FigureCanvasAgg(Figure()).get_supported_filetypes()
    out = Path(path)
    suffix = out.suffix.lower().lstrip(".")
    if suffix not in formats:
        raise CambrainError(f"{flag} {path}: cannot write '{out.suffix or 'no suffix'}' files "
                            f"(use one of: {', '.join(sorted(formats))})")
    out.parent.mkdir(parents=True, exist_ok=True)
    return out


def print_json(data: Any) -> None:
    json.dump(data, sys.stdout, indent=2, sort_keys=False, default=str)
    sys.stdout.write("\n")


def result_table(result: Any) -> Table:
    t = Table(title=f"{result.scenario} (seed {result.seed})", show_header=False)
    t.add_column("what", style="bold")
    t.add_column("value", justify="right")
    t.add_row("steps survived", str(result.steps))
    t.add_row("stopped because", result.stop_reason)
    t.add_row("alive at the end", "yes" if result.alive else "no")
    t.add_row("recharges", str(result.recharges))
    t.add_row("collisions", str(result.collisions))
    t.add_row("distance travelled", f"{result.distance / 1000:.2f} m")
    t.add_row("battery min / mean / final",
              f"{result.to_dict()['battery_min'] or 0:.0f} / {result.battery_mean:.0f} / "
              f"{result.battery_final:.0f}")
    total = max(sum(result.selections.values()), 1)
    for name, count in result.selections.items():
        t.add_row(f"selected: {name}", f"{count} ({100 * count / total:.1f} %)")
    if result.error:
        t.add_row("error", result.error, style="red")
    return t
