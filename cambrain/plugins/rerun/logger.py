"""``RerunLogger``: an observer that records one run to rerun (a file, a viewer, or a URL).

A file recording is written to a hidden ``.<name>.partial`` beside its path and renamed
over the path when the run ends, however it ends (steps, error, Ctrl-C, SIGTERM): a
reader, or a crash, sees the previous recording or the new complete one, never half of
one. While a run writes it, the partial file is locked (``flock``, released by the kernel
when the process dies), and a second run that wants the same recording is refused.
"""

from __future__ import annotations

import contextlib
import os
import uuid
import warnings
from pathlib import Path
from typing import Any

import rerun as rr

from cambrain.core import CambrainError, RunResult, StepRecord, hookimpl
from cambrain.core.atomic import replaceable, why_not_writable

from .blueprint import run_blueprint
from .cells import cell_image
from .columns import StepColumns
from .options import DEFAULT_SINK, RerunOptions, default, rerun_options
from .scene import Body, log_arena

try:
    import fcntl
except ImportError:  # pragma: no cover (not POSIX: no lock, the rename still holds)
    fcntl = None  # type: ignore[assignment]

URL_SCHEMES = ("rerun://", "rerun+http://", "rerun+https://")
APPLICATION_ID = "cambrain"


def sink_kind(sink: str) -> str:
    """'spawn', 'url' or 'file'; anything else is a mistake worth a clear message."""
    if sink == "spawn":
        return "spawn"
    if sink.startswith(URL_SCHEMES):
        return "url"
    if sink.endswith(".rrd"):
        rest = sink.replace("{name}", "").replace("{seed}", "")
        if "{" in rest or "}" in rest:
            raise CambrainError(f"--rerun {sink}: only the placeholders {{name}} and {{seed}} "
                                f"may be in braces in a file name")
        return "file"
    raise CambrainError(f"--rerun must be 'spawn', a rerun+http://HOST:PORT/proxy URL or a "
                        f"FILE.rrd, got '{sink}'")



class RecordingFile:
    """The file of one recording: ``partial`` is written (locked), then renamed to ``path``."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.partial = self.path.with_name(f".{self.path.name}.partial")
        self._fd: int | None = None

    def claim(self) -> None:
        """Make the folder, create and lock the partial file: CambrainError (naming the path
        and what to do) if the recording cannot be written or another run is writing it."""
        if self.path.is_dir():
            raise CambrainError(f"cannot write the recording {self.path}: it is a folder; "
                                f"give a FILE.rrd path with --rerun, or --no-rerun")
        try:  # write through a link, never over a device or FIFO
            self.path = replaceable(self.path)
        except CambrainError as exc:
            raise CambrainError(f"cannot write the recording: {exc}") from None
        self.partial = self.path.with_name(f".{self.path.name}.partial")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._fd = self._lock()
        except OSError as exc:
            raise CambrainError(f"cannot write the recording {self.path}: "
                                f"{why_not_writable(self.path, exc)}; choose another FILE.rrd "
                                f"with --rerun, or --no-rerun") from None

    def _lock(self) -> int:
        while True:
            fd = os.open(self.partial, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o666)
            if fcntl is None:
                return fd
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                raise CambrainError(
                    f"the recording {self.path} is being written by another run (which "
                    f"holds {self.partial}); wait for it to end, or choose another FILE.rrd "
                    f"with --rerun") from None
            try:  # the previous holder may have renamed it in place just before we locked
                same = os.stat(self.partial).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                os.ftruncate(fd, 0)
                return fd
            os.close(fd)

    def commit(self) -> None:
        """Put the (complete) partial file in place of ``path`` and release the lock."""
        try:
            os.replace(self.partial, self.path)
        finally:
            self._close()

    def abandon(self) -> None:
        """Nothing was recorded: remove the partial file and release the lock."""
        if self._fd is not None:
            with contextlib.suppress(OSError):
                os.unlink(self.partial)
            self._close()

    def _close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


class RerunLogger:
    """Logs a run to its own ``rr.RecordingStream`` (so several runs can share a process).

    ``sink``: a ``.rrd`` path (``{name}`` and ``{seed}`` are filled from the scenario),
    ``"spawn"`` to open a viewer, or a ``rerun+http://.../proxy`` URL of a running one.
    Per-step values are buffered and sent every ``chunk_steps`` steps as columns; the rest
    is sent when the run ends, however it ends. A file is written beside its path and
    renamed into place at the end (see the module docstring); :meth:`claim` takes it early.
    """

    Options = RerunOptions  # the declared schema of the arguments (:mod:`.options`)

    def __init__(self, sink: str = DEFAULT_SINK, *, chunk_steps: int = default("chunk_steps"),
                 blueprint: bool = default("blueprint")) -> None:
        options = rerun_options(sink=sink, chunk_steps=chunk_steps, blueprint=blueprint)
        self.kind = sink_kind(options.sink)
        self.sink, self.chunk_steps = options.sink, options.chunk_steps
        self.send_blueprint = options.blueprint
        self.rec: rr.RecordingStream | None = None
        self.path: Path | None = None
        self._columns: StepColumns | None = None
        self._file: RecordingFile | None = None

    def file_for(self, scenario: Any) -> Path | None:
        """The recording's path for ``scenario`` (None unless the sink is a file)."""
        if self.kind != "file":
            return None
        return Path(self.sink.replace("{name}", scenario.name)
                    .replace("{seed}", str(scenario.seed)))

    def claim(self, scenario: Any) -> None:
        """Take the recording file of ``scenario`` now, so that a path that cannot be written,
        or that another run is writing, is refused (CambrainError) before any work; the run
        started later with this scenario writes there. No-op for a viewer or URL sink."""
        path = self.file_for(scenario)
        if path is None or (self._file is not None and self._file.path == path):
            return
        self.release()
        file = RecordingFile(path)
        file.claim()
        self._file = file

    def release(self) -> None:
        """Give up a claimed file that no run has written (the CLI, when a build fails)."""
        if self._file is not None and self.rec is None:
            self._file.abandon()
            self._file = None

    @hookimpl
    def cambrain_run_started(self, run: Any) -> None:
        sc = run.scenario
        behaviors = [b.name for b in run.behaviors]
        rec = rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4())
        blueprint = run_blueprint(sc.arena, behaviors) if self.send_blueprint else None
        if self.kind == "file":
            self.claim(sc)
            assert self._file is not None
            self.path = self._file.path
            rec.save(self._file.partial, default_blueprint=blueprint)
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
            readings=run.spec.readings,
            body=Body.from_spec(run.spec, geometry), dt=sc.dt, start=(sc.robot.x, sc.robot.y))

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
        """Send what is buffered, close the sink and put a file in place: also after a
        failure, Ctrl-C or SIGTERM."""
        rec, columns = self.rec, self._columns
        if rec is None:
            self.release()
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
        file, self._file = self._file, None
        if file is None:
            return
        try:
            file.commit()
        except OSError as exc:
            if result.error is None:
                result.error = (f"could not put the recording in place at {file.path}: "
                                f"{exc.strerror or exc} (it is left in {file.partial})")
            return
        result.recording = str(file.path)
