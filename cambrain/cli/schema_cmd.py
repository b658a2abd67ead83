"""``cambrain schema``: print the JSON Schema of the scenario format for the installed
plugins, for editors (``cambrain schema > scenario.schema.json``)."""

from __future__ import annotations

import argparse
import json
import sys

from cambrain.core import default_registry
from cambrain.core.json_schema import scenario_json_schema


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("schema", help="print the scenario format's JSON Schema (for editors)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    schema = scenario_json_schema(default_registry())
    sys.stdout.write(json.dumps(schema, indent=2) + "\n")
    return 0
