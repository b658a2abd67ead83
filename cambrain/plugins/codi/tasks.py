"""Fitness tasks for evolving CoDi modules, evaluated in batched mode.

Each individual drives one simulated robot from each of several start poses, all at once
in one batched backend (``backend``, default ``khepera``, obtained through the registry:
:mod:`cambrain.core.batched`); its fitness is the mean over those episodes. Every limit
(the reading's range, the wheel-speed limit) is the backend spec's. Start poses depend
only on the generation's seed (every individual of a generation meets the same starts);
sensor noise depends on (seed, chunk), so a fitness value never depends on which executor
computed it.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import numbers
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import attrs
import numpy as np

from cambrain.core import Arena, BackendSpec, Box, CambrainError, Circle, Lamp, load_scenario
from cambrain.core.batched import BatchedBackend, BatchStep, make_batched
from cambrain.core.validation import schema_validator

from .chromosome import Chromosome, mutate, random_segments
from .controller import Controller
from .growth import grow
from .io_mapping import IOMapping
from .limits import signal_problem, space_problem
from .mirror import Mirror
from .module_file import ModuleFile, save_module
from .task_params import AvoidObstacleParams, CoDiTaskParams, FollowLightParams

#: The room the tasks train in unless a scenario file is given: walls, blocks and pillars
#: at all angles of approach, one lamp (reach 600 mm) in the upper-right corner.
TRAINING_ARENA = Arena(
    width=1000.0, height=1000.0,
    obstacles=(Box(300, 400, 50, 200), Box(550, 120, 160, 40), Circle(700, 300, 40),
               Circle(250, 800, 50), Box(600, 600, 80, 80), Circle(150, 450, 35),
               Box(420, 780, 120, 40), Circle(480, 250, 30), Box(820, 420, 40, 120),
               Circle(880, 150, 45)),
    lamps=(Lamp(850.0, 850.0, 600.0),),
    regions={"recharge_area": Circle(850.0, 850.0, 150.0)},
)


def _space(value: Any) -> tuple[int, ...]:
    """2 or 3 integer sizes >= 4, within a module file's cell limit (:mod:`.limits`)."""
    try:
        space = tuple(_whole(v) for v in value)
    except TypeError:
        space = ()
    if (len(space) not in (2, 3) or not all(isinstance(v, int) for v in space)
            or min(space) < 4):
        raise ValueError(f"space must be 2 or 3 integer sizes >= 4, got {value!r}")
    if (problem := space_problem(space)) is not None:
        raise ValueError(f"space {problem}")
    return space


def _whole(value: Any) -> Any:
    """An integer as ``int`` (numpy's too); anything else unchanged, for the validator to
    refuse (``int(5.5)`` or ``int("5")`` would accept what is not an integer)."""
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        return int(value)
    return value


def _flag(value: Any) -> bool:
    """``true``/``false`` (or 1/0): ``bool("maybe")`` would silently be True."""
    if isinstance(value, bool):
        return value
    if isinstance(value, int) and value in (0, 1):
        return bool(value)
    if isinstance(value, str) and value.lower() in ("true", "false"):
        return value.lower() == "true"
    raise ValueError(f"must be true or false, got {value!r}")


# Each bound is written once, in the tasks' schemas (task_params.py), whose words the
# errors use; the attrs classes only convert (``cambrain evolve --param`` validates first).
_CODI = schema_validator(CoDiTaskParams)
_AVOID = schema_validator(AvoidObstacleParams)
_FOLLOW = schema_validator(FollowLightParams)


def floreano_mondada(wheel_speeds: np.ndarray, proximity: np.ndarray,
                     max_speed: float) -> np.ndarray:
    """Per robot ``V (1 - sqrt(dv)) (1 - i)``: forward speed, straightness and clearance,
    each normalised to [0, 1] (see :class:`AvoidObstacle`); ``proximity`` [N] is i, the
    nearest obstacle's stimulus in [0, 1] (:func:`proximity`)."""
    w = wheel_speeds / max_speed
    v = np.clip(w.mean(axis=1), 0.0, 1.0)
    dv = np.clip(np.abs(w[:, 0] - w[:, 1]) / 2.0, 0.0, 1.0)
    return v * (1.0 - np.sqrt(dv)) * (1.0 - proximity)


