"""End to end: ``cambrain run <scenario> --no-rerun`` as a user runs it, in subprocesses.

Each round runs, back to back, every (tree, scenario) contender twice: a short run (its
CPU time is the start-up: imports, building, growing the modules, loading the compiled
kernels, plus a few steps) and a long one; steps per CPU-second after start-up are
``(long - short steps) / (long - short CPU)``. CPU time and peak memory are the child's
own (``RUSAGE_CHILDREN`` around it; the peak from its ``/proc/self/status`` at exit).
``--compare TREE`` adds another checkout (e.g. the main branch) as a contender, run with
``PYTHONPATH=TREE``, and checks that both print the same summary.

    python -m benchmarks.bench_run [--steps 20000] [--rounds 3] [--compare /path/to/tree]
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

from benchmarks.harness import machine, num, table

ROOT = Path(__file__).resolve().parents[1]
SHORT = 200


#: Runs the CLI as ``python -m cambrain.cli`` does and, at exit, reports the process's own
#: peak memory (VmHWM of /proc/self/status: per address space, so it starts afresh at
#: exec; ``ru_maxrss`` would include the benchmark's own size, inherited through fork).
PROBE = ("import atexit, runpy, sys\n"
         "def peak():\n"
         "    for line in open('/proc/self/status'):\n"
         "        if line.startswith('VmHWM:'):\n"
         "            print('PEAK_KB', line.split()[1], file=sys.stderr)\n"
         "atexit.register(peak)\n"
         "sys.argv = ['cambrain', *sys.argv[1:]]\n"
         "runpy.run_module('cambrain.cli', run_name='__main__')\n")


def run_cli(tree: Path, scenario: str, steps: int,
            extra: tuple[str, ...] = ()) -> tuple[float, float, float, str]:
    """(CPU s, wall s, peak MiB, stdout) of one ``cambrain run`` in a fresh interpreter;
    ``extra``: more command-line arguments (``--set KEY=VALUE``)."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    cmd = [sys.executable, "-c", PROBE, "run", str(tree / "arenas" / scenario),
           "--no-rerun", "--steps", str(steps), *extra]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    done = subprocess.run(cmd, env=env, cwd="/", capture_output=True, text=True)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)  # one child at a time: its own
    if done.returncode:
        raise RuntimeError(f"cambrain run {scenario} failed ({done.returncode}): "
                           f"{done.stderr[-500:]}")
    peak = next(int(line.split()[1]) for line in done.stderr.splitlines()
                if line.startswith("PEAK_KB"))
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall, peak / 1024.0, done.stdout


def measure(contenders: dict[str, tuple], steps: int, rounds: int) -> dict:
    """``contenders``: name -> (tree, scenario[, extra arguments])."""
    res = {k: {"rate": [], "startup": [], "startup_wall": [], "peak": [], "out": ""}
           for k in contenders}
    for _ in range(rounds):
        for key, (tree, scenario, *extra) in contenders.items():
            short_cpu, short_wall, _, _ = run_cli(tree, scenario, SHORT, *extra)
            long_cpu, _, peak, out = run_cli(tree, scenario, steps, *extra)
            rate = (steps - SHORT) / (long_cpu - short_cpu)
            r = res[key]
            r["rate"].append(rate)
            r["startup"].append(short_cpu - SHORT / rate)
            r["startup_wall"].append(short_wall)
            r["peak"].append(peak)
            r["out"] = out
    return res


def summary(out: str) -> str:
    """The run's result table (the lines that must not change), without timings."""
    return "\n".join(line for line in out.splitlines() if "│" in line)


def report(steps: int = 20000, rounds: int = 3, compare: Path | None = None) -> str:
    contenders = {"simple.toml (MASM + CoDi)": (ROOT, "simple.toml"),
                  "simple.toml, physics = kinematic": (
                      ROOT, "simple.toml", ("--set", "backend.physics=kinematic")),
                  "simple-programmed.toml (peer)": (ROOT, "simple-programmed.toml")}
    if compare is not None:
        contenders[f"simple.toml, {compare}"] = (compare, "simple.toml")
    res = measure(contenders, steps, rounds)
    rows = []
    for key, r in res.items():
        rows.append([key, f"{num(statistics.median(r['rate']))} ({num(min(r['rate']))}-"
                          f"{num(max(r['rate']))})",
                     f"{statistics.median(r['startup']):.2f}",
                     f"{statistics.median(r['startup_wall']):.2f}",
                     f"{max(r['peak']):.0f}"])
    lines = [f"Measured by `python -m benchmarks.bench_run --steps {steps}`: {machine()}.", "",
             table(["`cambrain run ... --no-rerun`", f"steps per CPU-s after start-up "
                    f"({steps:,} steps)", "start-up, CPU s", f"{SHORT} steps, wall s",
                    "peak memory, MiB"], rows)]
    default = summary(res["simple.toml (MASM + CoDi)"]["out"])
    same = summary(res["simple.toml, physics = kinematic"]["out"]) == default
    lines += ["", f"The {steps:,}-step summaries on the two physics engines are "
                  f"{'identical' if same else 'different'} (simple.toml's robot never "
                  f"touches a wall, and in free space the engines agree to rounding)."]
    if compare is not None:
        same = summary(res[f"simple.toml, {compare}"]["out"]) == default
        lines += ["", f"The {steps:,}-step summaries of both trees are "
                      f"{'identical' if same else 'DIFFERENT'}."]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--compare", type=Path, help="another checkout to run beside this one")
    args = ap.parse_args()
    print(report(args.steps, args.rounds, args.compare))


if __name__ == "__main__":
    main()
