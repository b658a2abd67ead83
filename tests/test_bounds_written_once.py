"""Each bound of a kind's parameters is written once, in its schema: the component made
directly in Python (attrs class or plain constructor) refuses exactly what the schema
refuses, just past each ``ge``/``gt``/``le``/``lt``, with the schema's words for the
bound, and accepts the edge the schema accepts. A bound copied into a component and then
changed in one place only fails here."""

from __future__ import annotations

import math

import annotated_types as at
import pytest
from pydantic import BaseModel, ValidationError

from cambrain.core import load_scenario
from cambrain.core.validation import _unwrap, range_text
from cambrain.plugins.arbiters.vote import VoteArbiter, VoteParams
from cambrain.plugins.codi import task_params
from cambrain.plugins.codi import tasks as codi_tasks
from cambrain.plugins.khepera import KheperaBatch, KheperaParams, Noise
from cambrain.plugins.khepera.params import NoiseParams
from cambrain.plugins.masm import MasmArbiter
from cambrain.plugins.masm.params import MasmArbiterParams
from cambrain.plugins.programmed.braitenberg import (
    AvoidObstacle,
    AvoidObstacleParams,
    FollowLight,
    FollowLightParams,
)
from cambrain.plugins.programmed.simple import (
    GoStraight,
    GoStraightParams,
    Recharge,
    RechargeParams,
)
from cambrain.plugins.propositions.sensors import (
    BatteryBelow,
    BatteryBelowParams,
    FactBelow,
    FactParams,
    Threshold,
    ThresholdParams,
)
from cambrain.plugins.rerun import RerunLogger, RerunOptions
from tests.conftest import ARENAS

ARENA = load_scenario(ARENAS / "simple.toml").arena

#: (schema, how the component is made from keyword arguments, the other arguments it needs)
CASES = [
    (GoStraightParams, GoStraight, {}),
    (RechargeParams, Recharge, {"resume": 0.0}),  # resume <= until is a relation, not a bound
    (AvoidObstacleParams, AvoidObstacle, {}),
    (FollowLightParams, FollowLight, {}),
    (ThresholdParams, Threshold, {"reading": "ir"}),
    (FactParams, FactBelow, {"fact": "collided", "value": 0.5}),
    (BatteryBelowParams, BatteryBelow, {"fraction": 0.5}),
    (VoteParams, VoteArbiter, {}),
    (MasmArbiterParams, MasmArbiter, {}),
    (NoiseParams, lambda **kw: Noise.from_value(kw), {}),
    # dt = 0.01: the top speed then travels little enough per substep (a relation of three)
    (KheperaParams, lambda **kw: KheperaBatch(ARENA, 1, dt=0.01, **kw), {}),
    (RerunOptions, lambda **kw: RerunLogger(kw.pop("sink", "x.rrd"), **kw), {}),
    # the evolution tasks, made in Python as the GA's API makes them
    (task_params.AvoidObstacleParams, codi_tasks.AvoidObstacle, {}),
    (task_params.FollowLightParams, codi_tasks.FollowLight, {}),
]


def bounded_fields(schema: type[BaseModel]):
    """(field name, annotation, constraints) of each field with a numeric bound."""
    for name, field in schema.model_fields.items():
        annotation, metadata = _unwrap(field.annotation)
        metadata = [*field.metadata, *metadata]
        if annotation in (int, float) and range_text(metadata):
            yield (field.alias or name), annotation, metadata


def probes(annotation, metadata):
    """(value just outside, the edge inside) for each bound."""
    out = []
    for m in metadata:
        if annotation is int:
            outside = {at.Ge: lambda a: a - 1, at.Le: lambda b: b + 1}
        else:
            outside = {at.Ge: lambda a: math.nextafter(a, -math.inf),
                       at.Gt: lambda a: a, at.Le: lambda b: math.nextafter(b, math.inf),
                       at.Lt: lambda b: b}
        inside = {at.Ge: lambda a: a, at.Le: lambda b: b,
                  at.Gt: lambda a: math.nextafter(a, math.inf) if annotation is float else a + 1,
                  at.Lt: lambda b: math.nextafter(b, -math.inf) if annotation is float else b - 1}
        for kind, attr in ((at.Ge, "ge"), (at.Gt, "gt"), (at.Le, "le"), (at.Lt, "lt")):
            if isinstance(m, kind):
                bound = getattr(m, attr)
                out.append((outside[kind](bound), inside[kind](bound)))
    return out


PROBES = [(schema, make, base, name, out, edge)
          for schema, make, base in CASES
          for name, annotation, metadata in bounded_fields(schema)
          for out, edge in probes(annotation, metadata)]


def test_every_case_has_bounds_to_probe():
    probed = {schema for schema, *_ in PROBES}
    assert probed == {schema for schema, _, _ in CASES}


@pytest.mark.parametrize(("schema", "make", "base", "name", "outside", "edge"), PROBES,
                         ids=[f"{p[0].__name__}.{p[3]}={p[4]!r}" for p in PROBES])
def test_the_component_refuses_what_the_schema_refuses_in_its_words(schema, make, base, name,
                                                                    outside, edge):
    with pytest.raises(ValidationError):
        schema.model_validate({**base, name: outside})
    with pytest.raises(ValueError) as err:
        make(**{**base, name: outside})
    _, metadata = next((a, m) for n, a, m in bounded_fields(schema) if n == name)
    assert range_text(metadata) in str(err.value), str(err.value)
    assert name in str(err.value)
    schema.model_validate({**base, name: edge})
    make(**{**base, name: edge})  # the edge the schema allows is allowed


def test_a_bound_copied_into_a_component_would_be_caught():
    """The check itself: a component with its own, different bound fails it."""
    import attrs

    @attrs.define
    class Copied:
        speed: float = attrs.field(default=60.0)

        def __attrs_post_init__(self):
            if not -900.0 <= self.speed <= 900.0:  # schema: +-1000
                raise ValueError(f"speed must be within +-900, got {self.speed}")

    (_, annotation, metadata), = bounded_fields(GoStraightParams)
    for outside, edge in probes(annotation, metadata):
        with pytest.raises(ValueError) as err:
            Copied(speed=outside)
        assert range_text(metadata) not in str(err.value)
        with pytest.raises(ValueError):
            Copied(speed=edge)
