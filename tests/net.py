"""Loopback helpers for tests that start servers (rerun viewers, dask schedulers)."""

from __future__ import annotations

import os
import socket

import pytest


def free_port() -> int:
    """A port that was free a moment ago; for servers that cannot report the one they took."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def unavailable(reason: str) -> None:
    """Skip on a developer's machine that lacks a server's binary or driver; on CI, which
    installs everything (.ci/run), a server that cannot start is a failure, not a skip."""
    if os.environ.get("CI"):
        pytest.fail(reason)
    pytest.skip(reason)
