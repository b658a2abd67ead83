"""A scenario for an environment: the file, its ``[gym]`` table and the overrides, built.

The core's scenario format declares the ``[gym]`` table's schema (so ``cambrain check``
validates it with the rest of the file) and ignores it; here it is read, with the ``gym.*``
overrides applied to it and the others to the scenario, exactly as ``--set`` does.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import attrs

from cambrain.core import Registry, Run, Scenario, ScenarioError, build, parse_scenario
from cambrain.core.observation import ObservationLayout
from cambrain.core.scenario import apply_overrides, parse_override, read_toml

from .config import GymConfig, parse_config


@attrs.frozen(eq=False)
class Prepared:
    """A scenario built for an environment: the run (backend, spec), the gym settings and
    the observation layout."""

    scenario: Scenario
    run: Run
    config: GymConfig
    layout: ObservationLayout


def prepare(scenario: str | Path | Scenario, overrides: Iterable[str] | Mapping[str, Any],
            registry: Registry | None, gym_keys: Mapping[str, Any]) -> Prepared:
    """Load and build ``scenario`` as ``cambrain run`` does (every component checked) and
    read its gym settings (``gym_keys`` over the ``[gym]`` table)."""
    parsed, table = load(scenario, overrides)
    run = build(parsed, registry)
    config = parse_config({**table, **gym_keys}, run.spec, parsed.max_steps,
                          file=str(parsed.path) if parsed.path else None)
    return Prepared(parsed, run, config, ObservationLayout.from_spec(run.spec,
                                                                     config.action_units))


def _pairs(overrides: Iterable[str] | Mapping[str, Any]) -> list[tuple[str, Any]]:
    if isinstance(overrides, Mapping):
        return list(overrides.items())
    if isinstance(overrides, str):
        raise ScenarioError(f"overrides must be a list of 'key.path=value' strings, got the "
                            f"string {overrides!r}")
    return [parse_override(item) for item in overrides]


def load(scenario: str | Path | Scenario,
         overrides: Iterable[str] | Mapping[str, Any] = ()) -> tuple[Scenario, dict[str, Any]]:
    """The parsed scenario and its ``[gym]`` table (``{}`` if it has none)."""
    pairs = _pairs(overrides)
    gym_pairs = {k.removeprefix("gym."): v for k, v in pairs if k.startswith("gym.")}
    rest = dict((k, v) for k, v in pairs if not k.startswith("gym."))
    if any(k == "gym" for k, _ in pairs):
        raise ScenarioError("set the keys of the gym table one by one (gym.max_steps=...)",
                            key="gym")
    if isinstance(scenario, Scenario):
        parsed = scenario.with_overrides(rest) if rest else scenario
        return parsed, apply_overrides(dict(parsed.raw.get("gym", {})), gym_pairs)
    if not isinstance(scenario, str | Path):
        raise ScenarioError(f"scenario must be a path to a scenario file or a Scenario, got "
                            f"{type(scenario).__name__}")
    path = Path(scenario)
    raw = read_toml(path)
    try:
        parsed = parse_scenario(raw, path=path)
        if rest:
            parsed = parsed.with_overrides(rest)
        return parsed, apply_overrides(dict(raw.get("gym", {})), gym_pairs)
    except ScenarioError as exc:
        raise exc.located(file=str(path)) from None
