"""For the Gymnasium tests: gymnasium itself, and a noisy point robot, single and batched.

``NoisyPoint`` (backend kind ``noisy-point``) is a unicycle in a walled room with one
reading, ``sonar`` (distance to the nearest wall, mm, plus Gaussian noise from the robot's
own seeded Generator); ``NoisyPointBatch`` is its batched form as the backend contract
describes it (``reset(starts, seeds, mask=)``, ``step(commands)``, a step with
``readings``/``pose``/``facts``/``time``), so the vector environment's batched path runs on
real code on a branch where the Khepera's batched backend is not registered yet. Both move
and sense through the same two kernels, so robot i of the batch is the single robot with
the same seed.
"""

from __future__ import annotations

import importlib
import math
import os
from collections.abc import Sequence
from types import ModuleType

import attrs
import numpy as np
import pytest

from cambrain.core import (
    Action,
    BackendSpec,
    Fact,
    MotorCommand,
    Percept,
    Pose,
    Reading,
    hookimpl,
)
from cambrain.core.battery import Battery, stopped


def require_installed(what: str, install: str) -> None:
    """Skip on a machine without ``what``; under CI, which installs everything (.ci/run),
    fail instead."""
    reason = f"{what} is not installed (pip install -e {install})"
    if os.environ.get("CI"):
        pytest.fail(reason, pytrace=False)
    pytest.skip(reason, allow_module_level=True)


def require_gymnasium() -> ModuleType:
    """gymnasium (the ``gym`` extra), or a skip, or under CI a failure."""
    try:
        return importlib.import_module("gymnasium")
    except ModuleNotFoundError:
        require_installed("gymnasium", "'.[gym]'")
        raise


REACH = 2000.0
SONAR_NOISE = 5.0  # mm, standard deviation
SPEED = 100.0  # mm/s, the wheels' limit
WHEEL_BASE = 50.0


def _move(pose: np.ndarray, commands: np.ndarray, dt: float, width: float,
          height: float) -> tuple[np.ndarray, np.ndarray]:
    """Poses [M, 3] after ``dt`` with wheel speeds [M, 2]; bumped [M] where a wall stopped it."""
    c = np.clip(commands, -SPEED, SPEED)
    v, w = c.mean(axis=1), (c[:, 1] - c[:, 0]) / WHEEL_BASE
    h = pose[:, 2] + w * dt
    x = pose[:, 0] + v * np.cos(h) * dt
    y = pose[:, 1] + v * np.sin(h) * dt
    inside = (x > 1.0) & (x < width - 1.0) & (y > 1.0) & (y < height - 1.0)
    out = np.column_stack([np.where(inside, x, pose[:, 0]), np.where(inside, y, pose[:, 1]),
                           (h + math.pi) % (2 * math.pi) - math.pi])
    return out, ~inside


def _sense(pose: np.ndarray, rngs: Sequence[np.random.Generator], width: float,
           height: float) -> np.ndarray:
    """Sonar [M, 1]: the nearest wall, mm, with each robot's own noise."""
    x, y = pose[:, 0], pose[:, 1]
    wall = np.minimum.reduce([x, y, width - x, height - y])
    noise = np.array([rng.normal(0.0, SONAR_NOISE) for rng in rngs])
    return np.clip(wall + noise, 0.0, REACH).reshape(-1, 1)


def noisy_point_spec(regions: Sequence[str]) -> BackendSpec:
    return BackendSpec(
        readings=(Reading("sonar", (1,), 0.0, REACH, unit="mm", salient="low"),),
        action=Action(SPEED),
        facts=(Fact("bumped", "flag", "a wall stopped the move", counts="collisions"),
               Fact("recharged", "battery", "added this step", counts="recharges"),
               *(Fact(f"in_{n}", "flag", "inside the region") for n in regions)))


def _regions(arena, pose: np.ndarray) -> dict[str, np.ndarray]:
    return {f"in_{n}": np.array([float(s.contains(px, py)) for px, py in pose[:, :2].tolist()])
            for n, s in arena.regions.items()}


