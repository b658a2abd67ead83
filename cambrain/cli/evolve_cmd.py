"""``cambrain evolve TASK``: evolve a module for a fitness task, checkpointed.

Parsing and printing only: the GA, the task contract and checkpoints are
:mod:`cambrain.evolution`'s."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path
from typing import Any

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from cambrain.core import CambrainError, ScenarioError, default_registry
from cambrain.core.executors import DASK_LOST_AFTER
from cambrain.core.factories import accepted_parameters, instantiate
from cambrain.core.scenario import parse_override
from cambrain.evolution import (
    CheckedTask,
    Evolution,
    GAConfig,
    load_checkpoint,
    save_fitness_plot,
    saved_config,
)

from .output import check_plot_path, check_writable, console, err_console, print_json
from .sweep_cmd import same_file


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("evolve", help="evolve a CoDi module for a fitness task")
    p.add_argument("task", help="a registered task, e.g. avoid_obstacle or follow_light")
    p.add_argument("--population", type=int, help="default 40")
    p.add_argument("--generations", type=int, help="default 30")
    p.add_argument("--seed", type=int, help="default 0")
    p.add_argument("--mutation", type=float, help="per-segment mutation rate (default 0.01)")
    p.add_argument("--chunk", type=int,
                   help="individuals per random stream, default 8 (part of the result; a "
                        "CoDi task evaluates all of a worker's chunks as one batch)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="evaluate on a local pool of N processes")
    where.add_argument("--dask", metavar="ADDRESS", help="evaluate on a Dask cluster")
    p.add_argument("--param", dest="params", action="append", default=[], metavar="KEY=VALUE",
                   help="a task parameter, e.g. --param steps=400")
    p.add_argument("--out", help="module file to write (default runs/<task>-seed<N>.json)")
    p.add_argument("--checkpoint", help="checkpoint file (default runs/<task>-seed<N>.ckpt.npz)")
    p.add_argument("--resume", metavar="CHECKPOINT", help="continue an interrupted run")
    p.add_argument("--force", action="store_true",
                   help="replace an existing checkpoint or module file (another run's)")
    p.add_argument("--dask-timeout", type=float, default=DASK_LOST_AFTER, metavar="SECONDS",
                   help="give up after this long without Dask workers or scheduler "
                        f"(default {DASK_LOST_AFTER:g})")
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


#: Robots simulated at once (population x starts): the batch's memory is about 1 kB each.
MAX_ROBOTS = 1_000_000


def _check_task(name: str, task: Any, config: Any) -> None:
    """What evaluating the task builds, built once now: too many robots, or a parameter
    the simulator refuses (``max_speed = 1e12``), is an error naming it, not a traceback
    at the first generation."""
    starts = getattr(task, "starts", 1)
    if config.population * starts > MAX_ROBOTS:
        raise CambrainError(f"evolve {name}: --population {config.population:,} x --param "
                            f"starts={starts:,} = {config.population * starts:,} robots; at "
                            f"most {MAX_ROBOTS:,} are simulated at once")
    if not isinstance(task, CheckedTask):  # it checks its parameters when it evaluates
        return
    try:
        task.check(config.population)
    except (ValueError, CambrainError) as exc:
        message = " ".join(str(exc).split())
        param = next((p for p in sorted(task.describe(), key=len, reverse=True)
                      if message.startswith(p) or f"key '{p}'" in message), None)
        where = f"--param {param}: " if param else ""
        raise CambrainError(f"evolve {name}: {where}{message}") from None


def _given(args: argparse.Namespace) -> dict[str, Any]:
    return {field: getattr(args, flag) for flag, field in GA_FLAGS.items()
            if getattr(args, flag) is not None}


def _start(args: argparse.Namespace) -> tuple[Any, Any]:
    """A new run, or one resumed from its checkpoint (whose settings win; flags that
    contradict them are an error)."""
    params = dict(parse_override(p) for p in args.params)
    if not args.resume:
        try:
            config = GAConfig(**_given(args))
        except ValueError as exc:
            raise CambrainError(f"evolve: {exc}") from None
        return make_task(args.task, params), config
    if not Path(args.resume).exists():
        raise CambrainError(f"--resume: no checkpoint at {args.resume}")
    _, meta = load_checkpoint(args.resume)  # a CheckpointError names the file and the fault
    saved = saved_config(meta, args.resume)
    for field, value in _given(args).items():
        if getattr(saved, field) != value:
            raise CambrainError(f"--resume {args.resume}: the run was made with {field} = "
                                f"{getattr(saved, field)}, not {value}")
    if meta.get("task") != args.task:
        raise CambrainError(f"--resume {args.resume}: the checkpoint is for task "
                            f"{meta.get('task')!r}, not {args.task!r}")
    task_params = meta.get("task_params")
    if not isinstance(task_params, dict):
        raise CambrainError(f"checkpoint {args.resume}: meta.json 'task_params' must be an "
                            "object")
    accepted = accepted_parameters(default_registry().factory("tasks", args.task)) or ()
    saved_params = {k: v for k, v in task_params.items() if k in accepted}
    try:  # the saved parameters are checked exactly as the command line's
        _check_task(args.task, make_task(args.task, saved_params), saved)
    except CambrainError as exc:
        raise CambrainError(f"checkpoint {args.resume}: meta.json 'task_params': "
                            f"{exc}") from None
    return make_task(args.task, {**saved_params, **params}), saved


def _check_outputs(args: argparse.Namespace, out: Path, checkpoint: Path) -> None:
    """Each output can be written (a folder, a device or a folder that is a file is named
    with its flag), and no two outputs (nor an output and the checkpoint resumed from, but
    the checkpoint itself) are one file: the last writer would destroy the others."""
    check_writable(out, "--out")
    check_writable(checkpoint, "--checkpoint")
    named = [("--out", out), ("--checkpoint", checkpoint)]
    if args.plot:
        if Path(args.plot).is_dir():
            raise CambrainError(f"--plot {args.plot}: is a folder; give a file name "
                                "(e.g. fitness.png)")
        check_plot_path(args.plot)
        named.append(("--plot", Path(args.plot)))
    if args.resume:
        named.append(("--resume", Path(args.resume)))
    for i, (flag_a, a) in enumerate(named):
        for flag_b, b in named[i + 1:]:
            if {flag_a, flag_b} == {"--checkpoint", "--resume"}:
                continue  # a resumed run goes on writing its own checkpoint
            if same_file(a, b):
                raise CambrainError(f"{flag_a} {a} and {flag_b} {b} are one file; give each "
                                    "output its own name")


def _refuse_overwrite(args: argparse.Namespace, out: Path, checkpoint: Path) -> bool:
    """Another run's files are replaced only with --force (the checkpoint being resumed
    is this run's own). True if a checkpoint already there may be replaced."""
    own = bool(args.resume) and checkpoint.resolve() == Path(args.resume).resolve()
    if args.force:
        return True
    if checkpoint.exists() and not own:
        raise CambrainError(_taken(checkpoint))
    if out.exists():
        raise CambrainError(f"module file {out} exists (an earlier run's): pass --force to "
                            "replace it, or choose another --out")
    return own


