"""The parameters of a component kind, declared as a pydantic model.

A kind declares its parameters in one of two ways (``docs/plugins.md``):

- ``register(kind, factory, params=SomeParams)`` in its registration hook, or
- a ``Params`` attribute on the factory (a :class:`Params` subclass).

A kind that declares neither gets a schema derived from its factory's signature: one
field per keyword parameter, typed by its annotation where pydantic understands it (a
``float`` annotation means a strict number, as in a declared schema), ``**kwargs`` allowing
any further key. The scenario is validated against these schemas before any factory runs,
and the factory is called with the validated values of the keys the table gave (its own
defaults apply to the others).
"""

from __future__ import annotations

import inspect
import typing
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from pydantic import BaseModel, ConfigDict, ValidationError, create_model

from .errors import ScenarioError
from .limits import MAX_PARAMETER, walk
from .validation import Flag, Integer, Number, Text, did_you_mean, problems


class Params(BaseModel):
    """Base of a kind's parameter schema: unknown keys refused, values never coerced.

    Fields use the types of :mod:`cambrain.core.validation` (``Number(ge=0, le=1)``,
    ``Integer(...)``, ``Text``, ``Flag``, ``one_of(...)``), so that the JSON Schema of
    ``cambrain schema`` and every error message state the same bounds.
    """

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


class _Open(Params):
    """A derived schema for a factory taking ``**kwargs``: any further key is allowed."""

    model_config = ConfigDict(extra="allow")


#: a derived field's annotation -> the strict type a declared schema would use
_STRICT = {float: Number(-MAX_PARAMETER, MAX_PARAMETER), int: Integer(), str: Text,
           bool: Flag}


def declared(factory: Any) -> type[BaseModel] | None:
    """The schema a factory declares with a ``Params`` attribute, if any."""
    params = getattr(factory, "Params", None)
    return params if isinstance(params, type) and issubclass(params, BaseModel) else None


def schema_for(factory: Any, params: type[BaseModel] | None = None,
               hidden: Iterable[str] = ()) -> type[BaseModel]:
    """The parameter schema of a kind: ``params`` if given, else the factory's ``Params``,
    else one derived from its signature (``hidden`` parameters are the core's inputs,
    a backend's ``arena``, ``robot``, ``dt``, and are left out)."""
    return params or declared(factory) or derive(factory, tuple(hidden))


_derived: dict[tuple[int, tuple[str, ...]], tuple[Any, type[BaseModel]]] = {}


def derive(factory: Any, hidden: tuple[str, ...] = ()) -> type[BaseModel]:
    """A schema from the factory's signature and annotations (cached per factory)."""
    cache_key = (id(factory), hidden)
    if cache_key in _derived and _derived[cache_key][0] is factory:
        return _derived[cache_key][1]
    try:
        sig = inspect.signature(factory)
    except (TypeError, ValueError):  # a builtin or C factory: nothing known, anything goes
        sig = None
    hints = _hints(factory)
    fields: dict[str, Any] = {}
    open_ = sig is None
    for p in (sig.parameters.values() if sig else ()):
        if p.kind is p.VAR_KEYWORD:
            open_ = True
            continue
        if p.kind not in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) or p.name in hidden \
                or p.name.startswith("_"):
            continue
        annotation = _field_annotation(hints.get(p.name, Any))
        fields[p.name] = (annotation, ... if p.default is p.empty else p.default)
    name = f"{getattr(factory, '__name__', 'Factory')}Params"
    base = _Open if open_ else Params
    try:
        model = create_model(name, __base__=base, **fields)
    except Exception:  # an annotation pydantic cannot build after all: names only
        model = create_model(name, __base__=base,
                             **{k: (Any, d) for k, (_, d) in fields.items()})
    _derived[cache_key] = (factory, model)
    return model


def _hints(factory: Any) -> dict[str, Any]:
    target = factory.__init__ if isinstance(factory, type) else factory
    try:
        return typing.get_type_hints(target)
    except Exception:  # a forward reference that does not resolve: untyped
        return {}


def _field_annotation(annotation: Any) -> Any:
    """A plain ``float``/``int``/``str``/``bool`` (or ``X | None``) made strict; a type
    pydantic cannot validate becomes ``Any``."""
    from pydantic import TypeAdapter

    if annotation in _STRICT:
        return _STRICT[annotation]
    args = typing.get_args(annotation)
    if type(None) in args and len(args) == 2:
        other = next(a for a in args if a is not type(None))
        if other in _STRICT:
            return _STRICT[other] | None
    try:
        TypeAdapter(annotation)
    except Exception:
        return Any
    return annotation


def accepted(schema: type[BaseModel]) -> Container:
    """The parameter names a schema takes (everything, for ``**kwargs``)."""
    if schema.model_config.get("extra") == "allow":
        return _Everything()
    return set(field_names(schema))


def field_names(schema: type[BaseModel]) -> list[str]:
    return [f.alias or n for n, f in schema.model_fields.items()]


class _Everything:
    def __contains__(self, name: object) -> bool:
        return True


Container = set[str] | _Everything


def check(schema: type[BaseModel], params: Mapping[str, Any], key: str,
          format_keys: Sequence[str] = ()) -> tuple[dict[str, Any], list[ScenarioError]]:
    """Validate a table's parameters: (the values to call the factory with, the errors).

    The values are those of the keys the table gave, as the schema validated them (nested
    tables as plain dicts); the factory's own defaults apply to the rest.
    """
    def unknown(table_key: str, name: Any, allowed: Sequence[str]) -> tuple[str, str]:
        if table_key != key:  # a nested table of a parameter: its keys are keys
            from .validation import unknown_key
            return f"{table_key}.{name}", unknown_key(name, allowed)
        accepts = f"this kind accepts: {', '.join(allowed) or 'no parameters'}"
        if format_keys:
            accepts += f"; the scenario format's keys: {', '.join(format_keys)}"
        return key, (f"unknown parameter '{name}' ({accepts})"
                     f"{did_you_mean(name, [*allowed, *format_keys])}")

    def missing(table_key: str, name: Any) -> tuple[str, str] | None:
        if table_key != key:  # a nested table's key: the default words
            return None
        allowed = ", ".join(field_names(schema))
        return key, f"required parameter '{name}' is missing (this kind accepts: {allowed})"

    try:
        model = schema.model_validate(dict(params))
    except ValidationError as exc:
        return {}, problems(exc, schema, key, unknown=unknown, missing=missing)
    values = model.model_dump(by_alias=True, exclude_unset=True)
    values = {k: values[k] for k in params if k in values} | dict(model.model_extra or {})
    return values, _too_large(values, key)


def _too_large(values: Mapping[str, Any], key: str) -> list[ScenarioError]:
    """Any float of a component's parameters, typed by its schema or not, lies within
    +-MAX_PARAMETER (so that nothing overflows during a long run)."""
    for where, item, _ in walk(values, key):
        if isinstance(item, float) and abs(item) > MAX_PARAMETER:
            return [ScenarioError(f"{item!r} is out of range: a parameter's number must lie "
                                  f"within +-{MAX_PARAMETER:g}", key=where)]
    return []
