"""The registry loads built-ins and entry points, and survives broken plugins."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.core import PluginError, Registry, hookimpl
from cambrain.core.registry import BUILTIN_PLUGINS

from .plugin_fixtures import write_distribution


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
    percept = Percept({"ir": np.zeros(8), "light": np.full(8, 500)}, battery=1.0, battery_max=1.0)
    commands = np.array([(c.left, c.right) for c in (wander.act(percept) for _ in range(300))])
    assert np.abs(commands).max() <= 80.0
    assert np.ptp(commands[:, 0] - commands[:, 1]) > 50  # and it still turns both ways


# -- conflicts, load failures, idempotent add (issue 9 part 3, issue 10 part 3) ---------

class Counted:
    """Registers one goal kind and counts how often its hook is called."""

    def __init__(self, kind: str = "counted") -> None:
        self.kind, self.calls = kind, 0

    @hookimpl
    def cambrain_register_goals(self, register):
        self.calls += 1
        register(self.kind, dict)


def test_add_is_idempotent_and_calls_only_the_new_plugins_hooks():
    first, second = Counted("first"), Counted("second")
    reg = Registry(entry_points=False, extra=[first])
    kinds_before = reg.known("goals")
    assert reg.add(first) == () and reg.add(first, "another name") == ()
    assert reg.known("goals") == kinds_before and first.calls == 1
    reg.add(second)
    assert first.calls == 1 and second.calls == 1
    assert {"first", "second"} <= set(reg.known("goals"))


def test_a_failing_plugin_added_twice_is_one_failure():
    class Broken:
        @hookimpl
        def cambrain_register_goals(self, register):
            raise RuntimeError("boom")

    broken = Broken()
    reg = Registry(entry_points=False)
    [failure] = reg.add(broken)
    assert reg.add(broken) == () and reg.failures == [failure]
    reg.add(Counted())  # another plugin does not re-run the broken one either
    assert reg.failures == [failure]


def test_plugins_are_named_readably():
    class Anonymous:
        @hookimpl
        def cambrain_register_goals(self, register):
            register("anon", dict)

    reg = Registry(builtins=(), entry_points=False)
    reg.add(Anonymous())
    reg.add(Anonymous())  # a second instance: same readable name, numbered
    names = [i.name for i in reg.plugins()]
    base = "tests.test_registry.test_plugins_are_named_readably.Anonymous"
    assert names == [base, f"{base}#2"]
    [conflict] = reg.conflicts
    assert conflict.labels == (base, f"{base}#2") and "<" not in str(conflict)


@pytest.mark.parametrize("first", ["", "tryfirst", "trylast"])
@pytest.mark.parametrize("second", ["", "tryfirst", "trylast"])
def test_a_second_masm_is_refused_whatever_its_hook_order(first, second):
    """The issue's bug: trylast used to make the newcomer win and the built-in be blamed."""
    def claimant(option: str):
        class Claimant:
            @hookimpl(**({option: True} if option else {}))
            def cambrain_register_arbiters(self, register):
                register("masm", dict)
        return Claimant()

    reg = Registry(entry_points=False, extra=[claimant(first)])
    reg.add(claimant(second), "second")
    [conflict] = reg.conflicts
    assert conflict.kind == "masm" and conflict.plugins[0] == "cambrain.plugins.masm"
    assert len(conflict.plugins) == 3 and conflict.plugins[2] == "second"
    with pytest.raises(PluginError, match=r"cambrain\.plugins\.masm \(built-in\), .* and second"):
        reg.factory("arbiters", "masm")
    assert "masm" not in reg.known("arbiters") and "priority" in reg.known("arbiters")


@given(claims=st.lists(st.sets(st.sampled_from(["k0", "k1", "k2", "k3"]), max_size=3),
                       min_size=1, max_size=4),
       options=st.lists(st.sampled_from(["", "tryfirst", "trylast"]), min_size=4, max_size=4),
       order=st.randoms(use_true_random=False))
@settings(max_examples=60, deadline=None)
def test_a_kind_is_usable_exactly_when_one_plugin_claims_it(claims, options, order):
    """Invariant over plugin sets, hook options and add order: usable kinds are those with
    one claimant, conflicts those with more, each naming exactly its claimants."""
    def plugin(kinds: set[str], option: str):
        class Claims:
            @hookimpl(**({option: True} if option else {}))
            def cambrain_register_goals(self, register):
                for kind in sorted(kinds):
                    register(kind, dict)
        return Claims()

    plugins = [(f"p{i}", plugin(k, options[i])) for i, k in enumerate(claims)]
    order.shuffle(plugins)
    reg = Registry(builtins=(), entry_points=False)
    for name, p in plugins:
        reg.add(p, name)
    claimants: dict[str, set[str]] = {}
    for i, kinds in enumerate(claims):
        for kind in kinds:
            claimants.setdefault(kind, set()).add(f"p{i}")
    assert set(reg.known("goals")) == {k for k, c in claimants.items() if len(c) == 1}
    assert {c.kind: set(c.plugins) for c in reg.conflicts} == {
        k: c for k, c in claimants.items() if len(c) > 1}
    assert not reg.failures


