"""Building a component from a scenario table: validate its parameters against the kind's
declared schema (:mod:`.params`), then call its factory with the validated values.

Every refusal names a key because something declared it: the schema (type, bounds,
choices, unknown and missing keys), or a :class:`ScenarioError` the component raised with
a key relative to its table (``ParameterError("...", key="resume")``). A plain
``ValueError`` from a factory or ``bind`` is reported under the table's own key.
"""

from __future__ import annotations

from collections.abc import Container, Mapping, Sequence
from typing import Any

from pydantic import BaseModel

from .errors import ScenarioError, ScenarioErrors, raise_all
from .interfaces import Bindable, BuildContext
from .params import accepted, check, schema_for


def instantiate(factory: Any, params: dict[str, Any], key: str,
                context: BuildContext | None = None, *,
                outer: Mapping[str, str] | None = None,
                format_keys: Sequence[str] = (),
                schema: type[BaseModel] | None = None) -> Any:
    """Call a plugin factory with a scenario table's parameters; bad ones -> ScenarioError.

    ``key`` is the table's key path. ``outer`` maps parameters the core supplies from
    elsewhere in the scenario (the backend's ``arena``, ``robot``, ``dt``) to their own keys:
    they are passed through, not validated, and an error a component raises under one of
    them names that key (``robot.start.at``). ``format_keys`` are the table's keys that are
    not parameters (a behaviour's ``preconditions``...); an unknown parameter's message
    lists them too. ``schema`` is the kind's declared one (else :func:`.params.schema_for`).
    Several bad parameters raise :class:`ScenarioErrors` naming each.
    """
    outer = outer or {}
    given = {k: v for k, v in params.items() if k not in outer}
    values, errors = check(schema_for(factory, schema, outer), given, key, format_keys)
    raise_all(errors)
    values.update({k: v for k, v in params.items() if k in outer})
    try:
        obj = factory(**values)
    except ScenarioError as exc:
        raise _relocated(exc, key, outer) from None
    except (ValueError, TypeError) as exc:
        raise ScenarioError(str(exc), key=key) from None
    if context is not None and isinstance(obj, Bindable):
        try:
            obj.bind(context)
        except ScenarioError as exc:
            raise _relocated(exc, key, outer) from None
        except (ValueError, TypeError, OSError) as exc:
            raise ScenarioError(str(exc), key=key) from None
    return obj


def _relocated(exc: ScenarioError, key: str, outer: Mapping[str, str]) -> ScenarioError:
    """A component's ScenarioError, its key (relative to its table, or one of the core's
    inputs) made a full key path."""
    if isinstance(exc, ScenarioErrors):
        return ScenarioErrors([_relocated(e, key, outer) for e in exc.errors])
    head, dot, rest = (exc.key or "").partition(".")
    head, bracket, index = head.partition("[")
    if head in outer:
        return ScenarioError(exc.detail, key=f"{outer[head]}{bracket}{index}{dot}{rest}",
                             file=exc.file)
    return exc.located(key_prefix=key)


def accepted_parameters(factory: Any, schema: type[BaseModel] | None = None
                        ) -> Container[str] | None:
    """The parameter names a factory takes (its schema's fields; everything for an open
    schema, one derived from ``**kwargs``)."""
    return accepted(schema_for(factory, schema))
