"""The vector environment (``gymnasium.vector.VectorEnv``): robot i is the single
environment reset with seed s + i, over a batched backend or N single ones in lockstep."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cambrain.core import Registry, parse_scenario
from tests.gym_fixtures import (
    NoisyPointBatch,
    NoisyPointPlugin,
    noisy_point_raw,
    require_gymnasium,
)

gymnasium = require_gymnasium()
from gymnasium.vector import AutoresetMode, SyncVectorEnv, VectorEnv  # noqa: E402

from cambrain.gym import ENV_ID, ScenarioEnv, ScenarioVectorEnv  # noqa: E402

ARENAS = Path(__file__).resolve().parent.parent / "arenas"


def point_scenario(battery: float = 60.0):
    return parse_scenario(noisy_point_raw(steps=500, battery=battery))


def point_registry() -> Registry:
    return Registry(extra=[NoisyPointPlugin()])


def agree(vector, singles, seed: int, steps: int, rng: np.random.Generator,
          low: float = -1.0) -> tuple[int, int]:
    """Step ``vector`` and the single envs with the same actions (single i reset with
    ``seed + i``, and reset again the step after its episode ends, as NEXT_STEP autoreset
    does), actions uniform in [low, 1); assert every observation, reward, flag, fact and
    pose agrees; return how many
    episodes ended, and at how many steps some robots were reset while others went on."""
    n = vector.num_envs
    obs, _ = vector.reset(seed=seed)
    for i, env in enumerate(singles):
        single_obs, _ = env.reset(seed=seed + i)
        for k, v in single_obs.items():
            np.testing.assert_array_equal(obs[k][i], v)
    done, ended, partial = np.zeros(n, bool), 0, 0
    for _ in range(steps):
        actions = rng.uniform(low, 1, (n, 2)).astype(np.float32)
        obs, reward, terminated, truncated, info = vector.step(actions)
        for i, env in enumerate(singles):
            if done[i]:
                single_obs, single_info = env.reset()
                r, te, tr = 0.0, False, False
            else:
                single_obs, r, te, tr, single_info = env.step(actions[i])
            np.testing.assert_array_equal(info["pose"][i], single_info["pose"])
            for fact in set(single_info) - {"pose", "time", "seed"}:
                assert info[fact][i] == single_info[fact], (i, fact)
            # time: the fleet's clock minus the reset's, within a rounding of the sum
            assert abs(info["time"][i] - single_info["time"]) < 1e-9
            for k, v in single_obs.items():
                np.testing.assert_array_equal(obs[k][i], v, err_msg=f"robot {i} {k}")
            assert (reward[i], terminated[i], truncated[i]) == (r, te, tr)
        partial += int(done.any() and not done.all())
        done = terminated | truncated
        ended += int(done.sum())
    return ended, partial


def test_it_is_a_vector_env_of_its_own_made_by_make_vec():
    envs = gymnasium.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point",
                              scenario=str(ARENAS / "simple.toml"))
    assert isinstance(envs, ScenarioVectorEnv) and isinstance(envs, VectorEnv)
    assert not isinstance(envs, SyncVectorEnv)
    assert envs.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert envs.observation_space["ir"].shape == (2, 8)
    assert envs.action_space.shape == (2, 2)
    assert envs.single_observation_space == ScenarioEnv(str(ARENAS / "simple.toml")) \
        .observation_space
    obs, info = envs.reset(seed=0)
    assert obs in envs.observation_space and info["seed"].tolist() == [0, 1]
    envs.close()


@pytest.mark.parametrize("n", [3, 6])
def test_khepera_robot_i_is_the_single_env_with_seed_s_plus_i(n):
    """Over the batched Khepera (partial resets of its pymunk space and noise streams):
    episodes end at the first collision, at different steps for different robots, so
    robots are reset while the others go on; each is ``gymnasium.make``'s single env with
    seed s + i, bit for bit. n = 6 also takes the batch's paths for more than 4 robots."""
    scenario = str(ARENAS / "simple.toml")
    vector = gymnasium.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point",
                                scenario=scenario, terminate_when=["collided"],
                                max_steps=400)
    assert vector.batched
    singles = [gymnasium.make(ENV_ID, scenario=scenario, terminate_when=["collided"],
                              max_steps=400) for _ in range(n)]
    ended, partial = agree(vector, singles, seed=20, steps=500, rng=np.random.default_rng(1),
                           low=0.2)
    assert ended >= n and partial >= 5
    vector.close()


