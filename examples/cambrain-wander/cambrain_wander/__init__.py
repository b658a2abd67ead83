"""An example third-party cambrain plugin: the ``wander`` behaviour kind.

Installed with ``pip install examples/cambrain-wander``, it is found through the
``cambrain`` entry-point group; nothing in cambrain names it.
"""

from __future__ import annotations

import attrs
import numpy as np

from cambrain.core import BuildContext, MotorCommand, Params, Percept, hookimpl
from cambrain.core.converters import number
from cambrain.core.validation import Integer, Number


class WanderParams(Params):
    """The ``wander`` kind's parameters: a scenario is checked against these (and
    ``cambrain schema`` shows them) before a Wander is made."""

    speed: Number(le=1e5, gt=0.0, description="mm/s of the faster wheel") = 50.0
    every: Integer(1, description="steps between two new curvatures") = 20
    max_turn: Number(0.0, 1.0, description="the largest curvature, 0..1") = 0.5


@attrs.define
class Wander:
    """Drive forward and pick a new random curvature every ``every`` steps (seeded); the
    faster wheel runs at ``speed``, which the robot's declared limit bounds."""

    speed: float = attrs.field(default=50.0, converter=number)
    every: int = attrs.field(default=20, validator=attrs.validators.ge(1))
    max_turn: float = attrs.field(default=0.5, converter=number)
    _rng: np.random.Generator | None = attrs.field(default=None, init=False)
    _turn: float = attrs.field(default=0.0, init=False)
    _count: int = attrs.field(default=0, init=False)

    def __attrs_post_init__(self) -> None:
        if not self.speed > 0:
            raise ValueError(f"speed must be > 0 mm/s, got {self.speed}")
        if not 0 <= self.max_turn <= 1:
            raise ValueError(f"max_turn must be in [0, 1], got {self.max_turn}")

    def bind(self, context: BuildContext) -> None:
        context.check_speeds(self, "speed")  # the backend's spec().action.max_speed

    def reset(self, rng: np.random.Generator) -> None:
        self._rng, self._turn, self._count = rng, 0.0, 0

    def act(self, percept: Percept) -> MotorCommand:
        if self._count % self.every == 0:
            self._turn = float(self._rng.uniform(-self.max_turn, self.max_turn))
        self._count += 1
        # the outer wheel keeps the speed, the inner one slows: never beyond ``speed``
        return MotorCommand(self.speed * min(1.0, 1.0 - self._turn),
                            self.speed * min(1.0, 1.0 + self._turn))


@hookimpl
def cambrain_register_behaviors(register):
    register("wander", Wander, params=WanderParams)