def proximity(step: BatchStep, spec: BackendSpec, reading: str = "ir") -> np.ndarray:
    """Each robot's highest ``reading`` value as a stimulus in [0, 1] (its declared range)."""
    return spec.reading(reading).stimulus(step.readings[reading].max(axis=1))


def wheel_speeds(step: BatchStep) -> np.ndarray:
    """The wheel speeds [N, 2] actually driven (facts ``speed_left``, ``speed_right``)."""
    return np.column_stack([step.facts["speed_left"], step.facts["speed_right"]])


#: how many uniforms :class:`RowBlocks` draws ahead at most (4 MiB of them)
AHEAD_NUMBERS = 1 << 19


class RowBlocks:
    """Generators for consecutive blocks of rows, drawn as one: ``random((steps, N, ...))``
    is each generator's ``random((steps, rows, ...))`` side by side on axis 1, so the rows
    of a block get exactly the numbers their generator gives them in a batch of their own
    (Bernoulli coding draws ``(steps, robots, inputs)`` per control step).

    The numbers of ``ahead`` calls of one shape are drawn at once (a generator fills an
    array in order, so ``random((2 * steps, ...))`` is two ``random((steps, ...))`` one
    after the other): a draw per generator and a concatenation per call cost more than
    the spikes' kernel at a generation's size. At most :data:`AHEAD_NUMBERS` are held (a
    large generation draws a call at a time, as before). Asking for another shape with
    numbers still ahead would hand them out of order, and is refused. The generators
    must be the blocks' alone: drawing ahead moves them past what has been handed out
    (up to ``ahead - 1`` calls' numbers are never used when an episode ends)."""

    def __init__(self, rngs: Sequence[np.random.Generator], rows: Sequence[int],
                 ahead: int = 32, windows: Sequence[tuple[int, int, int]] | None = None,
                 ) -> None:
        """``windows[b]`` = (rows the generator draws, first kept, last kept + 1): a block
        that is a slice of a chunk draws the whole chunk's rows and keeps its own (a
        generator fills an array in C order, so a row's numbers depend on the rows drawn
        beside it); None: every block keeps all it draws."""
        self.rngs, self.rows, self.ahead = list(rngs), list(rows), max(int(ahead), 1)
        self.windows = [(m, 0, m) for m in self.rows] if windows is None else list(windows)
        if [b - a for _, a, b in self.windows] != self.rows:
            raise ValueError(f"windows {self.windows} do not keep the blocks' rows {self.rows}")
        self._drawn: np.ndarray | None = None  # [calls, steps, N, ...], this many ahead
        self._next = 0

    def random(self, shape: tuple[int, ...]) -> np.ndarray:
        steps, n, *rest = shape
        if n != sum(self.rows):
            raise ValueError(f"{n} rows drawn, but the blocks have {sum(self.rows)}")
        drawn = self._drawn
        if drawn is not None and self._next < len(drawn):
            if drawn.shape[1:] != tuple(shape):
                raise ValueError(f"drawn ahead for shape {drawn.shape[1:]}, asked for "
                                 f"{tuple(shape)}")
        else:
            k = max(1, min(self.ahead, AHEAD_NUMBERS // max(1, math.prod(shape))))
            drawn = self._drawn = np.concatenate(
                [rng.random((k * steps, m, *rest)).reshape(k, steps, m, *rest)[:, :, a:b]
                 for rng, (m, a, b) in zip(self.rngs, self.windows, strict=True)], axis=2)
            self._next = 0
        self._next += 1
        return drawn[self._next - 1]


def _span(part: tuple) -> tuple[np.ndarray, int, int, int]:
    """A part of ``evaluate_many`` as (genomes, stream, first, size)."""
    if len(part) == 2:
        genomes, stream = part
        return genomes, stream, 0, len(genomes)
    genomes, stream, first, size = part
    if first < 0 or first + len(genomes) > size:
        raise ValueError(f"individuals {first}..{first + len(genomes) - 1} are not in a "
                         f"chunk of {size}")
    return genomes, stream, first, size


@attrs.frozen(eq=False)
class Room:
    """Where one evaluation happens: the arena, its batched backend and the backend's spec."""

    arena: Arena
    backend: BatchedBackend
    spec: BackendSpec

    @property
    def max_speed(self) -> float:
        return self.spec.max_speed


@attrs.frozen
class CoDiTask:
    """Shared machinery: genome <-> chromosome, batched episodes, module files."""

    space: tuple[int, ...] = attrs.field(default=(12, 12), converter=_space)
    steps: int = attrs.field(default=300, converter=_whole, validator=_CODI)
    starts: int = attrs.field(default=3, converter=_whole, validator=_CODI)
    steps_per_action: int = attrs.field(default=12, converter=_whole,
                                        validator=_CODI)
    neuron_density: float = attrs.field(default=0.04, converter=float, validator=_CODI)
    inhibitory_fraction: float = attrs.field(default=0.3, converter=float,
                                             validator=_CODI)
    threshold: int = attrs.field(default=2, converter=_whole, validator=_CODI)
    noise_ir: float = attrs.field(default=0.10, converter=float, validator=_CODI)
    noise_light: float = attrs.field(default=0.05, converter=float, validator=_CODI)
    #: motion noise (docs/khepera.md); 0 by default, as the modules shipped before it
    noise_translation: float = attrs.field(default=0.0, converter=float, validator=_CODI)
    noise_rotation: float = attrs.field(default=0.0, converter=float, validator=_CODI)
    #: mm/s; None: the backend's limit (its spec's ``action.max_speed``)
    max_speed: float | None = attrs.field(default=None, converter=attrs.converters.optional(
        float), validator=_CODI)
    input_rate: float = attrs.field(default=1.0, converter=float, validator=_CODI)
    busy_speed: float = attrs.field(default=-1.0, converter=float, validator=_CODI)
    collision_penalty: float = attrs.field(default=3.0, converter=float,
                                           validator=_CODI)
    scenario: str | None = None
    #: run the module as ``mirror = true`` does in a scenario (version 3, off by default)
    mirror: bool = attrs.field(default=False, converter=_flag)
    #: rate coding of the inputs (:func:`.io_mapping.spike_trains`), stored in the module file
    coding: str = attrs.field(default="deterministic", validator=_CODI)
    #: the batched backend kind the task trains on (``cambrain plugins`` lists them)
    backend: str = "khepera"
    #: the backend's ``physics`` parameter; None: its default. "chipmunk", the Khepera's
    #: default, is kept as None, so that naming it resumes a run that left it out
    physics: str | None = attrs.field(default=None, validator=_CODI,
                                      converter=lambda v: None if v == "chipmunk" else v)

    name = "codi"
    reading = "ir"

    def __attrs_post_init__(self) -> None:  # the module it makes must pass check
        if (problem := signal_problem(self.space, self.steps_per_action)) is not None:
            raise ValueError(f"steps_per_action is too large: {problem}")

    # --- what the GA needs ---------------------------------------------------------------
    @property
    def genome_length(self) -> int:
        return math.prod(self.space)

    def random_genomes(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return random_segments(rng, (n, self.genome_length), len(self.space),
                               self.neuron_density, self.inhibitory_fraction)

    def mutate(self, genomes: np.ndarray, rate: float, rng: np.random.Generator) -> np.ndarray:
        chrom = Chromosome.from_segments(genomes, self.space)
        return mutate(chrom, rate, rng, self.neuron_density, self.inhibitory_fraction).segments()

    def describe(self) -> dict[str, Any]:
        """The parameters (``max_speed``: the one trained at), plus a fingerprint of the
        arena: a checkpoint made in another room (an edited scenario or training arena)
        must not be resumed as this one."""
        d = attrs.asdict(self)
        for key, default in (("backend", "khepera"), ("mirror", False),
                             ("coding", "deterministic"), ("physics", None)):
            if d[key] == default:  # defaults of later versions left out: older checkpoints resume
                del d[key]
        if d["max_speed"] is None:  # the limit it trains at: the backend's
            with contextlib.suppress(ValueError, CambrainError):  # check() says what is wrong
                d["max_speed"] = self.room().max_speed
        d["space"] = list(self.space)
        d["arena_sha"] = hashlib.sha256(repr(self.arena()).encode()).hexdigest()[:16]
        return d

    def check(self, population: int) -> None:
        """Build what an evaluation builds, once, so that a parameter the backend or the
        arena refuses is an error now (``ValueError`` naming it), not in a worker."""
        self.io()
        room = self.room()
        self.start_poses(room, np.random.default_rng(0))

    def room(self) -> Room:
        """The arena and a batched backend of kind ``backend`` in it, with this task's
        noise and speed limit (the backend's own limit if ``max_speed`` is None)."""
        arena = self.arena()
        noise = {"ir": self.noise_ir, "light": self.noise_light, "wheels": 0.0,
                 "translation": self.noise_translation, "rotation": self.noise_rotation}
        options = {} if self.max_speed is None else {"max_speed": self.max_speed}
        if self.physics is not None:
            options["physics"] = self.physics
        try:
            backend = make_batched(self.backend, arena=arena, noise=noise, **options)
        except CambrainError as exc:  # an unknown kind: name the parameter
            raise ValueError(f"backend '{self.backend}': {exc}") from None
        return Room(arena, backend, backend.spec())

    def evaluate(self, genomes: np.ndarray, seed: int, stream: int) -> np.ndarray:
        return self.evaluate_many([(genomes, stream)], seed)[0]

    #: ``evaluate_many`` takes slices of chunks too (``BatchedTask``)
    splits_chunks = True

    def evaluate_many(self, parts: Sequence[tuple[np.ndarray, int]
                                            | tuple[np.ndarray, int, int, int]],
                      seed: int) -> list[np.ndarray]:
        """``[evaluate(genomes, seed, stream) for genomes, stream in parts]``, bit for bit,
        as one batch: every robot of every part in one batched backend and every module in
        one signalling engine, so the per-step work of a whole generation is a few calls.
        A part ``(genomes, stream, first, size)`` is individuals ``first ..`` of a chunk
        of ``size``: their fitness in the whole chunk (so a generation splits evenly
        between workers).

        Robots never interact (they share a space but not collisions; sensing and the CA
        are per robot), so a robot's episode is the same in any batch; each part keeps its
        own noise seeds and its own Bernoulli spike stream (:class:`RowBlocks`)."""
        room = self.room()
        starts = self.start_poses(room, np.random.default_rng([seed, 1]))
        k = len(starts)
        io = self.io()
        spans = [_span(part) for part in parts]  # (genomes, stream, first, size)
        sizes = [len(g) for g, *_ in spans]
        n = sum(sizes)
        genomes = np.concatenate([g for g, *_ in spans])
        grown = grow(Chromosome.from_segments(genomes, self.space), io)
        ctl = Controller(grown.take(np.repeat(np.arange(n), k)), threshold=self.threshold,
                         max_speed=room.max_speed, reading=room.spec.reading(io.reading))
        seeds = [s for g, stream, first, _ in spans  # a chunk's robots, chromosome-major
                 for s in np.random.SeedSequence([seed, 2, stream]).spawn(
                     (first + len(g)) * k)[first * k:]]
        if self.coding == "bernoulli":  # the input spikes' own stream, one per chunk
            rngs = [np.random.default_rng([seed, 3, stream]) for _, stream, *_ in spans]
            ctl.reset(RowBlocks(rngs, [m * k for m in sizes],
                                windows=[(size * k, first * k, (first + len(g)) * k)
                                         for g, _, first, size in spans]))
        tiled = np.tile(starts, (n, 1))
        step = room.backend.reset(tiled, seeds)
        score = np.zeros(n * k)
        mirror = Mirror(ctl.reading.poses) if self.mirror else None
        for _ in range(self.steps):
            values = io.pick(step.readings)  # mirrored as a scenario's module is run
            speeds = ctl.act_population(values, mirror)
            speeds = self.drive(speeds, step)
            step = room.backend.step(speeds)
            score += self.step_fitness(step, room, tiled)
        room.backend.close()
        fitness = (score / self.steps).reshape(n, k).mean(axis=1)
        return np.split(fitness, np.cumsum(sizes)[:-1])

    # --- task specifics ------------------------------------------------------------------
    def drive(self, speeds: np.ndarray, step: BatchStep) -> np.ndarray:
        """The wheel speeds [N, 2] applied, given the modules' ``speeds`` (theirs here)."""
        return speeds

    def step_fitness(self, step: BatchStep, room: Room, starts: np.ndarray) -> np.ndarray:
        """Each robot's score for one step; ``starts`` [N, 3] are the episodes' starts."""
        raise NotImplementedError

    def start_poses(self, room: Room, rng: np.random.Generator) -> np.ndarray:
        return room.backend.free_poses(self.starts, rng, clearance=20.0)

    def arena(self) -> Arena:
        if self.scenario is None:
            return TRAINING_ARENA
        return load_scenario(self.scenario).arena

    def io(self) -> IOMapping:
        # "brake" coding: a silent network cruises forward, spikes slow or reverse a wheel
        return IOMapping.default(self.space, reading=self.reading,
                                 steps_per_action=self.steps_per_action,
                                 input_rate=self.input_rate, coding=self.coding, silent=1.0,
                                 busy=self.busy_speed)

    def module_file(self, genome: np.ndarray, made: dict[str, Any]) -> ModuleFile:
        chrom = Chromosome.from_segments(np.asarray(genome)[None, :], self.space)
        return ModuleFile(chromosome=chrom, io=self.io(), threshold=self.threshold, made=made)

    def save_module(self, genome: np.ndarray, path: str | Path, made: dict[str, Any]) -> Path:
        return save_module(path, self.module_file(genome, made))


@attrs.frozen
class AvoidObstacle(CoDiTask):
    """Floreano & Mondada (1994): mean over steps of V (1 - sqrt(dv)) (1 - i), minus
    ``collision_penalty`` for every step in contact.

    V is the forward speed (mean of the two wheels, negative counted as 0) over the
    maximum, dv the absolute wheel-speed difference over twice the maximum, i the highest
    IR reading as a stimulus (its share of the declared range); all in [0, 1]. Moving
    fast, straight, and far from obstacles scores; spinning in place or hugging walls does
    not. The penalty is ours: with the Khepera's short IR range (about 45 mm) the plain
    formula pays a fast robot more for its speed than it costs it to graze a wall now and
    then. A small penalty (3) still lets evolution settle on a module that turns away
    only from obstacles ahead and right and grazes those on its left; at 100 one graze
    costs more than any speed can earn back over an episode, and evolution wires the left
    sensors in as well.

    ``crossed = true`` swaps the two output cells, so that each side's IR inputs lie next
    to the wheel they must brake to turn away (left obstacle: brake the right wheel).

    Leaving narrow places (version 2, off by default so the old commands reproduce):
    ``escape`` > 0 adds per step ``escape x min(d / escape_distance, 1)``, d the distance
    (mm) from the episode's start, so a reflex that turns on the spot or shuttles to and
    fro in a corridor or a corner earns nothing of it; ``start_clearance_max`` > 0 keeps
    only starts whose centre is within that many mm of a wall or obstacle (in a passage
    or a corner, in an arena made of them). ``handoff`` > 0 drives the robot as the
    paper's network does: the module's wheel speeds are used only while the highest IR
    reading is above ``handoff`` (``obstacles_close``, 700 in the arenas); otherwise both
    wheels go at ``handoff_speed`` (going straight, 60 mm/s). The network runs every step
    either way (under the network it is not stepped while another behaviour drives).
    ``turn_away`` > 0 adds per step ``turn_away x (l - r) x t``, l and r the highest IR
    reading on the left (sensors 0-2) and the right (3-5) over the IR range, t the turn rate
    (left wheel minus right over twice the maximum, > 0 turning right): turning away from
    the nearer side earns, turning into it costs. A reflex that always turns one way turns
    into a wall on that side and, in a passage under the network, U-turns at every
    contact instead of leaving along it (the trap of arenas/simple.toml's lower gap).
    """

    crossed: bool = attrs.field(default=True, converter=_flag)
    collision_penalty: float = attrs.field(default=100.0, converter=float,
                                           validator=_AVOID)
    escape: float = attrs.field(default=0.0, converter=float, validator=_AVOID)
    escape_distance: float = attrs.field(default=200.0, converter=float,
                                         validator=_AVOID)
    start_clearance_max: float = attrs.field(default=0.0, converter=float,
                                             validator=_AVOID)
    handoff: float = attrs.field(default=0.0, converter=float, validator=_AVOID)
    turn_away: float = attrs.field(default=0.0, converter=float, validator=_AVOID)
    handoff_speed: float = attrs.field(default=60.0, converter=float,
                                         validator=_AVOID)

    name = "avoid_obstacle"
    Params = AvoidObstacleParams  # the parameters' schema (cambrain.core.params)

    def io(self) -> IOMapping:
        io = super().io()
        return attrs.evolve(io, outputs=io.outputs[::-1]) if self.crossed else io

    def drive(self, speeds: np.ndarray, step: BatchStep) -> np.ndarray:
        if self.handoff <= 0.0:
            return speeds
        clear = step.readings["ir"].max(axis=1) <= self.handoff
        return np.where(clear[:, None], self.handoff_speed, speeds)

    def step_fitness(self, step: BatchStep, room: Room, starts: np.ndarray) -> np.ndarray:
        wheels, collided = wheel_speeds(step), step.facts["collided"] > 0.0
        score = (floreano_mondada(wheels, proximity(step, room.spec), room.max_speed)
                 - self.collision_penalty * collided)
        if self.turn_away > 0.0:
            ir, declared = step.readings["ir"], room.spec.reading("ir")
            side = ((ir[:, 0:3].max(axis=1) - ir[:, 3:6].max(axis=1))
                    / (declared.high - declared.low))
            turn = (wheels[:, 0] - wheels[:, 1]) / (2.0 * room.max_speed)
            score = score + self.turn_away * side * np.clip(turn, -1.0, 1.0)
        if self.escape > 0.0:
            d = np.hypot(*(step.pose[:, :2] - starts[:, :2]).T)
            score = score + self.escape * np.minimum(d / self.escape_distance, 1.0)
        return score

    def start_poses(self, room: Room, rng: np.random.Generator) -> np.ndarray:
        if self.start_clearance_max <= 0.0:
            return super().start_poses(room, rng)
        poses = room.backend.free_poses(64 * self.starts, rng, clearance=20.0)
        clear = room.backend.clearance(poses[:, :2])
        ok = poses[clear < self.start_clearance_max]
        if len(ok) < self.starts:
            raise ValueError(f"fewer than {self.starts} free starts within "
                             f"{self.start_clearance_max:g} mm of a wall or obstacle")
        return ok[: self.starts]


@attrs.frozen
class FollowLight(CoDiTask):
    """Closeness to the lamp without collisions: per step 1 - d / range (0 beyond it), or
    ``-collision_penalty`` while colliding; ``range`` is ``fitness_range`` mm, or the lamp's
    reach when that is 0 (the default). Starts face any way, ``start_near`` to
    ``start_far`` mm from the lamp, by default 0.4 to 0.9 of its reach (so the light is
    seen). Version 2 sets them to where the paper's Table 3 runs the module (light low
    and near the recharge area, beyond the lamp's reach too) and ``fitness_range`` past
    them, so that a module is paid for finding the light from where it cannot see it.
    ``goal_bonus`` > 0 adds that much per step spent within ``goal_radius`` mm of the lamp
    (the recharge area, 150 mm in the arenas), where the network hands over to recharging.
    ``handoff`` > 0 hands the wheels over as the network does (:meth:`drive`): the network
    stops the module as soon as any sensor sees the lamp, so what pays is being turned
    toward the lamp at that moment, which a module trained alone is not asked for."""

    start_near: float = attrs.field(default=0.0, converter=float, validator=_FOLLOW)
    start_far: float = attrs.field(default=0.0, converter=float, validator=_FOLLOW)
    fitness_range: float = attrs.field(default=0.0, converter=float,
                                       validator=_FOLLOW)
    goal_bonus: float = attrs.field(default=0.0, converter=float, validator=_FOLLOW)
    goal_radius: float = attrs.field(default=150.0, converter=float, validator=_FOLLOW)
    handoff: float = attrs.field(default=0.0, converter=float, validator=_FOLLOW)
    handoff_distance: float = attrs.field(default=800.0, converter=float,
                                          validator=_FOLLOW)
    handoff_speed: float = attrs.field(default=60.0, converter=float,
                                         validator=_FOLLOW)
    handoff_obstacle: float = attrs.field(default=700.0, converter=float,
                                            validator=_FOLLOW)

    name = "follow_light"
    Params = FollowLightParams
    reading = "light"

    def drive(self, speeds: np.ndarray, step: BatchStep) -> np.ndarray:
        """With ``handoff`` > 0, as the paper's network drives (Table 3): the module's wheels
        only while the light is low (every reading above ``handoff``, 400 in the arenas) and
        the lamp nearer than ``handoff_distance`` (``near_recharge``, 800); else a stand-in
        for the other reflexes: turn right on the spot while an IR reading is above
        ``handoff_obstacle`` (``obstacles_close``, 700), go straight at ``handoff_speed``
        otherwise, and stop within ``goal_radius`` of the lamp, where recharging takes over."""
        if self.handoff <= 0.0:
            return speeds
        distance = step.facts["distance_to_light"]
        runs = ((step.readings["light"].min(axis=1) > self.handoff)
                & (distance < self.handoff_distance))
        close = step.readings["ir"].max(axis=1) > self.handoff_obstacle
        other = np.where(close[:, None], [self.handoff_speed, -self.handoff_speed],
                         self.handoff_speed)
        out = np.where(runs[:, None], speeds, other)
        return np.where((distance < self.goal_radius)[:, None], 0.0, out)

    def step_fitness(self, step: BatchStep, room: Room, starts: np.ndarray) -> np.ndarray:
        reach = self.fitness_range or room.arena.lamps[0].reach
        distance, collided = step.facts["distance_to_light"], step.facts["collided"] > 0.0
        close = np.clip(1.0 - distance / reach, 0.0, 1.0)
        if self.goal_bonus > 0.0:
            close = close + self.goal_bonus * (distance < self.goal_radius)
        return close * (~collided) - self.collision_penalty * collided

    def start_poses(self, room: Room, rng: np.random.Generator) -> np.ndarray:
        arena = room.arena
        if not arena.lamps:
            raise ValueError("follow_light needs an arena with a lamp")
        lamp = arena.lamps[0]
        poses = room.backend.free_poses(64 * self.starts, rng, clearance=20.0)
        d = np.hypot(poses[:, 0] - lamp.x, poses[:, 1] - lamp.y)
        near = self.start_near or 0.4 * lamp.reach
        far = self.start_far or 0.9 * lamp.reach
        ok = poses[(d > near) & (d < far)]
        if len(ok) < self.starts:
            raise ValueError(f"fewer than {self.starts} free start poses {near:g} to "
                             f"{far:g} mm from the lamp")
        return ok[: self.starts]
