"""The genetic algorithm that evolves CoDi chromosomes (or any byte-segment genome).

A generation: evaluate everyone; keep the better half unchanged (truncation selection,
which is also the elitism); fill the other half with children of random pairs of the
kept half, cut by one-point crossover at the same segment position and mutated per
segment. Fitness is evaluated in fixed chunks through a ``concurrent.futures.Executor``;
each chunk's random stream depends only on (seed, generation, chunk), so the same seed
gives the same population in-process, on a process pool or on a Dask cluster. After every
generation the whole state is checkpointed atomically, and a resumed run continues to
exactly the result of an uninterrupted one.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import attrs
import numpy as np

from .checkpoint import load_checkpoint, save_checkpoint
from .chromosome import crossover_segments

CHECKPOINT_VERSION = 1


@runtime_checkable
class EvolutionTask(Protocol):
    """What the GA needs of a fitness task (tasks are picklable: they travel to workers)."""

    name: str

    @property
    def genome_length(self) -> int: ...

    def random_genomes(self, rng: np.random.Generator, n: int) -> np.ndarray: ...

    def mutate(self, genomes: np.ndarray, rate: float, rng: np.random.Generator) -> np.ndarray: ...

    def evaluate(self, genomes: np.ndarray, seed: int, stream: int) -> np.ndarray: ...

    def describe(self) -> dict[str, Any]: ...


def _differences(saved: dict[str, Any], given: dict[str, Any]) -> str:
    """Only what differs, e.g. ``steps = 400 (given: 50)``: the full dicts are unreadable."""
    keys = [k for k in {**saved, **given} if saved.get(k) != given.get(k)]
    return ", ".join(f"{k} = {saved.get(k)!r} (given: {given.get(k)!r})" for k in keys)


def _positive(instance: Any, attribute: attrs.Attribute, value: int) -> None:
    if value < 1:
        raise ValueError(f"{attribute.name} must be >= 1, got {value}")


@attrs.frozen
class GAConfig:
    population: int = attrs.field(default=40)
    generations: int = attrs.field(default=30, validator=_positive)
    seed: int = attrs.field(default=0, validator=attrs.validators.ge(0))
    mutation_rate: float = 0.01
    chunk: int = attrs.field(default=8, validator=_positive)

    def __attrs_post_init__(self) -> None:
        if self.population < 2:
            raise ValueError(f"population must be >= 2, got {self.population}")
        if not 0.0 <= self.mutation_rate <= 1.0:
            raise ValueError(f"mutation_rate must be in [0, 1], got {self.mutation_rate}")


@attrs.define
class Generation:
    index: int
    best: float
    mean: float
    seconds: float


@attrs.define
class EvolutionResult:
    task: str
    config: GAConfig
    best_genome: np.ndarray
    best_fitness: float
    population: np.ndarray
    fitness: np.ndarray
    history: list[Generation]
    evaluations: int
    seconds: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "task": self.task, "seed": self.config.seed,
            "population": self.config.population, "generations": self.config.generations,
            "mutation_rate": self.config.mutation_rate,
            "best_fitness": self.best_fitness,
            "best_per_generation": [g.best for g in self.history],
            "mean_per_generation": [g.mean for g in self.history],
            "evaluations": self.evaluations, "seconds": self.seconds,
        }


def _evaluate_chunk(task: EvolutionTask, genomes: np.ndarray, seed: int, stream: int) -> np.ndarray:
    return np.asarray(task.evaluate(genomes, seed, stream), dtype=float)


def evaluate_population(task: EvolutionTask, population: np.ndarray, generation_seed: int,
                        chunk: int, executor: cf.Executor) -> np.ndarray:
    futures = [executor.submit(_evaluate_chunk, task, population[i:i + chunk], generation_seed,
                               i // chunk)
               for i in range(0, len(population), chunk)]
    fitness = np.concatenate([f.result() for f in futures])
    if fitness.shape != (len(population),) or not np.all(np.isfinite(fitness)):
        raise ValueError(f"task '{task.name}' returned bad fitness values: {fitness[:8]}...")
    return fitness


def _generation_seed(seed: int, generation: int) -> int:
    return int(np.random.SeedSequence([seed, generation]).generate_state(1, np.uint64)[0] >> 1)


def next_population(population: np.ndarray, fitness: np.ndarray, task: EvolutionTask,
                    rate: float, rng: np.random.Generator) -> np.ndarray:
    """Truncation selection of the better half, one-point crossover, per-segment mutation."""
    p, length = population.shape
    order = np.argsort(-fitness, kind="stable")
    keep = population[order[: math.ceil(p / 2)]]
    n_children = p - len(keep)
    n_pairs = math.ceil(n_children / 2)
    pairs = rng.integers(0, len(keep), size=(n_pairs, 2))
    points = rng.integers(1, max(length, 2), size=n_pairs)
    c1, c2 = crossover_segments(keep[pairs[:, 0]], keep[pairs[:, 1]], points)
    children = np.concatenate([c1, c2])[:n_children]
    children = task.mutate(children, rate, rng)
    return np.concatenate([keep, children]).astype(population.dtype, copy=False)


class Evolution:
    """One evolutionary run, resumable from its checkpoint."""

    def __init__(self, task: EvolutionTask, config: GAConfig,
                 checkpoint: str | Path | None = None) -> None:
        self.task, self.config = task, config
        self.checkpoint = Path(checkpoint) if checkpoint else None
        self.rng = np.random.default_rng(np.random.SeedSequence([config.seed, 0xC0D1]))
        self.generation = 0
        self.population = task.random_genomes(self.rng, config.population)
        self.fitness: np.ndarray | None = None
        self.history: list[Generation] = []
        self.evaluations = 0
        self.seconds = 0.0
        self.extra: dict[str, Any] = {}  # e.g. the command that started the run

    # --- checkpoints --------------------------------------------------------------------
    def _meta(self) -> dict[str, Any]:
        return {"version": CHECKPOINT_VERSION, "task": self.task.name,
                "task_params": self.task.describe(), "config": attrs.asdict(self.config),
                "generation": self.generation, "rng": self.rng.bit_generator.state,
                "history": [attrs.asdict(g) for g in self.history],
                "evaluations": self.evaluations, "seconds": self.seconds,
                "extra": self.extra}

    def save(self) -> None:
        if self.checkpoint is not None:
            arrays = {"population": self.population}
            if self.fitness is not None:
                arrays["fitness"] = self.fitness
            save_checkpoint(self.checkpoint, arrays, self._meta())

    @classmethod
    def resume(cls, task: EvolutionTask, path: str | Path,
               config: GAConfig | None = None) -> Evolution:
        """Continue from a checkpoint; the task and GA settings must match the original."""
        arrays, meta = load_checkpoint(path)
        saved = GAConfig(**meta["config"])
        if config is not None and attrs.asdict(config) != attrs.asdict(saved):
            raise ValueError(f"checkpoint {path} was made with "
                             f"{_differences(attrs.asdict(saved), attrs.asdict(config))}")
        if meta["task"] != task.name:
            raise ValueError(f"checkpoint {path} is for task {meta['task']}, not {task.name}")
        params = _jsonable(task.describe())
        if meta["task_params"] != params:
            raise ValueError(f"checkpoint {path} was made with task parameters "
                             f"{_differences(meta['task_params'], params)}")
        evo = cls(task, saved, path)
        evo.population = arrays["population"]
        evo.fitness = arrays.get("fitness")
        evo.generation = meta["generation"]
        evo.rng.bit_generator.state = meta["rng"]
        evo.history = [Generation(**g) for g in meta["history"]]
        evo.evaluations, evo.seconds = meta["evaluations"], meta["seconds"]
        evo.extra = dict(meta.get("extra", {}))
        return evo

    # --- the loop -----------------------------------------------------------------------
    @property
    def done(self) -> bool:
        return self.generation >= self.config.generations

    def step(self, executor: cf.Executor) -> Generation:
        """Evaluate the current generation, record it, breed the next, checkpoint."""
        t0 = time.perf_counter()
        fitness = evaluate_population(self.task, self.population,
                                      _generation_seed(self.config.seed, self.generation),
                                      self.config.chunk, executor)
        self.evaluations += len(fitness)
        gen = Generation(self.generation, float(fitness.max()), float(fitness.mean()), 0.0)
        self.fitness = fitness
        self.generation += 1
        if not self.done:
            self.population = next_population(self.population, fitness, self.task,
                                              self.config.mutation_rate, self.rng)
            self.fitness = None
        gen.seconds = time.perf_counter() - t0
        self.seconds += gen.seconds
        self.history.append(gen)
        self.save()
        return gen

    def run(self, executor: cf.Executor,
            progress: Callable[[Generation], None] | None = None,
            stop_after: int | None = None) -> EvolutionResult | None:
        """Run to the end (or ``stop_after`` more generations, for tests of resuming)."""
        ran = 0
        while not self.done and (stop_after is None or ran < stop_after):
            gen = self.step(executor)
            ran += 1
            if progress:
                progress(gen)
        return self.result() if self.done else None

    def result(self) -> EvolutionResult:
        assert self.fitness is not None, "the final generation has not been evaluated"
        best = int(np.argmax(self.fitness))
        return EvolutionResult(self.task.name, self.config, self.population[best].copy(),
                               float(self.fitness[best]), self.population, self.fitness,
                               self.history, self.evaluations, self.seconds)


def _jsonable(value: Any) -> Any:
    return json.loads(json.dumps(value))
