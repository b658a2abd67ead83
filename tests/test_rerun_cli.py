"""``cambrain run`` and its recordings: the default file, --rerun FILE/URL, --no-rerun, --plot."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cambrain.cli import main, run_cmd
from cambrain.core import hookimpl, load_scenario, run_scenario
from cambrain.plugins.rerun import RerunLogger

from .net import free_port, unavailable
from .plugin_fixtures import registry_with_breaks_down
from .test_rerun_recording import SIMPLE, read_recording


def cambrain(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cambrain.cli", "run", str(SIMPLE), *args],
                          capture_output=True, text=True, cwd=cwd, timeout=300)


def test_run_saves_the_default_recording_and_says_how_to_open_it(tmp_path):
    out = cambrain("--steps", "150", "--seed", "3", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    path = tmp_path / "runs" / "simple-seed3.rrd"
    assert path.is_file()
    assert "rerun runs/simple-seed3.rrd" in out.stdout.replace("\n", "")
    assert read_recording(path)["robot/battery"].steps.tolist() == list(range(150))


def test_rerun_file_json_and_plot(tmp_path):
    out = cambrain("--steps", "120", "--rerun", "out/mine.rrd", "--plot", "fig.png", "--json",
                   cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert '"recording": "out/mine.rrd"' in out.stdout
    assert len(read_recording(tmp_path / "out" / "mine.rrd")["world/robot"].steps) == 120
    assert (tmp_path / "fig.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (tmp_path / "runs").exists()


def test_no_rerun_writes_nothing(tmp_path):
    out = cambrain("--steps", "50", "--no-rerun", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert not (tmp_path / "runs").exists() and "recording:" not in out.stdout


def test_a_bad_rerun_argument_is_one_clear_error(tmp_path):
    out = cambrain("--steps", "10", "--rerun", "somewhere", cwd=tmp_path)
    assert out.returncode == 2
    assert "--rerun must be 'spawn'" in out.stderr and "Traceback" not in out.stderr


def test_a_failing_cli_run_keeps_its_recording(tmp_path, monkeypatch, capsys):
    """A module that raises stops the run with an error and exit 1; the steps so far stay
    in the recording. (The CLI's registry gets the test plugin; the rest is the real CLI.)"""
    reg = registry_with_breaks_down()
    monkeypatch.setattr(run_cmd, "default_registry", lambda: reg)
    monkeypatch.chdir(tmp_path)
    code = main(["run", str(SIMPLE), "--steps", "3000",
                 "--set", "behaviors.going_straight.kind=breaks_down"])
    out = capsys.readouterr().out.replace("\n", "")
    assert code == 1
    assert "behaviour 'going_straight' failed at step" in out and "overheated" in out
    rec = read_recording(tmp_path / "runs" / "simple-seed1.rrd")
    steps = rec["robot/battery"].steps
    assert 5 <= len(steps) < 3000 and steps.tolist() == list(range(len(steps)))


def _wait_for_port(port: int, proc: subprocess.Popen, timeout: float = 20.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            unavailable(f"the rerun binary exited with {proc.returncode}")
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            return
        except OSError:
            time.sleep(0.2)
    unavailable(f"the rerun binary did not listen on port {port} within {timeout:.0f} s")


@pytest.mark.filterwarnings("ignore:RRD file has no footer")  # the server is still writing
def test_streaming_to_a_url(tmp_path):
    """A rerun server that saves what it receives stands in for a remote viewer."""
    port, saved = free_port(), tmp_path / "received.rrd"
    proc = subprocess.Popen(["rerun", "--port", str(port), "--save", str(saved)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        _wait_for_port(port, proc)
        scenario = load_scenario(SIMPLE, ["scenario.max_steps=80"])
        result = run_scenario(scenario, observers=[
            RerunLogger(f"rerun+http://127.0.0.1:{port}/proxy")])
        assert result.recording is None  # nothing local to point at
        deadline = time.monotonic() + 20
        rows = 0
        while time.monotonic() < deadline and rows < 80:
            time.sleep(0.3)
            if saved.exists() and saved.stat().st_size:
                rec = read_recording(saved)
                rows = len(rec["robot/battery"].steps) if "robot/battery" in rec else 0
        assert rows == 80
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=10)


def test_plot_says_where_it_wrote_its_file(tmp_path):
    out = cambrain("--steps", "40", "--no-rerun", "--plot", "figs/run.png", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "plot: figs/run.png" in out.stdout.splitlines()
    assert (tmp_path / "figs" / "run.png").read_bytes()[:4] == b"\x89PNG"
    out = cambrain("--steps", "40", "--no-rerun", "--plot", "run.png", "--json", cwd=tmp_path)
    assert out.returncode == 0 and json.loads(out.stdout)["plot"] == "run.png"


def test_an_unwritable_recording_is_refused_before_the_run(tmp_path):
    """Exit 2 and one line, as for --plot, not exit 1 inside the summary after the work."""
    (tmp_path / "runs").write_text("a file where the recordings folder would be\n")
    out = cambrain("--steps", "20000", cwd=tmp_path)
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.strip() == (
        "error: cannot write the recording runs/simple-seed1.rrd: runs is a file, not a "
        "folder; choose another FILE.rrd with --rerun, or --no-rerun")


def test_a_recording_is_written_beside_its_path_and_renamed_at_the_end(tmp_path):
    """During the run the recording is '.NAME.partial' (an earlier recording stays whole);
    at the end it replaces NAME, also when the run fails."""
    seen = []

    class Look:
        @hookimpl
        def cambrain_step(self, record):
            if record.step == 5:
                seen.append(sorted(p.name for p in tmp_path.iterdir()))

    (tmp_path / "x.rrd").write_bytes(b"an earlier recording")
    scenario = load_scenario(SIMPLE, ["scenario.max_steps=20"])
    result = run_scenario(scenario, observers=[RerunLogger(str(tmp_path / "x.rrd")), Look()])
    assert seen == [[".x.rrd.partial", "x.rrd"]]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.rrd"]
    assert result.recording == str(tmp_path / "x.rrd")
    assert read_recording(tmp_path / "x.rrd")["robot/battery"].steps.tolist() == list(range(20))