class NoisyPoint:
    """The single backend (kind ``noisy-point``); the core's battery."""

    def __init__(self, arena, robot, dt: float = 0.1) -> None:
        self.arena, self.robot, self.dt = arena, robot, dt
        self._spec = noisy_point_spec(list(arena.regions))
        self.battery = Battery(robot.battery)
        self.region = arena.regions.get(robot.battery.region)
        self.pose = np.zeros((1, 3))
        self.rng = np.random.default_rng(0)
        self.t = 0.0

    def spec(self) -> BackendSpec:
        return self._spec

    def geometry(self) -> dict:
        return {}

    @property
    def alive(self) -> bool:
        return self.battery.alive

    def reset(self, seed: int) -> Percept:
        self.rng = np.random.default_rng(seed)
        self.pose = np.array([[self.robot.x, self.robot.y, self.robot.heading]])
        self.battery.reset()
        self.t = 0.0
        return self._percept(np.zeros(1, bool), 0.0)

    def step(self, command: MotorCommand) -> Percept:
        cmd = np.array([[command.left, command.right]])
        self.pose, bumped = _move(self.pose, cmd, self.dt, self.arena.width, self.arena.height)
        self.t += self.dt
        x, y = self.pose[0, :2].tolist()
        inside = self.region is not None and self.region.contains(x, y)
        recharged = self.battery.step(stopped(command.left, command.right), inside)
        return self._percept(bumped, recharged)

    def _percept(self, bumped: np.ndarray, recharged: float) -> Percept:
        sonar = _sense(self.pose, [self.rng], self.arena.width, self.arena.height)[0]
        info = {"bumped": float(bumped[0]), "recharged": recharged,
                **{k: float(v[0]) for k, v in _regions(self.arena, self.pose).items()}}
        x, y, h = self.pose[0].tolist()
        return Percept({"sonar": sonar}, battery=self.battery.level,
                       battery_max=self.robot.battery.max, info=info, pose=Pose(x, y, h),
                       time=self.t)


@attrs.frozen(eq=False)
class BatchStep:
    readings: dict
    pose: np.ndarray
    facts: dict
    time: float


class NoisyPointBatch:
    """The batched form: no battery (the core's), ``recharged`` always 0."""

    def __init__(self, arena, dt: float = 0.1, seed: int = 0) -> None:
        self.arena, self.dt, self.seed = arena, dt, seed
        self._spec = noisy_point_spec(list(arena.regions))
        self.pose = np.zeros((0, 3))
        self.rngs: list[np.random.Generator] = []
        self.time = 0.0
        self.closed = 0

    def spec(self) -> BackendSpec:
        return self._spec

    def reset(self, starts: np.ndarray, seeds: Sequence[int] | None = None,
              mask: np.ndarray | None = None) -> BatchStep:
        starts = np.asarray(starts, dtype=float)
        n = len(starts)
        if seeds is None:
            seeds = np.random.SeedSequence(self.seed).spawn(n)
        if mask is None:
            self.pose, self.rngs, self.time = starts.copy(), [], 0.0
            self.rngs = [np.random.default_rng(s) for s in seeds]
            mask = np.ones(n, bool)
        else:
            for i in np.flatnonzero(mask):
                self.pose[i] = starts[i]
                self.rngs[i] = np.random.default_rng(seeds[i])
        idx = np.flatnonzero(mask)
        return self._step(self.pose[idx], [self.rngs[i] for i in idx], np.zeros(len(idx), bool))

    def step(self, commands: np.ndarray) -> BatchStep:
        self.pose, bumped = _move(self.pose, np.asarray(commands, float), self.dt,
                                  self.arena.width, self.arena.height)
        self.time += self.dt
        return self._step(self.pose, self.rngs, bumped)

    def _step(self, pose: np.ndarray, rngs, bumped: np.ndarray) -> BatchStep:
        sonar = _sense(pose, rngs, self.arena.width, self.arena.height)
        facts = {"bumped": bumped.astype(float), "recharged": np.zeros(len(pose)),
                 **_regions(self.arena, pose)}
        return BatchStep({"sonar": sonar}, pose.copy(), facts, self.time)

    def close(self) -> None:
        self.closed += 1


class NoisyPointPlugin:
    @hookimpl
    def cambrain_register_backends(self, register):
        register("noisy-point", NoisyPoint)


def noisy_point_raw(steps: int = 200, battery: float = 60.0) -> dict:
    """A scenario for ``noisy-point``: a small battery, so episodes end within a test."""
    return {
        "scenario": {"name": "noisy-point", "seed": 3, "max_steps": steps, "dt": 0.1},
        "backend": {"kind": "noisy-point"},
        "arena": {"size": [600, 600],
                  "regions": {"recharge_area": {"circle": [300, 300, 100]}}},
        "robot": {"start": {"at": [300, 100], "heading": 90},
                  "battery": {"initial": battery, "max": battery}},
        "sensors": {"near": {"kind": "threshold", "reading": "sonar", "below": 100},
                    "far": {"kind": "threshold", "reading": "sonar", "above": 100}},
        "behaviors": {"cruising": {"kind": "go_straight", "preconditions": ["far"]}},
        "arbiter": {"kind": "priority"},
    }
