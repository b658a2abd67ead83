"""The ``policy`` behaviour kind: any importable callable, observation -> action, as a module.

A learned or hand-written policy is then coordinated by an arbiter (MASM, priority...) like
an evolved CoDi module or a programmed one. See :mod:`.module` and docs/gym.md.
"""

from __future__ import annotations

from cambrain.core import hookimpl

from .module import Policy

__all__ = ["Policy"]


@hookimpl
def cambrain_register_behaviors(register):
    register("policy", Policy)
