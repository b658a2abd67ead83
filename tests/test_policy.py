"""The ``policy`` behaviour kind: any importable callable, observation -> action, as a module
coordinated by an arbiter like any other (issue 10, part 5)."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from cambrain.core import (
    History,
    ScenarioError,
    build,
    load_scenario,
    parse_scenario,
    run_scenario,
)
from cambrain.core.observation import BATTERY
from cambrain.plugins.policy.handwritten import follow_light
from tests.gym_fixtures import require_gymnasium

ROOT = Path(__file__).resolve().parent.parent
POLICY = ROOT / "arenas" / "simple-policy.toml"
KEY = "behaviors.following_light.callable"
HERE = "tests.test_policy"


# -- policies the tests name (importable as tests.test_policy:NAME) -------------------------

def three_numbers(observation):
    return 0.1, 0.2, 0.3


def not_a_number(observation):
    return float("nan"), 0.0


def reads_sonar(observation):
    return observation["sonar"][0], 0.0


def divides_by_zero(observation):
    return 1 / 0, 0.0


class Later:
    """Fine for ``after`` calls (the build's trial is the first), then NaN."""

    after = 3

    def __init__(self) -> None:
        self.calls = 0

    def __call__(self, observation):
        self.calls += 1
        return (0.5, 0.5) if self.calls <= self.after else (np.nan, 0.5)


class Jittery:
    """A stateful policy: noise from the Generator its reset receives."""

    def __init__(self) -> None:
        self.rng = None
        self.resets = 0

    def reset(self, rng):
        self.rng, self.resets = rng, self.resets + 1

    def __call__(self, observation):
        if self.rng is None:  # the build's trial
            return 0.0, 0.0
        return tuple(0.5 + 0.2 * self.rng.standard_normal(2))


class Spy:
    """The light follower, keeping every observation it is given."""

    seen: list = []

    def __call__(self, observation):
        self.seen.append(observation)
        return follow_light(observation)


NOT_CALLABLE = 42


class WantsArguments:
    def __init__(self, size):
        self.size = size


# -- errors --------------------------------------------------------------------------------

@pytest.mark.parametrize(("target", "says"), [
    ("no.such.module:policy", "module 'no.such.module' cannot be imported (ModuleNotFoundError"),
    (f"{HERE}:nothing_here", "'tests.test_policy' has no attribute 'nothing_here'"),
    (f"{HERE}:NOT_CALLABLE", "is a int, not callable"),
    (f"{HERE}:WantsArguments", "the class cannot be instantiated without arguments"),
    ("tests/test_policy.py:follow", "must look like 'package.module:function'"),
    ("cambrain.plugins.policy.handwritten", "must look like 'package.module:function'"),
    (f"{HERE}:three_numbers", "returned an unusable action: an action must be (left, right): "
                              "shape (2,), got shape (3,)"),
    (f"{HERE}:not_a_number", "an action must be finite numbers, got (nan, 0.0)"),
    (f"{HERE}:reads_sonar", "raised KeyError: 'sonar'"),
    (f"{HERE}:divides_by_zero", "raised ZeroDivisionError: division by zero"),
])
def test_a_bad_callable_is_refused_at_build_naming_the_key_and_the_callable(target, says):
    scenario = load_scenario(POLICY, overrides=[f"{KEY}={target!r}".replace("'", '"')])
    with pytest.raises(ScenarioError) as err:
        build(scenario)
    assert err.value.key == KEY
    assert says in err.value.detail
    assert str(POLICY) in str(err.value)
    if ":" in target and "/" not in target:
        assert repr(target) in err.value.detail


def test_a_callable_that_is_not_a_string_is_refused():
    scenario = load_scenario(POLICY, overrides=[f"{KEY}=3"])
    with pytest.raises(ScenarioError) as err:
        build(scenario)
    assert err.value.key == KEY and "expected a string" in err.value.detail


def test_bad_action_units_are_refused():
    scenario = load_scenario(POLICY, overrides=["behaviors.following_light.action_units='rpm'"])
    with pytest.raises(ScenarioError) as err:
        build(scenario)
    assert err.value.key == "behaviors.following_light.action_units"
    assert "'fraction', 'mm/s'" in err.value.detail


def test_a_fault_after_the_build_stops_the_run_naming_behaviour_step_and_callable():
    scenario = one_policy_scenario(f"{HERE}:Later")
    result = run_scenario(scenario, max_steps=50)
    assert result.stop_reason == "error" and result.steps == 2
    assert result.error == (
        "behaviour 'driving' failed at step 2: ValueError: callable 'tests.test_policy:Later' "
        "returned an unusable action: an action must be finite numbers, got (nan, 0.5)")


def test_cambrain_check_reports_a_bad_callable(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "cambrain.cli", "check", str(POLICY), "--set",
         f'{KEY}="no.such.module:policy"'], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 2
    assert f"key '{KEY}': callable 'no.such.module:policy': module 'no.such.module' cannot " \
           "be imported" in out.stderr
    assert "Traceback" not in out.stderr


# -- the policy sees what the Gymnasium environment gives ----------------------------------

def one_policy_scenario(target: str, steps: int = 300):
    """arenas/noisy.toml with one behaviour, the policy, under the priority arbiter."""
    raw = tomllib.loads((ROOT / "arenas" / "noisy.toml").read_text())
    raw["scenario"]["max_steps"] = steps
    raw["behaviors"] = {"driving": {"kind": "policy", "callable": target}}
    raw["arbiter"] = {"kind": "priority"}
    return parse_scenario(raw, path=ROOT / "arenas" / "noisy.toml")


def test_the_observation_is_the_readings_and_the_battery_fraction():
    Spy.seen.clear()
    result = run_scenario(one_policy_scenario(f"{HERE}:Spy", steps=20))
    seen = Spy.seen
    assert result.steps == 20 and len(seen) == 21  # the build's trial, then each step
    first = seen[1]
    assert set(first) == {"ir", "light", BATTERY}
    assert first["ir"].shape == (8,) and first["ir"].dtype == np.int64
    assert first[BATTERY].tolist() == [1.0]
    assert seen[-1][BATTERY][0] == pytest.approx(1 - 19 / 2500)


def test_a_policy_drives_the_run_as_it_drives_the_environment():
    """The same callable, as a behaviour under an arbiter and as the agent of
    cambrain/Scenario-v0 with the same seed, makes the same trajectory."""
    require_gymnasium()  # the rest of this file needs no gymnasium
    import cambrain.gym as gym

    scenario = one_policy_scenario("cambrain.plugins.policy.handwritten:follow_light")
    history = History()
    run_scenario(scenario, observers=[history])
    env = gym.ScenarioEnv(scenario)
    obs, _ = env.reset(seed=scenario.seed)
    poses = []
    for _ in range(len(history)):
        obs, _, _, _, info = env.step(np.array(follow_light(obs)))
        poses.append(info["pose"])
    np.testing.assert_array_equal(np.array(poses), history.poses)


def test_a_stateful_policy_is_reset_with_its_own_generator_each_run():
    run = build(one_policy_scenario(f"{HERE}:Jittery", steps=40))
    policy = run.behaviors[0].module.inner._policy
    first = History()
    run.run(observers=[first])
    second = History()
    run.run(observers=[second])
    assert policy.resets == 2
    np.testing.assert_array_equal(first.commands, second.commands)
    assert len(np.unique(first.commands[:, 0])) > 30  # the Generator's noise, not a constant


# -- survival under MASM in arenas/simple.toml conditions ----------------------------------

def survives(seed: int, steps: int) -> None:
    result = run_scenario(load_scenario(POLICY, overrides=[f"scenario.seed={seed}"]),
                          max_steps=steps)
    assert result.alive and result.stop_reason == "max_steps", result.to_dict()
    assert result.selections["following_light"] > 0.1 * steps  # the policy did act
    assert result.recharges >= steps // 2500  # 2,500 steps of battery: it must recharge


@pytest.mark.parametrize("seed", [1, 2])
def test_the_handwritten_light_follower_keeps_the_robot_alive_under_masm(seed):
    survives(seed, 5000)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_the_handwritten_light_follower_survives_a_whole_run(seed, request):
    if "slow" not in (request.config.getoption("markexpr") or ""):
        pytest.skip("20,000 steps a seed: run with pytest -m slow")
    survives(seed, 20000)
