"""Declared schemas (pydantic v2) and their errors said for people.

Every table of a scenario, the scenario format's own and each kind's parameters, is a
pydantic model. :func:`problems` turns a ``ValidationError`` into one
:class:`ScenarioError` per problem, each with its key path, the value and what is allowed,
taken from the schema: the constraint that failed (``ge``/``le``/``gt``/``lt`` of the field,
both bounds shown), its type, its ``Literal`` choices, the list of allowed keys for an
unknown one. Nothing here reads an exception's text.

The field types below are the scenario's vocabulary: a bool is not a number, an
integer-valued float is not an integer, a string is never converted (``"60"`` is refused
where a number is wanted), lists stay lists.
"""

from __future__ import annotations

import difflib
import importlib.metadata as md
import os
import types
import typing
from collections.abc import Mapping, Sequence
from typing import Annotated, Any, Literal

import annotated_types as at
from pydantic import BaseModel, ConfigDict, Field, Strict, TypeAdapter, ValidationError
from pydantic.fields import FieldInfo

from .errors import ParameterError, ScenarioError
from .limits import COMPONENT_NAME, COMPONENT_NAME_RULE, FILE_NAME, FILE_NAME_RULE, join_key


def _unreadable_entry_points() -> bool:
    """Whether an installed distribution's entry_points.txt cannot be read. Pydantic reads
    every distribution's entry points for its own plugins when the first model is made and
    does not survive such a file; cambrain's registry reports it as a load failure instead
    (``cambrain plugins``), so pydantic's plugins are then turned off (its documented
    ``PYDANTIC_DISABLE_PLUGINS``), not the whole program."""
    for dist in md.distributions():
        try:
            dist.entry_points  # noqa: B018 (reading is the test)
        except Exception:
            return True
    return False


if "PYDANTIC_DISABLE_PLUGINS" not in os.environ and _unreadable_entry_points():
    os.environ["PYDANTIC_DISABLE_PLUGINS"] = "__all__"

_SHOWN = 60  # characters of a value shown in a message


def show(value: Any) -> str:
    """A value as a message shows it: its repr, shortened if long."""
    text = repr(value)
    return text if len(text) <= _SHOWN else f"{text[:_SHOWN - 4]} ...{text[-1]}"


def describe(value: Any) -> str:
    """``string 'fast'``, ``list [300, 400, 50]``: the type in words and the value."""
    for t, name in ((bool, "boolean"), (int, "integer"), (float, "number"), (str, "string"),
                    (list, "list"), (tuple, "list"), (Mapping, "table")):
        if isinstance(value, t):
            return f"{name} {show(dict(value) if t is Mapping else value)}"
    return type(value).__name__


class Table(BaseModel):
    """A table of the scenario format: unknown keys refused, values never coerced."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


# -- field types --------------------------------------------------------------------------

def Number(ge: float | None = None, le: float | None = None, *, gt: float | None = None,
           lt: float | None = None, description: str | None = None) -> Any:
    """A finite number (a TOML integer or float, not a bool) within the given bounds."""
    return Annotated[float, Strict(), Field(ge=ge, le=le, gt=gt, lt=lt, allow_inf_nan=False,
                                            description=description)]


def Integer(ge: int | None = None, le: int | None = None, *,
            description: str | None = None) -> Any:
    """A TOML integer (``2.0`` and ``true`` are not) within the given bounds."""
    return Annotated[int, Strict(), Field(ge=ge, le=le, description=description)]


def Numbers(n: int, ge: float | None = None, le: float | None = None, *,
            gt: float | None = None) -> Any:
    """A list of exactly ``n`` numbers, each within the bounds."""
    return Annotated[list[Number(ge, le, gt=gt)], Field(min_length=n, max_length=n)]


Text = Annotated[str, Strict()]
Flag = Annotated[bool, Strict()]
#: names of sensors, goals, behaviours and regions (:data:`.limits.COMPONENT_NAME`)
ComponentName = Annotated[str, Strict(), Field(pattern=f"^{COMPONENT_NAME.pattern}$")]
#: ``scenario.name`` (:data:`.limits.FILE_NAME`)
FileName = Annotated[str, Strict(), Field(pattern=f"^{FILE_NAME.pattern}$")]
_RULES = {f"^{COMPONENT_NAME.pattern}$": COMPONENT_NAME_RULE,
          f"^{FILE_NAME.pattern}$": FILE_NAME_RULE}


def one_of(*choices: str) -> Any:
    """One of the given strings (a ``Literal``: its choices are in the JSON Schema too)."""
    return Literal[choices]  # type: ignore[valid-type]


# -- what a schema says about one key -----------------------------------------------------

def _unwrap(annotation: Any) -> tuple[Any, list[Any]]:
    """A type without ``Annotated`` and ``X | None``, and the constraints it carried."""
    metadata: list[Any] = []
    while True:
        if typing.get_origin(annotation) is Annotated:
            metadata += list(annotation.__metadata__)
            annotation = annotation.__origin__
            continue
        if typing.get_origin(annotation) in (typing.Union, types.UnionType):
            options = [a for a in typing.get_args(annotation) if a is not type(None)]
            if len(options) == 1:
                annotation = options[0]
                continue
        break
    flat: list[Any] = []
    for m in metadata:
        if isinstance(m, FieldInfo):
            flat += m.metadata + ([_Doc(m.description)] if m.description else [])
        else:
            flat.append(m)
    return annotation, flat


class _Doc(str):
    """A field's description among its constraints (a message shows it as the unit)."""