def _taken(checkpoint: Path) -> str:
    return (f"checkpoint {checkpoint} exists (another run's): continue that run with "
            f"--resume {checkpoint}, or pass --force to start over and replace it")


def _resume_hint(args: argparse.Namespace, evo: Any, checkpoint: Path) -> str:
    """How to go on after an interruption: the checkpoint holds every finished generation."""
    if not checkpoint.exists():
        return "no generation was checkpointed; nothing to resume"
    again = ["cambrain", "evolve", args.task, "--resume", str(checkpoint)]
    if args.out:
        again += ["--out", args.out]
    return (f"the checkpoint {checkpoint} keeps generation {evo.generation} of "
            f"{evo.config.generations}; continue with: {shlex.join(again)}")


def _evolve(args: argparse.Namespace, evo: Any, checkpoint: Path, replace: bool) -> Any:
    """Run to the end on the chosen executor. Generation 0 is checkpointed once the
    executor is up (a run that cannot start leaves no file in the way of the next), and
    only if no other file took the name meanwhile, unless ``replace``. Ctrl-C or SIGTERM
    (the CLI raises them as KeyboardInterrupt) and a lost cluster or worker say how to
    resume; the checkpoint on disk is the last finished generation's (it is replaced
    atomically)."""
    import concurrent.futures.process as cfp

    from cambrain.core.executors import ClusterLost, make_executor

    config = evo.config
    show = not args.json and sys.stderr.isatty()
    try:
        with make_executor(args.workers, args.dask, lost_after=args.dask_timeout) as executor, \
                Progress(TextColumn(f"[bold]evolve {args.task}[/bold]"), BarColumn(),
                         MofNCompleteColumn(),
                         TextColumn("best {task.fields[best]:.3f} mean {task.fields[mean]:.3f}"),
                         TimeElapsedColumn(), console=err_console,
                         disable=not show) as progress:
            bar = progress.add_task("gen", total=config.generations, completed=evo.generation,
                                    best=evo.history[-1].best if evo.history else 0.0,
                                    mean=evo.history[-1].mean if evo.history else 0.0)
            try:
                evo.save(exclusive=not replace)
            except FileExistsError:
                raise CambrainError(_taken(checkpoint)) from None
            return evo.run(executor, lambda g: progress.update(
                bar, completed=g.index + 1, best=g.best, mean=g.mean))
    except KeyboardInterrupt:
        print(f"stopped: {_resume_hint(args, evo, checkpoint)}", file=sys.stderr)
        raise
    except ClusterLost as exc:
        raise CambrainError(f"{exc}\n{_resume_hint(args, evo, checkpoint)}") from None
    except cfp.BrokenProcessPool:
        raise CambrainError("--workers: a worker process died (killed, or out of memory)\n"
                            f"{_resume_hint(args, evo, checkpoint)}") from None


def run(args: argparse.Namespace) -> int:
    task, config = _start(args)
    _check_task(args.task, task, config)
    out = Path(args.out or f"runs/{args.task}-seed{config.seed}.json")
    checkpoint = Path(args.checkpoint or args.resume
                      or f"runs/{args.task}-seed{config.seed}.ckpt.npz")
    _check_outputs(args, out, checkpoint)  # fail now, not after the run
    replace = _refuse_overwrite(args, out, checkpoint)
    argv = [a for a in args.argv if a != "--debug"]
    command = "cambrain " + " ".join(shlex.quote(a) for a in argv)
    if args.resume:
        evo = Evolution.resume(task, args.resume, config)  # CheckpointError: file and fault
        evo.checkpoint = checkpoint
        command = evo.extra.get("command", command)
    else:
        evo = Evolution(task, config, checkpoint)
        evo.extra["command"] = command
    result = _evolve(args, evo, checkpoint, replace)
    assert result is not None
    task.save_module(result.best_genome, out, {
        "task": args.task, "seed": config.seed, "command": command,
        "fitness": result.best_fitness, "generations": config.generations,
        "population": config.population, "task_params": task.describe()})
    if args.plot:
        save_fitness_plot(result, args.plot)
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
