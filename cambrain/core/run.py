"""Build a scenario into live components and run the control loop."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import attrs
import numpy as np
import pluggy

from . import hookspecs
from .errors import CambrainError, ScenarioError
from .factories import instantiate
from .interfaces import Arbiter, Backend, Behavior, BuildContext, Closable, Module, Preparable
from .metrics import RunMetrics
from .registry import BACKEND_INPUTS, Registry, default_registry
from .scenario import MAX_STEPS_LIMIT, Scenario, check_kinds, non_parameter_keys
from .spec import BackendSpec
from .types import Decision, MotorCommand, Percept, RunResult, Situation, StepRecord


class StepFailure(CambrainError):
    """A component failed during a step (or at reset); names what failed and when."""

    def __init__(self, what: str, step: int, cause: str, when: str = "") -> None:
        self.what, self.step, self.cause = what, step, cause
        self.when = when or f"step {step}"
        super().__init__(f"{what} failed at {self.when}: {cause}")


class Terminated(KeyboardInterrupt):
    """SIGTERM as an exception, raised by the CLI's handler where no run is there to stop at
    a step boundary: everything that catches Ctrl-C catches it too (exit status 143)."""


#: How a run stopped on request, and the ``error`` it then carries.
STOP_REASONS = {"interrupted": "interrupted by the user", "terminated": "terminated by SIGTERM"}

#: The runs looping in this process now, for :func:`request_stop` (set operations are atomic
#: under the GIL, so a signal handler may read it while a thread adds to it).
_running: set[Run] = set()


def request_stop(reason: str = "interrupted") -> bool:
    """Ask every run looping in this process to stop after the step it is in.

    A stop at a step boundary keeps the result, the observers and the recording in
    agreement (an exception raised at any bytecode could land between counting a step and
    logging it). Returns False if no run took the request (none is running, or all were
    already asked): then the caller should raise, so that a second Ctrl-C still stops a
    run whose step never ends.
    """
    return any([run.stop(reason) for run in list(_running)])


class _Hooks:
    """The observer hooks of one run: its own observers, then the installed plugins.

    The observers go on a plugin manager of their own, never on the registry's shared
    one, so runs in other threads (or later runs) never see them; pluggy still checks
    their hook names and arguments.
    """

    def __init__(self, registry: Registry, observers: Sequence[object]) -> None:
        self.shared = registry.hook
        self.own = None
        if observers:
            pm = pluggy.PluginManager("cambrain")
            pm.add_hookspecs(hookspecs)
            for obs in observers:
                try:
                    pm.register(obs)
                    pm.check_pending()
                except (pluggy.PluginValidationError, ValueError) as exc:
                    raise CambrainError(f"observer {type(obs).__name__}: {exc}") from None
            self.own = pm.hook

    def call(self, name: str, **kwargs: Any) -> None:
        if self.own is not None:
            getattr(self.own, name)(**kwargs)
        getattr(self.shared, name)(**kwargs)

    def wanted(self, name: str) -> bool:
        """Whether any observer or plugin implements hook ``name`` (asked once per run, so
        that a run nobody watches step by step builds no StepRecord)."""
        return any(getattr(hooks, name).get_hookimpls()
                   for hooks in (self.own, self.shared) if hooks is not None)


#: a command may exceed the wheel-speed limit by this factor (rounding in a module's speeds)
SPEED_SLACK = 1.000001


def check_command(what: str, step: int, cmd: Any, max_speed: float) -> None:
    """A command must be a MotorCommand within the robot's wheel-speed range (the callers
    on the per-step path test a good command inline and call this only to say why not)."""
    if not isinstance(cmd, MotorCommand):
        raise StepFailure(what, step, f"returned {type(cmd).__name__}, not a MotorCommand")
    if max(abs(cmd.left), abs(cmd.right)) > max_speed * SPEED_SLACK:
        raise StepFailure(what, step, f"command ({cmd.left}, {cmd.right}) mm/s is beyond the "
                                      f"robot's +-{max_speed} mm/s")


@attrs.define(eq=False)
class GuardedModule:
    """Wraps a behaviour's module so a failure names the behaviour and the step."""

    name: str
    inner: Module
    max_speed: float = math.inf
    step: int = 0

    def reset(self, rng: np.random.Generator) -> None:
        self.inner.reset(rng)

    def act(self, percept: Percept) -> MotorCommand:
        try:
            cmd = self.inner.act(percept)
        except Exception as exc:
            raise StepFailure(f"behaviour '{self.name}'", self.step,
                              f"{type(exc).__name__}: {exc}") from exc
        limit = self.max_speed * SPEED_SLACK
        if type(cmd) is not MotorCommand or not (abs(cmd.left) <= limit
                                                 and abs(cmd.right) <= limit):
            check_command(f"behaviour '{self.name}'", self.step, cmd, self.max_speed)
        return cmd

    def __getattr__(self, item: str) -> Any:
        return getattr(self.inner, item)


