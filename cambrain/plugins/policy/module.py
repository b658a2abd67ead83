"""``Policy``: a behaviour module that asks a callable what to do.

Each step the callable gets the observation the Gymnasium environment gives (one array per
reading the backend declares, plus ``battery``, the battery fraction; see
:mod:`cambrain.core.observation`) and returns an action (left, right) in ``action_units``
(``"fraction"`` of the backend's max_speed, the default, or ``"mm/s"``), clipped to the
range as the environment clips it. So a policy trained in ``cambrain/Scenario-v0`` runs
here unchanged, under whatever arbiter the scenario names.

A policy object with a ``reset(rng)`` method is reset with the behaviour's own Generator
at the start of every run. When the scenario is built, the callable is tried once on an
observation in the middle of every declared range, so a policy that reads a reading the
backend does not have, or returns the wrong shape or a NaN, is refused by ``cambrain
check`` under the behaviour's ``callable`` key; the same faults at a later step stop the
run naming the behaviour, the step and the callable.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import attrs
import numpy as np

from cambrain.core import BuildContext, MotorCommand, Percept
from cambrain.core.errors import ParameterError
from cambrain.core.observation import ObservationLayout, check_units

from .target import resolve


def _units(value: Any) -> str:
    return check_units(value)


@runtime_checkable
class Resettable(Protocol):
    """A stateful policy: ``reset(rng)`` at the start of every run, with the behaviour's
    own Generator."""

    def reset(self, rng: np.random.Generator) -> None: ...


@attrs.define
class Policy:
    """Behaviour kind ``policy``: ``callable`` ("package.module:function"), ``action_units``."""

    callable: str
    action_units: str = attrs.field(default="fraction", converter=_units)
    _policy: Any = attrs.field(default=None, init=False, repr=False)
    _layout: ObservationLayout | None = attrs.field(default=None, init=False, repr=False)

    def __attrs_post_init__(self) -> None:
        try:
            self._policy = resolve(self.callable)
        except ValueError as exc:
            raise ParameterError(str(exc), key="callable") from None

    def bind(self, context: BuildContext) -> None:
        if context.spec is None:
            raise ValueError("the policy kind needs the backend's spec")
        self._layout = ObservationLayout.from_spec(context.spec, self.action_units)
        middle = {f.name: np.full(f.shape, (f.low + f.high) / 2).astype(f.dtype)
                  for f in self._layout.fields[:-1]}
        battery = context.robot.battery
        trial = Percept(middle, battery=battery.initial, battery_max=battery.max)
        try:
            self._ask(trial)
        except ValueError as exc:
            raise ParameterError(f"callable {exc} (tried on an observation in the middle "
                                 f"of every range)", key="callable") from None

    def reset(self, rng: np.random.Generator) -> None:
        if isinstance(self._policy, Resettable):
            self._policy.reset(rng)

    def act(self, percept: Percept) -> MotorCommand:
        try:
            return self._ask(percept)
        except ValueError as exc:
            raise ValueError(f"callable {exc}") from None

    def _ask(self, percept: Percept) -> MotorCommand:
        obs = self._layout.observe(percept)
        try:
            action = self._policy(obs)
        except Exception as exc:
            raise ValueError(f"{self.callable!r} raised {type(exc).__name__}: {exc}") from exc
        try:
            return self._layout.command(action)
        except ValueError as exc:
            raise ValueError(f"{self.callable!r} returned an unusable action: {exc}") from None
