"""Building a component from a scenario table: call its factory, and when it refuses,
say which key of the scenario was wrong, with the value and what is allowed.

Plugin factories raise plain ``ValueError``/``TypeError`` (or Python's own conversion
errors); this module turns those into a ``ScenarioError`` on the right key path.
"""

from __future__ import annotations

import difflib
import inspect
import re
from collections.abc import Callable, Container, Iterable, Mapping, Sequence
from typing import Any

import attrs

from .errors import ScenarioError
from .interfaces import Bindable, BuildContext
from .tables import show


def instantiate(factory: Any, params: dict[str, Any], key: str,
                context: BuildContext | None = None, *,
                outer: Mapping[str, str] | None = None,
                format_keys: Sequence[str] = ()) -> Any:
    """Call a plugin factory with a scenario table's parameters; bad ones -> ScenarioError.

    ``key`` is the table's key path. ``outer`` maps parameters the core supplies from
    elsewhere in the scenario (the backend's ``arena``, ``robot``, ``dt``) to their own keys,
    so that an error about one of them names, say, ``robot.start.at``. ``format_keys`` are
    the table's keys that are not parameters (a behaviour's ``preconditions``...); an
    unknown parameter's message lists them too.

    A ``ValueError`` whose message starts with a parameter's name (``speed must be...``,
    ``noise.ir must be ...``) is reported under that parameter's key.
    """
    outer = outer or {}
    try:
        obj = factory(**params)
    except TypeError as exc:
        attribute = exc.args[1] if len(exc.args) > 1 else None
        if isinstance(attribute, attrs.Attribute):  # attrs' instance_of: (message, field, ...)
            name = getattr(attribute, "alias", None) or attribute.name.lstrip("_")
            wanted = exc.args[2] if len(exc.args) > 2 else None
            types = wanted if isinstance(wanted, tuple) else (wanted,)
            if all(isinstance(t, type) for t in types):
                message = (f"{show(params.get(name))} is not a "
                           f"{' or '.join(_WANTED.get(t, t.__name__) for t in types)}")
            else:
                message = str(exc.args[0])
            raise ScenarioError(message, key=_param_path(key, name, outer)) from None
        culprit = None
        if not _unknown_params(factory, params) and not _missing_params(factory, params):
            culprit = _failed_conversion(factory, params)  # float([1, 2]) is a TypeError
        if culprit is not None:
            name, message = culprit
            raise ScenarioError(message, key=_param_path(key, name, outer)) from None
        raise ScenarioError(explain_type_error(factory, params, exc, format_keys, outer),
                            key=key) from None
    except ScenarioError as exc:
        raise _relocated(exc, key, outer) from None
    except ValueError as exc:
        culprit = _failed_conversion(factory, params)
        if culprit is not None:
            name, message = culprit
            raise ScenarioError(message, key=_param_path(key, name, outer)) from None
        name = _named_param(factory, params, str(exc)) or _failed_validator(factory, params, exc)
        raise ScenarioError(str(exc), key=_param_path(key, name, outer)) from None
    if context is not None and isinstance(obj, Bindable):
        try:
            obj.bind(context)
        except ScenarioError as exc:
            raise _relocated(exc, key, outer) from None
        except (ValueError, TypeError, OSError) as exc:
            name = _named_param(factory, params, str(exc))
            raise ScenarioError(str(exc), key=_param_path(key, name, outer)) from None
    return obj


def _param_path(key: str, name: str | None, outer: Mapping[str, str]) -> str:
    """The key of parameter ``name`` (maybe dotted: ``noise.ir``) of the table at ``key``."""
    if not name:
        return key
    head, dot, rest = name.partition(".")
    if head in outer:
        return f"{outer[head]}{dot}{rest}"
    return f"{key}.{name}"


def _relocated(exc: ScenarioError, key: str, outer: Mapping[str, str]) -> ScenarioError:
    """A plugin's ScenarioError, its key made a full key path."""
    head = (exc.key or "").split(".")[0].split("[")[0]
    if head in outer:
        return ScenarioError(exc.detail, key=_param_path(key, exc.key, outer), file=exc.file)
    return exc.located(key_prefix=key)


def _named_param(factory: Any, params: Mapping[str, Any], message: str) -> str | None:
    """``pi`` for "pi must be > 0", ``noise.ir`` for "noise.ir must be in [0, 1]"; else None.

    The name may be a given parameter or one the factory accepts (left at its default).
    """
    named = []
    for p in dict.fromkeys([*params, *_accepted(factory)]):
        if message.startswith((f"{p} ", f"'{p}'", f"{p}:", f"{p}=")):
            named.append(p)
        elif message.startswith(f"{p}."):
            sub = re.match(rf"{re.escape(p)}(\.\w+)+", message)
            if sub:
                named.append(sub.group(0))
    return named[0] if len(named) == 1 else None


_WANTED = {float: "float", int: "integer", str: "string", bool: "boolean", list: "list",
           tuple: "list", dict: "table"}
_WANTED_TYPES = {"float": "float", "int": "integer", "str": "string", "bool": "boolean",
                 "tuple[int, ...]": "list of integers", "tuple[float, ...]": "list of numbers",
                 "tuple[str, ...]": "list of strings"}

