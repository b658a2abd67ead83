"""The stable heart of cambrain: types, interfaces, hooks, registry, scenarios, run loop.

Nothing here imports a plugin; plugins are found through the plugin manager.
"""

from .arena import Arena, BatterySpec, Box, Circle, Lamp, RobotSpec
from .errors import CambrainError, ParameterError, PluginError, ScenarioError, ScenarioErrors
from .history import History
from .hookspecs import hookimpl, hookspec
from .interfaces import Arbiter, Backend, Behavior, BuildContext, Goal, Module, Sensor
from .params import Params
from .registry import Registry, default_registry
from .run import Run, StepFailure, build, run_scenario
from .scenario import MAX_STEPS_LIMIT, Scenario, load_scenario, parse_scenario
from .spec import Action, BackendSpec, Fact, GeometryKey, Reading
from .types import (
    Decision,
    MotorCommand,
    Percept,
    Pose,
    RunResult,
    Situation,
    StepRecord,
)

__all__ = [
    "MAX_STEPS_LIMIT", "Action", "Arbiter", "Arena", "Backend", "BackendSpec", "BatterySpec",
    "Behavior", "Box", "BuildContext", "CambrainError", "Circle", "Decision", "Fact",
    "GeometryKey", "Goal", "History", "Lamp", "Module", "MotorCommand", "ParameterError",
    "Params", "Percept", "PluginError", "Pose", "Reading", "Registry", "RobotSpec", "Run",
    "RunResult", "Scenario", "ScenarioError", "ScenarioErrors", "Sensor", "Situation",
    "StepFailure", "StepRecord", "build", "default_registry", "hookimpl", "hookspec",
    "load_scenario", "parse_scenario", "run_scenario",
]
