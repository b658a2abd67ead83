"""Alternative arbiters of Arkin's taxonomy: priority, blend, vote, random."""

from __future__ import annotations

from cambrain.core import Params, hookimpl

from .blend import BlendArbiter
from .priority import PriorityArbiter
from .random_choice import RandomArbiter
from .vote import VoteArbiter, VoteParams


class NoParams(Params):
    """An arbiter without parameters: any key in its table is refused."""


@hookimpl
def cambrain_register_arbiters(register):
    register("priority", PriorityArbiter, params=NoParams)
    register("blend", BlendArbiter, params=NoParams)
    register("vote", VoteArbiter, params=VoteParams)
    register("random", RandomArbiter, params=NoParams)
