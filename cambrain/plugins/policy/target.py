"""Find the callable a ``policy`` behaviour names: ``"package.module:function"``.

Only an importable module is named (a dotted module path, never a file path), and only
attributes of it (``module:Class.method`` works); a class is instantiated once, with no
arguments, and its instance is the policy. Every refusal starts with ``callable`` so that
the build reports it under the behaviour's ``callable`` key.
"""

from __future__ import annotations

import importlib
import re
from typing import Any

_DOTTED = re.compile(r"^[A-Za-z_]\w*(\.[A-Za-z_]\w*)*$")


def resolve(spec: Any) -> Any:
    """The policy object ``spec`` names; a ValueError saying what is wrong otherwise."""
    if not isinstance(spec, str):
        raise ValueError(f"callable must be a string 'package.module:function', got {spec!r}")
    module_name, sep, attr = spec.partition(":")
    if not sep or not _DOTTED.match(module_name) or not _DOTTED.match(attr):
        raise ValueError(f"callable must look like 'package.module:function' (dotted names "
                         f"only), got {spec!r}")
    try:
        target: Any = importlib.import_module(module_name)
    except Exception as exc:
        raise ValueError(f"callable {spec!r}: module '{module_name}' cannot be imported "
                         f"({type(exc).__name__}: {exc})") from None
    where = module_name
    for part in attr.split("."):
        if not hasattr(target, part):
            raise ValueError(f"callable {spec!r}: '{where}' has no attribute '{part}'")
        target, where = getattr(target, part), f"{where}.{part}"
    if isinstance(target, type):
        try:
            target = target()
        except Exception as exc:
            raise ValueError(f"callable {spec!r}: the class cannot be instantiated without "
                             f"arguments ({type(exc).__name__}: {exc})") from None
    if not callable(target):
        raise ValueError(f"callable {spec!r} is a {type(target).__name__}, not callable")
    return target
