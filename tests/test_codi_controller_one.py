"""A single module's control step in one compiled call equals the array path, exactly.

``Controller.act_one`` (what a run's CoDi behaviour calls) rate-codes, signals and maps
counts to speeds in one kernel call and floats; ``Controller.act`` with a population of 1
is the reference. Both run side by side from the same state, step after step, so the
rate-coding phases and the CA state carried between steps must stay equal too.
"""

from __future__ import annotations

import attrs
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.plugins.codi import Controller, load_shipped
from cambrain.plugins.codi.growth import grow
from cambrain.plugins.codi.mirror import Mirror, mirror_permutation
from cambrain.plugins.khepera.spec import khepera_spec

SPEC = khepera_spec()


def pair(name: str, reading: str,
         coding: str = "deterministic") -> tuple[Controller, Controller]:
    """Two controllers of a shipped module with the given input coding (the compiled path
    is the deterministic one; a Bernoulli module takes the array path, from equal rngs)."""
    module = load_shipped(name)
    io = attrs.evolve(module.io, coding=coding)
    made = []
    for _ in range(2):
        grown = grow(module.chromosome, io, torus=module.torus)
        made.append(Controller(grown, threshold=module.threshold, max_speed=SPEC.max_speed,
                               reading=SPEC.reading(reading)))
        made[-1].reset(np.random.default_rng(7))
    return made[0], made[1]


readings = st.lists(st.lists(st.integers(0, 1023), min_size=8, max_size=8),
                    min_size=1, max_size=40)


@settings(max_examples=30, deadline=None)
@given(readings, st.booleans(), st.sampled_from([("avoid_obstacle", "ir"),
                                                 ("follow_light", "light")]),
       st.sampled_from(["deterministic", "bernoulli"]))
def test_act_one_equals_act_step_for_step(rows, mirrored, which, coding):
    fast, ref = pair(*which, coding)
    spec = SPEC.reading(which[1])
    perm = mirror_permutation(spec.poses) if mirrored else np.arange(8)
    for row in rows:
        values = np.clip(np.array(row), spec.low, spec.high).astype(np.int64)
        stimulus = fast.stimulus_one(values)
        assert np.array_equal(stimulus, spec.stimulus(values))
        got = fast.act_one(stimulus, perm)
        want = ref.act(values[perm][None, :])[0].tolist()
        assert got == tuple(want)
        assert np.array_equal(fast.last_counts, ref.last_counts)
        assert np.array_equal(fast._phase, ref._phase)
        assert np.array_equal(fast.network._acc, ref.network._acc)
        assert np.array_equal(fast.network._code, ref.network._code)


def test_act_one_after_a_state_set_by_hand_takes_the_array_path():
    fast, ref = pair("avoid_obstacle", "ir")
    rng = np.random.default_rng(3)
    state = dict(excitatory=rng.random(fast.network.grown.cell_type.shape) < 0.3)
    fast.network.set_state(**state)
    ref.network.set_state(**state)
    values = np.array([900, 20, 0, 0, 0, 0, 0, 1000])
    for _ in range(3):
        assert fast.act_one(fast.stimulus_one(values), np.arange(8)) == \
            tuple(ref.act(values[None, :])[0].tolist())


def test_act_one_after_a_reset_uses_the_new_state():
    """The one-call path keeps flat views of the state between calls; a reset replaces the
    state arrays, and the next steps must run on the new ones."""
    fast, ref = pair("follow_light", "light")
    rng = np.random.default_rng(5)
    rows = rng.integers(50, 501, (30, 8))
    for values in rows[:10]:
        fast.act_one(fast.stimulus_one(values), np.arange(8))
        ref.act(values[None, :])
    for c in (fast, ref):
        c.reset(np.random.default_rng(7))
    for values in rows[10:]:
        assert fast.act_one(fast.stimulus_one(values), np.arange(8)) == \
            tuple(ref.act(values[None, :])[0].tolist())
        assert np.array_equal(fast.network._code, ref.network._code)
        assert np.array_equal(fast.network._acc, ref.network._acc)
    assert ref.network._code.any()  # signals ran through the module


@settings(max_examples=30, deadline=None)
@given(readings, st.booleans(), st.sampled_from([("avoid_obstacle", "ir"),
                                                 ("follow_light", "light")]),
       st.sampled_from(["deterministic", "bernoulli"]))
