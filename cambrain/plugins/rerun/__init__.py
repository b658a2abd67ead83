"""The rerun logger and viewer blueprint (DESIGN section 8).

Logging is opt-in per run: pass a :class:`RerunLogger` as an observer
(``run_scenario(scenario, observers=[RerunLogger("out.rrd")])``); ``cambrain run`` does it
for you through :func:`logger_for_cli`. This module registers no always-on hook, so runs
that do not ask for a recording (sweeps, evolution) pay nothing for it.
"""

from __future__ import annotations

from typing import Any

from .blueprint import run_blueprint
from .logger import DEFAULT_SINK, RecordingFile, RerunLogger, sink_kind


def logger_for_cli(scenario: Any, rerun_arg: str | None) -> RerunLogger:
    """``--rerun`` -> a logger: None saves ``runs/<name>-seed<N>.rrd`` under the current
    directory; ``spawn`` opens a viewer; a ``rerun+http://`` URL streams; ``*.rrd`` saves there.
    Nothing is opened yet: ``RerunLogger.claim`` checks and takes a file before the run."""
    if rerun_arg is None:
        return RerunLogger(f"runs/{scenario.name}-seed{scenario.seed}.rrd")
    return RerunLogger(rerun_arg)


__all__ = ["DEFAULT_SINK", "RecordingFile", "RerunLogger", "logger_for_cli", "run_blueprint",
           "sink_kind"]
