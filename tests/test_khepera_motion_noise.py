"""Motion noise (translation, rotation) in the simulated Khepera: bounds, modes, seeding."""

from __future__ import annotations

import numpy as np
import pytest

from cambrain.core import Arena, load_scenario
from cambrain.plugins.khepera import KheperaBatch
from cambrain.plugins.khepera.params import Noise

from .conftest import ARENAS

MOTION = {"ir": 0.1, "light": 0.05, "translation": 0.10, "rotation": 0.05}
ROOM = Arena(3000.0, 3000.0)


def drive(noise, commands, n=64, steps=50, seed=0):
    batch = KheperaBatch(ROOM, n, noise=noise, seed=seed)
    batch.reset(np.tile([1500.0, 1500.0, 0.0], (n, 1)))
    speeds, poses = [], []
    for _ in range(steps):
        obs = batch.step(np.tile(commands, (n, 1)))
        speeds.append(obs.wheel_speeds)
        poses.append(obs.pose)
    return np.array(speeds), np.array(poses)


def test_straight_driving_varies_speed_by_translation_and_drifts_by_rotation():
    speeds, poses = drive(MOTION, [60.0, 60.0])
    v = speeds.mean(axis=2) / 60.0
    turn = (speeds[..., 1] - speeds[..., 0]) / (2 * 60.0)
    assert np.all(np.abs(v - 1.0) <= 0.10 + 1e-12) and v.std() > 0.04  # uniform +-10 %
    assert np.all(np.abs(turn) <= 0.05 + 1e-12) and turn.std() > 0.02  # uniform +-5 %
    headings = poses[-1, :, 2]
    assert headings.std() > 0.01  # the robots no longer all keep one course


def test_turning_on_the_spot_varies_the_turn_rate_by_translation():
    speeds, _ = drive(MOTION, [-40.0, 40.0])
    rate = (speeds[..., 1] - speeds[..., 0]) / 80.0
    assert np.all(np.abs(rate - 1.0) <= 0.10 + 1e-12) and rate.std() > 0.04


def test_off_means_exact_commands():
    speeds, poses = drive({"ir": 0.1}, [60.0, 20.0], n=4)
    assert np.all(speeds == [60.0, 20.0])
    assert np.ptp(poses[-1], axis=0).max() == 0.0  # four robots, one path


def test_the_same_seed_gives_the_same_motion_and_another_seed_another():
    a, pa = drive(MOTION, [60.0, 50.0], n=3, seed=4)
    b, pb = drive(MOTION, [60.0, 50.0], n=3, seed=4)
    c, _ = drive(MOTION, [60.0, 50.0], n=3, seed=5)
    assert np.array_equal(a, b) and np.array_equal(pa, pb)
    assert not np.array_equal(a, c)


def test_motion_noise_leaves_a_seeds_sensor_noise_unchanged():
    """The motion uniforms come from a generator of their own: at rest the readings match."""
    def readings(noise):
        batch = KheperaBatch(Arena(1000.0, 1000.0), 5, noise=noise, seed=2)
        obs = batch.reset(np.tile([60.0, 500.0, np.pi], (5, 1)))  # facing the left wall
        out = [obs.ir]
        for _ in range(20):
            out.append(batch.step(np.zeros((5, 2))).ir)
        return np.array(out)

    quiet = readings({"ir": 0.1, "light": 0.05})
    moving = readings(MOTION)
    assert quiet.max() > 100 and np.array_equal(quiet, moving)


def test_robot_i_of_a_batch_equals_a_single_robot_with_its_seed():
    seeds = np.random.SeedSequence(9).spawn(3)
    batch = KheperaBatch(ROOM, 3, noise=MOTION)
    batch.reset(np.tile([1500.0, 1500.0, 0.0], (3, 1)), seeds)
    single = KheperaBatch(ROOM, 1, noise=MOTION)
    single.reset(np.array([[1500.0, 1500.0, 0.0]]), [seeds[1]])
    for _ in range(30):
        many = batch.step(np.tile([70.0, 55.0], (3, 1)))
        one = single.step(np.array([[70.0, 55.0]]))
    assert np.allclose(many.pose[1], one.pose[0])


@pytest.mark.parametrize("name", ["simple", "noisy", "chaotic"])
def test_the_three_conditions_have_the_simulators_motion_noise(name):
    scenario = load_scenario(ARENAS / f"{name}.toml")
    noise = Noise.from_value(scenario.backend.params["noise"])
    assert (noise.translation, noise.rotation) == (0.10, 0.05)
    assert noise.ir == (0.30 if name == "noisy" else 0.10)


def test_noisy_is_the_simple_arena():
    simple, noisy = (load_scenario(ARENAS / f"{n}.toml") for n in ("simple", "noisy"))
    assert noisy.arena == simple.arena and noisy.behaviors == simple.behaviors
