"""DAMN-style command fusion: behaviours vote over a grid of wheel-speed pairs."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from cambrain.core import Behavior, BuildContext, Decision, MotorCommand, Params, Situation
from cambrain.core.limits import MAX_PARAMETER
from cambrain.core.validation import Integer, Number, check_field, one_of

KERNELS = ("gaussian", "triangular")
#: 201 x 201 = 40,401 candidates, each voted on by every behaviour every step
MAX_RESOLUTION = 201



class VoteParams(Params):
    resolution: Integer(2, MAX_RESOLUTION, description="candidates per wheel") = 11
    max_speed: Number(1.0, MAX_PARAMETER, description="mm/s; default: the backend's "
                      "limit") | None = None
    width: Number(1e-3, 1e6, description="mm/s; default: the grid spacing") | None = None
    kernel: one_of(*KERNELS) = "gaussian"


class VoteArbiter:
    """Each behaviour with a positive weight ``gain x applicability`` votes for every
    candidate (left, right) pair of a ``resolution x resolution`` grid over
    [-max_speed, max_speed]^2 mm/s; its vote falls with the Euclidean distance d from its
    own preferred command: ``exp(-d^2 / (2 width^2))`` (gaussian) or
    ``max(0, 1 - d / width)`` (triangular).  ``width`` defaults to the grid spacing.
    The candidate with the largest weighted sum of votes wins (exact ties broken by the
    seeded rng); ``active`` holds each behaviour's share of the winner's votes.

    ``max_speed`` defaults to the backend's declared wheel-speed limit (``spec().action``);
    a larger one is refused when the scenario is built.
    """

    def __init__(self, resolution: int = 11, max_speed: float | None = None,
                 width: float | None = None, kernel: str = "gaussian") -> None:
        for name, value in (("resolution", resolution), ("max_speed", max_speed),
                            ("width", width), ("kernel", kernel)):
            check_field(VoteParams, name, value)  # the bounds are VoteParams'
        self.resolution, self.kernel = resolution, kernel
        self._width = width
        self._rng = np.random.default_rng(0)
        self.max_speed = math.nan
        if max_speed is not None:
            self._grid(float(max_speed))

    def bind(self, context: BuildContext) -> None:
        """Take the backend's wheel-speed limit unless ``max_speed`` was given (and then
        refuse one beyond the robot's)."""
        if math.isnan(self.max_speed):
            self._grid(context.max_speed)
        else:
            context.check_speeds(self, "max_speed")

    def _grid(self, max_speed: float) -> None:
        if not math.isfinite(max_speed):
            raise ValueError("max_speed must be given: the backend declares no finite "
                             "wheel-speed limit")
        self.max_speed = max_speed
        spacing = 2.0 * max_speed / (self.resolution - 1)
        self.width = spacing if self._width is None else float(self._width)
        speeds = np.linspace(-max_speed, max_speed, self.resolution)
        left, right = np.meshgrid(speeds, speeds, indexing="ij")
        self.candidates = np.column_stack([left.ravel(), right.ravel()])

    def reset(self, rng: np.random.Generator) -> None:
        self._rng = rng

    def votes(self, preferred: MotorCommand) -> np.ndarray:
        """One behaviour's unweighted vote for every candidate, in [0, 1]."""
        d = np.hypot(self.candidates[:, 0] - preferred.left,
                     self.candidates[:, 1] - preferred.right)
        if self.kernel == "gaussian":
            return np.exp(-0.5 * (d / self.width) ** 2)
        return np.maximum(0.0, 1.0 - d / self.width)

    def decide(self, situation: Situation, behaviors: Sequence[Behavior]) -> Decision:
        names, ballots = [], []
        trace: dict[str, float] = {}
        for b in behaviors:
            w = b.gain * b.applicability(situation)
            trace[f"weight/{b.name}"] = max(w, 0.0)
            if w > 0.0:
                names.append(b.name)
                ballots.append(w * self.votes(b.module.act(situation.percept)))
        if not ballots:
            trace["votes"] = 0.0
            return Decision(MotorCommand.stop(), {}, trace)
        weighted = np.vstack(ballots)
        total = weighted.sum(axis=0)
        best = total.max()
        winners = np.flatnonzero(total == best)
        win = int(winners[0]) if winners.size == 1 else int(
            winners[self._rng.integers(winners.size)])
        trace["votes"] = float(best)
        left, right = self.candidates[win]
        support = weighted[:, win]
        if best > 0.0:
            active = {n: float(s / best) for n, s in zip(names, support, strict=True)}
        else:  # every preference is beyond a triangular kernel's reach of every candidate
            active = {n: 1.0 / len(names) for n in names}
        return Decision(MotorCommand(float(left), float(right)), active, trace)
