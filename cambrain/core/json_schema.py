"""A JSON Schema (draft 2020-12) of the scenario format for the installed plugins.

The format's own tables come from :mod:`.scenario_model`; each component table (the
backend, the arbiter, every sensor, goal and behaviour) becomes a ``oneOf`` over the kinds
the registry knows, discriminated by ``kind``: ``{"kind": {"const": "masm"}, ...}`` with
that kind's parameters from its schema (:mod:`.params`) beside the format's own keys. An
editor given this schema (``cambrain schema > scenario.schema.json``; taplo, VS Code's
Even Better TOML) completes and checks scenario files.
"""

from __future__ import annotations

import copy
from typing import Any

from pydantic import BaseModel

from .scenario_model import BehaviorTable, Component, GoalTable, ScenarioFile

DIALECT = "https://json-schema.org/draft/2020-12/schema"
#: top-level key -> (registry category, the format's table model, how the key holds it)
_TABLES = {"backend": ("backends", Component, "one"), "arbiter": ("arbiters", Component, "one"),
           "sensors": ("sensors", Component, "named"), "goals": ("goals", GoalTable, "named"),
           "behaviors": ("behaviors", BehaviorTable, "named")}


def scenario_json_schema(registry: Any) -> dict[str, Any]:
    """The scenario format's JSON Schema, its component tables those of ``registry``'s
    kinds (a kind whose schema cannot be expressed in JSON Schema allows any parameter)."""
    root = ScenarioFile.model_json_schema(ref_template="#/$defs/{model}")
    defs = root.setdefault("$defs", {})
    for key, (category, table, how) in _TABLES.items():
        name = category.capitalize().removesuffix("s")
        kinds = [_kind(registry, category, kind, table, defs) for kind in
                 registry.known(category)]
        defs[name] = {"title": f"a {name.lower()} table: its kind and that kind's parameters",
                      "type": "object", "required": ["kind"],
                      "properties": {"kind": {"enum": registry.known(category)}},
                      "oneOf": kinds} if kinds else {"type": "object"}
        prop = root["properties"][key]
        ref = {"$ref": f"#/$defs/{name}"}
        if how == "one":
            root["properties"][key] = ref
        else:  # names follow COMPONENT_NAME: any other key is refused
            prop["patternProperties"] = dict.fromkeys(prop["patternProperties"], ref)
            prop["additionalProperties"] = False
    for unused in ("Component", "GoalTable", "BehaviorTable"):
        defs.pop(unused, None)
    return {"$schema": DIALECT, "$id": "https://cambrain.invalid/scenario.schema.json",
            "title": "cambrain scenario file", **root}


def _kind(registry: Any, category: str, kind: str, table: type[BaseModel],
          defs: dict[str, Any]) -> dict[str, Any]:
    prefix = f"{category}.{kind}."
    try:
        params = registry.schema(category, kind).model_json_schema(
            ref_template=f"#/$defs/{prefix}{{model}}")
    except Exception:  # a derived schema of types JSON Schema cannot say: any parameter
        params = {"properties": {}, "additionalProperties": True}
    for name, d in params.pop("$defs", {}).items():
        defs[prefix + name] = d
    own = copy.deepcopy(table.model_json_schema()["properties"])
    own.pop("kind", None)
    properties = {"kind": {"const": kind}, **own, **params.get("properties", {})}
    out = {"title": f"{category[:-1]} kind '{kind}'", "type": "object",
           "properties": properties, "required": ["kind", *params.get("required", [])]}
    if params.get("additionalProperties", False) is False:
        out["additionalProperties"] = False
    if params.get("description"):
        out["description"] = params["description"]
    return out
