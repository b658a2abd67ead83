"""A population's control step in one compiled call equals the array path, exactly.

``Controller.act_population`` (what an evolution's generation calls every step) takes raw
readings through the stimulus, the mirror's side test, the rate coding, the bit-packed
signalling and the speeds in one kernel call; ``Controller.act`` and ``Mirror.act`` are
the reference. Both run side by side from the same state, step after step, so the coding
phases, the CA state and the Bernoulli uniforms drawn must stay equal too.
"""

from __future__ import annotations

import attrs
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.core.spec import Reading
from cambrain.plugins.codi import Controller
from cambrain.plugins.codi.chromosome import Chromosome, random_segments
from cambrain.plugins.codi.fused import FusedNetwork
from cambrain.plugins.codi.growth import grow
from cambrain.plugins.codi.io_mapping import IOMapping
from cambrain.plugins.codi.mirror import Mirror
from cambrain.plugins.codi.tasks import AvoidObstacle
from cambrain.plugins.khepera.spec import khepera_spec

SPEC = khepera_spec()
IR = SPEC.reading("ir")


def pair(population: int, coding: str, space: tuple[int, ...] = (12, 12),
         seed: int = 0, reading: Reading = IR) -> tuple[Controller, Controller]:
    """Two controllers of the same random population, their rngs seeded alike."""
    n_inputs = reading.size
    rng = np.random.default_rng(seed)
    genomes = random_segments(rng, (population, int(np.prod(space))), len(space), 0.06, 0.3)
    io = IOMapping.default(space, reading="ir", n_inputs=n_inputs, steps_per_action=12,
                           coding=coding, silent=1.0, busy=-1.0)
    made = []
    for _ in range(2):
        grown = grow(Chromosome.from_segments(genomes, space), io)
        ctl = Controller(grown, threshold=2, max_speed=SPEC.max_speed, reading=reading)
        ctl.reset(np.random.default_rng(seed + 1))
        made.append(ctl)
    return made[0], made[1]


@pytest.fixture
def kernel_calls(monkeypatch) -> list[int]:
    """How many times the population kernel ran (so that a fallback taken everywhere,
    which would make both sides the array path, fails the tests)."""
    calls = [0]
    original = FusedNetwork.act_readings

    def counted(self, *args):
        calls[0] += 1
        return original(self, *args)

    monkeypatch.setattr(FusedNetwork, "act_readings", counted)
    return calls


def side_by_side(fast: Controller, ref: Controller, mirror: Mirror | None,
                 rows: np.ndarray) -> None:
    for values in rows:
        got = fast.act_population(values, mirror)
        want = ref.act(values) if mirror is None else mirror.act(ref, values)
        assert np.array_equal(got, want)
        assert np.array_equal(fast.last_counts, ref.last_counts)
        assert np.array_equal(fast._phase, ref._phase)
    a, b = fast.network, ref.network
    if isinstance(a, FusedNetwork):  # the CA's state, and the rng where it is next
        for name in ("_E", "_I", "_acc"):
            assert np.array_equal(getattr(a, name), getattr(b, name))
    if fast._rng is not None:
        assert fast._rng.random() == ref._rng.random()


def some_rows_flipped(mirror: Mirror, rows: np.ndarray) -> bool:
    flipped = mirror.flipped(SPEC.reading("ir").stimulus(rows.reshape(-1, rows.shape[-1])))
    return bool(flipped.any() and not flipped.all())


@settings(max_examples=12, deadline=None)
@given(st.sampled_from([13, 64, 65, 130]), st.sampled_from(["deterministic", "bernoulli"]),
       st.booleans(), st.booleans(), st.integers(0, 2**16))
def test_act_population_equals_the_array_path(population, coding, mirrored, counts, seed):
    fast, ref = pair(population, coding, seed=seed)
    assert isinstance(fast.network, FusedNetwork)  # beyond 12 modules: the packed engine
    mirror = Mirror(SPEC.reading("ir").poses) if mirrored else None
    rng = np.random.default_rng(seed)
    # obstacles near and far (0) on either side, so the mirror flips some rows; integer
    # counts as the robot gives them or floats as a noisy batch does
    near = rng.random((25, population, 8)) < 0.5
    values = rng.integers(0, 1024, near.shape) if counts else rng.uniform(0, 1023, near.shape)
    rows = values * near
    assert mirror is None or some_rows_flipped(mirror, rows)
    calls = [0]
    original = fast.network.act_readings

    def counted(*args):
        calls[0] += 1
        return original(*args)

    fast.network.act_readings = counted
    side_by_side(fast, ref, mirror, rows)
    assert calls[0] == len(rows)  # the kernel ran every step


def test_act_population_in_3d(kernel_calls):
    fast, ref = pair(20, "deterministic", space=(8, 8, 6))
    rows = np.random.default_rng(3).integers(0, 1024, (15, 20, 8))
    side_by_side(fast, ref, Mirror(SPEC.reading("ir").poses), rows)
    assert kernel_calls[0] == len(rows)


def test_paths_the_kernel_does_not_take_fall_back_to_the_array_path(kernel_calls):
    # a few modules: the per-cell engine, which has no population kernel
    fast, ref = pair(5, "bernoulli")
    assert not isinstance(fast.network, FusedNetwork)
    rows = np.random.default_rng(4).integers(0, 1024, (10, 5, 8))
    side_by_side(fast, ref, Mirror(SPEC.reading("ir").poses), rows)
    # a mirror with 8 sensors a side: numpy's pairwise sums, which the kernel does not do
    angles = 11.25 + 22.5 * np.arange(16)  # 8 a side, symmetric about the forward axis
    a = np.radians(angles)
    sixteen = attrs.evolve(IR, shape=(16,),
                           poses=np.column_stack([27 * np.cos(a), 27 * np.sin(a), angles]))
    fast, ref = pair(20, "deterministic", space=(12, 16), reading=sixteen)
    wide = Mirror(sixteen.poses)
    assert wide.side_indices is None
    side_by_side(fast, ref, wide, np.random.default_rng(5).uniform(0, 1023, (8, 20, 16)))
    assert kernel_calls[0] == 0
    # Bernoulli coding without an rng: act says what is wrong
    fast, _ = pair(20, "bernoulli")
    fast.reset(None)
    with pytest.raises(ValueError, match="needs a seeded rng"):
        fast.act_population(rows[0].repeat(4, axis=0))
    # a wrong shape: act says what is wrong
    with pytest.raises(ValueError, match="readings must have shape"):
        pair(20, "deterministic")[0].act_population(np.zeros((19, 8)))


def test_a_generation_evaluates_the_same_with_the_kernel(monkeypatch, kernel_calls):
    """The evaluation a GA runs: fitness values equal whether the modules act by the
    kernel or by ``Mirror.act`` (the reference path, forced)."""
    task = AvoidObstacle(steps=60, starts=3, mirror=True, coding="bernoulli",
                         noise_translation=0.1, noise_rotation=0.05)
    genomes = task.random_genomes(np.random.default_rng(2), 30)
    parts = [(genomes[:16], 0), (genomes[16:], 1)]

    def reference(self, values, mirror=None):
        return self.act(values) if mirror is None else mirror.act(self, values)

    fast = task.evaluate_many(parts, 5)
    assert kernel_calls[0] == 60  # one call a control step for the generation's 30 modules
    monkeypatch.setattr(Controller, "act_population", reference)
    slow = task.evaluate_many(parts, 5)
    assert kernel_calls[0] == 60
    for a, b in zip(fast, slow, strict=True):
        assert np.array_equal(a, b)
