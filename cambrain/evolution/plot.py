"""The fitness curve of an evolutionary run (best and mean per generation).

Drawn on a :class:`matplotlib.figure.Figure` with its own Agg canvas: a library function
must not switch the process's matplotlib backend (``matplotlib.use``) under its caller.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any


def fitness_figure(result: Any) -> Any:
    """Best and mean fitness per generation, as a ``matplotlib.figure.Figure``. The axis is
    scaled to the best curve: with a large collision penalty the early means lie far below
    it and would flatten it, so they are cut at the bottom edge and the lowest mean is
    written in the corner."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    gens = [g.index for g in result.history]
    best = [g.best for g in result.history]
    mean = [g.mean for g in result.history]
    fig = Figure(figsize=(6, 3.5), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.plot(gens, best, label="best", color="tab:red")
    ax.plot(gens, mean, label="mean", color="tab:blue")
    lo, hi = min(best), max(best)
    span = max(hi - lo, 0.1 * abs(hi), 1e-3)
    floor = lo - span
    if min(mean) < floor:
        ax.set_ylim(floor, hi + 0.1 * span)
        ax.text(0.01, 0.02, f"mean cut off, lowest {min(mean):.3g}", transform=ax.transAxes,
                fontsize=8, color="tab:blue")
    ax.set_xlabel("generation")
    ax.set_ylabel("fitness")
    ax.set_title(f"{result.task} (population {result.config.population}, "
                 f"seed {result.config.seed})")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    return fig


def save_fitness_plot(result: Any, path: str | Path) -> Path:
    """:func:`fitness_figure` written to ``path`` (PNG, or what its suffix names)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fitness_figure(result).savefig(path)
    return path
