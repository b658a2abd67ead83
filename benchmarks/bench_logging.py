"""Steps per second of arenas/simple.toml with and without rerun logging to a file.

The two are run alternately in one process (so both see the same machine load), several
times, and the medians are compared. Target: logging costs at most 50 % on top of the
unlogged run. ``python -m benchmarks.bench_logging [--steps 5000] [--repeats 5] [--json]``
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

from cambrain.core import load_scenario, run_scenario
from cambrain.plugins.rerun import RerunLogger

ROOT = Path(__file__).resolve().parent.parent
TARGET_OVERHEAD = 0.50


def timed_run(scenario, observers) -> float:
    start = time.perf_counter()
    result = run_scenario(scenario, observers=observers)
    elapsed = time.perf_counter() - start
    assert result.steps == scenario.max_steps, result
    return elapsed


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default=str(ROOT / "arenas" / "simple.toml"))
    p.add_argument("--steps", type=int, default=5000)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    scenario = load_scenario(args.scenario, [f"scenario.max_steps={args.steps}"])
    plain, logged = [], []
    with tempfile.TemporaryDirectory() as tmp:
        rrd = Path(tmp) / "bench.rrd"
        timed_run(scenario, [])  # warm-up: imports, caches
        for _ in range(args.repeats):
            plain.append(timed_run(scenario, []))
            logged.append(timed_run(scenario, [RerunLogger(str(rrd))]))
        size = rrd.stat().st_size
    t_plain, t_logged = statistics.median(plain), statistics.median(logged)
    overhead = t_logged / t_plain - 1.0
    report = {
        "scenario": scenario.name, "steps": args.steps, "repeats": args.repeats,
        "steps_per_s_unlogged": args.steps / t_plain,
        "steps_per_s_logged": args.steps / t_logged,
        "overhead": overhead, "target_overhead": TARGET_OVERHEAD,
        "logging_us_per_step": (t_logged - t_plain) / args.steps * 1e6,
        "recording_bytes": size,
    }
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print(f"{scenario.name}, {args.steps} steps, median of {args.repeats}:")
        print(f"  without logging  {report['steps_per_s_unlogged']:9.0f} steps/s")
        print(f"  rerun to a file  {report['steps_per_s_logged']:9.0f} steps/s")
        print(f"  overhead         {overhead:9.1%}  (target <= {TARGET_OVERHEAD:.0%}), "
              f"{report['logging_us_per_step']:.1f} us/step, recording {size / 1e6:.1f} MB")
    return 0 if overhead <= TARGET_OVERHEAD else 1


if __name__ == "__main__":
    sys.exit(main())
