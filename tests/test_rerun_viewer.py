"""The real rerun viewer, headless on a Vulkan software driver, shows a ``cambrain run``.

Skipped (with the reason) on a machine without a Vulkan driver (Debian's
``mesa-vulkan-drivers``), which is looked for before any viewer starts; under CI, which
installs it (``.ci/run``), a missing driver fails these tests instead.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from .net import free_port, unavailable
from .system import vulkan_missing
from .test_rerun_recording import SIMPLE

pytestmark = pytest.mark.viewer


@pytest.fixture(autouse=True)
def vulkan_driver() -> None:
    """Skip (fail under CI) before a viewer is started on a machine that cannot render."""
    reason = vulkan_missing()
    if reason:
        unavailable(reason)

WINDOW = (1400, 800)
WALL = np.array([200, 200, 200]) / 255
OBSTACLE = np.array([170, 90, 40]) / 255


class HeadlessViewer:
    """``rerun --headless --renderer vulkan`` on a file, in its own process group."""

    def __init__(self, recording: Path, log: Path) -> None:
        if shutil.which("rerun") is None:
            unavailable("the rerun viewer binary is not installed")
        self.port = free_port()
        self.log = log
        self.proc = subprocess.Popen(
            ["rerun", "--headless", "--renderer", "vulkan", "--window-size",
             f"{WINDOW[0]}x{WINDOW[1]}", "--port", str(self.port), str(recording)],
            stdout=log.open("w"), stderr=subprocess.STDOUT, start_new_session=True)

    @property
    def url(self) -> str:
        return f"rerun+http://127.0.0.1:{self.port}/proxy"

    def wait_ready(self, timeout: float = 30.0) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                tail = self.log.read_text()[-600:]
                unavailable(f"the headless viewer could not start with Vulkan: {tail}")
            try:
                socket.create_connection(("127.0.0.1", self.port), timeout=0.5).close()
                return
            except OSError:
                time.sleep(0.2)
        unavailable(f"the headless viewer did not listen within {timeout:.0f} s")

    def close(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(timeout=10)


def screenshot(recording: Path, out: Path, log: Path, step: int,
               settle: float = 1.0) -> np.ndarray:
    """Open ``recording`` headless, move the cursor to ``step``, save a screenshot to ``out``."""
    from rerun.experimental import ViewerClient

    viewer = HeadlessViewer(recording, log)
    try:
        viewer.wait_ready()
        client = ViewerClient(viewer.url)
        deadline = time.monotonic() + 30
        while client.get_state().active_recording is None:  # the file is still loading
            if time.monotonic() > deadline:
                pytest.fail("the viewer never made the recording active")
            time.sleep(0.3)
        client.set_time("step", sequence=step, play_state="paused")
        time.sleep(settle)  # let the views settle (the rasterizer is slow)
        client.save_screenshot(str(out.resolve()))
        deadline = time.monotonic() + 15
        while not (out.exists() and out.stat().st_size) and time.monotonic() < deadline:
            time.sleep(0.2)
        return imread(out)[..., :3]
    finally:
        viewer.close()


def record(tmp_path: Path, steps: int, *extra: str) -> Path:
    out = subprocess.run([sys.executable, "-m", "cambrain.cli", "run", str(SIMPLE), "--steps",
                          str(steps), *extra], cwd=tmp_path, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    return tmp_path / "runs" / "simple-seed1.rrd"


def near(image: np.ndarray, colour: np.ndarray, tol: float = 0.06) -> int:
    return int((np.abs(image - colour).max(axis=-1) < tol).sum())


def test_headless_viewer_shows_the_arena(tmp_path):
    steps = 1500
    recording = record(tmp_path, steps)
    image = screenshot(recording, tmp_path / "viewer.png", tmp_path / "viewer.log", steps - 1)
    assert image.shape[:2] == (WINDOW[1], WINDOW[0]) or image.shape[0] >= WINDOW[1]
    arena = image[:, : image.shape[1] * 3 // 5]  # the arena view is the left 3/5
    assert near(arena, WALL) > 2000, "the arena's border walls are not on screen"
    assert near(arena, OBSTACLE) > 2000, "the obstacles are not on screen"
    colours = {tuple(c) for c in (image.reshape(-1, 3) * 255).round().astype(int)[::5]}
    assert len(colours) > 200, "a blank or error frame"
    edges = np.abs(np.diff(image.mean(axis=-1), axis=1)) > 0.15
    assert edges.sum() > 5000, "too few edges for an arena beside plots"


SPAWN_PORT = 9876  # where rr.spawn starts its viewer


def test_rerun_spawn_opens_a_viewer_that_receives_the_run(tmp_path):
    """``--rerun spawn``: the SDK starts ``rerun`` from PATH. A wrapper first on PATH makes
    that viewer headless (this machine has no display) and notes its pid so the test can
    stop it (it outlives the run: rr.spawn detaches it); what the viewer then shows is
    checked on a screenshot."""
    import rerun_cli  # the viewer binary itself (the ``rerun`` script only launches it)

    real = Path(rerun_cli.__file__).with_name("rerun")
    if not real.exists():
        unavailable(f"the rerun viewer binary is not at {real}")
    try:
        socket.create_connection(("127.0.0.1", SPAWN_PORT), timeout=0.5).close()
        unavailable(f"port {SPAWN_PORT} is taken; --rerun spawn would reuse that viewer")
    except OSError:
        pass
    bin_dir, pid_file, log = tmp_path / "bin", tmp_path / "viewer.pid", tmp_path / "viewer.log"
    bin_dir.mkdir()
    wrapper = bin_dir / "rerun"
    wrapper.write_text(f"#!/bin/sh\necho $$ > '{pid_file}'\nexec '{real}' --headless "
                       f"--renderer vulkan --window-size {WINDOW[0]}x{WINDOW[1]} \"$@\" "
                       f">'{log}' 2>&1\n")
    wrapper.chmod(0o755)
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}"}
    steps = 600
    try:
        out = subprocess.run([sys.executable, "-m", "cambrain.cli", "run", str(SIMPLE),
                              "--steps", str(steps), "--rerun", "spawn"], cwd=tmp_path,
                             env=env, capture_output=True, text=True, timeout=300)
        assert out.returncode == 0, out.stderr
        assert pid_file.exists(), "rr.spawn did not start the rerun on PATH"
        assert not (tmp_path / "runs").exists()  # nothing written locally
        from rerun.experimental import ViewerClient

        client = ViewerClient(f"rerun+http://127.0.0.1:{SPAWN_PORT}/proxy")
        deadline = time.monotonic() + 30
        while client.get_state().active_recording is None:
            assert time.monotonic() < deadline, "the spawned viewer has no recording"
            time.sleep(0.3)
        client.set_time("step", sequence=steps - 1, play_state="paused")
        time.sleep(1.0)
        shot = tmp_path / "spawned.png"
        client.save_screenshot(str(shot))
        deadline = time.monotonic() + 15
        while not (shot.exists() and shot.stat().st_size) and time.monotonic() < deadline:
            time.sleep(0.2)
        arena = imread(shot)[..., :3][:, : WINDOW[0] * 3 // 5]
        assert near(arena, WALL) > 2000 and near(arena, OBSTACLE) > 2000
    finally:
        if pid_file.exists():
            with contextlib.suppress(ProcessLookupError):
                os.kill(int(pid_file.read_text()), signal.SIGTERM)


if __name__ == "__main__":  # the README's picture: python -m tests.test_rerun_viewer OUT.png
    import tempfile

    target = Path(sys.argv[1] if len(sys.argv) > 1 else "docs/images/viewer.png").resolve()
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        rrd = record(Path(tmp), 2000, "--set", "arbiter.kind=masm")
        screenshot(rrd, target, Path(tmp) / "viewer.log", 1999, settle=5.0)
    print(target)
