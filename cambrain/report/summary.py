"""The numbers of the report, computed from a cell's rows (no drawing, no markdown).

Survival: a run dies when its battery runs empty (``stop_reason = battery_empty``) at
``steps``; every other finished run is censored there (it was alive when it stopped). Runs
with an ``error`` are left out and counted. Shares come with Wilson intervals, medians
with the Kaplan-Meier median's Brookmeyer-Crowley interval (:mod:`.km`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import attrs
import numpy as np

from .km import KaplanMeier, binomial_ci, kaplan_meier

UNFINISHED = ("not run", "interrupted", "terminated")


@attrs.frozen(eq=False)
class Survival:
    """One cell's survival: the runs used, the deaths, the curve, alive at the end."""

    n: int
    errors: int
    deaths: int
    alive_at_end: int  # runs that reached max_steps
    max_steps: int
    km: KaplanMeier
    #: each run's visits that charged per 1,000 steps lived: where survival saturates (every
    #: run lives to the budget) this still tells controllers apart
    recharge_rates: np.ndarray = attrs.field(factory=lambda: np.zeros(0))

    @property
    def alive_share(self) -> float:
        return self.alive_at_end / self.n if self.n else float("nan")

    @property
    def alive_ci(self) -> tuple[float, float]:
        return binomial_ci(self.alive_at_end, self.n)

    def median(self) -> tuple[float | None, float | None, float | None]:
        return self.km.median()


def survival(rows: Sequence[Mapping[str, Any]], max_steps: int) -> Survival:
    done = [r for r in rows if r.get("stop_reason") not in UNFINISHED]
    ok = [r for r in done if not r.get("error")]
    durations = [float(r["steps"]) for r in ok]
    died = [r["stop_reason"] == "battery_empty" for r in ok]
    alive = sum(r["stop_reason"] == "max_steps" for r in ok)
    rates = np.array([1000.0 * float(r.get("recharges") or 0) / float(r["steps"])
                      for r in ok if float(r["steps"]) > 0])
    return Survival(len(ok), len(done) - len(ok), sum(died), alive, max_steps,
                    kaplan_meier(durations, died), rates)


@attrs.frozen(eq=False)
class GoalCurve:
    """P(behaviour chosen | executable) and P(behaviour chosen | it and rival executable)
    per battery bin, pooled over runs, with their counts."""

    edges: np.ndarray
    steps: np.ndarray
    executable: np.ndarray
    chosen: np.ndarray         # chosen while executable
    both: np.ndarray
    both_chose: np.ndarray
    both_rival: np.ndarray
    shares: dict[str, float]   # share of all steps per behaviour

    @property
    def centres(self) -> np.ndarray:
        return (self.edges[:-1] + self.edges[1:]) / 2

    def p_chosen(self) -> list[tuple[float, float, float] | None]:
        return [_share(int(c), int(n)) for c, n in zip(self.chosen, self.executable,
                                                       strict=True)]

    def p_both(self) -> list[tuple[float, float, float] | None]:
        return [_share(int(c), int(n)) for c, n in zip(self.both_chose, self.both,
                                                       strict=True)]

    def pooled(self, below: float) -> dict[str, tuple[int, int]]:
        """(chosen, executable) and (chosen, both) pooled over the bins below/above the
        battery fraction ``below``: ``low_exec``, ``high_exec``, ``low_both``, ``high_both``."""
        low = self.centres < below
        return {"low_exec": (int(self.chosen[low].sum()), int(self.executable[low].sum())),
                "high_exec": (int(self.chosen[~low].sum()), int(self.executable[~low].sum())),
                "low_both": (int(self.both_chose[low].sum()), int(self.both[low].sum())),
                "high_both": (int(self.both_chose[~low].sum()), int(self.both[~low].sum()))}


def _share(k: int, n: int) -> tuple[float, float, float] | None:
    if n == 0:
        return None
    lo, hi = binomial_ci(k, n)
    return k / n, lo, hi


def goal_curve(runs: Sequence[Mapping[str, Any]]) -> GoalCurve:
    """Pool the per-run counts of :class:`~cambrain.report.observe.SelectionStats`."""
    stats = [r["stats"] for r in runs if not r.get("error")]
    if not stats:
        raise ValueError("no run without error to pool")
    first = stats[0]
    bins, names = first["bins"], first["behaviours"]
    i = names.index(first["behaviour"]) if first["behaviour"] in names else None

    def total(key: str) -> np.ndarray:
        return np.sum([np.asarray(s[key], dtype=np.int64) for s in stats], axis=0)

    steps = total("steps")
    chosen_all = total("chosen")
    if i is None:
        executable = chosen = np.zeros(bins, dtype=np.int64)
    else:
        executable, chosen = total("executable")[i], total("chosen_executable")[i]
    all_steps = int(steps.sum())
    shares = {n: float(chosen_all[j].sum() / all_steps) if all_steps else float("nan")
              for j, n in enumerate(names)}
    return GoalCurve(np.linspace(0.0, 1.0, bins + 1), steps, executable, chosen,
                     total("both"), total("both_chose"), total("both_rival"), shares)
