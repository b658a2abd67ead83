"""``cambrain run SCENARIO``: run one scenario, log it, print the summary."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from cambrain.core import History, build, default_registry, hookimpl, load_scenario

from .output import check_plot_path, console, err_console, print_json, result_table


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run a scenario")
    p.add_argument("scenario", help="a scenario file, e.g. arenas/simple.toml")
    p.add_argument("--seed", type=int, help="override scenario.seed")
    p.add_argument("--steps", type=int, help="override scenario.max_steps")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override any scenario key, e.g. --set arbiter.kind=masm")
    logging = p.add_mutually_exclusive_group()
    logging.add_argument("--rerun", metavar="spawn|URL|FILE",
                         help="open a viewer (spawn), stream to one (rerun+http://...), or save "
                              "to FILE.rrd (default: runs/<scenario>-seed<N>.rrd)")
    logging.add_argument("--no-rerun", action="store_true", help="do not log to rerun")
    p.add_argument("--plot", metavar="PNG", help="save the trajectory and selection plots")
    p.add_argument("--json", action="store_true",
                   help="print the RunResult as JSON (distance in mm; the table shows m; "
                        "docs/outputs.md defines every field)")
    p.set_defaults(func=run)


class ProgressObserver:
    """Updates a progress bar every ``every`` steps (rich is too slow to redraw each step)."""

    def __init__(self, progress: Progress, task: Any, every: int = 200) -> None:
        self.progress, self.task, self.every = progress, task, every

    @hookimpl
    def cambrain_step(self, record):
        if record.step % self.every == 0:
            self.progress.update(self.task, completed=record.step + 1,
                                 battery=record.percept.battery)


def overrides(args: argparse.Namespace) -> list[str]:
    out = list(args.overrides)
    if args.seed is not None:
        out.append(f"scenario.seed={args.seed}")
    if args.steps is not None:  # validated with the rest of the scenario
        out.append(f"scenario.max_steps={args.steps}")
    return out


def rerun_observers(args: argparse.Namespace, scenario: Any) -> list[object]:
    """The rerun logger for this run, unless --no-rerun (the rerun plugin is optional); a
    file it cannot write, or that another run is writing, is refused here, before the run."""
    if args.no_rerun:
        return []
    try:
        from cambrain.plugins.rerun import logger_for_cli
    except ImportError:
        return []
    logger = logger_for_cli(scenario, args.rerun)
    logger.claim(scenario)
    return [logger]


#: Exit status by how the run stopped (anything else: 1 if it has an error, else 0).
EXIT_BY_STOP = {"interrupted": 130, "terminated": 143}


def run(args: argparse.Namespace) -> int:
    registry = default_registry()
    scenario = load_scenario(args.scenario, overrides(args), registry=registry)
    if args.plot:  # fail before the run, not after it
        check_plot_path(args.plot)
    observers = rerun_observers(args, scenario)
    try:
        built = build(scenario, registry)
    except BaseException:
        for obs in observers:
            obs.release()  # a claimed recording file that no run will write
        raise
    history = History() if args.plot else None
    if history is not None:
        observers.append(history)
    show_progress = not args.json and sys.stderr.isatty()
    with Progress(TextColumn(f"[bold]{escape(scenario.name)}[/bold] seed {scenario.seed}"),
                  BarColumn(), MofNCompleteColumn(),
                  TextColumn("battery {task.fields[battery]:.0f}"), TimeElapsedColumn(),
                  console=err_console, disable=not show_progress, transient=True) as progress:
        task = progress.add_task("run", total=built.max_steps,
                                 battery=scenario.robot.battery.initial)
        shown = [ProgressObserver(progress, task)] if show_progress else []  # else no
        result = built.run([*observers, *shown])  # per-step hook to call at all
    plot = None
    if args.plot:
        from cambrain.plugins.rerun.plots import plot_run
        plot = plot_run(built, result, args.plot, history)
    if args.json:
        print_json({**result.to_dict(), **({"plot": str(plot)} if plot else {})})
    else:
        console.print(result_table(result))
        if result.recording:
            console.print(escape(f"recording: {result.recording}  "
                                 f"(open it with: rerun {result.recording})"))
        if plot:
            console.print(escape(f"plot: {plot}"))
    if result.stop_reason in EXIT_BY_STOP:
        return EXIT_BY_STOP[result.stop_reason]
    return 1 if result.error else 0


__all__ = ["add_parser", "run"]
