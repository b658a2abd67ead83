"""The GA's machinery on a task with a known optimum (no simulator needed)."""

from __future__ import annotations

import threading

import attrs
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cambrain.core.executors import InlineExecutor
from cambrain.evolution.checkpoint import CheckpointError, load_checkpoint
from cambrain.evolution.ga import Evolution, GAConfig, next_population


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


# --- checkpoint integrity -------------------------------------------------------------------
@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished run's checkpoint (with fitness), its bytes and what it loads as."""
    path = tmp_path_factory.mktemp("ck") / "done.npz"
    evolve(GAConfig(population=6, generations=3, seed=2), path)
    return path.read_bytes(), load_checkpoint(path)


def _same(loaded, expected):
    (a, m), (b, n) = loaded, expected
    assert m == n and a.keys() == b.keys()
    assert all(np.array_equal(a[k], b[k]) and a[k].dtype == b[k].dtype for k in a)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow,
          HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_a_damaged_checkpoint_is_refused_or_reads_back_unchanged(finished, tmp_path, data):
    """Any one byte changed, or the file cut anywhere: a CheckpointError, never another
    exception, and never different contents (a byte the zip reader ignores may change)."""
    raw, expected = finished
    at = data.draw(st.integers(0, len(raw) - 1))
    if data.draw(st.booleans()):
        bad = raw[:at] + bytes([raw[at] ^ data.draw(st.integers(1, 255))]) + raw[at + 1:]
    else:
        bad = raw[:at]
    path = tmp_path / "bad.npz"
    path.write_bytes(bad)
    try:
        loaded = load_checkpoint(path)
    except CheckpointError as exc:
        assert str(path) in str(exc)
    else:
        _same(loaded, expected)


def test_resume_rereads_a_finished_run_and_numpy_can_still_read_it(finished, tmp_path):
    raw, (arrays, _) = finished
    path = tmp_path / "done.npz"
    path.write_bytes(raw)
    evo = Evolution.resume(MatchBytes(), path)
    assert evo.done and np.array_equal(evo.result().fitness, arrays["fitness"])
    with np.load(path) as data:  # format 2 is still an .npz for a quick look
        assert np.array_equal(data["population"], arrays["population"])


def test_only_one_of_two_racing_runs_takes_a_checkpoint_name(tmp_path):
    """Two runs started at once on one checkpoint: the first save of each is exclusive, so
    exactly one wins and the other is told (FileExistsError), nothing is replaced."""
    path = tmp_path / "race.npz"
    runs = [Evolution(MatchBytes(), GAConfig(population=4, generations=2, seed=s), path)
            for s in (1, 2)]
    barrier, outcome = threading.Barrier(2), {}

    def start(evo):
        barrier.wait()
        try:
            evo.save(exclusive=True)
            outcome[evo.config.seed] = "won"
        except FileExistsError:
            outcome[evo.config.seed] = "refused"

    threads = [threading.Thread(target=start, args=(evo,)) for evo in runs]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(outcome.values()) == ["refused", "won"]
    winner = next(seed for seed, what in outcome.items() if what == "won")
    assert load_checkpoint(path)[1]["config"]["seed"] == winner
    assert [p.name for p in tmp_path.iterdir()] == ["race.npz"]  # no temporary file left
