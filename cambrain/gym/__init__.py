"""cambrain scenarios as Gymnasium environments (the optional extra ``cambrain[gym]``).

Importing this package registers the environment id ``cambrain/Scenario-v0``::

    import cambrain.gym  # noqa: F401 (registers the id)
    import gymnasium

    env = gymnasium.make("cambrain/Scenario-v0", scenario="arenas/simple.toml")
    envs = gymnasium.make_vec("cambrain/Scenario-v0", num_envs=4,
                              vectorization_mode="vector_entry_point",
                              scenario="arenas/simple.toml")

(``gymnasium.make("cambrain.gym:cambrain/Scenario-v0", ...)`` imports it for you.)
Observation and action spaces come from the backend's spec, reward and termination from
the scenario's ``[gym]`` table; see docs/gym.md.
"""

from __future__ import annotations

try:
    import gymnasium
except ModuleNotFoundError as exc:  # pragma: no cover - exercised in a subprocess test
    if exc.name != "gymnasium":
        raise
    raise ModuleNotFoundError(
        "cambrain.gym needs gymnasium 1.1 or newer, which is not installed: "
        "pip install 'cambrain[gym]' (or pip install 'gymnasium>=1.1')",
        name="gymnasium") from None

from .config import GymConfig, Reward
from .env import ScenarioEnv
from .vector import ScenarioVectorEnv

ENV_ID = "cambrain/Scenario-v0"

__all__ = ["ENV_ID", "GymConfig", "Reward", "ScenarioEnv", "ScenarioVectorEnv"]

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="cambrain.gym.env:ScenarioEnv",
                       vector_entry_point="cambrain.gym.vector:ScenarioVectorEnv",
                       disable_env_checker=False)
