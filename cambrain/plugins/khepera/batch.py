"""``KheperaBatch``: N independent simulated Kheperas stepped together (stable public API).

Use it for evolution fitness and seed sweeps::

    batch = KheperaBatch(arena, n=100, dt=0.1, noise={"ir": 0.1}, max_speed=80.0, seed=0)
    # substeps=None (default): enough physics substeps that a robot moves <= 1 mm each
    obs = batch.reset(starts)          # starts [N, 3]: x, y (mm), heading (rad)
    obs = batch.step(commands)         # commands [N, 2]: left, right wheel speeds (mm/s)
    obs = batch.reset(starts, seeds, mask=done)  # only the robots where done [N] is True

Every observation is a :class:`BatchObservation` of fresh numpy arrays:
``ir`` [N, 8] int 0..1023, ``light`` [N, 8] int 50..500, ``pose`` [N, 3] (x, y, heading
wrapped to [-pi, pi)), ``collided`` [N] bool (touched a wall or obstacle during the step),
``distance_to_light`` [N] (mm from the centre to the nearest lamp; 1e9 if none),
``wheel_speeds`` [N, 2] (mm/s actually driven, after the clamp and wheel noise), ``time`` (s).

Robots never collide with each other. Robot i's noise comes from its own Generator
(``seeds[i]``, default ``SeedSequence(seed).spawn(n)``), so its trajectory depends only on
its start, its commands and its seed: robot i of a batch equals a single robot with the
same start, commands and seed. Commands are clamped to +-max_speed (not rejected).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import attrs
import numpy as np

from cambrain.core.arena import Arena

from . import params
from .kinematic import KinematicWorld
from .noise import NoiseStream
from .robot import MAX_SPEED, ROBOT_RADIUS, WHEEL_BASE
from .sensing import Sensing
from .spaces import chipmunk_world
from .world import WorldArrays

NO_LAMP_DISTANCE = 1e9
# A robot entering a wall penetrates it by about 0.6-0.85 x its travel in one physics
# substep before the contact pushes back (measured); 1 mm keeps overlaps under 1 mm.
MAX_SUBSTEP_TRAVEL = 1.0
#: the physics engines by name (``params.PHYSICS``)
ENGINES = {"chipmunk": chipmunk_world, "kinematic": KinematicWorld}


@attrs.frozen(eq=False)
class BatchObservation:
    """What N robots sense after a reset or a step (see the module docstring)."""

    ir: np.ndarray
    light: np.ndarray
    pose: np.ndarray
    collided: np.ndarray
    distance_to_light: np.ndarray
    wheel_speeds: np.ndarray
    time: float = 0.0


class KheperaBatch:
    """N Kheperas in one arena, moved by one physics engine (``physics``: a pymunk space,
    or the compiled kinematic engine), sensed with vectorised ray casts."""

    def __init__(self, arena: Arena, n: int, dt: float = 0.1,
                 noise: params.Noise | Mapping[str, Any] | None = None,
                 max_speed: float = MAX_SPEED, wheel_base: float = WHEEL_BASE,
                 ir_model: str = "khepera", substeps: int | None = None, seed: int = 0,
                 physics: str = "chipmunk") -> None:
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise ValueError(f"n must be a positive integer, got {n!r}")
        self.arena = arena
        self.n = int(n)
        self.dt = params.positive("dt", dt)
        self.noise = params.Noise.from_value(noise)
        # bounds and choices: KheperaParams' (the [backend] table's schema)
        self.max_speed = float(params.option("max_speed", max_speed))
        self.wheel_base = float(params.option("wheel_base", wheel_base))
        self.ir_model = params.option("ir_model", ir_model)
        self.physics_name = params.option("physics", physics)
        if substeps is None:  # keep each physics substep's travel under MAX_SUBSTEP_TRAVEL
            travel = self.max_speed * (1.0 + self.noise.wheels) * self.dt
            substeps = min(max(1, math.ceil(travel / MAX_SUBSTEP_TRAVEL)), params.MAX_SUBSTEPS)
        self.substeps = params.option("substeps", substeps)
        params.check_travel(self.max_speed * (1.0 + self.noise.wheels), self.dt, self.substeps)
        self.seed = seed
        self.world = WorldArrays.from_arena(arena)
        self.sensing = Sensing(self.world, self.ir_model)
        engine = ENGINES[self.physics_name]
        self.physics = engine(self.world, self.n, self.dt, self.wheel_base, self.substeps)
        self._noise: NoiseStream | None = None
        self.time = 0.0

    def reset(self, starts: np.ndarray,
              seeds: Sequence[int | np.random.SeedSequence] | None = None,
              mask: np.ndarray | None = None) -> BatchObservation:
        """Put robot i at ``starts[i]`` (x, y, heading rad), at rest; seed its noise.

        With ``mask`` ([N] bool, after a first reset), only the robots where it is True
        are reset (``starts`` and ``seeds`` still have N rows; the others' are ignored) and
        the observation has their rows only; the other robots go on untouched, and each
        reset robot then runs as a fresh single robot with its start and seed would."""
        starts = np.asarray(starts, float)
        if starts.shape != (self.n, 3) or not np.all(np.isfinite(starts)):
            raise ValueError(f"starts must be a finite array of shape ({self.n}, 3)")
        which = np.ones(self.n, bool) if mask is None else _mask(mask, self.n)
        clear = self.world.clearance(starts[:, :2]) - ROBOT_RADIUS
        if np.any(clear[which] < 0.0):
            i = int(np.argmin(np.where(which, clear, np.inf)))
            raise ValueError(f"start pose {starts[i].tolist()} overlaps a wall or obstacle "
                             f"by {-clear[i]:.1f} mm")
        if seeds is None:
            seeds = np.random.SeedSequence(self.seed).spawn(self.n)
        elif len(seeds) != self.n:
            raise ValueError(f"need {self.n} seeds, got {len(seeds)}")
        if which.all():
            self._noise = NoiseStream(self.noise, seeds)
            self.time = 0.0
            poses = self.physics.reset(starts)
            zeros = np.zeros((self.n, 2))
            return BatchObservation(*self._observe(poses, np.zeros(self.n, bool), zeros))
        if self._noise is None:
            raise RuntimeError("reset all robots (no mask) before resetting some of them")
        idx = np.flatnonzero(which)
        poses = self.physics.reset_some(idx, starts)[idx]
        noise = self._noise.restart(idx.tolist(), [seeds[i] for i in idx])
        zeros = np.zeros((len(idx), 2))
        return BatchObservation(*self._observe(poses, np.zeros(len(idx), bool), zeros,
                                               noise))

    def step(self, commands: np.ndarray) -> BatchObservation:
        """Drive every robot for ``dt`` with ``commands`` [N, 2] (mm/s); clamped, noised."""
        return BatchObservation(*self.step_arrays(commands))

    def step_arrays(self, commands: np.ndarray) -> tuple[Any, ...]:
        """:meth:`step`, returning the observation's fields as a plain tuple (for
        :class:`KheperaBackend`, which builds its own Percept from them)."""
        if self._noise is None:
            raise RuntimeError("call reset() before step()")
        commands = np.asarray(commands, float).reshape(self.n, 2)
        if not np.isfinite(commands).all():
            raise ValueError("commands must be finite")
        noise = self._noise.next()
        # == np.clip for finite commands, at half its cost on small arrays
        limit = self.max_speed
        wheels = np.minimum(np.maximum(commands, -limit), limit) * noise.wheel_mult
        poses, collided = self.physics.step(wheels)
        self.time += self.dt
        return self._observe(poses, collided, wheels, noise)

    def _observe(self, poses: np.ndarray, collided: np.ndarray, wheels: np.ndarray,
                 noise: Any = None) -> tuple[Any, ...]:
        if noise is None:
            noise = self._noise.next()
        ir, light, lamp_distance = self.sensing.read(poses, noise)
        pose = poses.copy()
        pose[:, 2] = (pose[:, 2] + np.pi) % (2.0 * np.pi) - np.pi
        d = np.minimum(lamp_distance, NO_LAMP_DISTANCE)
        return ir, light, pose, collided, d, wheels, self.time


def _mask(mask: Any, n: int) -> np.ndarray:
    which = np.asarray(mask)
    if which.shape != (n,) or which.dtype != bool:
        raise ValueError(f"mask must be a bool array of shape ({n},), got "
                         f"{which.dtype} {which.shape}")
    return which
