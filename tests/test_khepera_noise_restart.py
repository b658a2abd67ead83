"""A noise stream's partial restart: the restarted robots get a fresh stream's noise, row
for row, wherever in a 64-step block the restart falls; the others keep theirs."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.plugins.khepera.noise import NoiseRow, NoiseStream
from cambrain.plugins.khepera.params import Noise

NOISE = Noise.from_value({"ir": 0.1, "light": 0.05, "wheels": 0.02, "translation": 0.1,
                          "rotation": 0.05})
FIELDS = ("ir_mult", "ir_background", "light_mult", "wheel_mult")


def rows(stream: NoiseStream, steps: int) -> list[NoiseRow]:
    return [stream.next() for _ in range(steps)]


def same(a: NoiseRow, i: int, b: NoiseRow, j: int) -> None:
    for f in FIELDS:
        assert np.array_equal(getattr(a, f)[i], getattr(b, f)[j]), f
    assert np.array_equal(a.blank_ir()[i], b.blank_ir()[j])
    assert np.array_equal(a.blank_light()[i], b.blank_light()[j])


@settings(max_examples=25, deadline=None)
@given(n=st.integers(2, 7), before=st.integers(0, 200), after=st.integers(1, 150),
       block=st.sampled_from([1, 5, 64]), data=st.data())
def test_a_restarted_robot_gets_a_fresh_streams_noise(n, before, after, block, data):
    picked = data.draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=n, unique=True))
    seeds = list(range(10, 10 + n))
    stream = NoiseStream(NOISE, seeds, block=block)
    head = rows(stream, 1 + before)  # the full reset's row, then the steps'
    new_seeds = [500 + i for i in picked]
    first = stream.restart(picked, new_seeds)
    tail = rows(stream, after)
    for j, (i, seed) in enumerate(zip(picked, new_seeds, strict=True)):
        fresh = rows(NoiseStream(NOISE, [seed], block=64), 1 + after)
        same(first, j, fresh[0], 0)
        for a, b in zip(tail, fresh[1:], strict=True):
            same(a, i, b, 0)
    for i in sorted(set(range(n)) - set(picked)):
        alone = rows(NoiseStream(NOISE, [seeds[i]], block=64), 1 + before + after)
        for a, b in zip(head + tail, alone, strict=True):
            same(a, i, b, 0)
