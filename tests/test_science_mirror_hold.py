"""The mirror in training (``--param mirror=true``) and ``mirror_hold``: evolution runs a
module exactly as a scenario's ``mirror = true`` runs it, and a held side gets a robot out
of a trap with obstacles on both sides instead of turning left, right, left on the spot."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.core import default_registry, load_scenario, run_scenario
from cambrain.plugins.codi import load_shipped
from cambrain.plugins.codi.controller import Controller
from cambrain.plugins.codi.mirror import Mirror, right_side_stronger
from cambrain.plugins.khepera.spec import READINGS, khepera_spec

from .test_science_mirror import _bound, _percept

POSES = next(r for r in READINGS if r.name == "ir").poses
stimuli = st.lists(st.floats(0.0, 1.0), min_size=8, max_size=8)


@settings(max_examples=200, deadline=None)
@given(st.lists(stimuli, min_size=1, max_size=6))
def test_without_hold_the_batch_mirror_is_the_stronger_side_row_by_row(rows):
    s = np.array(rows)
    expected = [right_side_stronger(r, POSES) for r in s]
    assert Mirror(POSES).flipped(s).tolist() == expected


@settings(max_examples=200, deadline=None)
@given(st.lists(stimuli, min_size=1, max_size=30), st.floats(0.05, 2.0))
def test_a_held_side_changes_only_when_the_other_is_stronger_by_the_hold(rows, hold):
    mirror, held = Mirror(POSES, hold), False
    right, left = POSES[:, 1] < 0, POSES[:, 1] > 0
    for r in np.array(rows):
        flipped = bool(mirror.flipped(r[None, :])[0])
        margin = r[right].sum() - r[left].sum()  # > 0: the right side is stronger
        if flipped != held:  # a change of side needs the other side ahead by the hold
            assert (margin > hold) if flipped else (-margin > hold)
        else:
            assert not ((margin > hold) if not held else (-margin > hold))
        held = flipped


def test_two_sides_taking_turns_flip_every_step_without_hold_and_never_with_it():
    a = np.zeros(8)
    a[[0, 4, 5]] = [0.9, 0.6, 0.6]   # right side ahead by 0.3
    b = np.zeros(8)
    b[[0, 1, 5]] = [0.9, 0.6, 0.6]   # left side ahead by 0.6
    turns = np.array([a, b] * 5)
    free = [bool(Mirror(POSES).flipped(t[None])[0]) for t in turns]
    held_mirror = Mirror(POSES, hold=1.0)
    held = [bool(held_mirror.flipped(t[None])[0]) for t in turns]
    assert free == [True, False] * 5
    assert held == [False] * 10


def test_a_held_module_turns_one_way_between_two_obstacles():
    """The shipped avoider between a wall on its left and a pillar on its right, the two
    taking turns to be the stronger (as traced in chaotic.toml): without hold it turns
    left and right in turn; held, always the same way."""
    a = np.full(8, 5.0)
    a[[0, 4, 5]] = [1000.0, 800.0, 720.0]
    b = np.full(8, 5.0)
    b[[0, 1, 4, 5]] = [1000.0, 830.0, 300.0, 720.0]
    for hold, both_ways in ((0.0, True), (1.0, False)):
        module = _bound(mirror=True, mirror_hold=hold)
        module.reset(np.random.default_rng(0))
        turns = [np.sign((c := module.act(_percept(ir))).left - c.right)
                 for ir in [a, b] * 6]
        assert (len(set(turns[2:]) - {0.0}) == 2) is both_ways, (hold, turns)


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([0.0, 1.0]))
def test_training_mirrored_is_the_scenario_mirror_on_every_robot(seed, hold):
    """The task's batched evaluation with mirror = true drives each robot as a scenario's
    mirrored module would: the same wheels for the same readings, robot by robot."""
    rng = np.random.default_rng(seed)
    modules = [_bound(mirror=True, mirror_hold=hold) for _ in range(3)]
    for m in modules:
        m.reset(np.random.default_rng(0))
    batch = Controller.for_module(load_shipped("avoid_obstacle"), khepera_spec(), copies=3)
    batch.reset(np.random.default_rng(0))
    mirror = Mirror(POSES, hold)
    for _ in range(25):
        ir = rng.uniform(0, 1023, (3, 8)) * (rng.random((3, 8)) < 0.5)
        together = mirror.act(batch, ir)
        alone = [m.act(_percept(r)) for m, r in zip(modules, ir, strict=True)]
        assert together.tolist() == [[c.left, c.right] for c in alone]


def test_a_task_trained_mirrored_says_so_and_old_checkpoints_still_match():
    factory = default_registry().factory("tasks", "avoid_obstacle")
    held = factory(mirror=True, mirror_hold=1.0).describe()
    assert held["mirror"] is True and held["mirror_hold"] == 1.0
    assert not {"mirror", "mirror_hold", "coding"} & set(factory().describe())


def test_mirror_hold_runs_in_a_scenario_and_is_checked(tmp_path):
    held = load_scenario("arenas/simple.toml", ["behaviors.avoiding_obstacle.mirror_hold=1.0",
                                                "scenario.max_steps=300"])
    assert run_scenario(held).steps == 300
