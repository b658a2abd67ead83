"""The Khepera I body and sensor layout (DESIGN section 5), in the robot frame.

Frame: x forward, y left, mm; angles in radians, CCW. Kept as plain numpy constants so
that the sensing code can precompute its per-ray arrays once.
"""

from __future__ import annotations

import numpy as np

ROBOT_RADIUS = 27.5  # mm: Khepera I is 55 mm across
WHEEL_BASE = 53.0  # mm: Khepera I (Khepera Simulator 2.0 uses 50)
MAX_SPEED = 80.0  # mm/s: +-10 Khepera units of 8 mm/s
N_SENSORS = 8

# Khepera Simulator 2.0 sensor poses: (x fwd, y left, mm, heading deg).
SENSOR_POSES_DEG = np.array([
    (9.5, 23.0, 90.0),
    (18.0, 17.5, 45.0),
    (24.5, 5.5, 0.0),
    (24.5, -5.5, 0.0),
    (18.0, -17.5, -45.0),
    (9.5, -23.0, -90.0),
    (-23.0, -9.5, 180.0),
    (-23.0, 9.5, 180.0),
])

# Each IR sensor casts 3 rays spread around its axis (Khepera Simulator 2.0 samples a cone).
RAY_SPREAD_DEG = np.array([-15.0, 0.0, 15.0])
RAYS_PER_SENSOR = len(RAY_SPREAD_DEG)


def sensor_layout() -> tuple[np.ndarray, np.ndarray]:
    """Sensor positions [8, 2] (mm) and axis angles [8] (rad) in the robot frame."""
    return SENSOR_POSES_DEG[:, :2].copy(), np.radians(SENSOR_POSES_DEG[:, 2])


def ray_layout() -> tuple[np.ndarray, np.ndarray]:
    """Ray origins [24, 2] and directions [24] (rad), robot frame; ray s*3+j is sensor s."""
    pos, axis = sensor_layout()
    origins = np.repeat(pos, RAYS_PER_SENSOR, axis=0)
    angles = (axis[:, None] + np.radians(RAY_SPREAD_DEG)[None, :]).reshape(-1)
    return origins, angles
