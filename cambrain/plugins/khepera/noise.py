"""Per-robot noise streams, drawn in blocks from seeded numpy Generators.

Each robot owns a Generator and consumes exactly 26 uniforms per step whatever the noise
amplitudes, so robot i of a batch and a single robot with the same seed see the same noise,
bit for bit. Drawing a block of steps at a time keeps the per-step cost to array slicing;
for small batches the block also precomputes what a robot that senses nothing reads (most
steps of a single robot in open space), so that such a step costs one copy instead of the
noise arithmetic.

Motion noise (``translation``, ``rotation``), after Khepera Simulator 2.0, whose manual
(O. Michel, 1996; recalled from memory here, not re-checked against its C sources) adds
+-10 % to the amplitude of the motors' speed and +-5 % to the direction that results from
the difference of their speeds, anew at every step. The backend applies noise as one factor
per wheel, so the two are drawn as a common-mode and a differential-mode factor:
``left *= 1 + t x - r y`` and ``right *= 1 + t x + r y`` with x, y uniform in [-1, 1).
Driving straight, the speed varies by +-t and the heading drifts at up to 2 r v / wheel
base (Khepera Simulator keeps a straight course straight); turning on the spot, the turn
rate varies by +-t. The two uniforms come from a generator of their own, derived from the
robot's seed, and are drawn only when motion noise is on: the 26 sensor and wheel uniforms
of a seed are the same with motion noise on or off.
"""

from __future__ import annotations

from collections.abc import Sequence

import attrs
import numpy as np

from .params import Noise
from .raycast import SMALL_BATCH
from .sensing import LIGHT_START, blank_counts, ir_counts, light_counts

IR_BACKGROUND_MAX = 6  # Khepera Simulator 2.0: 0..6 at random when nothing is seen
_PER_STEP = 8 + 8 + 8 + 2  # ir gain, ir background, light gain, wheel gain
_MOTION_KEY = 0x6D6F7469  # "moti": the motion generator's extra spawn-key word


def motion_seed(seed: int | np.random.SeedSequence) -> np.random.SeedSequence:
    """The seed of a robot's motion-noise generator: a child of its noise seed that no
    ``spawn()`` hands out, derived without touching the caller's SeedSequence."""
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return np.random.SeedSequence(ss.entropy, spawn_key=(*ss.spawn_key, _MOTION_KEY),
                                  pool_size=ss.pool_size)


@attrs.frozen(eq=False)
class NoiseBlock:
    """The noise of ``steps`` consecutive steps for N robots, step first: multipliers
    U[1-n, 1+n) and IR background 0..6 [steps, N, 8]; wheels [steps, N, 2]; for small
    batches the blank counts [steps, N, 8] (else None)."""

    ir_mult: np.ndarray
    ir_background: np.ndarray  # integers as floats (all 0 when noise.ir == 0)
    light_mult: np.ndarray
    wheel_mult: np.ndarray
    ir_blank: np.ndarray | None  # int: IR readings when no ray hits
    light_blank: np.ndarray | None  # int: light readings when no lamp is in reach


class _AtStep:
    """A :class:`NoiseRow` field: the block's field of that name, at the row's step."""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, row: NoiseRow, owner: type | None = None) -> np.ndarray:
        return getattr(row.block, self.name)[row.k]


class NoiseRow:
    """One step's noise for N robots: step ``k`` of a :class:`NoiseBlock`, its fields
    sliced when read (a stream hands out a row every step, and most steps read only some
    fields: making six slices for each row cost a one-robot step about 4 us)."""

    __slots__ = ("block", "k")

    def __init__(self, block: NoiseBlock, k: int) -> None:
        self.block, self.k = block, k  # compiled readers take the block and the step

    ir_mult = _AtStep()  # [N, 8]
    ir_background = _AtStep()  # [N, 8]
    light_mult = _AtStep()  # [N, 8]
    wheel_mult = _AtStep()  # [N, 2]

    def blank_ir(self) -> np.ndarray:
        """IR counts of robots whose rays all miss (a fresh array)."""
        blank = self.block.ir_blank
        if blank is None:
            return ir_counts(np.zeros_like(self.ir_mult), self.ir_mult, self.ir_background)
        return blank[self.k].copy()

    def blank_light(self) -> np.ndarray:
        """Light counts of robots out of reach of every lamp (a fresh array)."""
        blank = self.block.light_blank
        if blank is None:
            return light_counts(np.full_like(self.light_mult, LIGHT_START), self.light_mult)
        return blank[self.k].copy()


