"""A past commit of this repository as a peer: its code in a worktree, in its own process.

A target such as "10x today's evaluations per CPU-second" is about the code of the day it
was set, not about today's code run another way (which shares every kernel since). So the
code of that day runs beside today's, in the same rounds: ``git worktree add`` checks the
commit out in a temporary directory and a worker process imports ``cambrain`` from there
(``PYTHONPATH``), answering one request per line on its stdin with one JSON line. The
worker measures its own CPU time (``time.process_time``), so its start-up is not counted.
"""

from __future__ import annotations

import json
import os
import selectors
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]


class Unavailable(RuntimeError):
    """The commit cannot be checked out here (not a git clone, a shallow one, no git)."""


def _git(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["git", "-C", str(REPO), *args], capture_output=True, text=True)


class PastCommit:
    """``with PastCommit(commit, worker) as past: past.ask({...})``: ``worker`` (a script
    of this checkout) runs with that commit's ``cambrain`` and answers each request within
    ``timeout`` seconds (else it is killed: a hung worker must not hang the report)."""

    def __init__(self, commit: str, worker: Path, timeout: float = 1800.0) -> None:
        self.commit, self.worker, self.timeout = commit, worker, timeout
        self.tree: Path | None = None
        self._dir: tempfile.TemporaryDirectory | None = None
        self._proc: subprocess.Popen | None = None

    def __enter__(self) -> PastCommit:
        _git("worktree", "prune")  # the entries of trees a killed run left behind
        self._dir = tempfile.TemporaryDirectory(prefix="cambrain-past-")
        tree = Path(self._dir.name) / "tree"
        try:
            subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(tree),
                            self.commit], check=True, capture_output=True, text=True)
        except (OSError, subprocess.CalledProcessError) as exc:
            self._dir.cleanup()
            self._dir = None
            detail = getattr(exc, "stderr", "") or str(exc)
            raise Unavailable(f"commit {self.commit} cannot be checked out: "
                              f"{detail.strip()}") from None
        self.tree = tree
        path = os.pathsep.join(filter(None, [str(tree), os.environ.get("PYTHONPATH")]))
        try:
            self._proc = subprocess.Popen([sys.executable, str(self.worker)], cwd=tree,
                                          env={**os.environ, "PYTHONPATH": path},
                                          stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                          text=True)
            where = self.ask({"ask": "where"})["cambrain"]
            if not Path(where).resolve().is_relative_to(tree.resolve()):
                raise Unavailable(f"the worker imported cambrain from {where}, not {tree}")
        except BaseException:  # the worktree goes with the worker
            self.__exit__(None, None, None)
            raise
        return self

    def ask(self, request: dict[str, Any]) -> dict[str, Any]:
        """One request, one answer (the worker writes a whole line and flushes)."""
        proc = self._proc
        assert proc is not None and proc.stdin and proc.stdout
        proc.stdin.write(json.dumps(request) + "\n")
        proc.stdin.flush()
        with selectors.DefaultSelector() as sel:
            sel.register(proc.stdout, selectors.EVENT_READ)
            if not sel.select(self.timeout):
                proc.kill()
                raise RuntimeError(f"the worker on {self.commit} gave no answer to "
                                   f"{request['ask']!r} in {self.timeout:g} s; killed")
        line = proc.stdout.readline()
        if not line:
            raise RuntimeError(f"the worker on {self.commit} stopped (exit {proc.wait()})")
        return json.loads(line)

    def __exit__(self, *exc: object) -> None:
        proc, self._proc = self._proc, None
        try:
            if proc is not None:
                try:
                    proc.stdin.close()
                    proc.wait(timeout=60)
                except (OSError, subprocess.TimeoutExpired):
                    proc.kill()
                    proc.wait()
        finally:
            if self._dir is not None:
                removed = _git("worktree", "remove", "--force", str(self.tree)).returncode == 0
                self._dir.cleanup()
                self._dir = None
                if not removed:  # its directory is gone now: drop git's entry for it
                    _git("worktree", "prune")
