"""How good is a module on its own? Run it alone from many start poses, batched.

Used for the figures in docs/codi.md (``python -m cambrain.plugins.codi.assess``) and by
the tests: the evolved ``avoid_obstacle`` against the Braitenberg baseline and a random
chromosome in ``arenas/chaotic.toml``; ``follow_light`` by how often it reaches the
recharge area.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping
from importlib import resources
from pathlib import Path

import attrs
import numpy as np

from cambrain.core import (
    Arena,
    BackendSpec,
    BuildContext,
    Percept,
    RobotSpec,
    default_registry,
    load_scenario,
)
from cambrain.core.batched import BatchedBackend, make_batched

from .chromosome import random_chromosomes
from .controller import Controller
from .mirror import Mirror
from .module_file import ModuleFile, load_shipped
from .tasks import floreano_mondada, proximity, wheel_speeds

#: named readings (each ``[N, ...]``) -> wheel speeds [N, 2]
Act = Callable[[Mapping[str, np.ndarray]], np.ndarray]
#: (the backend's spec, number of robots) -> an :data:`Act` driving that many robots
Policy = Callable[[BackendSpec, int], Act]
#: The scenarios of the figures in docs/codi.md, shipped with the package (their arenas
#: are those of ``arenas/chaotic.toml`` and ``arenas/simple.toml``; a test keeps them so).
ARENAS = "shipped/arenas"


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


def codi_policy(module: ModuleFile, seed: int = 0, mirror: bool = False) -> Policy:
    """A module file driving every robot (its wheel speeds at the backend's limit);
    ``mirror``: run as a scenario's ``mirror = true`` runs it (the arenas do)."""
    def make(spec: BackendSpec, n: int) -> Act:
        ctl = Controller.for_module(module, spec, copies=n)
        ctl.reset(np.random.default_rng(seed))
        if mirror:
            reflect = Mirror(ctl.reading.poses)
            return lambda readings: reflect.act(ctl, ctl.io.pick(readings))
        return lambda readings: ctl.act(ctl.io.pick(readings))

    return make


def module_policy(make_module: Callable[[], object]) -> Policy:
    """A per-robot programmed module (e.g. the Braitenberg baselines) over a batch, bound
    to the backend's spec as a scenario's build would."""
    def make(spec: BackendSpec, n: int) -> Act:
        context = BuildContext(arena=Arena(1000.0, 1000.0), robot=RobotSpec(0.0, 0.0, 0.0),
                               dt=0.1, seed=0, base_dir=Path.cwd(), spec=spec)
        modules = [make_module() for _ in range(n)]
        for m in modules:
            m.bind(context)
            m.reset(np.random.default_rng(0))

        def act(readings: Mapping[str, np.ndarray]) -> np.ndarray:
            out = np.empty((n, 2))
            for i, m in enumerate(modules):
                c = m.act(Percept(readings={k: v[i] for k, v in readings.items()},
                                  battery=1.0, battery_max=1.0))
                out[i] = (c.left, c.right)
            return out

        return act

    return make


def random_codi(like: ModuleFile, seed: int = 0, mirror: bool = False) -> Policy:
    """A random chromosome of the same shape and density as ``like`` (the null model)."""
    density = float(like.chromosome.seed.mean())
    chrom = random_chromosomes(np.random.default_rng(seed), 1, like.chromosome.space,
                               neuron_density=max(density, 0.01))
    return codi_policy(attrs.evolve(like, chromosome=chrom), mirror=mirror)


def batched(arena: Arena, seed: int = 0, backend: str = "khepera") -> BatchedBackend:
    """The batched backend the assessments drive, with its default noise and speed limit."""
    return make_batched(backend, arena=arena, seed=seed)


def assess(name: str, policy: Policy, arena: Arena, poses: np.ndarray, steps: int,
           seed: int = 0, reach_radius: float = 150.0,
           backend: str = "khepera") -> Assessment:
    n = len(poses)
    batch = batched(arena, seed, backend)
    spec = batch.spec()
    max_speed = spec.max_speed
    act = policy(spec, n)
    step = batch.reset(poses)
    contact = onsets = 0
    was = np.zeros(n, bool)
    reached = np.zeros(n, bool)
    speed = fitness = 0.0
    for _ in range(steps):
        step = batch.step(np.clip(act(step.readings), -max_speed, max_speed))
        collided = step.facts["collided"] > 0.0
        wheels = wheel_speeds(step)
        contact += int(collided.sum())
        onsets += int((collided & ~was).sum())
        was = collided
        reached |= step.facts["distance_to_light"] < reach_radius
        speed += float(np.clip(wheels.mean(axis=1), 0, max_speed).mean())
        fitness += float(floreano_mondada(wheels, proximity(step, spec), max_speed).mean())
    batch.close()
    return Assessment(name, n, steps, contact / (n * steps), 1000 * onsets / (n * steps),
                      speed / steps, float(reached.mean()), fitness / steps)


def start_poses(arena: Arena, n: int, seed: int, backend: str = "khepera") -> np.ndarray:
    return batched(arena, seed, backend).free_poses(n, np.random.default_rng(seed),
                                                    clearance=20.0)


def shipped_arena(name: str) -> Arena:
    """The arena of a scenario shipped for the assessment (``chaotic``, ``simple``)."""
    with resources.as_file(resources.files(__package__).joinpath(ARENAS, f"{name}.toml")) \
            as path:
        return load_scenario(path).arena


def main(argv: list[str] | None = None) -> None:
    registry = default_registry()  # the baselines come from the programmed plugin
    AvoidObstacle = registry.factory("behaviors", "avoid_obstacle")
    FollowLight = registry.factory("behaviors", "follow_light")
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--robots", type=int, default=20)
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--arenas", metavar="FOLDER",
                   help="take chaotic.toml and simple.toml from FOLDER (default: the copies "
                        "shipped with cambrain)")
    args = p.parse_args(argv)
    if args.arenas:
        chaotic = load_scenario(Path(args.arenas) / "chaotic.toml").arena
        simple = load_scenario(Path(args.arenas) / "simple.toml").arena
    else:
        chaotic, simple = shipped_arena("chaotic"), shipped_arena("simple")
    avoid, light = load_shipped("avoid_obstacle"), load_shipped("follow_light")
    n = args.robots
    rows = []
    poses = start_poses(chaotic, n, args.seed)
    rows += [assess("avoid_obstacle: evolved CoDi", codi_policy(avoid, mirror=True), chaotic,
                    poses,
                    args.steps, args.seed),
             assess("avoid_obstacle: Braitenberg", module_policy(AvoidObstacle), chaotic,
                    poses, args.steps, args.seed),
             assess("avoid_obstacle: random CoDi", random_codi(avoid, args.seed, mirror=True),
                    chaotic,
                    poses, args.steps, args.seed)]
    lamp = simple.lamps[0]
    cand = start_poses(simple, 20 * n, args.seed)
    d = np.hypot(cand[:, 0] - lamp.x, cand[:, 1] - lamp.y)
    lposes = cand[(d > 250) & (d < lamp.reach)][:n]
    rows += [assess("follow_light: evolved CoDi", codi_policy(light, mirror=True), simple,
                    lposes,
                    args.steps, args.seed),
             assess("follow_light: Braitenberg", module_policy(FollowLight), simple, lposes,
                    args.steps, args.seed),
             assess("follow_light: random CoDi", random_codi(light, args.seed, mirror=True),
                    simple,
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
