"""``cambrain report [run|build|all]``: the results report (docs/results.md)."""

from __future__ import annotations

import argparse
from pathlib import Path

from cambrain.core import CambrainError

from .output import err_console


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "report", help="run the results report's sweeps and build docs/results.md",
        description="Run the cells of the report spec that have no results yet ('run'), "
                    "build the markdown and pictures from the results ('build', which never "
                    "runs a simulation), or both ('all', the default). A full report is "
                    "100 seeds x 20,000 steps per cell; --seeds and --steps scale it down "
                    "into a results folder of its own, and its markdown goes beside the "
                    "results instead of docs/results.md.")
    p.add_argument("action", nargs="?", choices=("run", "build", "all"), default="all")
    p.add_argument("--spec", default="reports/results.toml", metavar="TOML",
                   help="the cells to run (default: reports/results.toml)")
    p.add_argument("--seeds", type=int, metavar="N", help="seeds 1..N per cell (spec: 100)")
    p.add_argument("--steps", type=int, metavar="N", help="steps per run (spec: 20,000)")
    p.add_argument("--results", metavar="DIR",
                   help="results folder (default: runs/report/seeds<N>-steps<M>)")
    p.add_argument("--out", metavar="MD",
                   help="the markdown written by 'build' (default: docs/results.md for the "
                        "spec's seeds and steps and every cell, else <results>/results.md); "
                        "pictures go to results/ beside it")
    p.add_argument("--cells", metavar="ID,ID",
                   help="only these cells (comma-separated ids, e.g. simple.evolved.masm)")
    p.add_argument("--workers", type=int, metavar="N",
                   help="runs in parallel on N local processes")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from cambrain.report.build import build_report
    from cambrain.report.cells import load_spec, subset
    from cambrain.report.run import default_results, run_cells

    for flag in ("seeds", "steps", "workers"):
        value = getattr(args, flag)
        if value is not None and value < 1:
            raise CambrainError(f"--{flag} must be >= 1, got {value}")
    spec = load_spec(args.spec, seeds=args.seeds, steps=args.steps)
    spec = subset(spec, [c.strip() for c in args.cells.split(",")] if args.cells else None)
    results = Path(args.results) if args.results else default_results(spec)

    def say(text: str) -> None:
        err_console.print(text, markup=False, highlight=False)

    if args.action in ("run", "all"):
        counts = run_cells(spec, results, workers=args.workers, say=say)
        say(f"{counts['ran']} cells run, {counts['skipped']} already done, in {results}")
    if args.action in ("build", "all"):
        if not results.is_dir():
            raise CambrainError(f"--results {results}: no such folder; run "
                                f"'cambrain report run' first")
        whole = spec.full and not args.cells  # only the whole report replaces the docs'
        out = Path(args.out) if args.out else (Path("docs/results.md") if whole
                                               else results / "results.md")
        build_report(spec, results, out, say=say)
    return 0
