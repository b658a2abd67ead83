"""How good is a module on its own? Run it alone from many start poses, batched.

Used for the figures in docs/codi.md (``python -m cambrain.plugins.codi.assess``) and by
the tests: the evolved ``avoid_obstacle`` against the Braitenberg baseline and a random
chromosome in ``arenas/chaotic.toml``; ``follow_light`` by how often it reaches the
recharge area.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path

import attrs
import numpy as np

from cambrain.core import Arena, Percept, default_registry, load_scenario
from cambrain.plugins.khepera import KheperaBatch, Noise, random_free_poses

from .chromosome import random_chromosomes
from .controller import Controller
from .module_file import ModuleFile, load_shipped
from .tasks import floreano_mondada

#: readings (ir [N, 8], light [N, 8], battery placeholder) -> wheel speeds [N, 2]
Policy = Callable[[np.ndarray, np.ndarray], np.ndarray]


@attrs.frozen
class Assessment:
    name: str
    robots: int
    steps: int
    collision_rate: float      # fraction of robot-steps in contact with a wall or obstacle
    collisions_per_1000: float  # contact onsets per 1000 steps per robot
    mean_speed: float          # mm/s, forward
    reached: float             # fraction of robots that came within ``reach_radius`` of the lamp
    fitness: float             # Floreano-Mondada fitness, mean over robot-steps


def codi_policy(module: ModuleFile, n: int, max_speed: float = 80.0) -> Policy:
    ctl = Controller.for_module(module, copies=n, max_speed=max_speed)
    ctl.reset(np.random.default_rng(0))
    return lambda ir, light: ctl.act(ctl.io.pick(ir, light))


def module_policy(make: Callable[[], object], n: int) -> Policy:
    """A per-robot programmed module (e.g. the Braitenberg baselines) over a batch."""
    modules = [make() for _ in range(n)]
    for m in modules:
        m.reset(np.random.default_rng(0))

    def act(ir: np.ndarray, light: np.ndarray) -> np.ndarray:
        out = np.empty((n, 2))
        for i, m in enumerate(modules):
            c = m.act(Percept(readings={"ir": ir[i], "light": light[i]}, battery=1.0,
                              battery_max=1.0))
            out[i] = (c.left, c.right)
        return out

    return act


def random_codi(like: ModuleFile, n: int, seed: int = 0) -> Policy:
    """A random chromosome of the same shape and density as ``like`` (the null model)."""
    density = float(like.chromosome.seed.mean())
    chrom = random_chromosomes(np.random.default_rng(seed), 1, like.chromosome.space,
                               neuron_density=max(density, 0.01))
    return codi_policy(attrs.evolve(like, chromosome=chrom), n)


def assess(name: str, policy: Policy, arena: Arena, poses: np.ndarray, steps: int,
           seed: int = 0, reach_radius: float = 150.0, max_speed: float = 80.0) -> Assessment:
    n = len(poses)
    batch = KheperaBatch(arena, n, noise=Noise(), max_speed=max_speed, seed=seed)
    obs = batch.reset(poses)
    contact = onsets = 0
    was = np.zeros(n, bool)
    reached = np.zeros(n, bool)
    speed = fitness = 0.0
    for _ in range(steps):
        obs = batch.step(np.clip(policy(obs.ir, obs.light), -max_speed, max_speed))
        contact += int(obs.collided.sum())
        onsets += int((obs.collided & ~was).sum())
        was = obs.collided
        reached |= obs.distance_to_light < reach_radius
        speed += float(np.clip(obs.wheel_speeds.mean(axis=1), 0, max_speed).mean())
        fitness += float(floreano_mondada(obs.wheel_speeds, obs.ir, max_speed).mean())
    return Assessment(name, n, steps, contact / (n * steps), 1000 * onsets / (n * steps),
                      speed / steps, float(reached.mean()), fitness / steps)


def start_poses(arena: Arena, n: int, seed: int) -> np.ndarray:
    return random_free_poses(arena, n, np.random.default_rng(seed), clearance=20.0)


def main(argv: list[str] | None = None) -> None:
    registry = default_registry()  # the baselines come from the programmed plugin
    AvoidObstacle = registry.factory("behaviors", "avoid_obstacle")
    FollowLight = registry.factory("behaviors", "follow_light")
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--robots", type=int, default=20)
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--arenas", default=str(Path(__file__).parents[3] / "arenas"))
    args = p.parse_args(argv)
    chaotic = load_scenario(Path(args.arenas) / "chaotic.toml").arena
    simple = load_scenario(Path(args.arenas) / "simple.toml").arena
    avoid, light = load_shipped("avoid_obstacle"), load_shipped("follow_light")
    n = args.robots
    rows = []
    poses = start_poses(chaotic, n, args.seed)
    rows += [assess("avoid_obstacle: evolved CoDi", codi_policy(avoid, n), chaotic, poses,
                    args.steps, args.seed),
             assess("avoid_obstacle: Braitenberg", module_policy(AvoidObstacle, n), chaotic,
                    poses, args.steps, args.seed),
             assess("avoid_obstacle: random CoDi", random_codi(avoid, n, args.seed), chaotic,
                    poses, args.steps, args.seed)]
    lamp = simple.lamps[0]
    cand = start_poses(simple, 20 * n, args.seed)
    d = np.hypot(cand[:, 0] - lamp.x, cand[:, 1] - lamp.y)
    lposes = cand[(d > 250) & (d < lamp.reach)][:n]
    rows += [assess("follow_light: evolved CoDi", codi_policy(light, n), simple, lposes,
                    args.steps, args.seed),
             assess("follow_light: Braitenberg", module_policy(FollowLight, n), simple, lposes,
                    args.steps, args.seed),
             assess("follow_light: random CoDi", random_codi(light, n, args.seed), simple,
                    lposes, args.steps, args.seed)]
    print("| module | robots x steps | collision rate | collisions / 1000 steps | "
          "forward speed (mm/s) | reached the lamp | F&M fitness |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r.name} | {r.robots} x {r.steps} | {r.collision_rate:.3f} | "
              f"{r.collisions_per_1000:.2f} | {r.mean_speed:.1f} | {100 * r.reached:.0f} % | "
              f"{r.fitness:.3f} |")


if __name__ == "__main__":
    main()