@attrs.define(eq=False)
class Run:
    """A built scenario: live backend, sensors, goals, behaviours and arbiter."""

    scenario: Scenario
    registry: Registry
    backend: Backend
    sensors: dict[str, Any]
    goals: dict[str, Any]
    protected: frozenset[str]
    behaviors: list[Behavior]
    arbiter: Arbiter
    max_steps: int
    spec: BackendSpec
    _stop: str | None = attrs.field(default=None, init=False)

    def stop(self, reason: str = "interrupted") -> bool:
        """Ask this run to stop before its next step (``reason``: a key of STOP_REASONS);
        safe from another thread or a signal handler. False if it was already asked."""
        if reason not in STOP_REASONS:
            raise ValueError(f"reason must be one of {sorted(STOP_REASONS)}, got {reason!r}")
        first, self._stop = self._stop is None, self._stop or reason
        return first

    @property
    def max_speed(self) -> float:
        """The backend's wheel-speed limit (mm/s), from its spec."""
        return self.spec.max_speed

    def situation(self, step: int, percept: Percept) -> Situation:
        """Every sensor's truth value and goal's strength for ``percept``, checked; a
        failure names the component and the step. (Inline rather than through a helper
        per value, and names formatted only on failure: this runs every control step.)"""
        props = {}
        for name, sensor in self.sensors.items():
            try:
                v = float(sensor.value(percept))
            except Exception as exc:
                raise _failed(f"sensor '{name}'", step, exc) from exc
            if not 0.0 <= v <= 1.0:  # also catches NaN
                raise StepFailure(f"sensor '{name}'", step, f"value {v} is outside [0, 1]")
            props[name] = v
        goals = {}
        for name, goal in self.goals.items():
            try:
                g = float(goal.strength(percept))
            except Exception as exc:
                raise _failed(f"goal '{name}'", step, exc) from exc
            if not 0.0 <= g < math.inf:  # also catches NaN
                raise StepFailure(f"goal '{name}'", step,
                                  f"strength {g} is not a finite value >= 0")
            goals[name] = g
        protected = {n: goals[n] for n in self.protected}
        return Situation(step, percept, props, goals, protected)

    def run(self, observers: Iterable[object] = ()) -> RunResult:
        """Reset every component and step until the budget, an empty battery, an error or a
        stop; the result is kept however the run ends. ``observers`` (objects with
        ``@hookimpl`` methods) see this run only; installed plugins' hooks see every run."""
        sc = self.scenario
        result = RunResult(scenario=sc.name, seed=sc.seed,
                           selections={b.name: 0 for b in self.behaviors})
        hooks = _Hooks(self.registry, list(observers))
        self._stop = None
        _running.add(self)
        try:
            try:
                self._loop(result, hooks)
            except KeyboardInterrupt as exc:  # Ctrl-C without the CLI's handler
                self._stopped(result, "terminated" if isinstance(exc, Terminated)
                              else "interrupted")
            except StepFailure as exc:
                result.stop_reason = "error"
                result.error = str(exc)
            finally:
                try:
                    hooks.call("cambrain_run_finished", run=self, result=result)
                finally:
                    self.close()
        finally:
            _running.discard(self)
        return result

    def close(self) -> None:
        """Release the backend's resources (its optional ``close()``); the run loop calls
        this when a run ends, however it ends."""
        if isinstance(self.backend, Closable):
            self.backend.close()

    @staticmethod
    def _stopped(result: RunResult, reason: str) -> None:
        result.stop_reason = reason
        result.error = STOP_REASONS[reason]

    def _loop(self, result: RunResult, hooks: _Hooks) -> None:
        sc = self.scenario
        seeds = np.random.SeedSequence(sc.seed).spawn(len(self.behaviors) + 1)
        percept = _at_reset(f"backend '{sc.backend.kind}'", self.backend.reset, sc.seed)
        for behavior, ss in zip(self.behaviors, seeds[1:], strict=True):
            _at_reset(f"behaviour '{behavior.name}'", behavior.module.reset,
                      np.random.default_rng(ss))
        _at_reset(f"arbiter '{sc.arbiter.kind}'", self.arbiter.reset,
                  np.random.default_rng(seeds[0]))
        metrics = RunMetrics(self.spec)
        metrics.start(percept)
        _observe(hooks, "cambrain_run_started", -1, run=self)
        try:
            self._steps(result, hooks, percept, metrics)
        finally:
            metrics.write(result)

    def _steps(self, result: RunResult, hooks: _Hooks, percept: Percept,
               metrics: RunMetrics) -> None:
        sc = self.scenario
        result.stop_reason = "max_steps"
        guards = [b.module for b in self.behaviors if isinstance(b.module, GuardedModule)]
        # looked up once: this loop is the per-step overhead of every run
        situation_of, decide, step_backend = self.situation, self.arbiter.decide, \
            self.backend.step
        behaviors, selections, max_speed = tuple(self.behaviors), result.selections, \
            self.max_speed
        arbiter_name, limit = f"arbiter '{sc.arbiter.kind}'", max_speed * SPEED_SLACK
        watched = hooks.wanted("cambrain_step")
        for step in range(self.max_steps):
            if self._stop is not None:
                self._stopped(result, self._stop)
                break
            for g in guards:
                g.step = step
            situation = situation_of(step, percept)
            try:
                decision: Decision = decide(situation, behaviors)
            except StepFailure:
                raise
            except Exception as exc:
                raise _failed(arbiter_name, step, exc) from exc
            command = decision.command  # check_command's test, inline for a good one
            if type(command) is not MotorCommand or not (abs(command.left) <= limit
                                                         and abs(command.right) <= limit):
                check_command(arbiter_name, step, command, max_speed)
            try:
                percept = step_backend(command)
            except Exception as exc:
                raise _failed(f"backend '{sc.backend.kind}'", step, exc) from exc
            result.steps = step + 1
            selected = decision.selected
            if selected is not None:
                selections[selected] = selections.get(selected, 0) + 1
            metrics.step(percept)
            if watched:
                _observe(hooks, "cambrain_step", step,
                         record=StepRecord(step, situation, decision, percept))
            if not self.backend.alive:
                result.alive = False
                result.stop_reason = "battery_empty"
                break


