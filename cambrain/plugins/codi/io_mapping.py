"""Where a robot's readings enter a CA-space and how output spikes become wheel speeds.

Inputs: one fixed cell per value of the mapping's ``reading`` (a reading the backend
declares, e.g. the Khepera's 8 IR sensors) is forced to be an *input cell*: it grows axons
on every face (no dendrites) and, while signalling, fires the rate-coded spike train of one
sensor into those axons (its stimulus: the value scaled by the reading's declared range, 1 at
the salient end: a close obstacle, a bright light); the cell's chromosome sign bit makes
the input excitatory or inhibitory.
Outputs: 2 fixed cells are forced to be neurons (left wheel, right wheel); their firing rate
over one control step (``steps_per_action`` signalling steps) sets the wheel speed:
``v = max_speed * (silent + (busy - silent) * min(rate / rate_full, 1))``: ``silent`` is the
normalised speed of a wheel whose output neuron never fires, ``busy`` that of one firing at
``rate_full`` or more. The default (-1, +1) makes activity drive forward; the evolution
tasks use (+1, -1), a "brake" coding in which a silent network cruises and spikes caused by
a stimulus slow or reverse a wheel, which is what Braitenberg-style reflexes need.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal

import attrs
import numpy as np

from cambrain.core.spec import Reading

from .limits import MAX_STEPS_PER_ACTION

Cell = tuple[int, ...]


def _cells(value: Any) -> tuple[Cell, ...]:
    return tuple(tuple(int(c) for c in cell) for cell in value)


@attrs.frozen
class IOMapping:
    """Fixed input / output cells and the coding parameters (stored in module files)."""

    inputs: tuple[Cell, ...] = attrs.field(converter=_cells)
    outputs: tuple[Cell, ...] = attrs.field(converter=_cells)
    reading: Literal["ir", "light"] = attrs.field(
        default="ir", validator=attrs.validators.in_(("ir", "light")))
    steps_per_action: int = attrs.field(default=16, converter=int)
    input_rate: float = attrs.field(default=0.5, converter=float)
    coding: Literal["deterministic", "bernoulli"] = attrs.field(
        default="deterministic", validator=attrs.validators.in_(("deterministic", "bernoulli")))
    rate_full: float = attrs.field(default=0.5, converter=float)
    silent: float = attrs.field(default=-1.0, converter=float)
    busy: float = attrs.field(default=1.0, converter=float)

    def __attrs_post_init__(self) -> None:
        if len(self.outputs) != 2:
            raise ValueError("a CoDi module has 2 output cells (left, right), "
                             f"got {len(self.outputs)}")
        cells = self.inputs + self.outputs
        if len(set(cells)) != len(cells):
            raise ValueError("input and output cells must all be different")
        if len({len(c) for c in cells}) != 1:
            raise ValueError("input and output cells must have the same dimension")
        if not 1 <= self.steps_per_action <= MAX_STEPS_PER_ACTION:
            raise ValueError(f"steps_per_action must be in 1..{MAX_STEPS_PER_ACTION}, "
                             f"got {self.steps_per_action}")
        if not 0.0 < self.input_rate <= 1.0 or not 0.0 < self.rate_full <= 1.0:
            raise ValueError("input_rate and rate_full must be in (0, 1]")
        if not (-1.0 <= self.silent <= 1.0 and -1.0 <= self.busy <= 1.0):
            raise ValueError("silent and busy are normalised speeds in [-1, 1]")

    @classmethod
    def default(cls, space: tuple[int, ...], reading: str = "ir", n_inputs: int = 8,
                **params: Any) -> IOMapping:
        """Inputs spread along the west side (x = 1), outputs on the east side (x = X-2) at
        one and two thirds of the height; in 3-D all in the middle z plane."""
        space = tuple(int(s) for s in space)
        X, Y = space[0], space[1]
        if X < 4 or n_inputs > Y:
            raise ValueError(f"space {space} is too small for {n_inputs} inputs and 2 outputs")
        extra = (space[2] // 2,) if len(space) == 3 else ()
        ys = np.round(np.linspace(0, Y - 1, n_inputs)).astype(int)
        inputs = [(1, int(y), *extra) for y in ys]
        outputs = [(X - 2, Y // 3, *extra), (X - 2, (2 * Y) // 3, *extra)]
        return cls(inputs=inputs, outputs=outputs, reading=reading, **params)

    def check_space(self, space: tuple[int, ...]) -> None:
        for cell in self.inputs + self.outputs:
            inside = all(0 <= c < s for c, s in zip(cell, space, strict=False))
            if len(cell) != len(space) or not inside:
                raise ValueError(f"I/O cell {cell} is outside the CA-space {space}")

    def index(self, cells: tuple[Cell, ...]) -> tuple[np.ndarray, ...]:
        """Fancy index (one int array per space axis) for ``array[:, *index]``."""
        return tuple(np.array(axis, dtype=np.intp) for axis in zip(*cells, strict=True))

    def pick(self, readings: Mapping[str, np.ndarray]) -> np.ndarray:
        """The array this mapping's inputs take, out of the named readings (a Percept's or
        a batch step's)."""
        return readings[self.reading]

    def stimulus(self, readings: np.ndarray, spec: Reading) -> np.ndarray:
        """Readings ``[..., n_inputs]`` -> stimulus in [0, 1] (1 = close obstacle / bright),
        scaled by ``spec``, the backend's declaration of the reading."""
        return spec.stimulus(readings)

    def speeds(self, counts: np.ndarray, max_speed: float) -> np.ndarray:
        """Output spike counts over one control step ``[P, 2]`` -> wheel speeds (mm/s)."""
        rate = np.asarray(counts, dtype=np.float64) / self.steps_per_action
        level = np.minimum(rate / self.rate_full, 1.0)
        return max_speed * (self.silent + (self.busy - self.silent) * level)

    def to_dict(self) -> dict[str, Any]:
        d = attrs.asdict(self)
        d["inputs"] = [list(c) for c in self.inputs]
        d["outputs"] = [list(c) for c in self.outputs]
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> IOMapping:
        """Lenient (attrs converters); module files are read strictly by :mod:`.module_file`."""
        return cls(**d)


def spike_trains(stimulus: np.ndarray, phase: np.ndarray, steps: int, rate: float,
                 coding: str, rng: np.random.Generator | None) -> np.ndarray:
    """Rate-code a stimulus ``[P, n]`` into spikes ``bool [steps, P, n]``.

    Deterministic: a phase accumulator gains ``rate * stimulus`` per step and a spike is
    emitted each time it passes an integer (``phase`` is updated in place, so trains are
    continuous across control steps). Bernoulli: a spike with probability
    ``rate * stimulus`` per step, from the seeded ``rng``.
    """
    p = rate * np.asarray(stimulus, dtype=np.float64)
    if coding == "bernoulli":
        if rng is None:
            raise ValueError("Bernoulli rate coding needs a seeded rng (call reset(rng))")
        return rng.random((steps, *p.shape)) < p
    t = np.arange(1, steps + 1, dtype=np.float64).reshape((steps,) + (1,) * p.ndim)
    levels = np.floor(phase + p * t + 1e-9)
    prev = np.concatenate([np.floor(phase + 1e-9)[None], levels[:-1]])
    phase += p * steps
    phase -= np.floor(phase + 1e-9)
    return levels > prev
