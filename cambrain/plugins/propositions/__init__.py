"""Built-in proposition (sensor) and goal kinds of the paper's network."""

from __future__ import annotations

from cambrain.core import hookimpl

from .goals import BatteryBelowGoal, BatteryDeficit, Constant
from .sensors import BatteryBelow, FactAbove, FactBelow, InRegion, Threshold


@hookimpl
def cambrain_register_sensors(register):
    register("in_region", InRegion)
    register("threshold", Threshold)
    register("fact_below", FactBelow)
    register("fact_above", FactAbove)
    register("battery_below", BatteryBelow)


@hookimpl
def cambrain_register_goals(register):
    register("battery_deficit", BatteryDeficit)
    register("battery_below", BatteryBelowGoal)
    register("constant", Constant)
