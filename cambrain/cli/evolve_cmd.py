"""``cambrain evolve TASK``: evolve a CoDi module for a fitness task, checkpointed."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import Any

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from cambrain.core import CambrainError, ScenarioError, default_registry
from cambrain.core.factories import accepted_parameters, instantiate
from cambrain.core.scenario import parse_override

from .output import check_plot_path, console, err_console, print_json


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("evolve", help="evolve a CoDi module for a fitness task")
    p.add_argument("task", help="a registered task, e.g. avoid_obstacle or follow_light")
    p.add_argument("--population", type=int, help="default 40")
    p.add_argument("--generations", type=int, help="default 30")
    p.add_argument("--seed", type=int, help="default 0")
    p.add_argument("--mutation", type=float, help="per-segment mutation rate (default 0.01)")
    p.add_argument("--chunk", type=int,
                   help="individuals per evaluation job, default 8 (part of the result)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="evaluate on a local pool of N processes")
    where.add_argument("--dask", metavar="ADDRESS", help="evaluate on a Dask cluster")
    p.add_argument("--param", dest="params", action="append", default=[], metavar="KEY=VALUE",
                   help="a task parameter, e.g. --param steps=400")
    p.add_argument("--out", help="module file to write (default runs/<task>-seed<N>.json)")
    p.add_argument("--checkpoint", help="checkpoint file (default runs/<task>-seed<N>.ckpt.npz)")
    p.add_argument("--resume", metavar="CHECKPOINT", help="continue an interrupted run")
    p.add_argument("--plot", metavar="PNG", help="save the fitness curve")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


GA_FLAGS = {"population": "population", "generations": "generations", "seed": "seed",
            "mutation": "mutation_rate", "chunk": "chunk"}


def make_task(name: str, params: dict[str, Any]) -> Any:
    factory = default_registry().factory("tasks", name)  # a PluginError names the known ones
    try:
        return instantiate(factory, params, name)
    except ScenarioError as exc:  # name the flag, not a scenario key: there is no scenario
        param = (exc.key or "").partition(".")[2]
        where = f"--param {param}: " if param else ""
        raise CambrainError(f"evolve {name}: {where}{exc.detail}") from None


def _given(args: argparse.Namespace) -> dict[str, Any]:
    return {field: getattr(args, flag) for flag, field in GA_FLAGS.items()
            if getattr(args, flag) is not None}


def _start(args: argparse.Namespace) -> tuple[Any, Any]:
    """A new run, or one resumed from its checkpoint (whose settings win; flags that
    contradict them are an error)."""
    from cambrain.plugins.codi.checkpoint import load_checkpoint
    from cambrain.plugins.codi.evolve import GAConfig

    params = dict(parse_override(p) for p in args.params)
    if not args.resume:
        try:
            config = GAConfig(**_given(args))
        except ValueError as exc:
            raise CambrainError(f"evolve: {exc}") from None
        return make_task(args.task, params), config
    if not Path(args.resume).exists():
        raise CambrainError(f"--resume: no checkpoint at {args.resume}")
    try:
        _, meta = load_checkpoint(args.resume)
        saved = GAConfig(**meta["config"])
    except (ValueError, KeyError, OSError, TypeError) as exc:
        raise CambrainError(f"--resume {args.resume}: not a readable checkpoint: {exc}") from None
    for field, value in _given(args).items():
        if getattr(saved, field) != value:
            raise CambrainError(f"--resume {args.resume}: the run was made with {field} = "
                                f"{getattr(saved, field)}, not {value}")
    if meta["task"] != args.task:
        raise CambrainError(f"--resume {args.resume}: the checkpoint is for task {meta['task']}")
    accepted = accepted_parameters(default_registry().factory("tasks", args.task)) or ()
    saved_params = {k: v for k, v in meta["task_params"].items() if k in accepted}
    return make_task(args.task, {**saved_params, **params}), saved


def run(args: argparse.Namespace) -> int:
    from cambrain.core.executors import make_executor
    from cambrain.plugins.codi.evolve import Evolution

    task, config = _start(args)
    out = Path(args.out or f"runs/{args.task}-seed{config.seed}.json")
    checkpoint = Path(args.checkpoint or args.resume
                      or f"runs/{args.task}-seed{config.seed}.ckpt.npz")
    for path in (out, checkpoint):  # fail now, not after the run
        path.parent.mkdir(parents=True, exist_ok=True)
    if args.plot:
        check_plot_path(args.plot)
    argv = [a for a in args.argv if a != "--debug"]
    command = "cambrain " + " ".join(shlex.quote(a) for a in argv)
    if args.resume:
        try:
            evo = Evolution.resume(task, args.resume, config)
        except (ValueError, KeyError, OSError) as exc:
            raise CambrainError(f"--resume {args.resume}: {exc}") from None
        evo.checkpoint = checkpoint
        command = evo.extra.get("command", command)
    else:
        evo = Evolution(task, config, checkpoint)
        evo.extra["command"] = command

    show = not args.json and sys.stderr.isatty()
    with make_executor(args.workers, args.dask) as executor, Progress(
            TextColumn(f"[bold]evolve {args.task}[/bold]"), BarColumn(), MofNCompleteColumn(),
            TextColumn("best {task.fields[best]:.3f} mean {task.fields[mean]:.3f}"),
            TimeElapsedColumn(), console=err_console, disable=not show) as progress:
        bar = progress.add_task("gen", total=config.generations, completed=evo.generation,
                                best=evo.history[-1].best if evo.history else 0.0,
                                mean=evo.history[-1].mean if evo.history else 0.0)
        result = evo.run(executor, lambda g: progress.update(
            bar, completed=g.index + 1, best=g.best, mean=g.mean))
    assert result is not None
    task.save_module(result.best_genome, out, {
        "task": args.task, "seed": config.seed, "command": command,
        "fitness": result.best_fitness, "generations": config.generations,
        "population": config.population, "task_params": task.describe()})
    if args.plot:
        from cambrain.plugins.codi.fitness_plot import plot_fitness
        plot_fitness(result, args.plot)
    summary = {**result.to_dict(), "module": str(out), "checkpoint": str(checkpoint)}
    if args.json:
        print_json(summary)
    else:
        t = Table(title=f"evolve {args.task} (seed {config.seed})")
        for col in ("generation", "best", "mean", "seconds"):
            t.add_column(col, justify="right")
        for g in result.history:
            t.add_row(str(g.index), f"{g.best:.4f}", f"{g.mean:.4f}", f"{g.seconds:.1f}")
        console.print(t)
        console.print(f"best fitness {result.best_fitness:.4f}; module written to {out}")
    return 0
