"""``cambrain sweep SCENARIO --seeds A:B``: many runs over seeds and parameter values.

Parsing and printing only: grid expansion, running, resuming, the results files and the
statistics are :mod:`cambrain.sweep`'s.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from cambrain.core import CambrainError, default_registry
from cambrain.core.executors import DASK_LOST_AFTER
from cambrain.sweep import (
    NOT_RUN,
    GridValue,
    Sweep,
    SweepResult,
    parse_grid,
    parse_seeds,
    results_format,
    run_sweep,
    toml_text,
)

from .output import check_writable, console, err_console, print_json

__all__ = ["add_parser", "parse_grid", "parse_seeds", "run", "same_file", "toml_text"]

SET_HELP = (
    "sweep KEY over several values (repeat --set for more keys; every combination is run "
    "with every seed). The values are read as the elements of a TOML array, so lists and "
    "inline tables work: arena.size=[800,800],[1200,1200] or "
    "'backend.noise={ir=0.1},{ir=0.2}'; if that is not valid TOML, the text is split on "
    "commas (arbiter.kind=masm,priority). Each value is then read like a 'cambrain run "
    "--set' value. scenario.seed cannot be swept: use --seeds.")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sweep", help="run a scenario over many seeds and parameter values",
                       description="Run a scenario once per seed and combination of --set "
                                   "values, write one CSV row per run and print a summary "
                                   "per combination. Exit status: 0 if every run "
                                   "finished, 1 if any run failed, 2 for bad input.")
    p.add_argument("scenario", help="scenario file (e.g. arenas/simple.toml)")
    p.add_argument("--seeds", required=True, metavar="A:B",
                   help="run seeds A, A+1, ..., B-1 (e.g. 0:20)")
    p.add_argument("--set", dest="grid", action="append", default=[], metavar="KEY=V1,V2",
                   help=SET_HELP)
    p.add_argument("--steps", type=int, metavar="N",
                   help="override scenario.max_steps for every run")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="N",
                       help="run on a local pool of N processes")
    where.add_argument("--dask", metavar="ADDRESS", help="run on a Dask cluster")
    p.add_argument("--dask-timeout", type=float, default=DASK_LOST_AFTER, metavar="SECONDS",
                   help="give up after this long without Dask workers or scheduler "
                        f"(default {DASK_LOST_AFTER:g}; an unreachable scheduler is "
                        "reported within 5 s)")
    p.add_argument("--out", default="results.csv", metavar="FILE",
                   help="results file with one row per run, CSV or Parquet by its suffix "
                        "(.csv, .parquet; default: results.csv; an existing file is "
                        "overwritten, unless --resume). It is rewritten every second or so "
                        "while the sweep runs. Ctrl-C or SIGTERM stops the sweep and keeps "
                        "the finished runs (exit 130 or 143); rows not finished have "
                        "stop_reason 'not run', 'interrupted' or 'terminated'")
    p.add_argument("--resume", action="store_true",
                   help="keep the finished runs already in --out (of this same sweep, "
                        "stopped or killed) and run only the others; the file ends as an "
                        "uninterrupted sweep's")
    p.add_argument("--json", action="store_true",
                   help="print the runs and the summary as JSON instead of a table")
    p.set_defaults(func=run)


EXIT_BY_STOP = {"interrupted": 130, "terminated": 143}


def _sweep(args: argparse.Namespace, seeds: range) -> Sweep:
    grid = [(key, [GridValue(label, text) for label, text in values])
            for key, values in parse_grid(args.grid)]
    sweep = Sweep(args.scenario, seeds, grid, args.steps)
    sweep.check()  # the keys and the run count, before any file is looked at
    return sweep


def run(args: argparse.Namespace) -> int:
    sweep = _sweep(args, parse_seeds(args.seeds))
    out = check_writable(args.out, "--out")
    if same_file(out, Path(args.scenario)):
        raise CambrainError(f"--out {args.out}: is the scenario file itself; choose another "
                            "--out")
    results_format(out)
    show = not args.json and sys.stderr.isatty()
    with Progress(TextColumn("[bold]sweep[/bold]"), BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), console=err_console, disable=not show) as progress:
        bar = progress.add_task("runs", total=sweep.count())
        result = run_sweep(sweep, out=out, resume=args.resume, workers=args.workers,
                           dask=args.dask, dask_timeout=args.dask_timeout,
                           registry=default_registry(),
                           on_row=lambda _: progress.advance(bar))
    _report(args, result)
    code = _warn_failures(result)
    if result.stopped is not None:
        print(f"{result.stopped}: {len(result.finished)} of {len(result.rows)} runs finished; "
              f"{args.out} has every row, those not finished with stop_reason "
              f"'{NOT_RUN}' or '{result.stopped}'", file=sys.stderr)
        return EXIT_BY_STOP[result.stopped]
    return code


def _report(args: argparse.Namespace, result: SweepResult) -> None:
    summary = result.summary()
    if args.json:
        print_json({"runs": result.rows, "summary": summary, "csv": args.out,
                    "out": args.out, "resumed": result.resumed, "stopped": result.stopped})
        return
    _print_table(args, list(result.sweep.keys), summary)
    if result.resumed:
        console.print(escape(f"{result.resumed} runs taken from {args.out} (--resume)"))
    console.print(escape(f"{len(result.rows)} runs written to {args.out}"))


def same_file(a: Path, b: Path) -> bool:
    """``a`` and ``b`` name one file (by inode if both exist, else by resolved path)."""
    try:
        return (a.exists() and b.exists() and os.path.samefile(a, b)) or \
            a.resolve() == b.resolve()
    except OSError:
        return False


def _print_table(args: argparse.Namespace, keys: list[str],
                 summary: list[dict[str, Any]]) -> None:
    t = Table(title=escape(f"sweep {args.scenario}, seeds {args.seeds}"))
    for col in [*keys, "runs", "errors", "alive", "mean steps", "mean recharges",
                "mean collisions"]:
        t.add_column(escape(col), justify="right")
    for s in summary:
        t.add_row(*[escape(str(s[k])) for k in keys], str(s["runs"]), str(s["errors"]),
                  f"{s['alive']:.0%}", _cell(s["mean_steps"], 0),
                  _cell(s["mean_recharges"], 1), _cell(s["mean_collisions"], 1),
                  style="red" if s["errors"] else None)
    console.print(t)


def _warn_failures(result: SweepResult) -> int:
    """One line on stderr about the first failed run, if any; the exit status (1 if any)."""
    failed, rows, keys = result.failed, result.finished, result.sweep.keys
    if not failed:
        return 0
    first = failed[0]
    where = ", ".join([f"seed {first['seed']}", *(f"{k}={first[k]}" for k in keys)])
    message = " ".join(str(first["error"]).split())
    print(f"warning: {len(failed)} of {len(rows)} runs failed; first ({where}): {message}",
          file=sys.stderr)
    return 1


def _cell(value: float | None, digits: int) -> str:
    return "-" if value is None else f"{value:.{digits}f}"