def _unit(metadata: Sequence[Any]) -> str:
    docs = [m for m in metadata if isinstance(m, _Doc)]
    return f" ({docs[-1]})" if docs else ""


def _field_type(root: Any, loc: Sequence[Any]) -> tuple[Any, list[Any]] | None:
    """The type and constraints the schema gives the value at ``loc`` (None: unknown)."""
    annotation, metadata = root, []
    for part in loc:
        annotation, _ = _unwrap(annotation)
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            field = annotation.model_fields.get(part) if isinstance(part, str) else None
            if field is None:
                return None
            annotation, metadata = field.annotation, list(field.metadata)
            if field.description:
                metadata.append(_Doc(field.description))
            continue
        args = typing.get_args(annotation)
        origin = typing.get_origin(annotation)
        if origin in (list, tuple, Sequence) and isinstance(part, int) and args:
            annotation, metadata = args[0], []
        elif origin in (dict, Mapping) and len(args) == 2:
            annotation, metadata = (args[0], []) if part == "[key]" else (args[1], [])
        else:
            return None
    inner, more = _unwrap(annotation)
    return inner, metadata + more


def _num(value: float) -> str:
    """A bound as a message shows it: integers exactly (100,000), floats short (1e+09)."""
    return f"{value:,}" if isinstance(value, int) else f"{value:g}"


def range_text(metadata: Sequence[Any]) -> str | None:
    """``1 <= value <= 100``, ``value > 0``... from a field's constraints; None if unbounded."""
    lo = hi = None
    lo_op, hi_op = "<=", "<="
    for m in metadata:
        if isinstance(m, at.Ge):
            lo = m.ge
        elif isinstance(m, at.Gt):
            lo, lo_op = m.gt, "<"
        elif isinstance(m, at.Le):
            hi = m.le
        elif isinstance(m, at.Lt):
            hi, hi_op = m.lt, "<"
        elif isinstance(m, at.Interval):
            return range_text([x for x in (at.Ge(m.ge) if m.ge is not None else None,
                                           at.Gt(m.gt) if m.gt is not None else None,
                                           at.Le(m.le) if m.le is not None else None,
                                           at.Lt(m.lt) if m.lt is not None else None) if x])
    if lo is not None and hi is not None:
        return f"{_num(lo)} {lo_op} value {hi_op} {_num(hi)}"
    if lo is not None:
        return f"value {'>=' if lo_op == '<=' else '>'} {_num(lo)}"
    if hi is not None:
        return f"value {hi_op} {_num(hi)}"
    return None


def _length(metadata: Sequence[Any]) -> tuple[int | None, int | None]:
    lo = hi = None
    for m in metadata:
        if isinstance(m, at.MinLen):
            lo = m.min_length
        elif isinstance(m, at.MaxLen):
            hi = m.max_length
    return lo, hi


