"""The ``khepera-serial`` backend against an in-process emulator on a real TCP port and a real
pty, and against pyserial's ``loop://`` (which echoes: never a valid reply)."""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import socket
import threading
import time

import numpy as np
import pytest

from cambrain.cli import emulate_cmd
from cambrain.core import ScenarioError, build, load_scenario
from cambrain.core.arena import Arena, Box, Circle, Lamp
from cambrain.core.battery import Battery
from cambrain.plugins.khepera_serial import KheperaSerialBackend
from cambrain.plugins.khepera_serial import emulator as emu
from cambrain.plugins.khepera_serial import facts as fs
from cambrain.plugins.khepera_serial.faults import FaultPlan, Trigger
from cambrain.plugins.khepera_serial.testing import registry
from tests.conftest import ARENAS

SIMPLE = str(ARENAS / "simple.toml")


def emulate_args(*argv: str) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    emulate_cmd.add_parser(p.add_subparsers())
    return p.parse_args(["emulate", SIMPLE, "--listen", "tcp://127.0.0.1:0", *argv])


class InProcessEmulator:
    """The emulator's Server on a real loopback port (or pty), served by a thread."""

    def __init__(self, plan: FaultPlan | None = None, baud: int = 9600,
                 throttle: bool = False, pty: bool = False) -> None:
        scenario, backend = emulate_cmd.simulator(emulate_args())
        self.log = io.StringIO()
        self.robot = emu.EmulatedKhepera(backend, scenario.dt, scenario.seed)
        self.server = emu.Server(self.robot, plan, self.log, baud=baud, throttle=throttle,
                                 events=lambda msg: None)
        if pty:
            self.pty = emu.Pty()
            self.port = self.pty.path
            target = lambda: emu.serve_pty(self.server, self.pty)  # noqa: E731
        else:
            self.sock = emu.listen_tcp("127.0.0.1", 0)
            self.port = f"socket://127.0.0.1:{self.sock.getsockname()[1]}"
            target = self._serve_tcp
        self.thread = threading.Thread(target=target, daemon=True)
        self.thread.start()

    def _serve_tcp(self) -> None:
        with contextlib.suppress(OSError):  # the test closed the socket
            emu.serve_tcp(self.server, self.sock)

    def lines(self) -> list[str]:
        return self.log.getvalue().splitlines()

    def close(self) -> None:
        if hasattr(self, "sock"):
            self.sock.close()


@pytest.fixture
def emulator():
    made = []

    def make(**kw):
        made.append(InProcessEmulator(**kw))
        return made[-1]

    yield make
    for e in made:
        e.close()


def serial_run(port: str, steps: int = 40, *sets: str):
    reg = registry()
    sc = load_scenario(SIMPLE, ["backend.kind=khepera-serial", f"backend.port={port}",
                                "backend.realtime=false", "backend.timeout=0.3",
                                f"scenario.max_steps={steps}", *sets], registry=reg)
    built = build(sc, reg)
    return built, built.run()


def test_a_run_over_tcp_ends_with_d00_and_reads_the_simulator(emulator):
    e = emulator()
    built, result = serial_run(e.port, 40, "backend.pose=tracker")
    assert result.error is None and result.steps == 40
    lines = e.lines()
    assert lines[0] == "G,0,0" and lines[-1] == "D,0,0"
    assert lines.count("N") == 41 and lines.count("Y") == 41  # reset + 40 steps
    assert built.backend.link.faults == {}
    assert e.robot.steps == 40


def test_a_run_over_a_real_pty(emulator):
    e = emulator(pty=True)
    assert e.port.startswith("/dev/")
    _, result = serial_run(e.port, 25)
    assert result.error is None and result.steps == 25
    assert e.lines()[-1] == "D,0,0"


def test_loop_url_echoes_so_every_reply_is_refused_and_the_error_names_port_and_command():
    _, result = serial_run("loop://", 5, "backend.retries=1")
    assert result.stop_reason == "error"
    assert "port loop://" in result.error and "'G,0,0'" in result.error
    assert "2 tries" in result.error and "no CR LF end" in result.error


def test_a_missing_device_is_a_clear_error_at_reset(tmp_path):
    _, result = serial_run(str(tmp_path / "ttyUSB9"), 5)
    assert result.stop_reason == "error"
    assert f"port {tmp_path / 'ttyUSB9'}: cannot open it" in result.error


def test_a_refused_tcp_port_is_a_clear_error():
    with socket.socket() as s:  # a port that nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    _, result = serial_run(f"socket://127.0.0.1:{port}", 5)
    assert result.stop_reason == "error" and f"127.0.0.1:{port}" in result.error


@pytest.mark.parametrize(("key", "value", "words"), [
    ("port", "'ftp://x'", "unknown URL scheme"),
    ("port", "''", "device path"),
    ("baud", "1234", "9600"),
    ("timeout", "0", "timeout"),
    ("retries", "-1", "retries"),
    ("pose", "'gps'", "'odometry', 'tracker'"),
    ("regions", "'sonar'", "'pose', 'light'"),
    ("battery", "'solar'", "'steps', 'constant'"),
    ("realtime", "'yes'", "true or false"),
    ("max_speed", "2000", "max_speed"),
])
def test_bad_parameters_are_refused_under_their_key(key, value, words):
    reg = registry()
    sets = ["backend.kind=khepera-serial", "backend.port=loop://", f"backend.{key}={value}"]
    with pytest.raises(ScenarioError) as info:
        build(load_scenario(SIMPLE, sets, registry=reg), reg)
    assert f"backend.{key}" in str(info.value) and words in str(info.value)


