"""The rerun logger's options, declared as a schema like every kind's parameters.

They have no scenario surface (a scenario file names no logger: ``cambrain run`` takes
``--rerun SINK``/``--no-rerun``, Python code passes ``RerunLogger(sink, chunk_steps=,
blueprint=)``), so the schema is the Python API's: :class:`RerunLogger` validates its
arguments with it, and an error names the option (``RerunLogger.chunk_steps``), the value
and the bounds, in the words of a scenario error. ``cambrain schema`` does not show it
(no table holds it); ``RerunOptions.model_json_schema()`` does.
"""

from __future__ import annotations

from typing import Any

from pydantic import Field, ValidationError

from cambrain.core.errors import ParameterError, ScenarioErrors
from cambrain.core.limits import MAX_STEPS
from cambrain.core.params import Params
from cambrain.core.validation import Flag, Integer, Text, problems

DEFAULT_SINK = "runs/{name}-seed{seed}.rrd"
#: the prefix of an option's key in messages
WHERE = "RerunLogger"


class RerunOptions(Params):
    """``RerunLogger(sink, *, chunk_steps, blueprint)``."""

    sink: Text = Field(DEFAULT_SINK, description="a FILE.rrd ({name} and {seed} filled in), "
                       "'spawn', or a rerun+http://HOST:PORT/proxy URL")
    chunk_steps: Integer(1, MAX_STEPS, description="steps buffered before each send") = 2000
    blueprint: Flag = Field(True, description="send the viewer layout with the recording")


def default(name: str) -> Any:
    """An option's default, as the schema declares it."""
    return RerunOptions.model_fields[name].default


def rerun_options(**values: Any) -> RerunOptions:
    """``values`` validated; a :class:`ParameterError` (a ValueError) naming the option,
    or a ScenarioErrors of several."""
    try:
        return RerunOptions.model_validate(values)
    except ValidationError as exc:
        found = problems(exc, RerunOptions, WHERE)
    if len(found) == 1:
        raise ParameterError(found[0].detail, key=found[0].key)
    raise ScenarioErrors(found)
