"""One serial connection to a Khepera (or the emulator): transactions with bounded retries.

A transaction writes one command and reads one line back; it succeeds only on a reply
the strict parser accepts (``protocol.parse_reply``). Before each try, bytes already
waiting are discarded, so that a late or broken reply is not taken for the next one. A
failed try (timeout, short, garbled, wrong command, out of range, or the port gone) is
retried up to ``retries`` times; a port that has gone is reopened first, ``reconnect_wait``
seconds apart. When every try fails, :class:`SerialLinkError` names the port, the command,
the number of tries and the last reason.

Every command used here is idempotent on the robot (set a speed, read, set a counter), so
a retry never does twice what was meant once. A reply that arrives later than ``timeout``
may still be taken for the reply to the retry of the *same* command: its reading is then
at most ``timeout * (retries + 1)`` seconds old.
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable
from typing import Any

import serial

from cambrain.core.errors import CambrainError

from .protocol import LF, MAX_LINE, Command, ProtocolError, parse_reply


class SerialLinkError(CambrainError):
    """The robot did not answer a command validly within the bounded retries."""


class Link:
    """A pyserial port opened by URL or device path, with strict, retried transactions."""

    def __init__(self, port: str, baud: int = 9600, timeout: float = 0.5, retries: int = 2,
                 reconnect_wait: float = 0.2,
                 warn: Callable[[str], None] | None = None) -> None:
        self.port, self.baud, self.timeout, self.retries = port, baud, timeout, retries
        self.reconnect_wait = reconnect_wait
        self.warn = warn or (lambda msg: print(msg, file=sys.stderr, flush=True))
        self.faults: dict[str, int] = {}
        self.commands = 0
        self._serial: Any = None
        self._rx = bytearray()
        #: True once the port has opened: a port that never did has moved no robot
        self.opened = False

    @property
    def is_open(self) -> bool:
        return self._serial is not None

    def open(self) -> None:
        """Open the port; raises ``serial.SerialException`` (or OSError) if it cannot."""
        if self._serial is None:
            self._serial = serial.serial_for_url(self.port, baudrate=self.baud,
                                                 timeout=self.timeout,
                                                 write_timeout=self.timeout)
            self._rx.clear()
            self.opened = True

    def close(self) -> None:
        ser, self._serial = self._serial, None
        if ser is not None:
            with contextlib.suppress(serial.SerialException, OSError):
                ser.close()

    def transact(self, command: Command, retries: int | None = None) -> Any:
        """Send ``command`` and return its parsed reply values (see ``parse_reply``)."""
        tries = (self.retries if retries is None else retries) + 1
        data = command.encode()
        reason = ""
        for attempt in range(tries):
            if attempt:
                self.warn(f"khepera-serial: {self.port}: '{command}' failed ({reason}); "
                          f"retrying ({attempt} of {tries - 1})")
            try:
                self._ensure_open(attempt)
                self._discard_input()
                self._serial.write(data)
                self.commands += 1
                return parse_reply(command.letter, self._read_line())
            except ProtocolError as exc:
                self._count(exc.kind)
                reason = str(exc)
            except (serial.SerialException, OSError) as exc:
                self._count("port_gone")
                reason = f"port gone: {exc}"
                self.close()
        raise SerialLinkError(f"port {self.port}: no valid reply to '{command}' after "
                              f"{tries} tries (timeout {self.timeout:g} s): {reason}")

    def _count(self, kind: str) -> None:
        self.faults[kind] = self.faults.get(kind, 0) + 1

    def _ensure_open(self, attempt: int) -> None:
        if self._serial is None:
            if attempt:
                time.sleep(self.reconnect_wait)
            self.open()

    def _discard_input(self) -> None:
        self._rx.clear()
        if self._serial.in_waiting:
            self._serial.reset_input_buffer()

    def _read_line(self) -> bytes:
        """Bytes up to and including the first LF, within ``timeout`` of the last byte read."""
        ser, rx = self._serial, self._rx
        deadline = time.monotonic() + self.timeout
        while True:
            end = rx.find(LF)
            if end >= 0:
                line = bytes(rx[: end + 1])
                del rx[: end + 1]
                return line
            if len(rx) > MAX_LINE:
                raise ProtocolError("garbled", f"no line end in {MAX_LINE} bytes: "
                                               f"{bytes(rx[:60])!r}")
            if time.monotonic() > deadline:
                break
            chunk = ser.read(max(1, min(ser.in_waiting, MAX_LINE)))
            if not chunk:
                break
            rx.extend(chunk)
        if rx:
            raise ProtocolError("short", f"short reply {bytes(rx[:60])!r} (no line end within "
                                         f"{self.timeout:g} s)")
        raise ProtocolError("timeout", f"no reply within {self.timeout:g} s")
