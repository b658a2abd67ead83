"""The ``masm`` arbiter: a Maes network over the scenario's behaviours.

Each control step the situation is encoded once and the network cycles until it selects a
module or ``max_cycles`` cycles ran (activations and threshold carry over between steps,
as in Maes's continuous operation).  The selected behaviour acts alone.

Without a selection after ``max_cycles`` cycles the robot keeps executing the behaviour
selected last, if its preconditions still hold (so a stalled competition does not
freeze a robot that is doing something sensible); otherwise it stops.  The trace says
which happened: ``timed_out`` = 1 and ``held`` = 1 (kept the previous one) or 0 (stopped).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cambrain.core import Behavior, Decision, MotorCommand, Situation
from cambrain.core.validation import check_field

from .network import MaesNetwork
from .params import MasmArbiterParams, MasmParameters


class MasmArbiter:
    """Maes's Action Selection Mechanism as a cambrain arbiter."""

    def __init__(self, pi: float = 4.5, theta: float = 3.0, phi: float = 1.2,
                 gamma: float = 0.8, delta: float = 1.0, max_cycles: int = 20,
                 decay: float = 0.9, retention: float = 0.0) -> None:
        self.params = MasmParameters(pi=pi, theta=theta, phi=phi, gamma=gamma, delta=delta,
                                     decay=decay, retention=retention)
        check_field(MasmArbiterParams, "max_cycles", max_cycles)
        self.max_cycles = max_cycles
        self.network: MaesNetwork | None = None
        self._names: tuple[str, ...] = ()
        self._behaviors: Sequence[Behavior] | None = None
        self._rng: np.random.Generator = np.random.default_rng(0)
        self._previous: int | None = None

    def prepare(self, behaviors: Sequence[Behavior], sensor_names: Sequence[str] = (),
                goal_names: Sequence[str] = ()) -> None:
        """Build the network from the behaviours' lists (raises ValueError if they are bad)."""
        lists = {b.name: (b.preconditions, b.add_list, b.delete_list) for b in behaviors}
        p = self.params
        self.network = MaesNetwork.from_lists(
            lists, pi=p.pi, theta=p.theta, phi=p.phi, gamma=p.gamma, delta=p.delta,
            decay=p.decay, retention=p.retention,
            seed=self._rng, names=(*sensor_names, *goal_names))
        self._names = tuple(b.name for b in behaviors)
        self._behaviors = None
        # trace keys once, not an f-string per module per step
        self._trace_keys = tuple(f"activation/{m}" for m in self.network.activations)
        self._previous = None

    def reset(self, rng: np.random.Generator) -> None:
        """Forget all activation, restore the threshold, take ``rng`` for tie-breaking."""
        self._rng = rng
        self._previous = None
        if self.network is not None:
            self.network.reset(rng)

    def decide(self, situation: Situation, behaviors: Sequence[Behavior]) -> Decision:
        if behaviors is not self._behaviors:  # a tuple seen last step cannot have changed
            if self.network is None or self._names != tuple(b.name for b in behaviors):
                self.prepare(behaviors, tuple(situation.propositions), tuple(situation.goals))
            self._behaviors = behaviors if type(behaviors) is tuple else None
        chosen, cycles, activations, threshold, executable = self.network.select(
            situation.propositions, situation.goals, situation.protected, self.max_cycles)
        trace = dict(zip(self._trace_keys, activations.tolist(), strict=True))
        trace["threshold"] = threshold
        trace["cycles"] = float(cycles)
        timed_out = chosen < 0
        held = False
        if timed_out and self._previous is not None and executable[self._previous]:
            chosen, held = self._previous, True
        trace["timed_out"] = float(timed_out)
        trace["held"] = float(held)
        trace["selected_index"] = float(chosen)
        if chosen < 0:
            self._previous = None
            return Decision(MotorCommand.stop(), {}, trace)
        self._previous = chosen
        behavior = behaviors[chosen]
        return Decision(behavior.module.act(situation.percept), {behavior.name: 1.0}, trace)