def test_speeds_go_out_in_whole_units_clamped_to_the_robot(emulator):
    from cambrain.core.types import MotorCommand
    e = emulator()
    reg = registry()
    sc = load_scenario(SIMPLE, ["backend.kind=khepera-serial", f"backend.port={e.port}",
                                "backend.realtime=false"], registry=reg)
    backend = build(sc, reg).backend
    backend.reset(1)
    p = backend.step(MotorCommand(60.0, -20.0))
    assert (p.info["speed_left"], p.info["speed_right"]) == (64.0, -24.0)
    assert backend.max_speed == 80.0
    backend.close()
    backend.close()  # twice is harmless
    assert "D,8,-3" in e.lines() and e.lines()[-1] == "D,0,0"


def test_realtime_keeps_dt_by_the_clock(emulator):
    e = emulator()
    _, backend, elapsed = _timed_run(e.port, steps=8, dt=0.05)
    assert elapsed >= 8 * 0.05 * 0.95
    assert backend.late_steps == 0


def test_steps_that_cannot_keep_dt_are_counted_and_reported(emulator):
    e = emulator(baud=1200, throttle=True)  # ~100 bytes a step: 0.8 s at 1200 baud
    result, backend, _ = _timed_run(e.port, steps=3, dt=0.05)
    assert result.error is None
    assert backend.late_steps == 3


def _timed_run(port: str, steps: int, dt: float):
    reg = registry()
    sc = load_scenario(SIMPLE, ["backend.kind=khepera-serial", f"backend.port={port}",
                                "backend.realtime=true", f"scenario.dt={dt}", "backend.timeout=5",
                                f"scenario.max_steps={steps}"], registry=reg)
    built = build(sc, reg)
    late = []

    class Watch:
        from cambrain.core import hookimpl

        @hookimpl
        def cambrain_step(self, record):
            late.append(record.percept.info["late"])

    t = time.monotonic()
    result = built.run([Watch()])
    elapsed = time.monotonic() - t
    assert sum(late) == built.backend.late_steps
    return result, built.backend, elapsed


def test_an_error_mid_run_still_ends_with_d00(emulator):
    e = emulator(plan=FaultPlan(out_of_range=Trigger.parse("N@%7")))
    _, result = serial_run(e.port, 40, "backend.retries=0")
    assert result.stop_reason == "error" and result.steps == 5
    assert "'N'" in result.error and "outside 0..1023" in result.error
    assert e.lines()[-1] == "D,0,0"


def test_odometry_follows_a_straight_line_and_a_turn_on_the_spot():
    odo = fs.Odometry(wheel_base=53.0)
    odo.reset(100.0, 100.0, 0.0, (0, 0))
    x, y, h = odo.update((1000, 1000))  # 80 mm each wheel
    assert (x, y, h) == pytest.approx((180.0, 100.0, 0.0))
    turn = round(math.pi / 2 * 53.0 / 2 / 0.08)
    _, _, h = odo.update((1000 - turn, 1000 + turn))
    assert h == pytest.approx(math.pi / 2, abs=1e-3)


def test_battery_steps_like_the_simulator_and_constant_does_not_drain():
    from cambrain.core.arena import BatterySpec
    b = Battery(BatterySpec(initial=3, max=10, cost_per_step=1, recharge_per_step=4))
    b.reset()
    assert [b.step(False, True), b.step(True, False), b.step(True, True)] == [0, 0, 4]
    assert b.level == 4  # 3 - 1 - 1 - 1 + 4
    c = Battery(BatterySpec(initial=3), constant=True)
    c.reset()
    assert c.step(False, False) == 0 and c.level == 3 and c.alive


def test_light_source_inverts_the_simulators_light_law():
    light = np.full(8, 500)
    assert fs.light_distance(light, 600.0) == 600.0 + fs.SENSOR_RING
    light[2] = 50 + 450 // 2
    assert fs.light_distance(light, 600.0) == pytest.approx(300.0 + fs.SENSOR_RING)
    arena = Arena(1000, 1000, lamps=(Lamp(500, 500, 600),))
    assert fs.distance_to_light(arena, 500, 800) == 300.0
    assert fs.distance_to_light(Arena(10, 10), 1, 1) == fs.NO_LAMP_DISTANCE


def test_facts_name_the_declared_sources():
    from cambrain.core.arena import RobotSpec
    arena = Arena(1000, 1000, lamps=(Lamp(850, 850, 600),),
                  regions={"recharge_area": Circle(850, 850, 150), "corner": Box(0, 0, 100, 100)})
    robot = RobotSpec(150, 150, 0.0)
    pose = KheperaSerialBackend(arena, robot, port="loop://")
    assert set(pose.facts()) >= {"distance_to_light", "in_recharge_area", "in_corner", "late"}
    light = KheperaSerialBackend(arena, robot, port="loop://", regions="light")
    assert "in_corner" not in light.facts() and light.light_region_radius == 150.0


def test_the_serial_sensor_ring_is_the_simulated_khepera_s():
    """The serial plugin writes the Khepera's sensor poses itself (no plugin imports
    another): they must be the simulator's, or a mirrored module would reflect wrongly."""
    from cambrain.plugins.khepera.robot import SENSOR_POSES_DEG
    from cambrain.plugins.khepera_serial.facts import SENSOR_POSES_DEG as SERIAL
    np.testing.assert_array_equal(SERIAL, SENSOR_POSES_DEG)
