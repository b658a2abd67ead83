"""Proof of neutrality (issue 10, part 6): ``examples/cambrain-pointbot`` adds a robot whose
readings are nothing like the Khepera's (16 ranges, no light) and runs a scenario with
built-in propositions, goals, behaviours, MASM and rerun logging, with no change to cambrain.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cambrain.core import History, Registry, build, load_scenario, run_scenario
from cambrain.plugins.rerun import RerunLogger
from tests.plugin_fixtures import write_distribution
from tests.test_rerun_recording import read_recording

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "cambrain-pointbot"
SCENARIO = EXAMPLE / "pointbot.toml"


@pytest.fixture(scope="module")
def pointbot():
    sys.path.insert(0, str(EXAMPLE))
    try:
        import cambrain_pointbot
        yield cambrain_pointbot
    finally:
        sys.path.remove(str(EXAMPLE))


@pytest.fixture(scope="module")
def registry(pointbot):
    return Registry(extra=[pointbot])


@pytest.fixture(scope="module")
def recorded(registry, tmp_path_factory):
    path = tmp_path_factory.mktemp("pointbot") / "pointbot.rrd"
    sc = load_scenario(SCENARIO, registry=registry)
    history = History()
    result = run_scenario(sc, observers=[history, RerunLogger(str(path))], registry=registry,
                          max_steps=1500)
    return result, history, read_recording(path)


def test_the_pointbot_declares_16_ranges_and_no_light(registry):
    run = build(load_scenario(SCENARIO, registry=registry), registry)
    spec = run.backend.spec()
    assert spec.reading_names == ("range",)
    (ranges,) = spec.readings
    assert ranges.shape == (16,) and ranges.poses.shape == (16, 3) and ranges.reach == 300.0
    p = run.backend.reset(0)
    assert p.readings["range"].shape == (16,)
    assert (p.readings["range"] > 0).all() and (p.readings["range"] <= 300.0).all()
    assert run.max_speed == 120.0


def test_the_rays_read_the_distance_to_the_walls(pointbot):
    from cambrain_pointbot.rays import cast, discs, segments

    from cambrain.core import Arena

    arena = Arena(1000.0, 1000.0)
    angles = np.array([0.0, np.pi / 2, np.pi, -np.pi / 2])
    got = cast(np.array([200.0, 300.0]), angles, segments(arena), discs(arena), 2000.0)
    np.testing.assert_allclose(got, [800.0, 700.0, 200.0, 300.0])
    assert cast(np.array([200.0, 300.0]), angles, segments(arena), discs(arena),
                250.0).tolist() == [250.0, 250.0, 200.0, 250.0]


def test_a_scenario_with_propositions_masm_and_rerun_runs_on_the_pointbot(recorded):
    result, history, _ = recorded
    assert result.error is None and result.steps > 500, result
    assert set(result.selections) == {"veering", "cruising", "recharging"}
    assert result.selections["veering"] > 0 and result.selections["cruising"] > 0
    wall_close = np.array([p["wall_close"] for p in history.propositions])
    assert wall_close.any() and not wall_close.all()
    assert result.distance > 1000.0


def test_the_recording_has_the_16_ranges_and_their_rays(recorded):
    result, history, rec = recorded
    for i in range(16):
        assert len(rec[f"sensors/range/{i}"].scalars()) == result.steps
    assert "sensors/ir/0" not in rec and "sensors/light/0" not in rec
    rays = rec["world/robot/range"]
    assert len(rays.steps) == result.steps
    np.testing.assert_array_equal(rec["propositions/wall_close"].scalars(),
                                  [p["wall_close"] for p in history.propositions])


def test_cambrain_check_accepts_the_pointbot_scenario_and_refuses_a_khepera_reading(tmp_path):
    """Installed as a distribution with a ``cambrain`` entry point, as pip would."""
    site = write_distribution(tmp_path, "cambrain-pointbot", {"pointbot": "cambrain_pointbot"})
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), str(EXAMPLE), str(ROOT)])}

    def check(*sets: str) -> subprocess.CompletedProcess:
        argv = [sys.executable, "-m", "cambrain.cli", "check", str(SCENARIO)]
        for s in sets:
            argv += ["--set", s]
        return subprocess.run(argv, capture_output=True, text=True, timeout=120, env=env)

    ok = check()
    assert ok.returncode == 0, ok.stderr
    bad = check("sensors.wall_close.reading=ir")
    assert bad.returncode == 2
    assert "reading 'ir' is not declared by the backend (it has: range)" in bad.stderr