def wanted(annotation: Any, metadata: Sequence[Any] = ()) -> str:
    """What a type allows, in words: ``a number``, ``a list of 2 numbers``, ``a table``."""
    annotation, more = _unwrap(annotation)
    metadata = [*metadata, *more]
    origin = typing.get_origin(annotation)
    if annotation is bool:
        return "true or false"
    if annotation is int:
        return "an integer"
    if annotation is float:
        return "a number"
    if annotation is str:
        return "a string"
    if origin is Literal:
        return "one of: " + ", ".join(map(str, typing.get_args(annotation)))
    if origin in (list, tuple) or annotation in (list, tuple):
        args = typing.get_args(annotation)
        item = wanted(args[0]) if args and args[0] is not Ellipsis else "a value"
        plural = {"a number": "numbers", "an integer": "integers", "a string": "strings",
                  "a table": "tables", "true or false": "booleans"}.get(item, "values")
        lo, hi = _length(metadata)
        count = (f"{lo} " if lo is not None and lo == hi else
                 f"{lo} to {hi} " if lo is not None and hi is not None else "")
        return f"a list of {count}{plural}"
    if origin in (dict, Mapping) or annotation in (dict, Mapping) or (
            isinstance(annotation, type) and issubclass(annotation, BaseModel)):
        return "a table"
    return "a value"


def allowed_keys(model: type[BaseModel]) -> list[str]:
    return [f.alias or name for name, f in model.model_fields.items()]


# -- errors -------------------------------------------------------------------------------

_TYPE_ERRORS = {"float_type", "int_type", "int_from_float", "string_type", "bool_type",
                "list_type", "tuple_type", "dict_type", "model_type", "model_attributes_type",
                "float_parsing", "int_parsing", "bool_parsing", "is_instance_of"}
_RANGE_ERRORS = {"greater_than", "greater_than_equal", "less_than", "less_than_equal"}


def problems(exc: ValidationError, root: type[BaseModel], prefix: str = "", *,
             unknown: Any = None, missing: Any = None) -> list[ScenarioError]:
    """One ScenarioError per error of ``exc`` (validating ``root``), keys under ``prefix``.

    ``unknown(table_key, name, allowed) -> (key, message)`` words an unknown key (kinds'
    parameters say ``unknown parameter``); the default says ``unknown key``. Likewise
    ``missing(table_key, name) -> (key, message) | None`` words a missing required key.
    """
    out: list[ScenarioError] = []
    for error in exc.errors(include_url=False):
        loc = list(error["loc"])
        is_key = bool(loc) and loc[-1] == "[key]"
        where = loc[:-1] if is_key else loc
        key = _key(prefix, where)
        value = error.get("input")
        kind = error["type"]
        if kind == "extra_forbidden":
            table = _field_type(root, loc[:-1])
            allowed = (allowed_keys(table[0]) if table and isinstance(table[0], type)
                       and issubclass(table[0], BaseModel) else [])
            name = loc[-1]
            if unknown is not None:
                key, message = unknown(_key(prefix, loc[:-1]), name, allowed)
            else:
                message = unknown_key(name, allowed)
            out.append(ScenarioError(message, key=key or None))
            continue
        found = _field_type(root, loc)
        annotation, metadata = found if found else (None, [])
        ctx = error.get("ctx") or {}
        worded = missing(_key(prefix, loc[:-1]), loc[-1]) if kind == "missing" and \
            missing is not None and loc else None
        if worded is not None:
            key, message = worded
        elif kind == "missing":
            message = "required key is missing"
        elif kind == "string_pattern_mismatch" and ctx.get("pattern") in _RULES:
            message = (f"name {show(value) if isinstance(value, str) else describe(value)} "
                       f"is not allowed: use {_RULES[ctx['pattern']]}")
        elif kind in _TYPE_ERRORS and found:
            rng = range_text(metadata) if annotation in (int, float) else None
            allowed = f"; allowed: {rng}{_unit(metadata)}" if rng else ""
            message = f"expected {wanted(annotation, metadata)}, got {describe(value)}{allowed}"
        elif kind in _RANGE_ERRORS:
            rng = range_text(metadata) or range_text(_from_ctx(ctx)) or "a value in range"
            message = f"{value!r} is out of range: " \
                      f"expected {rng}{_unit(metadata)}"
        elif kind in ("too_short", "too_long"):
            lo, hi = _length(metadata)
            if lo is not None and lo == hi:  # a fixed length: [x, y], [x, y, w, h]
                message = f"expected {wanted(annotation, metadata)}, got {describe(value)}"
            else:
                n = ctx.get("min_length")
                message = f"{len(value)} entries; the limit is {ctx.get('max_length')}" \
                    if kind == "too_long" else \
                    f"at least {n} {'entry is' if n == 1 else 'entries are'} needed"
        elif kind == "literal_error":
            choices = ", ".join(map(repr, typing.get_args(annotation))) if found else \
                ctx.get("expected", "")
            message = f"{show(value)} is not one of: {choices}"
        elif kind == "finite_number":
            message = f"{value} is not allowed: expected a finite number"
        elif kind in ("value_error", "assertion_error"):
            message = str(ctx.get("error", error["msg"]))
        elif kind in _TYPE_ERRORS:
            message = f"{error['msg'].lower()}, got {describe(value)}"
        else:  # a plugin's own custom error (PydanticCustomError): its message is its own
            message = error["msg"]
        out.append(ScenarioError(message, key=key or None))
    return out


