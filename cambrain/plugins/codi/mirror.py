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

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .controller import Controller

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


class Mirror:
    """The reflection for a batch of robots, as a module run with ``mirror = true`` sees it:
    evolution trains a module mirrored so that it is selected for the reflex it will be."""

    def __init__(self, poses: np.ndarray) -> None:
        self.poses = np.asarray(poses, dtype=float)
        self.perm = mirror_permutation(self.poses)
        y = self.poses[:, 1]
        self._right, self._left = y < 0, y > 0
        # flipped_one's sums in floats: numpy adds fewer than 8 values one after another
        right, left = np.flatnonzero(self._right).tolist(), np.flatnonzero(self._left).tolist()
        self._sides = (right, left) if max(len(right), len(left)) < 8 else None
        #: the sides as index arrays, for a compiled step that sums them as flipped_one
        #: does (None: more than 7 a side, where numpy's pairwise order must sum them)
        self.side_indices = None if self._sides is None else \
            (np.array(right, np.int64), np.array(left, np.int64))

    def flipped(self, stimulus: np.ndarray) -> np.ndarray:
        """[N] whether each robot's right side is the more stimulated
        (:func:`right_side_stronger`, row by row)."""
        s = np.asarray(stimulus, dtype=float).reshape(-1, len(self.poses))
        return s[:, self._right].sum(axis=1) > s[:, self._left].sum(axis=1)

    def flipped_one(self, stimulus: np.ndarray) -> bool:
        """:meth:`flipped` of one robot's stimulus ``[n]``, summed in floats in numpy's
        order (a module in a run asks every step it acts; six array calls cost 8 us)."""
        if self._sides is None:
            return bool(self.flipped(stimulus)[0])
        s = stimulus.tolist()
        right = left = 0.0
        for i in self._sides[0]:
            right += s[i]
        for i in self._sides[1]:
            left += s[i]
        return right > left

    def readings(self, values: np.ndarray, flipped: np.ndarray) -> np.ndarray:
        """[N, n] readings, reflected in the rows that are ``flipped``."""
        return np.where(flipped[:, None], values[:, self.perm], values)

    @staticmethod
    def wheels(speeds: np.ndarray, flipped: np.ndarray) -> np.ndarray:
        """[N, 2] wheel speeds, swapped back in the rows that are ``flipped``."""
        return np.where(flipped[:, None], speeds[:, ::-1], speeds)

    def act(self, controller: Controller, values: np.ndarray) -> np.ndarray:
        """[N, 2] wheel speeds of ``controller`` (N modules) run mirrored on raw readings
        ``values`` [N, n]."""
        flipped = self.flipped(controller.reading.stimulus(values))
        return self.wheels(controller.act(self.readings(values, flipped)), flipped)
