"""``cambrain/Scenario-v0``: spaces from the backend spec, Gymnasium's checker, seeding,
reward and termination from the ``[gym]`` table (issue 10, part 5)."""

from __future__ import annotations

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from cambrain.core import (
    History,
    Registry,
    ScenarioError,
    default_registry,
    parse_scenario,
    run_scenario,
)
from tests.gym_fixtures import (
    NoisyPointPlugin,
    noisy_point_raw,
    require_gymnasium,
    require_installed,
)
from tests.plugin_fixtures import PointRobotPlugin, point_scenario_raw

gymnasium = require_gymnasium()
from gymnasium.utils.env_checker import check_env  # noqa: E402

import cambrain.gym  # noqa: E402
from cambrain.gym import ENV_ID, ScenarioEnv  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
ARENAS = ROOT / "arenas"
POINTBOT = ROOT / "examples" / "cambrain-pointbot"


@pytest.fixture(scope="module")
def pointbot_installed():
    """gymnasium.make copies its arguments, so the pointbot comes from the installed
    plugins (a Registry object cannot be copied); .ci/run installs the example."""
    if "pointbot" not in default_registry().known("backends"):
        require_installed("the pointbot example", "examples/cambrain-pointbot")


def checked(env) -> None:
    """Gymnasium's checker, with its warnings (non-normalised spaces, data reuse...) as
    errors; an environment made without gymnasium.make has no render modes to try."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=env.spec is None)


@pytest.mark.parametrize("name", ["simple.toml", "chaotic.toml", "noisy.toml",
                                  "simple-policy.toml"])
def test_check_env_passes_for_the_khepera_scenarios(name):
    env = gymnasium.make(ENV_ID, scenario=str(ARENAS / name))
    checked(env)
    spaces = env.observation_space.spaces
    assert set(spaces) == {"ir", "light", "battery"}
    assert spaces["ir"].shape == (8,) and spaces["ir"].dtype == np.int64
    assert (spaces["ir"].low == 0).all() and (spaces["ir"].high == 1023).all()
    assert (spaces["light"].low == 50).all() and (spaces["light"].high == 500).all()
    assert env.action_space.shape == (2,)
    assert (env.action_space.low == -1).all() and (env.action_space.high == 1).all()


def test_check_env_passes_for_the_pointbot_example(pointbot_installed):
    env = gymnasium.make(ENV_ID, scenario=str(POINTBOT / "pointbot.toml"))
    checked(env)
    spaces = env.observation_space.spaces
    assert set(spaces) == {"range", "battery"}  # 16 rays, no light
    assert spaces["range"].shape == (16,) and spaces["range"].high.max() == 300.0
    assert env.unwrapped.layout.max_speed == 120.0  # the pointbot's, not the Khepera's


def test_a_reading_added_to_a_backend_is_in_the_observation():
    """SonarPointRobot adds one reading in its own file; the environment sees it."""
    registry = Registry(extra=[PointRobotPlugin()])
    raw = point_scenario_raw()
    plain = ScenarioEnv(parse_scenario(raw), registry=registry)
    raw["backend"]["kind"] = "sonar-point"
    sonar = ScenarioEnv(parse_scenario(raw), registry=registry)
    assert set(sonar.observation_space.spaces) == set(plain.observation_space.spaces) | {"sonar"}
    assert sonar.observation_space["sonar"].high[0] == 2000.0
    obs, _ = sonar.reset(seed=0)
    assert obs["sonar"].shape == (1,) and obs in sonar.observation_space
    checked(sonar)


def test_mm_per_s_actions_use_the_spec_speed_limit():
    env = ScenarioEnv(str(ARENAS / "simple.toml"), action_units="mm/s")
    assert env.action_space.high.tolist() == [80.0, 80.0]


def test_observations_stay_in_the_space_over_a_long_random_episode():
    env = ScenarioEnv(str(ARENAS / "chaotic.toml"), max_steps=3000)
    env.action_space.seed(5)
    obs, _ = env.reset(seed=5)
    for _ in range(3000):
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert obs in env.observation_space
        if terminated or truncated:
            break
    assert terminated or truncated


def test_seed_s_is_the_robot_of_cambrain_run_with_seed_s():
    """Replaying a MASM run's commands in the environment gives the run's poses."""
    scenario = cambrain.gym.source.load(ARENAS / "simple.toml",
                                        ["scenario.seed=7", "scenario.max_steps=400"])[0]
    history = History()
    run_scenario(scenario, observers=[history])
    env = ScenarioEnv(scenario, action_units="mm/s")
    env.reset(seed=7)
    poses = []
    for left, right in history.commands:
        info = env.step(np.array([left, right]))[4]
        poses.append(info["pose"])
    np.testing.assert_array_equal(np.array(poses), history.poses)


def test_same_seed_same_episode_other_seed_other_episode():
    def episode(seed):
        env = ScenarioEnv(str(ARENAS / "noisy.toml"))
        out = [env.reset(seed=seed)[0]["ir"]]
        for _ in range(50):
            out.append(env.step(np.array([0.5, 0.4]))[0]["ir"])
        return np.array(out)

    assert np.array_equal(episode(3), episode(3))
    assert not np.array_equal(episode(3), episode(4))


def test_unseeded_resets_repeat_after_a_seeded_one():
    env = ScenarioEnv(str(ARENAS / "noisy.toml"))
    env.reset(seed=11)
    a = [env.reset()[1]["seed"] for _ in range(3)]
    env.reset(seed=11)
    b = [env.reset()[1]["seed"] for _ in range(3)]
    assert a == b and len(set(a)) == 3


def point_env(steps=200, battery=60.0, **keys):
    return ScenarioEnv(parse_scenario(noisy_point_raw(steps, battery)),
                       registry=Registry(extra=[NoisyPointPlugin()]), **keys)


def test_survival_reward_and_termination_on_an_empty_battery():
    env = point_env(battery=30.0)
    env.reset(seed=0)
    rewards, terminated = [], False
    while not terminated:
        _, r, terminated, truncated, _ = env.step(np.array([0.2, 0.2]))
        rewards.append(r)
        assert not truncated
    assert len(rewards) == 30  # one unit of battery per step
    assert rewards == [1.0] * 29 + [0.0]


def test_truncated_at_max_steps():
    env = point_env(battery=1000.0, max_steps=12)
    env.reset(seed=0)
    flags = [env.step(np.array([0.0, 0.1]))[3] for _ in range(12)]
    assert flags == [False] * 11 + [True]


def test_reward_weights_and_a_terminating_fact_from_the_gym_table():
    raw = noisy_point_raw(battery=1000.0)
    scenario = parse_scenario(raw)
    env = ScenarioEnv(scenario, registry=Registry(extra=[NoisyPointPlugin()]),
                      reward={"alive": 0.5, "battery": 2.0, "facts": {"bumped": -10.0},
                              "terminal": -100.0},
                      terminate_when=["bumped"])
    env.reset(seed=0)
    _, r, terminated, _, _ = env.step(np.array([1.0, 1.0]))
    assert not terminated and r == pytest.approx(0.5 + 2.0 * 999 / 1000)
    while not terminated:  # straight on into the wall ahead
        obs, r, terminated, _, info = env.step(np.array([1.0, 1.0]))
    assert info["bumped"] == 1.0
    assert r == pytest.approx(0.5 + 2.0 * obs["battery"][0] - 10.0 - 100.0)


def test_a_gym_table_in_the_scenario_file_and_gym_overrides(tmp_path):
    text = (ARENAS / "simple.toml").read_text()
    path = tmp_path / "simple-gym.toml"
    path.write_text(text + '\n[gym]\nmax_steps = 5\nterminate_when = ["collided"]\n'
                    '[gym.reward]\nalive = 2.0\n')
    env = ScenarioEnv(str(path))
    assert env.config.max_steps == 5 and env.config.terminate_when == ("collided",)
    assert env.config.reward.alive == 2.0
    env = ScenarioEnv(str(path), overrides=["gym.max_steps=9", "scenario.seed=2"],
                      terminate_when=[])
    assert env.config.max_steps == 9 and env.config.terminate_when == ()
    assert env.scenario.seed == 2


@pytest.mark.parametrize(("keys", "key", "says"), [
    ({"terminate_when": ["colided"]}, "gym.terminate_when", "'colided' is not a fact"),
    ({"reward": {"facts": {"colided": 1.0}}}, "gym.reward.facts.colided", "its facts: "),
    ({"reward": {"alive": "yes"}}, "gym.reward.alive",
     "expected a number, got string 'yes'; allowed: -1e+09 <= value <= 1e+09"),
    ({"reward": {"bonus": 1.0}}, "gym.reward.bonus", "allowed keys: alive, battery"),
    ({"max_steps": 0}, "gym.max_steps",
     "0 is out of range: expected 1 <= value <= 100,000,000"),
    ({"action_units": "rpm"}, "gym.action_units", "'fraction', 'mm/s'"),
    ({"horizon": 5}, "gym.horizon", "allowed keys: action_units, max_steps, reward"),
])
def test_bad_gym_settings_name_their_key(keys, key, says):
    with pytest.raises(ScenarioError) as err:
        ScenarioEnv(str(ARENAS / "simple.toml"), **keys)
    assert err.value.key == key and says in str(err.value)


def test_a_bad_gym_table_in_a_file_names_the_file(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text((ARENAS / "simple.toml").read_text() + "\n[gym]\nmax_steps = -1\n")
    with pytest.raises(ScenarioError) as err:
        gymnasium.make(ENV_ID, scenario=str(path))
    assert str(path) in str(err.value) and "gym.max_steps" in str(err.value)


def test_bad_actions_are_refused_and_large_ones_clipped():
    env = ScenarioEnv(str(ARENAS / "simple.toml"), action_units="mm/s")
    env.reset(seed=0)
    for bad, says in (([np.nan, 0.0], "finite"), ([1.0, 2.0, 3.0], r"shape \(2,\)"),
                      ("fast", "numbers")):
        with pytest.raises(ValueError, match=says):
            env.step(bad)
    _, _, _, _, info = env.step(np.array([500.0, 500.0]))
    assert max(info["speed_left"], info["speed_right"]) <= 80.0 * 1.2  # clipped, then noised


def test_step_before_reset_is_an_error():
    env = ScenarioEnv(str(ARENAS / "simple.toml"))
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(np.zeros(2))


def test_without_gymnasium_the_import_says_how_to_install_it():
    code = ("import sys; sys.modules['gymnasium'] = None\n"
            "try:\n    import cambrain.gym\n"
            "except ModuleNotFoundError as e:\n    print(e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, check=True).stdout
    assert "pip install 'cambrain[gym]'" in out and "gymnasium" in out


def test_the_environment_id_is_registered_once():
    import importlib

    importlib.reload(cambrain.gym)
    assert ENV_ID in gymnasium.registry
    assert gymnasium.spec(ENV_ID).vector_entry_point == "cambrain.gym.vector:ScenarioVectorEnv"
