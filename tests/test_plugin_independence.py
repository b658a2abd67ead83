"""No plugin imports another (a task gets its simulator through the registry), no
Khepera limit is written outside the Khepera plugins, and the assessment script runs from
an installed package, not only from a source checkout."""

from __future__ import annotations

import ast
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from cambrain.core import load_scenario

ROOT = Path(__file__).resolve().parent.parent
PLUGINS = ROOT / "cambrain" / "plugins"
#: The Khepera's own plugins: the simulator and the serial link to the real robot.
KHEPERA_HOMES = ("cambrain/plugins/khepera/", "cambrain/plugins/khepera_serial/")


def test_no_plugin_imports_another_plugin():
    found = []
    for path in sorted(PLUGINS.rglob("*.py")):
        own = path.relative_to(PLUGINS).parts[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            for name in names:
                parts = name.split(".")
                if parts[:2] == ["cambrain", "plugins"] and len(parts) > 2 and parts[2] != own:
                    found.append(f"{path.relative_to(ROOT)}:{node.lineno}: {name}")
    assert not found, "plugins importing other plugins:\n" + "\n".join(found)


def test_the_issue_grep_finds_no_khepera_limit_outside_the_khepera_plugins():
    """issue 10: ``grep -rnE "1023|80\\.0|\\b500\\b" cambrain --include=*.py | grep -v
    plugins/khepera/``; a thousands separator (``1,500``) is not a reading limit."""
    out = subprocess.run(["grep", "-rnE", r"1023|80\.0|\b500\b", "cambrain", "--include=*.py"],
                         capture_output=True, text=True, cwd=ROOT).stdout
    hits = [line for line in out.splitlines()
            if not line.startswith(KHEPERA_HOMES) and not re.search(r"\d,500\b", line)]
    assert not hits, "\n".join(hits)


def test_assess_runs_from_an_installed_package(tmp_path):
    """Only the ``cambrain`` package, as pip installs it: no ``arenas/`` beside it."""
    shutil.copytree(ROOT / "cambrain", tmp_path / "site" / "cambrain",
                    ignore=shutil.ignore_patterns("__pycache__"))
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "site")}
    out = subprocess.run([sys.executable, "-m", "cambrain.plugins.codi.assess", "--robots",
                          "2", "--steps", "5"], capture_output=True, text=True, env=env,
                         cwd=tmp_path, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("| avoid_obstacle:") == 3 and out.stdout.count("| follow_light:") == 3


def test_the_shipped_assessment_arenas_are_the_repositorys_and_are_package_data():
    from cambrain.plugins.codi.assess import ARENAS, shipped_arena

    for name in ("chaotic", "simple"):
        assert shipped_arena(name) == load_scenario(ROOT / "arenas" / f"{name}.toml").arena, (
            f"cambrain/plugins/codi/{ARENAS}/{name}.toml differs from arenas/{name}.toml: "
            "copy it again (the figures in docs/codi.md are measured in it)")
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    globs = data["tool"]["setuptools"]["package-data"]["cambrain.plugins.codi"]
    assert f"{ARENAS}/*" in globs


def test_the_modules_have_no_khepera_fallback():
    """The Khepera's readings and speed limit are the spec's; nothing stands in for them."""
    from cambrain.plugins.codi import controller, io_mapping
    from cambrain.plugins.programmed import braitenberg

    assert not hasattr(io_mapping, "default_reading")
    assert not hasattr(controller, "_default_speed")
    with pytest.raises(ValueError, match="backend's spec"):
        braitenberg.AvoidObstacle().reset(None)  # unbound: no reading to steer by
