"""The report's spec (``reports/results.toml``): which cells to run, read into :class:`Cell`s.

A cell is one scenario with fixed ``--set`` overrides, run over seeds ``1..seeds`` for
``steps`` steps. The spec names conditions (scenario + overrides), module types and
arbiters (crossed into the survival grid), modules alone (baselines, in every condition),
MASM parameters and factors (sensitivity, in the conditions named) and the cells re-run with
per-step statistics (``[detail]``).
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import attrs

from cambrain.core import CambrainError

SPEC = Path("reports/results.toml")
SENSITIVITY_PARAMS = ("pi", "theta", "gamma", "phi", "delta")


@attrs.frozen
class Cell:
    """One set of runs: ``id`` names its result files; ``group`` is ``survival``, ``alone``
    or ``sensitivity``; ``labels`` say what it is (condition, modules, arbiter, ...)."""

    id: str
    group: str
    scenario: str
    sets: tuple[str, ...]
    labels: Mapping[str, str]


@attrs.frozen
class Detail:
    """The ``[detail]`` table: per-step statistics and trajectories of masm/evolved cells."""

    conditions: tuple[str, ...]
    behaviour: str
    rival: str
    battery_bins: int
    trajectory_seed: int
    #: the arbiters (of ``[arbiters]``) whose evolved cells get the statistics too; the
    #: first's trajectories are drawn
    arbiters: tuple[str, ...] = ("masm",)


@attrs.frozen
class ReportSpec:
    path: Path
    seeds: int
    steps: int
    full: bool  # seeds and steps are the spec's [defaults] (the report, not a quick look)
    conditions: Mapping[str, str]   # name -> label
    modules: tuple[str, ...]
    arbiters: tuple[str, ...]
    alone: tuple[str, ...]
    sensitivity_conditions: tuple[str, ...]
    sensitivity: Mapping[str, float]  # param -> the paper's value
    factors: tuple[float, ...]
    detail: Detail
    paper: Mapping[str, Any]
    cells: tuple[Cell, ...]

    def cell(self, cell_id: str) -> Cell:
        for c in self.cells:
            if c.id == cell_id:
                return c
        raise KeyError(cell_id)

    def survival_id(self, condition: str, modules: str = "evolved",
                    arbiter: str = "masm") -> str:
        return f"{condition}.{modules}.{arbiter}"

    def detail_keys(self) -> list[tuple[str, str, str]]:
        """(key, condition, arbiter) of every statistics run: the key is the condition for
        the first of ``[detail] arbiters``, ``<condition>.<arbiter>`` for the others."""
        first = self.detail.arbiters[0]
        return [(c if a == first else f"{c}.{a}", c, a)
                for a in self.detail.arbiters for c in self.detail.conditions]

    def detail_label(self, key: str) -> str:
        for k, cond, arb in self.detail_keys():
            if k == key:
                return self.conditions[cond] + ("" if k == cond else f", {arb}")
        raise KeyError(key)

    def detail_cell(self, key: str) -> str:
        """The survival cell a statistics run repeats."""
        cond, arb = next((c, a) for k, c, a in self.detail_keys() if k == key)
        return self.survival_id(cond, arbiter=arb)

    def sensitivity_id(self, condition: str, param: str, factor: float) -> str:
        if factor == 1.0:
            return self.survival_id(condition)
        return f"{condition}.{param}.x{factor:g}"


def _strings(value: Any, where: str, path: Path) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise CambrainError(f"{path}: {where} must be a list of 'key=value' strings, got "
                            f"{value!r}")
    return tuple(value)


def _table(doc: Mapping[str, Any], key: str, path: Path) -> dict[str, Any]:
    value = doc.get(key)
    if not isinstance(value, dict) or not value:
        raise CambrainError(f"{path}: [{key}] is missing or empty")
    return value


def load_spec(path: str | Path = SPEC, seeds: int | None = None,
              steps: int | None = None) -> ReportSpec:
    """Read the spec; ``seeds``/``steps`` override its ``[defaults]``. CambrainError names
    the file and the key for bad input."""
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise CambrainError(f"cannot read the report spec {path}: "
                            f"{exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise CambrainError(f"{path}: not valid TOML: {exc}") from None
    defaults = doc.get("defaults", {})
    default = int(defaults.get("seeds", 100)), int(defaults.get("steps", 20000))
    seeds = default[0] if seeds is None else int(seeds)
    steps = default[1] if steps is None else int(steps)
    if not 1 <= seeds <= 10_000 or not 1 <= steps <= 10_000_000:
        raise CambrainError(f"seeds must be 1..10000 and steps 1..10,000,000, got {seeds} "
                            f"and {steps}")
    conditions = _table(doc, "conditions", path)
    modules = _table(doc, "modules", path)
    arbiters = _table(doc, "arbiters", path)
    alone = doc.get("alone", {})
    cells: list[Cell] = []
    cond_sets = {}
    for name, c in conditions.items():
        if not isinstance(c, dict) or not isinstance(c.get("scenario"), str):
            raise CambrainError(f"{path}: conditions.{name}.scenario must be a file name")
        cond_sets[name] = (c["scenario"], _strings(c.get("set", []), f"conditions.{name}.set",
                                                   path))
    for cond, (scenario, base) in cond_sets.items():
        for mod, mod_sets in modules.items():
            for arb, arb_sets in arbiters.items():
                sets = (*base, *_strings(mod_sets, f"modules.{mod}", path),
                        *_strings(arb_sets, f"arbiters.{arb}", path))
                cells.append(Cell(f"{cond}.{mod}.{arb}", "survival", scenario, sets,
                                  {"condition": cond, "modules": mod, "arbiter": arb}))
        for module, table in alone.items():
            sets = (*base, *_strings(table.get("set", []), f"alone.{module}.set", path))
            cells.append(Cell(f"{cond}.alone.{module}", "alone", scenario, sets,
                              {"condition": cond, "module": module}))
    sens = doc.get("sensitivity", {})
    sens_conds = sens.get("conditions", [sens.get("condition", next(iter(cond_sets)))])
    if isinstance(sens_conds, str):
        sens_conds = [sens_conds]
    if not isinstance(sens_conds, list):
        raise CambrainError(f"{path}: sensitivity.conditions must be a list of condition "
                            f"names, got {sens_conds!r}")
    for sens_cond in sens_conds:
        if sens_cond not in cond_sets:
            raise CambrainError(f"{path}: sensitivity.conditions: '{sens_cond}' is not one "
                                f"of the conditions ({', '.join(cond_sets)})")
    params = {k: float(v) for k, v in sens.get("params", {}).items()}
    unknown = set(params) - set(SENSITIVITY_PARAMS)
    if unknown:
        raise CambrainError(f"{path}: sensitivity.params: {sorted(unknown)} are not MASM "
                            f"parameters ({', '.join(SENSITIVITY_PARAMS)})")
    factors = tuple(float(f) for f in sens.get("factors", []))
    for sens_cond in sens_conds:
        scenario, base = cond_sets[sens_cond]
        for param, value in params.items():
            for factor in factors:
                if factor == 1.0:
                    continue
                cells.append(Cell(f"{sens_cond}.{param}.x{factor:g}", "sensitivity",
                                  scenario, (*base, f"arbiter.{param}={value * factor:g}"),
                                  {"condition": sens_cond, "param": param,
                                   "factor": f"{factor:g}"}))
    d = doc.get("detail", {})
    detail = Detail(tuple(d.get("conditions", [])), d.get("behaviour", "following_light"),
                    d.get("rival", "going_straight"), int(d.get("battery_bins", 10)),
                    int(d.get("trajectory_seed", 1)),
                    tuple(_strings(d.get("arbiters", ["masm"]), "detail.arbiters", path)))
    for cond in detail.conditions:
        if cond not in cond_sets:
            raise CambrainError(f"{path}: detail.conditions: '{cond}' is not a condition")
    for arb in detail.arbiters:
        if arb not in arbiters:
            raise CambrainError(f"{path}: detail.arbiters: '{arb}' is not in [arbiters]")
    if not detail.arbiters:
        raise CambrainError(f"{path}: detail.arbiters: name at least one arbiter")
    ids = [c.id for c in cells]
    if len(set(ids)) != len(ids):
        raise CambrainError(f"{path}: two cells have one name; rename a condition, module "
                            f"type or arbiter")
    labels = {k: v.get("label", k) for k, v in conditions.items()}
    return ReportSpec(path, seeds, steps, (seeds, steps) == default, labels,
                      tuple(modules), tuple(arbiters), tuple(alone), tuple(sens_conds), params,
                      factors, detail, doc.get("paper", {}), tuple(cells))


def subset(spec: ReportSpec, cells: list[str] | None) -> ReportSpec:
    """The spec with only the named cells (for tests and quick looks); all if None."""
    if not cells:
        return spec
    unknown = set(cells) - {c.id for c in spec.cells}
    if unknown:
        raise CambrainError(f"--cells: no such cell {sorted(unknown)} in {spec.path}")
    return attrs.evolve(spec, cells=tuple(c for c in spec.cells if c.id in cells))
