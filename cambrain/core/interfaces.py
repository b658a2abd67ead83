"""What a plugin implements. Protocols, so that plugins need not inherit from anything."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import attrs
import numpy as np

from .arena import Arena, RobotSpec
from .types import Decision, MotorCommand, Percept, Situation


@attrs.frozen
class BuildContext:
    """Handed to a component's optional ``bind(context)`` once the scenario is known.

    A component that needs the arena (a region, a lamp) or a file next to the scenario
    checks it here and raises ``ValueError`` with a plain message if it is wrong; a message
    that starts with a parameter's name (``speed must be ...``) is reported under its key.

    ``max_speed`` is the backend's wheel-speed limit in mm/s (``inf`` if the backend does
    not declare one, and while the backend itself is being bound); a module whose speed
    parameters exceed it can refuse them here instead of failing in the first step.
    ``facts`` names what the backend reports in ``Percept.info`` (None if it does not say),
    so that a proposition on a misspelt fact fails at check time too.
    """

    arena: Arena
    robot: RobotSpec
    dt: float
    seed: int
    base_dir: Path
    sensors: tuple[str, ...] = ()
    goals: tuple[str, ...] = ()
    max_speed: float = math.inf
    facts: tuple[str, ...] | None = None

    def check_speeds(self, component: object, *names: str) -> None:
        """Refuse, when the scenario is built, a speed parameter the robot cannot drive."""
        for name in names:
            value = getattr(component, name)
            if abs(value) > self.max_speed:
                raise ValueError(f"{name} {value} mm/s is beyond the robot's "
                                 f"+-{self.max_speed} mm/s (the backend's max_speed)")


@runtime_checkable
class Sensor(Protocol):
    """A proposition: ``value`` in [0, 1]; 1.0 = true."""

    def value(self, percept: Percept) -> float: ...


@runtime_checkable
class Goal(Protocol):
    """A motivation with a real-valued strength >= 0."""

    def strength(self, percept: Percept) -> float: ...


@runtime_checkable
class Module(Protocol):
    """The code of a behaviour: maps a percept to wheel speeds."""

    def reset(self, rng: np.random.Generator) -> None: ...

    def act(self, percept: Percept) -> MotorCommand: ...


@attrs.frozen
class Behavior:
    """A node of the coordination network; the scenario declares its lists."""

    name: str
    module: Module
    preconditions: tuple[str, ...] = ()
    add_list: tuple[str, ...] = ()
    delete_list: tuple[str, ...] = ()
    priority: float | None = None
    gain: float = 1.0
    kind: str = ""

    def executable(self, situation: Situation) -> bool:
        return all(situation.is_true(p) for p in self.preconditions)

    def applicability(self, situation: Situation) -> float:
        """Degree to which all preconditions hold (product of truth values; 1 if none)."""
        degree = 1.0
        for p in self.preconditions:
            degree *= float(situation.propositions.get(p, 0.0))
        return degree


@runtime_checkable
class Arbiter(Protocol):
    """Chooses (or blends) behaviours each control step."""

    def reset(self, rng: np.random.Generator) -> None: ...

    def decide(self, situation: Situation, behaviors: Sequence[Behavior]) -> Decision: ...


@runtime_checkable
class Backend(Protocol):
    """A simulated (or real) robot."""

    def reset(self, seed: int) -> Percept: ...

    def step(self, command: MotorCommand) -> Percept: ...

    @property
    def alive(self) -> bool: ...

    def geometry(self) -> Mapping[str, Any]: ...

    # Optional: ``facts() -> tuple[str, ...]``, the keys of ``Percept.info`` it reports.
