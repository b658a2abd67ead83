"""Sweep throughput: runs per minute in-process, on a local pool of 2 workers and on a
2-worker Dask ``LocalCluster``, measured side by side in one run.

    python -m benchmarks.bench_sweep [--json] [--seeds 4] [--steps 1000] [--rounds 3]

Each round runs the same sweep (``arenas/simple.toml``, ``arbiter.kind`` = masm, priority,
``--seeds`` seeds each) once on every executor, in turn (A B C A B C ...), through the
public API (:func:`cambrain.sweep.run_sweep`), as ``cambrain sweep`` does: the local pool
is started by each sweep, as the CLI starts it; the Dask cluster is started once, before
the first round (a cluster is usually up before a sweep), and each sweep connects to it.
A first, unmeasured round warms every executor up. Reported: the median and range of runs
per wall-clock minute, of each round's ratio to the in-process sweep of the same round,
and runs per CPU-minute (this process and all its child processes: the pool's workers and
the cluster's). The rows must be the same on every executor: checked too.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import statistics
import time
from pathlib import Path

import psutil

from cambrain.sweep import Sweep, run_sweep

ROOT = Path(__file__).resolve().parent.parent


def cpu_seconds() -> float:
    """CPU time (user + system) of this process and all its descendants: each live one's
    own, and that of those already reaped through their parent's ``children_*`` times
    (a pool's workers exit with the sweep; the forkserver that reaps them lives on)."""
    me = psutil.Process()
    total = sum(me.cpu_times()[:4])
    for child in me.children(recursive=True):
        with contextlib.suppress(psutil.Error):  # it exited meanwhile
            total += sum(child.cpu_times()[:4])
    return total


def timed(sweep: Sweep, **where) -> tuple[float, float, list]:
    c0, t0 = cpu_seconds(), time.perf_counter()
    rows = run_sweep(sweep, **where).rows
    return time.perf_counter() - t0, cpu_seconds() - c0, rows


def spread(values: list[float]) -> dict[str, float]:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=4)
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    sweep = Sweep.of(ROOT / "arenas" / "simple.toml", range(args.seeds),
                     {"arbiter.kind": ["masm", "priority"]}, steps=args.steps)
    runs = sweep.count()
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        executors = {"in-process": {}, "local pool, 2 workers": {"workers": 2},
                     "Dask LocalCluster, 2 workers": {"dask": cluster.scheduler_address}}
        for where in executors.values():  # warm-up round
            timed(sweep, **where)
        wall: dict[str, list[float]] = {name: [] for name in executors}
        cpu: dict[str, list[float]] = {name: [] for name in executors}
        reference, same = None, True
        for _ in range(args.rounds):
            for name, where in executors.items():
                seconds, cpu_s, rows = timed(sweep, **where)
                wall[name].append(seconds)
                cpu[name].append(cpu_s)
                reference = rows if reference is None else reference
                same = same and rows == reference
    base = wall["in-process"]
    out = {name: {"runs_per_min": spread([60 * runs / s for s in wall[name]]),
                  "x_in_process": spread([b / s for b, s in zip(base, wall[name],
                                                                strict=True)]),
                  "runs_per_cpu_min": spread([60 * runs / c for c in cpu[name]])}
           for name in executors}
    if args.json:
        print(json.dumps({"runs_per_sweep": runs, "steps": args.steps, "rounds": args.rounds,
                          "results": out, "identical_rows": same}, indent=2))
        return
    print(f"sweep of arenas/simple.toml: 2 configurations x {args.seeds} seeds = {runs} runs "
          f"of {args.steps} steps; {args.rounds} interleaved rounds (median [min-max])")
    print(f"{'executor':30s} {'runs/min':>22s} {'x in-process':>20s} {'runs/CPU-min':>22s}")
    for name, r in out.items():
        cells = [f"{r[k]['median']:.1f} [{r[k]['min']:.1f}-{r[k]['max']:.1f}]"
                 for k in ("runs_per_min", "x_in_process", "runs_per_cpu_min")]
        print(f"{name:30s} {cells[0]:>22s} {cells[1]:>20s} {cells[2]:>22s}")
    print(f"identical rows on every executor: {same}")


if __name__ == "__main__":
    main()
