"""The observation and action shared by the Gymnasium environment and the ``policy`` kind
(``cambrain/core/observation.py``): invariants over any spec and any action."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cambrain.core import Action, BackendSpec, Percept, Reading
from cambrain.core.observation import BATTERY, ObservationLayout

readings = st.lists(
    st.tuples(st.sampled_from(["ir", "light", "range", "sonar", "bumper"]),
              st.integers(1, 24), st.floats(-1e4, 1e4), st.floats(1e-3, 1e4),
              st.sampled_from(["float64", "int64", "float32"])),
    min_size=1, max_size=4, unique_by=lambda r: r[0])


def spec_of(rows, max_speed: float) -> BackendSpec:
    return BackendSpec(readings=[Reading(name, (size,), low, low + span, dtype=dtype)
                                 for name, size, low, span, dtype in rows],
                       action=Action(max_speed))


@given(readings, st.floats(1.0, 1e4), st.floats(0.0, 1.0), st.data())
def test_an_observation_has_every_declared_reading_and_the_battery(rows, max_speed, level,
                                                                     data):
    spec = spec_of(rows, max_speed)
    layout = ObservationLayout.from_spec(spec)
    values = {r.name: data.draw(st.lists(st.floats(r.low, r.high), min_size=r.size,
                                         max_size=r.size)) for r in spec.readings}
    percept = Percept({k: np.array(v) for k, v in values.items()}, battery=level * 100,
                      battery_max=100.0)
    obs = layout.observe(percept)
    assert set(obs) == {*spec.reading_names, BATTERY}
    for r in spec.readings:
        assert obs[r.name].shape == r.shape and obs[r.name].dtype == np.dtype(r.dtype)
        assert obs[r.name].flags.writeable  # a fresh copy: the caller may change it
    assert obs[BATTERY].tolist() == [pytest.approx(level)]


@given(st.floats(1.0, 1e4), st.sampled_from(["fraction", "mm/s"]),
       st.lists(st.floats(-1e12, 1e12), min_size=2, max_size=2))
def test_any_finite_action_becomes_a_command_within_the_speed_limit(max_speed, units, action):
    layout = ObservationLayout.from_spec(spec_of([("ir", 8, 0.0, 1.0, "float64")], max_speed),
                                         units)
    cmd = layout.command(action)
    assert max(abs(cmd.left), abs(cmd.right)) <= max_speed
    scale = max_speed if units == "fraction" else 1.0
    for given_, got in zip(action, (cmd.left, cmd.right), strict=True):
        if abs(given_ * scale) <= max_speed:
            assert got == pytest.approx(given_ * scale)  # within the range: unchanged


@given(st.lists(st.sampled_from([math.nan, math.inf, -math.inf, 0.5]), min_size=2,
                max_size=2).filter(lambda a: not all(map(math.isfinite, a))))
def test_a_non_finite_action_is_refused(action):
    layout = ObservationLayout.from_spec(spec_of([("ir", 8, 0.0, 1.0, "float64")], 80.0))
    with pytest.raises(ValueError, match="finite"):
        layout.command(action)


def test_a_reading_called_battery_is_refused():
    with pytest.raises(ValueError, match="reading called 'battery'"):
        ObservationLayout.from_spec(spec_of([("battery", 1, 0.0, 1.0, "float64")], 80.0))
