"""``cambrain sweep SCENARIO --seeds A:B``: many runs over seeds and parameter values."""

from __future__ import annotations

import argparse
import csv
import datetime
import itertools
import math
import re
import sys
import tomllib
from pathlib import Path
from typing import Any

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
from cambrain.core.executors import make_executor

from .output import console, err_console, print_json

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
    p.add_argument("--out", default="results.csv", metavar="FILE",
                   help="CSV file with one row per run (default: results.csv; an existing "
                        "file is overwritten)")
    p.add_argument("--json", action="store_true",
                   help="print the runs and the summary as JSON instead of a table")
    p.set_defaults(func=run)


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


def run(args: argparse.Namespace) -> int:
    seeds = parse_seeds(args.seeds)
    grid = parse_grid(args.grid)
    keys = [k for k, _ in grid]
    if args.steps is not None and "scenario.max_steps" in keys:
        raise CambrainError("--steps sets scenario.max_steps for every run: sweep "
                            "scenario.max_steps without --steps")
    last = [] if args.steps is None else [f"scenario.max_steps={args.steps}"]  # wins
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    combos = list(itertools.product(*[[(k, v) for v in vs] for k, vs in grid])) or [()]
    registry = default_registry()
    jobs = []
    for combo in combos:
        params = {k: label for k, (label, _) in combo}
        settings = [f"{k}={text}" for k, (_, text) in combo]
        # bad input fails here, before any run: every combination is built once
        scenario = load_scenario(args.scenario, [*settings, *last], registry=registry)
        build(scenario, registry)
        for seed in seeds:
            jobs.append((params, seed, scenario.with_overrides({"scenario.seed": seed})))
    rows = []
    show = not args.json and sys.stderr.isatty()
    with make_executor(args.workers, args.dask) as ex, Progress(
            TextColumn("[bold]sweep[/bold]"), BarColumn(), MofNCompleteColumn(),
            TimeElapsedColumn(), console=err_console, disable=not show) as progress:
        bar = progress.add_task("runs", total=len(jobs))
        futures = [ex.submit(one_run, scenario) for *_, scenario in jobs]
        for (params, seed, _), future in zip(jobs, futures, strict=True):
            result = future.result()
            row = {**params, "seed": seed}  # a result field never hides a swept value
            row.update((k, v) for k, v in _flat(result).items() if k not in row)
            rows.append(row)
            progress.advance(bar)
    _write_csv(Path(args.out), rows)
    summary = _summarise(rows, keys)
    if args.json:
        print_json({"runs": rows, "summary": summary, "csv": args.out})
        return _warn_failures(rows, keys)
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
    console.print(escape(f"{len(rows)} runs written to {args.out}"))
    return _warn_failures(rows, keys)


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
    out.update({f"selected:{k}": v for k, v in result["selections"].items()})
    return out


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fields = list(dict.fromkeys(k for r in rows for k in r))
    with path.open("w", newline="") as f:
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
