"""Bilateral symmetry for a module: the same reflex on both sides of the robot.

A robot's sensor ring is symmetric about its forward axis, but an evolved module need not
be: every avoider evolved here turns right whatever side an obstacle is on, so with a wall
on its right it turns into it (docs/codi.md). Run mirrored, the module sees the world as
it is while its left side is the more stimulated one, and reflected left-right (each
sensor's reading swapped with its mirror image's, and the two wheels swapped back) while
its right side is: a module that turns away from obstacles on its left then turns away
from those on its right as well.
"""

from __future__ import annotations

import numpy as np

#: how close (mm, degrees) a sensor's reflected pose must be to another sensor's
_POSE_TOLERANCE = 1e-6


def mirror_permutation(poses: np.ndarray) -> np.ndarray:
    """``perm`` with ``readings[perm]`` the readings of the robot reflected about its forward
    axis: sensor i at (x, y, axis) takes the reading of the sensor at (x, -y, -axis).
    ValueError if the ring has no such partner for some sensor."""
    poses = np.asarray(poses, dtype=float)
    reflected = poses * [1.0, -1.0, -1.0]
    axis = lambda a: (a + 180) % 360 - 180  # noqa: E731 - degrees to (-180, 180]
    perm = np.empty(len(poses), dtype=int)
    for i, (x, y, a) in enumerate(reflected):
        close = ((np.abs(poses[:, 0] - x) <= _POSE_TOLERANCE)
                 & (np.abs(poses[:, 1] - y) <= _POSE_TOLERANCE)
                 & (np.abs(axis(poses[:, 2] - a)) <= _POSE_TOLERANCE))
        if not close.any():
            raise ValueError(f"mirror needs a sensor ring symmetric about the forward axis: "
                             f"sensor {i} at x {poses[i, 0]:g}, y {poses[i, 1]:g} mm, axis "
                             f"{poses[i, 2]:g} deg has no partner at y {y:g}, axis {a:g}")
        perm[i] = int(np.flatnonzero(close)[0])
    return perm


def right_side_stronger(stimulus: np.ndarray, poses: np.ndarray) -> bool:
    """Whether the sensors on the right (y < 0) are more stimulated than those on the left;
    a tie (an obstacle dead ahead) counts as the left, so the module acts as evolved."""
    y = np.asarray(poses, dtype=float)[:, 1]
    s = np.asarray(stimulus, dtype=float)
    return bool(s[y < 0].sum() > s[y > 0].sum())
