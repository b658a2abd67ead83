"""``EvolutionTask``: what the GA needs of a fitness task, whoever provides it.

Tasks are registered with the core's ``cambrain_register_tasks`` hook and made by
``cambrain evolve TASK``; the GA (:mod:`.ga`) knows nothing else about them. A task is
picklable (it travels to pool and Dask workers) and deterministic: ``evaluate`` depends only
on the genomes, ``seed`` and ``stream``, so a fitness never depends on the executor.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class EvolutionTask(Protocol):
    """The required part: genomes are ``[n, genome_length]`` arrays of one integer dtype."""

    name: str

    @property
    def genome_length(self) -> int: ...

    def random_genomes(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` random genomes, from ``rng`` only."""
        ...

    def mutate(self, genomes: np.ndarray, rate: float, rng: np.random.Generator) -> np.ndarray:
        """Mutated copies, each gene redrawn with probability ``rate``, from ``rng`` only."""
        ...

    def evaluate(self, genomes: np.ndarray, seed: int, stream: int) -> np.ndarray:
        """Fitness ``[n]`` (finite floats, higher is better) of one chunk of genomes;
        ``seed`` is the generation's, ``stream`` the chunk's index."""
        ...

    def describe(self) -> dict[str, Any]:
        """The task's parameters as JSON values: a checkpoint made with others is refused."""
        ...


@runtime_checkable
class CheckedTask(Protocol):
    """Optional: build what an evaluation builds once, before the first generation, so a
    bad parameter is an error naming it (``ValueError`` whose text starts with the
    parameter's name), not a traceback in a worker."""

    def check(self, population: int) -> None: ...


@runtime_checkable
class BatchedTask(Protocol):
    """Optional: evaluate several chunks in one call, each exactly as ``evaluate`` would
    (``[evaluate(genomes, seed, stream) for genomes, stream in parts]``), so that the GA
    can give each worker one large batch instead of many small ones.

    A task whose ``splits_chunks`` attribute is true also takes slices of chunks, parts
    ``(genomes, stream, first, size)``: individuals ``first ..`` of the chunk of ``size``
    with that stream, each with the fitness it has in the whole chunk; the GA then gives
    every worker as many individuals (5 chunks on 2 workers are 3 + 2 otherwise)."""

    def evaluate_many(self, parts: Sequence[tuple[np.ndarray, int]],
                      seed: int) -> list[np.ndarray]: ...


@runtime_checkable
class SavesModules(Protocol):
    """Optional: write the best genome as a file the task's behaviour kind can run."""

    def save_module(self, genome: np.ndarray, path: str | Path, made: dict[str, Any]) -> Path: ...
