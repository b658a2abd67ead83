"""The rerun logger's options are a declared schema (``RerunOptions``): the logger
validates its arguments with it, errors name the option with the schema's bounds, and
the signature's defaults are the schema's."""

from __future__ import annotations

import inspect

import pytest

from cambrain.core import ScenarioErrors
from cambrain.core.errors import ParameterError
from cambrain.plugins.rerun import DEFAULT_SINK, RerunLogger, RerunOptions


@pytest.mark.parametrize(("kw", "key", "says"), [
    ({"chunk_steps": 0}, "RerunLogger.chunk_steps",
     "0 is out of range: expected 1 <= value <= 100,000,000"),
    ({"chunk_steps": 2.0}, "RerunLogger.chunk_steps", "expected an integer, got number 2.0"),
    ({"chunk_steps": True}, "RerunLogger.chunk_steps", "expected an integer, got boolean"),
    ({"blueprint": "yes"}, "RerunLogger.blueprint", "expected true or false, got string"),
    ({"sink": 5}, "RerunLogger.sink", "expected a string, got integer 5"),
])
def test_a_bad_option_names_itself_and_what_is_allowed(kw, key, says):
    kw = {"sink": "x.rrd", **kw}
    sink = kw.pop("sink")
    with pytest.raises(ParameterError) as err:
        RerunLogger(sink, **kw)
    assert err.value.key == key and says in str(err.value)
    assert isinstance(err.value, ValueError)  # as the logger's arguments always were


def test_every_bad_option_is_reported_at_once():
    with pytest.raises(ScenarioErrors) as err:
        RerunLogger("x.rrd", chunk_steps=0, blueprint=1)
    assert [e.key for e in err.value.errors] == ["RerunLogger.chunk_steps",
                                                 "RerunLogger.blueprint"]


def test_the_signature_is_the_schema():
    sig = inspect.signature(RerunLogger)
    fields = RerunOptions.model_fields
    assert list(sig.parameters) == list(fields)
    for name, p in sig.parameters.items():
        assert p.default == fields[name].default, name
    assert fields["sink"].default == DEFAULT_SINK
    schema = RerunOptions.model_json_schema()
    assert schema["properties"]["chunk_steps"]["minimum"] == 1
    assert schema["additionalProperties"] is False
    logger = RerunLogger("runs/a.rrd", chunk_steps=7, blueprint=False)
    assert (logger.sink, logger.chunk_steps, logger.send_blueprint) == ("runs/a.rrd", 7, False)
