"""Chromosomes: one 8-bit segment per CA cell, batched over a population.

Segment layout (one ``uint8`` per cell, cells in C order over the space ``x, y(, z)``):
bits 0-5 growth mask over the faces N, S, E, W, T, B (T and B only in 3-D), bit 6 the
neuron seed, bit 7 the sign (1 = inhibitory). A GA sees a chromosome as a flat
``[population, n_cells]`` byte array: one-point crossover cuts both parents at the same
segment index, mutation redraws whole segments.
"""

from __future__ import annotations

import attrs
import numpy as np

from cambrain.evolution.ga import crossover_segments

from .directions import n_directions

SEED_BIT = 6
SIGN_BIT = 7


def _check_fields(instance: Chromosome, attribute: attrs.Attribute, value: np.ndarray) -> None:
    if value.shape != instance.seed.shape:
        raise ValueError(f"{attribute.name} has shape {value.shape}, "
                         f"seed has {instance.seed.shape}")


@attrs.frozen(eq=False)
class Chromosome:
    """A population of chromosomes, one array ``[population, *space]`` per field."""

    seed: np.ndarray = attrs.field(converter=lambda a: np.asarray(a, dtype=bool))
    mask: np.ndarray = attrs.field(converter=lambda a: np.asarray(a, dtype=np.uint8),
                                   validator=_check_fields)
    inhibitory: np.ndarray = attrs.field(converter=lambda a: np.asarray(a, dtype=bool),
                                         validator=_check_fields)

    def __attrs_post_init__(self) -> None:
        faces = n_directions(self.ndim)  # and a space is 2-D or 3-D
        if (self.mask & ~np.uint8((1 << faces) - 1)).any():
            raise ValueError(f"mask has bits beyond the {faces} faces")

    @property
    def population(self) -> int:
        return self.seed.shape[0]

    @property
    def space(self) -> tuple[int, ...]:
        return tuple(self.seed.shape[1:])

    @property
    def ndim(self) -> int:
        return self.seed.ndim - 1

    def segments(self) -> np.ndarray:
        """The GA view: ``uint8 [population, n_cells]`` (see the module docstring)."""
        seg = self.mask | (self.seed.astype(np.uint8) << SEED_BIT)
        seg |= self.inhibitory.astype(np.uint8) << SIGN_BIT
        return seg.reshape(self.population, -1)

    @classmethod
    def from_segments(cls, segments: np.ndarray, space: tuple[int, ...]) -> Chromosome:
        """Inverse of :meth:`segments`; ``segments`` is ``[population, n_cells]`` (or 1-D)."""
        seg = np.asarray(segments, dtype=np.uint8)
        seg = seg.reshape((-1, *space))
        full = np.uint8((1 << n_directions(len(space))) - 1)
        return cls(seed=(seg >> SEED_BIT) & 1, mask=seg & full, inhibitory=(seg >> SIGN_BIT) & 1)

    def take(self, indices: np.ndarray | list[int]) -> Chromosome:
        """Select / repeat individuals (e.g. the better half, or one per start pose)."""
        idx = np.asarray(indices, dtype=np.intp)
        return Chromosome(self.seed[idx], self.mask[idx], self.inhibitory[idx])

    @staticmethod
    def concat(parts: list[Chromosome]) -> Chromosome:
        return Chromosome(np.concatenate([p.seed for p in parts]),
                          np.concatenate([p.mask for p in parts]),
                          np.concatenate([p.inhibitory for p in parts]))


def random_segments(rng: np.random.Generator, shape: tuple[int, ...], ndim: int,
                    neuron_density: float, inhibitory_fraction: float) -> np.ndarray:
    """Fresh segments: seed with probability ``neuron_density``, uniform mask."""
    if not 0.0 <= neuron_density <= 1.0 or not 0.0 <= inhibitory_fraction <= 1.0:
        raise ValueError("neuron_density and inhibitory_fraction must be in [0, 1]")
    mask = rng.integers(0, 1 << n_directions(ndim), size=shape, dtype=np.uint8)
    seed = rng.random(shape) < neuron_density
    inhib = rng.random(shape) < inhibitory_fraction
    return mask | (seed.astype(np.uint8) << SEED_BIT) | (inhib.astype(np.uint8) << SIGN_BIT)


def random_chromosomes(rng: np.random.Generator, population: int, space: tuple[int, ...],
                       neuron_density: float = 0.05,
                       inhibitory_fraction: float = 0.3) -> Chromosome:
    """A random population; ``neuron_density`` is the probability that a cell is a seed."""
    space = tuple(int(s) for s in space)
    seg = random_segments(rng, (population, int(np.prod(space))), len(space),
                          neuron_density, inhibitory_fraction)
    return Chromosome.from_segments(seg, space)


def crossover(a: Chromosome, b: Chromosome,
              points: int | np.ndarray) -> tuple[Chromosome, Chromosome]:
    """One-point crossover of pairs ``a[i]``, ``b[i]`` at segment index ``points[i]``.

    Child 1 takes segments ``[0, point)`` from ``a`` and the rest from ``b``; child 2 the
    converse. ``points`` is one int for all pairs or an int array ``[population]``.
    """
    if a.space != b.space or a.population != b.population:
        raise ValueError("crossover needs two populations of the same size and space")
    c1, c2 = crossover_segments(a.segments(), b.segments(), points)
    return Chromosome.from_segments(c1, a.space), Chromosome.from_segments(c2, a.space)


def mutate(chrom: Chromosome, rate: float, rng: np.random.Generator,
           neuron_density: float = 0.05, inhibitory_fraction: float = 0.3) -> Chromosome:
    """Per-segment mutation: each segment is redrawn, with probability ``rate``, as a fresh
    random segment (so the expected neuron density stays at ``neuron_density``)."""
    if not 0.0 <= rate <= 1.0:
        raise ValueError(f"mutation rate must be in [0, 1], got {rate}")
    seg = chrom.segments()
    hit = rng.random(seg.shape) < rate
    fresh = random_segments(rng, seg.shape, chrom.ndim, neuron_density, inhibitory_fraction)
    return Chromosome.from_segments(np.where(hit, fresh, seg), chrom.space)
