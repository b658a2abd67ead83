"""CoDi cell updates per second: vectorised vs a plain per-cell Python reference.

Growth and signalling are timed separately, for a population of 1 and of 100, in 2-D and 3-D,
and set against the CAM-8 (about 2e8 cell updates/s) and the CAM-Brain Machine (about
1.3e11). One cell update = one cell of one module advanced by one CA step. Signalling is
timed with both engines where the gather one is chosen (small populations: a behaviour
module in a run), so the choice in ``cambrain.plugins.codi.gather.network`` can be checked.

    python benchmarks/bench_codi.py            # table
    python benchmarks/bench_codi.py --json     # machine-readable
    python benchmarks/bench_codi.py --quick    # fewer repetitions
    python benchmarks/bench_codi.py --crossover  # both engines, us per step, P = 1..64
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np

from cambrain.plugins.codi import GatherNetwork, IOMapping, Network, grow, random_chromosomes
from cambrain.plugins.codi.gather import network
from cambrain.plugins.codi.reference import ReferenceNetwork, grow_reference

CAM8 = 2e8
CBM = 1.3e11
CASES = [((12, 12), 1), ((32, 32), 1), ((32, 32), 100), ((12, 12, 12), 1), ((12, 12, 12), 100)]
DENSITY = 0.05


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def bench_case(space: tuple[int, ...], population: int, steps: int, repeat: int,
               ref_modules: int, ref_steps: int) -> list[dict]:
    rng = np.random.default_rng(0)
    io = IOMapping.default(space)
    chrom = random_chromosomes(rng, population, space, DENSITY)
    cells = int(np.prod(space))
    grown = grow(chrom, io)
    g_steps = int(grown.steps.max()) + 1  # the last step confirms the fixed point
    t_grow = best_of(lambda: grow(chrom, io), repeat)
    spikes = rng.random((steps, population, len(io.inputs))) < 0.3
    label = f"{'x'.join(map(str, space))} P={population}"
    rows = [
        {"case": label, "phase": "growth", "impl": "vectorised",
         "cell_updates_per_s": population * cells * g_steps / t_grow, "seconds": t_grow},
    ]
    engines = [("bit-packed", Network)]
    if isinstance(network(grown), GatherNetwork):  # time gather where it would be chosen
        engines.append(("gather", GatherNetwork))
    for impl, engine in engines:
        net = engine(grown)

        def signal(net=net) -> None:
            net.reset()
            net.step(steps, spikes)

        t_sig = best_of(signal, repeat)
        rows.append({"case": label, "phase": "signalling", "impl": impl,
                     "cell_updates_per_s": population * cells * steps / t_sig,
                     "seconds": t_sig})
    # the per-cell reference: same rules, a few modules (its rate does not depend on P)
    m = min(ref_modules, population)
    t = time.perf_counter()
    refs = [grow_reference(chrom.seed[i], chrom.mask[i], chrom.inhibitory[i], io)
            for i in range(m)]
    t_rgrow = time.perf_counter() - t
    r_steps = sum(int(grown.steps[i]) + 1 for i in range(m))
    t = time.perf_counter()
    for i, ref in enumerate(refs):
        rnet = ReferenceNetwork(ref, io)
        for k in range(ref_steps):
            rnet.step(list(spikes[k, i]))
    t_rsig = time.perf_counter() - t
    rows += [
        {"case": label, "phase": "growth", "impl": "reference",
         "cell_updates_per_s": cells * r_steps / t_rgrow, "seconds": t_rgrow},
        {"case": label, "phase": "signalling", "impl": "reference",
         "cell_updates_per_s": m * cells * ref_steps / t_rsig, "seconds": t_rsig},
    ]
    return rows


def crossover(repeat: int = 5) -> None:
    """Microseconds per signalling step of both engines, and which one ``network`` picks."""
    pops = (1, 2, 4, 8, 11, 12, 16, 64)
    print(f"{'space':<10}{'engine':<12}" + "".join(f"{'P=' + str(p):>9}" for p in pops))
    for space in [(12, 12), (32, 32), (12, 12, 12)]:
        rng = np.random.default_rng(0)
        io = IOMapping.default(space)
        times: dict[str, list[str]] = {"bit-packed": [], "gather": [], "picked": []}
        for population in pops:
            grown = grow(random_chromosomes(rng, population, space, DENSITY), io)
            spikes = rng.random((12, population, len(io.inputs))) < 0.3
            for impl, engine in (("bit-packed", Network), ("gather", GatherNetwork)):
                net = engine(grown)
                net.step(12, spikes)
                t = best_of(lambda net=net, spikes=spikes: net.step(12, spikes), repeat)
                times[impl].append(f"{1e6 * t / 12:9.0f}")
            picked = "gather" if isinstance(network(grown), GatherNetwork) else "packed"
            times["picked"].append(f"{picked:>9}")
        for impl, row in times.items():
            print(f"{'x'.join(map(str, space)):<10}{impl:<12}" + "".join(row))


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    ap.add_argument("--quick", action="store_true", help="fewer steps and repetitions")
    ap.add_argument("--crossover", action="store_true",
                    help="only the two signalling engines against the population size")
    args = ap.parse_args(argv)
    if args.crossover:
        crossover()
        return
    steps, repeat = (50, 2) if args.quick else (200, 5)
    rows = []
    for space, population in CASES:
        rows += bench_case(space, population, steps, repeat, ref_modules=1,
                           ref_steps=10 if args.quick else 20)
    speedups = {}
    for r in rows:
        key = (r["case"], r["phase"])
        speedups.setdefault(key, {})[r["impl"]] = r["cell_updates_per_s"]
    for r in rows:
        s = speedups[(r["case"], r["phase"])]
        r["vs_reference"] = r["cell_updates_per_s"] / s["reference"]
        r["vs_cam8"] = r["cell_updates_per_s"] / CAM8
        r["vs_cbm"] = r["cell_updates_per_s"] / CBM
    meta = {"machine": platform.machine(), "python": platform.python_version(),
            "numpy": np.__version__, "cpus": __import__("os").cpu_count(),
            "anchors": {"CAM-8": CAM8, "CAM-Brain Machine": CBM},
            "signalling_steps": steps, "neuron_density": DENSITY}
    if args.json:
        print(json.dumps({"meta": meta, "results": rows}, indent=2))
        return
    print(f"CoDi cell updates/s  (numpy {meta['numpy']}, {meta['cpus']} CPUs; "
          f"CAM-8 ~{CAM8:.0e}, CAM-Brain Machine ~{CBM:.1e})")
    head = f"{'case':<16}{'phase':<12}{'impl':<12}{'cell upd/s':>12}{'x ref':>10}" \
           f"{'x CAM-8':>10}{'x CBM':>10}"
    print(head)
    print("-" * len(head))
    for r in rows:
        print(f"{r['case']:<16}{r['phase']:<12}{r['impl']:<12}{r['cell_updates_per_s']:>12.3g}"
              f"{r['vs_reference']:>10.3g}{r['vs_cam8']:>10.3g}{r['vs_cbm']:>10.2g}")


if __name__ == "__main__":
    main()
