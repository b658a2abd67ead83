"""Sweeps: one scenario run over many seeds and combinations of parameter values.

The Python API under ``cambrain sweep`` (which only parses and prints over it)::

    from cambrain.sweep import Sweep, run_sweep, read_results

    sweep = Sweep.of("arenas/simple.toml", range(100),
                     {"arbiter.kind": ["masm", "priority"]}, steps=20_000)
    result = run_sweep(sweep, out="runs/simple.parquet", resume=True, workers=2)
    result.rows        # one dict per run, in order: swept values, seed, RunResult fields
    result.summary()   # per combination: runs, errors, alive, mean steps, ...
    read_results("runs/simple.parquet")   # the rows again, later

Runs go in-process (default), to a local process pool (``workers=N``) or to a Dask
scheduler (``dask="tcp://host:8786"``), through :mod:`cambrain.core.executors`.
"""

from .grid import MAX_RUNS, GridValue, parse_grid, parse_seeds, toml_text
from .plan import Job, Sweep
from .results import columns, flat_row, read_results, results_format, write_results
from .runner import NOT_RUN, SAVE_EVERY, UNFINISHED, SweepResult, one_run, run_sweep
from .summary import summarise

__all__ = [
    "MAX_RUNS", "NOT_RUN", "SAVE_EVERY", "UNFINISHED", "GridValue", "Job", "Sweep",
    "SweepResult", "columns", "flat_row", "one_run", "parse_grid", "parse_seeds",
    "read_results", "results_format", "run_sweep", "summarise", "toml_text", "write_results",
]
