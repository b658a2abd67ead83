"""The Khepera's batched backend, as the backend contract declares it
(:mod:`cambrain.core.batched`): the single backend's spec, robot i of a batch equal to a
single robot with the same start, commands and seed, facts as the spec names them."""

from __future__ import annotations

import numpy as np
import pytest

from cambrain.core import RobotSpec, default_registry, load_scenario
from cambrain.core.arena import Arena
from cambrain.core.batched import BatchedBackend, make_batched
from cambrain.core.types import MotorCommand
from cambrain.plugins.khepera import KheperaBackend, spaces
from cambrain.plugins.khepera.batch import KheperaBatch

from .conftest import ARENAS

ARENA = load_scenario(ARENAS / "simple.toml").arena
NOISE = {"ir": 0.1, "light": 0.05, "translation": 0.1, "rotation": 0.05}


def test_the_registry_gives_the_batched_khepera_with_the_single_backends_spec():
    batch = make_batched("khepera", arena=ARENA, noise=NOISE, max_speed=60.0)
    assert isinstance(batch, BatchedBackend)
    assert default_registry().factory("batched_backends", "khepera") is type(batch)
    single = KheperaBackend(ARENA, RobotSpec(100.0, 100.0, 0.0), noise=NOISE, max_speed=60.0)
    a, b = batch.spec(), single.spec()
    assert a.max_speed == b.max_speed == 60.0
    assert a.fact_names == b.fact_names and a.reading_names == b.reading_names
    for x, y in zip(a.readings, b.readings, strict=True):
        assert (x.shape, x.low, x.high, x.reach) == (y.shape, y.low, y.high, y.reach)
        assert np.array_equal(x.poses, y.poses)


def spaces_of(monkeypatch, per_space):
    """Batches on chipmunk with at most ``per_space`` robots a pymunk space, stacked or
    not (None: as shipped), so that a small batch is split as a generation's is."""
    if per_space is not None:
        monkeypatch.setattr(spaces, "ROBOTS_PER_SPACE", per_space)
        monkeypatch.setattr(spaces, "SPLIT_WHEN_STACKED", 0.0)


@pytest.mark.parametrize(("physics", "per_space"), [
    ("chipmunk", None), ("chipmunk", 2), ("kinematic", None)])
def test_robot_i_of_a_batch_is_a_single_robot_with_its_seed(physics, per_space, monkeypatch):
    spaces_of(monkeypatch, per_space)
    batch = make_batched("khepera", arena=ARENA, noise=NOISE, physics=physics)
    rng = np.random.default_rng(4)
    starts = batch.free_poses(3, rng, clearance=20.0)
    seeds = [11, 12, 13]
    commands = rng.uniform(-80, 80, (40, 3, 2))
    step = batch.reset(starts, seeds)
    assert per_space is None or len(batch.batch.physics.parts) == 2  # robots 0 | 1 and 2
    steps = [step := batch.step(c) for c in commands]
    x, y, heading = starts[1]
    single = KheperaBackend(ARENA, RobotSpec(x, y, heading), noise=NOISE, physics=physics)
    single.reset(seeds[1])
    for c, s in zip(commands, steps, strict=True):
        p = single.step(MotorCommand(*c[1]))
        for name in ("ir", "light"):
            assert np.array_equal(p.readings[name], s.readings[name][1])
        assert [p.pose.x, p.pose.y, p.pose.heading] == s.pose[1].tolist()
        for fact in ("collided", "distance_to_light", "speed_left", "speed_right",
                     "in_recharge_area"):
            assert p.info[fact] == s.facts[fact][1], fact
    assert set(step.facts) == set(batch.spec().fact_names)
    assert not step.facts["recharged"].any()  # a batch has no battery


