"""A population's control step in one compiled call equals the array path, exactly.

``Controller.act_population`` (what an evolution's generation calls every step) takes raw
readings through the stimulus, the mirror's side test, the rate coding, the bit-packed
signalling and the speeds in one kernel call; ``Controller.act`` and ``Mirror.act`` are
the reference. Both run side by side from the same state, step after step, so the coding
phases, the CA state and the Bernoulli uniforms drawn must stay equal too.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.plugins.codi import Controller
from cambrain.plugins.codi.chromosome import Chromosome, random_segments
from cambrain.plugins.codi.fused import FusedNetwork
from cambrain.plugins.codi.growth import grow
from cambrain.plugins.codi.io_mapping import IOMapping
from cambrain.plugins.codi.mirror import Mirror
from cambrain.plugins.codi.tasks import AvoidObstacle
from cambrain.plugins.khepera.spec import khepera_spec

SPEC = khepera_spec()


def pair(population: int, coding: str, space: tuple[int, ...] = (12, 12),
         seed: int = 0) -> tuple[Controller, Controller]:
    """Two controllers of the same random population, their rngs seeded alike."""
    rng = np.random.default_rng(seed)
    genomes = random_segments(rng, (population, int(np.prod(space))), len(space), 0.06, 0.3)
    io = IOMapping.default(space, reading="ir", steps_per_action=12, coding=coding,
                           silent=1.0, busy=-1.0)
    made = []
    for _ in range(2):
        grown = grow(Chromosome.from_segments(genomes, space), io)
        ctl = Controller(grown, threshold=2, max_speed=SPEC.max_speed,
                         reading=SPEC.reading("ir"))
        ctl.reset(np.random.default_rng(seed + 1))
        made.append(ctl)
    return made[0], made[1]


def side_by_side(fast: Controller, ref: Controller, mirror: Mirror | None,
                 rows: np.ndarray) -> None:
    for values in rows:
        got = fast.act_population(values, mirror)
        want = ref.act(values) if mirror is None else mirror.act(ref, values)
        assert np.array_equal(got, want)
        assert np.array_equal(fast.last_counts, ref.last_counts)
        assert np.array_equal(fast._phase, ref._phase)


@settings(max_examples=12, deadline=None)
@given(st.sampled_from([13, 64, 65, 130]), st.sampled_from(["deterministic", "bernoulli"]),
       st.booleans(), st.integers(0, 2**16))
def test_act_population_equals_the_array_path(population, coding, mirrored, seed):
    fast, ref = pair(population, coding, seed=seed)
    assert isinstance(fast.network, FusedNetwork)  # beyond 12 modules: the packed engine
    mirror = Mirror(SPEC.reading("ir").poses) if mirrored else None
    rng = np.random.default_rng(seed)
    # obstacles near (high counts) and far (0) on either side, so the mirror flips some rows
    rows = rng.integers(0, 1024, (25, population, 8)) * (rng.random((25, population, 8)) < 0.5)
    side_by_side(fast, ref, mirror, rows)


def test_act_population_in_3d():
    fast, ref = pair(20, "deterministic", space=(8, 8, 6))
    rows = np.random.default_rng(3).integers(0, 1024, (15, 20, 8))
    side_by_side(fast, ref, Mirror(SPEC.reading("ir").poses), rows)


def test_paths_the_kernel_does_not_take_fall_back_to_the_array_path():
    # a few modules: the per-cell engine, which has no population kernel
    fast, ref = pair(5, "bernoulli")
    assert not isinstance(fast.network, FusedNetwork)
    rows = np.random.default_rng(4).integers(0, 1024, (10, 5, 8))
    side_by_side(fast, ref, Mirror(SPEC.reading("ir").poses), rows)
    # Bernoulli coding without an rng: act says what is wrong
    fast, _ = pair(20, "bernoulli")
    fast.reset(None)
    with pytest.raises(ValueError, match="needs a seeded rng"):
        fast.act_population(rows[0].repeat(4, axis=0))
    # a wrong shape: act says what is wrong
    with pytest.raises(ValueError, match="readings must have shape"):
        pair(20, "deterministic")[0].act_population(np.zeros((19, 8)))


def test_a_generation_evaluates_the_same_with_the_kernel(monkeypatch):
    """The evaluation a GA runs: fitness values equal whether the modules act by the
    kernel or by ``Mirror.act`` (the reference path, forced)."""
    task = AvoidObstacle(steps=60, starts=3, mirror=True, coding="bernoulli",
                         noise_translation=0.1, noise_rotation=0.05)
    genomes = task.random_genomes(np.random.default_rng(2), 30)
    parts = [(genomes[:16], 0), (genomes[16:], 1)]
    fast = task.evaluate_many(parts, 5)

    def reference(self, values, mirror=None):
        return self.act(values) if mirror is None else mirror.act(self, values)

    monkeypatch.setattr(Controller, "act_population", reference)
    slow = task.evaluate_many(parts, 5)
    for a, b in zip(fast, slow, strict=True):
        assert np.array_equal(a, b)
