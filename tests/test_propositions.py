"""The built-in proposition kinds: their truth values, and bad parameters caught at check."""

from __future__ import annotations

import numpy as np
import pytest

from cambrain.cli import main
from cambrain.core import Percept, Pose
from cambrain.plugins.propositions.sensors import BatteryBelow, FactCompare, Threshold

from .conftest import ARENAS


def percept(ir=0.0, light=500.0, battery=1000.0, **info) -> Percept:
    ir = np.broadcast_to(ir, 8)
    return Percept({"ir": ir, "light": np.full(8, light)}, battery=battery, battery_max=2500.0,
                   pose=Pose(0.0, 0.0, 0.0), info=info)


def test_threshold_compares_the_reduced_reading_with_its_bound():
    close = Threshold(reading="ir", reduce="max", above=700)
    assert close.value(percept(ir=701)) == 1.0 and close.value(percept(ir=700)) == 0.0
    front = Threshold(reading="ir", reduce="max", above=700, index=[2, 3])
    assert front.value(percept(ir=[1023, 0, 0, 0, 0, 0, 0, 0])) == 0.0
    assert front.value(percept(ir=[0, 0, 0, 1023, 0, 0, 0, 0])) == 1.0
    dark = Threshold(reading="light", reduce="min", below=100)
    assert dark.value(percept(light=50)) == 1.0


def test_fact_and_battery_propositions():
    near = FactCompare(fact="distance_to_light", value=800)
    assert near.value(percept(distance_to_light=799.0)) == 1.0
    assert near.value(percept(distance_to_light=801.0)) == 0.0
    with pytest.raises(KeyError, match="reports no fact 'distance' \\(it reports: "
                                       "distance_to_light\\)"):
        FactCompare(fact="distance", value=1).value(percept(distance_to_light=1.0))
    assert BatteryBelow(0.5).value(percept(battery=1000)) == 1.0


@pytest.mark.parametrize("override, fragment", [
    ('sensors.light_low.above="700"', "key 'sensors.light_low.above': expected a number, "
                                      "got string '700'; allowed: -1e+12 <= value <= 1e+12"),
    ("sensors.light_low.above=true", "expected a number, got boolean True; allowed: "
                                     "-1e+12 <= value <= 1e+12"),
    ("sensors.obstacles_close.index=[9]", "index must list sensor numbers 0..7"),
])
def test_bad_bounds_are_caught_by_check(override, fragment, capsys):
    assert main(["check", str(ARENAS / "simple.toml"), "--set", override]) == 2
    assert fragment in capsys.readouterr().err


def test_a_misspelt_fact_is_caught_by_check_and_the_backend_lists_its_facts(capsys):
    assert main(["check", str(ARENAS / "simple.toml"),
                 "--set", "sensors.near_recharge.fact=distance_to_lite"]) == 2
    err = capsys.readouterr().err
    assert "key 'sensors.near_recharge.fact': fact 'distance_to_lite' is not reported" in err
    assert "distance_to_light, in_recharge_area" in err


def test_the_khepera_backend_reports_exactly_the_facts_it_declares():
    from cambrain.core import MotorCommand, build, load_scenario

    backend = build(load_scenario(ARENAS / "chaotic.toml")).backend
    for percept in (backend.reset(3), backend.step(MotorCommand(50.0, 40.0))):
        assert sorted(percept.info) == sorted(backend.spec().fact_names)
