"""The parameters of backend kind ``khepera``: their schema (:class:`KheperaParams`, which
a scenario's ``[backend]`` table is checked against), and the checks the simulator makes
when it is built directly in Python, which read the bounds from that schema
(:func:`cambrain.core.validation.check_field`), so each is written once."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import attrs
from pydantic import Field

from cambrain.core import Params
from cambrain.core.validation import Integer, Number, check_field, one_of

from .robot import MAX_SPEED, WHEEL_BASE

IR_MODELS = ("khepera", "enki")
#: the physics engines: chipmunk's rigid bodies (:mod:`.physics`) or the compiled
#: kinematic push-out (:mod:`.kinematic`), which is a new version of the task
PHYSICS = ("chipmunk", "kinematic")
MAX_SUBSTEPS = 100


# -- the scenario's [backend] table of kind 'khepera' (docs/khepera.md) -------------------

Amplitude = Number(0.0, 1.0, description="relative: v becomes v * U[1 - n, 1 + n)")


class NoiseParams(Params):
    """``noise = { ... }``: the amplitudes of :class:`Noise`."""

    ir: Amplitude = 0.10
    light: Amplitude = 0.05
    wheels: Amplitude = 0.0
    translation: Amplitude = 0.0
    rotation: Amplitude = 0.0


class KheperaParams(Params):
    """Backend kind ``khepera`` (its ``arena``, ``robot`` and ``dt`` come from the core)."""

    noise: NoiseParams = Field(default_factory=NoiseParams)
    max_speed: Number(le=10_000.0, gt=0.0, description="mm/s per wheel") = MAX_SPEED
    wheel_base: Number(le=1_000.0, gt=1.0, description="mm") = WHEEL_BASE
    ir_model: one_of(*IR_MODELS) = "khepera"
    substeps: Integer(1, MAX_SUBSTEPS, description="physics substeps per control step; "
                      "default: enough that each moves the robot at most 1 mm") | None = None
    physics: one_of(*PHYSICS) = Field("chipmunk", description=(
        "chipmunk: rigid bodies (pymunk), the default; kinematic: a compiled push-out of "
        "walls, cheaper per robot, not chipmunk's trajectories bit for bit"))


@attrs.frozen
class Noise:
    """Relative noise amplitudes n: a value v becomes v * U[1 - n, 1 + n).

    ``wheels`` multiplies each wheel by its own factor; ``translation`` and ``rotation``
    are the motion noise of Khepera Simulator 2.0 (see :mod:`.noise`): one factor common
    to both wheels and one that drives them apart, drawn per step from a generator of
    their own, so turning them on leaves the sensor noise of a seed unchanged.
    """

    # defaults and bounds are NoiseParams' (checked by from_value)
    ir: float = NoiseParams.model_fields["ir"].default
    light: float = NoiseParams.model_fields["light"].default
    wheels: float = NoiseParams.model_fields["wheels"].default
    translation: float = NoiseParams.model_fields["translation"].default
    rotation: float = NoiseParams.model_fields["rotation"].default

    @property
    def max_wheel_gain(self) -> float:
        """The largest factor a wheel's speed can be multiplied by."""
        return (1.0 + self.wheels) * (1.0 + self.translation + self.rotation)

    @classmethod
    def from_value(cls, value: Noise | Mapping[str, Any] | None) -> Noise:
        if value is None:
            return cls()
        if isinstance(value, Noise):
            return value
        if not isinstance(value, Mapping):
            raise ValueError(f"noise must be a table like {{ir = 0.1, light = 0.05, "
                             f"wheels = 0.0}}, got {value!r}")
        allowed = [f.name for f in attrs.fields(cls)]
        for key in value:
            if key not in allowed:
                raise ValueError(f"noise.{key}: unknown noise key '{key}' (allowed: "
                                 f"{', '.join(allowed)})")
        amps = {k: _amplitude(k, v) for k, v in value.items()}
        return cls(**amps)


def _amplitude(key: str, value: Any) -> float:
    return float(check_field(NoiseParams, key, value, key=f"noise.{key}"))


def positive(name: str, value: Any) -> float:
    """A finite number > 0 (speeds, lengths)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{name} must be a number > 0, got {value!r}")
    value = float(value)
    if not (value > 0.0 and math.isfinite(value)):
        raise ValueError(f"{name} must be a finite number > 0, got {value}")
    return value


def option(name: str, value: Any) -> Any:
    """A ``[backend]`` parameter of the simulator made in Python (``max_speed``,
    ``wheel_base``, ``ir_model``, ``substeps``, ``physics``), checked against
    :class:`KheperaParams`, which holds its bounds: a ParameterError (a ValueError) naming
    it otherwise."""
    return check_field(KheperaParams, name, value)


#: the most a robot may travel in one physics substep (mm): well under its radius, so that
#: it can never step through a wall or an obstacle's edge between two contact checks
MAX_TRAVEL_PER_SUBSTEP = 5.0


def check_travel(max_speed: float, dt: float, n_substeps: int) -> None:
    travel = max_speed * dt / n_substeps
    if travel > MAX_TRAVEL_PER_SUBSTEP:
        raise ValueError(f"max_speed {max_speed:g} mm/s x dt {dt:g} s in {n_substeps} substeps "
                         f"moves {travel:.1f} mm per substep; at most {MAX_TRAVEL_PER_SUBSTEP:g} "
                         f"mm keeps the robot from passing through walls (lower max_speed or "
                         f"scenario.dt, or raise substeps, at most {MAX_SUBSTEPS})")


