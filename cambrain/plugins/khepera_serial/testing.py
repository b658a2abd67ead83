"""Tools for rehearsals and tests: an emulator in a subprocess, and the simulator at the
robot's speed resolution.

:func:`start_emulator` runs ``cambrain emulate`` as a child process (real TCP port or pty)
and returns once it has printed its address. :class:`WholeUnits` wraps a simulator backend
so that it drives whole Khepera units (8 mm/s), as a robot and the emulator do: the direct
run to compare a serial run with (a module's 60 mm/s is 7.5 units; a Khepera drives 8).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import attrs

from cambrain.core.types import MotorCommand, Percept

from .protocol import KHEPERA_SPEED_UNIT, to_units

_ADDRESS = re.compile(r'backend\.port = "([^"]+)"')


def registry() -> Any:
    """A fresh registry of the installed plugins (this one is built in)."""
    from cambrain.core.registry import Registry
    return Registry()


def cambrain_argv(*args: str) -> list[str]:
    """argv running ``cambrain ARGS`` in a child process."""
    return [sys.executable, "-m", "cambrain.cli", *args]


@attrs.define
class Emulator:
    """A running ``cambrain emulate`` child: its process, the port to give the backend."""

    process: subprocess.Popen
    port: str
    log: Path | None

    def stop(self, timeout: float = 10.0) -> int:
        """SIGTERM, then wait; returns the exit status (kills it if it does not stop)."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        return self.process.returncode

    def log_lines(self) -> list[str]:
        return [] if self.log is None else self.log.read_text().splitlines()


def emulator_argv(scenario: str | Path, *options: str) -> list[str]:
    return [sys.executable, "-m", "cambrain.cli", "emulate", str(scenario), *options]


def start_emulator(scenario: str | Path, options: Sequence[str] = ("--listen",
                   "tcp://127.0.0.1:0", "--unthrottled"), log: Path | None = None,
                   wait: float = 60.0) -> Emulator:
    """Start the emulator and wait (at most ``wait`` s) for the address it prints."""
    argv = emulator_argv(scenario, *options, *(("--log", str(log)) if log else ()))
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    deadline = time.monotonic() + wait
    assert proc.stdout is not None
    while time.monotonic() < deadline:
        line = proc.stdout.readline().decode()
        if not line:
            break
        m = _ADDRESS.search(line)
        if m:
            return Emulator(proc, m.group(1), log)
    proc.kill()
    _, err = proc.communicate()
    raise RuntimeError(f"the emulator did not start: {err.decode()[-2000:]}")


class WholeUnits:
    """A backend whose commands are rounded to whole Khepera units first (as on the robot)."""

    def __init__(self, inner: Any, limit: int = 127) -> None:
        self.inner, self.limit = inner, limit

    def reset(self, seed: int) -> Percept:
        return self.inner.reset(seed)

    def step(self, command: MotorCommand) -> Percept:
        return self.inner.step(MotorCommand(
            to_units(command.left, self.limit) * KHEPERA_SPEED_UNIT,
            to_units(command.right, self.limit) * KHEPERA_SPEED_UNIT))

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)
