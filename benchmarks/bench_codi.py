"""CoDi signalling: cell updates per CPU-second, engines interleaved in one process.

One cell update = one cell of one module advanced one CA step. Single modules are what a
run steps (a behaviour: one 12 x 12 module, 16 signalling steps per control step, one call
each); batches are what evolution steps. Engines: the per-cell compiled kernel
(``CompiledNetwork``, picked by ``network()`` for up to 12 modules), the gather engine (its
numpy reference), the fused bit-packed kernel (``FusedNetwork``, 64 modules per word,
picked for more) and the numpy bit-packed engine (its reference).
The CAM-8 and the CAM-Brain Machine cannot run here and are quoted (DESIGN.md).

    python -m benchmarks.bench_codi [--quick]
    python -m benchmarks.bench_codi --crossover   # us per step, compiled vs packed
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from benchmarks.harness import interleave, machine, num, ratio, ratios, span, table
from cambrain.plugins.codi import GatherNetwork, IOMapping, Network, grow, random_chromosomes
from cambrain.plugins.codi.behavior import grow_module
from cambrain.plugins.codi.compiled import CompiledNetwork
from cambrain.plugins.codi.fused import FusedNetwork
from cambrain.plugins.codi.gather import network
from cambrain.plugins.codi.module_file import load_shipped

CAM8, CBM = 2e8, 1.3e11
ANCHORS = ("CAM-8 about 2e8 cell updates/s (MIT, 1990s hardware), CAM-Brain Machine about "
           "1.3e11 (FPGA, 1999), as DESIGN.md quotes them; neither can run here")
DENSITY = 0.05


def random_grown(space: tuple[int, ...], population: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    return grow(random_chromosomes(rng, population, space, DENSITY), IOMapping.default(space))


def signal_work(engine, grown, steps: int, seed: int = 1, threshold: int = 2):
    """``steps`` signalling steps per call (one call per control step in a run)."""
    net = engine(grown, threshold)
    rng = np.random.default_rng(seed)
    spikes = [rng.random((steps, grown.population, net.n_inputs)) < 0.3 for _ in range(8)]
    cells = grown.population * math.prod(grown.space)
    state = {"k": 0}

    def work() -> float:
        net.step(steps, spikes[state["k"] % 8])
        state["k"] += 1
        return float(steps * cells)

    return work


def single(rounds: int, budget: float) -> str:
    shipped = load_shipped("avoid_obstacle")
    cases = [("shipped `avoid_obstacle`, 12x12", grow_module(shipped), shipped.threshold),
             ("random 12x12", random_grown((12, 12), 1), 2),
             ("random 12x12x12", random_grown((12, 12, 12), 1), 2)]
    rows = []
    for label, grown, threshold in cases:
        for steps in (16, 200):
            res = interleave({
                "compiled": signal_work(CompiledNetwork, grown, steps, threshold=threshold),
                "gather": signal_work(GatherNetwork, grown, steps, threshold=threshold),
                "packed": signal_work(Network, grown, steps, threshold=threshold)},
                rounds, budget)
            c = res["compiled"]
            rows.append([f"{label}, {steps} steps a call", span(c.cpu_rates, num),
                         span(c.wall_rates, num), num(res["gather"].cpu),
                         num(res["packed"].cpu), span(ratios(c, res["gather"]), ratio),
                         f"{c.cpu / CAM8:.2f}"])
    return table(["one module", "compiled, per CPU-s", "compiled, per wall-s",
                  "gather (reference), per CPU-s", "bit-packed, per CPU-s",
                  "compiled x gather (per round)", "x CAM-8"], rows)


def batch(rounds: int, budget: float, population: int) -> str:
    rows = []
    for space in [(32, 32), (12, 12, 12)]:
        grown = random_grown(space, population)
        picked = type(network(grown)).__name__
        res = interleave({"fused": signal_work(FusedNetwork, grown, 50),
                          "packed": signal_work(Network, grown, 50),
                          "compiled": signal_work(CompiledNetwork, grown, 50)},
                         rounds, budget)
        f, p, c = res["fused"], res["packed"], res["compiled"]
        best = max(f.cpu, p.cpu, c.cpu)
        rows.append([f"{population} x {'x'.join(map(str, space))} ({picked} picked)",
                     span(f.cpu_rates, num), span(f.wall_rates, num), num(p.cpu), num(c.cpu),
                     span(ratios(f, p), ratio), f"{best / CAM8:.2f}", f"{best / CBM:.1e}"])
    return table(["batch, 50 steps a call", "fused bit-packed, per CPU-s", "per wall-s",
                  "numpy bit-packed (reference), per CPU-s", "per-cell compiled, per CPU-s",
                  "fused x numpy packed (per round)", "best x CAM-8", "best x CBM"], rows)


def crossover() -> None:
    """Microseconds per signalling step of the per-cell and the fused packed kernel, to
    place COMPILED_MAX_POPULATION."""
    for space in [(12, 12), (32, 32), (12, 12, 12)]:
        for population in [1, 4, 8, 12, 16, 32, 64]:
            grown = random_grown(space, population)
            line = []
            for engine in (CompiledNetwork, FusedNetwork):
                work = signal_work(engine, grown, 20)
                work()
                t = time.process_time()
                for _ in range(5):
                    work()
                line.append((time.process_time() - t) / 100 * 1e6)
            print(f"{space} P={population}: compiled {line[0]:.1f} us, fused {line[1]:.1f} us")


def control_step_work(name: str, how: str):
    """A run's control step of a shipped module (its own coding and steps per action, run
    mirrored as the shipped scenarios run it) on changing readings: ``how`` is "reading",
    ``Controller.act_reading`` (what a scenario's CoDi behaviour calls); "steps", the same
    work in three calls (``stimulus_one``, ``Mirror.flipped_one``, ``act_one``: what the
    behaviour called before); or "array", ``Mirror.act`` on the array path
    (``Controller.act`` for a population of 1: the reference)."""
    from cambrain.plugins.codi.controller import Controller
    from cambrain.plugins.codi.mirror import Mirror
    from cambrain.plugins.khepera.spec import khepera_spec

    module = load_shipped(name)
    reading = khepera_spec().reading(module.io.reading)
    ctl = Controller(grow_module(module), threshold=module.threshold, max_speed=80.0,
                     reading=reading)
    ctl.reset(np.random.default_rng(0))
    mirror = Mirror(reading.poses)
    rng = np.random.default_rng(1)
    rows = rng.integers(int(reading.low), int(reading.high) + 1, (64, 8))
    identity = np.arange(8)
    cells = math.prod(module.space) * module.io.steps_per_action
    state = {"k": 0}

    def work() -> float:
        values = rows[state["k"] % 64]
        state["k"] += 1
        if how == "reading":
            ctl.act_reading(values, identity, mirror)
        elif how == "steps":
            stimulus = ctl.stimulus_one(values)
            if mirror.flipped_one(stimulus):
                ctl.act_one(stimulus, mirror.perm)[::-1]
            else:
                ctl.act_one(stimulus, identity)
        else:
            mirror.act(ctl, values[None, :])
        return float(cells)

    return work


def control_steps(rounds: int, budget: float) -> str:
    rows = []
    for name in ("avoid_obstacle", "follow_light"):
        module = load_shipped(name)
        res = interleave({how: control_step_work(name, how)
                          for how in ("reading", "steps", "array")}, rounds, budget)
        c = res["reading"]
        rows.append([f"shipped `{name}` ({module.io.coding} coding, mirrored), "
                     f"{module.io.steps_per_action} steps", span(c.cpu_rates, num),
                     span(c.wall_rates, num), num(res["steps"].cpu), num(res["array"].cpu),
                     span(ratios(c, res["steps"]), ratio),
                     span(ratios(c, res["array"]), ratio), f"{c.cpu / CAM8:.2f}"])
    return table(["a run's control step, one module", "`act_reading`, per CPU-s",
                  "per wall-s", "in three calls (before), per CPU-s",
                  "array path, per CPU-s", "x three calls (per round)",
                  "x array path (per round)", "x CAM-8"], rows)


def report(quick: bool = False) -> str:
    rounds, budget = (3, 0.15) if quick else (7, 0.3)
    return "\n".join([f"Measured by `python -m benchmarks.bench_codi`: {machine()}. "
                      "Cell updates per second.", "", single(rounds, budget), "",
                      control_steps(rounds, budget), "",
                      batch(rounds, budget, 20 if quick else 100), "",
                      f"Anchors: {ANCHORS}."])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--crossover", action="store_true")
    args = ap.parse_args()
    if args.crossover:
        crossover()
    else:
        print(report(args.quick))


if __name__ == "__main__":
    main()
