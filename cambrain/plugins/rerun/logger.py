"""``RerunLogger``: an observer that records one run to rerun (a file, a viewer, or a URL)."""

from __future__ import annotations

import uuid
import warnings
from pathlib import Path
from typing import Any

import rerun as rr

from cambrain.core import CambrainError, RunResult, StepRecord, hookimpl

from .blueprint import run_blueprint
from .cells import cell_image
from .columns import StepColumns
from .scene import Body, log_arena

DEFAULT_SINK = "runs/{name}-seed{seed}.rrd"
URL_SCHEMES = ("rerun://", "rerun+http://", "rerun+https://")
APPLICATION_ID = "cambrain"


def sink_kind(sink: str) -> str:
    """'spawn', 'url' or 'file'; anything else is a mistake worth a clear message."""
    if sink == "spawn":
        return "spawn"
    if sink.startswith(URL_SCHEMES):
        return "url"
    if sink.endswith(".rrd"):
        return "file"
    raise CambrainError(f"--rerun must be 'spawn', a rerun+http://HOST:PORT/proxy URL or a "
                        f"FILE.rrd, got '{sink}'")


class RerunLogger:
    """Logs a run to its own ``rr.RecordingStream`` (so several runs can share a process).

    ``sink``: a ``.rrd`` path (``{name}`` and ``{seed}`` are filled from the scenario),
    ``"spawn"`` to open a viewer, or a ``rerun+http://.../proxy`` URL of a running one.
    Per-step values are buffered and sent every ``chunk_steps`` steps as columns; the rest
    is sent when the run ends, however it ends.
    """

    def __init__(self, sink: str = DEFAULT_SINK, *, chunk_steps: int = 2000,
                 blueprint: bool = True) -> None:
        self.kind = sink_kind(sink)
        if chunk_steps < 1:
            raise ValueError(f"chunk_steps must be >= 1, got {chunk_steps}")
        self.sink, self.chunk_steps, self.send_blueprint = sink, chunk_steps, blueprint
        self.rec: rr.RecordingStream | None = None
        self.path: Path | None = None
        self._columns: StepColumns | None = None

    @hookimpl
    def cambrain_run_started(self, run: Any) -> None:
        sc = run.scenario
        behaviors = [b.name for b in run.behaviors]
        rec = rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4())
        blueprint = run_blueprint(sc.arena, behaviors) if self.send_blueprint else None
        if self.kind == "file":
            self.path = Path(self.sink.replace("{name}", sc.name).replace("{seed}", str(sc.seed)))
            self.path.parent.mkdir(parents=True, exist_ok=True)
            rec.save(self.path, default_blueprint=blueprint)
        elif self.kind == "spawn":
            rec.spawn(default_blueprint=blueprint)
        else:
            rec.connect_grpc(self.sink, default_blueprint=blueprint)
        rec.send_recording_name(f"{sc.name} seed {sc.seed}")
        self.rec = rec
        geometry = dict(run.backend.geometry() or {})
        log_arena(rec, sc.arena, geometry)
        self._log_static_series(rec, behaviors)
        for b in run.behaviors:
            try:
                image = cell_image(b.module)
            except (ValueError, TypeError) as exc:  # a bad picture must not stop the run
                warnings.warn(f"behaviour '{b.name}': no CA-space image: {exc}", stacklevel=2)
                continue
            if image is not None:
                rec.log(f"modules/{b.name}/cells", rr.Image(image), static=True)
        self._columns = StepColumns(
            sensors=list(run.sensors), goals=list(run.goals), behaviors=behaviors,
            body=Body.from_geometry(geometry), dt=sc.dt, start=(sc.robot.x, sc.robot.y))

    @staticmethod
    def _log_static_series(rec: rr.RecordingStream, behaviors: list[str]) -> None:
        """Legend names and colours of the plots the blueprint shows."""
        for name in behaviors:
            rec.log(f"arbiter/activation/{name}", rr.SeriesLines(names=name), static=True)
        rec.log("robot/battery", rr.SeriesLines(names="battery", colors=[60, 200, 90]),
                static=True)
        rec.log("arbiter/selected", rr.SeriesLines(names="selected (index in declared order)"),
                static=True)

    @hookimpl
    def cambrain_step(self, record: StepRecord) -> None:
        columns = self._columns
        if columns is None:
            return
        columns.add(record)
        if len(columns) >= self.chunk_steps:
            columns.send(self.rec)

    @hookimpl
    def cambrain_run_finished(self, run: Any, result: RunResult) -> None:
        """Send what is buffered and close the sink: also after a failure or Ctrl-C."""
        rec, columns = self.rec, self._columns
        if rec is None:
            return
        try:
            if columns is not None:
                columns.send(rec)
            rec.flush()
        except RuntimeError as exc:  # e.g. no viewer at the URL: the run stands, its log not
            if result.error is None:
                where = "the spawned viewer" if self.kind == "spawn" else self.sink
                result.error = f"rerun could not deliver the recording to {where}: {exc}"
        finally:
            rec.disconnect()
            self.rec, self._columns = None, None
        if self.path is not None:
            result.recording = str(self.path)
