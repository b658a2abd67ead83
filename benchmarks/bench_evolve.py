"""Evolution throughput: fitness evaluations per second on each executor, same run.

    python benchmarks/bench_evolve.py [--json] [--population 32] [--steps 200]

One generation of the ``avoid_obstacle`` task (each evaluation = one CoDi network grown
and driving a Khepera for ``steps`` control steps from ``starts`` poses, all batched) is
evaluated in-process, on a local process pool of 1 and 2 workers, and on a Dask
``LocalCluster`` of 2 worker processes on loopback. The first generation warms up each
executor (worker start-up, imports); the figure is the median of the following ones.
The populations must be identical on every executor: the benchmark checks that too.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from cambrain.core.executors import make_executor
from cambrain.evolution.ga import evaluate_population
from cambrain.plugins.codi.tasks import AvoidObstacle


def measure(task, population, executor, chunk, rounds):
    evaluate_population(task, population, 1, chunk, executor)  # warm-up
    times, results = [], []
    for r in range(rounds):
        t0 = time.perf_counter()
        results.append(evaluate_population(task, population, r, chunk, executor))
        times.append(time.perf_counter() - t0)
    return len(population) / statistics.median(times), results


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--population", type=int, default=32)
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--starts", type=int, default=2)
    p.add_argument("--chunk", type=int, default=8)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    task = AvoidObstacle(steps=args.steps, starts=args.starts)
    population = task.random_genomes(np.random.default_rng(0), args.population)
    rows = {}
    with make_executor() as ex:
        rows["in-process"] = measure(task, population, ex, args.chunk, args.rounds)
    for w in (1, 2):
        with make_executor(workers=w) as ex:
            rows[f"process pool, {w} worker{'s' if w > 1 else ''}"] = measure(
                task, population, ex, args.chunk, args.rounds)
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                      dashboard_address=None) as cluster, \
            make_executor(dask=cluster.scheduler_address) as ex:
        rows["Dask LocalCluster, 2 workers"] = measure(task, population, ex, args.chunk,
                                                       args.rounds)
    reference = rows["in-process"][1]
    same = all(all(np.array_equal(a, b) for a, b in zip(r[1], reference, strict=True))
               for r in rows.values())
    base = rows["in-process"][0]
    out = {name: {"evaluations_per_s": rate, "speedup": rate / base}
           for name, (rate, _) in rows.items()}
    if args.json:
        print(json.dumps({"results": out, "identical_fitness": same,
                          "robot_steps_per_evaluation": args.steps * args.starts}, indent=2))
        return
    print(f"avoid_obstacle, population {args.population}, {args.starts} starts x "
          f"{args.steps} steps per evaluation, chunks of {args.chunk}")
    print(f"{'executor':32s} {'evaluations/s':>14s} {'x in-process':>13s}")
    for name, r in out.items():
        print(f"{name:32s} {r['evaluations_per_s']:14.2f} {r['speedup']:13.2f}")
    print(f"identical fitness on every executor: {same}")


if __name__ == "__main__":
    main()
