"""``mirror = true`` on a CoDi behaviour: one reflex, run bilaterally symmetric
(cambrain/plugins/codi/mirror.py), with the real shipped avoider grown and stepped."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.core import Arena, BuildContext, Percept, RobotSpec, load_scenario, run_scenario
from cambrain.plugins.codi import CoDiModule
from cambrain.plugins.codi.mirror import mirror_permutation, right_side_stronger
from cambrain.plugins.khepera.spec import READINGS, khepera_spec

from .conftest import ARENAS

POSES = next(r for r in READINGS if r.name == "ir").poses
PERM = mirror_permutation(POSES)


def _bound(**params):
    """A codi behaviour bound as a scenario binds it: against the Khepera's declared spec."""
    module = CoDiModule("avoid_obstacle", **params)
    module.bind(BuildContext(arena=Arena(1000, 1000), robot=RobotSpec(100, 100, 0.0), dt=0.1,
                             seed=1, base_dir=".", spec=khepera_spec()))
    return module


def _percept(ir):
    return Percept(readings={"ir": np.asarray(ir, dtype=float)}, battery=1.0,
                   battery_max=1.0)


def _turn(module, ir, steps=3):
    """Left minus right wheel speed after a few control steps from a fresh state (> 0:
    turning right)."""
    module.reset(np.random.default_rng(0))
    for _ in range(steps):
        cmd = module.act(_percept(ir))
    return cmd.left - cmd.right


def test_the_khepera_ring_mirrors_onto_itself():
    assert PERM.tolist() == [5, 4, 3, 2, 1, 0, 7, 6]
    assert np.array_equal(PERM[PERM], np.arange(8))


def test_a_ring_without_mirror_partners_is_refused_by_sensor():
    lopsided = POSES.copy()
    lopsided[0, 1] += 3.0
    with pytest.raises(ValueError, match=r"sensor 0 .* has no partner"):
        mirror_permutation(lopsided)


def test_the_mirrored_avoider_turns_away_from_either_side():
    left_wall = np.zeros(8)
    left_wall[[1, 2]] = 900.0  # ahead on the left
    right_wall = left_wall[PERM]
    plain, mirrored = _bound(), _bound(mirror=True)
    # evolved mirrored (docs/codi.md, round 3), it learnt the left side only: run plain it
    # turns away from an obstacle ahead on its left and not from one on its right ...
    assert _turn(plain, left_wall) > 0 and _turn(plain, right_wall) >= 0
    # ... mirrored, as the arenas run it, it turns away from the obstacle on either side
    assert _turn(mirrored, left_wall) > 0 and _turn(mirrored, right_wall) < 0


@settings(max_examples=25, deadline=None)
@given(st.lists(st.integers(0, 1023), min_size=8, max_size=8))
def test_mirrored_readings_give_mirrored_wheels(ir):
    ir = np.asarray(ir, dtype=float)
    reading = next(r for r in READINGS if r.name == "ir")
    left_heavy = not right_side_stronger(reading.stimulus(ir), POSES)
    if left_heavy == (not right_side_stronger(reading.stimulus(ir[PERM]), POSES)):
        return  # a tie: both count as the left, as evolved
    module = _bound(mirror=True)
    module.reset(np.random.default_rng(0))
    a = module.act(_percept(ir))
    module.reset(np.random.default_rng(0))
    b = module.act(_percept(ir[PERM]))
    assert (a.left, a.right) == (b.right, b.left)


def test_mirror_must_be_a_flag_and_runs_in_a_scenario():
    with pytest.raises(ValueError, match="mirror must be true or false"):
        CoDiModule("avoid_obstacle", mirror="yes")
    scenario = load_scenario(ARENAS / "simple.toml",
                             ["behaviors.avoiding_obstacle.mirror=true",
                              "scenario.max_steps=300"])
    result = run_scenario(scenario)
    assert result.steps == 300 and result.selections["avoiding_obstacle"] > 0
