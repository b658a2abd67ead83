"""Small real plugins used by the core tests: a point-robot backend with no physics.

It lets the core's hooks, run loop and failure handling be tested on their own, apart
from the Khepera simulator (which has its own tests).
"""

from __future__ import annotations

import math

import attrs
import numpy as np

from cambrain.core import (
    Action,
    BackendSpec,
    Fact,
    GeometryKey,
    MotorCommand,
    Percept,
    Pose,
    Reading,
    hookimpl,
)

#: The point robot's ring: 8 sensors on a 20 mm circle, pointing outwards.
RING_DEG = np.array([90.0, 45.0, 10.0, -10.0, -45.0, -90.0, 170.0, -170.0])
RING = np.column_stack([20 * np.cos(np.radians(RING_DEG)), 20 * np.sin(np.radians(RING_DEG)),
                        RING_DEG])


@attrs.define
class PointRobot:
    """A unicycle point in the arena; IR reads the distance to the nearest border wall."""

    arena: object
    robot: object
    dt: float
    max_speed: float = 80.0
    pose: list = attrs.field(factory=lambda: [0.0, 0.0, 0.0])
    battery: float = 0.0
    t: float = 0.0

    def spec(self) -> BackendSpec:
        return BackendSpec(
            readings=(Reading("ir", (8,), 0, 1023, dtype="int64", unit="adc", poses=RING,
                              reach=30.0),
                      Reading("light", (8,), 50, 500, dtype="int64", salient="low",
                              poses=RING)),
            action=Action(self.max_speed),
            facts=(Fact("collided", "flag", "never: no physics", counts="collisions"),
                   Fact("distance_to_light", "mm", "always 1e9"),
                   Fact("recharged", "battery", "always 0", counts="recharges"),
                   *(Fact(f"in_{n}", "flag", "inside the region")
                     for n in self.arena.regions)),
            geometry=(GeometryKey("width", "mm"), GeometryKey("height", "mm")))

    def reset(self, seed: int) -> Percept:
        self.pose = [self.robot.x, self.robot.y, self.robot.heading]
        self.battery, self.t = self.robot.battery.initial, 0.0
        return self._percept(recharged=0.0)

    def step(self, command: MotorCommand) -> Percept:
        left, right = (float(np.clip(v, -self.max_speed, self.max_speed))
                       for v in (command.left, command.right))
        v, w = (left + right) / 2, (right - left) / 53.0
        x, y, h = self.pose
        h += w * self.dt
        x = min(max(x + v * math.cos(h) * self.dt, 1.0), self.arena.width - 1.0)
        y = min(max(y + v * math.sin(h) * self.dt, 1.0), self.arena.height - 1.0)
        self.pose = [x, y, h]
        self.t += self.dt
        self.battery -= self.robot.battery.cost_per_step
        return self._percept(recharged=0.0)

    @property
    def alive(self) -> bool:
        return self.battery > 0

    def geometry(self):
        return {"width": self.arena.width, "height": self.arena.height}

    def _percept(self, recharged: float) -> Percept:
        x, y, h = self.pose
        wall = min(x, y, self.arena.width - x, self.arena.height - y)
        return Percept(self._readings(x, y, wall), battery=self.battery,
                       battery_max=self.robot.battery.max,
                       info={"collided": 0.0, "distance_to_light": 1e9, "recharged": recharged,
                             **{f"in_{n}": float(s.contains(x, y))
                                for n, s in self.arena.regions.items()}},
                       pose=Pose(x, y, h), time=self.t)


    def _readings(self, x: float, y: float, wall: float) -> dict:
        return {"ir": np.full(8, 1023 if wall < 30 else 0), "light": np.full(8, 500)}