def _from_ctx(ctx: Mapping[str, Any]) -> list[Any]:
    return [cls(ctx[name]) for name, cls in (("ge", at.Ge), ("gt", at.Gt), ("le", at.Le),
                                             ("lt", at.Lt)) if name in ctx]


def _key(prefix: str, loc: Sequence[Any]) -> str:
    key = prefix
    for part in loc:
        key = f"{key}[{part}]" if isinstance(part, int) else join_key(key, part)
    return key


def did_you_mean(name: Any, allowed: Sequence[str]) -> str:
    close = difflib.get_close_matches(str(name), list(allowed), n=1)
    return f"; did you mean '{close[0]}'?" if close else ""


def unknown_key(name: Any, allowed: Sequence[str]) -> str:
    from .limits import key_part

    listed = f"allowed keys: {', '.join(sorted(allowed))}" if allowed else "no keys allowed"
    return f"unknown key '{key_part(name)}' ({listed}){did_you_mean(name, allowed)}"


# -- one schema for Python callers too ----------------------------------------------------

_FIELDS: dict[tuple[type[BaseModel], str], tuple[Any, TypeAdapter[Any]]] = {}


def _field_adapter(schema: type[BaseModel], name: str) -> tuple[Any, TypeAdapter[Any]]:
    if (schema, name) not in _FIELDS:
        field = schema.model_fields[name]
        extra = (Field(description=field.description),) if field.description else ()
        parts = (*field.metadata, *extra)
        annotation = Annotated[(field.annotation, *parts)] if parts else field.annotation
        _FIELDS[schema, name] = annotation, TypeAdapter(annotation)
    return _FIELDS[schema, name]


def check_field(schema: type[BaseModel], name: str, value: Any,
                key: str | None = None) -> Any:
    """``value`` validated against field ``name`` of ``schema``: its type, bounds and
    choices, as a scenario's table is validated; a :class:`ParameterError` (a ValueError)
    under ``key`` (default ``name``) in the words of a scenario error otherwise.

    A component made directly in Python checks its arguments with this, so that each
    bound is written once, in the kind's schema, and says the same thing both ways."""
    annotation, adapter = _field_adapter(schema, name)
    try:
        return adapter.validate_python(value)
    except ValidationError as exc:
        first = problems(exc, annotation, key or name)[0]
    raise ParameterError(first.detail, key=first.key)


def schema_validator(schema: type[BaseModel], name: str | None = None) -> Any:
    """An attrs validator checking an attribute against field ``name`` of ``schema``
    (default: the attribute's alias or name) with :func:`check_field`."""
    def validate(instance: Any, attribute: Any, value: Any) -> None:
        field = name or attribute.alias or attribute.name
        check_field(schema, field, value)
    return validate
