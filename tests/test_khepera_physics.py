"""Khepera backend physics: walls are solid, contacts are reported, drive kinematics; for
both engines (chipmunk, the default, and the compiled kinematic one)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.core.arena import Arena, Box, Circle
from cambrain.plugins.khepera import ROBOT_RADIUS, KheperaBatch, WorldArrays, random_free_poses

QUIET = {"ir": 0.0, "light": 0.0, "wheels": 0.0}
ARENA = Arena(1000.0, 1000.0, obstacles=(
    Box(300, 400, 50, 200), Box(550, 120, 160, 40), Circle(700, 300, 40), Circle(250, 800, 50)))
WORLD = WorldArrays.from_arena(ARENA)


@pytest.fixture(params=["chipmunk", "kinematic"])
def physics(request):
    return request.param


def assert_never_inside(poses: np.ndarray, tolerance: float = 1.0) -> None:
    clearance = WORLD.clearance(poses[:, :2]) - ROBOT_RADIUS
    assert clearance.min() >= -tolerance, f"robot overlaps an obstacle by {-clearance.min()} mm"


def test_random_driving_never_enters_obstacles(physics):
    rng = np.random.default_rng(0)
    n = 60
    batch = KheperaBatch(ARENA, n, noise={"wheels": 0.2}, seed=0, physics=physics)
    obs = batch.reset(random_free_poses(ARENA, n, rng))
    cmd = rng.uniform(-80, 80, (n, 2))
    for step in range(400):
        if step % 10 == 0:  # hold each command a while so robots build up speed
            cmd = rng.uniform(-120, 120, (n, 2))  # also beyond max_speed (clamped)
        obs = batch.step(cmd)
        assert_never_inside(obs.pose)
    assert obs.collided.any()


def test_full_speed_into_walls_and_corners(physics):
    # face the four corners and the obstacles, drive flat out for 30 s
    starts = np.array([[100, 100, -3 * np.pi / 4], [900, 100, -np.pi / 4],
                       [900, 900, np.pi / 4], [100, 900, 3 * np.pi / 4],
                       [250, 500, 0.0], [620, 300, 0.0], [630, 80, np.pi / 2],
                       [250, 700, np.pi / 2]])
    batch = KheperaBatch(ARENA, len(starts), noise=QUIET, physics=physics)
    batch.reset(starts)
    for _ in range(300):
        obs = batch.step(np.full((len(starts), 2), 80.0))
        assert_never_inside(obs.pose)
    assert obs.collided.all()
    # spinning while pressed into a corner does not push through either
    for _ in range(50):
        obs = batch.step(np.tile([80.0, 40.0], (len(starts), 1)))
        assert_never_inside(obs.pose)


@pytest.mark.parametrize("engine", ["chipmunk", "kinematic"])
@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**32 - 1),
       st.lists(st.tuples(st.floats(-200, 200), st.floats(-200, 200), st.integers(1, 20)),
                min_size=1, max_size=8))
def test_hypothesis_command_sequences_stay_outside(engine, seed, program):
    rng = np.random.default_rng(seed)
    batch = KheperaBatch(ARENA, 4, seed=seed, physics=engine)
    batch.reset(random_free_poses(ARENA, 4, rng, clearance=0.5))
    for left, right, repeat in program:
        for _ in range(repeat):
            obs = batch.step(np.tile([left, right], (4, 1)))
            assert_never_inside(obs.pose)


def test_collision_reported_when_pushing_a_wall(physics):
    arena = Arena(1000.0, 1000.0)
    batch = KheperaBatch(arena, 2, noise=QUIET, physics=physics)
    batch.reset(np.array([[900.0, 500.0, 0.0], [500.0, 500.0, 0.0]]))
    flags = [batch.step(np.full((2, 2), 60.0)).collided.copy() for _ in range(40)]
    flags = np.array(flags)
    assert not flags[:10, 0].any()  # 72 mm to go at 6 mm/step: not yet
    assert flags[-10:, 0].all()  # then it stays pressed against the wall
    assert not flags[:, 1].any()  # the free robot touched nothing
    obs = batch.step(np.zeros((2, 2)))
    assert abs(obs.pose[0, 0] - (1000 - ROBOT_RADIUS)) < 1.0
    back = [batch.step(np.full((2, 2), -60.0)).collided[0] for _ in range(5)]
    assert not back[-1]  # backing off ends the contact


def test_speed_clamped_to_max_speed(physics):
    batch = KheperaBatch(Arena(2000.0, 2000.0), 1, noise=QUIET, max_speed=80.0, physics=physics)
    batch.reset(np.array([[500.0, 1000.0, 0.0]]))
    obs = batch.step(np.array([[500.0, -500.0]]))
    np.testing.assert_array_equal(obs.wheel_speeds, [[80.0, -80.0]])
    batch.reset(np.array([[500.0, 1000.0, 0.0]]))
    for _ in range(10):
        obs = batch.step(np.array([[500.0, 500.0]]))
    assert abs(obs.pose[0, 0] - 500.0 - 80.0 * 1.0) < 3.0


def test_wheel_noise_bounds(physics):
    n = 200
    batch = KheperaBatch(Arena(3000.0, 3000.0), n, noise={"wheels": 0.2}, seed=5, physics=physics)
    batch.reset(np.column_stack([np.full(n, 1500.0), np.full(n, 1500.0), np.zeros(n)]))
    ratio = batch.step(np.tile([50.0, -30.0], (n, 1))).wheel_speeds / [50.0, -30.0]
    assert ratio.min() >= 0.8 and ratio.max() < 1.2
    assert ratio.std() > 0.05


def test_straight_line_distance_is_v_t(physics):
    batch = KheperaBatch(Arena(2000.0, 2000.0), 1, noise=QUIET, physics=physics)
    heading = 0.6
    batch.reset(np.array([[500.0, 500.0, heading]]))
    for _ in range(50):  # 5 s at 50 mm/s
        obs = batch.step(np.array([[50.0, 50.0]]))
    dx, dy = obs.pose[0, :2] - 500.0
    assert abs(np.hypot(dx, dy) - 250.0) < 2.0  # the drive responds within one substep
    assert abs(np.arctan2(dy, dx) - heading) < 1e-3
    assert abs(obs.pose[0, 2] - heading) < 1e-6


def test_opposite_speeds_spin_in_place(physics):
    batch = KheperaBatch(Arena(2000.0, 2000.0), 1, noise=QUIET, wheel_base=53.0, physics=physics)
    batch.reset(np.array([[1000.0, 1000.0, 0.0]]))
    total = 0.0
    for _ in range(10):  # 1 s at w = 2 * 20 / 53 rad/s
        before = batch.physics.poses[0, 2]
        obs = batch.step(np.array([[-20.0, 20.0]]))
        total += batch.physics.poses[0, 2] - before
    assert np.hypot(*(obs.pose[0, :2] - 1000.0)) < 0.5
    assert abs(total - 40.0 / 53.0) < 0.02


def test_arc_matches_unicycle_kinematics(physics):
    batch = KheperaBatch(Arena(3000.0, 3000.0), 1, noise=QUIET, physics=physics)
    batch.reset(np.array([[1500.0, 1500.0, 0.0]]))
    left, right = 30.0, 60.0
    for _ in range(30):
        obs = batch.step(np.array([[left, right]]))
    v, w, t = (left + right) / 2, (right - left) / 53.0, 3.0
    expected = np.array([1500 + v / w * np.sin(w * t), 1500 + v / w * (1 - np.cos(w * t))])
    assert np.hypot(*(obs.pose[0, :2] - expected)) < 3.0
    assert abs(obs.pose[0, 2] - w * t) < 0.02


def test_discarded_space_does_not_disturb_contact_reports():
    # a reset while pressed against a wall discards a space with an open contact; when the
    # garbage collector frees it, its 'separate' callbacks must not reach the new counters
    import gc

    batch = KheperaBatch(Arena(1000.0, 1000.0), 1, noise=QUIET)
    for _ in range(3):
        batch.reset(np.array([[960.0, 500.0, 0.0]]))
        flags = []
        for _ in range(20):
            flags.append(bool(batch.step(np.array([[60.0, 60.0]])).collided[0]))
            gc.collect()
        assert all(flags[-10:])  # pressed against the east wall: in contact every step