@attrs.define
class SonarPointRobot(PointRobot):
    """The point robot with one more reading, ``sonar`` (distance to the nearest wall, mm):
    the only code that adds it; propositions and the rerun log see it through the spec."""

    def spec(self) -> BackendSpec:
        base = super().spec()
        sonar = Reading("sonar", (1,), 0.0, 2000.0, unit="mm", salient="low")
        return attrs.evolve(base, readings=(*base.readings, sonar))

    def _readings(self, x: float, y: float, wall: float) -> dict:
        return {**super()._readings(x, y, wall), "sonar": np.array([min(wall, 2000.0)])}


class PointRobotPlugin:
    @hookimpl
    def cambrain_register_backends(self, register):
        register("point", PointRobot)
        register("sonar-point", SonarPointRobot)


def point_scenario_raw(steps: int = 100, battery: float = 1000.0) -> dict:
    return {
        "scenario": {"name": "point", "seed": 4, "max_steps": steps, "dt": 0.1},
        "backend": {"kind": "point"},
        "arena": {"size": [1000, 1000], "regions": {"recharge_area": {"circle": [500, 500, 100]}}},
        "robot": {"start": {"at": [500, 100], "heading": 90},
                  "battery": {"initial": battery, "max": battery}},
        "sensors": {"wall_close": {"kind": "threshold", "reading": "ir", "above": 500},
                    "free": {"kind": "threshold", "reading": "ir", "below": 500}},
        "goals": {"full_battery": {"kind": "battery_deficit"}},
        "behaviors": {
            "turning": {"kind": "avoid_obstacle", "preconditions": ["wall_close"], "add": ["free"]},
            "cruising": {"kind": "go_straight", "preconditions": ["free"], "add": ["wall_close"]},
        },
        "arbiter": {"kind": "priority"},
    }


class BreaksDown:
    """A behaviour module that drives straight for ``after`` acts and then raises: a run
    that fails part-way, for tests of what a failed run leaves behind."""

    def __init__(self, after: int = 5) -> None:
        self.after, self.acts = after, 0

    def reset(self, rng):
        self.acts = 0

    def act(self, percept):
        self.acts += 1
        if self.acts > self.after:
            raise RuntimeError("motor driver overheated")
        return MotorCommand(50.0, 50.0)


class BreaksDownPlugin:
    @hookimpl
    def cambrain_register_behaviors(self, register):
        register("breaks_down", BreaksDown)


def registry_with_breaks_down():
    """A fresh registry (the process-wide default must not keep a test plugin) with the
    ``breaks_down`` behaviour kind added."""
    from cambrain.core import Registry

    registry = Registry()
    registry.add(BreaksDownPlugin(), "breaks_down")
    return registry


def distribution_files(dist: str, entry_points: dict[str, str] | str,
                       modules: dict[str, str] | None = None, version: str = "1.0",
                       folder: str = "site") -> tuple[tuple[str, str], ...]:
    """The files of a small installed distribution, as (path, text) pairs under ``folder``
    (which goes on PYTHONPATH): its modules plus ``NAME-VERSION.dist-info/`` with METADATA
    and ``entry_points.txt`` for the ``cambrain`` group. ``entry_points`` maps entry-point
    names to ``module:attr`` values, or is the raw text of the group's lines."""
    lines = entry_points if isinstance(entry_points, str) else "".join(
        f"{name} = {value}\n" for name, value in entry_points.items())
    info = f"{folder}/{dist.replace('-', '_')}-{version}.dist-info"
    return (*((f"{folder}/{path}", text) for path, text in (modules or {}).items()),
            (f"{info}/METADATA", f"Metadata-Version: 2.1\nName: {dist}\nVersion: {version}\n"),
            (f"{info}/entry_points.txt", f"[cambrain]\n{lines}"))


def write_distribution(root, dist: str, entry_points: dict[str, str] | str,
                       modules: dict[str, str] | None = None, version: str = "1.0",
                       folder: str = "site"):
    """:func:`distribution_files` written under ``root``; returns the PYTHONPATH folder."""
    from pathlib import Path

    for path, text in distribution_files(dist, entry_points, modules, version, folder):
        target = Path(root) / path
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text, encoding="utf-8")
    return Path(root) / folder
