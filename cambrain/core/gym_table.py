"""The ``[gym]`` table of a scenario: reward and termination for ``cambrain.gym``.

The core declares its schema (so ``cambrain check`` validates it, ``cambrain schema``
shows it, and its bounds are written once) but does nothing with it: ``cambrain run``
ignores the table; :mod:`cambrain.gym` (the optional extra) reads it into a
``GymConfig``. What the keys mean is in docs/gym.md and ``cambrain.gym.config``. Which
facts a backend has is known once it is built: :func:`fact_problems` checks the names.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Any

from pydantic import Field, ValidationError

from .errors import ScenarioError, raise_all
from .limits import MAX_ENTRIES, MAX_STEPS
from .observation import ACTION_UNITS
from .spec import BackendSpec
from .validation import Integer, Number, Table, Text, one_of, problems

#: magnitude beyond which a reward weight is refused (a sum over a long episode stays finite)
LARGEST_WEIGHT = 1e9
Weight = Number(-LARGEST_WEIGHT, LARGEST_WEIGHT)


class GymReward(Table):
    """``[gym.reward]``: the weights of a step's reward: ``alive`` is paid for each step
    after which the robot lives, ``battery`` times the battery fraction each step,
    ``facts`` ``{fact: weight}`` weight times the fact's value each step, ``terminal``
    on the step that terminates the episode."""

    alive: Weight = 1.0
    battery: Weight = 0.0
    facts: Annotated[dict[Text, Weight], Field(max_length=MAX_ENTRIES)] = {}
    terminal: Weight = 0.0


class GymTable(Table):
    """``[gym]``: episode length, termination, reward and action units of the
    ``cambrain/Scenario-v0`` environment (``cambrain run`` ignores it)."""

    max_steps: Integer(1, MAX_STEPS, description="steps") | None = Field(
        None, description="an episode is truncated after this many; default: "
        "scenario.max_steps")
    terminate_when: Annotated[list[Text], Field(max_length=MAX_ENTRIES)] = Field(
        [], description="facts of the backend that end the episode when > 0")
    reward: GymReward = GymReward()
    action_units: one_of(*ACTION_UNITS) = Field(
        "fraction", description="actions as fractions of max_speed, or in mm/s")


def fact_problems(table: GymTable, spec: BackendSpec) -> list[ScenarioError]:
    """The facts ``table`` names that the backend (``spec``) does not declare, each under
    its key (``gym.terminate_when``, ``gym.reward.facts.<name>``)."""
    known = ", ".join(spec.fact_names) or "none"

    def problem(name: Any, key: str) -> ScenarioError:
        return ScenarioError(f"{name!r} is not a fact of the backend (its facts: {known})",
                             key=key)

    out = [problem(f, "gym.terminate_when") for f in table.terminate_when
           if f not in spec.fact_names]
    out += [problem(f, f"gym.reward.facts.{f}") for f in table.reward.facts
            if f not in spec.fact_names]
    return out


def gym_table(raw: Mapping[str, Any]) -> GymTable:
    """A scenario document's ``[gym]`` table, validated (the defaults if it has none);
    a :class:`ScenarioError` (several: ``ScenarioErrors``) names each bad key."""
    try:
        return GymTable.model_validate(raw.get("gym", {}))
    except ValidationError as exc:
        raise_all(problems(exc, GymTable, "gym"))
        raise  # pragma: no cover - raise_all raised
