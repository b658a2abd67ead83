"""Per-step values buffered in plain lists and sent as rerun columns, one chunk per entity.

Appending references to a list is all a step costs; the conversion to numpy and the
``send_columns`` calls happen once per chunk of steps, which keeps logging cheap.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from operator import itemgetter
from typing import Any

import numpy as np
import rerun as rr

from cambrain.core import Reading, StepRecord

from .scene import ROBOT_COLOR, TRAJECTORY_COLOR, Body, flip

HEADING_ARROW = 45.0  # mm


def _getter(names: Sequence[str]):
    """A fast ``mapping -> tuple of values`` for fixed names (itemgetter, tuple for 0/1)."""
    if not names:
        return lambda _m: ()
    get = itemgetter(*names)
    return get if len(names) > 1 else (lambda m: (get(m),))


def ray_colors(reading: Reading, values: np.ndarray) -> np.ndarray:
    """Dim green (nothing seen) to bright red (the salient end of the declared range)."""
    t = reading.stimulus(values).astype(np.float32)[..., None]
    far = np.array([40, 160, 60, 160], dtype=np.float32)
    near = np.array([255, 40, 30, 255], dtype=np.float32)
    return (far + (near - far) * t).astype(np.uint8)


class StepColumns:
    """Collects one run's per-step values and turns them into rerun columns."""

    def __init__(self, sensors: Sequence[str], goals: Sequence[str], behaviors: Sequence[str],
                 readings: Sequence[Reading], body: Body, dt: float,
                 start: tuple[float, float]) -> None:
        self.readings = tuple(readings)
        self._values = _getter([r.name for r in self.readings])
        self.sensors, self.goals, self.behaviors = list(sensors), list(goals), list(behaviors)
        self._props = _getter(self.sensors)
        self._goals = _getter(self.goals)
        self._index = {name: i for i, name in enumerate(self.behaviors)}
        self.body = body
        self.dt = dt
        self._last_xy = start
        self._last_selected: str | None = None
        self.clear()

    def clear(self) -> None:
        self.steps: list[int] = []
        self.times: list[float] = []
        self.values: list[tuple[np.ndarray, ...]] = []  # one tuple of readings per step
        self.props: list[tuple[float, ...]] = []
        self.goal_values: list[tuple[float, ...]] = []
        self.traces: list[Mapping[str, float]] = []
        self.scalars: list[tuple[float, float, float, float, float, float]] = []
        self.selected: list[str | None] = []

    def __len__(self) -> int:
        return len(self.steps)

    def add(self, record: StepRecord) -> None:
        p, d = record.percept, record.decision
        self.steps.append(record.step)
        self.times.append(p.time if p.time > 0 else (record.step + 1) * self.dt)
        self.values.append(self._values(p.readings))
        self.props.append(self._props(record.situation.propositions))
        self.goal_values.append(self._goals(record.situation.goals))
        self.traces.append(d.trace)
        self.scalars.append((p.battery, d.command.left, d.command.right,
                             p.pose.x, p.pose.y, p.pose.heading))
        self.selected.append(d.selected)

    def send(self, rec: rr.RecordingStream) -> None:
        """Send the buffered steps as one chunk per entity, then forget them."""
        if not self.steps:
            return
        n = len(self.steps)
        index = [rr.TimeColumn("step", sequence=np.asarray(self.steps, dtype=np.int64)),
                 rr.TimeColumn("sim_time", duration=np.asarray(self.times, dtype=np.float64))]

        def scalars(path: str, values: Any) -> None:
            rec.send_columns(path, indexes=index,
                             columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)))

        series = {}
        for j, reading in enumerate(self.readings):  # sensors/<reading>/<i>, flattened
            values = np.stack([v[j] for v in self.values]).reshape(n, -1)
            series[reading.name] = values
            for i in range(values.shape[1]):
                scalars(f"sensors/{reading.name}/{i}", values[:, i])
        props = np.asarray(self.props, dtype=float).reshape(n, len(self.sensors))
        for j, name in enumerate(self.sensors):
            scalars(f"propositions/{name}", props[:, j])
        goals = np.asarray(self.goal_values, dtype=float).reshape(n, len(self.goals))
        for j, name in enumerate(self.goals):
            scalars(f"goals/{name}", goals[:, j])
        self._send_traces(rec, index)
        sc = np.asarray(self.scalars, dtype=float)
        scalars("robot/battery", sc[:, 0])
        scalars("robot/motors/left", sc[:, 1])
        scalars("robot/motors/right", sc[:, 2])
        scalars("arbiter/selected", [self._index.get(s, -1) for s in self.selected])
        self._send_selection_log(rec)
        self._send_world(rec, index, sc[:, 3:6], series)
        self.clear()

    def _send_traces(self, rec: rr.RecordingStream, index: list[rr.TimeColumn]) -> None:
        keys: dict[str, None] = {}
        for trace in self.traces:
            keys.update(dict.fromkeys(trace))
        for key in keys:
            path = "arbiter/" + key
            values = [t.get(key, math.nan) for t in self.traces]
            if all(key in t for t in self.traces):
                rec.send_columns(path, indexes=index, columns=rr.Scalars.columns(scalars=values))
                continue
            rows = [i for i, t in enumerate(self.traces) if key in t]  # a key some steps lack
            sub = [rr.TimeColumn("step", sequence=[self.steps[i] for i in rows]),
                   rr.TimeColumn("sim_time", duration=[self.times[i] for i in rows])]
            rec.send_columns(path, indexes=sub,
                             columns=rr.Scalars.columns(scalars=[values[i] for i in rows]))

    def _send_selection_log(self, rec: rr.RecordingStream) -> None:
        rows, texts = [], []
        last = self._last_selected
        for i, name in enumerate(self.selected):
            if name != last:
                rows.append(i)
                texts.append(f"step {self.steps[i]}: {name or 'nothing'} selected"
                             + (f" (was {last})" if last else ""))
                last = name
        self._last_selected = last
        if rows:
            rec.send_columns("log/selection", indexes=[
                rr.TimeColumn("step", sequence=[self.steps[i] for i in rows]),
                rr.TimeColumn("sim_time", duration=[self.times[i] for i in rows])],
                columns=rr.TextLog.columns(text=texts, level=["INFO"] * len(rows)))

    def _send_world(self, rec: rr.RecordingStream, index: list[rr.TimeColumn],
                    poses: np.ndarray, series: Mapping[str, np.ndarray]) -> None:
        n = len(poses)
        xy, heading = poses[:, :2], poses[:, 2]
        cos, sin = np.cos(heading), np.sin(heading)
        view_xy = flip(xy)
        arrows = flip(np.stack([cos, sin], axis=1) * HEADING_ARROW)
        rec.send_columns("world/robot", indexes=index, columns=[
            *rr.Points2D.columns(positions=view_xy, radii=np.full(n, self.body.radius),
                                 colors=np.tile(ROBOT_COLOR, (n, 1))),
            *rr.Arrows2D.columns(origins=view_xy, vectors=arrows)])
        # Trajectory: one segment per step; the blueprint shows all of them up to the cursor.
        prev = np.vstack([np.asarray(self._last_xy, dtype=float)[None], xy[:-1]])
        self._last_xy = (float(xy[-1, 0]), float(xy[-1, 1]))
        segments = flip(np.stack([prev, xy], axis=1))
        rec.send_columns("world/trajectory", indexes=index, columns=rr.LineStrips2D.columns(
            strips=segments, colors=np.tile(TRAJECTORY_COLOR, (n, 1)), radii=np.full(n, 1.5)))
        for rays in self.body.rays:
            rec.send_columns(f"world/robot/{rays.reading.name}", indexes=index,
                             columns=self._rays(xy, cos, sin, rays,
                                                series[rays.reading.name]))

    def _rays(self, xy: np.ndarray, cos: np.ndarray, sin: np.ndarray, rays: Any,
              values: np.ndarray) -> Any:
        """[steps, sensors] rays from each sensor along its axis, in the world frame."""
        sx, sy, sa = rays.poses.T
        c, s = cos[:, None], sin[:, None]
        ox = xy[:, :1] + c * sx - s * sy
        oy = xy[:, 1:] + s * sx + c * sy
        dx = c * np.cos(sa) - s * np.sin(sa)
        dy = s * np.cos(sa) + c * np.sin(sa)
        start = np.stack([ox, oy], axis=-1)
        end = start + rays.length * np.stack([dx, dy], axis=-1)
        strips = flip(np.stack([start, end], axis=2)).reshape(-1, 2, 2)
        k = len(rays.poses)
        colors = ray_colors(rays.reading, values).reshape(-1, 4)
        return rr.LineStrips2D.columns(strips=strips, colors=colors,
                                       radii=np.full(len(strips), 1.2)).partition([k] * len(xy))
