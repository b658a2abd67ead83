"""Recordings read back from disk with ``rerun.chunk.RrdReader`` agree with the run.

Every entity path of DESIGN section 8 is there, per-step entities have one row per step,
and the values equal the RunResult and the step records (collected in the same run).
"""

from __future__ import annotations

import socket
from collections import defaultdict
from pathlib import Path

import attrs
import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from cambrain.core import (
    CambrainError,
    History,
    MotorCommand,
    Registry,
    hookimpl,
    load_scenario,
    run_scenario,
)
from cambrain.plugins.rerun import RerunLogger, logger_for_cli, sink_kind

ROOT = Path(__file__).resolve().parent.parent
SIMPLE = ROOT / "arenas" / "simple.toml"

STATIC_PATHS = ["world/arena/walls", "world/arena/obstacles", "world/arena/lamps",
                "world/arena/regions/recharge_area"]
PER_STEP_PATHS = ["world/robot", "world/robot/ir", "world/trajectory", "arbiter/selected",
                  "robot/battery", "robot/motors/left", "robot/motors/right",
                  *(f"sensors/ir/{i}" for i in range(8)),
                  *(f"sensors/light/{i}" for i in range(8))]


@attrs.define
class Entity:
    """One entity of a recording: its static components and its rows sorted by step."""

    static: dict[str, list] = attrs.field(factory=dict)
    columns: dict[str, list] = attrs.field(factory=lambda: defaultdict(list))

    @property
    def steps(self) -> np.ndarray:
        return np.asarray(self.columns.get("step", []), dtype=np.int64)

    def values(self, component: str) -> list:
        return self.columns[component]

    def scalars(self) -> np.ndarray:
        return np.array([row[0] for row in self.columns["Scalars:scalars"]], dtype=float)


def _columns(batch: pa.RecordBatch) -> dict[str, list]:
    """A chunk's columns as lists; durations (sim_time) in seconds."""
    out = {}
    for name, column in zip(batch.schema.names, batch.columns, strict=True):
        if name == "rerun.controls.RowId":
            continue
        if pa.types.is_duration(column.type):
            out[name] = (np.asarray(column.cast(pa.int64())) / 1e9).tolist()
        else:
            out[name] = column.to_pylist()
    return out


def read_recording(path: Path) -> dict[str, Entity]:
    """Entity path (without the leading '/') -> Entity, from the file's recording store."""
    entities: dict[str, Entity] = defaultdict(Entity)
    for chunk in RrdReader(path).stream():
        name = chunk.entity_path.lstrip("/")
        batch = _columns(chunk.to_record_batch())
        entity = entities[name]
        if chunk.is_static:
            entity.static.update(batch)
        else:
            for key, values in batch.items():
                entity.columns[key].extend(values)
    for entity in entities.values():  # chunks need not arrive in order
        if "step" in entity.columns:
            order = np.argsort(entity.columns["step"], kind="stable")
            entity.columns = {k: [v[i] for i in order] for k, v in entity.columns.items()}
    return dict(entities)


class PerceptLog:
    """An observer that keeps what the History does not: the raw sensor readings."""

    def __init__(self) -> None:
        self.ir: list[np.ndarray] = []
        self.light: list[np.ndarray] = []

    @hookimpl
    def cambrain_step(self, record):
        self.ir.append(record.percept.readings["ir"])
        self.light.append(record.percept.readings["light"])


def logged_run(tmp_path: Path, overrides=(), steps: int = 400, registry=None, **logger_kw):
    scenario = load_scenario(SIMPLE, [f"scenario.max_steps={steps}", *overrides],
                             registry=registry)
    history, percepts = History(), PerceptLog()
    logger = RerunLogger(str(tmp_path / "run.rrd"), **logger_kw)
    result = run_scenario(scenario, observers=[logger, history, percepts], registry=registry)
    return result, history, percepts, read_recording(Path(result.recording))


@pytest.fixture(scope="module")
def masm_run(tmp_path_factory):
    """One MASM run of the simple arena, flushed in several chunks (chunk_steps < steps)."""
    return logged_run(tmp_path_factory.mktemp("masm"), ["arbiter.kind=masm"], steps=500,
                      chunk_steps=128)


def selection_changes(selected) -> int:
    last, changes = None, 0
    for name in selected:
        changes += name != last
        last = name
    return changes


