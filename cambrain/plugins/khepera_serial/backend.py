"""``KheperaSerialBackend``: the core ``Backend`` for a Khepera on a serial port.

One control step is one exchange: ``D,l,r`` (the command, in whole units of 8 mm/s,
clamped to the robot's limit), then, once the control period has passed by the clock,
``N`` (proximity), ``O`` (ambient light) and ``H`` (encoders; or ``Y``, the emulator's
ground-truth pose). The readings go into the ``Percept`` unchanged, except that ambient
light is clipped to the simulator's 50..500 (a real robot under a bright lamp reads lower).
The facts a robot does not report come from the declared sources of ``facts.py``.

``info`` keys: ``distance_to_light``, ``in_<region>`` (see ``regions``), ``recharged``,
``speed_left``/``speed_right`` (mm/s *commanded*, after rounding to units: the robot does
not report what its wheels did), ``late`` (1 when this step could not keep the control
period). There is no ``collided``: a robot does not know.

Pacing (``realtime = true``, for a robot): readings are taken every ``dt`` seconds by the
clock; a step whose command went out after its readings were due is *late*: it is counted
(``late_steps``, printed when the run ends) and the schedule restarts from now rather
than rushing to catch up. ``realtime = false`` runs as fast as the link allows (the
emulator steps its simulation once per command, so nothing is lost).

Stopping: the port is opened at ``reset`` (so ``cambrain check`` talks to the robot too)
and ``close()`` sends ``D,0,0``. ``close`` runs when a run finishes (the run loop calls a
backend's ``close()``), at interpreter exit (``atexit``), and after SIGTERM, which
is turned into an interrupt (:class:`Terminated`, a ``KeyboardInterrupt``) so that the run
loop keeps the steps done, as for Ctrl-C; only if nothing else (the ``cambrain`` CLI) handles
SIGTERM already. While ``close`` sends ``D,0,0``, Ctrl-C is held off.
"""

from __future__ import annotations

import atexit
import contextlib
import math
import signal
import sys
import threading
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import serial

from cambrain.core.arena import Arena, RobotSpec
from cambrain.core.battery import Battery
from cambrain.core.errors import ParameterError
from cambrain.core.metrics import recharged_fact
from cambrain.core.spec import Action, BackendSpec, Fact, GeometryKey, Reading
from cambrain.core.types import MotorCommand, Percept, Pose

from . import facts as fs
from .link import Link, SerialLinkError
from .protocol import ADC, KHEPERA_SPEED_UNIT, STOP, TRACKER, Command, set_speed, to_units

POSE_SOURCES = ("odometry", "tracker")
REGION_SOURCES = ("pose", "light")
BATTERY_SOURCES = ("steps", "constant")
URL_SCHEMES = ("socket", "rfc2217", "loop", "spy", "alt", "hwgrep")
BAUD_RATES = (1200, 2400, 4800, 9600, 19200, 38400, 57600, 115200)
KHEPERA_MAX_SPEED = 80.0  # mm/s: Khepera I, +-10 units (as the simulator's robot)


try:  # the core's, where it has one: the run loop then reports "terminated"
    from cambrain.core.run import Terminated  # type: ignore[attr-defined]
except ImportError:  # pragma: no cover - older core
    class Terminated(KeyboardInterrupt):  # type: ignore[no-redef]
        """SIGTERM as an interrupt: the run loop ends the run as for Ctrl-C, keeping its steps."""


def _choice(name: str, value: Any, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}, got {value!r}")
    return value


def _number(name: str, value: Any, lo: float, hi: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) \
            or not lo <= value <= hi:
        raise ValueError(f"{name} must be a number in {lo:g}..{hi:g}, got {value!r}")
    return float(value)


