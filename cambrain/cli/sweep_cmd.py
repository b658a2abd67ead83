"""``cambrain sweep SCENARIO --seeds A:B``: many runs over seeds and parameter values."""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import csv
import datetime
import itertools
import math
import os
import re
import sys
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import attrs
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from cambrain.core import (
    CambrainError,
    Scenario,
    build,
    default_registry,
    load_scenario,
    run_scenario,
)
from cambrain.core.atomic import atomic_open
from cambrain.core.executors import DASK_LOST_AFTER, InlineExecutor, make_executor
from cambrain.core.limits import InputRefused, check_text_depth
from cambrain.core.run import Terminated
from cambrain.core.validation import show

from .output import check_writable, console, err_console, print_json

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
                   help="CSV file with one row per run (default: results.csv; an existing "
                        "file is overwritten). Ctrl-C or SIGTERM stops the sweep and keeps "
                        "the finished runs (exit 130 or 143); rows not finished have "
                        "stop_reason 'not run', 'interrupted' or 'terminated'")
    p.add_argument("--json", action="store_true",
                   help="print the runs and the summary as JSON instead of a table")
    p.set_defaults(func=run)


#: The most runs one sweep may have (seeds x combinations of --set values): counted before
#: any run is enumerated, so ``--seeds 0:1000000000000`` is refused at once.
MAX_RUNS = 100_000


def check_run_count(seeds: range, grid: list[tuple[str, list[Any]]]) -> int:
    """The number of runs, or CambrainError if it is above :data:`MAX_RUNS`."""
    combos = math.prod(len(values) for _, values in grid)
    n = len(seeds) * combos
    if n > MAX_RUNS:
        raise CambrainError(f"sweep: {len(seeds):,} seeds x {combos:,} combinations of --set "
                            f"values = {n:,} runs; at most {MAX_RUNS:,} runs are allowed")
    return n


def parse_seeds(text: str) -> range:
    try:
        a, b = (int(x) for x in text.split(":"))
    except ValueError:
        raise CambrainError(f"--seeds must look like A:B (e.g. 0:20), got '{text}'") from None
    if not 0 <= a < b:
        raise CambrainError(f"--seeds {text}: need 0 <= A < B")
    return range(a, b)


_SEED_MESSAGE = ("--set '{item}': sweep sets scenario.seed itself; choose the seeds with "
                 "--seeds A:B")


