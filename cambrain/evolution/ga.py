"""The genetic algorithm that evolves CoDi chromosomes, or any genome of byte segments.

A generation: evaluate everyone; keep the better half unchanged (truncation selection,
which is also the elitism); fill the other half with children of random pairs of the
kept half, cut by one-point crossover at the same segment position and mutated per
segment. Fitness is evaluated in fixed chunks through a ``concurrent.futures.Executor``;
each chunk's random stream depends only on (seed, generation, chunk), so the same seed
gives the same population in-process, on a process pool or on a Dask cluster, whether a
task evaluates each chunk alone or many chunks in one batch. After every
generation the whole state is checkpointed atomically, and a resumed run continues to
exactly the result of an uninterrupted one.
"""

from __future__ import annotations

import concurrent.futures as cf
import itertools
import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import attrs
import numpy as np

from cambrain.core.executors import parallelism

from .checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from .task import BatchedTask, EvolutionTask


def _differences(saved: dict[str, Any], given: dict[str, Any]) -> str:
    """Only what differs, e.g. ``steps = 400 (given: 50)``: the full dicts are unreadable."""
    keys = [k for k in {**saved, **given} if saved.get(k) != given.get(k)]
    return ", ".join(f"{k} = {saved.get(k)!r} (given: {given.get(k)!r})" for k in keys)


def _positive(instance: Any, attribute: attrs.Attribute, value: int) -> None:
    if value < 1:
        raise ValueError(f"{attribute.name} must be >= 1, got {value}")


#: Bounds that keep one run's memory and checkpoint small: a population of 10,000 modules of
#: the largest module file allows (16,384 cells) is 164 MB of genomes.
MAX_POPULATION = 10_000
#: Individuals evaluated in one batch at most (a batch holds every robot's noise block and
#: signalling state: 320 individuals x 6 starts raise the peak by about 95 MiB).
MAX_GROUP = 320
MAX_GENERATIONS = 1_000_000
#: Seeds are what a scenario's ``scenario.seed`` allows (the module file records it).
MAX_SEED = 2**63 - 1


def _seed(instance: Any, attribute: attrs.Attribute, value: int) -> None:
    if not 0 <= value <= MAX_SEED:
        raise ValueError(f"seed must be in 0..{MAX_SEED} (2^63 - 1), got {value}")


@attrs.frozen
class GAConfig:
    population: int = attrs.field(default=40)
    generations: int = attrs.field(default=30, validator=_positive)
    seed: int = attrs.field(default=0, validator=_seed)
    mutation_rate: float = 0.01
    chunk: int = attrs.field(default=8, validator=_positive)

    def __attrs_post_init__(self) -> None:
        if not 2 <= self.population <= MAX_POPULATION:
            raise ValueError(f"population must be in 2..{MAX_POPULATION:,}, got "
                             f"{self.population:,}")
        if self.generations > MAX_GENERATIONS:
            raise ValueError(f"generations must be in 1..{MAX_GENERATIONS:,}, got "
                             f"{self.generations:,}")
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


def _evaluate_group(task: BatchedTask, parts: list[tuple[np.ndarray, int]],
                    seed: int) -> list[np.ndarray]:
    results = task.evaluate_many(parts, seed)
    if len(results) != len(parts):
        raise ValueError(f"task '{task.name}': evaluate_many returned {len(results)} results "
                         f"for {len(parts)} chunks")
    return [np.asarray(r, dtype=float) for r in results]


def _groups(parts: list[Any], k: int) -> list[list[Any]]:
    """``parts`` in ``k`` consecutive groups whose sizes differ by at most one."""
    size, extra = divmod(len(parts), k)
    bounds = np.cumsum([0] + [size + (i < extra) for i in range(k)])
    return [parts[a:b] for a, b in itertools.pairwise(bounds.tolist())]


