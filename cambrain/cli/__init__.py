"""The ``cambrain`` command: run, check, schema, evolve, sweep and list plugins.

Exit status: 0 done, 1 a run failed, 2 bad input (or a file that cannot be written),
130 Ctrl-C (SIGINT), 143 SIGTERM. Both signals stop a run after the step it is in, so its
summary is printed and its recording is complete up to that step; elsewhere (building, a
sweep waiting for its workers) they raise KeyboardInterrupt or ``Terminated``, which the
commands catch to keep what is done. A second signal raises at once.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import threading
import traceback
from collections.abc import Iterator, Sequence
from typing import Any, NoReturn

from cambrain.core import CambrainError, ScenarioError
from cambrain.core.run import Terminated, request_stop

from . import (
    check_cmd,
    emulate_cmd,
    evolve_cmd,
    plugins_cmd,
    report_cmd,
    run_cmd,
    schema_cmd,
    sweep_cmd,
)

COMMANDS = [run_cmd, check_cmd, schema_cmd, evolve_cmd, sweep_cmd, plugins_cmd, emulate_cmd,
            report_cmd]
#: problems of one scenario printed at most; the rest are counted
SHOWN_ERRORS = 50

#: Exit status for a command stopped by SIGINT (Ctrl-C) or SIGTERM: 128 + signal number.
EXIT_INTERRUPTED, EXIT_TERMINATED = 128 + signal.SIGINT, 128 + signal.SIGTERM


class _Parser(argparse.ArgumentParser):
    """argparse with the project's answer to bad input: one ``error:`` line naming the
    command and what was wrong (shortened if it echoes a huge value), one line saying where
    the help is, exit 2; not argparse's usage block (subcommands inherit this class)."""

    def error(self, message: str) -> NoReturn:
        if len(message) > _LONGEST_MESSAGE:
            message = f"{message[:_LONGEST_MESSAGE - 5]} ...{message[-1]}"
        self.exit(2, f"error: {self.prog}: {message}\n(see: {self.prog} --help)\n")


_LONGEST_MESSAGE = 300


def parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="cambrain",
        description="Behaviour coordination for a simulated Khepera: CoDi modules, MASM, rerun.")
    p.add_argument("--debug", action="store_true", help="show tracebacks for errors")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.add_parser(sub)
    return p


def _on_signal(signum: int, frame: Any) -> None:
    """Stop the running runs at their next step; if there are none, or they were already
    asked, raise as Ctrl-C would (``Terminated`` for SIGTERM)."""
    if not request_stop("terminated" if signum == signal.SIGTERM else "interrupted"):
        raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


@contextlib.contextmanager
def stop_signals() -> Iterator[None]:
    """SIGINT and SIGTERM handled as the module docstring says, while the block runs (main
    thread only; a signal that was ignored when we started stays ignored)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        if signal.getsignal(sig) is not signal.SIG_IGN:
            previous[sig] = signal.signal(sig, _on_signal)
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def print_error(exc: BaseException) -> None:
    """``error: ...`` on stderr: one line for each problem of a scenario."""
    problems = exc.errors if isinstance(exc, ScenarioError) else [exc]
    for problem in problems[:SHOWN_ERRORS]:
        print(f"error: {problem}", file=sys.stderr)
    if len(problems) > SHOWN_ERRORS:
        print(f"error: ... and {len(problems) - SHOWN_ERRORS} more problems", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    try:
        with stop_signals():
            return int(args.func(args) or 0)
    except BrokenPipeError:  # e.g. `cambrain plugins --json | head`: the reader left
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 (silence the flush at exit)
        return 0
    except (CambrainError, OSError) as exc:  # bad input, or a file that cannot be written
        if args.debug:
            traceback.print_exc()
        print_error(exc)
        return 2
    except KeyboardInterrupt as exc:
        terminated = isinstance(exc, Terminated)
        print("terminated" if terminated else "interrupted", file=sys.stderr)
        return EXIT_TERMINATED if terminated else EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
