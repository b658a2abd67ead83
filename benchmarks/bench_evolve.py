"""Evolution throughput: fitness evaluations per second, executors interleaved in one run.

    python -m benchmarks.bench_evolve [--quick] [--population 40] [--steps 400]

One generation of the ``avoid_obstacle`` task at the shipped module's settings (6 starts
x 400 steps, motion noise, mirrored, Bernoulli spikes; population 40 in chunks of 8) per
contender and round, the contenders back to back in every round (A B C D A B C D ...):

- in-process, chunk by chunk: the GA's path for a task that evaluates one chunk at a time
  (what ``cambrain evolve`` did before generations were batched; the peer);
- in-process, one batch: ``cambrain evolve`` now (``CoDiTask.evaluate_many``);
- in-process, one batch on the kinematic physics engine (``--param physics=kinematic``:
  another version of the task, so other fitness values);
- a local process pool of 2 workers, one batch of as many individuals each (a chunk cut
  where need be);
- a Dask ``LocalCluster`` of 2 worker processes on loopback, the same.

Every contender on chipmunk must give the same fitness values (checked). In-process
contenders report evaluations per CPU-second and per wall second; the parallel ones per
wall second (their work is in other processes), with the per-round speed-up over the
in-process batch and the machine's load.

Then the issue's own measure, "10x today's evaluations per CPU-second": the code of the
day the target was set (:data:`ISSUE_START`, checked out by :mod:`benchmarks.baseline`
and run in its own process) beside today's, in the same rounds, on the settings shipped
that day (:data:`SHIPPED_THEN`; the round-4 settings above did not exist yet), with the
fitness values of today's chipmunk contenders checked against that commit's.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.baseline import PastCommit, Unavailable
from benchmarks.harness import machine, num, ratio, span, table
from cambrain.core.executors import make_executor
from cambrain.evolution.ga import evaluate_population
from cambrain.plugins.codi.tasks import AvoidObstacle

#: the shipped avoider's task (its file's ``made``), in its training room (round 4)
SHIPPED = {"starts": 6, "steps": 400, "noise_translation": 0.1, "noise_rotation": 0.05,
           "mirror": True, "coding": "bernoulli",
           "scenario": str(Path(__file__).resolve().parents[1] / "arenas" / "training"
                           / "passages.toml")}


#: main when issue 11's work began (2026-12-18), before any of its kernels
ISSUE_START = "7b3820b"
#: the avoider's task shipped on that day (``--param starts=6 --param steps=400``, the
#: built-in training room, deterministic coding, not mirrored, no motion noise)
SHIPPED_THEN = {"starts": 6, "steps": 400}


class ChunkByChunk:
    """The task without ``evaluate_many``: the GA then submits one chunk per call."""

    def __init__(self, task: AvoidObstacle) -> None:
        self.task, self.name = task, task.name

    def evaluate(self, genomes: np.ndarray, seed: int, stream: int) -> np.ndarray:
        return self.task.evaluate(genomes, seed, stream)


def report(quick: bool = False, population: int = 40, steps: int | None = None,
           rounds: int | None = None) -> str:
    steps = steps or (100 if quick else SHIPPED["steps"])
    rounds = rounds or (2 if quick else 7)  # single generations vary by a third
    task = AvoidObstacle(**{**SHIPPED, "steps": steps})
    kinematic = AvoidObstacle(**{**SHIPPED, "steps": steps, "physics": "kinematic"})
    genomes = task.random_genomes(np.random.default_rng(0), population)
    from distributed import LocalCluster

    with contextlib.ExitStack() as stack:
        inline = stack.enter_context(make_executor())
        pool = stack.enter_context(make_executor(workers=2))
        cluster = stack.enter_context(LocalCluster(
            n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None))
        dask = stack.enter_context(make_executor(dask=cluster.scheduler_address))
        contenders = {
            "in-process, chunk by chunk (peer)": (ChunkByChunk(task), inline),
            "in-process, one batch": (task, inline),
            "in-process, one batch, physics = kinematic": (kinematic, inline),
            "process pool, 2 workers": (task, pool),
            "Dask LocalCluster, 2 workers": (task, dask),
        }
        cpu = {name: [] for name in contenders}
        wall = {name: [] for name in contenders}
        loads = []
        for r in range(rounds + 1):  # round 0 warms every executor up
            reference = None
            for name, (t, ex) in contenders.items():
                c0, w0 = time.process_time(), time.perf_counter()
                fitness = evaluate_population(t, genomes, r, 8, ex)
                c, w = time.process_time() - c0, time.perf_counter() - w0
                if t is not kinematic:  # (another version of the task: other values)
                    if reference is None:
                        reference = fitness
                    elif not np.array_equal(fitness, reference):
                        raise AssertionError(f"{name} gave other fitness values")
                if r:
                    cpu[name].append(population / c)
                    wall[name].append(population / w)
            loads.append(os.getloadavg()[0])
    names = list(contenders)
    peer, batch = names[0], names[1]
    rows = []
    for name in names:
        in_process = name.startswith("in-process")
        per_round = ([b / a for a, b in zip(cpu[peer], cpu[name], strict=True)] if in_process
                     else [b / a for a, b in zip(wall[batch], wall[name], strict=True)])
        rows.append([name, span(cpu[name], num) if in_process else "-",
                     span(wall[name], num), span(per_round, ratio)])
    robot_steps = task.starts * steps
    body = [
        f"Measured by `python -m benchmarks.bench_evolve{' --quick' if quick else ''}`: "
        f"{machine()}. One generation of `avoid_obstacle` at the shipped settings "
        f"(population {population}, chunks of 8, {task.starts} starts x {steps} steps, "
        f"motion noise, mirrored, Bernoulli spikes) per contender and round, {rounds} "
        f"rounds after a warm-up; the same fitness values on every contender on chipmunk "
        f"(checked).",
        "",
        table(["executor", "evaluations per CPU-s", "per wall-s",
               "x chunk by chunk (CPU) / x one batch (wall), per round"], rows),
        "",
        f"One evaluation is {robot_steps:,} robot-steps: the in-process batch is "
        f"{num(statistics.median(cpu[batch]) * robot_steps)} robot-steps per CPU-s. "
        f"1-min load average during the rounds: "
        f"{min(loads):.1f}-{max(loads):.1f} on {os.cpu_count()} CPUs.",
    ]
    return "\n".join(body)


def against_the_start(quick: bool = False, population: int = 40, steps: int | None = None,
                      rounds: int | None = None) -> str | None:
    """The issue's 10x: :data:`ISSUE_START`'s code against today's, same settings, same
    rounds (the past commit first in each), per CPU-second; None where that commit
    cannot be checked out (a shallow clone), so that a report keeps the last table."""
    steps = steps or (100 if quick else SHIPPED_THEN["steps"])
    rounds = rounds or (2 if quick else 7)  # single generations vary by a third
    params = {**SHIPPED_THEN, "steps": steps}
    task = AvoidObstacle(**params)
    kinematic = AvoidObstacle(**params, physics="kinematic")
    genomes = task.random_genomes(np.random.default_rng(0), population)
    past_name = f"main on the issue's day ({ISSUE_START}), chunk by chunk (peer)"
    contenders = {
        "now, chunk by chunk": ChunkByChunk(task),
        "now, one batch (`cambrain evolve`)": task,
        "now, one batch, physics = kinematic": kinematic,
    }
    cpu = {name: [] for name in [past_name, *contenders]}
    worker = Path(__file__).with_name("evolve_worker.py")
    try:
        with PastCommit(ISSUE_START, worker) as past, tempfile.TemporaryDirectory() as tmp, \
                make_executor() as inline:
            saved = str(Path(tmp) / "genomes.npy")
            np.save(saved, genomes)
            for r in range(rounds + 1):  # round 0 warms every contender up
                answer = past.ask({"ask": "generation", "genomes": saved, "seed": r,
                                   "chunk": 8, "params": params})
                if r:
                    cpu[past_name].append(population / answer["cpu"])
                for name, t in contenders.items():
                    c0 = time.process_time()
                    fitness = evaluate_population(t, genomes, r, 8, inline)
                    c = time.process_time() - c0
                    if t is not kinematic and not np.array_equal(fitness, answer["fitness"]):
                        raise AssertionError(f"{name} gave other fitness values than "
                                             f"{ISSUE_START}")
                    if r:
                        cpu[name].append(population / c)
    except Unavailable as exc:
        print(f"against the issue's start: not measured here ({exc})", file=sys.stderr)
        return None
    rows = [[name, span(rates, num),
             span([b / a for a, b in zip(cpu[past_name], rates, strict=True)], ratio)]
            for name, rates in cpu.items()]
    return "\n".join([
        f"Against the issue's start: one generation of `avoid_obstacle` at the settings "
        f"shipped on the issue's day (population {population}, chunks of 8, "
        f"{task.starts} starts x {steps} steps, the built-in training room, deterministic "
        f"coding, no mirror, no motion noise) per contender and round, {rounds} rounds "
        f"after a warm-up, {ISSUE_START}'s code in its own process (its CPU time only). "
        f"Today's chipmunk contenders give {ISSUE_START}'s fitness values bit for bit "
        f"(checked): the same population for the same seed.",
        "",
        table(["contender", "evaluations per CPU-s", f"x {ISSUE_START}, per round"], rows),
    ])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--population", type=int, default=40)
    p.add_argument("--steps", type=int)
    p.add_argument("--rounds", type=int)
    args = p.parse_args()
    print(report(args.quick, args.population, args.steps, args.rounds))
    start = against_the_start(args.quick, args.population, args.steps, args.rounds)
    if start is not None:
        print(f"\n{start}")


if __name__ == "__main__":
    main()
