"""Runs and sweeps lose nothing and corrupt nothing: real subprocesses, real signals, real
recordings read back, real threads.

- SIGTERM and SIGINT stop ``cambrain run`` after a step: the summary is printed, the
  recording holds exactly the steps the summary reports, exit 143 / 130.
- Two concurrent runs of one scenario: the second is refused (exit 2, a message) while the
  first writes the recording; the first's recording is complete and readable.
- A SIGKILLed run leaves the previous recording intact, and does not block the next run.
- ``sweep`` stopped by SIGTERM or SIGINT (inline or on a process pool) writes every finished
  row and marks the rest, exit 143 / 130.
- Observers are per run: two runs in two threads each see exactly their own steps.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from cambrain.core import History, build, default_registry, hookimpl, load_scenario
from cambrain.plugins.rerun import RerunLogger

from .conftest import ARENAS
from .system import default_signals
from .test_rerun_recording import read_recording

SIMPLE = ARENAS / "simple.toml"
PROGRAMMED = ARENAS / "simple-programmed.toml"
LONG = "1000000"  # steps: far more than any test waits for


def start(*args: str, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "cambrain.cli", *args], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_signals)


def finish(proc: subprocess.Popen, timeout: float = 60) -> tuple[int, str, str]:
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f"did not stop within {timeout} s\n{err}")
    return proc.returncode, out, err


def wait_for(condition, proc: subprocess.Popen, timeout: float = 60, what: str = "") -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if proc.poll() is not None:
            pytest.fail(f"exited {proc.returncode} before {what}\n{proc.stderr.read()}")
        if time.monotonic() > deadline:
            proc.kill()
            pytest.fail(f"timed out waiting for {what}")
        time.sleep(0.05)


def partial(path: Path) -> Path:
    return path.with_name(f".{path.name}.partial")


def size(path: Path) -> int:
    try:
        return path.stat().st_size
    except FileNotFoundError:
        return 0


def steps_in(path: Path) -> list[int]:
    return read_recording(path)["robot/battery"].steps.tolist()


# --- signals in `cambrain run` --------------------------------------------------------------


@pytest.mark.parametrize("sig, code, reason", [(signal.SIGTERM, 143, "terminated"),
                                               (signal.SIGINT, 130, "interrupted")])
def test_a_signal_stops_run_with_summary_and_complete_recording(tmp_path, sig, code, reason):
    """The logger sends its buffer every 2,000 steps; the run is stopped after the first
    chunk reached the file, so the last, buffered steps must be flushed at the stop."""
    proc = start("run", str(SIMPLE), "--steps", LONG, "--rerun", "out.rrd", "--json",
                 cwd=tmp_path)
    rec = tmp_path / "out.rrd"
    wait_for(lambda: size(partial(rec)) > 200_000, proc, what="the first chunk of steps")
    time.sleep(0.3)
    proc.send_signal(sig)
    rc, out, err = finish(proc)
    assert rc == code, err
    result = json.loads(out)
    assert result["stop_reason"] == reason and result["recording"] == "out.rrd"
    n = result["steps"]
    assert n > 2000
    assert steps_in(rec) == list(range(n))
    assert read_recording(rec)["robot/battery"].scalars()[-1] == result["battery_final"]
    assert not partial(rec).exists()


def test_sigterm_prints_the_table_summary(tmp_path):
    proc = start("run", str(PROGRAMMED), "--steps", LONG, cwd=tmp_path)
    rec = tmp_path / "runs" / "simple-programmed-seed1.rrd"
    wait_for(lambda: size(partial(rec)) > 0, proc, what="the recording to start")
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    rc, out, err = finish(proc)
    assert rc == 143, err
    assert "terminated by SIGTERM" in out and "recording: runs/simple-programmed-seed1.rrd" in out
    survived = next(line for line in out.splitlines() if "steps survived" in line)
    n = int(survived.split("│")[2])
    assert n > 0 and steps_in(rec) == list(range(n))


# --- two runs, one recording ------------------------------------------------------------------


def test_a_second_run_of_the_same_recording_is_refused_while_the_first_writes(tmp_path):
    rec = tmp_path / "runs" / "simple-seed1.rrd"
    first = start("run", str(SIMPLE), "--steps", LONG, "--json", cwd=tmp_path)
    wait_for(lambda: size(partial(rec)) > 0, first, what="the first run to take the file")
    second = subprocess.run([sys.executable, "-m", "cambrain.cli", "run", str(SIMPLE),
                             "--steps", "50"], cwd=tmp_path, capture_output=True, text=True,
                            timeout=120)
    assert first.poll() is None, "the first run ended too early for the test"
    first.send_signal(signal.SIGTERM)
    rc, out, err = finish(first)
    assert second.returncode == 2, second.stderr
    lines = second.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in second.stderr
    assert "runs/simple-seed1.rrd is being written by another run" in lines[0]
    assert "--rerun" in lines[0]
    assert "steps survived" not in second.stdout  # refused before the run
    assert rc == 143, err
    assert steps_in(rec) == list(range(json.loads(out)["steps"]))
    # once the first has ended, the same command runs and replaces the recording whole
    again = subprocess.run([sys.executable, "-m", "cambrain.cli", "run", str(SIMPLE),
                            "--steps", "50"], cwd=tmp_path, capture_output=True, text=True,
                           timeout=120)
    assert again.returncode == 0, again.stderr
    assert steps_in(rec) == list(range(50)) and not partial(rec).exists()


def test_a_killed_run_leaves_the_previous_recording_whole_and_blocks_nothing(tmp_path):
    rec = tmp_path / "out.rrd"
    args = ["run", str(SIMPLE), "--rerun", "out.rrd", "--steps"]
    assert finish(start(*args, "120", cwd=tmp_path))[0] == 0
    assert steps_in(rec) == list(range(120))
    killed = start(*args, LONG, cwd=tmp_path)
    wait_for(lambda: size(partial(rec)) > 200_000, killed, what="the killed run to record")
    killed.kill()
    killed.wait(timeout=30)
    assert steps_in(rec) == list(range(120))  # untouched: the new steps were in .partial
    assert finish(start(*args, "80", cwd=tmp_path))[0] == 0  # the kernel dropped the lock
    assert steps_in(rec) == list(range(80)) and not partial(rec).exists()


def test_two_loggers_for_one_file_in_one_process_the_second_is_refused(tmp_path):
    from cambrain.core import CambrainError

    scenario = load_scenario(SIMPLE, ["scenario.max_steps=10"])
    a, b = RerunLogger(str(tmp_path / "x.rrd")), RerunLogger(str(tmp_path / "x.rrd"))
    a.claim(scenario)
    with pytest.raises(CambrainError, match="is being written by another run"):
        b.claim(scenario)
    a.release()
    b.claim(scenario)
    b.release()
    assert not list(tmp_path.iterdir())  # a released claim leaves nothing behind


# --- signals in `cambrain sweep` ----------------------------------------------------------


def sweep_rows(path: Path) -> list[dict[str, str]]:
    return list(csv.DictReader(path.open()))


@pytest.mark.parametrize("sig, code, pool", [(signal.SIGTERM, 143, False),
                                             (signal.SIGINT, 130, False),
                                             (signal.SIGTERM, 143, True)])
def test_a_stopped_sweep_keeps_every_finished_run(tmp_path, sig, code, pool):
    seeds = 200
    out_csv = tmp_path / "r.csv"
    (tmp_path / "r.csv").write_text("an earlier sweep\n")
    extra = ["--workers", "2"] if pool else []
    proc = start("sweep", str(PROGRAMMED), "--seeds", f"0:{seeds}", "--steps", "400",
                 "--out", "r.csv", "--json", *extra, cwd=tmp_path)
    deadline = time.monotonic() + 120.0  # imports, then some runs finish (each well under 1 s)
    while True:  # until the file being rewritten holds a finished run, however loaded the machine
        assert proc.poll() is None, "the sweep ended too early for the test"
        # nothing half-written meanwhile: the earlier file, or a whole one of this sweep's
        # rows (it is rewritten atomically while the sweep runs, so that --resume has them)
        if out_csv.read_text() != "an earlier sweep\n":
            rows = sweep_rows(out_csv)
            assert [int(r["seed"]) for r in rows] == list(range(seeds))
            if any(r["stop_reason"] in ("max_steps", "battery_empty") for r in rows):
                break
        assert time.monotonic() < deadline, "no run finished within 120 s"
        time.sleep(0.2)
    stopped_at = time.monotonic()
    proc.send_signal(sig)
    rc, out, err = finish(proc)
    assert time.monotonic() - stopped_at < 15, "the sweep did not stop promptly"
    assert rc == code, err
    rows = sweep_rows(out_csv)
    assert [int(r["seed"]) for r in rows] == list(range(seeds))  # every row, in order
    finished = [r for r in rows if r["stop_reason"] in ("max_steps", "battery_empty")]
    unfinished = [r for r in rows if r["stop_reason"] in ("not run", "interrupted",
                                                          "terminated")]
    assert finished and unfinished and len(finished) + len(unfinished) == seeds
    assert all(r["steps"] == "400" for r in finished if r["stop_reason"] == "max_steps")
    assert all(r["steps"] == "" for r in unfinished if r["stop_reason"] == "not run")
    data = json.loads(out)
    assert data["stopped"] == ("terminated" if sig == signal.SIGTERM else "interrupted")
    assert sum(s["runs"] for s in data["summary"]) == len(finished)
    assert f"{len(finished)} of {seeds} runs finished" in err


# --- observers per run ------------------------------------------------------------------------


def test_two_runs_in_two_threads_each_record_exactly_their_own_steps():
    registry = default_registry()
    scenarios = [load_scenario(SIMPLE, ["scenario.max_steps=300", f"scenario.seed={seed}"],
                               registry=registry) for seed in (1, 2)]
    alone = []
    for scenario in scenarios:  # each run by itself, for reference
        history = History()
        build(scenario, registry).run([history])
        alone.append(history)
    assert alone[0].poses.tolist() != alone[1].poses.tolist()

    together = [History(), History()]
    barrier = threading.Barrier(2, timeout=30)

    class StartTogether:
        @hookimpl
        def cambrain_run_started(self, run):
            barrier.wait()

    class Interleave:  # hands the GIL over every step, so the runs truly interleave
        @hookimpl
        def cambrain_step(self, record):
            time.sleep(0)

    runs = [build(s, registry) for s in scenarios]
    errors: list[BaseException] = []

    def go(i: int) -> None:
        try:
            result = runs[i].run([together[i], StartTogether(), Interleave()])
            assert result.steps == 300, result.error
        except BaseException as exc:
            errors.append(exc)

    threads = [threading.Thread(target=go, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert not errors, errors
    for mine, reference in zip(together, alone, strict=True):
        assert len(mine) == 300
        assert mine.poses.tolist() == reference.poses.tolist()
        assert mine.selected == reference.selected
    assert not any(isinstance(p, History | StartTogether | Interleave)
                   for p in registry.pm.get_plugins())


def test_a_run_stopped_from_another_thread_stops_at_a_step_boundary(tmp_path):
    """What the CLI's signal handler does, from a thread: the result, the observers and the
    recording agree on the number of steps."""
    scenario = load_scenario(SIMPLE, ["scenario.max_steps=1000000"])
    built = build(scenario)
    history, logger = History(), RerunLogger(str(tmp_path / "t.rrd"), chunk_steps=64)

    class StopAt:
        @hookimpl
        def cambrain_step(self, record):
            if record.step == 500:
                threading.Thread(target=built.stop, args=("terminated",)).start()

    result = built.run([history, logger, StopAt()])
    assert result.stop_reason == "terminated" and result.error == "terminated by SIGTERM"
    assert 500 < result.steps < 1_000_000 and len(history) == result.steps
    assert steps_in(Path(result.recording)) == list(range(result.steps))
    assert built.stop() is False  # already asked: a second signal would raise instead


@pytest.mark.skipif(os.name != "posix", reason="POSIX signals")
def test_sigterm_outside_any_run_exits_143(tmp_path):
    """A signal while nothing is running (here: during the sweep's wait on its pool, before
    any run ended) still ends the command with the signal's exit status."""
    proc = start("sweep", str(PROGRAMMED), "--seeds", "0:4", "--steps", LONG, "--workers", "2",
                 "--out", "r.csv", cwd=tmp_path)
    time.sleep(5.0)
    proc.send_signal(signal.SIGTERM)
    rc, _, err = finish(proc, timeout=30)
    assert rc == 143, err
    assert [r["stop_reason"] for r in sweep_rows(tmp_path / "r.csv")] == ["not run"] * 4
