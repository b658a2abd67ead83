"""Interleaved measurement: contenders run A B C A B C ... in one process, per-round ratios.

On a shared, loaded machine the load drifts between one contender's run and the next, so
a figure measured minutes apart says little. Here every round runs each contender for the
same CPU budget, back to back; a round's ratio compares contenders that saw the same load.
Rates are reported per CPU-second (``time.process_time``: what the code costs) and per
wall second (what the machine gave), as medians with their range over the rounds.
"""

from __future__ import annotations

import itertools
import os
import platform
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

Work = Callable[[], float]  # does one chunk of work, returns the units done


def stepping(step: Callable[[Any], object], inputs: Sequence[Any], repeat: int,
             units: float) -> Work:
    """Work that calls ``step`` ``repeat`` times with the next of ``inputs`` (taken in turn,
    so that what is stepped changes as in a run) and reports ``units`` done."""
    turn = itertools.cycle(inputs)

    def work() -> float:
        x = next(turn)
        for _ in range(repeat):
            step(x)
        return units

    return work


@dataclass
class Result:
    """Rates of one contender over the rounds."""

    name: str
    cpu_rates: list[float] = field(default_factory=list)
    wall_rates: list[float] = field(default_factory=list)

    @property
    def cpu(self) -> float:
        return statistics.median(self.cpu_rates)

    @property
    def wall(self) -> float:
        return statistics.median(self.wall_rates)


def interleave(contenders: dict[str, Work], rounds: int = 5,
               budget: float = 0.25) -> dict[str, Result]:
    """Each round runs every contender (in the given order) until ``budget`` CPU-seconds."""
    results = {name: Result(name) for name in contenders}
    for work in contenders.values():  # warm-up: compile, fill caches
        work()
    for _ in range(rounds):
        for name, work in contenders.items():
            units, c0, w0 = 0.0, time.process_time(), time.perf_counter()
            while time.process_time() - c0 < budget:
                units += work()
            cpu, wall = time.process_time() - c0, time.perf_counter() - w0
            results[name].cpu_rates.append(units / cpu)
            results[name].wall_rates.append(units / wall)
    return results


def ratios(a: Result, b: Result) -> list[float]:
    """Per-round CPU-rate ratios a / b (the two ran back to back in each round)."""
    return [x / y for x, y in zip(a.cpu_rates, b.cpu_rates, strict=True)]


def span(values: Sequence[float], fmt: Callable[[float], str]) -> str:
    """``median (min-max)``."""
    return f"{fmt(statistics.median(values))} ({fmt(min(values))}-{fmt(max(values))})"


def num(x: float) -> str:
    """A rate, readable: 3 significant digits, thousands separated or in e-notation."""
    if x >= 1e7:
        return f"{x:.2e}".replace("e+0", "e").replace("e+", "e")
    if x >= 100:
        return f"{x:,.0f}"
    return f"{x:.3g}"


def ratio(x: float) -> str:
    return f"{x:.2f}" if x < 100 else f"{x:,.0f}"


def machine() -> str:
    """One line on where and under what load this ran."""
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    return (f"{platform.machine()}, {os.cpu_count()} CPUs, Python "
            f"{platform.python_version()}, load average {load} (1, 5, 15 min)")


def table(header: Sequence[str], rows: Sequence[Sequence[str]], right_from: int = 1) -> str:
    """A markdown table; columns from ``right_from`` on are right-aligned."""
    align = ["---" if i < right_from else "---:" for i in range(len(header))]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(align) + " |"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)
