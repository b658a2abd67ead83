"""A generation evaluated as one batch gives the fitness of its chunks evaluated one by one.

``CoDiTask.evaluate_many`` puts every robot of every chunk in one batched backend and every
module in one signalling engine; the GA gives each executor slot one group of chunks. The
chunk stays the unit of the random streams, so populations do not change (issue 11).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cambrain.core.executors import InlineExecutor, make_executor, parallelism
from cambrain.evolution.ga import Evolution, GAConfig, _even_groups, _groups
from cambrain.evolution.task import BatchedTask
from cambrain.plugins.codi.tasks import AvoidObstacle, FollowLight, RowBlocks

TASKS = {
    # the shipped avoider's settings (Bernoulli spikes, mirrored, motion noise), shorter
    "avoid, bernoulli, mirrored": AvoidObstacle(starts=3, steps=60, noise_translation=0.1,
                                                noise_rotation=0.05, mirror=True,
                                                coding="bernoulli"),
    "follow light": FollowLight(starts=2, steps=50),
}


@pytest.mark.parametrize("name", list(TASKS))
def test_evaluate_many_equals_each_chunk_alone(name):
    task = TASKS[name]
    genomes = task.random_genomes(np.random.default_rng(3), 11)
    parts = [(genomes[0:4], 0), (genomes[4:8], 1), (genomes[8:11], 2)]
    alone = [task.evaluate(g, 21, stream) for g, stream in parts]
    together = task.evaluate_many(parts, 21)
    assert [a.tolist() for a in alone] == [t.tolist() for t in together]
    assert np.concatenate(alone).std() > 0  # the chromosomes really differ


@pytest.mark.parametrize("name", list(TASKS))
def test_slices_of_chunks_have_the_fitness_they_have_in_the_whole_chunk(name):
    """What lets 2 workers share 5 chunks evenly: a chunk cut in two (and one cut in
    three) gives each individual its fitness in the whole chunk, bit for bit: its noise
    seeds and, with Bernoulli spikes, its rows of the chunk's stream."""
    task = TASKS[name]
    genomes = task.random_genomes(np.random.default_rng(3), 11)
    whole = np.concatenate(task.evaluate_many([(genomes[0:8], 0), (genomes[8:11], 1)], 21))
    cut = task.evaluate_many([(genomes[0:3], 0, 0, 8)], 21) + task.evaluate_many(
        [(genomes[3:8], 0, 3, 8), (genomes[8:9], 1, 0, 3)], 21) + task.evaluate_many(
        [(genomes[9:10], 1, 1, 3), (genomes[10:11], 1, 2, 3)], 21)
    assert np.array_equal(np.concatenate(cut), whole)
    with pytest.raises(ValueError, match=r"individuals 6..8 are not in a chunk of 8"):
        task.evaluate_many([(genomes[0:3], 0, 6, 8)], 21)


@given(st.integers(1, 60), st.integers(1, 9), st.integers(1, 8))
def test_even_groups_cover_the_population_in_order_with_sizes_one_apart(p, chunk, k):
    population = np.arange(p)[:, None]
    groups = _even_groups(population, chunk, min(k, p))
    sizes = [sum(len(part[0]) for part in g) for g in groups]
    assert max(sizes) - min(sizes) <= 1 and all(sizes)
    flat = [part for g in groups for part in g]
    assert np.array_equal(np.concatenate([part[0] for part in flat])[:, 0], np.arange(p))
    for part in flat:
        genomes, stream = part[:2]
        first, size = part[2:] if len(part) == 4 else (0, len(genomes))
        chunk_rows = np.arange(stream * chunk, min(p, (stream + 1) * chunk))
        assert size == len(chunk_rows) and (len(part) == 2) == (len(genomes) == size)
        assert np.array_equal(genomes[:, 0], chunk_rows[first:first + len(genomes)])


class ChunkByChunk:
    """A task that can only evaluate one chunk at a time (the GA's other path)."""

    def __init__(self, task):
        self.task, self.name = task, task.name

    @property
    def genome_length(self):
        return self.task.genome_length

    def random_genomes(self, rng, n):
        return self.task.random_genomes(rng, n)

    def mutate(self, genomes, rate, rng):
        return self.task.mutate(genomes, rate, rng)

    def evaluate(self, genomes, seed, stream):
        return self.task.evaluate(genomes, seed, stream)

    def describe(self):
        return self.task.describe()


class Counting(ChunkByChunk):
    def __init__(self, task):
        super().__init__(task)
        self.calls: list[list[int]] = []

    def evaluate_many(self, parts, seed):
        self.calls.append([stream for _, stream in parts])
        return self.task.evaluate_many(parts, seed)


