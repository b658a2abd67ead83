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
is allowed, as the scenario's other keys are.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import attrs
import numpy as np

from cambrain.core import BackendSpec, ScenarioError
from cambrain.core.observation import ACTION_UNITS
from cambrain.core.scenario import MAX_STEPS_LIMIT

KEYS = ("max_steps", "terminate_when", "reward", "action_units")
REWARD_KEYS = ("alive", "battery", "facts", "terminal")
#: magnitude beyond which a reward weight is refused (a sum over a long episode stays finite)
LARGEST_WEIGHT = 1e9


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


def _number(value: Any, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) \
            or not math.isfinite(value) or abs(value) > LARGEST_WEIGHT:
        raise ScenarioError(f"expected a finite number within +-{LARGEST_WEIGHT:g}, got "
                            f"{value!r}", key=key)
    return float(value)


def _table(value: Any, key: str, allowed: tuple[str, ...] | None) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise ScenarioError(f"expected a table, got {value!r}", key=key)
    for name in value:
        if allowed is not None and name not in allowed:
            raise ScenarioError(f"unknown key '{name}' (allowed keys: {', '.join(allowed)})",
                                key=f"{key}.{name}")
    return value


def _fact(name: Any, key: str, spec: BackendSpec) -> str:
    if name not in spec.fact_names:
        known = ", ".join(spec.fact_names) or "none"
        raise ScenarioError(f"{name!r} is not a fact of the backend (its facts: {known})",
                            key=key)
    return name


def parse_config(table: Mapping[str, Any], spec: BackendSpec, default_steps: int,
                 file: str | None = None) -> GymConfig:
    """The ``[gym]`` table (with the keyword arguments merged in) checked against ``spec``;
    an error names ``file`` (the scenario's) and the key."""
    try:
        return _parse(table, spec, default_steps)
    except ScenarioError as exc:
        raise exc.located(file=file) from None


def _parse(table: Mapping[str, Any], spec: BackendSpec, default_steps: int) -> GymConfig:
    t = _table(table, "gym", KEYS)
    steps = t.get("max_steps", default_steps)
    if isinstance(steps, bool) or not isinstance(steps, int) \
            or not 1 <= steps <= MAX_STEPS_LIMIT:
        raise ScenarioError(f"expected an integer in 1..{MAX_STEPS_LIMIT:,}, got {steps!r}",
                            key="gym.max_steps")
    when = t.get("terminate_when", [])
    if isinstance(when, str) or not isinstance(when, list | tuple):
        raise ScenarioError(f"expected a list of fact names, got {when!r}",
                            key="gym.terminate_when")
    when = tuple(_fact(f, "gym.terminate_when", spec) for f in when)
    r = _table(t.get("reward", {}), "gym.reward", REWARD_KEYS)
    facts = _table(r.get("facts", {}), "gym.reward.facts", None)
    reward = Reward(
        alive=_number(r.get("alive", 1.0), "gym.reward.alive"),
        battery=_number(r.get("battery", 0.0), "gym.reward.battery"),
        facts={_fact(f, f"gym.reward.facts.{f}", spec): _number(w, f"gym.reward.facts.{f}")
               for f, w in facts.items()},
        terminal=_number(r.get("terminal", 0.0), "gym.reward.terminal"))
    units = t.get("action_units", "fraction")
    if units not in ACTION_UNITS:
        raise ScenarioError(f"expected one of {', '.join(map(repr, ACTION_UNITS))}, got "
                            f"{units!r}", key="gym.action_units")
    return GymConfig(steps, when, reward, units)
