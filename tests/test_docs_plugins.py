"""docs/plugins.md cannot drift from the hooks (as datasette's docs tests do): every hook of
``cambrain/core/hookspecs.py`` has a section headed by its signature, taken with
``inspect``, and an example implementing it; the registration examples register."""

from __future__ import annotations

import inspect
import re
import types
from pathlib import Path

import pytest

from cambrain.core import Registry, hookspecs

DOC = Path(__file__).resolve().parent.parent / "docs" / "plugins.md"
HEADING = re.compile(r"^## `(cambrain_\w+)(\(.*\))`$", re.M)
HOOKS = {name: fn for name, fn in inspect.getmembers(hookspecs, inspect.isfunction)
         if name.startswith("cambrain_")
         and hasattr(fn, "cambrain_spec")}  # marked with @hookspec


def sections() -> dict[str, tuple[str, str]]:
    """hook name -> (the signature in its heading, the section's text)."""
    text = DOC.read_text()
    found = list(HEADING.finditer(text))
    out = {}
    for i, match in enumerate(found):
        end = found[i + 1].start() if i + 1 < len(found) else len(text)
        nxt = text.find("\n## ", match.end())
        end = min(end, nxt) if nxt >= 0 else end
        out[match.group(1)] = (match.group(2), text[match.end():end])
    return out


def test_the_hookspecs_are_found():
    assert {"cambrain_register_behaviors", "cambrain_step"} <= set(HOOKS)


def test_every_hook_has_a_section_and_every_section_is_a_hook():
    assert set(sections()) == set(HOOKS)


@pytest.mark.parametrize("name", sorted(HOOKS))
def test_each_heading_shows_the_hooks_signature(name):
    heading, _ = sections()[name]
    assert heading == str(inspect.signature(HOOKS[name])), \
        f"docs/plugins.md heads {name} with {heading}"


@pytest.mark.parametrize("name", sorted(HOOKS))
def test_each_section_has_an_example_implementing_its_hook(name):
    _, text = sections()[name]
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert any("@hookimpl" in b and re.search(rf"def {name}\(", b) for b in blocks), name


@pytest.mark.parametrize("name", sorted(n for n in HOOKS if n in hookspecs.REGISTRATION_HOOKS))
def test_the_registration_examples_register_their_kind_with_its_schema(name):
    _, text = sections()[name]
    block = next(b for b in re.findall(r"```python\n(.*?)```", text, re.S) if "@hookimpl" in b)
    if "my_package" in block:
        pytest.skip("the example imports the reader's own package")
    namespace: dict = {}
    exec(compile(block, f"docs/plugins.md:{name}", "exec"), namespace)
    plugin = types.SimpleNamespace(**{name: namespace[name]})
    registry = Registry(builtins=(), entry_points=False, extra=[plugin])
    assert registry.failures == []
    category = hookspecs.REGISTRATION_HOOKS[name]
    [kind] = registry.known(category)
    schema = registry.schema(category, kind)
    assert schema.__name__ in namespace and namespace[schema.__name__] is schema
