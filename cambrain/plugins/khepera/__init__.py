"""The Khepera simulator backend: pymunk physics and vectorised IR and light sensing.

Registers backend kind ``khepera`` (:class:`KheperaBackend`, one robot for the run loop)
and its batched form (:class:`KheperaBatchedBackend`, the core's ``BatchedBackend``, for
evolution and assessments). :class:`KheperaBatch` is the batch itself; see its module.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from cambrain.core import hookimpl

from .backend import KheperaBackend
from .batch import BatchObservation, KheperaBatch
from .batched import KheperaBatchedBackend
from .params import KheperaParams, Noise
from .poses import random_free_poses
from .robot import MAX_SPEED, ROBOT_RADIUS, WHEEL_BASE
from .world import WorldArrays

__all__ = [
    "MAX_SPEED", "ROBOT_RADIUS", "WHEEL_BASE", "BatchObservation", "KheperaBackend",
    "KheperaBatch", "KheperaBatchedBackend", "KheperaParams", "Noise", "WorldArrays",
    "random_free_poses",
]


@hookimpl
def cambrain_register_backends(register: Callable[[str, Any], None]) -> None:
    register("khepera", KheperaBackend, params=KheperaParams)


@hookimpl
def cambrain_register_batched_backends(register: Callable[[str, Any], None]) -> None:
    register("khepera", KheperaBatchedBackend, params=KheperaParams)  # the same [backend] table
