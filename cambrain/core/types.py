"""The value types that flow through one control step."""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from typing import Any

import attrs
import numpy as np


def _finite(instance: Any, attribute: attrs.Attribute, value: float) -> None:
    if not math.isfinite(value):
        raise ValueError(f"{attribute.name} must be a finite number, got {value!r}")


@attrs.frozen
class MotorCommand:
    """Wheel speeds in mm/s (positive drives forward)."""

    left: float = attrs.field(converter=float, validator=_finite)
    right: float = attrs.field(converter=float, validator=_finite)

    @classmethod
    def stop(cls) -> MotorCommand:
        return cls(0.0, 0.0)

    def scaled(self, factor: float) -> MotorCommand:
        return MotorCommand(self.left * factor, self.right * factor)


@attrs.frozen
class Pose:
    """Ground truth, for logging and fitness only: mm, mm, radians (CCW from +x)."""

    x: float
    y: float
    heading: float


def _frozen(value: Any) -> np.ndarray:
    arr = np.asarray(value)
    if arr.flags.writeable:
        arr = arr.view()
        arr.setflags(write=False)
    return arr


_warned = False


def _readings(value: Mapping[str, Any]) -> Mapping[str, np.ndarray]:
    return {name: _frozen(v) for name, v in value.items()}


@attrs.frozen(eq=False, init=False)
class Percept:
    """What the robot senses after a step.

    ``readings``: named sensor arrays, as the backend's spec declares them (name, shape,
    range, unit: :class:`cambrain.core.spec.Reading`), read-only; ``battery`` and
    ``battery_max``: the core's energy model (units of the scenario's ``[robot.battery]``);
    ``info``: named scalar facts of the backend (its spec's ``facts``); ``pose``: ground
    truth, for logging and fitness only; ``time``: simulated seconds.

    ``Percept(ir=..., light=..., ...)`` (readings as keywords) is deprecated: pass
    ``readings={"ir": ..., "light": ...}``.
    """

    readings: Mapping[str, np.ndarray]
    battery: float
    battery_max: float
    info: Mapping[str, float]
    pose: Pose
    time: float

    def __init__(self, readings: Mapping[str, Any] | None = None, battery: float = 0.0,
                 battery_max: float = 0.0, info: Mapping[str, float] | None = None,
                 pose: Pose = Pose(0.0, 0.0, 0.0), time: float = 0.0,
                 **legacy: Any) -> None:
        if legacy:
            global _warned
            if not _warned:  # once: a batch loop would warn millions of times
                _warned = True
                warnings.warn("Percept(ir=..., light=...) is deprecated; pass "
                              "readings={'ir': ..., 'light': ...}", DeprecationWarning,
                              stacklevel=2)
            readings = {**(readings or {}), **legacy}
        self.__attrs_init__(_readings(readings or {}), battery, battery_max,
                            {} if info is None else info, pose, time)

    @classmethod
    def trusted(cls, readings: Mapping[str, np.ndarray], battery: float, battery_max: float,
                info: Mapping[str, float], pose: Pose, time: float) -> Percept:
        """For a backend's step loop: ``readings`` are read-only arrays already, so none is
        wrapped or checked (about 2 us a step of the one-robot Khepera)."""
        percept = object.__new__(cls)
        percept.__attrs_init__(readings, battery, battery_max, info, pose, time)
        return percept

    @property
    def battery_fraction(self) -> float:
        return self.battery / self.battery_max if self.battery_max > 0 else 0.0


@attrs.frozen(eq=False)
class Situation:
    """Everything an arbiter may look at in one control step."""

    step: int
    percept: Percept
    propositions: Mapping[str, float]
    goals: Mapping[str, float]
    protected: Mapping[str, float]

    def is_true(self, name: str) -> bool:
        return self.propositions.get(name, 0.0) >= 0.5


@attrs.frozen(eq=False)
class Decision:
    """An arbiter's answer: the command, who is acting (with weights) and values to log."""

    command: MotorCommand
    active: Mapping[str, float] = attrs.field(factory=dict)
    trace: Mapping[str, float] = attrs.field(factory=dict)

    @property
    def selected(self) -> str | None:
        """The behaviour with the largest weight, or None when nothing acts."""
        active = self.active
        if len(active) == 1:  # a selecting arbiter's answer, every step of most runs
            return next(iter(active))
        if not active:
            return None
        return max(active.items(), key=lambda kv: kv[1])[0]


@attrs.frozen(eq=False)
class StepRecord:
    """One control step, as handed to the ``cambrain_step`` hook."""

    step: int
    situation: Situation
    decision: Decision
    percept: Percept


@attrs.define
class RunResult:
    """The outcome of a run; kept even when a run stops early.

    ``stop_reason``: ``max_steps``, ``battery_empty``, ``error`` (``error`` says what failed
    and when), ``interrupted`` (Ctrl-C) or ``terminated`` (SIGTERM); ``not started`` until
    the first step. A stopped run's counts cover the steps it took (``steps``).
    """

    scenario: str
    seed: int
    steps: int = 0
    alive: bool = True
    stop_reason: str = "not started"
    error: str | None = None
    selections: dict[str, int] = attrs.field(factory=dict)
    collisions: int = 0
    recharges: int = 0
    charging_steps: int = 0
    distance: float = 0.0
    battery_min: float = math.inf
    battery_mean: float = 0.0
    battery_final: float = 0.0
    recording: str | None = None

    def to_dict(self) -> dict[str, Any]:
        d = attrs.asdict(self)
        if not math.isfinite(d["battery_min"]):
            d["battery_min"] = None
        return d