class NoiseStream:
    """Yields a NoiseRow per step for robots seeded by ``seeds``."""

    def __init__(self, noise: Noise, seeds: Sequence[int | np.random.SeedSequence],
                 block: int = 64) -> None:
        self.noise = noise
        self.rngs = [np.random.default_rng(s) for s in seeds]
        self.motion_rngs = ([np.random.default_rng(motion_seed(s)) for s in seeds]
                            if noise.translation > 0 or noise.rotation > 0 else None)
        self.block = block
        self._k = block
        self._block: NoiseBlock | None = None

    def _refill(self) -> None:
        self._u = np.empty((len(self.rngs), self.block, _PER_STEP))
        for rng, out in zip(self.rngs, self._u, strict=True):
            rng.random(out=out)  # in place: no per-robot temporaries to stack
        self._m = None
        if self.motion_rngs is not None:
            self._m = np.empty((len(self.motion_rngs), self.block, 2))
            for rng, out in zip(self.motion_rngs, self._m, strict=True):
                rng.random(out=out)
        self._block = self._derive(self._u, self._m)
        self._k = 0

    def _derive(self, draws: np.ndarray, motion: np.ndarray | None) -> NoiseBlock:
        """The noise of the uniforms ``draws`` [N, steps, 26] (and ``motion`` [N, steps, 2]
        when motion noise is on); each value depends on its own uniforms only, so a
        robot's rows do not depend on which robots share the block."""
        u = draws.transpose(1, 0, 2)  # [steps, N, 26]
        n = self.noise

        def gain(cols: slice, amp: float) -> np.ndarray:
            return 1.0 + amp * (2.0 * u[:, :, cols] - 1.0)

        ir_mult = gain(slice(0, 8), n.ir)
        bg = np.floor(u[:, :, 8:16] * (IR_BACKGROUND_MAX + 1)) if n.ir > 0 else \
            np.zeros_like(u[:, :, 8:16])
        light = gain(slice(16, 24), n.light)
        wheels = gain(slice(24, 26), n.wheels)
        if motion is not None:
            wheels = wheels * self._motion(motion)
        ir_blank = light_blank = None  # big batches rarely see nothing at all
        if draws.shape[0] <= SMALL_BATCH:
            ir_blank, light_blank = blank_counts(ir_mult, bg, light)
        return NoiseBlock(ir_mult, bg, light, wheels, ir_blank, light_blank)

    def _motion(self, draws: np.ndarray) -> np.ndarray:
        """Per-wheel factors [steps, N, 2] of the common (translation) and differential
        (rotation) motion noise, from uniforms [N, steps, 2]."""
        m = 2.0 * draws.transpose(1, 0, 2) - 1.0  # [steps, N, 2] in [-1, 1)
        common = 1.0 + self.noise.translation * m[:, :, 0]
        diff = self.noise.rotation * m[:, :, 1]
        return np.stack([common - diff, common + diff], axis=-1)

    def restart(self, robots: Sequence[int],
                seeds: Sequence[int | np.random.SeedSequence]) -> NoiseRow:
        """Give ``robots`` fresh generators seeded by ``seeds`` (one each) and return their
        first row (one row per such robot), the others' streams untouched.

        A fresh robot's stream is its generator's uniforms in order, 26 (and 2 motion) per
        step: the first step's are drawn here, the rest of the current block is redrawn
        from where that leaves the generator, and later blocks continue it; so a restarted
        robot gets, step for step, the noise of a new stream with its seed."""
        m = len(robots)
        first = np.empty((m, 1, _PER_STEP))
        first_motion = None if self.motion_rngs is None else np.empty((m, 1, 2))
        k = self._k
        for j, (i, seed) in enumerate(zip(robots, seeds, strict=True)):
            rng = self.rngs[i] = np.random.default_rng(seed)
            rng.random(out=first[j])
            if k < self.block:
                rng.random(out=self._u[i, k:])
            if self.motion_rngs is not None:
                mrng = self.motion_rngs[i] = np.random.default_rng(motion_seed(seed))
                mrng.random(out=first_motion[j])
                if k < self.block:
                    mrng.random(out=self._m[i, k:])
        if k < self.block:
            rest = self._derive(self._u[:, k:], None if self._m is None else self._m[:, k:])
            for field in attrs.fields(NoiseBlock):
                mine = getattr(self._block, field.name)
                if mine is not None:
                    mine[k:] = getattr(rest, field.name)
        return NoiseRow(self._derive(first, first_motion), 0)

    def next(self) -> NoiseRow:
        if self._k >= self.block:
            self._refill()
        row = NoiseRow(self._block, self._k)
        self._k += 1
        return row