def test_act_reading_equals_stimulus_mirror_test_and_act_one(rows, mirrored, which, coding):
    """The behaviour's one call (stimulus, the mirror's side test, coding, signalling) and
    the same steps taken one by one: the same speeds, counts, phases, CA state and rng."""
    fast, ref = pair(*which, coding)
    spec = SPEC.reading(which[1])
    mirror = Mirror(spec.poses) if mirrored else None
    identity = np.arange(8)
    for k, row in enumerate(rows):
        if k == len(rows) // 2:  # a new top speed is taken up at the next step
            fast.max_speed = ref.max_speed = 40.0
        values = np.clip(np.array(row), spec.low, spec.high).astype(np.int64)
        got = fast.act_reading(values, identity, mirror)
        stimulus = ref.stimulus_one(values)
        if mirror is not None and mirror.flipped_one(stimulus):
            right, left = ref.act_one(stimulus, mirror.perm)
            want = (left, right)
        else:
            want = ref.act_one(stimulus, identity)
        assert got == want
        assert np.array_equal(fast.last_counts, ref.last_counts)
        assert np.array_equal(fast._phase, ref._phase)
        assert np.array_equal(fast.network._acc, ref.network._acc)
        assert np.array_equal(fast.network._code, ref.network._code)
    assert fast._rng.random() == ref._rng.random()  # the same uniforms were drawn


def test_act_reading_flips_the_wheels_where_the_right_side_is_stronger():
    """A module run mirrored with an obstacle on its right turns as it would with the
    obstacle on its left, the wheels swapped; a tie counts as the left."""
    spec = SPEC.reading("ir")
    mirror = Mirror(spec.poses)
    perm, identity = mirror.perm, np.arange(8)
    left_side = np.array([1000, 900, 0, 0, 0, 0, 0, 0])  # sensors 0-1: y > 0, the left
    assert not mirror.flipped_one(spec.stimulus(left_side))
    right_side = left_side[perm]
    assert mirror.flipped_one(spec.stimulus(right_side))
    a, b = pair("avoid_obstacle", "ir")
    for _ in range(5):
        seen_left = a.act_reading(left_side, identity, mirror)
        seen_right = b.act_reading(right_side, identity, mirror)
        assert seen_right == seen_left[::-1]


def test_act_reading_counts_a_tie_as_the_left_side():
    """An obstacle dead ahead stimulates both sides alike: the module runs unreflected,
    as ``flipped_one`` says (sums in the same order, so the tie is exact)."""
    spec = SPEC.reading("ir")
    mirror = Mirror(spec.poses)
    ahead = np.array([0, 0, 800, 0, 0, 0, 0, 0])
    ahead[mirror.perm[2]] = 800  # sensor 2's mirror image reads the same
    assert not mirror.flipped_one(spec.stimulus(ahead))
    fast, ref = pair("avoid_obstacle", "ir")
    plain = pair("avoid_obstacle", "ir")[0]
    for _ in range(5):
        got = fast.act_reading(ahead, np.arange(8), mirror)
        assert got == ref.act_one(ref.stimulus_one(ahead), np.arange(8))
        assert got == plain.act_reading(ahead, np.arange(8))  # as with no mirror at all


def test_one_robots_readings_and_routes_are_checked_before_the_kernels_index_them():
    """The kernels do not check bounds: a reading of another length, or an identity or
    mirror permutation that is not one index per input, is refused by name."""
    fast, _ = pair("avoid_obstacle", "ir")
    for values in (np.zeros(7, np.int64), np.zeros(9, np.int64), np.zeros((1, 8), np.int64)):
        with pytest.raises(ValueError, match=r"shape \(8,\)"):
            fast.act_reading(values, np.arange(8))
        with pytest.raises(ValueError, match=r"shape \(8,\)"):
            fast.stimulus_one(values)
    for identity in (np.arange(7), np.arange(1, 9)):
        with pytest.raises(ValueError, match="identity must list 8 input indices"):
            fast.act_reading(np.zeros(8, np.int64), identity)
    assert fast.act_reading(np.zeros(8, np.int64), np.arange(8)) == \
        pair("avoid_obstacle", "ir")[0].act_one(np.zeros(8), np.arange(8))
