"""``cambrain check SCENARIO``: validate a scenario and build it, without running."""

from __future__ import annotations

import argparse

from cambrain.core import build, default_registry, load_scenario

from .output import console, print_json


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
    summary = {"scenario": scenario.name, "file": args.scenario, "ok": True,
               "backend": scenario.backend.kind, "arbiter": scenario.arbiter.kind,
               "sensors": list(scenario.sensors), "goals": list(scenario.goals),
               "behaviors": {b.name: b.kind for b in built.behaviors}}
    if args.json:
        print_json(summary)
    else:
        console.print(f"[green]ok[/green] {args.scenario}: scenario '{scenario.name}', "
                      f"{len(built.behaviors)} behaviours under '{scenario.arbiter.kind}', "
                      f"backend '{scenario.backend.kind}'")
    return 0
