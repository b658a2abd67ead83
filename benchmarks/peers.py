"""Peers measured in the same run: a plain Python loop over pymunk for one Khepera.

What someone would write without cambrain's kernels: the same arena and the same pymunk
"tank" robot (a dynamic circle dragged by a kinematic body through force-limited joints),
``space.step`` for each of the substeps, one ``segment_query_first`` per IR ray (8 sensors
x 3 rays), the same IR response table and Khepera Simulator 2.0 light law in ``math``, and
the same amount of sensor noise drawn per step. No numpy in the step, no caching.
"""

from __future__ import annotations

import bisect
import math

import numpy as np
import pymunk

from cambrain.core.arena import Arena
from cambrain.plugins.khepera.ir_models import KHEPERA_KNOTS_MM, KHEPERA_RANGE_MM, KHEPERA_VALUES
from cambrain.plugins.khepera.physics import (
    DRIVE_MAX_FORCE,
    ROBOT_MASS,
    TURN_MAX_TORQUE,
    WALL_FRICTION,
)
from cambrain.plugins.khepera.robot import (
    RAY_SPREAD_DEG,
    ROBOT_RADIUS,
    SENSOR_POSES_DEG,
    WHEEL_BASE,
)
from cambrain.plugins.khepera.sensing import LIGHT_DROP, LIGHT_FLOOR, LIGHT_START
from cambrain.plugins.khepera.world import WorldArrays

KNOTS, VALUES = KHEPERA_KNOTS_MM.tolist(), KHEPERA_VALUES.tolist()


def ir_response(d: float) -> float:
    """The Khepera table, linearly interpolated (as ``np.interp``), 0 beyond range."""
    if d >= KNOTS[-1]:
        return 0.0
    j = bisect.bisect_right(KNOTS, d) - 1
    x0, x1, y0, y1 = KNOTS[j], KNOTS[j + 1], VALUES[j], VALUES[j + 1]
    return y0 + (y1 - y0) * (d - x0) / (x1 - x0)


class PlainPymunkRobot:
    """One Khepera in a pymunk space, stepped and sensed in plain Python."""

    def __init__(self, arena: Arena, start: tuple[float, float, float], dt: float = 0.1,
                 substeps: int = 8, noise: float = 0.1, seed: int = 0) -> None:
        world = WorldArrays.from_arena(arena)
        self.dt, self.substeps, self.noise = dt, substeps, noise
        self.rng = np.random.default_rng(seed)
        space = self.space = pymunk.Space()
        space.iterations = 10
        static = space.static_body
        shapes: list[pymunk.Shape] = [pymunk.Segment(static, (x1, y1), (x2, y2), 0.0)
                                      for x1, y1, x2, y2 in world.walls]
        for x0, y0, x1, y1 in world.boxes:
            shapes.append(pymunk.Poly(static, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]))
        for x, y, r in world.circles:
            shapes.append(pymunk.Circle(static, r, (x, y)))
        for s in shapes:
            s.friction = WALL_FRICTION
        space.add(*shapes)
        self.control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.body = pymunk.Body(ROBOT_MASS, pymunk.moment_for_circle(ROBOT_MASS, 0.0,
                                                                      ROBOT_RADIUS))
        x, y, heading = start
        self.control.position = self.body.position = (x, y)
        self.body.angle = heading
        circle = pymunk.Circle(self.body, ROBOT_RADIUS)
        circle.filter = pymunk.ShapeFilter(categories=0b10)
        pivot = pymunk.PivotJoint(self.control, self.body, (0, 0), (0, 0))
        pivot.max_bias, pivot.max_force = 0.0, DRIVE_MAX_FORCE
        gear = pymunk.GearJoint(self.control, self.body, 0.0, 1.0)
        gear.max_bias, gear.max_force = 0.0, TURN_MAX_TORQUE
        space.add(self.control, self.body, circle, pivot, gear)
        self.filter = pymunk.ShapeFilter(mask=pymunk.ShapeFilter.ALL_MASKS() ^ 0b10)
        self.rays = [(px, py, math.radians(axis + spread))
                     for px, py, axis in SENSOR_POSES_DEG.tolist()
                     for spread in RAY_SPREAD_DEG.tolist()]
        self.sensors = [(px, py, math.radians(axis)) for px, py, axis in SENSOR_POSES_DEG.tolist()]
        self.lamps = world.lamps.tolist()

    def step(self, left: float, right: float) -> tuple[list[int], list[int]]:
        """Drive for dt, then sense: (ir [8], light [8]) integer readings."""
        v, w = 0.5 * (left + right), (right - left) / WHEEL_BASE
        heading = self.body.angle + 0.5 * w * self.dt
        self.control.velocity = (v * math.cos(heading), v * math.sin(heading))
        self.control.angular_velocity = w
        for _ in range(self.substeps):
            self.space.step(self.dt / self.substeps)
        x, y = self.body.position
        h = self.body.angle
        c, s = math.cos(h), math.sin(h)
        u = self.rng.random(26).tolist()
        ir = []
        for sensor in range(8):
            best = math.inf
            for px, py, angle in self.rays[3 * sensor:3 * sensor + 3]:
                ox, oy = x + c * px - s * py, y + s * px + c * py
                end = (ox + KHEPERA_RANGE_MM * math.cos(h + angle),
                       oy + KHEPERA_RANGE_MM * math.sin(h + angle))
                hit = self.space.segment_query_first((ox, oy), end, 0.0, self.filter)
                if hit is not None:
                    best = min(best, hit.alpha * KHEPERA_RANGE_MM)
            raw = ir_response(best)
            mult = 1.0 + self.noise * (2.0 * u[sensor] - 1.0)
            ir.append(round(min(raw * mult, 1023.0)) if raw > 0 else int(7 * u[8 + sensor]))
        light = []
        for k, (px, py, axis) in enumerate(self.sensors):
            total = 0.0
            sx, sy = x + c * px - s * py, y + s * px + c * py
            for lx, ly, reach in self.lamps:
                d = math.hypot(lx - sx, ly - sy) + 1e-12
                a = math.atan2(ly - sy, lx - sx) - (h + axis)
                lobe = max(math.cos(1.5 * math.atan2(math.sin(a), math.cos(a))), 0.0)
                total += lobe * max(reach - d, 0.0) * LIGHT_DROP / reach
            mult = 1.0 + 0.05 * (2.0 * u[16 + k] - 1.0)
            light.append(round(min(max((LIGHT_START - total) * mult, LIGHT_FLOOR),
                                   LIGHT_START)))
        return ir, light
