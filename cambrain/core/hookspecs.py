"""The hooks a cambrain plugin may implement (pluggy project name: ``cambrain``).

Registration hooks receive a ``register(kind, factory, params=None)`` callback. ``params``
is the kind's parameter schema, a :class:`cambrain.core.Params` (pydantic) model; without
one, a ``Params`` attribute of the factory, else a schema derived from the factory's
signature, is used (:mod:`cambrain.core.params`). The factory is called with the validated
values of the scenario table's parameters as keyword arguments. ``docs/plugins.md`` has a
section and an example for each hook, headed by its signature (a test compares them).
"""

from __future__ import annotations

import pluggy

hookspec = pluggy.HookspecMarker("cambrain")
hookimpl = pluggy.HookimplMarker("cambrain")

REGISTRATION_HOOKS = {
    "cambrain_register_behaviors": "behaviors",
    "cambrain_register_arbiters": "arbiters",
    "cambrain_register_backends": "backends",
    "cambrain_register_sensors": "sensors",
    "cambrain_register_goals": "goals",
    "cambrain_register_tasks": "tasks",
    "cambrain_register_batched_backends": "batched_backends",
}


@hookspec
def cambrain_register_behaviors(register):
    """Register behaviour module kinds: ``register(kind, factory, params=Schema)``;
    ``factory(**params) -> Module``."""


@hookspec
def cambrain_register_arbiters(register):
    """Register arbiter kinds: factory(**params) -> Arbiter."""


@hookspec
def cambrain_register_backends(register):
    """Register backend kinds: factory(arena=, robot=, dt=, **params) -> Backend."""


@hookspec
def cambrain_register_batched_backends(register):
    """Register the batched form of backend kinds, under the backend's kind name:
    factory(arena=, dt=, seed=, **params) -> :class:`~cambrain.core.batched.BatchedBackend`
    (``params``: the kind's ``[backend]`` table). Evolution tasks get their simulator here."""


@hookspec
def cambrain_register_sensors(register):
    """Register proposition kinds: factory(**params) -> Sensor."""


@hookspec
def cambrain_register_goals(register):
    """Register goal kinds: factory(**params) -> Goal."""


@hookspec
def cambrain_register_tasks(register):
    """Register evolution fitness tasks: factory(**params) -> task object."""


@hookspec
def cambrain_run_started(run):
    """A run is about to take its first step (``run`` is a :class:`cambrain.core.run.Run`)."""


@hookspec
def cambrain_step(record):
    """One control step is done (``record`` is a :class:`StepRecord`)."""


@hookspec
def cambrain_run_finished(run, result):
    """A run ended, normally or not; ``result`` is the (possibly partial) RunResult."""
