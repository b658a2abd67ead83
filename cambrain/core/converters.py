"""Strict converters for the fields of plugin components (attrs), for Python callers.

A scenario's parameters are checked against the kind's declared schema
(:mod:`cambrain.core.params`) before a factory runs; these guard a component made directly
in Python, where ``converter=float`` would read ``true`` as 1.0 and ``"800"`` as 800.0.
They accept only what TOML means by the type (a bool is not a number; an integer-valued
float is not an integer) and name the field in the message.
"""

from __future__ import annotations

import math
from typing import Any

import attrs

from .limits import MAX_PARAMETER

#: magnitude beyond which a parameter could overflow during a long run (core/limits')
LARGEST = MAX_PARAMETER


def is_number(value: object) -> bool:
    """A finite int or float that is not a bool: what a scenario means by a number."""
    return (isinstance(value, int | float) and not isinstance(value, bool)
            and math.isfinite(value))


def _name(field: attrs.Attribute) -> str:
    """The parameter's name in a scenario: its alias (``value`` for ``value_``) if it has one."""
    return field.alias or field.name


def _number(value: Any, field: attrs.Attribute) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{_name(field)} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{_name(field)}: {value!r} is not allowed: expected a finite number")
    if abs(value) > LARGEST:  # worded as a schema's bound (core/validation.py)
        raise ValueError(f"{_name(field)}: {value!r} is out of range: expected "
                         f"-{LARGEST:g} <= value <= {LARGEST:g}")
    return value


def _integer(value: Any, field: attrs.Attribute) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{_name(field)} must be an integer, got {value!r}")
    return value


def _boolean(value: Any, field: attrs.Attribute) -> bool:
    if not isinstance(value, bool):
        raise ValueError(f"{_name(field)} must be true or false, got {value!r}")
    return value


number = attrs.Converter(_number, takes_field=True)
integer = attrs.Converter(_integer, takes_field=True)
boolean = attrs.Converter(_boolean, takes_field=True)


def _optional_number(value: Any, field: attrs.Attribute) -> float | None:
    return None if value is None else _number(value, field)


optional_number = attrs.Converter(_optional_number, takes_field=True)
