"""Where work is done: in-process, a local process pool, or a Dask cluster.

All three are ``concurrent.futures.Executor``s, so the GA (and the sweep) do not know which
they have. Two failures are made loud here rather than silent:

- a pool worker dies with the main process: it waits in a thread for EOF on a pipe whose
  only write end the main process holds (see :func:`_worker_init`), then kills itself;
  the forkserver and the resource tracker exit once no worker is left. So ``kill -9`` of
  the main process leaves nothing behind within a second. Ctrl-C reaches only the main
  process, which then kills its workers;
- a Dask scheduler that cannot be reached within ``lost_after`` seconds is an error, and a
  cluster that has had no worker, or whose scheduler has not answered, for
  ``lost_after`` seconds fails every pending future with :class:`ClusterLost`, as does a
  lost scheduler connection (the client cancels its work then). The bound on noticing is
  ``lost_after`` plus about :data:`DASK_POLL` + :data:`DASK_ASK` seconds.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import logging
import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from multiprocessing.connection import Connection
from typing import Any

from .errors import CambrainError

#: Seconds without a Dask worker (or a scheduler's answer) before a run gives up.
DASK_LOST_AFTER = 30.0
DASK_POLL = 1.0  # seconds between looks at the cluster
DASK_ASK = 5.0  # seconds one look may wait for the scheduler
#: Seconds the first connection to a scheduler may take (at most the timeout given): an
#: address nothing answers at is reported within seconds, not after ``lost_after``.
DASK_CONNECT = 5.0
#: The largest ``--dask-timeout`` (seconds): an hour without a cluster is lost.
DASK_MAX_TIMEOUT = 3600.0


class ClusterLost(CambrainError):
    """The Dask cluster can no longer run the work: no workers, or no scheduler."""


class InlineExecutor(cf.Executor):
    """Runs each call at submit time in this process (no pickling, easy to debug)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._shutdown = False

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> cf.Future:
        with self._lock:
            if self._shutdown:
                raise RuntimeError("cannot submit after shutdown")
        future: cf.Future = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:  # the caller sees it on .result(), as with a pool
            future.set_exception(exc)
        return future

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        with self._lock:
            self._shutdown = True


@contextlib.contextmanager
def make_executor(workers: int | None = None, dask: str | None = None, *,
                  lost_after: float = DASK_LOST_AFTER) -> Iterator[cf.Executor]:
    """``workers``: a local process pool of that size; ``dask``: a scheduler address
    (``tcp://127.0.0.1:8786``); neither: in-process. Leaving the block normally waits for
    submitted work; leaving it by an exception (Ctrl-C, SIGTERM, an error) cancels the
    work not started and kills the pool's workers at once."""
    if workers is not None and dask is not None:
        raise CambrainError("choose either --workers or --dask, not both")
    if not 0 < lost_after <= DASK_MAX_TIMEOUT:  # checked with or without --dask
        raise CambrainError(f"--dask-timeout must be > 0 and at most {DASK_MAX_TIMEOUT:g} "
                            f"seconds, got {lost_after:g}")
    if dask is not None:
        with _dask_executor(dask, lost_after) as executor:
            yield executor
        return
    if workers is not None:
        with _process_pool(workers) as pool:
            yield pool
        return
    with InlineExecutor() as inline:
        yield inline


def parallelism(executor: cf.Executor) -> int | None:
    """How many submitted calls ``executor`` runs at once: 1 in-process, a process pool's
    size, a Dask cluster's worker threads now; None for any other executor (unknown)."""
    if isinstance(executor, InlineExecutor):
        return 1
    if isinstance(executor, cf.ProcessPoolExecutor):
        return executor._max_workers  # its size; not public, but stable since Python 3.2
    if isinstance(executor, DaskExecutor):
        return executor.threads()
    return None


# --- local process pool ---------------------------------------------------------------------
@contextlib.contextmanager
def _process_pool(workers: int) -> Iterator[cf.ProcessPoolExecutor]:
    if workers < 1:
        raise CambrainError(f"--workers must be >= 1, got {workers}")
    # forkserver: no inherited pymunk/threads state, cheaper than spawn for many tasks
    ctx = multiprocessing.get_context("forkserver")
    lifeline, keep = ctx.Pipe(duplex=False)  # only this process ever holds ``keep``
    pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                  initializer=_worker_init, initargs=(lifeline,))
    try:
        yield pool
    except BaseException:
        _kill_pool(pool)
        raise
    else:
        pool.shutdown(wait=True)
    finally:
        keep.close()
        lifeline.close()


def _kill_pool(pool: cf.ProcessPoolExecutor) -> None:
    """Stop now: running evaluations are pure computation, nothing is lost by a kill."""
    processes = list((getattr(pool, "_processes", None) or {}).values())  # no public API in 3.11
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        with contextlib.suppress(OSError, ValueError):
            process.kill()
    for process in processes:
        with contextlib.suppress(OSError, ValueError, AssertionError):
            process.join(timeout=5)


