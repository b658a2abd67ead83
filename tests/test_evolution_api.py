"""``cambrain.evolution``, the GA's public module: the same seed gives the population and
fitness recorded before the GA left the codi plugin, a checkpoint written then resumes to
the same end, the task contract is a Protocol, and the fitness plot leaves the caller's
matplotlib backend alone."""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import numpy as np
import pytest

from cambrain.core.executors import InlineExecutor
from cambrain.evolution import (
    CheckedTask,
    Evolution,
    EvolutionTask,
    GAConfig,
    SavesModules,
    fitness_figure,
    save_fitness_plot,
)
from cambrain.plugins.codi.tasks import AvoidObstacle

DATA = Path(__file__).parent / "data"
#: ``AvoidObstacle(steps=40, starts=2)``, population 6, 3 generations, seed 5, run with
#: ``cambrain.plugins.codi.evolve`` before the move (commit ca9a823); the checkpoint in
#: tests/data was written by that run after its first generation.
RECORDED_POPULATION_SHA = "55512e57f6f56693c170b375dc27d2d9a391f49e305f968163499a6ea60e1f5c"
RECORDED_FITNESS = [-19.424761013316406, -19.365786901270774, -19.368548387096777,
                    -19.366190127077225, -19.366141251221897, -19.368939393939396]
RECORDED_HISTORY = [(-21.94395161290323, -21.94613473444119),
                    (-3.2203162464199964, -5.245677911386063),
                    (-19.365786901270774, -19.376727845653747)]


def recorded_task() -> AvoidObstacle:
    return AvoidObstacle(steps=40, starts=2)


def assert_recorded(result) -> None:
    assert hashlib.sha256(result.population.tobytes()).hexdigest() == RECORDED_POPULATION_SHA
    assert result.fitness.tolist() == RECORDED_FITNESS
    assert [(g.best, g.mean) for g in result.history] == RECORDED_HISTORY


def test_the_same_seed_gives_the_population_recorded_before_the_move():
    evo = Evolution(recorded_task(), GAConfig(population=6, generations=3, seed=5))
    assert_recorded(evo.run(InlineExecutor()))


def test_a_checkpoint_written_before_the_move_resumes_to_the_recorded_end(tmp_path):
    ckpt = tmp_path / "old.ckpt.npz"
    shutil.copy(DATA / "avoid-gen1-of-3.ckpt.npz", ckpt)
    evo = Evolution.resume(recorded_task(), ckpt)
    assert evo.generation == 1 and evo.extra["command"].startswith("recorded before")
    assert_recorded(evo.run(InlineExecutor()))


def test_the_codi_tasks_keep_the_task_contract():
    task = recorded_task()
    assert isinstance(task, EvolutionTask) and isinstance(task, CheckedTask)
    assert isinstance(task, SavesModules)
    described = task.describe()  # as before the move: older checkpoints still resume
    assert "backend" not in described and described["max_speed"] == 80.0
    assert AvoidObstacle(backend="other", max_speed=50).describe()["backend"] == "other"
    with pytest.raises(ValueError, match="backend 'other': unknown batched_backend kind"):
        AvoidObstacle(backend="other").check(4)


def test_the_fitness_plot_leaves_the_matplotlib_backend_alone(tmp_path):
    import matplotlib

    evo = Evolution(AvoidObstacle(steps=5, starts=1), GAConfig(population=4, generations=2))
    result = evo.run(InlineExecutor())
    before = matplotlib.get_backend()
    figure = fitness_figure(result)
    assert len(figure.axes) == 1 and len(figure.axes[0].lines) == 2
    path = save_fitness_plot(result, tmp_path / "sub" / "fitness.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert matplotlib.get_backend() == before
    assert "matplotlib.use(" not in Path(
        __import__("cambrain.evolution.plot", fromlist=["x"]).__file__).read_text()


def test_a_task_without_the_optional_methods_evolves():
    """Any object with the protocol's methods is a task (no CoDi, no simulator)."""
    class OnesCount:
        name = "ones"
        genome_length = 16

        def random_genomes(self, rng, n):
            return rng.integers(0, 2, (n, self.genome_length), dtype=np.uint8)

        def mutate(self, genomes, rate, rng):
            flip = rng.random(genomes.shape) < rate
            return np.where(flip, 1 - genomes, genomes).astype(np.uint8)

        def evaluate(self, genomes, seed, stream):
            return genomes.sum(axis=1).astype(float)

        def describe(self):
            return {}

    task = OnesCount()
    assert isinstance(task, EvolutionTask) and not isinstance(task, CheckedTask)
    result = Evolution(task, GAConfig(population=10, generations=15, mutation_rate=0.05)
                       ).run(InlineExecutor())
    assert result.history[-1].best >= result.history[0].best