def _at_reset(what: str, reset: Any, arg: Any) -> Any:
    """A component's ``reset``; a failure names the component, like a failure in a step."""
    try:
        return reset(arg)
    except StepFailure:
        raise
    except Exception as exc:
        raise StepFailure(what, 0, f"{type(exc).__name__}: {exc}", when="reset") from exc


def _failed(what: str, step: int, exc: Exception) -> StepFailure:
    """The StepFailure of a component that raised ``exc`` at ``step``."""
    return StepFailure(what, step, f"{type(exc).__name__}: {exc}")


def _observe(hooks: _Hooks, name: str, step: int, **kwargs: Any) -> None:
    """Call an observer hook; a failing observer stops the run like a failing component."""
    try:
        hooks.call(name, **kwargs)
    except StepFailure:
        raise
    except Exception as exc:
        raise StepFailure("an observer", max(step, 0), f"{type(exc).__name__}: {exc}") from exc




def backend_spec(backend: Any, kind: str, key: str) -> BackendSpec:
    """The backend's declared spec; a backend without one is refused, by name."""
    try:
        spec = backend.spec()
    except AttributeError:
        raise ScenarioError(f"backend kind '{kind}' declares no spec() (its readings, action "
                            "limits and facts; see docs/plugins.md)", key=key) from None
    if not isinstance(spec, BackendSpec):
        raise ScenarioError(f"backend kind '{kind}': spec() returned "
                            f"{type(spec).__name__}, not a BackendSpec", key=key)
    return spec