CONFIG = GAConfig(population=10, generations=2, seed=5, chunk=3, mutation_rate=0.05)


def test_the_ga_batches_a_generation_and_keeps_its_population():
    task = TASKS["avoid, bernoulli, mirrored"]
    assert isinstance(task, BatchedTask) and not isinstance(ChunkByChunk(task), BatchedTask)
    counting = Counting(task)
    with InlineExecutor() as ex:
        reference = Evolution(ChunkByChunk(task), CONFIG).run(ex)
        batched = Evolution(counting, CONFIG).run(ex)
    assert counting.calls == [[0, 1, 2, 3], [0, 1, 2, 3]]  # one batch per generation
    assert np.array_equal(batched.population, reference.population)
    assert np.array_equal(batched.fitness, reference.fitness)
    with make_executor(workers=2) as pool:
        assert parallelism(pool) == 2
        pooled = Evolution(task, CONFIG).run(pool)  # 5 + 5 individuals, chunk 1 cut
    assert np.array_equal(pooled.population, reference.population)
    assert np.array_equal(pooled.fitness, reference.fitness)


def test_one_chunk_is_shared_by_two_workers():
    """A generation of one chunk still keeps both workers busy, with the in-process
    fitness values."""
    import cambrain.evolution.ga as ga

    task = TASKS["avoid, bernoulli, mirrored"]
    genomes = task.random_genomes(np.random.default_rng(6), 5)
    with InlineExecutor() as ex:
        alone = ga.evaluate_population(task, genomes, 4, 8, ex)
    with make_executor(workers=2) as pool:
        shared = ga.evaluate_population(task, genomes, 4, 8, pool)
    assert [[len(p[0]) for p in g] for g in ga._even_groups(genomes, 8, 2)] == [[2], [3]]
    assert np.array_equal(alone, shared)


def test_large_generations_are_split_into_bounded_batches(monkeypatch):
    """In-process, a generation beyond MAX_GROUP individuals is several batches (memory
    stays bounded), with the fitness of one batch."""
    import cambrain.evolution.ga as ga

    task = TASKS["follow light"]
    counting = Counting(task)
    genomes = task.random_genomes(np.random.default_rng(4), 10)
    with InlineExecutor() as ex:
        whole = ga.evaluate_population(counting, genomes, 3, 2, ex)
        monkeypatch.setattr(ga, "MAX_GROUP", 4)
        split = ga.evaluate_population(counting, genomes, 3, 2, ex)
    assert counting.calls == [[0, 1, 2, 3, 4], [0, 1], [2, 3], [4]]  # 3 batches of <= 4
    assert np.array_equal(whole, split)


def test_groups_are_consecutive_and_balanced():
    parts = list(range(7))
    assert _groups(parts, 1) == [parts]
    assert _groups(parts, 3) == [[0, 1, 2], [3, 4], [5, 6]]
    assert _groups(parts, 7) == [[p] for p in parts]


def test_row_blocks_draw_each_blocks_own_numbers():
    rngs = [np.random.default_rng(s) for s in (1, 2)]
    drawn = RowBlocks(rngs, [2, 3]).random((4, 5, 6))
    assert np.array_equal(drawn[:, :2], np.random.default_rng(1).random((4, 2, 6)))
    assert np.array_equal(drawn[:, 2:], np.random.default_rng(2).random((4, 3, 6)))
    with pytest.raises(ValueError, match="4 rows drawn, but the blocks have 5"):
        RowBlocks(rngs, [2, 3]).random((1, 4, 6))


@pytest.mark.parametrize("ahead", [1, 3, 32])
def test_row_blocks_drawn_ahead_hand_out_each_calls_numbers(ahead, monkeypatch):
    """Numbers drawn for several calls at once are what the calls would draw one by one,
    also when the budget (AHEAD_NUMBERS) allows fewer calls ahead than asked."""
    import cambrain.plugins.codi.tasks as tasks

    monkeypatch.setattr(tasks, "AHEAD_NUMBERS", 4 * 5 * 6 * 2)  # 2 calls' worth
    blocks = RowBlocks([np.random.default_rng(s) for s in (1, 2)], [2, 3], ahead=ahead)
    one, two = np.random.default_rng(1), np.random.default_rng(2)
    for _ in range(7):
        drawn = blocks.random((4, 5, 6))
        assert np.array_equal(drawn[:, :2], one.random((4, 2, 6)))
        assert np.array_equal(drawn[:, 2:], two.random((4, 3, 6)))
    if ahead > 1:  # numbers are still ahead: another shape would take them out of order
        with pytest.raises(ValueError, match="drawn ahead for shape"):
            blocks.random((3, 5, 6))
