"""The vector environment's two fleets, interleaved in one process: the batched Khepera
(one ``KheperaBatch`` of N robots, partial resets) against N single backends in lockstep.

``ScenarioVectorEnv`` on arenas/simple.toml, episodes ending at the first collision (so
robots are reset one by one while the others go on), random actions held for 10 steps;
robot-steps (env steps x N) per CPU-second. ``python -m benchmarks.bench_gym_vector``
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from benchmarks.harness import interleave, machine, num, ratio, ratios, span, stepping, table

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "arenas" / "simple.toml"


def vector_work(n: int, batched: bool):
    """A stepping closure for a vector env of ``n`` robots: 10 steps per call."""
    from cambrain.gym import ScenarioVectorEnv

    env = ScenarioVectorEnv(str(SCENARIO), num_envs=n, batched=batched,
                            terminate_when=["collided"], max_steps=1000)
    assert env.batched == batched
    env.reset(seed=0)
    rng = np.random.default_rng(1)
    actions = rng.uniform(-0.2, 1.0, (64, n, 2)).astype(np.float32)
    return stepping(env.step, actions, 10, 10.0 * n)


def report(quick: bool = False) -> str:
    rounds, budget = (3, 0.2) if quick else (7, 0.5)
    rows = []
    for n in (16, 64):
        res = interleave({"lockstep": vector_work(n, False), "batched": vector_work(n, True)},
                         rounds, budget)
        b, lock = res["batched"], res["lockstep"]
        rows.append([f"{n} envs", span(lock.cpu_rates, num), span(b.cpu_rates, num),
                     span(b.wall_rates, num), span(ratios(b, lock), ratio)])
    return "\n".join([
        f"Measured by `python -m benchmarks.bench_gym_vector`: {machine()}.", "",
        table(["ScenarioVectorEnv, simple.toml", "lockstep robot-steps per CPU-s",
               "batched per CPU-s", "batched per wall-s", "batched x lockstep (per round)"],
              rows)])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer, shorter rounds")
    print(report(ap.parse_args().quick))


if __name__ == "__main__":
    main()
