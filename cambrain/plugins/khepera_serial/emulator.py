"""The simulator behind the Khepera serial protocol, on a TCP port or a pseudo-terminal.

:class:`EmulatedKhepera` is the robot: any core ``Backend`` (the scenario's ``khepera``
simulator, built by ``cambrain emulate`` through the registry) stepped in lockstep with
its client. ``D`` sets the wheel speeds; the first reading command after a ``D`` (``N``,
``O``, ``H``, ``Y``) advances the simulation by one control period ``dt`` with those
speeds, and every reading until the next ``D`` is of that same instant. So one control
step of ``khepera-serial`` is one simulator step, whatever the line's timing, and a
retried command never advances time twice: a run against the emulator matches the
simulator run of the same seed step for step. The state survives a reconnection (as a
robot's does when its cable is replugged); it is reset only when the emulator starts.

Encoders (``H``) integrate the wheel speeds the simulator actually drove (after its clamp
and noise) in pulses of 0.08 mm, so they keep counting while a wheel slips against a wall,
like a real robot's. ``Y`` (simulator only) answers the ground-truth pose.

:class:`Server` reads commands, logs each one (one line, written before it is answered,
so that a SIGKILL leaves a log of complete lines ending with the last command received),
injects the planned faults (``faults.py``), throttles to the baud rate's byte time (10 bits
per byte, both directions) unless unthrottled, and answers.
"""

from __future__ import annotations

import contextlib
import os
import socket
import sys
import time
import tty
from collections.abc import Callable
from typing import Any, TextIO

import numpy as np

from cambrain.core.types import MotorCommand

from .faults import (
    GARBLE_OPS,
    FaultCounter,
    FaultPlan,
    cut_short,
    garble,
    out_of_range_reply,
    wrong_reply,
)
from .protocol import (
    KHEPERA_SPEED_UNIT,
    LF,
    MAX_LINE,
    MM_PER_PULSE,
    TRACKER,
    Command,
    ProtocolError,
    encode_reply,
    parse_command,
)

VERSION = "cambrain-emulator,1"
PROTOCOL_ERROR = b"z,Protocol error\r\n"
READINGS = ("N", "O", "H", TRACKER)


class EmulatedKhepera:
    """A simulator ``Backend`` answering protocol commands, one ``dt`` per ``D``."""

    def __init__(self, backend: Any, dt: float, seed: int) -> None:
        self.backend, self.dt = backend, dt
        self.percept = backend.reset(seed)
        self.speeds = (0, 0)
        self.encoders = np.zeros(2)
        self.leds = [0, 0]
        self.pending = False
        self.steps = 0

    def handle(self, cmd: Command) -> tuple[int, ...] | tuple[float, ...] | str:
        """Execute ``cmd``; returns the values of its reply."""
        if cmd.letter == "D":
            self.speeds = (cmd.args[0], cmd.args[1])
            self.pending = True
            return ()
        if cmd.letter in READINGS and self.pending:
            self._advance()
        p = self.percept
        if cmd.letter == "N":
            return tuple(int(v) for v in p.readings["ir"])
        if cmd.letter == "O":
            return tuple(int(v) for v in p.readings["light"])
        if cmd.letter == "H":
            return tuple(int(v) for v in np.rint(self.encoders))
        if cmd.letter == TRACKER:
            return (float(p.pose.x), float(p.pose.y), float(p.pose.heading))
        if cmd.letter == "G":
            self.encoders[:] = cmd.args
            return ()
        if cmd.letter == "L":
            n, state = cmd.args
            self.leds[n] = 1 - self.leds[n] if state == 2 else state
            return ()
        if cmd.letter == "B":
            return VERSION
        raise ProtocolError("garbled", f"unknown command {cmd.letter!r}")

    def _advance(self) -> None:
        command = MotorCommand(*(s * KHEPERA_SPEED_UNIT for s in self.speeds))
        self.percept = self.backend.step(command)
        info = self.percept.info
        driven = (info.get("speed_left", command.left), info.get("speed_right", command.right))
        self.encoders += np.asarray(driven, float) * self.dt / MM_PER_PULSE
        self.pending = False
        self.steps += 1


class Hangup(Exception):
    """The fault plan asks to drop the connection now."""


