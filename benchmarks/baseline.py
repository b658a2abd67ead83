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
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]


class Unavailable(RuntimeError):
    """The commit cannot be checked out here (not a git clone, a shallow one, no git)."""


class PastCommit:
    """``with PastCommit(commit, worker) as past: past.ask({...})``: ``worker`` (a script
    of this checkout) runs with that commit's ``cambrain`` and answers each request."""

    def __init__(self, commit: str, worker: Path) -> None:
        self.commit, self.worker = commit, worker
        self._dir: tempfile.TemporaryDirectory | None = None
        self._proc: subprocess.Popen | None = None

    def __enter__(self) -> PastCommit:
        self._dir = tempfile.TemporaryDirectory(prefix="cambrain-past-")
        tree = Path(self._dir.name) / "tree"
        try:
            subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(tree),
                            self.commit], check=True, capture_output=True, text=True)
        except (OSError, subprocess.CalledProcessError) as exc:
            self._dir.cleanup()
            detail = getattr(exc, "stderr", "") or str(exc)
            raise Unavailable(f"commit {self.commit} cannot be checked out: "
                              f"{detail.strip()}") from None
        self.tree = tree
        env = {**os.environ, "PYTHONPATH": str(tree)}
        self._proc = subprocess.Popen([sys.executable, str(self.worker)], cwd=tree, env=env,
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                      text=True)
        where = self.ask({"ask": "where"})["cambrain"]
        if not Path(where).resolve().is_relative_to(tree.resolve()):
            self.__exit__(None, None, None)
            raise Unavailable(f"the worker imported cambrain from {where}, not {tree}")
        return self

    def ask(self, request: dict[str, Any]) -> dict[str, Any]:
        assert self._proc is not None and self._proc.stdin and self._proc.stdout
        self._proc.stdin.write(json.dumps(request) + "\n")
        self._proc.stdin.flush()
        line = self._proc.stdout.readline()
        if not line:
            raise RuntimeError(f"the worker on {self.commit} stopped "
                               f"(exit {self._proc.wait()})")
        return json.loads(line)

    def __exit__(self, *exc: object) -> None:
        if self._proc is not None:
            self._proc.stdin.close()
            self._proc.wait(timeout=60)
            self._proc = None
        if self._dir is not None:
            subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force",
                            str(self.tree)], capture_output=True)
            self._dir.cleanup()
            self._dir = None