def test_a_misspelt_hook_name_is_a_failure_with_the_right_spelling():
    class Typo:
        @hookimpl
        def cambrain_register_behavior(self, register):
            register("typo", dict)

        @hookimpl
        def cambrain_register_goals(self, register):
            register("typo_goal", dict)

    reg = Registry(entry_points=False)
    [failure] = reg.add(Typo(), "typo")
    assert failure.error == ("implements cambrain_register_behavior, which is not a cambrain "
                             "hook (did you mean cambrain_register_behaviors?)")
    assert reg.pm.get_plugin("typo") is None and "typo_goal" not in reg.known("goals")
    reg.pm.check_pending()  # nothing unknown was left on the plugin manager
    with pytest.raises(PluginError, match=r"unknown goal kind 'typo_goal' .*\n"
                                          r"plugin typo failed to load: implements"):
        reg.factory("goals", "typo_goal")


def test_a_misspelt_hook_argument_is_a_failure_and_leaves_no_hook_behind():
    class Typo:
        @hookimpl
        def cambrain_register_goals(self, register):
            register("fine", dict)

        @hookimpl
        def cambrain_step(self, recrod):
            pass

    reg = Registry(entry_points=False)
    [failure] = reg.add(Typo(), "typo")
    assert failure.error == ("cambrain_step() takes 'recrod', which the hook does not pass "
                             "(it passes: record)")
    assert all(impl.plugin_name != "typo" for impl in reg.pm.hook.cambrain_step.get_hookimpls())
    assert "fine" not in reg.known("goals")


@pytest.mark.parametrize("raised", [SystemExit(4), GeneratorExit(), ValueError("bad")])
def test_whatever_a_registration_hook_raises_is_a_failure(raised):
    class Raises:
        @hookimpl
        def cambrain_register_goals(self, register):
            register("half_done", dict)  # registered before the raise: not used either
            raise raised

    reg = Registry(entry_points=False)
    [failure] = reg.add(Raises(), "raises")
    assert failure.error.startswith("cambrain_register_goals raised ")
    assert "\n" not in failure.error and "half_done" not in reg.known("goals")
    assert "raises" not in {i.name for i in reg.plugins()}


def test_keyboard_interrupt_in_a_plugin_is_the_users_and_passes_through():
    class Interrupts:
        @hookimpl
        def cambrain_register_goals(self, register):
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        Registry(entry_points=False, extra=[Interrupts()])


def test_register_kept_for_later_is_refused():
    kept = []

    class Keeps:
        @hookimpl
        def cambrain_register_goals(self, register):
            kept.append(register)

    Registry(builtins=(), entry_points=False, extra=[Keeps()])
    with pytest.raises(PluginError, match="called after the hook returned"):
        kept[0]("late", dict)


def test_an_optional_hook_of_another_version_is_allowed():
    class Future:
        @hookimpl(optionalhook=True)
        def cambrain_register_rewards(self, register):
            pass

        @hookimpl
        def cambrain_register_goals(self, register):
            register("future", dict)

    reg = Registry(builtins=(), entry_points=False, extra=[Future()])
    assert not reg.failures and reg.known("goals") == ["future"]


def test_an_explicit_name_that_is_taken_is_a_failure():
    reg = Registry(entry_points=False)
    [failure] = reg.add(Counted(), "cambrain.plugins.masm")
    assert failure.error == ("the plugin name 'cambrain.plugins.masm' is already taken by "
                             "cambrain.plugins.masm (built-in)")


def test_installed_distributions_in_process(tmp_path, monkeypatch):
    """Entry points read from real dist-info folders: a conflict with a built-in, a broken
    import, a name taken twice, all recorded with their distributions; the rest loads."""
    site = write_distribution(tmp_path, "masm-rival", {"masm_rival": "masm_rival_b3"}, {
        "masm_rival_b3/__init__.py": "from cambrain.core import hookimpl\n\n"
                                     "@hookimpl(trylast=True)\n"
                                     "def cambrain_register_arbiters(register):\n"
                                     "    register('masm', dict)\n"})
    write_distribution(tmp_path, "broken-b3", {"broken_b3": "broken_b3"},
                       {"broken_b3/__init__.py": "raise SystemExit('no')\n"}, version="2.5")
    write_distribution(tmp_path, "rival-twin", {"masm_rival": "rival_twin_b3"},
                       {"rival_twin_b3/__init__.py": "raise AssertionError('never imported')\n"})
    monkeypatch.syspath_prepend(str(site))
    reg = Registry()
    failures = {f.name: f for f in reg.failures}
    assert str(failures["broken_b3"]) == ("plugin broken_b3 (broken-b3 2.5) failed to load: "
                                          "import of 'broken_b3' failed: called "
                                          "sys.exit('no') (at broken_b3/__init__.py:1)")
    assert failures["masm_rival"].distribution == "rival-twin"
    assert "rival_twin_b3" not in sys.modules  # a name clash is refused before import
    [conflict] = reg.conflicts
    assert conflict.labels == ("cambrain.plugins.masm (built-in)", "masm_rival (masm-rival 1.0)")
    assert str(conflict).endswith("uninstall or fix masm-rival")
    assert "priority" in reg.known("arbiters")