def test_khepera_lockstep_robot_i_is_the_single_env_with_seed_s_plus_i():
    """The fallback: N single Khepera backends in lockstep; episodes truncated at 40."""
    scenario = str(ARENAS / "noisy.toml")
    vector = ScenarioVectorEnv(scenario, num_envs=3, max_steps=40, batched=False)
    assert not vector.batched
    singles = [ScenarioEnv(scenario, max_steps=40) for _ in range(3)]
    ended, _ = agree(vector, singles, seed=20, steps=130, rng=np.random.default_rng(1))
    assert ended == 9  # three episodes of 40 steps each, plus the reset steps


def test_batched_robot_i_is_the_single_env_with_seed_s_plus_i():
    """Over a batched backend (the core's battery per robot): episodes end when the
    battery is empty (with these actions, at the same step for every robot: the Khepera
    test above has the partial resets)."""
    batch = NoisyPointBatch(point_scenario().arena)
    vector = ScenarioVectorEnv(point_scenario(), num_envs=4, registry=point_registry(),
                               batch=batch, terminate_when=["bumped"])
    assert vector.batched
    singles = [ScenarioEnv(point_scenario(), registry=point_registry(),
                           terminate_when=["bumped"]) for _ in range(4)]
    ended, _ = agree(vector, singles, seed=5, steps=300, rng=np.random.default_rng(2))
    assert ended >= 8
    vector.close()
    assert batch.closed == 1


def test_batched_and_lockstep_fleets_agree():
    kw = {"num_envs": 3, "registry": point_registry(), "reward": {"battery": 1.0}}
    a = ScenarioVectorEnv(point_scenario(), batch=NoisyPointBatch(point_scenario().arena), **kw)
    b = ScenarioVectorEnv(point_scenario(), batched=False, **kw)
    assert a.batched and not b.batched
    for env in (a, b):
        env.action_space.seed(3)
    oa, ob = a.reset(seed=[9, 4, 7])[0], b.reset(seed=[9, 4, 7])[0]
    for _ in range(150):
        actions = a.action_space.sample()
        (oa, ra, ta, ua, ia), (ob, rb, tb, ub, ib) = a.step(actions), b.step(actions)
        for k in oa:
            np.testing.assert_array_equal(oa[k], ob[k])
        np.testing.assert_array_equal(ra, rb)
        assert (ta == tb).all() and (ua == ub).all()
        np.testing.assert_array_equal(ia["recharged"], ib["recharged"])


def test_a_batched_backend_that_cannot_reset_some_robots_is_not_used():
    class FullResetOnly(NoisyPointBatch):
        def reset(self, starts, seeds=None):
            return super().reset(starts, seeds)

    kw = {"num_envs": 2, "registry": point_registry()}
    batch = FullResetOnly(point_scenario().arena)
    assert not ScenarioVectorEnv(point_scenario(), batch=batch, **kw).batched
    with pytest.raises(ValueError, match=r"cannot reset some of its robots"):
        ScenarioVectorEnv(point_scenario(), batch=batch, batched=True, **kw)
    with pytest.raises(ValueError, match=r"no plugin registers a batched form"):
        ScenarioVectorEnv(point_scenario(), batched=True, **kw)


def test_bad_arguments_are_refused():
    kw = {"registry": point_registry()}
    with pytest.raises(ValueError, match=r"num_envs must be an integer"):
        ScenarioVectorEnv(point_scenario(), num_envs=0, **kw)
    env = ScenarioVectorEnv(point_scenario(), num_envs=2, **kw)
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(np.zeros((2, 2)))
    with pytest.raises(ValueError, match=r"3 seeds for 2 robots"):
        env.reset(seed=[1, 2, 3])
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2, 2\)"):
        env.step(np.zeros((3, 2)))
