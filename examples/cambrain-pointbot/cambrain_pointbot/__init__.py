"""An example third-party cambrain plugin: a second robot, with different readings.

``pointbot`` (backend kind) is a kinematic disc with a 16-ray range finder and no light
sensors; ``veer`` (behaviour kind) steers away from the nearest range reading. Nothing in
cambrain names either: propositions, arbiters, the run metrics and the rerun scene see the
robot only through its declared :meth:`PointBot.spec`. Installed with
``pip install examples/cambrain-pointbot``, it is found through the ``cambrain`` entry-point
group.
"""

from __future__ import annotations

from cambrain.core import hookimpl

from .backend import PointBot, PointBotParams
from .veer import Veer, VeerParams

__all__ = ["PointBot", "PointBotParams", "Veer", "VeerParams"]


@hookimpl
def cambrain_register_backends(register):
    register("pointbot", PointBot, params=PointBotParams)


@hookimpl
def cambrain_register_behaviors(register):
    register("veer", Veer, params=VeerParams)
