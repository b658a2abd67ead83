"""The issue's acceptance: ``arenas/simple.toml`` through ``khepera-serial`` against the
emulator (a real ``cambrain emulate`` process on a loopback port, unthrottled) matches the
direct simulator run of the same seed step for step: commands, readings, selections,
battery and facts.

The direct run drives whole Khepera units (``WholeUnits``), as the robot and the emulator
must: the protocol cannot say 7.5 units, which is what a module's 60 mm/s is."""

from __future__ import annotations

import pytest

from cambrain.core import build, hookimpl, load_scenario
from cambrain.plugins.khepera_serial.testing import WholeUnits, registry, start_emulator
from tests.conftest import ARENAS

SIMPLE = ARENAS / "simple.toml"
STEPS = 2000


class Recorder:
    def __init__(self) -> None:
        self.rows: list[tuple] = []

    @hookimpl
    def cambrain_step(self, record):
        p, d = record.percept, record.decision
        self.rows.append(((d.command.left, d.command.right), tuple(p.readings["ir"].tolist()),
                          tuple(p.readings["light"].tolist()), d.selected, p.battery,
                          p.info["in_recharge_area"], round(p.info["distance_to_light"], 9),
                          (p.pose.x, p.pose.y)))


def direct_run(steps: int, units: bool = True) -> Recorder:
    reg = registry()
    simulator = reg.factory("backends", "khepera")

    class Units:
        @hookimpl
        def cambrain_register_backends(self, register):
            register("khepera-units", lambda **kw: WholeUnits(simulator(**kw)))

    reg.add(Units())
    kind = "khepera-units" if units else "khepera"
    sc = load_scenario(SIMPLE, [f"backend.kind={kind}", f"scenario.max_steps={steps}"],
                       registry=reg)
    rec = Recorder()
    assert build(sc, reg).run([rec]).error is None
    return rec


def serial_run(port: str, steps: int, pose: str) -> tuple[Recorder, object]:
    reg = registry()
    sc = load_scenario(SIMPLE, ["backend.kind=khepera-serial", f"backend.port={port}",
                                "backend.realtime=false", f"backend.pose={pose}",
                                f"scenario.max_steps={steps}"], registry=reg)
    rec = Recorder()
    result = build(sc, reg).run([rec])
    return rec, result


def first_difference(a: Recorder, b: Recorder, fields: slice = slice(None)) -> int | None:
    for i, (x, y) in enumerate(zip(a.rows, b.rows, strict=True)):
        if x[fields] != y[fields]:
            return i
    return None


@pytest.fixture(scope="module")
def direct():
    return direct_run(STEPS)


def test_serial_run_matches_the_simulator_step_for_step(direct, tmp_path):
    emu = start_emulator(SIMPLE, log=tmp_path / "emulator.log")
    try:
        rec, result = serial_run(emu.port, STEPS, pose="tracker")
    finally:
        assert emu.stop() == 0
    assert result.error is None and result.steps == STEPS
    assert len(rec.rows) == len(direct.rows) == STEPS
    assert first_difference(direct, rec) is None
    selected = {row[3] for row in rec.rows}
    assert len(selected - {None}) == 4, selected  # every behaviour was selected
    lines = emu.log_lines()
    assert lines[:5] == ["G,0,0", "N", "O", "Y", "D,0,0"] and lines[-1] == "D,0,0"


def test_odometry_alone_stays_in_step_until_contacts_make_it_drift(direct, tmp_path):
    """Measured on simple.toml seed 1: commands, readings and selections agree for the
    first 402 steps with the pose from the encoders alone (the round-3 modules of
    docs/codi.md; 1,597 with round 2's, 492 before the modules ran mirrored, 659 before the
    simulator's motion noise was turned on); the pose error stays under 3 mm (1.7 mm at
    most, from the simulator's acceleration from rest and contacts), then the drift
    changes a decision."""
    emu = start_emulator(SIMPLE)
    try:
        rec, result = serial_run(emu.port, STEPS, pose="odometry")
    finally:
        emu.stop()
    assert result.error is None
    first = first_difference(direct, rec, slice(0, 4))
    assert first is not None and 300 <= first < STEPS
    errors = [((a[7][0] - b[7][0]) ** 2 + (a[7][1] - b[7][1]) ** 2) ** 0.5
              for a, b in zip(direct.rows[:first], rec.rows[:first], strict=True)]
    assert max(errors[:300]) < 3.0 and max(errors) < 10.0


def test_the_unrounded_simulator_differs_from_the_first_step():
    """Why the direct run drives whole units: 60 mm/s is 7.5 Khepera units; the robot and
    the emulator drive 8 (64 mm/s), so the plain simulator is elsewhere after one step."""
    plain, units = direct_run(3, units=False), direct_run(3)
    assert plain.rows[0][0] == units.rows[0][0] == (60.0, 60.0)  # the same command ...
    assert plain.rows[0][7] != units.rows[0][7]  # ... driven differently
