"""``PointBot``: a kinematic disc with a 16-ray range finder, no physics, no light sensors.

Motion: a differential drive integrated exactly over ``dt`` (unicycle: ``v = (l + r) / 2``,
``w = (r - l) / wheel_base``); a move that would bring the body closer than its radius to a
wall or obstacle is not made (the robot stays put and ``bumped`` is 1). Sensing: 16 rays
spread evenly around the body from its centre; each reads the distance to the nearest
surface in mm, capped at ``reach``. Battery: the scenario's ``[robot.battery]``, paid each
step, refilled while stopped in its region.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import Field

from cambrain.core import (
    Action,
    Arena,
    BackendSpec,
    Fact,
    GeometryKey,
    MotorCommand,
    ParameterError,
    Params,
    Percept,
    Pose,
    Reading,
    RobotSpec,
)
from cambrain.core.battery import Battery, stopped
from cambrain.core.metrics import recharged_fact
from cambrain.core.validation import Number

from .rays import cast, clearance, discs, segments

RAYS = 16


Length = Number(gt=0.0, lt=1e5)


class PointBotParams(Params):
    """Backend kind ``pointbot`` (its ``arena``, ``robot`` and ``dt`` come from the core)."""

    radius: Length = Field(15.0, description="mm")
    reach: Length = Field(300.0, description="mm: the range finder's reach")
    max_speed: Length = Field(120.0, description="mm/s per wheel")
    wheel_base: Length = Field(30.0, description="mm")


class PointBot:
    """Backend kind ``pointbot``; parameters ``radius``, ``reach``, ``max_speed``,
    ``wheel_base`` (mm, mm, mm/s, mm)."""

    def __init__(self, arena: Arena, robot: RobotSpec, dt: float = 0.1, radius: float = 15.0,
                 reach: float = 300.0, max_speed: float = 120.0,
                 wheel_base: float = 30.0) -> None:
        for name, value in (("radius", radius), ("reach", reach), ("max_speed", max_speed),
                            ("wheel_base", wheel_base)):
            if isinstance(value, bool) or not isinstance(value, int | float) \
                    or not 0 < value < 1e5:
                raise ValueError(f"{name} must be a number in (0, 1e5), got {value!r}")
        self.arena, self.robot, self.dt = arena, robot, float(dt)
        self.radius, self.reach = float(radius), float(reach)
        self.max_speed, self.wheel_base = float(max_speed), float(wheel_base)
        if clearance(np.array([robot.x, robot.y]), arena) < self.radius:
            raise ParameterError(f"[{robot.x:g}, {robot.y:g}]: the pointbot (radius "
                                 f"{self.radius:g} mm) overlaps a wall or obstacle",
                                 key="robot.start.at")
        self._angles = np.linspace(-math.pi, math.pi, RAYS, endpoint=False)
        self._segments, self._discs = segments(arena), discs(arena)
        self._regions = list(arena.regions.items())
        charger = robot.battery.region
        within = f"in_{charger}" if charger in arena.regions else None
        self._spec = BackendSpec(
            readings=(Reading(
                "range", (RAYS,), 0.0, self.reach, dtype="float64", unit="mm", salient="low",
                description="distance from the centre to the nearest surface along each ray",
                poses=np.column_stack([np.zeros(RAYS), np.zeros(RAYS),
                                       np.degrees(self._angles)]),
                reach=self.reach),),
            action=Action(self.max_speed),
            facts=(Fact("bumped", "flag", "1 when this step's move was blocked",
                        counts="collisions"),
                   recharged_fact("battery added this step", within),
                   *(Fact(f"in_{name}", "flag", f"1 while the centre is in region '{name}'")
                     for name, _ in self._regions)),
            geometry=(GeometryKey("robot_radius", "radius of the disc, mm"),
                      GeometryKey("wheel_base", "distance between the wheels, mm"),
                      GeometryKey("walls", "[x0, y0, x1, y1] of the border and box sides, mm")))
        self.pose = [robot.x, robot.y, robot.heading]
        self.battery = Battery(robot.battery)
        self.battery.reset()
        self.time = 0.0

    def spec(self) -> BackendSpec:
        return self._spec

    def geometry(self) -> dict[str, Any]:
        return {"robot_radius": self.radius, "wheel_base": self.wheel_base,
                "walls": self._segments.tolist()}

    @property
    def alive(self) -> bool:
        return self.battery.alive

    def reset(self, seed: int) -> Percept:
        self.pose = [self.robot.x, self.robot.y, self.robot.heading]
        self.battery.reset()
        self.time = 0.0
        return self._percept(bumped=False, recharged=0.0)

    def step(self, command: MotorCommand) -> Percept:
        left = min(max(command.left, -self.max_speed), self.max_speed)
        right = min(max(command.right, -self.max_speed), self.max_speed)
        x, y, h = self.pose
        v, w = (left + right) / 2.0, (right - left) / self.wheel_base
        if abs(w) < 1e-9:
            nx, ny = x + v * math.cos(h) * self.dt, y + v * math.sin(h) * self.dt
        else:
            r = v / w
            nx = x + r * (math.sin(h + w * self.dt) - math.sin(h))
            ny = y - r * (math.cos(h + w * self.dt) - math.cos(h))
        nh = (h + w * self.dt + math.pi) % (2 * math.pi) - math.pi
        bumped = clearance(np.array([nx, ny]), self.arena) < self.radius
        self.pose = [x, y, nh] if bumped else [nx, ny, nh]
        self.time += self.dt
        region = self.arena.regions.get(self.robot.battery.region)
        inside = region is not None and region.contains(self.pose[0], self.pose[1])
        recharged = self.battery.step(stopped(left, right), inside)
        return self._percept(bumped=bumped, recharged=recharged)

    def _percept(self, bumped: bool, recharged: float) -> Percept:
        x, y, h = self.pose
        ranges = cast(np.array([x, y]), self._angles + h, self._segments, self._discs,
                      self.reach)
        info = {"bumped": 1.0 if bumped else 0.0, "recharged": float(recharged)}
        for name, shape in self._regions:
            info[f"in_{name}"] = 1.0 if shape.contains(x, y) else 0.0
        return Percept({"range": ranges}, battery=self.battery.level,
                       battery_max=self.robot.battery.max, info=info, pose=Pose(x, y, h),
                       time=self.time)