#: Python's own words when a conversion fails (``int("x")``, ``float([1])``, ``tuple(3)``).
_RAW_CONVERSION = re.compile(r"invalid literal for|could not convert|argument must be|"
                             r"object is not iterable|object cannot be interpreted")


def _init_fields(factory: Any) -> dict[str, Any]:
    """An attrs class's constructor parameters -> their fields (empty for anything else)."""
    if not (isinstance(factory, type) and attrs.has(factory)):
        return {}
    return {(getattr(f, "alias", None) or f.name.lstrip("_")): f
            for f in attrs.fields(factory) if f.init}


def _plain_converter(field: Any) -> Callable[[Any], Any] | None:
    """A field's converter as a one-argument function (None if it has none, or it needs
    the instance or the field: those cannot be tried on a value alone)."""
    convert = getattr(field, "converter", None)
    if isinstance(convert, attrs.Converter):
        if convert.takes_self or convert.takes_field:
            return None
        convert = convert.converter
    return convert if callable(convert) else None


def _failed_conversion(factory: Any, params: Mapping[str, Any]) -> tuple[str, str] | None:
    """Which given parameter its attrs field's converter refuses, and a message saying so."""
    fields = _init_fields(factory)
    for name, value in params.items():
        field = fields.get(name)
        convert = _plain_converter(field)
        if convert is None:
            continue
        try:
            convert(value)
        except (TypeError, ValueError) as exc:
            if isinstance(convert, type):
                wanted = _WANTED.get(convert, convert.__name__)
            elif not _RAW_CONVERSION.search(str(exc)):  # a converter that explains itself
                return name, str(exc)
            else:  # int() or float() failing inside the converter
                wanted = _WANTED_TYPES.get(str(field.type))
            if wanted is None:
                return name, f"{show(value)} is not valid: {exc}"
            return name, f"{show(value)} is not a valid {wanted}"
        except Exception:  # a converter's own bug: not the value's fault
            continue
    return None


def _failed_validator(factory: Any, params: Mapping[str, Any], exc: ValueError) -> str | None:
    """The parameter whose attrs validator, run on its own, raises the message ``exc`` has."""
    fields = _init_fields(factory)
    found = []
    for name, value in params.items():
        field = fields.get(name)
        if field is None or field.validator is None:
            continue
        try:
            convert = _plain_converter(field)
            field.validator(None, field, value if convert is None else convert(value))
        except Exception as own:  # validators written for an instance
            if str(own) == str(exc):
                found.append(name)
    return found[0] if len(found) == 1 else None


def _signature(factory: Any) -> inspect.Signature | None:
    try:
        return inspect.signature(factory)
    except (TypeError, ValueError):  # a builtin or C factory: nothing known
        return None


def _keywords(sig: inspect.Signature) -> list[inspect.Parameter]:
    return [p for p in sig.parameters.values()
            if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]


class _Everything:
    def __contains__(self, name: object) -> bool:
        return True


def accepted_parameters(factory: Any) -> Container[str] | None:
    """The parameter names a factory takes; everything for ``**kwargs``; None if unknown."""
    sig = _signature(factory)
    if sig is None:
        return None
    if any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values()):
        return _Everything()
    return {p.name for p in _keywords(sig)}


def _accepted(factory: Any) -> list[str]:
    """The keyword parameters a factory takes (none known if it has no signature)."""
    sig = _signature(factory)
    return [] if sig is None else [p.name for p in _keywords(sig) if not p.name.startswith("_")]


def _missing_params(factory: Any, params: Mapping[str, Any]) -> list[str]:
    """Required parameters (no default) that were not given."""
    sig = _signature(factory)
    return [] if sig is None else [p.name for p in _keywords(sig)
                                   if p.default is p.empty and p.name not in params]


def _unknown_params(factory: Any, params: Mapping[str, Any]) -> list[str]:
    sig = _signature(factory)
    if sig is None or any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values()):
        return []
    return [k for k in params if k not in sig.parameters]


def explain_type_error(factory: Any, params: dict[str, Any], exc: TypeError,
                       format_keys: Sequence[str] = (), hidden: Iterable[str] = ()) -> str:
    """Why a factory refused its parameters: an unknown or missing one, with what it takes.

    ``hidden`` parameters (supplied by the core, not by the table) are not listed.
    """
    sig = _signature(factory)
    if sig is None:
        return f"bad parameters {sorted(params)}: {exc}"
    hidden = set(hidden)
    accepted = [p for p in sig.parameters if not p.startswith("_") and p not in hidden]
    accepts = f"this kind accepts: {', '.join(accepted) or 'no parameters'}"
    if format_keys:
        accepts += f"; the scenario format's keys: {', '.join(format_keys)}"
    unknown = _unknown_params(factory, params)
    if unknown:
        close = difflib.get_close_matches(unknown[0], [*accepted, *format_keys], n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        return f"unknown parameter '{unknown[0]}' ({accepts}){hint}"
    missing = _missing_params(factory, params)
    if missing:
        return f"required parameter '{missing[0]}' is missing ({accepts})"
    return f"{exc} ({accepts})"
