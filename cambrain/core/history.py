"""An observer that keeps the per-step series of a run in memory (plots, tests, sweeps)."""

from __future__ import annotations

import numpy as np

from .hookspecs import hookimpl
from .types import StepRecord


class History:
    """Collects pose, battery, motor command, selection and trace values of every step.

    Pass it to ``run_scenario(..., observers=[history])``; read the arrays after the run.
    """

    def __init__(self) -> None:
        self._pose: list[tuple[float, float, float]] = []
        self._battery: list[float] = []
        self._command: list[tuple[float, float]] = []
        self.selected: list[str | None] = []
        self.traces: list[dict[str, float]] = []
        self.propositions: list[dict[str, float]] = []
        self.goals: list[dict[str, float]] = []
        self.info: list[dict[str, float]] = []
        self.start: tuple[float, float, float] | None = None

    @hookimpl
    def cambrain_run_started(self, run):
        self.__init__()
        self.start = (run.scenario.robot.x, run.scenario.robot.y, run.scenario.robot.heading)

    @hookimpl
    def cambrain_step(self, record: StepRecord):
        p = record.percept
        self._pose.append((p.pose.x, p.pose.y, p.pose.heading))
        self._battery.append(p.battery)
        self._command.append((record.decision.command.left, record.decision.command.right))
        self.selected.append(record.decision.selected)
        self.traces.append(dict(record.decision.trace))
        self.propositions.append(dict(record.situation.propositions))
        self.goals.append(dict(record.situation.goals))
        self.info.append(dict(p.info))

    @property
    def poses(self) -> np.ndarray:
        """[steps, 3] x, y (mm), heading (rad) after each step."""
        return np.asarray(self._pose, dtype=float).reshape(-1, 3)

    def fact(self, name: str) -> np.ndarray:
        """[steps] the backend's fact ``name`` (``Percept.info``) after each step, nan where
        it was not reported."""
        return np.array([i.get(name, np.nan) for i in self.info], dtype=float)

    @property
    def battery(self) -> np.ndarray:
        return np.asarray(self._battery, dtype=float)

    @property
    def commands(self) -> np.ndarray:
        return np.asarray(self._command, dtype=float).reshape(-1, 2)

    def __len__(self) -> int:
        return len(self._battery)
