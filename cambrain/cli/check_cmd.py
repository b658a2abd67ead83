"""``cambrain check SCENARIO``: validate a scenario, build it and try its first step.

Validation reports every problem of the file at once (the format's and each kind's
parameter schema, ``cambrain.core.scenario``), one ``error:`` line each, exit 2.

Building finds what every factory refuses; the dry step finds what only a live component
can: a sensor on a reading it cannot compute, a module whose first command is beyond the
robot, an arbiter that cannot decide. So what passes ``check`` does not fail at step 0 of
``run``. The dry step uses throwaway components, calls no observer hooks and never
drives the wheels (see :func:`dry_step`).
"""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Callable
from typing import Any

import numpy as np
from rich.markup import escape

from cambrain.core import CambrainError, ScenarioError, build, default_registry, load_scenario
from cambrain.core.errors import raise_all
from cambrain.core.gym_table import fact_problems, gym_table
from cambrain.core.run import Run, StepFailure, check_command
from cambrain.core.types import MotorCommand

from .output import console, print_json

_SHOWN = 300  # characters of a component's own message


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("check", help="validate a scenario without running it")
    p.add_argument("scenario", help="a scenario file, e.g. arenas/simple.toml")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override any scenario key, as for run")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    registry = default_registry()
    scenario = load_scenario(args.scenario, args.overrides, registry=registry)
    built = build(scenario, registry)
    facts = fact_problems(gym_table(scenario.raw), built.spec)  # [gym] names built facts
    if facts:
        raise_all([e.located(file=args.scenario) for e in facts])
    try:
        dry_step(built)
    except CambrainError as exc:
        text = " ".join(str(exc).split())  # a component's message on one line
        text = text if len(text) <= _SHOWN else f"{text[:_SHOWN - 4]} ..."
        raise ScenarioError(f"{text} (in check's dry run of step 0)",
                            file=args.scenario) from None
    summary = {"scenario": scenario.name, "file": args.scenario, "ok": True,
               "backend": scenario.backend.kind, "arbiter": scenario.arbiter.kind,
               "sensors": list(scenario.sensors), "goals": list(scenario.goals),
               "behaviors": {b.name: b.kind for b in built.behaviors}}
    if args.json:
        print_json(summary)
    else:
        console.print(f"[green]ok[/green] {escape(args.scenario)}: scenario "
                      f"'{scenario.name}', {len(built.behaviors)} behaviours under "
                      f"'{escape(scenario.arbiter.kind)}', backend "
                      f"'{escape(scenario.backend.kind)}'")
    return 0


def dry_step(built: Run) -> None:
    """Step 0 of ``Run.run`` on the built components, plus what it may not reach: every
    behaviour acts once on the first percept (not only the one the arbiter picks), then
    everything is reset again and the arbiter decides; its command is checked, the
    backend steps once with both wheels stopped (a robot on a serial port must not drive
    off during ``check``) and the sensors and goals are read on that percept. A backend
    with ``close()`` is closed after. Raises :class:`StepFailure` naming what failed."""
    sc = built.scenario
    backend = f"backend '{sc.backend.kind}'"
    try:
        percept = _guard(backend, "reset", built.backend.reset, sc.seed)
        _reset(built)
        situation = built.situation(0, percept)
        for behavior in built.behaviors:
            what = f"behaviour '{behavior.name}'"
            command = _guard(what, "step 0", behavior.module.act, percept)
            check_command(what, 0, command, built.max_speed)
        _reset(built)  # as run starts: the probe above must not count as a first act
        what = f"arbiter '{sc.arbiter.kind}'"
        decision = _guard(what, "step 0", built.arbiter.decide, situation, built.behaviors)
        check_command(what, 0, decision.command, built.max_speed)
        percept = _guard(backend, "step 0", built.backend.step, MotorCommand.stop())
        built.situation(1, percept)
    except BaseException:
        with contextlib.suppress(Exception):  # the first failure is the one to report
            _close(built)
        raise
    _guard(backend, "close", _close, built)


def _close(built: Run) -> None:
    built.close()


def _reset(built: Run) -> None:
    """Reset the behaviours and the arbiter with the generators ``Run.run`` gives them."""
    sc = built.scenario
    seeds = np.random.SeedSequence(sc.seed).spawn(len(built.behaviors) + 1)
    for behavior, ss in zip(built.behaviors, seeds[1:], strict=True):
        _guard(f"behaviour '{behavior.name}'", "reset", behavior.module.reset,
               np.random.default_rng(ss))
    _guard(f"arbiter '{sc.arbiter.kind}'", "reset", built.arbiter.reset,
           np.random.default_rng(seeds[0]))


def _guard(what: str, when: str, fn: Callable[..., Any], *args: Any) -> Any:
    try:
        return fn(*args)
    except StepFailure:
        raise
    except Exception as exc:
        raise StepFailure(what, 0, f"{type(exc).__name__}: {exc}", when=when) from exc
