"""How ``cambrain sweep --set KEY=V1,V2`` splits its values (no runs)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from cambrain.cli.sweep_cmd import parse_grid, toml_text
from cambrain.core import CambrainError
from cambrain.core.scenario import parse_override


def values(item):
    [(key, vs)] = parse_grid([item])
    return key, [parse_override(f"{key}={text}")[1] for _, text in vs], [lbl for lbl, _ in vs]


@pytest.mark.parametrize("item, expected, labels", [
    ("arbiter.kind=masm,priority,random", ["masm", "priority", "random"],
     ["masm", "priority", "random"]),
    ("scenario.dt=0.1, 0.2", [0.1, 0.2], ["0.1", "0.2"]),
    ("a.n=1,2,3", [1, 2, 3], ["1", "2", "3"]),
    ("a.n=1, x", [1, "x"], ["1", "x"]),  # not TOML: split on commas
    ('a.s="x"', ["x"], ["x"]),
    ('a.s="a,b","c"', ["a,b", "c"], ["a,b", "c"]),  # a comma inside a string stays
    ("arena.size=[800,800]", [[800, 800]], ["[800, 800]"]),
    ("arena.size=[800,800],[1200,1200]", [[800, 800], [1200, 1200]],
     ["[800, 800]", "[1200, 1200]"]),
    ("backend.noise={ir=0.2, light=0.1}", [{"ir": 0.2, "light": 0.1}],
     ["{ir = 0.2, light = 0.1}"]),
    ("a.b=true,false", [True, False], ["true", "false"]),
])
def test_values(item, expected, labels):
    key, got, got_labels = values(item)
    assert key == item.split("=")[0] and got == expected and got_labels == labels


@pytest.mark.parametrize("item, message", [
    ("scenario.seed=5,6", "--seeds"),
    ("scenario={seed=5}", "--seeds"),
    ("a.b=", "no values"),
    ("a.b", "must look like"),
])
def test_refused(item, message):
    with pytest.raises(CambrainError, match=message):
        parse_grid([item])


def test_a_key_given_twice_is_refused():
    with pytest.raises(CambrainError, match="twice"):
        parse_grid(["a.b=1", "a.b=2"])


toml_values = st.recursive(
    st.booleans() | st.integers(-2**63, 2**63 - 1)
    | st.floats(allow_nan=False, allow_infinity=False) | st.text(),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(), inner, max_size=3),
    max_leaves=8)


def same(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a):
        return math.isnan(b)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(map(same, a, b))
    if isinstance(a, dict):
        return (isinstance(b, dict) and a.keys() == b.keys()
                and all(same(a[k], b[k]) for k in a))
    return type(a) is type(b) and a == b


@given(toml_values)
def test_toml_text_round_trips_through_the_override_parser(value):
    assert same(parse_override(f"k={toml_text(value)}")[1], value)


@pytest.mark.parametrize("text", ["nan", "inf", "-inf", "[1.0, nan]"])
def test_a_value_that_is_not_finite_is_refused(text):
    """The override parser refuses NaN and infinities (they cannot last through a run)."""
    from cambrain.core import ScenarioError

    with pytest.raises(ScenarioError, match="finite"):
        parse_override(f"k={text}")
