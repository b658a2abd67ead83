"""Faults through a real ``cambrain emulate`` process: each ends in a bounded retry (the run
goes on) or a clear error naming the port and the command, and the emulator's log shows
``D,0,0`` last, including when the client is interrupted (SIGINT, SIGTERM) and when the
emulator is SIGKILLed and restarted on the same port. When it is killed and stays dead,
nothing can receive ``D,0,0``: the client says so, and the log ends with the complete
line of the last command the emulator received."""

from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path

import pytest

from cambrain.core import build, load_scenario
from cambrain.plugins.khepera_serial.testing import cambrain_argv, registry, start_emulator
from tests.conftest import ARENAS
from tests.system import default_signals

SIMPLE = ARENAS / "simple.toml"
TCP = ("--listen", "tcp://127.0.0.1:0", "--unthrottled")


def run_against(port: str, steps: int = 30, *sets: str):
    reg = registry()
    sc = load_scenario(SIMPLE, ["backend.kind=khepera-serial", f"backend.port={port}",
                                "backend.realtime=false", "backend.timeout=0.3",
                                f"scenario.max_steps={steps}", *sets], registry=reg)
    built = build(sc, reg)
    return built, built.run()


@pytest.fixture
def emulated(tmp_path):
    started = []

    def start(*options: str, log: Path | None = None):
        e = start_emulator(SIMPLE, (*TCP, *options), log=log or tmp_path / "emulator.log")
        started.append(e)
        return e

    yield start
    for e in started:
        e.stop()


@pytest.mark.parametrize(("options", "kind"), [
    (("--drop", "%25"), "timeout"),
    (("--delay", "N@3", "--delay-seconds", "0.6"), "timeout"),
    (("--garble", "%9"), None),
    (("--short", "%11"), "short"),
    (("--wrong", "%13"), "wrong_command"),
    (("--out-of-range", "N@%4"), "out_of_range"),
], ids=["drop", "delay", "garble", "short", "wrong", "out-of-range"])
def test_a_fault_is_retried_and_the_run_goes_on(emulated, options, kind):
    e = emulated(*options)
    built, result = run_against(e.port, 30)
    assert result.error is None and result.steps == 30
    faults = built.backend.link.faults
    assert sum(faults.values()) >= 1
    if kind is not None:
        assert faults.get(kind, 0) >= 1, faults
    assert e.log_lines()[-1].split("\t")[0] == "D,0,0"


def test_a_hangup_is_reconnected_and_the_run_goes_on(emulated):
    e = emulated("--disconnect-after", "40")
    built, result = run_against(e.port, 30)
    assert result.error is None and result.steps == 30
    assert built.backend.link.faults.get("port_gone", 0) >= 1
    assert e.log_lines()[-1] == "D,0,0"


def test_a_fault_beyond_the_retries_is_a_clear_error_naming_port_and_command(emulated):
    e = emulated("--garble", "N@p1")
    _, result = run_against(e.port, 30, "backend.retries=2")
    assert result.stop_reason == "error" and result.steps == 0
    assert f"port {e.port}: no valid reply to 'N' after 3 tries" in result.error
    assert e.log_lines()[-1] == "D,0,0"


def client(port: str, steps: int, tmp_path: Path, *sets: str) -> subprocess.Popen:
    argv = cambrain_argv("run", str(SIMPLE), "--json", "--rerun", str(tmp_path / "run.rrd"),
                         "--set", "backend.kind=khepera-serial", "--set", f"backend.port={port}",
                         "--set", "scenario.dt=0.02", "--set", "backend.timeout=0.3",
                         "--steps", str(steps), *[a for s in sets for a in ("--set", s)])
    return subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            stdin=subprocess.DEVNULL, cwd=tmp_path, preexec_fn=default_signals)


def wait_for_lines(log: Path, n: int, client: subprocess.Popen, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if log.exists() and log.read_text().count("\n") >= n:
            return
        if client.poll() is not None:
            raise AssertionError(f"the client ended early: {client.stderr.read().decode()}")
        time.sleep(0.05)
    raise AssertionError(f"the log did not reach {n} lines")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_an_interrupted_client_stops_the_robot_and_keeps_its_steps(emulated, tmp_path, sig):
    e = emulated()
    c = client(e.port, 5000, tmp_path)
    wait_for_lines(e.log, 200, c)
    c.send_signal(sig)
    out, err = c.communicate(timeout=30)
    assert c.returncode == 128 + sig, err.decode()
    result = json.loads(out)
    assert result["stop_reason"] in ("interrupted", "terminated") and 0 < result["steps"] < 5000
    assert (tmp_path / "run.rrd").stat().st_size > 0
    assert e.log_lines()[-1] == "D,0,0"


def test_a_killed_emulator_is_reported_and_the_log_ends_with_a_whole_line(emulated, tmp_path):
    e = emulated()
    c = client(e.port, 5000, tmp_path, "backend.retries=2")
    wait_for_lines(e.log, 200, c)
    e.process.kill()
    e.process.wait()
    out, err = c.communicate(timeout=60)
    stderr = err.decode()
    assert c.returncode == 1, stderr
    result = json.loads(out)
    assert result["stop_reason"] == "error" and result["steps"] > 0
    assert f"port {e.port}: no valid reply to" in result["error"] and "port gone" in \
        result["error"]
    assert f"could not send D,0,0 to {e.port}" in stderr
    text = e.log.read_text()
    assert text.endswith("\n")
    assert text.splitlines()[-1].split(",")[0] in {"D", "N", "O", "H"}


def test_an_emulator_restarted_on_its_port_gets_d00(emulated, tmp_path):
    e = emulated()
    c = client(e.port, 800, tmp_path, "backend.retries=50", "backend.reconnect_wait=0.3")
    wait_for_lines(e.log, 200, c)
    e.process.kill()
    e.process.wait()
    port = e.port.rsplit(":", 1)[1]
    again = emulated("--listen", f"tcp://127.0.0.1:{port}", log=e.log)
    assert again.port == e.port
    out, err = c.communicate(timeout=120)
    assert c.returncode == 0, err.decode()
    assert json.loads(out)["steps"] == 800
    assert e.log_lines()[-1] == "D,0,0"


def test_the_emulator_stops_cleanly_on_sigterm(emulated):
    e = emulated()
    assert e.stop() == 0
    assert "emulator stopped" in e.process.stderr.read().decode()


@pytest.mark.parametrize(("options", "words"), [
    (("--listen", "udp://x:1"), "expected tcp://HOST:PORT"),
    (("--listen", "tcp://127.0.0.1:0", "--garble", "x"), "--garble 'x'"),
    (("--pty", "--disconnect-after", "3"), "needs --listen"),
    (("--listen", "tcp://127.0.0.1:0", "--baud", "1000"), "--baud must be one of"),
])
def test_bad_emulator_options_are_one_clean_line(options, words, tmp_path):
    from cambrain.plugins.khepera_serial.testing import emulator_argv
    done = subprocess.run(emulator_argv(SIMPLE, *options), capture_output=True, timeout=60,
                          cwd=tmp_path)
    assert done.returncode == 2
    lines = done.stderr.decode().strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0], lines
