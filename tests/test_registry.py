"""The registry loads built-ins and entry points, and survives broken plugins."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from cambrain.core import PluginError, Registry, hookimpl
from cambrain.core.registry import BUILTIN_PLUGINS


def test_builtins_provide_the_design_kinds():
    reg = Registry(entry_points=False)
    assert not reg.failures, reg.failures
    assert {"recharge", "go_straight", "avoid_obstacle", "follow_light"} <= set(
        reg.known("behaviors"))
    assert "priority" in reg.known("arbiters")
    assert {"in_region", "threshold", "fact_below", "fact_above"} <= set(reg.known("sensors"))
    assert {"battery_deficit", "battery_below"} <= set(reg.known("goals"))


def test_a_plugin_that_fails_to_import_is_named_and_the_rest_load():
    reg = Registry(builtins=(*BUILTIN_PLUGINS, "cambrain_no_such_plugin"), entry_points=False)
    assert [f.name for f in reg.failures] == ["cambrain_no_such_plugin"]
    assert "ModuleNotFoundError" in reg.failures[0].error
    assert "priority" in reg.known("arbiters")


def test_a_plugin_whose_registration_raises_is_named():
    class Broken:
        @hookimpl
        def cambrain_register_sensors(self, register):
            raise RuntimeError("boom")

    reg = Registry(entry_points=False, extra=[Broken()])
    assert any("boom" in f.error and "cambrain_register_sensors" in f.error
               for f in reg.failures)
    assert "threshold" in reg.known("sensors")


def test_duplicate_kind_is_a_conflict_that_names_both_plugins_and_is_never_used():
    class Dup:
        @hookimpl
        def cambrain_register_arbiters(self, register):
            register("priority", object)

    reg = Registry(entry_points=False, extra=[Dup()])
    [conflict] = reg.conflicts
    assert (conflict.category, conflict.kind) == ("arbiters", "priority")
    assert conflict.plugins == ("cambrain.plugins.arbiters", "tests.test_registry."
                                "test_duplicate_kind_is_a_conflict_that_names_both_plugins_"
                                "and_is_never_used.Dup")
    assert "priority" not in reg.known("arbiters")
    with pytest.raises(PluginError, match=r"cambrain.plugins.arbiters \(built-in\) and "
                                          r"tests\.test_registry\..*\.Dup; cambrain will not"):
        reg.factory("arbiters", "priority")


def test_unknown_kind_error_lists_known():
    reg = Registry(entry_points=False)
    with pytest.raises(PluginError, match=r"known kinds: .*priority"):
        reg.factory("arbiters", "nope")


def test_entry_point_plugin_is_found():
    """The example package (installed by CI) registers ``wander`` through the entry point."""
    try:
        import cambrain_wander  # noqa: F401
    except ImportError:
        if os.environ.get("CI"):
            raise
        pytest.skip("examples/cambrain-wander is not installed "
                    "(pip install examples/cambrain-wander)")
    reg = Registry()
    assert "wander" in reg.known("behaviors")
    info = next(i for i in reg.plugins() if i.name == "wander")
    assert info.distribution == "cambrain-wander" and info.version == "0.1.0"


def test_plugins_command_json():
    out = subprocess.run([sys.executable, "-m", "cambrain.cli", "plugins", "--json"],
                         capture_output=True, text=True, check=True)
    data = json.loads(out.stdout)
    names = {p["name"]: p for p in data["plugins"]}
    assert names["cambrain.plugins.arbiters"]["kinds"]["arbiters"][0] == "priority"
    assert names["cambrain.plugins.arbiters"]["distribution"] == "cambrain"
    assert data["failures"] == []


def test_a_scenario_runs_with_the_entry_point_plugin(tmp_path):
    """examples/cambrain-wander/wander.toml uses the third-party kind ``wander``."""
    try:
        import cambrain_wander  # noqa: F401
    except ImportError:
        if os.environ.get("CI"):
            raise
        pytest.skip("examples/cambrain-wander is not installed")
    root = Path(__file__).resolve().parent.parent
    scenario = root / "examples" / "cambrain-wander" / "wander.toml"
    out = subprocess.run([sys.executable, "-m", "cambrain.cli", "run", str(scenario),
                          "--steps", "600", "--no-rerun", "--json"],
                         capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert result["steps"] == 600 and result["selections"]["wandering"] > 300
    assert result["distance"] > 500  # it really wanders (mm)


def test_the_example_wanderer_never_asks_for_more_than_its_speed():
    cambrain_wander = pytest.importorskip("cambrain_wander") if not os.environ.get("CI") \
        else __import__("cambrain_wander")
    import numpy as np

    from cambrain.core import Percept

    wander = cambrain_wander.Wander(speed=80, every=3, max_turn=1.0)
    wander.reset(np.random.default_rng(0))
    percept = Percept(ir=np.zeros(8), light=np.full(8, 500), battery=1.0, battery_max=1.0)
    commands = np.array([(c.left, c.right) for c in (wander.act(percept) for _ in range(300))])
    assert np.abs(commands).max() <= 80.0
    assert np.ptp(commands[:, 0] - commands[:, 1]) > 50  # and it still turns both ways
