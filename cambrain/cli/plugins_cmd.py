"""``cambrain plugins``: what is installed, what it provides, what failed to load."""

from __future__ import annotations

import argparse

from rich.table import Table

from cambrain.core import default_registry

from .output import console, err_console, print_json


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plugins", help="list plugins, their kinds and hooks")
    p.add_argument("--json", action="store_true", help="print the list as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    registry = default_registry()
    infos = registry.plugins()
    if args.json:
        print_json({
            "plugins": [{"name": i.name, "distribution": i.distribution, "version": i.version,
                         "hooks": list(i.hooks), "kinds": {k: list(v) for k, v in i.kinds.items()}}
                        for i in infos],
            "failures": [{"name": f.name, "error": f.error} for f in registry.failures],
        })
        return 0
    t = Table(title="cambrain plugins")
    for col in ("plugin", "distribution", "kinds", "observer hooks"):
        t.add_column(col, overflow="fold")
    for i in infos:
        kinds = "\n".join(f"{c}: {', '.join(ks)}" for c, ks in i.kinds.items()) or "-"
        hooks = "\n".join(h for h in i.hooks if not h.startswith("cambrain_register")) or "-"
        dist = f"{i.distribution} {i.version or ''}".strip() if i.distribution else "-"
        t.add_row(i.name, dist, kinds, hooks)
    console.print(t)
    for f in registry.failures:
        err_console.print(f"[red]plugin {f.name}[/red]: {f.error}")
    return 0
