"""Maes's Action Selection Mechanism (MASM): the network and the ``masm`` arbiter kind."""

from __future__ import annotations

from cambrain.core import hookimpl

from .arbiter import MasmArbiter
from .network import ActivationView, Cycle, Inputs, MaesNetwork
from .params import MasmArbiterParams, MasmParameters

__all__ = ["ActivationView", "Cycle", "Inputs", "MaesNetwork", "MasmArbiter", "MasmArbiterParams",
           "MasmParameters"]


@hookimpl
def cambrain_register_arbiters(register):
    register("masm", MasmArbiter, params=MasmArbiterParams)
