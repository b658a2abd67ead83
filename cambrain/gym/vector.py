"""``ScenarioVectorEnv``: N robots of a scenario as one ``gymnasium.vector.VectorEnv``.

``gymnasium.make_vec("cambrain/Scenario-v0", num_envs=N,
vectorization_mode="vector_entry_point", scenario=...)`` makes one. The robots step
together in a :mod:`.fleet`: the backend's batched form when a plugin registers one that
can reset some of its robots, otherwise N single backends in lockstep (``env.batched``
says which). Spaces are the single environment's, batched (``single_observation_space``,
``single_action_space``); reward, termination and truncation are computed for all robots
at once from the same ``[gym]`` settings.

Autoreset: ``AutoresetMode.NEXT_STEP`` (gymnasium's default): the step after robot i's
episode ends resets robot i, returns its first observation with reward 0, and ignores its
action. Seeding: ``reset(seed=s)`` seeds robot i with ``s + i`` (a list gives one seed per
robot), and each robot draws its later episodes' seeds from its own generator, as the
single environment does; so robot i is, step for step, the single environment reset with
seed ``s + i`` and given the same actions.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from cambrain.core import Registry, Run, Scenario, build, default_registry

from .batched import BatchedFleet, batched_backend, takes_mask
from .config import GymConfig
from .env import episode_seed
from .fleet import Fleet, FleetStep, LockstepFleet
from .source import prepare
from .spaces import action_space, observation_space

#: the most robots one vector environment may hold (each lockstep robot is a built scenario)
MAX_ENVS = 100_000


def _seeds(seed: int | Sequence[int] | None, n: int) -> list[int] | None:
    if seed is None:
        return None
    if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
        return [int(seed) + i for i in range(n)]
    seeds = [int(s) for s in seed]
    if len(seeds) != n:
        raise ValueError(f"reset(seed=...) got {len(seeds)} seeds for {n} robots")
    return seeds


class ScenarioVectorEnv(VectorEnv):
    """N robots of one scenario; the arguments are :class:`~cambrain.gym.ScenarioEnv`'s
    plus ``num_envs``, ``batched`` (None: the batched backend if there is one that can
    reset some of its robots; False: always N single backends; True: the batched backend
    or a ValueError saying why not) and ``batch``: a batched backend to step instead of the
    one the registry has for the scenario's backend kind (one of your own making)."""

    metadata = {"render_modes": [],
                "autoreset_mode": AutoresetMode.NEXT_STEP}
    fleet: Fleet | None = None  # (None if __init__ failed: gymnasium still closes the env)

    def __init__(self, scenario: str | Path | Scenario, num_envs: int = 1,
                 overrides: Iterable[str] | Mapping[str, Any] = (),
                 registry: Registry | None = None, render_mode: str | None = None,
                 batched: bool | None = None, batch: Any = None, **gym_keys: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) \
                or not 1 <= num_envs <= MAX_ENVS:
            raise ValueError(f"num_envs must be an integer in 1..{MAX_ENVS:,}, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r}: a scenario environment does not "
                             "render")
        registry = registry or default_registry()
        prepared = prepare(scenario, overrides, registry, gym_keys)
        self.scenario, self.num_envs = prepared.scenario, num_envs
        self.config: GymConfig = prepared.config
        self.layout = prepared.layout
        self.fleet = self._fleet(prepared.run, registry, batched, batch)
        self.batched = isinstance(self.fleet, BatchedFleet)
        self.single_observation_space = observation_space(self.layout)
        self.single_action_space = action_space(self.layout)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._rngs: list[np.random.Generator] = []
        self._steps = np.zeros(num_envs, dtype=np.int64)
        self._ended = np.zeros(num_envs, dtype=bool)
        self._started = False

    def _fleet(self, run: Run, registry: Registry, batched: bool | None, batch: Any) -> Fleet:
        n = self.num_envs
        if batched is not False:
            batch = batch if batch is not None else batched_backend(self.scenario, registry)
            why = (f"no plugin registers a batched form of backend kind "
                   f"'{self.scenario.backend.kind}'" if batch is None else
                   None if takes_mask(batch) else
                   f"the batched '{self.scenario.backend.kind}' backend cannot reset some of "
                   "its robots (reset(..., mask=))")
            if why is None:
                if batch.spec().reading_names != run.spec.reading_names:
                    raise ValueError(f"the batched '{self.scenario.backend.kind}' backend "
                                     f"declares readings {batch.spec().reading_names}, the "
                                     f"single one {run.spec.reading_names}")
                return BatchedFleet(batch, self.scenario, n)
            if batched:
                raise ValueError(f"batched=True: {why}")
        backends = [run.backend, *(build(self.scenario, registry).backend
                                   for _ in range(n - 1))]
        return LockstepFleet(backends)

    # -- the vector env API ----------------------------------------------------------------

    def reset(self, *, seed: int | Sequence[int] | None = None,
              options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray], dict]:
        n = self.num_envs
        seeds = _seeds(seed, n)
        if seeds is not None:
            super().reset(seed=seeds[0])
            self._rngs = [seeding.np_random(s)[0] for s in seeds]
        elif not self._rngs:
            self._rngs = [seeding.np_random()[0] for _ in range(n)]
        if seeds is None:
            seeds = [episode_seed(rng) for rng in self._rngs]
        everyone = np.ones(n, dtype=bool)
        first = self.fleet.reset(everyone, seeds)
        self._steps[:] = 0
        self._ended[:] = False
        self._started = True
        obs = self.layout.observe_batch(first.readings, first.battery)
        return obs, {**_info(first), "seed": np.array(seeds)}

    def step(self, actions: Any) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray,
                                          np.ndarray, dict]:
        if not self._started:
            raise gym.error.ResetNeeded("call reset() before step()")
        n = self.num_envs
        speeds = self.layout.wheel_speeds(actions)
        if speeds.shape != (n, 2):
            raise ValueError(f"actions must have shape ({n}, 2), got {speeds.shape}")
        ending = self._ended.copy()
        driven = ~ending
        now = self.fleet.step(speeds, driven)
        terminated = self.config.terminated(now.alive, now.facts) & driven
        reward = np.where(driven, self.config.reward.batch(now.alive, now.battery, now.facts,
                                                           terminated), 0.0)
        self._steps[driven] += 1
        truncated = (self._steps >= self.config.max_steps) & driven
        obs = self.layout.observe_batch(now.readings, now.battery)
        if ending.any():
            seeds = [episode_seed(self._rngs[i]) for i in np.flatnonzero(ending)]
            fresh = self.fleet.reset(ending, seeds)
            for k, v in self.layout.observe_batch(fresh.readings, fresh.battery).items():
                obs[k][ending] = v
            _put(now, fresh, ending)
            self._steps[ending] = 0
        self._ended = terminated | truncated
        return obs, reward, terminated, truncated, _info(now)

    def close_extras(self, **kwargs: Any) -> None:
        if self.fleet is not None:
            self.fleet.close()


def _info(step: FleetStep) -> dict[str, np.ndarray]:
    """The batched ``info``: each fact [N], ``pose`` [N, 3], ``time`` [N]."""
    return {**{k: v.copy() for k, v in step.facts.items()}, "pose": step.pose.copy(),
            "time": np.asarray(step.time, dtype=np.float64).copy()}


def _put(target: FleetStep, fresh: FleetStep, mask: np.ndarray) -> None:
    """The reset robots' rows of ``target`` from ``fresh`` (one row per reset robot)."""
    for k in target.facts:
        target.facts[k][mask] = fresh.facts[k]
    target.pose[mask] = fresh.pose
    target.time[mask] = fresh.time