def test_every_design_entity_path_is_recorded(masm_run):
    result, history, _, rec = masm_run
    behaviors = list(result.selections)
    expected = [*STATIC_PATHS, *PER_STEP_PATHS, "log/selection", "arbiter/threshold",
                *(f"arbiter/activation/{b}" for b in behaviors),
                *(f"propositions/{p}" for p in history.propositions[0]),
                *(f"goals/{g}" for g in history.goals[0])]
    missing = [p for p in expected if p not in rec]
    assert not missing
    for path in STATIC_PATHS:
        assert rec[path].static and not rec[path].columns, path


def test_per_step_entities_have_one_row_per_step_on_both_timelines(masm_run):
    result, history, _, rec = masm_run
    n = result.steps
    assert n == len(history) == 500
    per_step = [*PER_STEP_PATHS, *(p for p in rec if p.startswith(("propositions/", "goals/",
                                                                      "arbiter/activation/")))]
    for path in per_step:
        entity = rec[path]
        assert entity.steps.tolist() == list(range(n)), path
        assert len(entity.columns["sim_time"]) == n, path
    sim_time = np.array(rec["robot/battery"].columns["sim_time"])
    np.testing.assert_allclose(sim_time, (np.arange(n) + 1) * 0.1, atol=1e-6)


def test_scalars_equal_the_step_records(masm_run):
    result, history, percepts, rec = masm_run
    np.testing.assert_array_equal(rec["robot/battery"].scalars(), history.battery)
    np.testing.assert_array_equal(rec["robot/motors/left"].scalars(), history.commands[:, 0])
    np.testing.assert_array_equal(rec["robot/motors/right"].scalars(), history.commands[:, 1])
    ir, light = np.stack(percepts.ir), np.stack(percepts.light)
    for i in range(8):
        np.testing.assert_array_equal(rec[f"sensors/ir/{i}"].scalars(), ir[:, i])
        np.testing.assert_array_equal(rec[f"sensors/light/{i}"].scalars(), light[:, i])
    for name in history.propositions[0]:
        np.testing.assert_array_equal(rec[f"propositions/{name}"].scalars(),
                                      [p[name] for p in history.propositions])
    for name in history.goals[0]:
        np.testing.assert_array_equal(rec[f"goals/{name}"].scalars(),
                                      [g[name] for g in history.goals])
    assert rec["robot/battery"].scalars()[-1] == result.battery_final


def test_arbiter_trace_activations_threshold_and_selection(masm_run):
    result, history, _, rec = masm_run
    behaviors = list(result.selections)
    for key in history.traces[0]:
        path = "arbiter/" + key  # activation/<behavior> keeps its name; threshold too
        np.testing.assert_array_equal(rec[path].scalars(), [t[key] for t in history.traces])
    index = [behaviors.index(s) if s is not None else -1 for s in history.selected]
    np.testing.assert_array_equal(rec["arbiter/selected"].scalars(), index)
    counts = np.bincount(rec["arbiter/selected"].scalars().astype(int), minlength=len(behaviors))
    assert dict(zip(behaviors, counts.tolist(), strict=True)) == result.selections
    log = rec["log/selection"]
    assert len(log.values("TextLog:text")) == selection_changes(history.selected) > 1
    first_changes = [i for i, s in enumerate(history.selected)
                     if i == 0 or s != history.selected[i - 1]]
    assert log.steps.tolist() == first_changes
    assert all(f"{history.selected[i]} selected" in text[0]
               for i, text in zip(first_changes, log.values("TextLog:text"), strict=True))


def test_robot_pose_heading_and_trajectory(masm_run):
    result, history, _, rec = masm_run
    robot = rec["world/robot"]
    positions = np.array([row[0] for row in robot.values("Points2D:positions")])
    np.testing.assert_allclose(positions[:, 0], history.poses[:, 0], rtol=1e-6, atol=1e-3)
    np.testing.assert_allclose(positions[:, 1], -history.poses[:, 1], rtol=1e-6, atol=1e-3)
    arrows = np.array([row[0] for row in robot.values("Arrows2D:vectors")])
    np.testing.assert_allclose(np.arctan2(-arrows[:, 1], arrows[:, 0]),
                               np.angle(np.exp(1j * history.poses[:, 2])), atol=1e-4)
    segments = np.array([row[0] for row in rec["world/trajectory"].values("LineStrips2D:strips")])
    np.testing.assert_allclose(segments[1:, 0], segments[:-1, 1], atol=1e-6)  # one path
    np.testing.assert_allclose(segments[0, 0], [history.start[0], -history.start[1]], atol=1e-3)
    np.testing.assert_allclose(segments[-1, 1], positions[-1], atol=1e-6)
    path_length = np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1).sum()
    assert path_length == pytest.approx(result.distance, rel=1e-4)
    rays = rec["world/robot/ir"]
    assert all(len(row) == 8 for row in rays.values("LineStrips2D:strips"))
    assert all(len(row) == 8 for row in rays.values("LineStrips2D:colors"))


