"""A Khepera on a serial port, and an emulator of one: from simulation to the real robot.

Registers backend kind ``khepera-serial`` (:class:`KheperaSerialBackend`), which speaks the
Khepera serial protocol (``protocol.py``) over a device or a pyserial URL, and stops the
robot (``D,0,0``) in ``close()``, which the run loop calls when a run finishes.
:class:`Emulator` serves the simulator behind the same protocol (``cambrain emulate``), with
faults on request (``faults.py``).
Everything Khepera-protocol-specific lives in this package.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from cambrain.core import hookimpl

from .backend import KheperaSerialBackend, Terminated
from .link import Link, SerialLinkError
from .params import KheperaSerialParams
from .protocol import Command, ProtocolError, parse_reply

__all__ = ["Command", "KheperaSerialBackend", "KheperaSerialParams", "Link", "ProtocolError",
           "SerialLinkError", "Terminated", "parse_reply"]


@hookimpl
def cambrain_register_backends(register: Callable[[str, Any], None]) -> None:
    register("khepera-serial", KheperaSerialBackend, params=KheperaSerialParams)
