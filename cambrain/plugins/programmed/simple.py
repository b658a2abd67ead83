"""The two trivial modules of the paper: stop to recharge, and drive straight on."""

from __future__ import annotations

import attrs
import numpy as np

from cambrain.core import BuildContext, MotorCommand, ParameterError, Params, Percept
from cambrain.core.converters import number
from cambrain.core.validation import Number, schema_validator

#: mm/s: any speed a programmed module is given (the backend's max_speed bounds it further)
Speed = Number(-1000.0, 1000.0, description="mm/s, within the backend's max_speed")

class RechargeParams(Params):
    until: Number(le=1.0, gt=0.0, description="battery fraction to charge to") = 1.0
    resume: Number(0.0, 1.0, description="battery fraction to charge again below") = 0.9
    leave_speed: Speed = 40.0


class GoStraightParams(Params):
    speed: Speed = 60.0


@attrs.define
class Recharge:
    """Stand still (the battery refills only while stopped in the recharge area) until the
    battery reaches ``until`` of its capacity, then move on at ``leave_speed``.

    A latch gives hysteresis: once full, the module drives on (out of the area) and only
    stops to charge again when the battery has fallen below ``resume``; otherwise a robot
    would stop-start in the area on every step's 1-unit cost.
    """

    # each field's bounds are its schema's (RechargeParams), checked by schema_validator
    until: float = attrs.field(default=1.0, converter=number,
                               validator=schema_validator(RechargeParams))
    resume: float = attrs.field(default=0.9, converter=number,
                                validator=schema_validator(RechargeParams))
    leave_speed: float = attrs.field(default=40.0, converter=number,
                                     validator=schema_validator(RechargeParams))
    _charging: bool = attrs.field(default=True, init=False)

    def __attrs_post_init__(self) -> None:
        if not self.resume <= self.until:  # the relation of two keys: not a schema's bound
            raise ParameterError(f"resume must be in [0, until = {self.until}], got "
                                 f"{self.resume}", key="resume")

    def bind(self, context: BuildContext) -> None:
        context.check_speeds(self, "leave_speed")

    def reset(self, rng: np.random.Generator) -> None:
        self._charging = True

    def act(self, percept: Percept) -> MotorCommand:
        level = percept.battery_fraction
        if self._charging and level >= self.until:
            self._charging = False
        elif not self._charging and level < self.resume:
            self._charging = True
        if self._charging:
            return MotorCommand.stop()
        return MotorCommand(self.leave_speed, self.leave_speed)


@attrs.define
class GoStraight:
    """Both wheels at the same speed."""

    speed: float = attrs.field(default=60.0, converter=number,
                               validator=schema_validator(GoStraightParams))
    # commands are immutable: the same one serves every step at this speed
    _command: MotorCommand | None = attrs.field(default=None, init=False, repr=False,
                                                eq=False)

    def bind(self, context: BuildContext) -> None:
        context.check_speeds(self, "speed")

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def act(self, percept: Percept) -> MotorCommand:
        command = self._command
        if command is None or command.left is not self.speed:  # the very float (so -0.0
            command = self._command = MotorCommand(self.speed, self.speed)  # stays -0.0)
        return command
