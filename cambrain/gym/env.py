"""``ScenarioEnv``: one robot of a scenario as a ``gymnasium.Env``.

The scenario is built as ``cambrain run`` builds it (every component checked), but the
agent drives the backend directly: its action replaces the arbiter's command; the
propositions, goals and behaviours are not consulted. Spaces come from the backend's
spec (:mod:`cambrain.core.observation`), reward and termination from the ``[gym]`` table
(:mod:`.config`).

Seeding: ``reset(seed=s)`` resets the backend with seed ``s`` itself, so an episode with
``seed=s`` is the robot of ``cambrain run --seed s`` (same start, same noise) when it is
given the same commands; ``reset()`` draws the backend's seed from the environment's
``np_random``, which ``reset(seed=s)`` seeds, so a seeded sequence of episodes repeats.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from cambrain.core import Registry, Scenario
from cambrain.core.interfaces import Closable
from cambrain.core.types import Percept

from .config import GymConfig
from .source import prepare
from .spaces import action_space, observation_space

#: backend seeds drawn for unseeded resets are below this (a scenario's seed limit + 1)
SEED_BOUND = 2**63 - 1


def episode_seed(rng: np.random.Generator) -> int:
    """The backend seed of an unseeded reset, from the environment's generator."""
    return int(rng.integers(SEED_BOUND))


def percept_info(percept: Percept) -> dict[str, Any]:
    """A step's ``info``: the backend's facts, the ground-truth pose (x, y mm, heading
    rad) and the time (s)."""
    pose = percept.pose
    return {**percept.info, "pose": np.array([pose.x, pose.y, pose.heading]),
            "time": percept.time}


class ScenarioEnv(gym.Env[dict[str, np.ndarray], np.ndarray]):
    """``gymnasium.make("cambrain/Scenario-v0", scenario="arenas/simple.toml")``.

    ``scenario``: a scenario file or a :class:`~cambrain.core.Scenario`; ``overrides``:
    ``key.path=value`` strings as ``--set`` takes them (``gym.*`` keys too); ``registry``:
    the plugins to build with (default: the installed ones); ``max_steps``,
    ``terminate_when``, ``reward``, ``action_units``: the keys of the ``[gym]`` table
    (:mod:`cambrain.gym.config`), which they override.
    """

    metadata = {"render_modes": []}

    def __init__(self, scenario: str | Path | Scenario,
                 overrides: Iterable[str] | Mapping[str, Any] = (),
                 registry: Registry | None = None, render_mode: str | None = None,
                 **gym_keys: Any) -> None:
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r}: a scenario environment does not "
                             "render (record a run with cambrain run instead)")
        prepared = prepare(scenario, overrides, registry, gym_keys)
        self.scenario, self.run = prepared.scenario, prepared.run
        self.backend = self.run.backend
        self.config: GymConfig = prepared.config
        self.layout = prepared.layout
        self.observation_space = observation_space(self.layout)
        self.action_space = action_space(self.layout)
        self._steps = -1  # no episode yet

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray], dict]:
        super().reset(seed=seed)
        backend_seed = seed if seed is not None else episode_seed(self.np_random)
        percept = self.backend.reset(backend_seed)
        self._steps = 0
        return self.layout.observe(percept), {**percept_info(percept), "seed": backend_seed}

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict]:
        if self._steps < 0:
            raise gym.error.ResetNeeded("call reset() before step()")
        percept = self.backend.step(self.layout.command(action))
        self._steps += 1
        alive = np.array([self.backend.alive])
        info = {k: np.array([v]) for k, v in percept.info.items()}
        terminated = self.config.terminated(alive, info)
        reward = self.config.reward.batch(alive, np.array([percept.battery_fraction]), info,
                                          terminated)
        truncated = self._steps >= self.config.max_steps
        return (self.layout.observe(percept), float(reward[0]), bool(terminated[0]),
                bool(truncated), percept_info(percept))

    def close(self) -> None:
        if isinstance(self.backend, Closable):
            self.backend.close()
        super().close()
