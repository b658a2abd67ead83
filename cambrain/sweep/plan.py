"""A sweep described as data: a scenario, its seeds, a grid of swept keys, the steps.

:meth:`Sweep.jobs` expands the grid (every combination of values, each with every seed)
into the runs, in the order the results keep: combination-major in the grid's order, then
seed. Bad input fails there, before any run: each combination is built once.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import attrs

from cambrain.core.errors import CambrainError
from cambrain.core.run import build
from cambrain.core.scenario import Scenario, load_scenario

from .grid import Grid, GridValue, run_count

if TYPE_CHECKING:
    from cambrain.core.registry import Registry


def _grid(value: Any) -> Grid:
    items = value.items() if isinstance(value, Mapping) else value
    return tuple((str(key), tuple(GridValue.of(v) for v in values)) for key, values in items)


def _seeds(value: Sequence[int]) -> Sequence[int]:
    return value if isinstance(value, range) else tuple(int(s) for s in value)


@attrs.frozen
class Job:
    """One run of the sweep: the swept values (as labels), its seed and its scenario."""

    params: dict[str, str]
    seed: int
    scenario: Scenario

    @property
    def key(self) -> tuple[tuple[str, ...], int]:
        """What names the run in a results file: its values' labels and its seed."""
        return tuple(self.params.values()), self.seed


@attrs.frozen
class Sweep:
    """``scenario`` run once per seed and combination of ``grid`` values.

    ``grid``: swept key -> values, in order (a mapping or pairs; plain values become
    :class:`GridValue`); ``steps``: overrides ``scenario.max_steps`` for every run.
    """

    scenario: str | Path
    seeds: Sequence[int] = attrs.field(converter=_seeds)
    grid: Grid = attrs.field(default=(), converter=_grid)
    steps: int | None = None

    @classmethod
    def of(cls, scenario: str | Path, seeds: Sequence[int],
           grid: Mapping[str, Sequence[Any]] | None = None, steps: int | None = None) -> Sweep:
        return cls(scenario, seeds, grid or {}, steps)

    @property
    def keys(self) -> tuple[str, ...]:
        return tuple(k for k, _ in self.grid)

    def count(self) -> int:
        """The number of runs; CambrainError if there would be too many."""
        return run_count(self.seeds, self.grid)

    def check(self) -> None:
        """What needs no scenario: the grid's keys and the run count."""
        if len(set(self.keys)) != len(self.keys):
            raise CambrainError(f"sweep: a key is swept twice: {list(self.keys)}")
        if "scenario.seed" in self.keys:
            raise CambrainError("sweep sets scenario.seed itself; choose the seeds with "
                                "--seeds A:B")
        if self.steps is not None and "scenario.max_steps" in self.keys:
            raise CambrainError("--steps sets scenario.max_steps for every run: sweep "
                                "scenario.max_steps without --steps")
        self.count()

    def jobs(self, registry: Registry | None = None) -> list[Job]:
        """Every run, validated: each combination of values is loaded and built once."""
        from cambrain.core.registry import default_registry

        self.check()
        registry = default_registry() if registry is None else registry
        last = [] if self.steps is None else [f"scenario.max_steps={self.steps}"]  # wins
        combos = list(itertools.product(*[[(k, v) for v in vs] for k, vs in self.grid])) or [()]
        jobs = []
        for combo in combos:
            params = {k: value.label for k, value in combo}
            settings = [f"{k}={value.text}" for k, value in combo]
            scenario = load_scenario(self.scenario, [*settings, *last], registry=registry)
            build(scenario, registry)
            jobs += [Job(params, seed, scenario.with_overrides({"scenario.seed": seed}))
                     for seed in self.seeds]
        return jobs
