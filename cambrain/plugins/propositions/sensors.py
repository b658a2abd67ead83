"""Built-in proposition kinds: facts about a percept, as truth values in [0, 1]."""

from __future__ import annotations

import attrs

from cambrain.core import BuildContext, ParameterError, Params, Percept
from cambrain.core.converters import number
from cambrain.core.limits import MAX_PARAMETER
from cambrain.core.validation import Integer, Number, Text, one_of, schema_validator

REDUCERS = ("max", "min", "mean")  # numpy array methods


def _one_of(options):
    def check(instance, attribute, value):
        if value not in options:
            raise ValueError(f"{attribute.name} = {value!r} is not one of: {', '.join(options)}")
    return check


def _bound(value):
    """A number or None: a string bound would only fail at the first comparison."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or value != value:
        raise ValueError(f"a bound must be a number, got {value!r}")
    return float(value)


# -- the parameter schemas of these kinds (docs/scenarios.md) ------------------------------

Bound = Number(-MAX_PARAMETER, MAX_PARAMETER, description="within the reading's range")
Fraction = Number(0.0, 1.0, description="of the battery's capacity")


class InRegionParams(Params):
    region: Text


class ThresholdParams(Params):
    reading: Text
    reduce: one_of(*REDUCERS) = "max"
    above: Bound | None = None
    below: Bound | None = None
    index: list[Integer(0)] | None = None


class FactParams(Params):
    fact: Text
    value: Number(-MAX_PARAMETER, MAX_PARAMETER)


class BatteryBelowParams(Params):
    fraction: Fraction



@attrs.frozen
class InRegion:
    """True while the robot is inside a named arena region (the backend reports ``in_<name>``)."""

    region: str = attrs.field(validator=attrs.validators.instance_of(str))

    def bind(self, context: BuildContext) -> None:
        if self.region not in context.arena.regions:
            known = ", ".join(context.arena.regions) or "none"
            raise ParameterError(f"region '{self.region}' is not in arena.regions (defined: "
                                 f"{known})", key="region")

    def value(self, percept: Percept) -> float:
        return 1.0 if percept.info.get(f"in_{self.region}", 0.0) >= 0.5 else 0.0


def _identifier(instance, attribute, value):
    if not isinstance(value, str) or not value.isidentifier():
        raise ValueError(f"{attribute.name} must name one of the backend's readings, "
                         f"got {value!r}")


@attrs.frozen
class Threshold:
    """A reduced sensor reading compared with a bound: ``max(ir) > 700``, ``min(light) > 400``.

    ``reading`` names one of the backend's declared readings (``spec().readings``); at build
    the name, the bound (inside the reading's range) and ``index`` (inside its size) are
    checked against the spec, so any backend's readings work without a change here.
    """

    reading: str = attrs.field(validator=_identifier)
    reduce: str = attrs.field(default="max", validator=_one_of(tuple(REDUCERS)))
    above: float | None = attrs.field(default=None, converter=_bound,
                                      validator=schema_validator(ThresholdParams))
    below: float | None = attrs.field(default=None, converter=_bound,
                                      validator=schema_validator(ThresholdParams))
    index: list[int] | None = None

    def __attrs_post_init__(self) -> None:
        if (self.above is None) == (self.below is None):
            raise ParameterError("give exactly one of 'above' or 'below'",
                                 key="above" if self.above is not None else "")
        if self.index is not None and (not isinstance(self.index, list) or not self.index or
                                       not all(type(i) is int and i >= 0 for i in self.index)):
            raise ValueError(f"index must list sensor numbers (integers >= 0), got {self.index}")

    def bind(self, context: BuildContext) -> None:
        try:
            spec = context.reading(self.reading)
        except ValueError as exc:  # a reading the backend does not declare
            raise ParameterError(str(exc), key="reading") from None
        if spec is None:
            return
        if self.index is not None and max(self.index) >= spec.size:
            raise ParameterError(f"index must list sensor numbers 0..{spec.size - 1} of "
                                 f"reading '{self.reading}', got {self.index}", key="index")
        name = "above" if self.above is not None else "below"
        try:
            spec.check_bound(getattr(self, name), name)
        except ValueError as exc:
            raise ParameterError(str(exc), key=name) from None

    def value(self, percept: Percept) -> float:
        values = percept.readings[self.reading]
        if self.index is not None:
            values = values[self.index]
        if self.reduce != "mean" and values.dtype.kind in "iu" and values.size:
            # integer counts (every Khepera reading): Python's max over the list is exact
            # and a third of the array method's cost on 8 elements
            x = float(max(values.tolist()) if self.reduce == "max" else min(values.tolist()))
        else:
            x = float(getattr(values, self.reduce)())  # the array method: np.max(a) costs 4x
        if self.above is not None:
            return 1.0 if x > self.above else 0.0
        return 1.0 if x < self.below else 0.0


@attrs.frozen
class FactCompare:
    """A named backend fact (``percept.info``) compared with a value."""

    fact: str = attrs.field(validator=attrs.validators.instance_of(str))
    value_: float = attrs.field(alias="value", converter=number,
                                validator=schema_validator(FactParams))
    below: bool = True

    def bind(self, context: BuildContext) -> None:
        if context.facts is not None and self.fact not in context.facts:
            raise ParameterError(f"fact '{self.fact}' is not reported by the backend "
                                 f"(it reports: {', '.join(sorted(context.facts))})",
                                 key="fact")

    def value(self, percept: Percept) -> float:
        try:
            x = percept.info[self.fact]
        except KeyError:
            known = ", ".join(sorted(percept.info))
            raise KeyError(f"the backend reports no fact '{self.fact}' (it reports: {known})"
                           ) from None
        hit = x < self.value_ if self.below else x > self.value_
        return 1.0 if hit else 0.0


@attrs.frozen
class FactBelow(FactCompare):
    """``fact < value``."""

    below: bool = attrs.field(default=True, init=False)


@attrs.frozen
class FactAbove(FactCompare):
    """``fact > value``."""

    below: bool = attrs.field(default=False, init=False)


@attrs.frozen
class BatteryBelow:
    """True while the battery is below a fraction of its capacity."""

    fraction: float = attrs.field(converter=number,
                                  validator=schema_validator(BatteryBelowParams))

    def value(self, percept: Percept) -> float:
        return 1.0 if percept.battery_fraction < self.fraction else 0.0


__all__ = ["BatteryBelow", "BatteryBelowParams", "FactAbove", "FactBelow", "FactParams",
           "InRegion", "InRegionParams", "Threshold", "ThresholdParams"]
