"""docs/real-robot.md's walk-through, run as written: the emulator, two runs against it,
and the log's last line."""

from __future__ import annotations

import re
import shlex
import subprocess

from cambrain.plugins.khepera_serial.testing import cambrain_argv, emulator_argv
from tests.conftest import ROOT

DOC = ROOT / "docs" / "real-robot.md"


def walk_through() -> list[tuple[str, list[str]]]:
    """(command, the lines of output it shows) from the block after the marker."""
    text = DOC.read_text()
    block = re.search(r"<!-- walk-through -->\s*```console\n(.*?)```", text, re.S)
    assert block, "the walk-through block is missing"
    steps: list[tuple[str, list[str]]] = []
    for line in block.group(1).splitlines():
        if line.startswith("$ "):
            steps.append((line[2:], []))
        else:
            steps[-1][1].append(line)
    return steps


def test_the_walk_through_runs_as_written(tmp_path):
    (tmp_path / "arenas").symlink_to(ROOT / "arenas")
    steps = walk_through()
    assert [s[0].split()[:2] for s in steps] == [["cambrain", "emulate"], ["cambrain", "run"],
                                                ["cambrain", "run"], ["tail", "-n"]]
    emulate = shlex.split(steps[0][0])[2:]
    emulator = subprocess.Popen(emulator_argv(*emulate), cwd=tmp_path, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, stdin=subprocess.DEVNULL)
    try:
        first = emulator.stdout.readline().decode()
        pattern = re.escape(steps[0][1][0]).replace("PORT", r"(\d+)")
        m = re.fullmatch(pattern, first.strip())
        assert m, first
        port = m.group(1)
        for command, _ in steps[1:3]:
            argv = shlex.split(command.replace("PORT", port))[1:]
            done = subprocess.run(cambrain_argv(*argv), cwd=tmp_path, capture_output=True,
                                  timeout=120)
            assert done.returncode == 0, done.stderr.decode()
    finally:
        emulator.terminate()
        assert emulator.wait(30) == 0
    tail, shown = steps[3]
    assert (tmp_path / "emulator.log").read_text().splitlines()[-1] == shown[0] == "D,0,0"
    assert tail == "tail -n 1 emulator.log"