class Server:
    """Serves an :class:`EmulatedKhepera` on byte streams, one client at a time."""

    def __init__(self, robot: EmulatedKhepera, plan: FaultPlan | None = None,
                 log: TextIO | None = None, baud: int = 9600, throttle: bool = True,
                 events: Callable[[str], None] | None = None) -> None:
        self.robot = robot
        self.plan = plan or FaultPlan()
        self.counter = FaultCounter(self.plan)
        self.log = log or sys.stderr
        self.byte_time = 10.0 / baud if throttle else 0.0
        self.events = events or (lambda msg: print(msg, file=sys.stderr, flush=True))
        self.hung_up = False

    # -- one command ---------------------------------------------------------------------

    def answer(self, line: bytes) -> bytes | None:
        """The bytes to send back for one command line (without LF); None: no reply."""
        self._wait(len(line) + 1)
        try:
            cmd = parse_command(line)
        except ProtocolError as exc:
            self._log(line.decode("ascii", "backslashreplace"), f"refused: {exc}")
            return PROTOCOL_ERROR
        n, faults = self.counter.next(cmd.letter)
        self._log(str(cmd), ", ".join(faults))
        if "drop" in faults:
            return None
        values = self.robot.handle(cmd)
        reply = self._faulty(cmd.letter, encode_reply(cmd.letter, values), values, faults, n)
        if "delay" in faults:
            time.sleep(self.plan.delay_seconds)
        self._wait(len(reply))
        return reply

    def _faulty(self, letter: str, reply: bytes, values: Any, faults: list[str],
                n: int) -> bytes:
        rng = self.counter.rng
        if "wrong" in faults:
            reply = wrong_reply(letter, values)
        if "out_of_range" in faults and not isinstance(values, str):
            reply = out_of_range_reply(letter, values, int(rng.integers(1 << 30))) or reply
        if "garble" in faults:
            op = GARBLE_OPS[int(rng.integers(len(GARBLE_OPS)))]
            reply = garble(reply, op, int(rng.integers(1 << 30)), int(rng.integers(1 << 30)))
        if "short" in faults:
            reply = cut_short(reply, int(rng.integers(1 << 30)))
        return reply

    def after(self) -> None:
        """Raise :class:`Hangup` once the command that the plan hangs up after is answered."""
        after = self.plan.disconnect_after
        if after is not None and not self.hung_up and self.counter.total >= after:
            self.hung_up = True
            raise Hangup

    def _wait(self, n_bytes: int) -> None:
        if self.byte_time:
            time.sleep(n_bytes * self.byte_time)

    def _log(self, command: str, note: str) -> None:
        self.log.write(f"{command}\t# {note}\n" if note else f"{command}\n")
        self.log.flush()

    # -- a byte stream -------------------------------------------------------------------

    def serve(self, read: Callable[[], bytes], write: Callable[[bytes], Any]) -> str:
        """Answer commands from ``read`` (b'' at end of stream) until the stream ends or the
        plan hangs up; returns why it stopped."""
        buf = bytearray()
        while True:
            chunk = read()
            if not chunk:
                return "client disconnected"
            buf.extend(chunk)
            while (end := buf.find(LF)) >= 0:
                line = bytes(buf[:end])
                del buf[: end + 1]
                reply = self.answer(line)
                if reply:
                    write(reply)
                try:
                    self.after()
                except Hangup:
                    return f"hung up after command {self.counter.total} (fault plan)"
            if len(buf) > MAX_LINE:  # noise without a line end: drop it, as a robot would
                self._log(bytes(buf[:40]).decode("ascii", "backslashreplace"),
                          "refused: no line end")
                buf.clear()


def listen_tcp(host: str, port: int) -> socket.socket:
    """A listening TCP socket (port 0: the OS picks one)."""
    return socket.create_server((host, port), reuse_port=False)


def serve_tcp(server: Server, sock: socket.socket) -> None:
    """Serve clients on ``sock`` one after another, until interrupted."""
    while True:
        conn, peer = sock.accept()
        server.events(f"client connected from {peer[0]}:{peer[1]}")
        with conn:
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            why = server.serve(lambda c=conn: _recv(c), conn.sendall)
        server.events(why)


def _recv(conn: socket.socket) -> bytes:
    try:
        return conn.recv(4096)
    except ConnectionError:
        return b""


class Pty:
    """A pseudo-terminal in raw mode: the client opens ``path`` as it would a serial port."""

    def __init__(self) -> None:
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.path = os.ttyname(self.slave)

    def read(self) -> bytes:
        try:
            return os.read(self.master, 4096)
        except OSError:  # EIO: no one has the terminal open (the slave end stays open here)
            return b""

    def write(self, data: bytes) -> None:
        os.write(self.master, data)

    def close(self) -> None:
        for fd in (self.master, self.slave):
            with contextlib.suppress(OSError):
                os.close(fd)


def serve_pty(server: Server, pty: Pty) -> None:
    """Serve the pty until interrupted (a client closing it is not an end: the next may come)."""
    while True:
        why = server.serve(pty.read, pty.write)
        if why.startswith("hung up"):
            server.events(why)
            return
        time.sleep(0.05)
