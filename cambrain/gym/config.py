"""Reward, termination and episode length of a scenario environment, with their checks.

They come from the scenario's ``[gym]`` table, overridden key by key by the environment's
keyword arguments (``gymnasium.make(..., max_steps=2000)``). The default is survival:

- ``max_steps`` (default: the scenario's ``scenario.max_steps``): an episode is truncated
  after this many steps;
- ``terminate_when`` (default ``[]``): facts of the backend (``Percept.info`` keys its spec
  declares) that end the episode when they are > 0, e.g. ``["collided"]``; an episode also
  terminates when the backend says the robot is no longer alive (an empty battery);
- ``reward.alive`` (default 1.0): paid for every step after which the robot is alive;
- ``reward.battery`` (default 0.0): times the battery fraction, each step;
- ``reward.facts`` (default ``{}``): ``{fact: weight}``, weight times the fact's value, each
  step (``{collided = -1.0}`` penalises every step in contact);
- ``reward.terminal`` (default 0.0): added on the step that terminates the episode;
- ``action_units`` (default ``"fraction"``): see :mod:`cambrain.core.observation`.

A misspelt key or fact is refused naming its key (``gym.reward.facts.colided``) and what
is allowed, as the scenario's other keys are: the table's schema is the core's
(:mod:`cambrain.core.gym_table`), so ``cambrain check`` validates it too, with the same
bounds and messages.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import attrs
import numpy as np

from cambrain.core import BackendSpec, ScenarioError
from cambrain.core.errors import raise_all
from cambrain.core.gym_table import fact_problems, gym_table


@attrs.frozen
class Reward:
    """Per-step reward weights (see the module docstring)."""

    alive: float = 1.0
    battery: float = 0.0
    facts: Mapping[str, float] = attrs.field(factory=dict)
    terminal: float = 0.0

    def batch(self, alive: np.ndarray, battery: np.ndarray, info: Mapping[str, np.ndarray],
              terminated: np.ndarray) -> np.ndarray:
        """The rewards [N] of one step of N robots."""
        r = np.where(alive, self.alive, 0.0) + self.battery * battery
        for fact, weight in self.facts.items():
            r = r + weight * np.asarray(info[fact], dtype=np.float64)
        return r + np.where(terminated, self.terminal, 0.0)


@attrs.frozen
class GymConfig:
    """What the environment makes of a scenario's steps."""

    max_steps: int
    terminate_when: tuple[str, ...] = ()
    reward: Reward = Reward()
    action_units: str = "fraction"

    def terminated(self, alive: np.ndarray, info: Mapping[str, np.ndarray]) -> np.ndarray:
        """Which of N robots end their episode this step: dead, or a terminating fact on."""
        done = ~np.asarray(alive, dtype=bool)
        for fact in self.terminate_when:
            done = done | (np.asarray(info[fact], dtype=np.float64) > 0)
        return done


def parse_config(table: Mapping[str, Any], spec: BackendSpec, default_steps: int,
                 file: str | None = None) -> GymConfig:
    """The ``[gym]`` table (with the keyword arguments merged in) validated against the
    core's schema of it (:class:`cambrain.core.gym_table.GymTable`, the one ``cambrain
    check`` uses) and its facts against ``spec``; an error names ``file`` and the key."""
    try:
        t = gym_table({"gym": table})
        raise_all(fact_problems(t, spec))
    except ScenarioError as exc:
        raise exc.located(file=file) from None
    r = t.reward
    return GymConfig(t.max_steps if t.max_steps is not None else default_steps,
                     tuple(t.terminate_when),
                     Reward(alive=r.alive, battery=r.battery, facts=dict(r.facts),
                            terminal=r.terminal),
                     t.action_units)
