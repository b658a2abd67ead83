"""Running a sweep: in-process, on a local process pool, or on a Dask cluster.

Rows come back in job order whatever the executor (runs are independent and seeded, so
they are the same rows too). While the sweep runs, its results file is rewritten (atomically)
every :data:`SAVE_EVERY` seconds or so with the rows finished so far, the others marked
``not run``; so a sweep killed outright (``kill -9``, a lost machine) leaves a file, and
``resume=True`` takes the finished runs from it and runs only the rest: the final file equals
an uninterrupted sweep's. Ctrl-C or SIGTERM (``KeyboardInterrupt``) stops the sweep and keeps
the finished rows.
"""

from __future__ import annotations

import concurrent.futures as cf
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import attrs

from cambrain.core.errors import CambrainError
from cambrain.core.executors import DASK_LOST_AFTER, InlineExecutor, make_executor
from cambrain.core.run import Terminated, run_scenario
from cambrain.core.scenario import Scenario

from .plan import Job, Sweep
from .results import flat_row, read_results, results_format, write_results
from .summary import summarise

if TYPE_CHECKING:
    from cambrain.core.registry import Registry

#: ``stop_reason`` of a row whose run never started (the sweep was stopped first).
NOT_RUN = "not run"
#: Rows that are not finished runs: left out of the summary and of the failure count.
UNFINISHED = (NOT_RUN, "interrupted", "terminated")
#: Seconds between rewrites of the results file while the sweep runs (at least; more when
#: a rewrite is slow, so that writing never takes more than a twentieth of the time).
SAVE_EVERY = 1.0

Row = dict[str, Any]


@attrs.frozen(eq=False)
class SweepResult:
    """A sweep's rows (one per run, in job order), and whether it was stopped."""

    sweep: Sweep
    rows: list[Row]
    stopped: str | None = None  # None, "interrupted" or "terminated"
    resumed: int = 0  # rows taken from the results file of an earlier, stopped sweep
    #: CPU seconds of the runs done by this call (each measured in the process that ran
    #: it: a pool's workers are not this process's children to ``getrusage``, they are
    #: the forkserver's); not in the rows, which must be the same on every executor
    cpu_seconds: float = 0.0

    @property
    def finished(self) -> list[Row]:
        return [r for r in self.rows if r.get("stop_reason") not in UNFINISHED]

    @property
    def failed(self) -> list[Row]:
        return [r for r in self.finished if r.get("error")]

    def summary(self) -> list[dict[str, Any]]:
        return summarise(self.finished, self.sweep.keys)


def one_run(scenario: Scenario) -> dict[str, Any]:
    """A single run, in whatever process the executor picked (no rerun logging)."""
    return run_scenario(scenario).to_dict()


def _timed_run(scenario: Scenario) -> tuple[dict[str, Any], float]:
    """:func:`one_run` and the CPU seconds it took in the process that ran it."""
    cpu = time.process_time()
    result = one_run(scenario)
    return result, time.process_time() - cpu


def run_sweep(sweep: Sweep, *, out: str | Path | None = None, resume: bool = False,
              workers: int | None = None, dask: str | None = None,
              dask_timeout: float = DASK_LOST_AFTER, registry: Registry | None = None,
              on_row: Callable[[Row], None] | None = None) -> SweepResult:
    """Run every job of ``sweep`` and write ``out`` (``.csv`` or ``.parquet``) if given.

    ``workers``: a local pool of that many processes; ``dask``: a scheduler's address;
    neither: in this process. ``resume``: the runs already finished in ``out`` are kept,
    not run again (a run that failed is run again). ``on_row`` is called with each row as
    its run finishes (and with each resumed row first), in this process.
    """
    if out is not None:
        results_format(out)
    jobs = sweep.jobs(registry)
    rows: list[Row | None] = [None] * len(jobs)
    resumed = _resume(Path(out), jobs, rows, sweep) if resume and out is not None else 0
    if on_row is not None:
        for row in rows:
            if row is not None:
                on_row(row)
    saver = _Saver(None if out is None else Path(out), jobs, rows, sweep.keys)
    stopped = None
    cpu = [0.0]

    def settled(i: int) -> None:
        saver.maybe()
        if on_row is not None:
            on_row(rows[i])

    try:  # leaving the executor by an exception cancels what is queued, kills the workers
        with make_executor(workers, dask, lost_after=dask_timeout) as ex:
            _collect(ex, jobs, rows, settled, cpu)
    except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM: keep what is done
        stopped = "terminated" if isinstance(exc, Terminated) else "interrupted"
    done = _materialise(jobs, rows)
    if out is not None:
        write_results(out, done, sweep.keys)
    return SweepResult(sweep, done, stopped, resumed, round(cpu[0], 3))