def test_a_reset_may_change_the_number_of_robots():
    batch = make_batched("khepera", arena=ARENA)
    rng = np.random.default_rng(0)
    assert batch.reset(batch.free_poses(2, rng)).n == 2
    step = batch.reset(batch.free_poses(5, rng))
    assert step.readings["ir"].shape == (5, 8) and step.pose.shape == (5, 3)
    with pytest.raises(ValueError, match="shape"):
        batch.reset(np.zeros((0, 3)))


def test_bad_parameters_are_refused_when_the_batch_is_made():
    with pytest.raises(ValueError, match=r"noise\.bogus"):
        make_batched("khepera", arena=ARENA, noise={"bogus": 1})
    with pytest.raises(ValueError, match=r"physics.*'chipmunk', 'kinematic'"):
        make_batched("khepera", arena=ARENA, physics="box2d")



def _single_run(start, seed, commands, physics="chipmunk"):
    """Observations of a fresh single robot from ``start`` with ``seed`` driven by
    ``commands`` [T, 2]: the reset's, then each step's (ir, light, pose, collided)."""
    x, y, heading = start
    single = KheperaBackend(ARENA, RobotSpec(x, y, heading), noise=NOISE, physics=physics)
    out = [single.reset(seed)]
    out += [single.step(MotorCommand(*c)) for c in commands]
    return [(p.readings["ir"], p.readings["light"], [p.pose.x, p.pose.y, p.pose.heading],
             p.info["collided"]) for p in out]


def _same(row, step, i):
    ir, light, pose, collided = row
    assert np.array_equal(ir, step.readings["ir"][i])
    assert np.array_equal(light, step.readings["light"][i])
    assert pose == step.pose[i].tolist()
    assert collided == step.facts["collided"][i]


@pytest.mark.parametrize(("n", "reset_at", "physics", "per_space"), [
    (3, 37, "chipmunk", None), (6, 64, "chipmunk", None), (6, 100, "chipmunk", None),
    (6, 64, "chipmunk", 2), (5, 37, "chipmunk", 2), (6, 64, "kinematic", None)])
def test_a_reset_of_some_robots_leaves_the_others_alone(n, reset_at, physics, per_space,
                                                        monkeypatch):
    """Robots driven into the walls (so that a reset robot leaves open contacts behind);
    robots 0 and n-1 are reset at ``reset_at`` (mid noise block, at a block's end, after
    one), mid-run: each is then a fresh single robot with its new start and seed, and the
    others are their uninterrupted single runs. With ``per_space`` 2 the robots are in
    several pymunk spaces (robots 0 and n-1 in the first and the last)."""
    spaces_of(monkeypatch, per_space)
    batch = make_batched("khepera", arena=ARENA, noise=NOISE, physics=physics)
    rng = np.random.default_rng(n)
    starts = batch.free_poses(n, rng, clearance=20.0)
    seeds = list(range(100, 100 + n))
    toward = np.tile([80.0, 78.0], (220, n, 1)) + rng.uniform(-4, 4, (220, n, 2))
    batch.reset(starts, seeds)
    steps = [batch.step(c) for c in toward[:reset_at]]
    reset = np.zeros(n, bool)
    reset[[0, n - 1]] = True
    assert steps[-1].facts["collided"][reset].any() or reset_at < 60
    new_starts = starts.copy()
    new_starts[reset] = batch.free_poses(2, rng, clearance=20.0)
    new_seeds = [s + 1000 if r else s for s, r in zip(seeds, reset, strict=True)]
    first = batch.reset(new_starts, new_seeds, mask=reset)
    assert first.n == 2 and not first.facts["collided"].any()
    after = [batch.step(c) for c in toward[reset_at:]]
    for j, i in enumerate(np.flatnonzero(reset)):
        runs = _single_run(new_starts[i], new_seeds[i], toward[reset_at:, i], physics)
        _same(runs[0], first, j)
        for row, step in zip(runs[1:], after, strict=True):
            _same(row, step, i)
        assert any(s.facts["collided"][i] for s in after)  # it met a wall again
    for i in np.flatnonzero(~reset):
        runs = _single_run(starts[i], seeds[i], toward[:, i], physics)
        for row, step in zip(runs[1:], steps + after, strict=True):
            _same(row, step, i)


