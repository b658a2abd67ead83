"""Runs ``cambrain`` as a user would (a subprocess) and judges its answer to hostile input.

A clean refusal is exit status 2 with one to three lines on stderr that name what was
wrong, no traceback, within :data:`SECONDS` and :data:`PEAK_MIB`: the issue's bar for every
bad input. The child's peak memory comes from ``wait4``'s rusage, so it is the child's
own, not the test process's; an address-space cap far above the bar keeps a runaway case
from taking the machine down with it.
"""

from __future__ import annotations

import contextlib
import os
import resource
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import pytest

SECONDS = 10.0
PEAK_MIB = 1024.0
_ADDRESS_SPACE_CAP = 8 * 2**30  # bytes; a guard only, the bar is PEAK_MIB of resident memory


@dataclass(frozen=True)
class HostileCase:
    """One named hostile case. ``files`` are written into a fresh folder (the working
    directory of the command); ``argv`` follows ``cambrain``; ``expect`` are fragments the
    refusal must contain (case-insensitive); ``code`` is the expected exit status."""

    name: str
    argv: tuple[str, ...]
    files: tuple[tuple[str, bytes | str], ...] = ()
    expect: tuple[str, ...] = ()
    code: int = 2
    stdin: bytes | None = None
    env: tuple[tuple[str, str], ...] = ()  # extra environment variables, e.g. PYTHONPATH

    def __str__(self) -> str:  # pytest ids
        return self.name


@dataclass(frozen=True)
class Answer:
    code: int
    stdout: str
    stderr: str
    seconds: float
    peak_mib: float

    def describe(self) -> str:
        return (f"exit {self.code} after {self.seconds:.1f} s, peak {self.peak_mib:.0f} MiB\n"
                f"--- stderr ---\n{self.stderr[-3000:]}\n--- stdout ---\n{self.stdout[-1500:]}")


def _limit_memory() -> None:  # runs in the child, before exec
    resource.setrlimit(resource.RLIMIT_AS, (_ADDRESS_SPACE_CAP, _ADDRESS_SPACE_CAP))


def cambrain(argv: Sequence[str], cwd: Path, *, timeout: float = SECONDS,
             stdin: bytes | None = None, env: dict[str, str] | None = None) -> Answer:
    """``python -m cambrain.cli ARGV`` in ``cwd``; killed (with its process group) at
    ``timeout`` seconds, which the caller sees as ``code == -9``."""
    extra = dict(env or {})
    if "PYTHONPATH" in extra and os.environ.get("PYTHONPATH"):
        # keep the tree under test importable behind the test's own folders (a worktree
        # exports PYTHONPATH=$PWD; without it the child would import another checkout)
        extra["PYTHONPATH"] = os.pathsep.join([extra["PYTHONPATH"], os.environ["PYTHONPATH"]])
    env = {**os.environ, "COLUMNS": "100", **extra}
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        start = time.monotonic()
        proc = subprocess.Popen([sys.executable, "-m", "cambrain.cli", *argv], cwd=cwd,
                                stdin=subprocess.PIPE if stdin is not None else subprocess.DEVNULL,
                                stdout=out, stderr=err, env=env, preexec_fn=_limit_memory,
                                start_new_session=True)
        if stdin is not None:
            try:
                proc.stdin.write(stdin)
                proc.stdin.close()
            except BrokenPipeError:
                pass
        status, usage = _wait(proc, timeout)
        seconds = time.monotonic() - start
        out.seek(0)
        err.seek(0)
        code = os.waitstatus_to_exitcode(status)
        return Answer(code, out.read().decode(errors="replace"),
                      err.read().decode(errors="replace"), seconds, usage.ru_maxrss / 1024)


def _wait(proc: subprocess.Popen, timeout: float) -> tuple[int, resource.struct_rusage]:
    deadline = time.monotonic() + timeout
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            proc.returncode = os.waitstatus_to_exitcode(status)
            return status, usage
        if time.monotonic() > deadline:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            _, status, usage = os.wait4(proc.pid, 0)
            proc.returncode = os.waitstatus_to_exitcode(status)
            return status, usage
        time.sleep(0.02)


def write_files(folder: Path, files: Sequence[tuple[str, bytes | str]]) -> None:
    for name, content in files:
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, str):
            path.write_text(content, encoding="utf-8")
        else:
            path.write_bytes(content)


def assert_refused(answer: Answer, *fragments: str, code: int = 2) -> None:
    """The bar: exit ``code``, 1-3 lines on stderr containing every fragment (any case),
    no traceback, within :data:`SECONDS` and :data:`PEAK_MIB`. A scenario with several
    problems may get more lines: one ``error:`` line each (``cambrain check`` reports every
    problem of a file at once), at most 51."""
    if answer.code == -signal.SIGKILL and answer.seconds >= SECONDS:
        pytest.fail(f"hung (killed after {SECONDS:.0f} s)\n{answer.describe()}")
    assert "Traceback" not in answer.stderr, answer.describe()
    assert answer.code == code, answer.describe()
    lines = [line for line in answer.stderr.splitlines() if line.strip()]
    several = 3 < len(lines) <= 51 and all(line.startswith("error: ") for line in lines)
    assert 1 <= len(lines) <= 3 or several, f"wanted 1-3 lines on stderr, or one 'error:' " \
        f"line per problem\n{answer.describe()}"
    text = answer.stderr.lower()
    for fragment in fragments:
        assert fragment.lower() in text, f"'{fragment}' not in the message\n{answer.describe()}"
    assert answer.seconds < SECONDS, answer.describe()
    assert answer.peak_mib < PEAK_MIB, answer.describe()


def run_case(case: HostileCase, tmp_path: Path) -> Answer:
    """Write the case's files, run it, and hold its answer to the bar."""
    write_files(tmp_path, case.files)
    answer = cambrain(case.argv, tmp_path, stdin=case.stdin, env=dict(case.env))
    assert_refused(answer, *case.expect, code=case.code)
    return answer
