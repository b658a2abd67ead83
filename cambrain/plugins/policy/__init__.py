"""The ``policy`` behaviour kind: any importable callable, observation -> action, as a module.

A learned or hand-written policy is then coordinated by an arbiter (MASM, priority...) like
an evolved CoDi module or a programmed one. See :mod:`.module` and docs/gym.md.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from cambrain.core import Params, hookimpl
from cambrain.core.observation import ACTION_UNITS
from cambrain.core.validation import Text

from .module import Policy

__all__ = ["Policy", "PolicyParams"]


class PolicyParams(Params):
    callable: Text = Field(description="an importable 'package.module:function'")
    action_units: Literal[ACTION_UNITS] = "fraction"  # type: ignore[valid-type]


@hookimpl
def cambrain_register_behaviors(register):
    register("policy", Policy, params=PolicyParams)
