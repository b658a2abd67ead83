"""``KheperaBackend``: the core ``Backend`` for one simulated Khepera.

A thin layer over a ``KheperaBatch`` of one robot (so there is a single physics and sensing
code path), adding what only the run loop needs: the battery, regions and the ``Percept``.

``info`` keys: ``collided`` (1/0, touched a wall or obstacle this step),
``distance_to_light`` (mm to the nearest lamp, 1e9 if none), ``in_<region>`` (1/0 for every
arena region, robot centre inside), ``recharged`` (battery added this step),
``speed_left``/``speed_right`` (mm/s actually driven, after the clamp and wheel noise).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from cambrain.core.arena import Arena, RobotSpec
from cambrain.core.battery import Battery, stopped
from cambrain.core.errors import ParameterError
from cambrain.core.spec import BackendSpec
from cambrain.core.types import MotorCommand, Percept, Pose

from . import params
from .batch import NO_LAMP_DISTANCE, KheperaBatch
from .robot import MAX_SPEED, ROBOT_RADIUS, WHEEL_BASE, sensor_layout
from .sensing import RAYS_PER_SENSOR
from .spec import khepera_spec
from .world import describe


class KheperaBackend:
    """One Khepera in an arena; also the factory registered as backend kind ``khepera``."""

    def __init__(self, arena: Arena, robot: RobotSpec, dt: float = 0.1,
                 noise: params.Noise | Mapping[str, Any] | None = None,
                 max_speed: float = MAX_SPEED, wheel_base: float = WHEEL_BASE,
                 ir_model: str = "khepera", substeps: int | None = None,
                 physics: str = "chipmunk") -> None:
        self.arena, self.robot = arena, robot
        self.batch = KheperaBatch(arena, 1, dt=dt, noise=noise, max_speed=max_speed,
                                  wheel_base=wheel_base, ir_model=ir_model, substeps=substeps,
                                  physics=physics)
        self.max_speed = self.batch.max_speed
        self.start = np.array([[robot.x, robot.y, robot.heading]], float)
        clear = self.batch.world.clearance(self.start[:, :2])[0] - ROBOT_RADIUS
        if clear < 0.0:
            # "robot.start.at ...": the core reports it under that key, not under 'backend'
            raise ParameterError(f"[{robot.x:g}, {robot.y:g}]: the robot (radius "
                                 f"{ROBOT_RADIUS:g} mm) overlaps a wall or obstacle by "
                                 f"{-clear:.1f} mm", key="robot.start.at")
        self.battery = Battery(robot.battery)
        self._regions = list(arena.regions.items())
        self._region_keys = [f"in_{name}" for name, _ in self._regions]
        self._recharge = arena.regions.get(robot.battery.region)
        self._battery_max = robot.battery.max
        self._pose = np.zeros((1, 3))  # the sensing's input, refilled every step
        self._spec = khepera_spec(arena.regions, self.max_speed, self.batch.sensing.ir_range,
                                  recharge_region=robot.battery.region)

    def spec(self) -> BackendSpec:
        """Readings ``ir`` and ``light`` (8 each), wheel speeds within +-max_speed, the facts
        of the module docstring and the keys of :meth:`geometry`."""
        return self._spec

    def reset(self, seed: int) -> Percept:
        self.battery.reset()
        obs = self.batch.reset(self.start, seeds=[seed])
        return self._percept(obs.ir, obs.light, obs.pose, obs.collided, obs.distance_to_light,
                             obs.wheel_speeds, obs.time, recharged=0.0)

    def step(self, command: MotorCommand) -> Percept:
        """One control step: :meth:`KheperaBatch.step` of robot 0, done in floats.

        The batch's array glue (clamp, noise factors, heading wrap: about ten numpy calls
        on arrays of one row) costs more than the physics for a single robot, so this
        repeats it with Python floats, the same IEEE operations on the same physics,
        noise stream and sensing (``test_backend_percepts_equal_the_batch_robot``).
        """
        left, right = command.left, command.right
        batch = self.batch
        stream = batch._noise
        if stream is None:
            raise RuntimeError("call reset() before step()")
        if not (math.isfinite(left) and math.isfinite(right)):
            raise ValueError("commands must be finite")
        noise = stream.next()
        limit = batch.max_speed
        wheels, k = noise.block.wheel_mult, noise.k
        gain_left, gain_right = wheels.item(k, 0, 0), wheels.item(k, 0, 1)
        wheel_left = min(max(left, -limit), limit) * gain_left  # == the batch's np.minimum
        wheel_right = min(max(right, -limit), limit) * gain_right
        x, y, heading, collided = batch.physics.step_one(wheel_left, wheel_right)
        batch.time += batch.dt
        pose = self._pose
        pose[0, 0], pose[0, 1], pose[0, 2] = x, y, heading
        ir, light, lamp_distance = batch.sensing.read(pose, noise)
        recharge = self._recharge
        inside = recharge is not None and recharge.contains(x, y)
        recharged = self.battery.step(stopped(left, right), inside)
        return self._make_percept(
            ir[0], light[0], x, y, (heading + math.pi) % (2.0 * math.pi) - math.pi,
            collided, min(lamp_distance.item(0), NO_LAMP_DISTANCE), wheel_left,
            wheel_right, batch.time, recharged, inside)

    @property
    def alive(self) -> bool:
        return self.battery.alive

    def _percept(self, ir: np.ndarray, light: np.ndarray, pose: np.ndarray,
                 collided: np.ndarray, distance_to_light: np.ndarray,
                 wheel_speeds: np.ndarray, time: float, recharged: float) -> Percept:
        """The Percept of robot 0 from the batch's observation fields."""
        x, y, heading = pose[0].tolist()
        left, right = wheel_speeds[0].tolist()
        return self._make_percept(ir[0], light[0], x, y, heading, bool(collided[0]),
                                  distance_to_light[0].item(), left, right, time, recharged)

    def _make_percept(self, ir: np.ndarray, light: np.ndarray, x: float, y: float,
                      heading: float, collided: bool, distance_to_light: float,
                      left: float, right: float, time: float, recharged: float,
                      in_recharge: bool | None = None) -> Percept:
        """``in_recharge``: whether the robot is in the recharge region, when the caller
        knows it already."""
        info = {
            "collided": 1.0 if collided else 0.0,
            "distance_to_light": distance_to_light,
            "recharged": float(recharged),
            "speed_left": left,
            "speed_right": right,
        }
        recharge = self._recharge if in_recharge is not None else None
        for key, (_, shape) in zip(self._region_keys, self._regions, strict=True):
            inside = in_recharge if shape is recharge else shape.contains(x, y)
            info[key] = 1.0 if inside else 0.0
        ir.setflags(write=False)  # fresh arrays: no read-only view needed
        light.setflags(write=False)
        return Percept.trusted({"ir": ir, "light": light}, self.battery.level,
                               self._battery_max, info, Pose(x, y, heading), time)

    def geometry(self) -> dict[str, Any]:
        """Static arena description plus the robot's body and sensor layout."""
        geo = describe(self.arena, self.batch.world)
        pos, axis = sensor_layout()
        geo.update({
            "robot_radius": ROBOT_RADIUS,
            "wheel_base": self.batch.wheel_base,
            "ir_sensors": [[px, py, float(np.degrees(a))] for (px, py), a
                           in zip(pos.tolist(), axis, strict=True)],
            "ir_rays_per_sensor": RAYS_PER_SENSOR,
            "ir_range": self.batch.sensing.ir_range,
            "ir_model": self.batch.ir_model,
            "physics": self.batch.physics_name,
        })
        return geo