def _even_groups(population: np.ndarray, chunk: int, k: int) -> list[list[tuple]]:
    """``population`` in ``k`` consecutive groups whose numbers of individuals differ by at
    most one, cut across chunks where need be: a whole chunk is ``(genomes, stream)``, a
    slice of one ``(genomes, stream, first, size)`` (what a task that ``splits_chunks``
    takes). 5 chunks of 8 on 2 workers are then 20 + 20 individuals, not 24 + 16."""
    p = len(population)
    groups = []
    for a, b in itertools.pairwise([p * i // k for i in range(k + 1)]):
        parts, i = [], a
        while i < b:
            stream, first = divmod(i, chunk)
            size = min(chunk, p - stream * chunk)
            end = min(b, stream * chunk + size)
            whole = first == 0 and end - i == size
            parts.append((population[i:end], stream) if whole
                         else (population[i:end], stream, first, size))
            i = end
        groups.append(parts)
    return groups


def evaluate_population(task: EvolutionTask, population: np.ndarray, generation_seed: int,
                        chunk: int, executor: cf.Executor) -> np.ndarray:
    """Fitness of ``population``, evaluated in chunks of ``chunk`` individuals (the unit of
    the random streams: the result depends on it, not on the executor). A task that can
    batch chunks (:class:`BatchedTask`) gets one group per call the executor runs at once
    (one batch in-process, one per worker): as many individuals each where the task
    ``splits_chunks``, else consecutive whole chunks; other tasks one call a chunk."""
    parts = [(population[i:i + chunk], i // chunk) for i in range(0, len(population), chunk)]
    slots = parallelism(executor) if isinstance(task, BatchedTask) else None
    if slots:  # a group per slot, none beyond MAX_GROUP individuals, none empty
        splits = getattr(task, "splits_chunks", False)
        k = min(len(population) if splits else len(parts),
                max(slots, math.ceil(len(population) / MAX_GROUP)))
        groups = _even_groups(population, chunk, k) if splits else _groups(parts, k)
        futures = [executor.submit(_evaluate_group, task, group, generation_seed)
                   for group in groups]
        results = [r for f in futures for r in f.result()]
    else:
        futures = [executor.submit(_evaluate_chunk, task, genomes, generation_seed, stream)
                   for genomes, stream in parts]
        results = [f.result() for f in futures]
    fitness = np.concatenate(results)
    if fitness.shape != (len(population),) or not np.all(np.isfinite(fitness)):
        raise ValueError(f"task '{task.name}' returned bad fitness values: {fitness[:8]}...")
    return fitness


def crossover_segments(a: np.ndarray, b: np.ndarray,
                       points: int | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One-point crossover of rows ``a[i]``, ``b[i]`` (genomes ``[pairs, n]``) at
    ``points[i]``: child 1 is ``a`` before the cut and ``b`` after it, child 2 the converse."""
    pts = np.broadcast_to(np.asarray(points, dtype=np.intp), (len(a),))
    take_a = np.arange(a.shape[1])[None, :] < pts[:, None]
    return np.where(take_a, a, b), np.where(take_a, b, a)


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
        return {"task": self.task.name,
                "task_params": _jsonable(self.task.describe()),
                "config": attrs.asdict(self.config),
                "generation": self.generation, "rng": self.rng.bit_generator.state,
                "history": [attrs.asdict(g) for g in self.history],
                "evaluations": self.evaluations, "seconds": self.seconds,
                "extra": self.extra}

    def save(self, *, exclusive: bool = False) -> None:
        """Checkpoint the state; ``exclusive``: refuse (``FileExistsError``) to replace a
        file already there, e.g. another run's, when a run starts."""
        if self.checkpoint is not None:
            arrays = {"population": self.population}
            if self.fitness is not None:
                arrays["fitness"] = self.fitness
            save_checkpoint(self.checkpoint, arrays, self._meta(), exclusive=exclusive)

    @classmethod
    def resume(cls, task: EvolutionTask, path: str | Path,
               config: GAConfig | None = None) -> Evolution:
        """Continue from a checkpoint. The task and GA settings must match the original,
        and the checkpoint's contents must agree with its settings (shapes, history,
        counts): a :class:`CheckpointError` says which file and what disagrees."""
        arrays, meta = load_checkpoint(path)
        saved = saved_config(meta, path)
        if config is not None and attrs.asdict(config) != attrs.asdict(saved):
            raise CheckpointError(path, "was made with "
                                  f"{_differences(attrs.asdict(saved), attrs.asdict(config))}")
        name = _field(meta, "task", str, path)
        if name != task.name:
            raise CheckpointError(path, f"is for task {name}, not {task.name}")
        params = _jsonable(task.describe())
        saved_params = _field(meta, "task_params", dict, path)
        if saved_params != params:
            raise CheckpointError(path, "was made with task parameters "
                                  f"{_differences(saved_params, params)}")
        evo = cls(task, saved, path)
        _restore(evo, arrays, meta, Path(path))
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


# --- reading a checkpoint's contents back, trusting nothing ---------------------------------
_NUMBER = (int, float)


def _field(meta: dict[str, Any], key: str, kind: type | tuple[type, ...], path: str | Path,
           where: str = "") -> Any:
    """``meta[key]``, which must be of ``kind`` (``True`` is not an int here); ``where``
    prefixes the key in messages, e.g. ``config.``."""
    if key not in meta:
        raise CheckpointError(path, f"meta.json has no '{where}{key}'")
    value = meta[key]
    if isinstance(value, bool) or not isinstance(value, kind):
        names = " or ".join(k.__name__ for k in (kind if isinstance(kind, tuple) else (kind,)))
        raise CheckpointError(path, f"meta.json '{where}{key}' must be {names}, "
                                    f"got {type(value).__name__}")
    if isinstance(value, float) and not math.isfinite(value):
        raise CheckpointError(path, f"meta.json '{where}{key}' must be finite, got {value}")
    return value


def saved_config(meta: dict[str, Any], path: str | Path) -> GAConfig:
    """The GA settings a checkpoint was made with, checked field by field."""
    raw = _field(meta, "config", dict, path)
    fields = {f.name: (_NUMBER if f.name == "mutation_rate" else int)
              for f in attrs.fields(GAConfig)}
    if set(raw) != set(fields):
        raise CheckpointError(path, f"meta.json 'config' must hold exactly {sorted(fields)}")
    values = {k: _field(raw, k, kind, path, "config.") for k, kind in fields.items()}
    try:
        return GAConfig(**values)
    except ValueError as exc:
        raise CheckpointError(path, f"meta.json 'config': {exc}") from None


def _restore(evo: Evolution, arrays: dict[str, np.ndarray], meta: dict[str, Any],
             path: Path) -> None:
    """Put a checkpoint's state into a fresh ``evo`` (built with its settings), refusing
    anything that disagrees with those settings."""
    config = evo.config
    generation = _field(meta, "generation", int, path)
    if not 0 <= generation <= config.generations:
        raise CheckpointError(path, f"generation {generation} is outside 0..{config.generations}")
    evo.generation = generation
    evo.history = _history(_field(meta, "history", list, path), generation, path)
    evo.evaluations = _field(meta, "evaluations", int, path)
    if evo.evaluations != generation * config.population:
        raise CheckpointError(path, f"{evo.evaluations} evaluations do not make {generation} "
                                    f"generations of {config.population}")
    evo.seconds = float(_field(meta, "seconds", _NUMBER, path))
    evo.population = _population(arrays, evo.population, path)
    evo.fitness = _fitness(arrays, evo, path)
    try:
        evo.rng.bit_generator.state = _field(meta, "rng", dict, path)
    except (TypeError, ValueError, KeyError, OverflowError):
        raise CheckpointError(path, "meta.json 'rng' is not a random generator's state") from None
    evo.extra = dict(_field(meta, "extra", dict, path))
    if not isinstance(evo.extra.get("command", ""), str):
        raise CheckpointError(path, "meta.json 'extra.command' must be a string")


def _history(raw: list[Any], generation: int, path: Path) -> list[Generation]:
    if len(raw) != generation:
        raise CheckpointError(path, f"history has {len(raw)} entries for {generation} "
                                    "finished generations")
    keys = [f.name for f in attrs.fields(Generation)]
    history = []
    for i, entry in enumerate(raw):
        if not isinstance(entry, dict) or set(entry) != set(keys):
            raise CheckpointError(path, f"history[{i}] must hold exactly {keys}")
        values = {k: _field(entry, k, int if k == "index" else _NUMBER, path, f"history[{i}].")
                  for k in keys}
        if values["index"] != i:
            raise CheckpointError(path, f"history[{i}] is numbered {values['index']}")
        history.append(Generation(**values))
    return history


def _population(arrays: dict[str, np.ndarray], fresh: np.ndarray, path: Path) -> np.ndarray:
    """The saved population, which must have the shape and type the settings give."""
    saved = arrays["population"]
    if saved.shape != fresh.shape or saved.dtype != fresh.dtype:
        raise CheckpointError(path, f"population is {saved.shape} of {saved.dtype}; the "
                                    f"settings make {fresh.shape} of {fresh.dtype}")
    return saved


def _fitness(arrays: dict[str, np.ndarray], evo: Evolution, path: Path) -> np.ndarray | None:
    """Saved only with the last generation, and then it must be the history's last entry."""
    fitness = arrays.get("fitness")
    if not evo.done:
        if fitness is not None:
            raise CheckpointError(path, "holds fitness values before the last generation")
        return None
    shape = (evo.config.population,)
    if fitness is None or fitness.shape != shape or fitness.dtype != np.float64:
        raise CheckpointError(path, f"a finished run needs fitness of shape {shape}, float64")
    last = evo.history[-1]
    if not np.all(np.isfinite(fitness)) or (last.best, last.mean) != (
            float(fitness.max()), float(fitness.mean())):
        raise CheckpointError(path, "fitness does not match the history's last generation")
    return fitness
