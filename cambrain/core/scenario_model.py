"""The scenario format (``docs/scenarios.md``) as pydantic models, bounded by :mod:`.limits`.

These models say what each key of the format is: its type, its range, its default, which
keys a table allows. A component table (``[backend]``, ``[arbiter]``, each sensor, goal and
behaviour) holds its ``kind`` and the format's own keys; its other keys are the kind's
parameters, validated against the kind's schema (:mod:`.params`) once the kind is known.
What relates two keys (a shape inside the room, a precondition naming a defined sensor)
is checked by :mod:`.scenario` after these.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import ConfigDict, Field

from .gym_table import GymTable
from .limits import (
    ARENA_SIZE,
    DT,
    HEADING,
    MAX_BATTERY,
    MAX_ENTRIES,
    MAX_GAIN,
    MAX_PRIORITY,
    MAX_STEPS,
    REACH,
)
from .validation import ComponentName, FileName, Flag, Integer, Number, Numbers, Table, Text

Coordinate = Number(description="mm")
Amount = Number(0.0, MAX_BATTERY, description="battery units")


class Meta(Table):
    """``[scenario]``: what the run is called and how long it lasts."""

    name: FileName = Field(description="names the recording runs/<name>-seed<N>.rrd")
    seed: Integer(0, 2**63 - 1) = 0
    max_steps: Integer(1, MAX_STEPS) = 20000
    dt: Number(DT[0], DT[1], description="s per control step") = 0.1


class Shape(Table):
    """An obstacle or a region: exactly one of ``box = [x, y, w, h]`` or
    ``circle = [x, y, r]`` (mm; w, h and r at least MIN_SHAPE)."""

    box: Annotated[list[Coordinate], Field(min_length=4, max_length=4)] | None = None
    circle: Annotated[list[Coordinate], Field(min_length=3, max_length=3)] | None = None

    model_config = ConfigDict(json_schema_extra={"minProperties": 1, "maxProperties": 1})


class LampTable(Table):
    at: Numbers(2) = Field(description="mm, inside the arena")
    reach: Number(REACH[0], REACH[1], description="mm") = 250.0


def _entries(annotation: Any) -> Any:
    return Annotated[annotation, Field(max_length=MAX_ENTRIES)]


class ArenaTable(Table):
    size: Numbers(2, ARENA_SIZE[0], ARENA_SIZE[1]) = Field(description="mm: width, height")
    obstacles: _entries(list[Shape]) = []
    lamps: _entries(list[LampTable]) = []
    regions: _entries(dict[ComponentName, Shape]) = {}


class Start(Table):
    at: Numbers(2) = Field(description="mm, inside the arena")
    heading: Number(HEADING[0], HEADING[1], description="degrees") = 0.0


class BatteryTable(Table):
    initial: Number(le=MAX_BATTERY, gt=0.0) = 2500.0
    max: Number(le=MAX_BATTERY, gt=0.0) | None = Field(
        None, description="default: the larger of initial and 2500")
    cost_per_step: Amount = 1.0
    recharge_per_step: Amount | None = Field(None, description="default: max")
    region: Text = "recharge_area"


class RobotTable(Table):
    start: Start
    battery: BatteryTable = BatteryTable()


class Component(Table):
    """A component's table: its ``kind``; every other key is a parameter of that kind."""

    model_config = ConfigDict(extra="allow")

    kind: Text


class GoalTable(Component):
    protected: Flag = False


Names = Annotated[list[Text], Field(description="defined sensors or goals, no repeats")]


class BehaviorTable(Component):
    preconditions: Names = []
    add: Names = []
    delete: Names = []
    priority: Number(-MAX_PRIORITY, MAX_PRIORITY) | None = None
    gain: Number(0.0, MAX_GAIN) = 1.0


class ScenarioFile(Table):
    """A whole scenario file."""

    scenario: Meta
    backend: Component
    arena: ArenaTable
    robot: RobotTable
    sensors: _entries(dict[ComponentName, Component]) = {}
    goals: _entries(dict[ComponentName, GoalTable]) = {}
    behaviors: Annotated[dict[ComponentName, BehaviorTable],
                         Field(min_length=1, max_length=MAX_ENTRIES)]
    arbiter: Component
    gym: GymTable = Field(GymTable(), description="reward and termination for "
                          "cambrain.gym's environments; cambrain run ignores it")


#: the registry category of each kind-carrying table of a scenario
CATEGORIES = {"backend": "backends", "arbiter": "arbiters", "behaviors": "behaviors",
              "sensors": "sensors", "goals": "goals"}
#: Keys of a behaviour table that belong to the scenario format (the network's lists),
#: not to the behaviour's module; every other key is a module parameter.
RESERVED_BEHAVIOR_KEYS = tuple(BehaviorTable.model_fields)
#: Keys of a goal table that are not parameters of the goal kind.
RESERVED_GOAL_KEYS = tuple(GoalTable.model_fields)