def test_arena_is_logged_y_down(masm_run):
    *_, rec = masm_run
    walls = np.array(rec["world/arena/walls"].static["LineStrips2D:strips"][0], dtype=object)
    points = np.array([p for strip in walls for p in strip], dtype=float)
    assert points[:, 1].min() == -1000 and points[:, 1].max() == 0
    discs = np.array(rec["world/arena/obstacles"].static["Points2D:positions"][0])
    np.testing.assert_allclose(discs, [[700, -300], [250, -800]])
    lamp = rec["world/arena/lamps"].static["Points2D:positions"][0]
    np.testing.assert_allclose(lamp, [[850, -850]])


def test_recording_carries_the_blueprint(masm_run):
    """The arena 2-D view beside the arbiter, battery and selection plots and the text log."""
    result, *_ = masm_run
    reader = RrdReader(result.recording)
    assert len(reader.recordings()) == 1 and len(reader.blueprints()) == 1
    views = set()
    for chunk in reader.stream(store=reader.blueprints()[0]):
        batch = chunk.to_record_batch()
        if "ViewBlueprint:class_identifier" in batch.schema.names:
            kind = batch.column("ViewBlueprint:class_identifier").to_pylist()[0][0]
            origin = batch.column("ViewBlueprint:space_origin").to_pylist()[0][0]
            views.add((kind, origin))
    assert views == {("2D", "world"), ("TimeSeries", "arbiter"), ("TimeSeries", "robot/battery"),
                     ("TimeSeries", "arbiter/selected"), ("TextLog", "log")}


# --- failures and interrupts leave what was logged so far ----------------------------------


@attrs.define
class FailAt:
    """Goes straight like ``go_straight``, then raises ``error`` once the clock reaches ``at``."""

    at: int
    error: str = "crash"
    dt: float = 0.1

    def bind(self, context) -> None:
        self.dt = context.dt

    def reset(self, rng) -> None:
        pass

    def act(self, percept):
        if round(percept.time / self.dt) >= self.at:
            if self.error == "interrupt":
                raise KeyboardInterrupt
            raise RuntimeError(f"faulty module at t={percept.time:.1f}")
        return MotorCommand(60.0, 60.0)


class FaultyPlugin:
    @hookimpl
    def cambrain_register_behaviors(self, register):
        register("fail_at", FailAt)


@pytest.fixture(scope="module")
def faulty_registry():
    return Registry(extra=[FaultyPlugin()])


def _first_straight_step(after: int) -> int:
    history = History()
    run_scenario(load_scenario(SIMPLE, ["scenario.max_steps=600"]), observers=[history])
    return next(i for i, s in enumerate(history.selected) if i >= after and s == "going_straight")


@pytest.mark.parametrize("error, reason", [("crash", "error"), ("interrupt", "interrupted")])
def test_a_run_stopped_at_step_k_leaves_k_steps(tmp_path, faulty_registry, error, reason):
    k = _first_straight_step(after=150)
    overrides = ["behaviors.going_straight.kind=fail_at", f"behaviors.going_straight.at={k}",
                 f"behaviors.going_straight.error='{error}'"]
    result, history, _, rec = logged_run(tmp_path, overrides, steps=600,
                                         registry=faulty_registry, chunk_steps=64)
    assert result.stop_reason == reason and result.steps == k == len(history)
    if reason == "error":
        assert f"behaviour 'going_straight' failed at step {k}" in result.error
    for path in PER_STEP_PATHS:
        assert rec[path].steps.tolist() == list(range(k)), path
    np.testing.assert_array_equal(rec["robot/battery"].scalars(), history.battery)
    assert rec["robot/battery"].scalars()[-1] == result.battery_final


