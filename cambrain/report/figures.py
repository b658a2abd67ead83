"""The report's pictures, drawn on matplotlib ``Figure`` objects with the Agg canvas (no
pyplot, no global state), saved as PNG."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from cambrain.core import Arena

from .summary import GoalCurve, Survival


def save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=90, metadata={"Software": None})
    return path


def survival_figure(panels: Mapping[str, Sequence[tuple[str, Survival]]],
                    title: str) -> Figure:
    """Kaplan-Meier curves with their 95 % log-log bands, one panel per entry of
    ``panels`` (title -> (curve label, survival)); censored runs marked at the end."""
    fig = Figure(figsize=(5.2 * len(panels), 4.0), layout="constrained")
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (name, curves) in zip(axes, panels.items(), strict=True):
        for label, s in curves:
            if s.n == 0:
                continue
            end = s.max_steps
            x, y = s.km.step_xy(end)
            line, = ax.plot(x, y, lw=1.6, label=f"{label} ({s.alive_at_end}/{s.n})")
            if len(s.km.times):
                xb = np.concatenate([[0.0], np.repeat(s.km.times, 2), [end]])
                lo = np.concatenate([[1.0, 1.0], np.repeat(s.km.lower, 2)])[:len(xb)]
                hi = np.concatenate([[1.0, 1.0], np.repeat(s.km.upper, 2)])[:len(xb)]
                ax.fill_between(xb, lo, hi, color=line.get_color(), alpha=0.15, lw=0)
        ax.set_title(name)
        ax.set_xlabel("steps")
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlim(0, max((s.max_steps for _, s in curves), default=1))
        ax.axhline(0.5, color="0.6", lw=0.6, ls=":")
        ax.legend(fontsize=7, loc="lower left", title="alive at the end", title_fontsize=7)
    axes[0].set_ylabel("share alive (Kaplan-Meier)")
    fig.suptitle(title)
    return fig


def goal_figure(curves: Mapping[str, Mapping[str, GoalCurve]], behaviour: str,
                rival: str) -> Figure:
    """P(behaviour chosen | executable) and P(... | behaviour and rival both executable)
    against the battery level, with Wilson 95 % intervals: a row of two panels per
    arbiter (``curves``: arbiter -> condition -> curve), a colour per condition."""
    rows = len(curves)
    fig = Figure(figsize=(10.4, 2.2 + 2.6 * rows), layout="constrained")
    axes = np.atleast_2d(fig.subplots(rows, 2, sharex=True, sharey=True, squeeze=False))
    conditions = list(dict.fromkeys(c for per in curves.values() for c in per))
    colours = {c: f"C{i % 10}" for i, c in enumerate(conditions)}
    for (arbiter, per), (a, b) in zip(curves.items(), axes, strict=True):
        for name, curve in per.items():
            for ax, points in ((a, curve.p_chosen()), (b, curve.p_both())):
                keep = [(x, p) for x, p in zip(curve.centres, points, strict=True) if p]
                if not keep:
                    continue
                xs = np.array([x for x, _ in keep])
                ps = np.array([p for _, p in keep])
                ax.plot(xs, ps[:, 0], marker="o", ms=3, label=name, color=colours[name])
                ax.fill_between(xs, ps[:, 1], ps[:, 2], color=colours[name], alpha=0.15,
                                lw=0)
        a.set_title(f"{arbiter}: P({behaviour} chosen | executable)", fontsize=9)
        b.set_title(f"{arbiter}: P({behaviour} chosen | it and {rival} executable)",
                    fontsize=9)
        a.set_ylabel("share of steps")
        for ax in (a, b):
            ax.axhline(0.5, color="0.6", lw=0.6, ls=":")
            ax.set_xlim(0, 1)
            ax.set_ylim(-0.02, 1.02)
    for ax in axes[-1]:
        ax.set_xlabel("battery level (fraction of max)")
    axes[0, 1].legend(fontsize=7, loc="lower left")
    return fig


def sensitivity_figure(points: Mapping[str, Sequence[tuple[float, Survival]]],
                       condition: str) -> Figure:
    """Share alive at the end (Wilson 95 %) against the factor on each MASM parameter."""
    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    ax = fig.subplots()
    for param, rows in points.items():
        rows = [(f, s) for f, s in rows if s.n]
        if not rows:
            continue
        f = np.array([f for f, _ in rows])
        share = np.array([s.alive_share for _, s in rows])
        ci = np.array([s.alive_ci for _, s in rows])
        ax.errorbar(f, share, yerr=[share - ci[:, 0], ci[:, 1] - share], marker="o", ms=4,
                    capsize=3, label=param)
    ax.set_xscale("log", base=2)
    ax.set_xticks([0.5, 0.75, 1, 1.5, 2], labels=["x0.5", "x0.75", "x1", "x1.5", "x2"])
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("factor on the paper's value")
    ax.set_ylabel("share alive at the end")
    ax.set_title(f"MASM parameters, {condition}")
    ax.legend(fontsize=8)
    return fig


def trajectory_figure(poses: np.ndarray, start: np.ndarray, arena: Arena,
                      title: str) -> Figure:
    """One run's path in its arena (the paper's Figures 10 and 12)."""
    from cambrain.plugins.rerun.plots import draw_trajectory

    fig = Figure(figsize=(5.2, 5.2), layout="constrained")
    ax = fig.subplots()
    draw_trajectory(ax, _Path(poses, start), arena)
    ax.set_title(title, fontsize=9)
    return fig


class _Path:
    """What ``draw_trajectory`` reads of a History: ``poses`` and ``start``."""

    def __init__(self, poses: np.ndarray, start: Any) -> None:
        self.poses, self.start = poses, tuple(start)