def build(scenario: Scenario, registry: Registry | None = None,
          max_steps: int | None = None) -> Run:
    """Instantiate every component of a scenario. Raises ScenarioError for bad parameters."""
    try:
        return _build(scenario, registry or default_registry(), max_steps)
    except ScenarioError as exc:
        raise exc.located(file=str(scenario.path) if scenario.path else None) from None


def _build(scenario: Scenario, registry: Registry, max_steps: int | None) -> Run:
    check_kinds(scenario, registry)
    ctx = BuildContext(arena=scenario.arena, robot=scenario.robot, dt=scenario.dt,
                       seed=scenario.seed, base_dir=scenario.base_dir,
                       sensors=tuple(scenario.sensors), goals=tuple(scenario.goals))

    def make(category: str, spec: Any, extra: dict[str, Any] | None = None) -> Any:
        params = {**spec.params, **(extra or {})}
        return instantiate(registry.factory(category, spec.kind), params, spec.key, ctx,
                           outer=BACKEND_INPUTS if extra else None,
                           format_keys=non_parameter_keys(spec.key)[1:],
                           schema=registry.schema(category, spec.kind))

    for name, where in BACKEND_INPUTS.items():  # the core passes these; a copy would be lost
        if name in scenario.backend.params:
            raise ScenarioError(f"the backend gets its {name} from '{where}'; set it there",
                                key=f"{scenario.backend.key}.{name}")
    backend = make("backends", scenario.backend,
                   {"arena": scenario.arena, "robot": scenario.robot, "dt": scenario.dt})
    spec = backend_spec(backend, scenario.backend.kind, scenario.backend.key)
    max_speed = spec.max_speed
    try:
        RunMetrics(spec)  # its counters must be RunResult's
    except ValueError as exc:
        raise ScenarioError(f"backend kind '{scenario.backend.kind}': {exc}",
                            key=scenario.backend.key) from None
    ctx = attrs.evolve(ctx, spec=spec)
    sensors = {n: make("sensors", s) for n, s in scenario.sensors.items()}
    goals = {n: make("goals", g) for n, g in scenario.goals.items()}
    behaviors = []
    for name, b in scenario.behaviors.items():
        module = make("behaviors", b)
        behaviors.append(Behavior(
            name=name, module=GuardedModule(name, module, max_speed),
            preconditions=b.preconditions, add_list=b.add, delete_list=b.delete,
            priority=b.priority, gain=b.gain, kind=b.kind))
    arbiter = make("arbiters", scenario.arbiter)
    if isinstance(arbiter, Preparable):
        try:
            arbiter.prepare(behaviors, tuple(scenario.sensors), tuple(scenario.goals))
        except ValueError as exc:
            raise ScenarioError(str(exc), key=scenario.arbiter.key) from None
    protected = frozenset(n for n, g in scenario.goals.items() if g.protected)
    if max_steps is not None and not 1 <= max_steps <= MAX_STEPS_LIMIT:
        raise ScenarioError(f"{max_steps} is out of range: expected 1 <= value <= "
                            f"{MAX_STEPS_LIMIT}", key="scenario.max_steps")
    return Run(scenario, registry, backend, sensors, goals, protected, behaviors, arbiter,
               scenario.max_steps if max_steps is None else max_steps, spec)


def run_scenario(scenario: Scenario, observers: Sequence[object] = (),
                 registry: Registry | None = None, max_steps: int | None = None) -> RunResult:
    """Build and run a scenario; returns the (possibly partial) result."""
    return build(scenario, registry, max_steps).run(observers)
