"""Batched backends: N independent robots stepped together, for evolution and assessment.

A batched backend is the batched form of a backend kind, registered under the same kind
name with the ``cambrain_register_batched_backends`` hook and made with
:func:`make_batched`, so that a fitness task (or a vectorised Gymnasium environment) gets
its simulator through the registry and no plugin imports another. It declares the same
:class:`~cambrain.core.spec.BackendSpec` as the single backend: the readings of a
:class:`BatchStep` are the spec's, with one leading axis of robots, and its facts are the
spec's facts, one float per robot. A batch has no battery (energy is the core's), so a
fact that reports battery gained is 0 throughout.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import attrs
import numpy as np

from .arena import Arena
from .spec import BackendSpec

if TYPE_CHECKING:
    from .registry import Registry

CATEGORY = "batched_backends"


@attrs.frozen(eq=False)
class BatchStep:
    """What N robots sense after a reset or a step (fresh arrays, the caller may keep them).

    ``readings``: every reading of the spec, name -> ``[N, *reading.shape]``; ``pose``:
    ``[N, 3]`` x, y (mm), heading (rad, in [-pi, pi)); ``facts``: every fact of the spec,
    name -> ``[N]`` float64; ``time``: seconds since the reset.
    """

    readings: Mapping[str, np.ndarray]
    pose: np.ndarray
    facts: Mapping[str, np.ndarray]
    time: float = 0.0

    @property
    def n(self) -> int:
        return len(self.pose)


@runtime_checkable
class BatchedBackend(Protocol):
    """N robots of one backend kind in one arena; they never collide with each other.

    ``reset(starts, seeds)`` places robot i at ``starts[i]`` (x, y mm, heading rad) at rest
    and seeds its noise with ``seeds[i]`` (default: ``SeedSequence(seed).spawn(N)``); N is
    set by each reset. Robot i's run depends only on its start, its commands and its seed.
    ``step(commands)`` drives each robot for ``dt`` with ``commands`` ``[N, 2]`` (left,
    right, in the spec's action units), clamped to the spec's limits. ``free_poses`` draws
    starts whose body keeps ``clearance`` mm from walls and obstacles, from ``rng`` only;
    ``clearance(xy)`` is each point's distance (mm) to the nearest wall or obstacle.
    """

    dt: float

    def spec(self) -> BackendSpec: ...

    def free_poses(self, n: int, rng: np.random.Generator,
                   clearance: float = 5.0) -> np.ndarray: ...

    def clearance(self, xy: np.ndarray) -> np.ndarray: ...

    def reset(self, starts: np.ndarray,
              seeds: Sequence[int | np.random.SeedSequence] | None = None) -> BatchStep: ...

    def step(self, commands: np.ndarray) -> BatchStep: ...

    def close(self) -> None: ...


def make_batched(kind: str, *, arena: Arena, dt: float = 0.1, seed: int = 0,
                 registry: Registry | None = None, **params: Any) -> BatchedBackend:
    """The batched backend of ``kind`` with the parameters of its ``[backend]`` table; a
    :class:`~cambrain.core.errors.PluginError` names the kinds there are if none is."""
    if registry is None:
        from .registry import default_registry
        registry = default_registry()
    factory = registry.factory(CATEGORY, kind)
    return factory(arena=arena, dt=dt, seed=seed, **params)
