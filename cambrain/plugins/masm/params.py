"""MASM's global parameters, validated once so that every cycle can trust them."""

from __future__ import annotations

import attrs

from cambrain.core import Params
from cambrain.core.limits import MAX_PARAMETER
from cambrain.core.validation import Integer, Number, schema_validator

#: the most MASM cycles one control step may run, so that one decision stays bounded
MAX_CYCLES = 1000


class MasmArbiterParams(Params):
    """The ``masm`` arbiter's parameters in a scenario (:class:`MasmParameters` and
    ``max_cycles``); defaults are the paper's."""

    pi: Number(le=MAX_PARAMETER, gt=0.0, description="mean activation kept") = 4.5
    theta: Number(le=MAX_PARAMETER, gt=0.0, description="initial threshold") = 3.0
    phi: Number(0.0, MAX_PARAMETER, description="energy per true proposition") = 1.2
    gamma: Number(le=MAX_PARAMETER, gt=0.0, description="energy per goal") = 0.8
    delta: Number(0.0, MAX_PARAMETER, description="energy taken by protected goals") = 1.0
    max_cycles: Integer(1, MAX_CYCLES, description="cycles per control step") = 20
    decay: Number(gt=0.0, lt=1.0, description="threshold factor after no selection") = 0.9
    retention: Number(ge=0.0, lt=1.0, description="share of its activation a selected "
                      "module keeps (Maes, the paper: 0)") = 0.0


_SCHEMA = schema_validator(MasmArbiterParams)


@attrs.frozen
class MasmParameters:
    """Maes's constants; defaults are the values of Kim & Cho's paper.

    ``pi``: mean activation kept by normalisation; ``theta``: initial selection threshold;
    ``phi``: energy from each true proposition; ``gamma``: energy from each goal;
    ``delta``: energy taken by each protected goal; ``decay``: the factor applied to the
    threshold after a cycle without selection (Maes: 10 % lower); ``retention``: the share
    of its activation a selected module keeps (Maes: 0, reset to 0). With 0, two modules
    executable together take turns whatever their inputs, so goals cannot change how often
    each is chosen (docs/results.md, "The goal effect"); a retention above 0 lets the one
    with more input, for example from a goal, win more often.
    """

    # each bound is the scenario schema's (MasmArbiterParams above), in its words
    pi: float = attrs.field(default=4.5, validator=_SCHEMA)
    theta: float = attrs.field(default=3.0, validator=_SCHEMA)
    phi: float = attrs.field(default=1.2, validator=_SCHEMA)
    gamma: float = attrs.field(default=0.8, validator=_SCHEMA)
    delta: float = attrs.field(default=1.0, validator=_SCHEMA)
    decay: float = attrs.field(default=0.9, validator=_SCHEMA)
    retention: float = attrs.field(default=0.0, validator=_SCHEMA)
