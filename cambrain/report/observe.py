"""Per-step statistics of a run, kept as counts (the paper's Figure 11 as numbers).

:class:`SelectionStats` is a run observer: each step it bins the battery level the
decision was made at (``battery / max`` into ``bins`` equal bins) and counts, per bin, the
steps, and per behaviour the steps in which it was executable (every precondition true),
chosen (the arbiter's selected behaviour), and chosen while executable. It also counts the
steps in which ``behaviour`` and ``rival`` were both executable and which of them was
chosen. A run of 20,000 steps leaves a few hundred integers, never a row per step.

:class:`PathRecorder` keeps the poses of one run, for its trajectory picture.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from cambrain.core import hookimpl


class SelectionStats:
    """Counts for one run; :meth:`to_dict` gives them as plain lists."""

    def __init__(self, bins: int, behaviour: str, rival: str) -> None:
        if bins < 1:
            raise ValueError(f"bins must be >= 1, got {bins}")
        self.bins, self.behaviour, self.rival = bins, behaviour, rival
        self.names: list[str] = []
        self._pre: list[tuple[str, ...]] = []

    @hookimpl
    def cambrain_run_started(self, run: Any) -> None:
        self.names = [b.name for b in run.behaviors]
        self._pre = [tuple(b.preconditions) for b in run.behaviors]
        shape = (len(self.names), self.bins)
        self.steps = np.zeros(self.bins, dtype=np.int64)
        self.executable = np.zeros(shape, dtype=np.int64)
        self.chosen = np.zeros(shape, dtype=np.int64)
        self.chosen_executable = np.zeros(shape, dtype=np.int64)
        self.both = np.zeros(self.bins, dtype=np.int64)  # behaviour and rival executable
        self.both_chose = np.zeros(self.bins, dtype=np.int64)  # ... and behaviour chosen
        self.both_rival = np.zeros(self.bins, dtype=np.int64)  # ... and rival chosen
        self._index = {n: i for i, n in enumerate(self.names)}

    @hookimpl
    def cambrain_step(self, record: Any) -> None:
        situation = record.situation
        k = min(int(situation.percept.battery_fraction * self.bins), self.bins - 1)
        k = max(k, 0)
        self.steps[k] += 1
        selected = record.decision.selected
        chosen = self._index.get(selected, -1) if selected is not None else -1
        executable = [all(situation.is_true(p) for p in pre) for pre in self._pre]
        for i, ok in enumerate(executable):
            if ok:
                self.executable[i, k] += 1
        if chosen >= 0:
            self.chosen[chosen, k] += 1
            if executable[chosen]:
                self.chosen_executable[chosen, k] += 1
        b, r = self._index.get(self.behaviour), self._index.get(self.rival)
        if b is not None and r is not None and executable[b] and executable[r]:
            self.both[k] += 1
            self.both_chose[k] += chosen == b
            self.both_rival[k] += chosen == r

    def to_dict(self) -> dict[str, Any]:
        return {"behaviours": self.names, "bins": self.bins, "behaviour": self.behaviour,
                "rival": self.rival, "steps": self.steps.tolist(),
                "executable": self.executable.tolist(), "chosen": self.chosen.tolist(),
                "chosen_executable": self.chosen_executable.tolist(),
                "both": self.both.tolist(), "both_chose": self.both_chose.tolist(),
                "both_rival": self.both_rival.tolist()}


class PathRecorder:
    """The start pose and the pose after every step: x, y (mm), heading (rad); the shape
    ``cambrain.plugins.rerun.plots.draw_trajectory`` reads (``start``, ``poses``)."""

    def __init__(self) -> None:
        self.start: tuple[float, float, float] | None = None
        self._xy: list[tuple[float, float, float]] = []

    @hookimpl
    def cambrain_run_started(self, run: Any) -> None:
        robot = run.scenario.robot
        self.start, self._xy = (robot.x, robot.y, robot.heading), []

    @hookimpl
    def cambrain_step(self, record: Any) -> None:
        pose = record.percept.pose
        self._xy.append((pose.x, pose.y, pose.heading))

    @property
    def poses(self) -> np.ndarray:
        """[steps, 3] after each step."""
        return np.asarray(self._xy, dtype=float).reshape(-1, 3)
