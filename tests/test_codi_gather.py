"""The gather engine for small populations follows the same rule as the bit-packed one."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.plugins.codi import IOMapping, Network, grow, random_chromosomes
from cambrain.plugins.codi.gather import GATHER_MAX_CELLS, GatherNetwork, network

spaces = st.sampled_from([(8, 8), (10, 9), (12, 12), (5, 8, 4), (6, 8, 6)])


def assert_same_state(a, b):
    assert (a.excitatory() == b.excitatory()).all()
    assert (a.inhibitory() == b.inhibitory()).all()
    assert (a.accumulators() == b.accumulators()).all()


@settings(max_examples=60, deadline=None)
@given(space=spaces, density=st.floats(0.0, 0.4), seed=st.integers(0, 2**31),
       torus=st.booleans(), threshold=st.integers(1, 8), with_io=st.booleans(),
       population=st.integers(1, 5), rate=st.floats(0.0, 1.0))
def test_gather_equals_bit_packed_step_by_step(space, density, seed, torus, threshold,
                                               with_io, population, rate):
    rng = np.random.default_rng(seed)
    io = IOMapping.default(space) if with_io else None
    grown = grow(random_chromosomes(rng, population, space, density), io, torus=torus)
    packed, gather = Network(grown, threshold), GatherNetwork(grown, threshold)
    for _ in range(4):  # several calls: state carries over between control steps
        spikes = rng.random((6, population, 8)) < rate if with_io else None
        assert (packed.step(6, spikes) == gather.step(6, spikes)).all()
        assert_same_state(packed, gather)
    packed.reset(), gather.reset()
    assert_same_state(packed, gather)
    assert not gather.excitatory().any() and not gather.accumulators().any()


def test_set_state_is_read_back_and_drives_the_same_spikes():
    rng = np.random.default_rng(5)
    grown = grow(random_chromosomes(rng, 2, (10, 10), 0.2), IOMapping.default((10, 10)))
    nets = Network(grown), GatherNetwork(grown)
    exc = rng.random((2, 10, 10)) < 0.3
    acc = rng.integers(-8, 8, (2, 10, 10))
    for net in nets:
        net.set_state(excitatory=exc, inhibitory=~exc, accumulators=acc)
        assert (net.excitatory() == exc).all() and (net.accumulators() == acc).all()
    assert (nets[0].step(10) == nets[1].step(10)).all()
    assert_same_state(*nets)
    with pytest.raises(ValueError, match="accumulators must be in"):
        nets[1].set_state(accumulators=np.full((2, 10, 10), 9))


def test_network_picks_gather_for_small_populations_only():
    rng = np.random.default_rng(0)
    fits = GATHER_MAX_CELLS // 64
    small = grow(random_chromosomes(rng, fits, (8, 8), 0.1))
    large = grow(random_chromosomes(rng, fits + 1, (8, 8), 0.1))
    assert isinstance(network(small), GatherNetwork)
    assert isinstance(network(large), Network)
    assert isinstance(network(grow(random_chromosomes(rng, 1, (12, 12, 12), 0.1))),
                      GatherNetwork)  # one behaviour module of the usual sizes


def test_bad_threshold_and_inputs_are_refused():
    grown = grow(random_chromosomes(np.random.default_rng(0), 1, (8, 8), 0.1),
                 IOMapping.default((8, 8)))
    with pytest.raises(ValueError, match="threshold"):
        GatherNetwork(grown, 0)
    with pytest.raises(ValueError, match="inputs must have shape"):
        GatherNetwork(grown).step(3, np.zeros((3, 1, 7), bool))
    bare = grow(random_chromosomes(np.random.default_rng(0), 1, (8, 8), 0.1))
    with pytest.raises(ValueError, match="no input cells"):
        GatherNetwork(bare).step(1, np.zeros((1, 1, 8), bool))
