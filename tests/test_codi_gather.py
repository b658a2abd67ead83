"""The gather engine and the compiled kernel follow the same rule as the bit-packed engine."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.plugins.codi import (
    INPUT,
    TYPE_NAMES,
    Grown,
    IOMapping,
    Network,
    grow,
    random_chromosomes,
)
from cambrain.plugins.codi.compiled import CompiledNetwork
from cambrain.plugins.codi.fused import FusedNetwork
from cambrain.plugins.codi.gather import COMPILED_MAX_POPULATION, GatherNetwork, network

spaces = st.sampled_from([(4, 4), (5, 6), (8, 8), (10, 9), (12, 12), (4, 5, 4), (6, 8, 6)])


def assert_same_state(a, b):
    assert (a.excitatory() == b.excitatory()).all()
    assert (a.inhibitory() == b.inhibitory()).all()
    assert (a.accumulators() == b.accumulators()).all()
    assert (a.fired() == b.fired()).all()


@settings(max_examples=60, deadline=None)
@given(space=spaces, density=st.floats(0.0, 0.4), seed=st.integers(0, 2**31),
       torus=st.booleans(), threshold=st.integers(1, 8), n_inputs=st.sampled_from([0, 1, 4, 8]),
       population=st.sampled_from([1, 2, 3, 5, 65]), rate=st.floats(0.0, 1.0))
def test_gather_equals_bit_packed_step_by_step(space, density, seed, torus, threshold,
                                               n_inputs, population, rate):
    rng = np.random.default_rng(seed)
    n_inputs = min(n_inputs, space[1])
    io = IOMapping.default(space, n_inputs=n_inputs) if n_inputs else None
    grown = grow(random_chromosomes(rng, population, space, density), io, torus=torus)
    packed, gather = Network(grown, threshold), GatherNetwork(grown, threshold)
    compiled, fused = CompiledNetwork(grown, threshold), FusedNetwork(grown, threshold)
    for n in (6, 1, 6, 3):  # several calls: state carries over between control steps
        spikes = rng.random((n, population, n_inputs)) < rate if io else None
        fired = gather.step(n, spikes)
        assert (packed.step(n, spikes) == fired).all()
        assert (compiled.step(n, spikes) == fired).all()
        assert (fused.step(n, spikes) == fired).all()
        assert_same_state(packed, gather)
        assert_same_state(compiled, gather)
        assert_same_state(fused, gather)
    for net in (packed, gather, compiled, fused):
        net.reset()
    assert_same_state(fused, gather)
    assert_same_state(packed, gather)
    assert_same_state(compiled, gather)
    assert not compiled.excitatory().any() and not compiled.accumulators().any()


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), torus=st.booleans(), threshold=st.integers(1, 4))
def test_gather_equals_bit_packed_on_arbitrary_hand_drawn_structures(seed, torus, threshold):
    """Cell types and gates that growth would never make, inputs replacing what the input
    cells carried, and a state set anywhere: still the same rule."""
    rng = np.random.default_rng(seed)
    space, P = (6, 7), 3
    io = IOMapping.default(space, n_inputs=4)
    ct = rng.integers(0, len(TYPE_NAMES), (P, *space)).astype(np.uint8)
    ct[(slice(None), *io.index(io.inputs))] = INPUT
    gate = rng.integers(0, 4, (P, *space)).astype(np.uint8)
    grown = Grown.from_arrays(ct, gate, rng.random((P, *space)) < 0.4, io, torus=torus)
    nets = Network(grown, threshold), GatherNetwork(grown, threshold), \
        CompiledNetwork(grown, threshold), FusedNetwork(grown, threshold)
    exc, inh = rng.random((2, P, *space)) < 0.3
    acc = rng.integers(-8, 8, (P, *space))
    for net in nets:
        net.set_state(excitatory=exc, inhibitory=inh, accumulators=acc)
    for k in range(5):
        spikes = rng.random((3, P, 4)) < 0.5
        fired = [net.step(3, spikes) for net in nets]
        for other in (0, 2, 3):
            assert (fired[other] == fired[1]).all()
            assert_same_state(nets[other], nets[1])
        if k == 2:  # a state set by hand between steps, again
            for net in nets:
                net.set_state(excitatory=inh, accumulators=-acc // 2)
    fired = [net.step(4) for net in nets]  # no inputs: the cells keep theirs
    for other in (0, 2, 3):
        assert (fired[other] == fired[1]).all()
        assert_same_state(nets[other], nets[1])


def test_set_state_is_read_back_and_checks_shapes():
    rng = np.random.default_rng(5)
    grown = grow(random_chromosomes(rng, 2, (10, 8), 0.2), IOMapping.default((10, 8)))
    exc = rng.random((2, 10, 8)) < 0.3
    acc = rng.integers(-8, 8, (2, 10, 8))
    for engine in (Network, GatherNetwork, CompiledNetwork, FusedNetwork):
        net = engine(grown)
        net.set_state(excitatory=exc, inhibitory=~exc, accumulators=acc)
        assert (net.excitatory() == exc).all() and (net.accumulators() == acc).all()
        assert (net.inhibitory() == ~exc).all()
        with pytest.raises(ValueError, match=r"excitatory must have shape \(2, 10, 8\)"):
            net.set_state(excitatory=exc.transpose(0, 2, 1))
        with pytest.raises(ValueError, match="accumulators must be in"):
            net.set_state(accumulators=np.full((2, 10, 8), 9))


def test_network_picks_the_faster_engine_for_the_population():
    rng = np.random.default_rng(0)
    fits = COMPILED_MAX_POPULATION
    assert isinstance(network(grow(random_chromosomes(rng, fits, (12, 12), 0.1))),
                      CompiledNetwork)
    assert isinstance(network(grow(random_chromosomes(rng, fits + 1, (12, 12), 0.1))),
                      FusedNetwork)
    for space in [(32, 32), (12, 12, 12), (24, 24, 24)]:  # one module: always compiled
        assert isinstance(network(grow(random_chromosomes(rng, 1, space, 0.1))),
                          CompiledNetwork)


def test_modules_without_inputs_and_bad_arguments():
    io = IOMapping.default((8, 8), n_inputs=0)
    grown = grow(random_chromosomes(np.random.default_rng(0), 1, (8, 8), 0.1), io)
    assert GatherNetwork(grown).step(5).shape == (5, 1, 2)
    assert (FusedNetwork(grown).step(5) == GatherNetwork(grown).step(5)).all()
    assert FusedNetwork(grown).step(0).shape == (0, 1, 2)
    assert (CompiledNetwork(grown).step(5) == GatherNetwork(grown).step(5)).all()
    assert CompiledNetwork(grown).step(0).shape == (0, 1, 2)
    grown = grow(random_chromosomes(np.random.default_rng(0), 1, (8, 8), 0.1),
                 IOMapping.default((8, 8)))
    with pytest.raises(ValueError, match="threshold"):
        GatherNetwork(grown, 0)
    for engine in (GatherNetwork, CompiledNetwork, FusedNetwork):
        with pytest.raises(ValueError, match="inputs must have shape"):
            engine(grown).step(3, np.zeros((3, 1, 7), bool))
    bare = grow(random_chromosomes(np.random.default_rng(0), 1, (8, 8), 0.1))
    for engine in (GatherNetwork, CompiledNetwork, FusedNetwork):
        with pytest.raises(ValueError, match="no input cells"):
            engine(bare).step(1, np.zeros((1, 1, 8), bool))


def test_hand_drawn_structures_must_make_the_input_cells_inputs():
    io = IOMapping.default((8, 8))
    with pytest.raises(ValueError, match="input cells must be INPUT cells"):
        Grown.from_arrays(np.zeros((8, 8), np.uint8), np.zeros((8, 8), np.uint8), io=io)


def test_the_fused_engine_keeps_its_arrays_apart_in_a_page():
    """The arrays the fused kernel walks at the same [word, cell] start at distinct places
    in a 4 KiB page (else loads wait on unrelated stores), through steps that end in either
    buffer, a state set by hand and a reset."""
    rng = np.random.default_rng(2)
    grown = grow(random_chromosomes(rng, 100, (32, 32), 0.2), IOMapping.default((32, 32)))
    net = FusedNetwork(grown)

    def starts() -> list[int]:
        arrays = (net._E, net._I, net._E2, net._I2, net._acc, net._cell_links,
                  net._neuron_links, net._neuron_sign)
        return [a.ctypes.data % 4096 for a in arrays]

    for change in (lambda: None, lambda: None,
                   lambda: net.set_state(excitatory=rng.random((100, 32, 32)) < 0.2),
                   net.reset):
        change()
        n = int(rng.integers(1, 4))
        net.step(n, rng.random((n, 100, net.n_inputs)) < 0.5)
        assert len(set(starts())) == 8


def test_accumulators_set_in_another_memory_order_are_stepped_in_place():
    """The compiled engines step flat views of the accumulators: a state set from an array
    in another memory order must still be the one they update."""
    rng = np.random.default_rng(0)
    space, P = (8, 8), 3
    grown = grow(random_chromosomes(rng, P, space, 0.4), IOMapping.default(space), torus=True)
    nets = [Network(grown), CompiledNetwork(grown), FusedNetwork(grown)]
    acc = np.ascontiguousarray(rng.integers(-8, 2, (*space, P))).transpose(2, 0, 1)
    for net in nets:
        net.set_state(accumulators=acc)
    for _ in range(3):
        spikes = rng.random((6, P, 8)) < 0.5
        fired = [net.step(6, spikes) for net in nets]
        for other in (1, 2):
            assert (fired[other] == fired[0]).all()
            assert_same_state(nets[other], nets[0])
