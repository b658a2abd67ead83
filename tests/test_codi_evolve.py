"""The GA's machinery on a task with a known optimum (no simulator needed)."""

from __future__ import annotations

import attrs
import numpy as np
import pytest

from cambrain.core.executors import InlineExecutor
from cambrain.plugins.codi.checkpoint import load_checkpoint
from cambrain.plugins.codi.evolve import Evolution, GAConfig, next_population


@attrs.frozen
class MatchBytes:
    """Fitness = fraction of segments equal to a target, minus a little seeded noise."""

    length: int = 32
    name: str = "match_bytes"

    @property
    def genome_length(self):
        return self.length

    def target(self):
        return (np.arange(self.length) * 37 % 4).astype(np.uint8)

    def random_genomes(self, rng, n):
        return rng.integers(0, 4, size=(n, self.length), dtype=np.uint8)

    def mutate(self, genomes, rate, rng):
        hit = rng.random(genomes.shape) < rate
        return np.where(hit, rng.integers(0, 4, size=genomes.shape, dtype=np.uint8), genomes)

    def evaluate(self, genomes, seed, stream):
        noise = np.random.default_rng([seed, stream]).random(len(genomes)) * 1e-3
        return (genomes == self.target()).mean(axis=1) - noise

    def describe(self):
        return {"length": self.length}


def evolve(config, checkpoint=None):
    evo = Evolution(MatchBytes(), config, checkpoint)
    with InlineExecutor() as ex:
        return evo.run(ex)


def test_fitness_improves_and_the_better_half_survives():
    result = evolve(GAConfig(population=40, generations=40, seed=1, mutation_rate=0.02))
    best = [g.best for g in result.history]
    assert best[-1] > best[0] + 0.3
    assert result.evaluations == 40 * 40


def test_next_population_keeps_the_better_half_unchanged():
    rng = np.random.default_rng(0)
    task = MatchBytes()
    pop = task.random_genomes(rng, 10)
    fitness = np.arange(10, dtype=float)
    new = next_population(pop, fitness, task, 0.0, rng)
    assert np.array_equal(new[:5], pop[[9, 8, 7, 6, 5]])
    # without mutation every child segment comes from one of its parents at the same place
    kept = pop[[9, 8, 7, 6, 5]]
    for child in new[5:]:
        assert all(child[j] in kept[:, j] for j in range(task.length))


def test_same_seed_same_population():
    a = evolve(GAConfig(population=12, generations=5, seed=3))
    b = evolve(GAConfig(population=12, generations=5, seed=3))
    c = evolve(GAConfig(population=12, generations=5, seed=4))
    assert np.array_equal(a.population, b.population)
    assert not np.array_equal(a.population, c.population)


def test_resume_reaches_the_uninterrupted_result(tmp_path):
    config = GAConfig(population=12, generations=8, seed=5, mutation_rate=0.05)
    full = evolve(config)
    ckpt = tmp_path / "run.ckpt.npz"
    first = Evolution(MatchBytes(), config, ckpt)
    with InlineExecutor() as ex:
        assert first.run(ex, stop_after=3) is None
    arrays, meta = load_checkpoint(ckpt)
    assert meta["generation"] == 3 and arrays["population"].shape == (12, 32)
    resumed = Evolution.resume(MatchBytes(), ckpt, config)
    with InlineExecutor() as ex:
        result = resumed.run(ex)
    assert np.array_equal(result.population, full.population)
    assert np.array_equal(result.fitness, full.fitness)
    assert [g.best for g in result.history] == [g.best for g in full.history]


def test_resume_refuses_a_different_config(tmp_path):
    ckpt = tmp_path / "c.npz"
    evo = Evolution(MatchBytes(), GAConfig(population=6, generations=3), ckpt)
    with InlineExecutor() as ex:
        evo.run(ex, stop_after=1)
    with pytest.raises(ValueError, match=r"made with population = 6 \(given: 8\)$"):
        Evolution.resume(MatchBytes(), ckpt, GAConfig(population=8, generations=3))
    with pytest.raises(ValueError, match=r"task parameters length = \d+ \(given: 16\)$"):
        Evolution.resume(MatchBytes(length=16), ckpt)


def test_checkpoint_is_replaced_atomically(tmp_path):
    ckpt = tmp_path / "a.npz"
    evo = Evolution(MatchBytes(), GAConfig(population=6, generations=4), ckpt)
    with InlineExecutor() as ex:
        evo.run(ex)
    assert [p.name for p in tmp_path.iterdir()] == ["a.npz"]  # no temporary files left


def test_bad_config_is_refused():
    with pytest.raises(ValueError, match="population"):
        GAConfig(population=1)
    with pytest.raises(ValueError, match="mutation_rate"):
        GAConfig(mutation_rate=2.0)
