"""CoDi cellular-automata neural modules (CAM-Brain), batched over a population for a GA.

Pipeline: ``random_chromosomes`` -> ``grow`` (with an ``IOMapping``) -> ``Controller``
(readings ``[P, 8]`` -> wheel speeds ``[P, 2]``), or ``network`` for raw signalling (the
bit-packed ``Network`` for populations, the ``GatherNetwork`` for one or a few modules).
Module files (``ModuleFile``, ``save_module``, ``load_module``, ``load_shipped``) hold one
evolved chromosome; the ``codi`` behaviour kind runs one in a scenario. See docs/codi.md.
"""

from cambrain.core import hookimpl

from .behavior import CoDiModule, CoDiParams, resolve_module
from .chromosome import Chromosome, crossover, mutate, random_chromosomes
from .controller import Controller
from .directions import NAMES as DIRECTION_NAMES
from .gather import GatherNetwork, network
from .growth import AXON, BLANK, DENDRITE, INPUT, NEURON, NO_GATE, TYPE_NAMES, Grown, grow
from .image import cell_type_image, save_png
from .io_mapping import IOMapping, spike_trains
from .module_file import ModuleFile, load_module, load_shipped, save_module, shipped_names
from .signalling import Network
from .task_params import AvoidObstacleParams, FollowLightParams


@hookimpl
def cambrain_register_behaviors(register):
    register("codi", CoDiModule, params=CoDiParams)


@hookimpl
def cambrain_register_tasks(register):
    from .tasks import AvoidObstacle, FollowLight  # imported when a task is asked for

    register("avoid_obstacle", AvoidObstacle, params=AvoidObstacleParams)
    register("follow_light", FollowLight, params=FollowLightParams)


__all__ = [
    "AXON", "BLANK", "DENDRITE", "DIRECTION_NAMES", "INPUT", "NEURON", "NO_GATE", "TYPE_NAMES",
    "Chromosome", "CoDiModule", "CoDiParams", "Controller", "GatherNetwork", "Grown",
    "IOMapping", "ModuleFile", "Network",
    "cambrain_register_behaviors", "cambrain_register_tasks",
    "cell_type_image", "crossover", "grow", "load_module", "load_shipped", "mutate", "network",
    "random_chromosomes", "resolve_module", "save_module", "save_png",
    "shipped_names", "spike_trains",
]
