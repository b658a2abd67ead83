"""The catalogue as a whole: at least 100 named hostile cases, with unique names."""

from __future__ import annotations

import importlib
import pkgutil

import tests.hostile as hostile

MINIMUM = 100


def all_cases() -> list:
    cases = []
    for info in pkgutil.iter_modules(hostile.__path__):
        if info.name.startswith("test_") and info.name != "test_catalogue":
            module = importlib.import_module(f"tests.hostile.{info.name}")
            cases += list(getattr(module, "CASES", []))
    return cases


def test_the_catalogue_has_at_least_100_named_cases():
    cases = all_cases()
    names = [case.name for case in cases]
    assert len(set(names)) == len(names), "case names must be unique"
    assert len(cases) >= MINIMUM, f"{len(cases)} cases; the issue asks for {MINIMUM}"