def test_a_reset_of_some_robots_is_refused_when_it_cannot_be_done():
    batch = make_batched("khepera", arena=ARENA)
    starts = batch.free_poses(3, np.random.default_rng(0))
    with pytest.raises(RuntimeError, match="reset all robots"):
        KheperaBatch(ARENA, 3).reset(starts, [1, 2, 3], mask=np.array([True, False, False]))
    batch.reset(starts)
    with pytest.raises(ValueError, match=r"mask must be a bool array of shape \(3,\)"):
        batch.reset(starts, [1, 2, 3], mask=np.array([1, 0, 0]))
    with pytest.raises(ValueError, match="keeps the batch's 3 robots"):
        batch.reset(starts[:2], [1, 2], mask=np.array([True, False]))
    bad = starts.copy()
    bad[2] = [5.0, 5.0, 0.0]
    with pytest.raises(ValueError, match="overlaps a wall"):
        batch.reset(bad, [1, 2, 3], mask=np.array([False, False, True]))
    batch.reset(bad, [1, 2, 3], mask=np.array([True, False, False]))  # row 2 not reset


def test_a_large_batch_is_split_into_spaces_only_when_its_robots_start_stacked():
    """A generation's robots start on a few shared poses: spaces of at most 128, as even
    as they can be; 300 robots spread over a large room stay in one space (more spaces
    would each copy the room's static shapes for few pairs to reject)."""
    rng = np.random.default_rng(5)
    room = Arena(6000.0, 6000.0, (), ())
    spread = np.column_stack([rng.uniform(100, 5900, (300, 2)), rng.uniform(-3, 3, 300)])
    stacked = np.repeat(spread[:6], 50, axis=0)
    assert spaces.stacked(stacked) == 1.0 and spaces.stacked(spread) < 0.1
    sizes = {}
    for name, starts in (("stacked", stacked), ("spread", spread)):
        batch = KheperaBatch(room, 300)
        batch.reset(starts)
        sizes[name] = [b - a for a, b, _ in batch.physics.parts]
        again = batch.reset(spread)  # the first reset's layout stays
        assert [b - a for a, b, _ in batch.physics.parts] == sizes[name]
        assert np.allclose(again.pose[:, :2], spread[:, :2])
    assert sizes == {"stacked": [100, 100, 100], "spread": [300]}
    with pytest.raises(RuntimeError, match="reset"):
        spaces.chipmunk_world(batch.world, 300, 0.1, 53.0, 8).step(np.zeros((300, 2)))


def test_stacked_robots_pressed_into_a_wall_move_alike_in_several_spaces(monkeypatch):
    """The case the split is for: robots stacked on the same starts, driven into a wall
    and along it. In 3 spaces of 2 (the starts spread over them) every pose, contact and
    reading equals that of one space, bit for bit."""
    starts = np.array([[40.0, 300.0, np.pi], [40.0, 600.0, 0.9 * np.pi]]).repeat(3, axis=0)
    commands = np.random.default_rng(6).uniform(0, 80, (80, 6, 2))
    commands[:40] = 80.0  # full speed into the wall first
    runs = []
    for per_space in (None, 2):
        spaces_of(monkeypatch, per_space)
        batch = KheperaBatch(ARENA, 6, noise=NOISE)
        batch.reset(starts, seeds=list(range(6)))
        assert len(getattr(batch.physics, "parts", [0])) == (1 if per_space is None else 3)
        steps = [batch.step(c) for c in commands]
        runs.append(steps)
    assert any(s.collided.any() for s in runs[0])
    for a, b in zip(*runs, strict=True):
        for field in ("pose", "collided", "ir", "light"):
            assert np.array_equal(getattr(a, field), getattr(b, field))
