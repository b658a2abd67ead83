"""CoDi signalling rules on hand-drawn structures, and batched properties.

The rule tests run on both engines, the bit-packed ``Network`` and the ``GatherNetwork``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.plugins.codi import (
    AXON,
    DENDRITE,
    NEURON,
    NO_GATE,
    GatherNetwork,
    Grown,
    IOMapping,
    Network,
    grow,
    random_chromosomes,
)
from cambrain.plugins.codi.directions import E, N, S, W

C = (2, 2)  # the neuron in the hand-drawn 5x5 spaces
engines = pytest.mark.parametrize("engine", [Network, GatherNetwork])


def drawn(cells: dict[tuple[int, int], tuple[int, int]], inhibitory=()) -> Grown:
    """A 5x5 structure from {cell: (type, gate)}."""
    ct = np.zeros((5, 5), np.uint8)
    gate = np.full((5, 5), NO_GATE, np.uint8)
    inh = np.zeros((5, 5), bool)
    for cell, (t, g) in cells.items():
        ct[cell], gate[cell] = t, g
    for cell in inhibitory:
        inh[cell] = True
    return Grown.from_arrays(ct, gate, inh)


def with_bits(*cells) -> np.ndarray:
    a = np.zeros((1, 5, 5), bool)
    for x, y in cells:
        a[0, x, y] = True
    return a


# neuron with four child dendrites, gates pointing back at it
STAR = {C: (NEURON, E), (2, 3): (DENDRITE, S), (2, 1): (DENDRITE, N),
        (1, 2): (DENDRITE, E), (3, 2): (DENDRITE, W)}


@engines
def test_excitatory_adds_one_and_inhibitory_subtracts_one(engine):
    net = engine(drawn(STAR))
    net.set_state(excitatory=with_bits((2, 3)))
    net.step()
    assert net.accumulators()[0][C] == 1
    net.set_state(inhibitory=with_bits((1, 2)))
    net.step()
    assert net.accumulators()[0][C] == 0
    net.set_state(excitatory=with_bits((2, 3)), inhibitory=with_bits((2, 1)))
    net.step()
    assert net.accumulators()[0][C] == 0
    assert not net.fired().any()


@engines
def test_neuron_fires_at_threshold_resets_and_the_spike_runs_down_its_axon(engine):
    cells = {C: (NEURON, E), (2, 3): (DENDRITE, S), (2, 1): (DENDRITE, N),
             (3, 2): (AXON, W), (4, 2): (AXON, W)}
    net = engine(drawn(cells), threshold=2)
    net.set_state(excitatory=with_bits((2, 3)))
    net.step()
    assert net.accumulators()[0][C] == 1 and not net.fired().any()  # below threshold
    net.set_state(excitatory=with_bits((2, 3)))
    net.step()
    assert net.fired()[0][C] and net.accumulators()[0][C] == 0  # reached 2: fire, reset
    net.step()
    e = net.excitatory()[0]
    assert e[3, 2] and not e[4, 2] and not e[C]
    net.step()
    e = net.excitatory()[0]
    assert e[4, 2] and not e[3, 2]
    assert not net.inhibitory().any()


@engines
def test_inputs_beyond_the_threshold_still_fire_once_and_reset_to_zero(engine):
    net = engine(drawn(STAR), threshold=2)
    net.set_state(excitatory=with_bits((2, 3), (2, 1), (1, 2)), accumulators=with_bits(C) * 1)
    net.step()
    assert net.fired()[0][C] and net.accumulators()[0][C] == 0


@engines
def test_an_inhibitory_neuron_spikes_on_the_inhibitory_channel(engine):
    cells = {C: (NEURON, E), (2, 3): (DENDRITE, S), (3, 2): (AXON, W)}
    net = engine(drawn(cells, inhibitory=[C, (3, 2)]), threshold=1)
    net.set_state(excitatory=with_bits((2, 3)))
    net.step()
    net.step()
    assert net.inhibitory()[0, 3, 2] and not net.excitatory().any()


@engines
def test_dendrite_ors_its_axon_contacts_and_passes_one_bit_to_its_neuron(engine):
    cells = {C: (NEURON, N), (1, 2): (DENDRITE, E), (0, 2): (AXON, S), (1, 1): (AXON, W),
             (1, 3): (AXON, W)}
    net = engine(drawn(cells))
    net.set_state(excitatory=with_bits((0, 2), (1, 1)))
    net.step()
    assert net.excitatory()[0, 1, 2]  # OR of two spikes is one spike
    net.step()
    assert net.accumulators()[0][C] == 1  # not 2
    net.set_state(excitatory=with_bits((1, 3)), inhibitory=with_bits((0, 2)))
    net.step()
    assert net.excitatory()[0, 1, 2] and net.inhibitory()[0, 1, 2]  # channels kept apart


@engines
def test_axons_do_not_feed_neurons_directly_and_blank_cells_pass_nothing(engine):
    cells = {C: (NEURON, E), (2, 3): (AXON, E), (0, 2): (AXON, S)}
    net = engine(drawn(cells))
    net.set_state(excitatory=with_bits((2, 3), (1, 2)))  # (1, 2) is blank
    net.step()
    assert net.accumulators()[0][C] == 0
    assert not net.excitatory()[0, 1, 2]  # a blank cell's bit does not survive a step


@engines
def test_accumulator_is_clamped_at_minus_eight(engine):
    net = engine(drawn(STAR))
    for _ in range(5):
        net.set_state(inhibitory=with_bits((2, 3), (2, 1), (1, 2), (3, 2)))
        net.step()
    assert net.accumulators()[0][C] == -8


spaces = st.sampled_from([(8, 8), (12, 10), (6, 8, 4)])


@engines
@settings(max_examples=15, deadline=None)
@given(space=spaces, density=st.floats(0.0, 0.3), seed=st.integers(0, 2**31), torus=st.booleans())
def test_signalling_without_input_stays_silent(engine, space, density, seed, torus):
    io = IOMapping.default(space)
    g = grow(random_chromosomes(np.random.default_rng(seed), 3, space, density), io, torus=torus)
    net = engine(g)
    out = net.step(30)
    assert not out.any()
    assert not net.excitatory().any() and not net.inhibitory().any()
    assert not net.accumulators().any()


def test_batched_signalling_across_word_boundaries_equals_each_alone():
    rng = np.random.default_rng(5)
    space = (10, 10)
    io = IOMapping.default(space)
    g = grow(random_chromosomes(rng, 70, space, 0.1), io)
    spikes = rng.random((25, 70, 8)) < 0.5
    out = Network(g).step(25, spikes)
    for i in (0, 1, 63, 64, 69):
        alone = Network(g.take([i])).step(25, spikes[:, [i]])
        assert (alone[:, 0] == out[:, i]).all()
