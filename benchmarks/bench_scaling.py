"""How cost grows: robots, obstacles, MASM modules, CA size; with the log-log slope.

The growth exponent is the least-squares slope of log(cost) against log(size): 1 is
linear, 0 flat. Costs are CPU time (``time.process_time``), medians over interleaved
rounds of the sizes of one table.

    python -m benchmarks.bench_scaling [--quick]
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence

import attrs
import numpy as np

from benchmarks import bench_codi, bench_khepera
from benchmarks.harness import interleave, machine, table
from cambrain.core.arena import Arena
from cambrain.plugins.codi.compiled import CompiledNetwork


def slope(sizes: Sequence[float], costs: Sequence[float]) -> float:
    """Growth exponent: d log(cost) / d log(size), least squares."""
    return float(np.polyfit(np.log(sizes), np.log(costs), 1)[0])


def per_unit(res, key: str) -> float:
    """Microseconds of CPU per unit of work (units as the work closure counts them)."""
    return 1e6 / res[key].cpu


def robots(ns: Sequence[int], rounds: int, budget: float) -> str:
    """Cost per control step of a batch: crowded (all in simple.toml's room; robots never
    collide with each other) and sparse (a room grown so that each robot has as much floor
    as one in simple.toml, its obstacles repeated on a grid, its one lamp kept: the light
    law visits every lamp for each robot's nearest-lamp distance), on chipmunk; and sparse on
    the kinematic engine. Every size and room in the same rounds, so that the growth
    exponent compares costs measured under the same load."""
    base = bench_khepera.scenario().arena
    works = {}
    for n in ns:
        side = math.ceil(math.sqrt(n))
        tiles = [(dx * base.width, dy * base.height) for dx in range(side)
                 for dy in range(side)]
        room = Arena(base.width * side, base.height * side,
                     tuple(attrs.evolve(o, x=o.x + x, y=o.y + y) for x, y in tiles
                           for o in base.obstacles),
                     base.lamps)
        works[f"crowded {n}"] = bench_khepera.batch_work(n)
        works[f"sparse {n}"] = bench_khepera.batch_work(n, arena=room)
        works[f"kinematic {n}"] = bench_khepera.batch_work(n, arena=room, physics="kinematic")
    res = interleave(works, rounds, budget)
    rows, costs = [], {"crowded": [], "sparse": [], "kinematic": []}
    for n in ns:
        row = [str(n)]
        for kind, cost in costs.items():
            c = per_unit(res, f"{kind} {n}") * n  # us per step
            cost.append(c)
            row += [f"{c:,.0f}", f"{c / n:.2f}"]
        rows.append(row)
    rows.append(["growth exponent", *[x for cost in costs.values()
                                      for x in (f"{slope(ns, cost):.2f}", "")]])
    return table(["robots", "crowded: us per step", "us per robot-step",
                  "sparse: us per step", "us per robot-step",
                  "sparse, kinematic: us per step", "us per robot-step"], rows)


def obstacles(ks: Sequence[int], rounds: int, budget: float, n: int = 10) -> str:
    rows, costs = [], []
    works = {k: bench_khepera.batch_work(n, arena=bench_khepera.crowded_arena(k))
             for k in ks}
    res = interleave({str(k): w for k, w in works.items()}, rounds, budget)
    for k in ks:
        c = per_unit(res, str(k)) * n
        costs.append(c)
        rows.append([str(k), f"{c:,.0f}", f"{c / n:.2f}"])
    rows.append(["growth exponent", f"{slope(ks, costs):.2f}", ""])
    return table([f"40 mm boxes ({n} robots, simple.toml's room)", "us per step",
                  "us per robot-step"], rows)


def ca_sizes(spaces: Sequence[tuple[int, ...]], rounds: int, budget: float) -> str:
    rows, sizes2, costs2, sizes3, costs3 = [], [], [], [], []
    works = {}
    for space in spaces:
        works["x".join(map(str, space))] = bench_codi.signal_work(
            CompiledNetwork, bench_codi.random_grown(space, 1), 16)
    res = interleave(works, rounds, budget)
    for space in spaces:
        key = "x".join(map(str, space))
        cells = math.prod(space)
        us_step = 1e6 * cells / res[key].cpu  # units are cell updates
        (sizes2 if len(space) == 2 else sizes3).append(cells)
        (costs2 if len(space) == 2 else costs3).append(us_step)
        rows.append([key, f"{cells:,}", f"{us_step:.2f}", f"{res[key].cpu:.2e}"])
    rows.append(["growth exponent, 2-D / 3-D", "",
                 f"{slope(sizes2, costs2):.2f} / {slope(sizes3, costs3):.2f}", ""])
    return table(["one module, compiled, 16 steps a call", "cells", "us per step",
                  "cell updates per CPU-s"], rows)


def masm_modules(costs: Sequence[tuple[int, float]]) -> str:
    ns, us = [n for n, _ in costs], [c for _, c in costs]
    rows = [[str(n), f"{c:.1f}", f"{c / n * 1e3:.1f}"] for n, c in costs]
    rows.append(["growth exponent", f"{slope(ns, us):.2f}", ""])
    return table(["MASM modules (compiled, changing situation)", "us per cycle",
                  "ns per module"], rows)


def report(quick: bool = False, masm_costs: Sequence[tuple[int, float]] = ()) -> str:
    rounds, budget = (2, 0.1) if quick else (3, 0.3)
    ns = [1, 10, 100] if quick else [1, 10, 100, 1000]
    ks = [5, 50] if quick else [5, 20, 50, 200, 500]
    spaces = [(12, 12), (32, 32), (12, 12, 12)] if quick else [
        (12, 12), (24, 24), (32, 32), (48, 48), (64, 64), (12, 12, 12), (16, 16, 16),
        (24, 24, 24)]
    parts = [f"Measured by `python -m benchmarks.bench_scaling`: {machine()}.", "",
             robots(ns, rounds, budget), "", obstacles(ks, rounds, budget), "",
             ca_sizes(spaces, rounds, budget)]
    if masm_costs:
        parts += ["", masm_modules(masm_costs)]
    return "\n".join(parts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    from benchmarks import bench_masm

    print(report(args.quick, bench_masm.report(args.quick)[1]))


if __name__ == "__main__":
    main()
