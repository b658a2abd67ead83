"""CLI edges a new user hits: files that cannot be written, clashing flags, pipes, sinks."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from cambrain.cli import main

ROOT = Path(__file__).resolve().parent.parent
SIMPLE = str(ROOT / "arenas" / "simple.toml")


@pytest.mark.parametrize("command", [
    ["run", SIMPLE, "--steps", "5", "--no-rerun"],
    ["evolve", "avoid_obstacle", "--population", "4", "--generations", "1"],
])
def test_a_plot_format_matplotlib_cannot_write_fails_before_the_work(command, tmp_path,
                                                                     capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([*command, "--plot", "out.xyz"]) == 2
    err = capsys.readouterr().err
    assert "--plot out.xyz: cannot write '.xyz' files (use one of:" in err and "png" in err
    assert not list((tmp_path / "runs").glob("*.json"))  # nothing ran to the end


def test_rerun_and_no_rerun_together_are_refused(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["run", SIMPLE, "--no-rerun", "--rerun", "x.rrd"])
    assert exit_.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err


def test_a_closed_pipe_is_not_an_error():
    out = subprocess.run(f"{sys.executable} -m cambrain.cli plugins --json | head -c 10",
                         shell=True, capture_output=True, text=True, timeout=120)
    assert out.stdout == "{\n  \"plugi" and "error" not in out.stderr


def test_a_url_with_no_viewer_is_refused_before_the_run(tmp_path, capsys):
    code = main(["run", SIMPLE, "--steps", "30", "--json",
                 "--rerun", "rerun+http://127.0.0.1:1/proxy"])
    captured = capsys.readouterr()
    assert code == 2 and captured.out == ""
    assert "no viewer answers at 127.0.0.1:1" in captured.err


def test_evolve_flags_are_checked_with_the_limits_they_have(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["evolve", "avoid_obstacle", "--population", "1", "--generations", "1"]) == 2
    assert "population must be in 2..10,000, got 1" in capsys.readouterr().err
    assert main(["evolve", "avoid_obstacle", "--population", "4", "--generations", "1",
                 "--param", "crossed=maybe"]) == 2
    assert "evolve avoid_obstacle: --param crossed: expected true or false, got string 'maybe'" \
        in capsys.readouterr().err
