"""The rerun logger and viewer blueprint (DESIGN section 8).

Logging is opt-in per run: pass a :class:`RerunLogger` as an observer
(``run_scenario(scenario, observers=[RerunLogger("out.rrd")])``); ``cambrain run`` does it
for you through :func:`logger_for_cli`. This module registers no always-on hook, so runs
that do not ask for a recording (sweeps, evolution) pay nothing for it; and it imports the
rerun SDK (about 0.6 s and 65 MiB) only when one of its names is first used, not when the
registry loads the plugin.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from cambrain.core import CambrainError

from .options import RerunOptions  # the logger's declared options: no SDK import

if TYPE_CHECKING:
    from .blueprint import run_blueprint
    from .logger import DEFAULT_SINK, RecordingFile, RerunLogger, sink_kind

#: The names this package exports from its modules that import the rerun SDK.
_LAZY = {"run_blueprint": ".blueprint", "DEFAULT_SINK": ".logger", "RecordingFile": ".logger",
         "RerunLogger": ".logger", "sink_kind": ".logger"}


def __getattr__(name: str) -> Any:
    where = _LAZY.get(name)
    if where is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(where, __name__), name)
    globals()[name] = value
    return value


def logger_for_cli(scenario: Any, rerun_arg: str | None) -> RerunLogger:
    """``--rerun`` -> a logger: None saves ``runs/<name>-seed<N>.rrd`` under the current
    directory; ``spawn`` opens a viewer; a ``rerun+http://`` URL streams; ``*.rrd`` saves there.
    Nothing is opened yet: ``RerunLogger.claim`` checks and takes a file before the run."""
    from .logger import RerunLogger

    if rerun_arg is None:
        return RerunLogger(f"runs/{scenario.name}-seed{scenario.seed}.rrd")
    logger = RerunLogger(rerun_arg)
    if logger.kind == "url":
        check_reachable(rerun_arg)
    return logger


#: Seconds a viewer's port may take to accept a connection before the run is refused.
CONNECT_SECONDS = 2.0


def check_reachable(url: str, timeout: float = CONNECT_SECONDS) -> None:
    """A viewer URL nothing listens at is refused now (CambrainError), not after the run
    has tried to stream to it (the SDK retries and logs, then the run fails)."""
    import socket
    from urllib.parse import urlsplit

    try:
        parts = urlsplit(url.removeprefix("rerun+"))
        host, port = parts.hostname, parts.port
    except ValueError as exc:
        raise CambrainError(f"--rerun {url}: not a URL like rerun+http://HOST:PORT/proxy "
                            f"({exc})") from None
    if not host or port is None:
        raise CambrainError(f"--rerun {url}: give the viewer's host and port, like "
                            "rerun+http://127.0.0.1:9876/proxy")
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise CambrainError(f"--rerun {url}: no viewer answers at {host}:{port} ({reason} "
                            f"within {timeout:g} s); start one with 'rerun' or use --rerun "
                            "spawn") from None


__all__ = ["DEFAULT_SINK", "RecordingFile", "RerunLogger", "RerunOptions", "logger_for_cli",
           "run_blueprint", "sink_kind"]
