"""Hand-written policies, in the form a learned one takes: observation dict -> (left, right).

``follow_light`` is written for the Khepera's ring (readings ``ir`` and ``light``, sensors 0-2
on the left front, 3-5 on the right front, the rest behind: the order
``cambrain/plugins/khepera/robot.py`` declares), as a policy trained on that robot would
be; it uses no range limit, only comparisons between the sensors, so it needs no number of
the robot's. Actions are fractions of the backend's max_speed (``action_units =
"fraction"``).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

LEFT, RIGHT, BACK = slice(0, 3), slice(3, 6), slice(6, None)
CRUISE = 0.6  # forward speed, fraction of max_speed
TURN = 0.4  # turning speed at full contrast, fraction of max_speed


def follow_light(observation: Mapping[str, np.ndarray]) -> tuple[float, float]:
    """Turn towards the brighter side (a light reading is lower where it is brighter) and
    drive on; spin round when the light is behind. Equal readings drive straight."""
    light = np.asarray(observation["light"], dtype=np.float64)
    brightness = light.max() - light
    contrast = float(brightness.max())
    if contrast <= 0.0:
        return CRUISE, CRUISE
    b = brightness / contrast  # 1 at the brightest sensor
    left, right, back = b[LEFT].mean(), b[RIGHT].mean(), b[BACK].max()
    if back >= 1.0 and max(left, right) < 0.5:
        return -TURN, TURN
    turn = TURN * float(np.clip(left - right, -1.0, 1.0))
    return CRUISE - turn, CRUISE + turn