def check_port(port: Any) -> str:
    """A device path or a pyserial URL with a known scheme."""
    if not isinstance(port, str) or not port.strip():
        raise ValueError("port must be a device path (/dev/ttyUSB0) or a URL "
                         "(socket://127.0.0.1:PORT, rfc2217://HOST:PORT, loop://), "
                         f"got {port!r}")
    if "://" in port and port.split("://", 1)[0] not in URL_SCHEMES:
        raise ValueError(f"port {port!r}: unknown URL scheme; known: "
                         f"{', '.join(s + '://' for s in URL_SCHEMES)}")
    return port


class KheperaSerialBackend:
    """A Khepera behind a serial port (or the emulator); backend kind ``khepera-serial``."""

    def __init__(self, arena: Arena, robot: RobotSpec, dt: float = 0.1, port: str = "",
                 baud: int = 9600, timeout: float = 0.5, retries: int = 2,
                 max_speed: float = KHEPERA_MAX_SPEED, wheel_base: float = 53.0,
                 pose: str = "odometry", regions: str = "pose", battery: str = "steps",
                 realtime: bool = True, light_reach: float | None = None,
                 light_region_radius: float | None = None,
                 reconnect_wait: float = 0.2) -> None:
        self.arena, self.robot, self.dt = arena, robot, float(dt)
        try:
            self.port = check_port(port)
        except ValueError as exc:  # a path or URL the schema cannot judge
            raise ParameterError(str(exc), key="port") from None
        if baud not in BAUD_RATES or isinstance(baud, bool):
            raise ValueError(f"baud must be one of {', '.join(map(str, BAUD_RATES))}, "
                             f"got {baud!r}")
        timeout = _number("timeout", timeout, 0.01, 60.0)
        if isinstance(retries, bool) or not isinstance(retries, int) or not 0 <= retries <= 50:
            raise ValueError(f"retries must be a whole number in 0..50, got {retries!r}")
        self.max_units = int(_number("max_speed", max_speed, KHEPERA_SPEED_UNIT, 127 * 8.0)
                             // KHEPERA_SPEED_UNIT)
        self.max_speed = self.max_units * KHEPERA_SPEED_UNIT
        self.wheel_base = _number("wheel_base", wheel_base, 1.0, 1000.0)
        self.pose_source = _choice("pose", pose, POSE_SOURCES)
        self.region_source = _choice("regions", regions, REGION_SOURCES)
        _choice("battery", battery, BATTERY_SOURCES)
        if not isinstance(realtime, bool):
            raise ValueError(f"realtime must be true or false, got {realtime!r}")
        self.realtime = realtime
        self._light_setup(light_reach, light_region_radius)
        self.link = Link(self.port, baud, timeout, retries,
                         _number("reconnect_wait", reconnect_wait, 0.0, 10.0))
        self.battery = Battery(robot.battery, constant=battery == "constant")
        self.odometry = fs.Odometry(self.wheel_base)
        self.late_steps = 0
        self.steps = 0
        self.stop_error: str | None = None
        self._started = False
        self._time = 0.0
        self._next_reading = 0.0
        self._old_sigterm: Any = None

    def _light_setup(self, reach: float | None, radius: float | None) -> None:
        region = self.robot.battery.region
        self._region_key = f"in_{region}"
        if self.region_source != "light":
            self.light_reach = self.light_region_radius = math.nan
            return
        if reach is None:
            if not self.arena.lamps:
                raise ValueError("regions = 'light' needs a lamp in the arena or light_reach")
            reach = self.arena.lamps[0].reach
        self.light_reach = _number("light_reach", reach, 1.0, 1e6)
        if radius is None:
            radius = fs.default_light_region_radius(self.arena, region)
            if radius is None:
                raise ValueError(f"regions = 'light' needs light_region_radius (mm): the "
                                 f"recharge region '{region}' is not a circle")
        self.light_region_radius = _number("light_region_radius", radius, 0.0, 1e6)

    # -- the Backend contract ------------------------------------------------------------

    def reset(self, seed: int) -> Percept:
        """Open the port, zero the encoders, read the first percept and stop the wheels.
        ``seed`` is unused: a robot cannot be reseeded (the emulator takes ``--seed``)."""
        self._open()
        self.link.transact(Command("G", (0, 0)))
        self.battery.reset()
        self.odometry.reset(self.robot.x, self.robot.y, self.robot.heading, (0, 0))
        self.steps = self.late_steps = 0
        self._time = 0.0
        percept = self._read(0, 0, recharged=0.0, late=False)
        # after the readings: on the emulator a D starts a control period, which the
        # first step's D then takes over; on a robot this stops wheels left turning
        self.link.transact(STOP)
        self._next_reading = time.monotonic() + self.dt
        return percept

    def step(self, command: MotorCommand) -> Percept:
        left = to_units(command.left, self.max_units)
        right = to_units(command.right, self.max_units)
        self.link.transact(set_speed(left, right))
        late = self._pace()
        self._time += self.dt
        self.steps += 1
        percept = self._read(left, right, recharged=None, late=late)
        return percept

    @property
    def alive(self) -> bool:
        return self.battery.alive

    def facts(self) -> tuple[str, ...]:
        """The keys of ``Percept.info`` (the names of ``spec().facts``)."""
        return self.spec().fact_names

    def spec(self) -> BackendSpec:
        """Readings as the robot's converters give them (``ir`` 0..1023; ``light`` clipped to
        the simulator's range, so that a module evolved there reads the same), wheel speeds in
        whole units up to ``max_speed``, the facts of the module docstring."""
        regions = ((self._region_key,) if self.region_source == "light"
                   else tuple(f"in_{r}" for r in self.arena.regions))
        return BackendSpec(
            readings=(
                Reading("ir", (8,), ADC[0], ADC[1], dtype="int64", unit="adc",
                        description="proximity (N command), higher = closer", salient="high",
                        poses=fs.SENSOR_POSES_DEG),
                Reading("light", (8,), fs.LIGHT_BRIGHT, fs.LIGHT_DARK, dtype="int64",
                        unit="adc", description="ambient light (O command), lower = brighter",
                        salient="low", poses=fs.SENSOR_POSES_DEG)),
            action=Action(self.max_speed),
            facts=(Fact("distance_to_light", "mm", "to the nearest lamp, from the pose or "
                        "the light readings (see facts.py)"),
                   recharged_fact("battery added this step (the step model)",
                                  self._region_key if self._region_key in regions else None),
                   Fact("speed_left", "mm/s", "left wheel speed commanded (whole units)"),
                   Fact("speed_right", "mm/s", "right wheel speed commanded (whole units)"),
                   Fact("late", "flag", "1 when this step could not keep the control period"),
                   *(Fact(r, "flag", "1 while the robot is inside the region") for r in regions)),
            geometry=(GeometryKey("width", "arena width, mm"),
                      GeometryKey("height", "arena height, mm"),
                      GeometryKey("lamps", "[x, y, reach] of each lamp, mm"),
                      GeometryKey("wheel_base", "distance between the wheels, mm"),
                      GeometryKey("port", "the serial port or URL"),
                      GeometryKey("backend", "'khepera-serial'")))

    def geometry(self) -> dict[str, Any]:
        """What this backend knows of the world: the scenario's arena and the robot's size."""
        return {
            "width": self.arena.width, "height": self.arena.height,
            "lamps": [[lamp.x, lamp.y, lamp.reach] for lamp in self.arena.lamps],
            "wheel_base": self.wheel_base, "port": self.port, "backend": "khepera-serial",
        }

    def close(self) -> None:
        """Send ``D,0,0`` (with the usual retries) and close the port; safe to call twice.
        If the robot cannot be told to stop, say so on stderr: it may still be moving."""
        if not self._started:
            return
        self._started = False
        with _hold_sigint():
            try:
                if self.link.opened:  # a port that never opened has set no wheel turning
                    self.link.transact(STOP)
            except SerialLinkError as exc:
                self.stop_error = str(exc)
                _warn(f"khepera-serial: could not send D,0,0 to {self.port}; the robot may "
                      f"still be moving: stop it by hand ({exc})")
            finally:
                self.link.close()
        self._uninstall_guards()
        if self.late_steps:
            _warn(f"khepera-serial: {self.late_steps} of {self.steps} steps could not keep "
                  f"the control period dt = {self.dt:g} s")

    # -- internals -----------------------------------------------------------------------

    def _open(self) -> None:
        if not self._started:
            self._started = True
            self._install_guards()
        if not self.link.is_open:
            try:
                self.link.open()
            except (serial.SerialException, OSError, ValueError) as exc:
                raise SerialLinkError(f"port {self.port}: cannot open it: {exc}") from None

    def _pace(self) -> bool:
        """Wait until the readings are due; True (and counted) if they already were."""
        if not self.realtime:
            return False
        now = time.monotonic()
        due = self._next_reading
        late = now > due + 0.05 * self.dt
        if late:
            self.late_steps += 1
            due = now
        elif now < due:
            time.sleep(due - now)
        self._next_reading = due + self.dt
        return late

    def _read(self, left: int, right: int, recharged: float | None, late: bool) -> Percept:
        ir = self.link.transact(Command("N"))
        light = self.link.transact(Command("O"))
        if self.pose_source == "tracker":
            x, y, heading = self.link.transact(Command(TRACKER))
        else:
            x, y, heading = self.odometry.update(self.link.transact(Command("H")))
        return self._percept(np.asarray(ir), np.asarray(light), (x, y, heading),
                             (left, right), recharged, late)

    def _percept(self, ir: np.ndarray, light: np.ndarray, pose: tuple[float, float, float],
                 units: tuple[int, int], recharged: float | None, late: bool) -> Percept:
        """The Percept from one exchange's readings; the only place that knows its fields."""
        x, y, heading = pose
        light = np.clip(light, int(fs.LIGHT_BRIGHT), int(fs.LIGHT_DARK))
        if self.region_source == "light":
            distance = fs.light_distance(light, self.light_reach)
            regions = {self._region_key: 1.0 if distance <= self.light_region_radius else 0.0}
        else:
            distance = fs.distance_to_light(self.arena, x, y)
            regions = fs.region_facts(self.arena, x, y)
        if recharged is None:  # a step: pay for it, recharge if stopped in the region
            stopped = units == (0, 0)
            recharged = self.battery.step(stopped, regions.get(self._region_key, 0.0) >= 0.5)
        info = {"distance_to_light": distance, "recharged": float(recharged),
                "speed_left": units[0] * KHEPERA_SPEED_UNIT,
                "speed_right": units[1] * KHEPERA_SPEED_UNIT,
                "late": 1.0 if late else 0.0, **regions}
        return Percept({"ir": ir, "light": light}, battery=self.battery.level,
                       battery_max=self.robot.battery.max, info=info,
                       pose=Pose(x, y, heading), time=self._time)

    def _install_guards(self) -> None:
        atexit.register(self.close)
        if threading.current_thread() is threading.main_thread() \
                and signal.getsignal(signal.SIGTERM) in (signal.SIG_DFL, None):
            self._old_sigterm = signal.signal(signal.SIGTERM, _on_sigterm)

    def _uninstall_guards(self) -> None:
        atexit.unregister(self.close)
        if self._old_sigterm is not None and \
                threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGTERM, self._old_sigterm)
            self._old_sigterm = None


def _on_sigterm(signum: int, frame: Any) -> None:
    raise Terminated("terminated by SIGTERM")


@contextlib.contextmanager
def _hold_sigint() -> Iterator[None]:
    """Ignore Ctrl-C (and SIGTERM) while the robot is being stopped (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    old_term = signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
        signal.signal(signal.SIGTERM, old_term)


def _warn(message: str) -> None:
    print(message, file=sys.stderr, flush=True)
