"""The mirror in training (``--param mirror=true``): evolution runs a module exactly as a
scenario's ``mirror = true`` runs it, so that it is selected for the reflex it will be."""

from __future__ import annotations

import attrs
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from cambrain.core import Arena, BuildContext, RobotSpec, default_registry, load_scenario
from cambrain.plugins.codi import CoDiModule, load_shipped, save_module
from cambrain.plugins.codi.controller import Controller
from cambrain.plugins.codi.mirror import Mirror, right_side_stronger
from cambrain.plugins.khepera.spec import READINGS, khepera_spec

from .test_science_mirror import _percept

POSES = next(r for r in READINGS if r.name == "ir").poses


def _context() -> BuildContext:
    return BuildContext(arena=Arena(1000, 1000), robot=RobotSpec(100, 100, 0.0), dt=0.1,
                        seed=1, base_dir=".", spec=khepera_spec())
stimuli = st.lists(st.floats(0.0, 1.0), min_size=8, max_size=8)


@settings(max_examples=200, deadline=None)
@given(st.lists(stimuli, min_size=1, max_size=6))
def test_the_batch_mirror_is_the_stronger_side_row_by_row(rows):
    s = np.array(rows)
    expected = [right_side_stronger(r, POSES) for r in s]
    assert Mirror(POSES).flipped(s).tolist() == expected


@settings(max_examples=300, deadline=None)
@given(stimuli, st.integers(0, 7), st.integers(0, 7))
def test_one_robots_mirror_in_floats_is_the_arrays(row, a, b):
    """``flipped_one`` (what a run's module asks each step it acts) sums in floats as
    numpy sums fewer than 8 values; ties made on purpose (two sensors' stimulus equal)."""
    row[a] = row[b]
    s = np.array(row)
    mirror = Mirror(POSES)
    assert mirror.flipped_one(s) is bool(mirror.flipped(s)[0])
    assert mirror.flipped_one(s) == right_side_stronger(s, POSES)
    assert mirror.flipped_one(np.zeros(8)) is False  # nothing seen: as evolved


def test_training_mirrored_is_the_scenario_mirror_on_every_robot(tmp_path):
    """The task's batched evaluation with mirror = true drives each robot as a scenario's
    mirrored module would: the same wheels for the same readings, robot by robot (the
    shipped avoider with deterministic input coding, so that the spikes do not depend on
    how robots share a random stream)."""
    shipped = load_shipped("avoid_obstacle")
    module = attrs.evolve(shipped, io=attrs.evolve(shipped.io, coding="deterministic"))
    path = save_module(tmp_path / "avoid.json", module)
    for seed in range(5):
        rng = np.random.default_rng(seed)
        alone = [CoDiModule(str(path), mirror=True) for _ in range(3)]
        for m in alone:
            m.bind(_context())
            m.reset(np.random.default_rng(0))
        batch = Controller.for_module(module, khepera_spec(), copies=3)
        batch.reset(np.random.default_rng(0))
        mirror = Mirror(POSES)
        for _ in range(25):
            ir = rng.uniform(0, 1023, (3, 8)) * (rng.random((3, 8)) < 0.5)
            together = mirror.act(batch, ir)
            each = [m.act(_percept(r)) for m, r in zip(alone, ir, strict=True)]
            assert together.tolist() == [[c.left, c.right] for c in each]


def test_a_task_trained_mirrored_says_so_and_old_checkpoints_still_match():
    factory = default_registry().factory("tasks", "avoid_obstacle")
    trained = factory(mirror=True, coding="bernoulli").describe()
    assert trained["mirror"] is True and trained["coding"] == "bernoulli"
    assert not {"mirror", "coding"} & set(factory().describe())


def test_the_shipped_modules_were_trained_as_the_arenas_run_them():
    """Both shipped modules were evolved mirrored (the arenas set mirror = true on both),
    and the avoider with the Bernoulli input coding its file declares."""
    for name in ("avoid_obstacle", "follow_light"):
        made = load_shipped(name).made
        assert made["task_params"]["mirror"] is True, name
        assert "--param mirror=true" in made["command"]
        for arena in ("simple", "noisy", "chaotic"):
            sc = load_scenario(f"arenas/{arena}.toml")
            behaviour = next(b for b in sc.behaviors.values() if b.params.get("module") == name)
            assert behaviour.params.get("mirror") is True, (arena, name)
    assert load_shipped("avoid_obstacle").io.coding == "bernoulli"
