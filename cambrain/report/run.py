"""The report's compute phase: run every cell that has no results yet.

Each cell's runs go through :func:`~cambrain.report.sweep.sweep_cell` into
``<results>/<cell>.csv``; ``<cell>.json`` beside it says what was run (scenario,
overrides, seeds, steps) and what it cost (wall and CPU seconds), and is written last, so
a cell counts as done only when its file says it was run with the same settings. A
restarted report skips the cells that are done. The ``[detail]`` conditions are run again
in this process with :class:`~cambrain.report.observe.SelectionStats` and, for one seed,
:class:`~cambrain.report.observe.PathRecorder` (``<condition>.detail.json`` and
``<condition>.path.npz``).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from cambrain.core import load_scenario, run_scenario
from cambrain.core.atomic import atomic_open
from cambrain.core.executors import make_executor

from .cells import Cell, Detail, ReportSpec
from .observe import PathRecorder, SelectionStats
from .sweep import sweep_cell


def default_results(spec: ReportSpec) -> Path:
    """Where a spec's results go unless told: one folder per seeds x steps, so that a quick
    look never mixes with (or passes for) the full report."""
    return Path("runs/report") / f"seeds{spec.seeds}-steps{spec.steps}"


def seeds_of(spec: ReportSpec) -> range:
    return range(1, spec.seeds + 1)


def settings_of(spec: ReportSpec, scenario: str, sets: tuple[str, ...]) -> dict[str, Any]:
    """What a cell's ``.json`` must record for its results to count as this cell's."""
    return {"scenario": scenario, "sets": list(sets), "seeds": [1, spec.seeds],
            "steps": spec.steps}


def is_done(meta: Path, settings: dict[str, Any]) -> bool:
    """Whether ``meta`` exists and records a run with exactly these settings."""
    try:
        recorded = json.loads(meta.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return all(recorded.get(k) == v for k, v in settings.items())


def _write_json(path: Path, data: Any) -> None:
    with atomic_open(path, "w") as f:
        json.dump(data, f, indent=1)


def run_cells(spec: ReportSpec, results: Path, workers: int | None = None,
              say: Callable[[str], None] = print) -> dict[str, int]:
    """Run what is not done yet; returns how many cells were run and skipped."""
    results.mkdir(parents=True, exist_ok=True)
    ran = skipped = 0
    for cell in spec.cells:
        settings = settings_of(spec, cell.scenario, cell.sets)
        meta = results / f"{cell.id}.json"
        if is_done(meta, settings):
            skipped += 1
            continue
        say(f"run {cell.id}: {spec.seeds} seeds x {spec.steps} steps")
        wall = time.perf_counter()
        rows, cpu, resumed = sweep_cell(cell.scenario, cell.sets, seeds_of(spec),
                                        spec.steps, results / f"{cell.id}.csv", workers)
        _write_json(meta, {**settings, "id": cell.id, "group": cell.group,
                           "labels": dict(cell.labels), "runs": len(rows),
                           **_cost(wall, cpu), "untimed_runs": resumed})
        ran += 1
    for key, _, _ in spec.detail_keys():
        cell_id = spec.detail_cell(key)
        if cell_id not in {c.id for c in spec.cells}:
            continue
        if run_detail(spec, spec.cell(cell_id), key, results, workers, say):
            ran += 1
        else:
            skipped += 1
    return {"ran": ran, "skipped": skipped}


def _cost(wall_start: float, cpu: float) -> dict[str, float]:
    """A result file's cost: wall seconds since ``wall_start``; ``run_cpu_seconds``, the
    runs' own CPU time summed (``getrusage`` of this process and its children would miss
    a pool's workers, which are the forkserver's children; files from before this was
    measured have a ``cpu_seconds`` that is not the runs' and is not shown). A cell's
    ``untimed_runs`` are rows resumed from an interrupted run, not in either figure."""
    return {"wall_seconds": round(time.perf_counter() - wall_start, 3),
            "run_cpu_seconds": round(cpu, 3)}


def run_detail(spec: ReportSpec, cell: Cell, condition: str, results: Path,
               workers: int | None, say: Callable[[str], None] = print) -> bool:
    """The per-step statistics of ``cell`` (every seed) and the trajectory of one seed;
    False if they are done already."""
    settings = {**settings_of(spec, cell.scenario, cell.sets),
                "detail": [spec.detail.behaviour, spec.detail.rival, spec.detail.battery_bins,
                           spec.detail.trajectory_seed]}
    meta = results / f"{condition}.detail.json"
    if is_done(meta, settings):
        return False
    say(f"run {condition} detail: {spec.seeds} seeds x {spec.steps} steps, with statistics")
    path_seed = spec.detail.trajectory_seed
    wall = time.perf_counter()
    with make_executor(workers if workers and workers > 1 else None) as ex:
        futures = [ex.submit(detail_run, cell.scenario, cell.sets, seed, spec.steps,
                             spec.detail, seed == path_seed) for seed in seeds_of(spec)]
        runs = [f.result() for f in futures]
    extra = []  # a run beside the sweep's: the trajectory seed is outside them
    if path_seed not in seeds_of(spec):
        runs_path = detail_run(cell.scenario, cell.sets, path_seed, spec.steps, spec.detail,
                               True)
        extra.append(runs_path)
    else:
        runs_path = next(r for r in runs if r["seed"] == path_seed)
    poses = runs_path.pop("path")
    with atomic_open(results / f"{condition}.path.npz", "wb") as f:
        np.savez_compressed(f, poses=poses["poses"], start=poses["start"],
                            seed=path_seed, steps=runs_path["steps"],
                            stop_reason=runs_path["stop_reason"])
    cpu = sum(r.pop("cpu_seconds") for r in (*runs, *extra))
    for r in runs:
        r.pop("path", None)
    _write_json(meta, {**settings, "id": f"{condition}.detail", "cell": cell.id,
                       "runs": runs, **_cost(wall, cpu)})
    return True


def detail_run(scenario: str, sets: tuple[str, ...], seed: int, steps: int, detail: Detail,
               keep_path: bool) -> dict[str, Any]:
    """One run with the statistics observer (and the path recorder); plain data back,
    with the CPU seconds it took in the process that ran it."""
    cpu = time.process_time()
    sc = load_scenario(scenario, [*sets, f"scenario.seed={seed}"])
    stats = SelectionStats(detail.battery_bins, detail.behaviour, detail.rival)
    observers: list[object] = [stats]
    path = PathRecorder() if keep_path else None
    if path is not None:
        observers.append(path)
    result = run_scenario(sc, observers, max_steps=steps)
    out: dict[str, Any] = {"seed": seed, "steps": result.steps,
                           "stop_reason": result.stop_reason, "error": result.error,
                           "stats": stats.to_dict(), "cpu_seconds": time.process_time() - cpu}
    if path is not None:
        out["path"] = {"poses": path.poses, "start": np.asarray(path.start, dtype=float)}
    return out