def parse_grid(items: list[str]) -> list[tuple[str, list[tuple[str, str]]]]:
    """``key=v1,v2`` -> ``(key, [(label, override text), ...])`` for each --set.

    The right-hand side is read as the elements of a TOML array; if it is not valid TOML it
    is split on commas. The override text goes to the usual ``key=value`` override parsing;
    the label is what the CSV and the table show.
    """
    grid = []
    for item in items:
        if "=" not in item:
            raise CambrainError(f"--set '{item}' must look like key.path=v1,v2")
        key, text = item.split("=", 1)
        key = key.strip()
        if key in (k for k, _ in grid):
            raise CambrainError(f"--set {key}=... is given twice; list all its values in one "
                                f"--set")
        if key == "scenario.seed":
            raise CambrainError(_SEED_MESSAGE.format(item=item))
        try:
            check_text_depth(f"v = [{text}]", offset=len(key.split(".")) - 1)
        except InputRefused as exc:
            raise CambrainError(f"--set {show(key)}: the value {exc}") from None
        try:
            parsed = tomllib.loads(f"v = [{text}]")["v"]
        except tomllib.TOMLDecodeError:
            values = [(v.strip(), v.strip()) for v in text.split(",")]
        else:
            if key == "scenario" and any(isinstance(v, dict) and "seed" in v for v in parsed):
                raise CambrainError(_SEED_MESSAGE.format(item=item))
            values = [(v if isinstance(v, str) else toml_text(v), toml_text(v)) for v in parsed]
        if not values:
            raise CambrainError(f"--set '{item}' has no values")
        grid.append((key, values))
    return grid


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def toml_text(value: Any) -> str:
    """A value parsed from TOML, written back as TOML (inline form)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return repr(value) if math.isfinite(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, datetime.date | datetime.time):
        return value.isoformat()
    if isinstance(value, list):
        return "[" + ", ".join(toml_text(v) for v in value) + "]"
    if isinstance(value, dict):
        items = (f"{k if _BARE_KEY.fullmatch(k) else _toml_string(k)} = {toml_text(v)}"
                 for k, v in value.items())
        return "{" + ", ".join(items) + "}"
    raise TypeError(f"not a TOML value: {value!r}")  # pragma: no cover


def _toml_string(s: str) -> str:
    out = []
    for ch in s:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def one_run(scenario: Scenario) -> dict[str, Any]:
    """A single run, in whatever process the executor picked (no rerun logging)."""
    return run_scenario(scenario).to_dict()


@attrs.frozen
class Job:
    """One run of the sweep: the swept values (as labels), its seed and its scenario."""

    params: dict[str, str]
    seed: int
    scenario: Scenario


#: ``stop_reason`` of a CSV row whose run never started (the sweep was stopped first).
NOT_RUN = "not run"
#: Rows that are not finished runs: left out of the summary and of the failure count.
UNFINISHED = (NOT_RUN, "interrupted", "terminated")
EXIT_BY_STOP = {"interrupted": 130, "terminated": 143}


def run(args: argparse.Namespace) -> int:
    seeds = parse_seeds(args.seeds)
    grid = parse_grid(args.grid)
    keys = [k for k, _ in grid]
    if args.steps is not None and "scenario.max_steps" in keys:
        raise CambrainError("--steps sets scenario.max_steps for every run: sweep "
                            "scenario.max_steps without --steps")
    check_run_count(seeds, grid)
    out = check_writable(args.out, "--out")
    if same_file(out, Path(args.scenario)):
        raise CambrainError(f"--out {args.out}: is the scenario file itself; choose another "
                            "--out")
    jobs = _jobs(args, grid, seeds)
    rows: list[dict[str, Any] | None] = [None] * len(jobs)
    show = not args.json and sys.stderr.isatty()
    stopped = None
    try:  # leaving the executor by an exception cancels what is queued, kills the workers
        with make_executor(args.workers, args.dask, lost_after=args.dask_timeout) as ex, \
                Progress(
                TextColumn("[bold]sweep[/bold]"), BarColumn(), MofNCompleteColumn(),
                TimeElapsedColumn(), console=err_console, disable=not show) as progress:
            bar = progress.add_task("runs", total=len(jobs))
            _collect(ex, jobs, rows, lambda: progress.advance(bar))
    except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM: keep what is done
        stopped = "terminated" if isinstance(exc, Terminated) else "interrupted"
    done = [row if row is not None else {**job.params, "seed": job.seed, "stop_reason": NOT_RUN}
            for job, row in zip(jobs, rows, strict=True)]
    _write_csv(out, done)
    finished = [r for r in done if r.get("stop_reason") not in UNFINISHED]
    summary = _summarise(finished, keys)
    if args.json:
        print_json({"runs": done, "summary": summary, "csv": args.out, "stopped": stopped})
    else:
        _print_table(args, keys, summary)
        console.print(escape(f"{len(done)} runs written to {args.out}"))
    code = _warn_failures(finished, keys)
    if stopped is not None:
        print(f"{stopped}: {len(finished)} of {len(done)} runs finished; {args.out} has "
              f"every row, those not finished with stop_reason "
              f"'{NOT_RUN}' or '{stopped}'", file=sys.stderr)
        return EXIT_BY_STOP[stopped]
    return code


def same_file(a: Path, b: Path) -> bool:
    """``a`` and ``b`` name one file (by inode if both exist, else by resolved path)."""
    try:
        return (a.exists() and b.exists() and os.path.samefile(a, b)) or \
            a.resolve() == b.resolve()
    except OSError:
        return False


def _jobs(args: argparse.Namespace, grid: list, seeds: range) -> list[Job]:
    """Every run of the sweep; bad input fails here, before any run: each combination of
    values is built once."""
    last = [] if args.steps is None else [f"scenario.max_steps={args.steps}"]  # wins
    combos = list(itertools.product(*[[(k, v) for v in vs] for k, vs in grid])) or [()]
    registry = default_registry()
    jobs = []
    for combo in combos:
        params = {k: label for k, (label, _) in combo}
        settings = [f"{k}={text}" for k, (_, text) in combo]
        scenario = load_scenario(args.scenario, [*settings, *last], registry=registry)
        build(scenario, registry)
        jobs += [Job(params, seed, scenario.with_overrides({"scenario.seed": seed}))
                 for seed in seeds]
    return jobs


def _collect(ex: cf.Executor, jobs: list[Job], rows: list[dict[str, Any] | None],
             advance: Callable[[], None]) -> None:
    """Fill ``rows`` (in job order) as runs finish; a run stopped by a signal stops the
    sweep (raises KeyboardInterrupt or Terminated) with the rows so far kept."""
    def settle(i: int, future: cf.Future) -> None:
        rows[i] = _row(jobs[i], future)
        advance()
        reason = rows[i].get("stop_reason")
        if reason == "terminated":
            raise Terminated()
        if reason == "interrupted":
            raise KeyboardInterrupt()

    if isinstance(ex, InlineExecutor):  # it runs at submit: one at a time, to stop between
        for i, job in enumerate(jobs):
            settle(i, ex.submit(one_run, job.scenario))
        return
    futures = {ex.submit(one_run, job.scenario): i for i, job in enumerate(jobs)}
    for future in cf.as_completed(futures):
        settle(futures[future], future)


def _row(job: Job, future: cf.Future) -> dict[str, Any]:
    """A CSV row: the swept values and the seed, then the result's fields (a result field
    never hides a swept value). A run whose worker failed is a failed run."""
    try:
        result = future.result()
    except Exception as exc:
        result = {"stop_reason": "error", "error": f"{type(exc).__name__}: {exc}"}
    row: dict[str, Any] = {**job.params, "seed": job.seed}
    row.update((k, v) for k, v in _flat(result).items() if k not in row)
    return row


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


def _warn_failures(rows: list[dict[str, Any]], keys: list[str]) -> int:
    """One line on stderr about the first failed run, if any; the exit status (1 if any)."""
    failed = [r for r in rows if r.get("error")]
    if not failed:
        return 0
    first = failed[0]
    where = ", ".join([f"seed {first['seed']}", *(f"{k}={first[k]}" for k in keys)])
    message = " ".join(str(first["error"]).split())
    print(f"warning: {len(failed)} of {len(rows)} runs failed; first ({where}): {message}",
          file=sys.stderr)
    return 1


def _flat(result: dict[str, Any]) -> dict[str, Any]:
    out = {k: v for k, v in result.items() if k not in ("selections", "recording")}
    out.update({f"selected:{k}": v for k, v in result.get("selections", {}).items()})
    return out


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    """All rows at once, atomically: a reader (or a crash) sees the old file or the new."""
    ran_first = sorted(rows, key=lambda r: r.get("stop_reason") == NOT_RUN)  # stable
    fields = list(dict.fromkeys(k for r in ran_first for k in r))  # same order every time
    with atomic_open(path, "w") as f:
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)


def _summarise(rows: list[dict[str, Any]], keys: list[str]) -> list[dict[str, Any]]:
    """One entry per combination of values; a run that failed is counted in ``errors``,
    never as alive, and left out of the means (None when every run of a group failed)."""
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault(tuple(r.get(k) for k in keys), []).append(r)
    out = []
    for values, rs in groups.items():
        n = len(rs)
        done = [r for r in rs if not r.get("error")]  # a failed run's counts are cut short

        def mean(field: str, done: list = done) -> float | None:
            return sum(r[field] for r in done) / len(done) if done else None

        out.append({**dict(zip(keys, values, strict=True)), "runs": n, "errors": n - len(done),
                    "alive": sum(bool(r["alive"]) for r in done) / n,
                    "mean_steps": mean("steps"), "mean_recharges": mean("recharges"),
                    "mean_collisions": mean("collisions")})
    return out


def _cell(value: float | None, digits: int) -> str:
    return "-" if value is None else f"{value:.{digits}f}"
