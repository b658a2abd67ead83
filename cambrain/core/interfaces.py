"""What a plugin implements. Protocols, so that plugins need not inherit from anything."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import attrs
import numpy as np

from .arena import Arena, RobotSpec
from .errors import ParameterError
from .spec import BackendSpec, Reading
from .types import Decision, MotorCommand, Percept, Situation


@attrs.define
class WorkBudget:
    """Work the components of one build declare, summed per kind of work.

    Each component is bounded on its own, but a scenario may name many: 256 of the largest
    CoDi modules took 39 s to grow at ``cambrain check`` and 9 s a control step to run. A
    component that costs work calls :meth:`spend` when it is bound, with the scenario-wide
    limits of that kind of work (its plugin knows them); past a limit the scenario is
    refused, naming the component that went over. ``step``: work per control step;
    ``build``: work done once, when it is built.
    """

    spent: dict[str, list[float]] = attrs.field(factory=dict)

    def spend(self, unit: str, *, step: float = 0.0, build: float = 0.0,
              step_limit: float = math.inf, build_limit: float = math.inf) -> None:
        total = self.spent.setdefault(unit, [0.0, 0.0])
        for i, (amount, limit, when) in enumerate(((step, step_limit, "per control step"),
                                                   (build, build_limit, "to build"))):
            if total[i] + amount > limit:
                raise ValueError(f"with the components before it, this one makes "
                                 f"{total[i] + amount:,.0f} {unit} {when}; a scenario may "
                                 f"have at most {limit:,.0f}")
        total[0] += step
        total[1] += build


@attrs.frozen
class BuildContext:
    """Handed to a component's optional ``bind(context)`` once the scenario is known.

    A component that needs the arena (a region, a lamp) or a file next to the scenario
    checks it here and raises ``ValueError`` with a plain message if it is wrong; a message
    that starts with a parameter's name (``speed must be ...``) is reported under its key.

    ``budget`` sums the work the build's components declare (:class:`WorkBudget`).

    ``spec`` is the backend's :class:`~cambrain.core.spec.BackendSpec` (None while the
    backend itself is being bound): a component reads its readings' ranges and shapes and the
    wheel-speed limit there, so that a proposition on a misspelt reading or fact, a bound no
    reading can cross, or a speed beyond the robot's fails at check time, not at step 1.
    """

    arena: Arena
    robot: RobotSpec
    dt: float
    seed: int
    base_dir: Path
    sensors: tuple[str, ...] = ()
    goals: tuple[str, ...] = ()
    spec: BackendSpec | None = None
    #: one object for the whole build (``attrs.evolve`` passes it on)
    budget: WorkBudget = attrs.field(factory=WorkBudget, eq=False)

    @property
    def max_speed(self) -> float:
        """The backend's wheel-speed limit in mm/s (``inf`` while no spec is known)."""
        return math.inf if self.spec is None else self.spec.max_speed

    @property
    def facts(self) -> tuple[str, ...] | None:
        """The keys the backend reports in ``Percept.info`` (None while no spec is known)."""
        return None if self.spec is None else self.spec.fact_names

    def reading(self, name: str) -> Reading | None:
        """The declared reading ``name`` (ValueError naming the known ones if the backend has
        none of that name); None while no spec is known."""
        return None if self.spec is None else self.spec.reading(name)

    def check_speeds(self, component: object, *names: str) -> None:
        """Refuse, when the scenario is built, a speed parameter the robot cannot drive."""
        for name in names:
            value = getattr(component, name)
            if abs(value) > self.max_speed:
                raise ParameterError(f"{name} {value} mm/s is beyond the robot's "
                                     f"+-{self.max_speed} mm/s (the backend's max_speed)",
                                     key=name)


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
    """A simulated (or real) robot.

    ``spec()`` declares its readings, action limits, facts and geometry keys
    (:class:`~cambrain.core.spec.BackendSpec`); it is called once, after the backend is
    built, and must not change during a run. ``reset(seed)`` and ``step(command)`` return a
    :class:`Percept` whose ``readings`` and ``info`` keys are those of the spec.
    ``geometry()`` describes the static scene (the keys are those of ``spec().geometry``).
    """

    def spec(self) -> BackendSpec: ...

    def reset(self, seed: int) -> Percept: ...

    def step(self, command: MotorCommand) -> Percept: ...

    @property
    def alive(self) -> bool: ...

    def geometry(self) -> Mapping[str, Any]: ...


# Optional methods. A component has them or not; the core asks with ``isinstance`` on these
# protocols (never by probing attribute names), and each names who calls it.

@runtime_checkable
class Bindable(Protocol):
    """Any component (backend, sensor, goal, module, arbiter): ``bind(context)`` is called by
    the build (``core.factories.instantiate``) right after the component is made, with a
    :class:`BuildContext`; it may refuse the scenario by raising ``ValueError``."""

    def bind(self, context: BuildContext) -> None: ...


@runtime_checkable
class Preparable(Protocol):
    """An arbiter: ``prepare(behaviors, sensors, goals)`` is called by the build once every
    behaviour exists (MASM precomputes its links here); ``ValueError`` refuses the scenario,
    reported under the arbiter's key."""

    def prepare(self, behaviors: Sequence[Behavior], sensors: tuple[str, ...],
                goals: tuple[str, ...]) -> None: ...


@runtime_checkable
class Closable(Protocol):
    """A backend holding a resource (a serial port, a viewer): ``close()`` is called by the
    run loop when a run ends, however it ends, and by ``cambrain check`` after its dry step.
    It must be safe to call twice."""

    def close(self) -> None: ...


@runtime_checkable
class HasCellImage(Protocol):
    """A behaviour module with a picture of its insides: ``cell_type_image()`` (an RGB uint8
    ``[H, W, 3]`` array, or ``[H, W]`` cell-type codes with a ``CELL_COLORS`` palette on the
    module) is logged once per run by the rerun plugin as ``modules/<behaviour>/cells``."""

    def cell_type_image(self) -> np.ndarray: ...
