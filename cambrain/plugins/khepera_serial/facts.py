"""Where a real robot's facts come from: it reports readings, not its battery or its place.

A Khepera answers with proximity and light readings and wheel positions; the facts the
simulator reports from ground truth are estimated here from *declared sources*:

- battery (``battery``): ``"steps"`` runs the scenario's battery model on the step count
  (cost per step, refilled while stopped inside the recharge region as estimated below),
  the simulator's own model (``cambrain.core.battery``); ``"constant"`` keeps the initial
  level (nothing drains).
- pose (``pose``): ``"odometry"`` integrates the wheel encoders (``H``) from the scenario's
  start pose; it drifts whenever a wheel slips, notably against a wall. ``"tracker"`` asks
  the emulator's ground-truth pose (``Y``, simulator only), the place of an overhead
  tracker in a lab.
- regions (``regions``): ``"pose"`` gives ``in_<region>`` for every arena region and
  ``distance_to_light`` (nearest lamp) from that pose; ``"light"`` estimates
  ``distance_to_light`` from the brightest ambient reading by inverting the simulator's
  light law (500 at a lamp's reach falling linearly to 50 at the lamp, see
  ``light_distance``) and the recharge region as "within ``light_region_radius`` of it";
  calibrate both for a real lamp.
"""

from __future__ import annotations

import math

import attrs
import numpy as np

from cambrain.core.arena import Arena, Circle

from .protocol import MM_PER_PULSE

#: The Khepera I's sensor ring, (x forward, y left, mm, axis deg), as the simulator's
#: ``cambrain.plugins.khepera`` declares it (a plugin imports no other plugin, so the
#: hardware's numbers are written here too; tests/test_serial_backend.py checks they agree).
SENSOR_POSES_DEG = np.array([
    (9.5, 23.0, 90.0), (18.0, 17.5, 45.0), (24.5, 5.5, 0.0), (24.5, -5.5, 0.0),
    (18.0, -17.5, -45.0), (9.5, -23.0, -90.0), (-23.0, -9.5, 180.0), (-23.0, 9.5, 180.0),
])

NO_LAMP_DISTANCE = 1e9  # mm: distance_to_light when the arena has no lamp (as simulated)
LIGHT_DARK, LIGHT_BRIGHT = 500.0, 50.0  # the simulator's ambient range
SENSOR_RING = 26.0  # mm: the light sensors' distance from the robot's centre (Khepera I)


@attrs.define
class Odometry:
    """Dead reckoning from encoder positions (pulses of 0.08 mm): x, y in mm, heading in
    rad (wrapped to [-pi, pi) like the simulator's), along the mid-step heading."""

    wheel_base: float
    x: float = 0.0
    y: float = 0.0
    heading: float = 0.0
    _last: tuple[int, int] = (0, 0)

    def reset(self, x: float, y: float, heading: float, counts: tuple[int, int]) -> None:
        self.x, self.y, self.heading = x, y, _wrap(heading)
        self._last = counts

    def update(self, counts: tuple[int, int]) -> tuple[float, float, float]:
        dl = (counts[0] - self._last[0]) * MM_PER_PULSE
        dr = (counts[1] - self._last[1]) * MM_PER_PULSE
        self._last = counts
        turn = (dr - dl) / self.wheel_base
        mid = self.heading + 0.5 * turn
        forward = 0.5 * (dl + dr)
        self.x += forward * math.cos(mid)
        self.y += forward * math.sin(mid)
        self.heading = _wrap(self.heading + turn)
        return self.x, self.y, self.heading


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def distance_to_light(arena: Arena, x: float, y: float) -> float:
    """mm from (x, y) to the nearest lamp; 1e9 if the arena has none (as simulated)."""
    if not arena.lamps:
        return NO_LAMP_DISTANCE
    return min(float(np.hypot(lamp.x - x, lamp.y - y)) for lamp in arena.lamps)


def region_facts(arena: Arena, x: float, y: float) -> dict[str, float]:
    """``in_<region>`` (1/0, centre inside) for every region of the arena."""
    return {f"in_{name}": 1.0 if shape.contains(x, y) else 0.0
            for name, shape in arena.regions.items()}


def light_distance(light: np.ndarray, reach: float) -> float:
    """Distance (mm, centre to lamp) implied by the brightest of 8 ambient readings under
    the simulator's law ``reading = 50 + 450 * d / reach`` for the sensor facing the lamp at
    ``d`` mm; ``reach`` plus the sensor ring when nothing is lit."""
    brightest = float(np.min(light))
    if brightest >= LIGHT_DARK:
        return reach + SENSOR_RING
    return reach * (brightest - LIGHT_BRIGHT) / (LIGHT_DARK - LIGHT_BRIGHT) + SENSOR_RING


def default_light_region_radius(arena: Arena, region: str) -> float | None:
    """The radius of the recharge region when it is a circle (around the lamp), else None."""
    shape = arena.regions.get(region)
    return shape.radius if isinstance(shape, Circle) else None
