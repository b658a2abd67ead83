"""The compiled sensing kernels give the numpy engine's readings, bit for bit."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.core.arena import Arena, Box, Circle, Lamp
from cambrain.plugins.khepera import kernels
from cambrain.plugins.khepera.ir_models import KHEPERA_KNOTS_MM, KHEPERA_VALUES, khepera_response
from cambrain.plugins.khepera.noise import NoiseStream
from cambrain.plugins.khepera.params import Noise
from cambrain.plugins.khepera.sensing import NumpySensing, Sensing
from cambrain.plugins.khepera.world import WorldArrays

coord = st.floats(0.0, 1000.0)
boxes = st.lists(st.builds(Box, coord, coord, st.floats(5.0, 200.0), st.floats(5.0, 200.0)),
                 max_size=12)
discs = st.lists(st.builds(Circle, coord, coord, st.floats(2.0, 80.0)), max_size=12)
lamps = st.lists(st.builds(Lamp, coord, coord, st.floats(10.0, 900.0)), max_size=4)


def same(a, b) -> bool:
    """Equal readings; None (nothing within reach, so the blank readings) equals all 0
    (something listed by one broad phase but not the other, every hit out of range)."""
    if a is None and b is None:
        return True
    a, b = (np.zeros_like(b) if a is None else a), (np.zeros_like(a) if b is None else b)
    return np.array_equal(a, b)


@settings(max_examples=80, deadline=None)
@given(boxes=boxes, discs=discs, lamps=lamps, n=st.sampled_from([1, 2, 4, 5, 30]),
       seed=st.integers(0, 2**31), ir_model=st.sampled_from(["khepera", "enki"]))
def test_compiled_sensing_equals_numpy_sensing(boxes, discs, lamps, n, seed, ir_model):
    """Random arenas, robots anywhere (also inside shapes and off the arena, where rays
    start behind surfaces), every heading: the same IR and light readings."""
    world = WorldArrays.from_arena(Arena(1000.0, 1000.0, tuple(boxes + discs), tuple(lamps)))
    compiled, reference = Sensing(world, ir_model, compiled=True), NumpySensing(world, ir_model)
    rng = np.random.default_rng(seed)
    for _ in range(5):
        poses = np.column_stack([rng.uniform(-50, 1050, (n, 2)), rng.uniform(-10, 10, n)])
        assert same(compiled.ir_raw(poses), reference.ir_raw(poses))
        (light, d), (light_ref, d_ref) = compiled.light_raw(poses), reference.light_raw(poses)
        assert same(light, light_ref) and np.array_equal(d, d_ref)


def test_compiled_sensing_sees_what_a_wall_ahead_should_give():
    """Not only equal to the reference: a robot facing the east wall reads the table."""
    world = WorldArrays.from_arena(Arena(1000.0, 1000.0, (), (Lamp(500.0, 500.0, 300.0),)))
    ir = Sensing(world, compiled=True).ir_raw(np.array([[1000.0 - 24.5 - 30.0, 500.0, 0.0]]))
    assert ir[0, 2] == ir[0, 3] == 770.0 and ir[0, [0, 5, 6, 7]].max() == 0.0
    poses = np.array([[400.0, 500.0, 0.0], [100.0, 100.0, 0.0]])
    light, d = Sensing(world, compiled=True).light_raw(poses)
    assert d[0] == 100.0 and light[0, 2] < 500.0 and (light[1] == 500.0).all()


@settings(max_examples=200, deadline=None)
@given(st.lists(st.one_of(st.floats(-5.0, 70.0), st.sampled_from(
    [float(k) for k in KHEPERA_KNOTS_MM] + [np.inf, -np.inf, np.nan, -0.0])), min_size=1))
def test_the_compiled_table_lookup_is_np_interp(distances):
    """The IR table in the kernel: np.interp's value for every distance, knots included."""
    want = khepera_response(np.array(distances))
    got = np.array([kernels.interp(d, KHEPERA_KNOTS_MM, KHEPERA_VALUES, 0.0)
                    for d in distances])
    assert np.array_equal(got, want, equal_nan=True)


@settings(max_examples=40, deadline=None)
@given(boxes=boxes, discs=discs, lamps=lamps, n=st.sampled_from([1, 3, 30]),
       seed=st.integers(0, 2**31), ir=st.sampled_from([0.0, 0.1, 0.5]),
       light=st.sampled_from([0.0, 0.05, 0.5]), ir_model=st.sampled_from(["khepera", "enki"]))
def test_compiled_noisy_counts_equal_numpy_counts(boxes, discs, lamps, n, seed, ir, light,
                                                  ir_model):
    """``read``: the integer counts after noise (compiled counts against ir_counts and
    light_counts), robots that see nothing included."""
    world = WorldArrays.from_arena(Arena(1000.0, 1000.0, tuple(boxes + discs), tuple(lamps)))
    compiled, reference = Sensing(world, ir_model, compiled=True), NumpySensing(world, ir_model)
    stream = NoiseStream(Noise.from_value({"ir": ir, "light": light}),
                         np.random.SeedSequence(seed).spawn(n))
    rng = np.random.default_rng(seed)
    for _ in range(5):
        poses = np.column_stack([rng.uniform(-50, 1050, (n, 2)), rng.uniform(-10, 10, n)])
        row = stream.next()
        for got, want in zip(compiled.read(poses, row), reference.read(poses, row),
                             strict=True):
            assert got.dtype == want.dtype and np.array_equal(got, want)


def test_one_robot_reads_by_numpy_until_numba_pays_or_is_loaded(monkeypatch):
    """The default engine: numpy for one robot while numba is not loaded, for at most
    NUMPY_READS reads; the kernels for batches and once numba is loaded."""
    from cambrain.core import jit
    from cambrain.plugins.khepera import sensing

    world = WorldArrays.from_arena(Arena(1000.0, 1000.0, (Box(400.0, 400.0, 50.0, 50.0),),
                                         (Lamp(500.0, 500.0, 300.0),)))
    s = Sensing(world)
    monkeypatch.setattr(jit, "loaded", lambda: False)
    assert not s._kernels(1) and s._kernels(2)
    s._numpy_reads = sensing.NUMPY_READS
    assert s._kernels(1)
    monkeypatch.setattr(jit, "loaded", lambda: True)
    assert Sensing(world)._kernels(1)
    assert not Sensing(world, compiled=False)._kernels(5)