def _worker_init(lifeline: Connection) -> None:
    """First thing in every pool worker: die with the main process; leave Ctrl-C to it.

    Neither ``PR_SET_PDEATHSIG`` nor watching ``getppid()`` can do this: a worker's parent
    is the forkserver, and the forkserver outlives the main process for as long as any
    worker does (each worker holds its "alive" pipe). So the worker holds the read end of
    a pipe whose only write end is in the main process: the kernel closes that end when
    the main process dies, however it dies, and the read returns EOF.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_lifeline, args=(lifeline,), daemon=True,
                     name="cambrain-lifeline").start()


def _watch_lifeline(lifeline: Connection) -> None:
    with contextlib.suppress(EOFError, OSError):
        while True:
            lifeline.recv_bytes()  # nothing is ever sent; this waits for EOF
    os.kill(os.getpid(), signal.SIGKILL)


# --- Dask -----------------------------------------------------------------------------------
@contextlib.contextmanager
def _dask_executor(address: str, lost_after: float) -> Iterator[DaskExecutor]:
    from distributed import Client

    with _quiet("distributed"), _quiet("tornado"):  # ClusterLost says it once
        try:
            client = Client(address, timeout=min(lost_after, DASK_CONNECT))
        except (OSError, TimeoutError, ValueError) as exc:
            raise CambrainError(f"--dask {address}: cannot reach the scheduler: {exc}") from None
        executor = DaskExecutor(client, address, lost_after)
        try:
            yield executor
        except BaseException:
            executor.shutdown(wait=False, cancel_futures=True)
            raise
        else:
            executor.shutdown(wait=True)
        finally:
            with contextlib.suppress(Exception):
                client.close(timeout=5)


@contextlib.contextmanager
def _quiet(prefix: str) -> Iterator[None]:
    """Silence the loggers ``prefix`` and ``prefix.*`` (each has a level of its own) while
    the block runs: a lost cluster makes Dask log reconnection tracebacks. Loggers made
    later inherit the silence from their parent."""
    names = [prefix, *(n for n in logging.root.manager.loggerDict if n.startswith(prefix + "."))]
    loggers = [logging.getLogger(n) for n in names]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, level in zip(loggers, levels, strict=True):
            lg.setLevel(level)


class DaskExecutor(cf.Executor):
    """A Dask client's executor whose futures fail with :class:`ClusterLost` instead of
    waiting for ever when the cluster can no longer run them."""

    def __init__(self, client: Any, address: str, lost_after: float = DASK_LOST_AFTER) -> None:
        self._client, self._address, self._lost_after = client, address, lost_after
        self._inner = client.get_executor(pure=False)
        self._pending: set[cf.Future] = set()
        self._lock = threading.Lock()
        self._lost: str | None = None
        self._stop = threading.Event()
        self._watch = threading.Thread(target=self._watch_cluster, daemon=True,
                                       name="cambrain-dask-watch")
        self._watch.start()

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> cf.Future:
        with self._lock:
            if self._lost:
                raise ClusterLost(self._lost)
            outer: cf.Future = cf.Future()
            self._pending.add(outer)
        inner = self._inner.submit(fn, *args, **kwargs)
        inner.add_done_callback(lambda done: self._settle(outer, done))
        return outer

    def threads(self) -> int | None:
        """The cluster's worker threads now (None if the scheduler does not say)."""
        try:
            return sum(self._client.nthreads().values()) or None
        except Exception:  # a lost scheduler: submit says so
            return None

    def _settle(self, outer: cf.Future, inner: cf.Future) -> None:
        with self._lock:
            self._pending.discard(outer)
            if outer.done():
                return
            if inner.cancelled():  # the client cancels everything when the scheduler goes
                outer.set_exception(ClusterLost(
                    f"--dask {self._address}: lost the connection to the scheduler"))
            elif inner.exception() is not None:
                outer.set_exception(inner.exception())
            else:
                outer.set_result(inner.result())

    def _watch_cluster(self) -> None:
        since: float | None = None
        while not self._stop.wait(DASK_POLL):
            problem = self._problem()
            if problem is None:
                since = None
                continue
            since = time.monotonic() if since is None else since
            if time.monotonic() - since >= self._lost_after:
                self._fail(f"--dask {self._address}: {problem} for {self._lost_after:g} s; "
                           "giving up")
                return

    def _problem(self) -> str | None:
        """None if the cluster can run work now, else what is wrong."""
        if self._client.status != "running":
            return "no connection to the scheduler"
        try:
            info = self._client.sync(self._client.scheduler.identity, n_workers=0,
                                     callback_timeout=min(DASK_ASK, self._lost_after))
        except Exception:  # a timeout or a closed comm: the same answer
            return "no answer from the scheduler"
        if not info.get("n_workers"):
            return "no workers"
        return None

    def _fail(self, message: str) -> None:
        with self._lock:
            self._lost = message
            pending, self._pending = self._pending, set()
        for future in pending:
            with contextlib.suppress(cf.InvalidStateError):
                future.set_exception(ClusterLost(message))

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        """Stop watching; wait for the work, or cancel it (not if the cluster is lost:
        there is nobody left to tell)."""
        self._stop.set()
        if self._lost is None:
            with contextlib.suppress(Exception):
                self._inner.shutdown(wait=wait and not cancel_futures)