def _collect(ex: cf.Executor, jobs: list[Job], rows: list[Row | None],
             settled: Callable[[int], None], cpu: list[float]) -> None:
    """Fill ``rows`` (in job order) as runs finish, adding their CPU seconds to
    ``cpu[0]``; a run stopped by a signal stops the sweep (raises KeyboardInterrupt or
    Terminated) with the rows so far kept."""
    def settle(i: int, future: cf.Future) -> None:
        rows[i], seconds = _row(jobs[i], future)
        cpu[0] += seconds
        settled(i)
        reason = rows[i].get("stop_reason")
        if reason == "terminated":
            raise Terminated()
        if reason == "interrupted":
            raise KeyboardInterrupt()

    todo = [i for i, row in enumerate(rows) if row is None]
    if isinstance(ex, InlineExecutor):  # it runs at submit: one at a time, to stop between
        for i in todo:
            settle(i, ex.submit(_timed_run, jobs[i].scenario))
        return
    futures = {ex.submit(_timed_run, jobs[i].scenario): i for i in todo}
    for future in cf.as_completed(futures):
        settle(futures[future], future)


def _row(job: Job, future: cf.Future) -> tuple[Row, float]:
    """A run's row and CPU seconds; a run whose worker failed is a failed run."""
    try:
        result, seconds = future.result()
    except Exception as exc:
        result, seconds = {"stop_reason": "error", "error": f"{type(exc).__name__}: {exc}"}, 0.0
    return flat_row(job.params, job.seed, result), seconds


def _materialise(jobs: list[Job], rows: list[Row | None]) -> list[Row]:
    return [row if row is not None else {**job.params, "seed": job.seed, "stop_reason": NOT_RUN}
            for job, row in zip(jobs, rows, strict=True)]


class _Saver:
    """Rewrites the results file now and then while the sweep runs."""

    def __init__(self, out: Path | None, jobs: list[Job], rows: list[Row | None],
                 keys: tuple[str, ...]) -> None:
        self.out, self.jobs, self.rows, self.keys = out, jobs, rows, keys
        self.last, self.cost = time.monotonic(), 0.0

    def maybe(self) -> None:
        if self.out is None or time.monotonic() - self.last < max(SAVE_EVERY, 20 * self.cost):
            return
        start = time.monotonic()
        write_results(self.out, _materialise(self.jobs, self.rows), self.keys)
        self.last = time.monotonic()
        self.cost = self.last - start


def _resume(out: Path, jobs: list[Job], rows: list[Row | None], sweep: Sweep) -> int:
    """Put the finished runs of ``out`` (if it exists) into ``rows``; refuse a file made by
    another sweep (another scenario, values, seeds or steps). The number of rows taken."""
    if not out.exists():
        return 0
    index = {job.key: i for i, job in enumerate(jobs)}
    taken = 0
    for line, row in enumerate(read_results(out, sweep.keys), start=2):
        reason = row.get("stop_reason")
        if reason in UNFINISHED or reason == "error":  # not run, or run again
            continue
        key = (tuple(row.get(k) for k in sweep.keys), row.get("seed"))
        i = index.get(key)
        where = ", ".join([f"seed {key[1]}",
                           *(f"{k}={v}" for k, v in zip(sweep.keys, key[0], strict=True))])
        if i is None:
            raise CambrainError(f"--resume {out}: row {line} ({where}) is not a run of this "
                                "sweep: the file was made by another sweep (other values, "
                                "seeds or --set keys); remove it or choose another --out")
        scenario = jobs[i].scenario
        if row.get("scenario") != scenario.name or (
                reason == "max_steps" and row.get("steps") != scenario.max_steps):
            raise CambrainError(f"--resume {out}: row {line} ({where}) was made with another "
                                f"scenario or --steps (scenario {row.get('scenario')!r}, "
                                f"{row.get('steps')} steps); remove it or choose another --out")
        if rows[i] is None:
            taken += 1
        rows[i] = row
    return taken
