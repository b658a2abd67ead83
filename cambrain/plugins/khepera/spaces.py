"""A large batch on chipmunk as several pymunk spaces of consecutive robots, when its
robots start on top of each other.

Robots never collide with each other, so the space a robot is in changes none of its
numbers (robot i of a batch equals a single robot: ``tests/test_batched_khepera.py``).
But chipmunk's broad phase still pairs every two robots whose boxes overlap and rejects
the pair by its filter one pair at a time, every substep: an evolution's generation
starts all its chromosomes from the same few poses, so 40 chromosomes stack 40 robots on
each start, 780 pairs a start in one space; in two spaces of 120, 190 pairs a start
each. A space costs its own copy of the room's static shapes and tree and a
``cpSpaceStep`` per substep: a space per 6 robots (no stacks at all) was measured slower
than one of 240, 7.5 against 6.2 us per robot-step, and 1000 robots spread over a large
room (few pairs to reject, many static shapes) ran 0.9x as fast in spaces of 125. So the
first reset decides: a batch of more than :data:`ROBOTS_PER_SPACE` robots is split only
if at least :data:`SPLIT_WHEN_STACKED` of its robots start near another one; that made a
generation of 240 robots 1.11x and 1000 robots crowded in simple.toml's room 1.32x
faster here (docs/performance.md).
"""

from __future__ import annotations

import itertools

import numpy as np

from .physics import DriveWorld
from .robot import ROBOT_RADIUS
from .world import WorldArrays

#: at most this many robots per pymunk space, the spaces of a batch as even as they can be
ROBOTS_PER_SPACE = 128
#: split a batch when at least this share of its robots start near another robot
SPLIT_WHEN_STACKED = 0.25


def stacked(starts: np.ndarray, reach: float = 2.0 * ROBOT_RADIUS) -> float:
    """The share of robots whose start shares a square of side ``reach`` with another's
    (a cheap stand-in for "whose boxes overlap another's")."""
    cells = np.floor(starts[:, :2] / reach).astype(np.int64)
    _, index, counts = np.unique(cells, axis=0, return_inverse=True, return_counts=True)
    return float(np.mean(counts[index.ravel()] > 1))


class SpacesWorld:
    """:class:`DriveWorld`'s stepping API over consecutive groups of robots, each group a
    ``DriveWorld`` of its own; the groups are made at the first reset, from its starts."""

    def __init__(self, world: WorldArrays, n: int, dt: float, wheel_base: float,
                 substeps: int, per_space: int = ROBOTS_PER_SPACE) -> None:
        self.world, self.n, self.per_space = world, n, per_space
        self._drive = (dt, wheel_base, substeps)
        self.parts: list[tuple[int, int, DriveWorld]] = []
        self.poses = np.zeros((n, 3))

    def _layout(self, starts: np.ndarray) -> None:
        split = self.n > self.per_space and stacked(starts) >= SPLIT_WHEN_STACKED
        k = -(-self.n // self.per_space) if split else 1  # spaces, as even as they can be
        bounds = [self.n * i // k for i in range(k + 1)]
        self.parts = [(a, b, DriveWorld(self.world, b - a, *self._drive))
                      for a, b in itertools.pairwise(bounds)]

    def reset(self, starts: np.ndarray) -> np.ndarray:
        """Place the robots at ``starts`` [N, 3] at rest; returns the poses."""
        if not self.parts:
            self._layout(starts)
        self.poses = np.concatenate([w.reset(starts[a:b]) for a, b, w in self.parts])
        return self.poses

    def reset_some(self, robots: np.ndarray, starts: np.ndarray) -> np.ndarray:
        """:meth:`DriveWorld.reset_some`: ``robots`` (indices) back at ``starts[i]``."""
        if not self.parts:
            raise RuntimeError("reset all robots before resetting some of them")
        for a, b, w in self.parts:
            mine = robots[(robots >= a) & (robots < b)] - a
            if len(mine):
                w.reset_some(mine, starts[a:b])
        self.poses = np.concatenate([w.poses for _, _, w in self.parts])
        return self.poses

    def step(self, wheels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`DriveWorld.step`: (poses [N, 3] with raw heading, collided [N] bool)."""
        if not self.parts:
            raise RuntimeError("reset the robots before stepping them")
        stepped = [w.step(wheels[a:b]) for a, b, w in self.parts]
        self.poses = np.concatenate([p for p, _ in stepped])
        return self.poses, np.concatenate([c for _, c in stepped])


def chipmunk_world(world: WorldArrays, n: int, dt: float, wheel_base: float,
                   substeps: int) -> DriveWorld | SpacesWorld:
    """One space for up to :data:`ROBOTS_PER_SPACE` robots (a single robot keeps its
    float path); beyond, the first reset's starts decide."""
    if n <= ROBOTS_PER_SPACE:
        return DriveWorld(world, n, dt, wheel_base, substeps)
    return SpacesWorld(world, n, dt, wheel_base, substeps, ROBOTS_PER_SPACE)
