"""Khepera simulator throughput beside its peers, interleaved in one process.

One robot in the arena of arenas/simple.toml (8 IR sensors x 3 rays, 8 light sensors,
noise as in the scenario, 8 physics substeps, random wheel commands held for 10 steps):

* ``KheperaBackend`` (full Percept, battery, regions: what a run steps), with the compiled
  sensing (as a run with CoDi modules or MASM has it from its first step), on chipmunk
  (the default) and on the kinematic engine (``physics = "kinematic"``);
* ``KheperaBatch`` n=1 with the compiled sensing and with the numpy sensing engine (the
  kernels' reference; the difference is what the kernels bought);
* a plain Python loop over pymunk with the same rays, light law and substeps
  (:mod:`benchmarks.peers`).

Batches of 10, 100 and 1000 robots (robot-steps per second): chipmunk and the kinematic
engine with the compiled sensing, and chipmunk with numpy sensing (the kernels'
reference); kheperax (JAX) cannot run here and is quoted. ``python -m benchmarks.bench_khepera``
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from benchmarks.harness import interleave, machine, num, ratio, ratios, span, stepping, table
from benchmarks.peers import PlainPymunkRobot
from cambrain.core import MotorCommand, load_scenario
from cambrain.plugins.khepera import KheperaBackend, KheperaBatch, random_free_poses
from cambrain.plugins.khepera.sensing import NumpySensing

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "arenas" / "simple.toml"
#: issue 11, measured by an earlier session on a machine of this kind (JAX on CPU);
#: kheperax is not installed here. Robot-steps per CPU-second at 100 and 1000 robots.
KHEPERAX_CPU = {100: 1.5e5, 1000: 1.9e5}
KHEPERAX_SOURCE = ("kheperax 0.2.0 (JAX, CPU), as measured for issue 11 on a 2-core "
                   "machine of this kind; not installed here")


def scenario():
    return load_scenario(SCENARIO)


def batch_work(n: int, numpy_sensing: bool = False, arena=None, seed: int = 0,
               physics: str = "chipmunk"):
    """A stepping closure for a batch of ``n`` robots: 10 steps per call."""
    sc = scenario()
    arena = arena or sc.arena
    batch = KheperaBatch(arena, n, dt=sc.dt, noise=sc.backend.params.get("noise"), seed=seed,
                         physics=physics)
    if numpy_sensing:
        batch.sensing = NumpySensing(batch.world, batch.ir_model)
    else:  # the kernels from the first step (by default one robot starts on numpy)
        batch.sensing.compiled = True
    rng = np.random.default_rng(1)
    batch.reset(random_free_poses(arena, n, np.random.default_rng(seed)))
    commands = rng.uniform(-80, 80, (64, n, 2))
    return stepping(batch.step, commands, 10, 10.0 * n)


def backend_work(physics: str = "chipmunk"):
    sc = scenario()
    backend = KheperaBackend(sc.arena, sc.robot, sc.dt, **sc.backend.params, physics=physics)
    backend.batch.sensing.compiled = True  # as in a run whose CoDi or MASM loaded numba
    backend.reset(0)
    rng = np.random.default_rng(1)
    commands = [MotorCommand(*rng.uniform(-80, 80, 2)) for _ in range(64)]
    return stepping(backend.step, commands, 10, 10.0)


def plain_work():
    sc = scenario()
    start = random_free_poses(sc.arena, 1, np.random.default_rng(0))[0]
    robot = PlainPymunkRobot(sc.arena, tuple(start), dt=sc.dt, substeps=8)
    rng = np.random.default_rng(1)
    commands = rng.uniform(-80, 80, (64, 2)).tolist()
    state = {"k": 0}

    def work() -> float:
        left, right = commands[state["k"] % 64]
        state["k"] += 1
        for _ in range(10):
            robot.step(left, right)
        return 10.0

    return work


def one_robot(rounds: int, budget: float) -> str:
    res = interleave({"plain": plain_work(), "backend": backend_work(),
                      "kinematic": backend_work("kinematic"),
                      "batch": batch_work(1), "batch_numpy": batch_work(1, True)},
                     rounds, budget)
    plain = res["plain"]
    rows = []
    for key, label in [("backend", "`KheperaBackend` (what a run steps)"),
                       ("kinematic", "`KheperaBackend`, physics = kinematic"),
                       ("batch", "`KheperaBatch` n=1, compiled sensing"),
                       ("batch_numpy", "`KheperaBatch` n=1, numpy sensing (reference)"),
                       ("plain", "plain pymunk loop (peer)")]:
        r = res[key]
        rows.append([label, span(r.cpu_rates, num), span(r.wall_rates, num),
                     span(ratios(r, plain), ratio)])
    return table(["one robot, simple.toml", "steps per CPU-s", "steps per wall-s",
                  "x plain pymunk loop (per round)"], rows)


def crowded_arena(boxes: int, seed: int = 0):
    """simple.toml's room with ``boxes`` random 40 x 40 mm boxes (obstacle scaling)."""
    from cambrain.core.arena import Arena, Box

    sc = scenario()
    rng = np.random.default_rng(seed)
    a = sc.arena
    obstacles = tuple(Box(float(x), float(y), 40.0, 40.0)
                      for x, y in rng.uniform(60.0, [a.width - 100.0, a.height - 100.0],
                                              (boxes, 2)))
    return Arena(a.width, a.height, obstacles, a.lamps)


def batches(sizes: list[int], rounds: int, budget: float) -> str:
    rows = []
    for n in sizes:
        res = interleave({"compiled": batch_work(n), "numpy": batch_work(n, True),
                          "kinematic": batch_work(n, physics="kinematic")}, rounds, budget)
        c, r, k = res["compiled"], res["numpy"], res["kinematic"]
        anchor = KHEPERAX_CPU.get(n)
        rows.append([f"{n} robots", span(c.cpu_rates, num), span(r.cpu_rates, num),
                     span(k.cpu_rates, num), span(k.wall_rates, num),
                     span(ratios(k, c), ratio),
                     "" if anchor is None else
                     f"{num(anchor)} ({c.cpu / anchor:.2f}x, {k.cpu / anchor:.2f}x)"])
    return table(["batch, simple.toml arena", "chipmunk, robot-steps per CPU-s",
                  "chipmunk, numpy sensing", "kinematic, per CPU-s", "kinematic, per wall-s",
                  "kinematic x chipmunk (per round)",
                  "kheperax per CPU-s, quoted (chipmunk x, kinematic x)"], rows)


def report(quick: bool = False) -> str:
    rounds, budget = (3, 0.15) if quick else (7, 0.4)
    parts = [f"Measured by `python -m benchmarks.bench_khepera`: {machine()}.", "",
             one_robot(rounds, budget), "",
             batches([10, 100] if quick else [10, 100, 1000], rounds, budget), "",
             f"kheperax: {KHEPERAX_SOURCE}."]
    return "\n".join(parts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer, shorter rounds")
    print(report(ap.parse_args().quick))


if __name__ == "__main__":
    main()
