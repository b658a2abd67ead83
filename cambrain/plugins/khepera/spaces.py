"""A large batch on chipmunk as several pymunk spaces of consecutive robots.

Robots never collide with each other, so the space a robot is in changes none of its
numbers (robot i of a batch equals a single robot: ``tests/test_batched_khepera.py``).
But chipmunk's broad phase still pairs every two robots whose boxes overlap and rejects
the pair by its filter one pair at a time, every substep: an evolution's generation
starts all its chromosomes from the same few poses, so 40 chromosomes stack 40 robots on
each start, 780 pairs a start in one space; in two spaces of 120, 190 pairs a start
each. A space costs its own static shapes and tree and a ``cpSpaceStep`` per substep; a
space per 6 robots (no stacks at all) was measured slower than one of 240, 7.5 against
6.2 us per robot-step. Spaces of at most :data:`ROBOTS_PER_SPACE` robots leave a batch of
up to 128 as it was (100 robots in two spaces were 7 % slower), and made a generation
1.4x and a sparse batch of 1000 robots 1.2x faster here (docs/performance.md).
"""

from __future__ import annotations

import itertools

import numpy as np

from .physics import DriveWorld
from .world import WorldArrays

#: at most this many robots per pymunk space, the spaces of a batch as even as they can be
ROBOTS_PER_SPACE = 128


class SpacesWorld:
    """:class:`DriveWorld`'s stepping API over consecutive groups of robots, each group a
    ``DriveWorld`` of its own."""

    def __init__(self, world: WorldArrays, n: int, dt: float, wheel_base: float,
                 substeps: int, per_space: int = ROBOTS_PER_SPACE) -> None:
        self.world, self.n = world, n
        k = -(-n // per_space)  # spaces, as even as they can be
        bounds = [n * i // k for i in range(k + 1)]
        self.parts = [(a, b, DriveWorld(world, b - a, dt, wheel_base, substeps))
                      for a, b in itertools.pairwise(bounds)]
        self.poses = np.zeros((n, 3))

    def reset(self, starts: np.ndarray) -> np.ndarray:
        """Place the robots at ``starts`` [N, 3] at rest; returns the poses."""
        self.poses = np.concatenate([w.reset(starts[a:b]) for a, b, w in self.parts])
        return self.poses

    def reset_some(self, robots: np.ndarray, starts: np.ndarray) -> np.ndarray:
        """:meth:`DriveWorld.reset_some`: ``robots`` (indices) back at ``starts[i]``."""
        for a, b, w in self.parts:
            mine = robots[(robots >= a) & (robots < b)] - a
            if len(mine):
                w.reset_some(mine, starts[a:b])
        self.poses = np.concatenate([w.poses for _, _, w in self.parts])
        return self.poses

    def step(self, wheels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`DriveWorld.step`: (poses [N, 3] with raw heading, collided [N] bool)."""
        stepped = [w.step(wheels[a:b]) for a, b, w in self.parts]
        self.poses = np.concatenate([p for p, _ in stepped])
        return self.poses, np.concatenate([c for _, c in stepped])


def chipmunk_world(world: WorldArrays, n: int, dt: float, wheel_base: float,
                   substeps: int) -> DriveWorld | SpacesWorld:
    """One space for up to :data:`ROBOTS_PER_SPACE` robots (a single robot keeps its
    float path), several beyond."""
    if n <= ROBOTS_PER_SPACE:
        return DriveWorld(world, n, dt, wheel_base, substeps)
    return SpacesWorld(world, n, dt, wheel_base, substeps, ROBOTS_PER_SPACE)
