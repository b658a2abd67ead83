"""The ``codi`` behaviour kind: an evolved CoDi module driving the robot.

Scenario usage: ``[behaviors.x] kind = "codi"; module = "follow_light"`` where ``module`` is
a shipped module name or a path to a module file, relative to the scenario file.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
from pydantic import Field

from cambrain.core import BuildContext, MotorCommand, ParameterError, Params, Percept
from cambrain.core.limits import MAX_PARAMETER
from cambrain.core.validation import Flag, Number, Text

from .controller import Controller
from .growth import Grown, grow
from .image import cell_type_image
from .limits import MAX_GROWTH_WORK, SCENARIO_GROWTH_WORK, SCENARIO_SIGNAL_WORK, growth_cap
from .mirror import Mirror
from .module_file import (
    ModuleFile,
    ModuleFileError,
    file_source,
    load_module,
    load_shipped,
    shipped_names,
)


def resolve_module(module: str, base_dir: Path) -> ModuleFile:
    """A shipped name, else a file path (relative to ``base_dir``); clear ValueError if neither."""
    return _resolve(module, base_dir)[0]


def _resolve(module: str, base_dir: Path) -> tuple[ModuleFile, str]:
    """The module and how messages name it."""
    if module in shipped_names():
        return load_shipped(module), f"shipped module '{module}'"
    if "\0" in module:
        raise ValueError(f"module {module[:40]!r} contains a NUL byte; give a shipped module "
                         "name or a file path")
    path = Path(module)
    path = path if path.is_absolute() else Path(base_dir) / path
    if os.path.lexists(path):  # a directory or a device is refused by load_module, by name
        return load_module(path), file_source(path)
    shown = module if len(module) <= 60 else module[:56] + " ..."
    raise ValueError(f"module '{shown}' is neither a shipped module (shipped: "
                     f"{', '.join(shipped_names()) or 'none yet'}) nor a file: tried "
                     f"{str(path)[:200]}")


def grow_module(module: ModuleFile, source: str = "module") -> Grown:
    """Grow a module within :func:`.limits.growth_cap` steps; a module still growing there
    is refused (ModuleFileError), not run half-grown."""
    cells = math.prod(module.space)
    cap = growth_cap(cells)
    grown = grow(module.chromosome, module.io, cap=cap, torus=module.torus)
    if not grown.converged[0]:
        raise ModuleFileError(source, f"still growing after {cap:,} growth steps; a module "
                                      f"of {cells:,} cells must settle within {cap:,} "
                                      f"(cells x growth steps <= {MAX_GROWTH_WORK:,})",
                              key="chromosome")
    return grown


class CoDiParams(Params):
    """The ``codi`` kind's parameters."""

    module: Text = Field(min_length=1, description="a shipped module name or a module "
                         "file path (relative to the scenario file)")
    max_speed: Number(le=MAX_PARAMETER, gt=0.0, description="mm/s of a fully driven wheel; "
                      "default: the backend's limit") | None = None
    mirror: Flag = Field(False, description="run the module bilaterally symmetric "
                         "(readings reflected left-right while the right side is the more "
                         "stimulated)")


class CoDiModule:
    """Grows its module once when bound, then keeps signalling state across steps.

    Its inputs take the backend's declared reading named in the module's I/O mapping
    (``ir`` or ``light``), scaled by that reading's range; ``max_speed`` (the speed of a
    fully driven wheel) defaults to the backend's wheel-speed limit. ``mirror = true`` runs
    the module bilaterally symmetric (:mod:`.mirror`): on the readings reflected left-right,
    wheels swapped back, whenever its right side is the more stimulated.
    """

    def __init__(self, module: str, max_speed: float | None = None,
                 mirror: bool = False) -> None:
        if not isinstance(module, str) or not module:
            raise ValueError("'module' must be a shipped module name or a module file path")
        if max_speed is not None and (isinstance(max_speed, bool) or not isinstance(
                max_speed, int | float) or not 0 < max_speed < math.inf):
            raise ValueError(f"max_speed must be a number > 0, got {max_speed!r}")
        if not isinstance(mirror, bool):
            raise ValueError(f"mirror must be true or false, got {mirror!r}")
        self.module = module
        self.max_speed = None if max_speed is None else float(max_speed)
        self.mirror = mirror
        self._controller: Controller | None = None
        self._mirror: Mirror | None = None
        self._identity = np.zeros(0, np.intp)  # set with the controller

    def bind(self, context: BuildContext) -> None:
        if self.max_speed is None:
            self.max_speed = context.max_speed if math.isfinite(context.max_speed) else None
        else:
            context.check_speeds(self, "max_speed")
        try:
            self._load(Path(context.base_dir), context)
        except ValueError as exc:  # the module named by 'module' cannot be used
            raise ParameterError(str(exc), key="module") from None

    def _load(self, base_dir: Path, context: BuildContext | None = None) -> None:
        module, source = _resolve(self.module, base_dir)
        reading = None if context is None else context.reading(module.io.reading)
        if context is not None:  # before growing: the budget bounds check time too
            cells = math.prod(module.space)
            try:
                context.budget.spend("CoDi cell updates",
                                     step=cells * module.io.steps_per_action,
                                     build=cells * growth_cap(cells),
                                     step_limit=SCENARIO_SIGNAL_WORK,
                                     build_limit=SCENARIO_GROWTH_WORK)
            except ValueError as exc:
                raise ModuleFileError(source, str(exc)) from None
        grown = grow_module(module, source)
        self._identity = np.arange(len(module.io.inputs))  # input i takes value i
        try:
            self._controller = Controller(grown, threshold=module.threshold,
                                          max_speed=self.max_speed, reading=reading)
        except ValueError as exc:
            raise ModuleFileError(source, str(exc), key="io") from None
        if self.mirror:  # the reflection comes from where the backend says its sensors are
            poses = self._controller.reading.poses
            if poses is None or len(poses) != len(module.io.inputs):
                raise ValueError(f"mirror needs the poses of reading '{module.io.reading}'"
                                 f"'s {len(module.io.inputs)} sensors")
            self._mirror = Mirror(poses)

    @property
    def controller(self) -> Controller:
        if self._controller is None:  # used outside a scenario: paths relative to cwd
            self._load(Path.cwd())
        assert self._controller is not None
        return self._controller

    def reset(self, rng: np.random.Generator) -> None:
        self.controller.reset(rng)

    def act(self, percept: Percept) -> MotorCommand:
        ctl = self.controller
        values = np.asarray(percept.readings[ctl.io.reading])
        if values.shape != self._identity.shape:  # the controller's error names the shapes
            left, right = ctl.act(values[None, :])[0]
            return MotorCommand(float(left), float(right))
        left, right = ctl.act_reading(values, self._identity, self._mirror)
        return MotorCommand(left, right)

    def cell_type_image(self) -> np.ndarray:
        """RGB picture of the grown CA-space (the rerun plugin logs it as
        ``modules/<behavior>/cells``)."""
        return cell_type_image(self.controller.network.grown)
