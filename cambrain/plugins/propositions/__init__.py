"""Built-in proposition (sensor) and goal kinds of the paper's network."""

from __future__ import annotations

from cambrain.core import hookimpl

from .goals import (
    BatteryBelowGoal,
    BatteryBelowGoalParams,
    BatteryDeficit,
    BatteryDeficitParams,
    Constant,
    ConstantParams,
)
from .sensors import (
    BatteryBelow,
    BatteryBelowParams,
    FactAbove,
    FactBelow,
    FactParams,
    InRegion,
    InRegionParams,
    Threshold,
    ThresholdParams,
)


@hookimpl
def cambrain_register_sensors(register):
    register("in_region", InRegion, params=InRegionParams)
    register("threshold", Threshold, params=ThresholdParams)
    register("fact_below", FactBelow, params=FactParams)
    register("fact_above", FactAbove, params=FactParams)
    register("battery_below", BatteryBelow, params=BatteryBelowParams)


@hookimpl
def cambrain_register_goals(register):
    register("battery_deficit", BatteryDeficit, params=BatteryDeficitParams)
    register("battery_below", BatteryBelowGoal, params=BatteryBelowGoalParams)
    register("constant", Constant, params=ConstantParams)
