"""``cambrain plugins``: what is installed, what it provides, what failed to load, and which
kinds two plugins claim (those are not used until one of the plugins goes)."""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from typing import Any

from rich.markup import escape

from cambrain.core import default_registry
from cambrain.core.registry import Registry

from .output import console, err_console, print_json


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plugins", help="list plugins, their kinds and hooks, and load problems")
    p.add_argument("--json", action="store_true", help="print the list as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    registry = default_registry()
    if args.json:
        print_json(as_json(registry))
        return 0
    for line in _listing(registry):
        console.print(line, soft_wrap=True)
    for f in registry.failures:
        err_console.print(f"[red]plugin {escape(f.label)}[/red] failed to load: "
                          f"{escape(f.error)}", soft_wrap=True)
    for c in registry.conflicts:
        err_console.print(f"[red]conflict[/red]: {escape(str(c))}", soft_wrap=True)
    return 0


def as_json(registry: Registry) -> dict[str, Any]:
    """Plugins, load failures and conflicts, as ``cambrain plugins --json`` prints them."""
    return {
        "plugins": [{"name": i.name, "distribution": i.distribution, "version": i.version,
                     "builtin": i.builtin, "hooks": list(i.hooks),
                     "kinds": {k: list(v) for k, v in i.kinds.items()}}
                    for i in registry.plugins()],
        "failures": [{"name": f.name, "distribution": f.distribution, "version": f.version,
                      "error": f.error} for f in registry.failures],
        "conflicts": [{"category": c.category, "kind": c.kind, "plugins": list(c.plugins),
                       "message": str(c)} for c in registry.conflicts],
    }


def _listing(registry: Registry) -> Iterator[str]:
    """One line per plugin, then one indented line per category of kinds and one for its
    observer hooks: rich markup, printed with soft wrapping so that piped output is never
    broken inside a name."""
    claimed = {(c.category, c.kind) for c in registry.conflicts}
    for i in registry.plugins():
        yield f"[bold]{escape(i.label)}[/bold]"
        for category, kinds in i.kinds.items():
            shown = (f"[red]{escape(k)} (conflict)[/red]" if (category, k) in claimed
                     else escape(k) for k in kinds)
            yield f"  {category}: {', '.join(shown)}"
        observers = [h for h in i.hooks if not h.startswith("cambrain_register")]
        if observers:
            yield f"  observer hooks: {', '.join(observers)}"
        if not i.kinds and not observers:
            yield "  (no kinds, no observer hooks)"
