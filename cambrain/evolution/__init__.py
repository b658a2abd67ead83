"""Evolution of behaviour modules: the GA, the task contract, checkpoints, the fitness plot.

Public API (the CLI's ``cambrain evolve`` only parses and prints over it)::

    from cambrain.evolution import Evolution, GAConfig
    from cambrain.core.executors import make_executor

    task = default_registry().factory("tasks", "avoid_obstacle")(steps=300)
    evo = Evolution(task, GAConfig(population=40, generations=30, seed=0), "run.ckpt.npz")
    with make_executor(workers=2) as ex:
        result = evo.run(ex)          # or Evolution.resume(task, "run.ckpt.npz").run(ex)
    save_fitness_plot(result, "fitness.png")

Any object with the :class:`EvolutionTask` methods is a task; the CoDi plugin's are in
``cambrain.plugins.codi.tasks``.
"""

from .checkpoint import FORMAT, CheckpointError, load_checkpoint, save_checkpoint
from .ga import (
    MAX_GENERATIONS,
    MAX_POPULATION,
    MAX_SEED,
    Evolution,
    EvolutionResult,
    GAConfig,
    Generation,
    crossover_segments,
    evaluate_population,
    next_population,
    saved_config,
)
from .plot import fitness_figure, save_fitness_plot
from .task import BatchedTask, CheckedTask, EvolutionTask, SavesModules

__all__ = [
    "FORMAT", "MAX_GENERATIONS", "MAX_POPULATION", "MAX_SEED", "BatchedTask", "CheckedTask",
    "CheckpointError",
    "Evolution", "EvolutionResult", "EvolutionTask", "GAConfig", "Generation", "SavesModules",
    "crossover_segments", "evaluate_population", "fitness_figure", "load_checkpoint",
    "next_population", "save_checkpoint", "save_fitness_plot", "saved_config",
]