def test_several_recordings_in_one_process_stay_apart(tmp_path):
    scenario = load_scenario(SIMPLE, ["scenario.max_steps=50"])
    other = load_scenario(SIMPLE, ["scenario.max_steps=80", "scenario.seed=2"])
    logger = RerunLogger(str(tmp_path / "{name}-seed{seed}.rrd"))
    first = run_scenario(scenario, observers=[logger])
    second = run_scenario(other, observers=[logger])
    assert Path(first.recording).name == "simple-seed1.rrd"
    assert Path(second.recording).name == "simple-seed2.rrd"
    ids = {RrdReader(r.recording).recordings()[0].recording_id for r in (first, second)}
    assert len(ids) == 2
    assert len(read_recording(Path(first.recording))["robot/battery"].steps) == 50
    assert len(read_recording(Path(second.recording))["robot/battery"].steps) == 80


# --- sinks -----------------------------------------------------------------------------------


def test_logger_for_cli_sinks(tmp_path, monkeypatch):
    scenario = load_scenario(SIMPLE, ["scenario.seed=7"])
    monkeypatch.chdir(tmp_path)
    default = logger_for_cli(scenario, None)
    assert default.kind == "file" and default.sink == "runs/simple-seed7.rrd"
    assert logger_for_cli(scenario, "spawn").kind == "spawn"
    with socket.socket() as listening:  # something answers at the viewer's port
        listening.bind(("127.0.0.1", 0))
        listening.listen()
        port = listening.getsockname()[1]
        assert logger_for_cli(scenario, f"rerun+http://127.0.0.1:{port}/proxy").kind == "url"
    with pytest.raises(CambrainError, match="no viewer answers"):
        logger_for_cli(scenario, f"rerun+http://127.0.0.1:{port}/proxy")
    assert logger_for_cli(scenario, "out/x.rrd").sink == "out/x.rrd"
    result = run_scenario(load_scenario(SIMPLE, ["scenario.max_steps=20", "scenario.seed=7"]),
                          observers=[logger_for_cli(scenario, None)])
    assert result.recording == "runs/simple-seed7.rrd"
    assert (tmp_path / "runs" / "simple-seed7.rrd").stat().st_size > 0


@pytest.mark.parametrize("bad", ["viewer", "out.png", "http://localhost:9876"])
def test_bad_sink_is_a_clear_error(bad):
    with pytest.raises(CambrainError, match="--rerun must be 'spawn'"):
        sink_kind(bad)


def test_the_rerun_module_logs_nothing_unless_asked(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = run_scenario(load_scenario(SIMPLE, ["scenario.max_steps=20"]))
    assert result.recording is None and not (tmp_path / "runs").exists()


# --- CoDi modules' CA-space ---------------------------------------------------------------


@attrs.define
class PicturedModule:
    """A programmed module that, like a CoDi module, offers ``cell_type_image()``."""

    def reset(self, rng) -> None:
        pass

    def act(self, percept):
        return MotorCommand(50.0, 50.0)

    def cell_type_image(self):
        image = np.zeros((12, 16, 3), dtype=np.uint8)  # the module chooses its colours
        image[3, 4], image[3, 5:12], image[4:9, 4] = (255, 255, 255), (220, 40, 30), (40, 190, 60)
        return image


class PicturedPlugin:
    @hookimpl
    def cambrain_register_behaviors(self, register):
        register("pictured", PicturedModule)


def test_a_module_with_a_ca_space_logs_its_cells_once(tmp_path):
    registry = Registry(extra=[PicturedPlugin()])
    *_, rec = logged_run(tmp_path, ["behaviors.going_straight.kind=pictured"], steps=30,
                         registry=registry)
    cells = rec["modules/going_straight/cells"]
    assert cells.static and not cells.columns
    # every module with a CA-space (here also the two CoDi reflexes), and no other
    assert {p for p in rec if p.startswith("modules/")} == {
        "modules/going_straight/cells", "modules/avoiding_obstacle/cells",
        "modules/following_light/cells"}
    fmt = cells.static["Image:format"][0][0]
    assert (fmt["width"], fmt["height"]) == (16, 12)
    pixels = np.frombuffer(bytes(cells.static["Image:buffer"][0][0]), dtype=np.uint8)
    assert len(pixels) == 12 * 16 * 3 and len(np.unique(pixels.reshape(-1, 3), axis=0)) == 4


def test_a_shipped_codi_module_logs_its_cells(tmp_path):
    codi = pytest.importorskip("cambrain.plugins.codi")
    names = getattr(codi, "shipped_names", list)()
    if not names:
        pytest.skip("the CoDi plugin ships no evolved module yet")
    *_, rec = logged_run(tmp_path, ["behaviors.going_straight.kind=codi",
                                    f"behaviors.going_straight.module='{names[0]}'"], steps=20)
    assert rec["modules/going_straight/cells"].static
