"""The growth phase: a chromosome population grows into neurons, axon and dendrite trees.

Rules (all cells synchronously, one growth step at a time):

* seeds are neurons from the start; a neuron's gate is ``mask % n_faces`` of its segment.
  A neuron emits axon growth on its gate face and the opposite one, dendrite growth on all
  other faces. A forced input cell emits axon growth on every face.
* a grown axon (dendrite) cell emits axon (dendrite) growth on the faces of its own
  chromosome mask, except the face towards its parent (its gate).
* a blank cell receiving exactly one axon signal becomes an axon; otherwise, if it receives
  no axon signal and exactly one dendrite signal, it becomes a dendrite; any other
  combination (two or more of the winning type) collides and the cell stays blank for now.
  The new cell's gate points to the sender; it inherits its tree's sign and owner neuron.
* grown cells never change; signals to them from anyone but their parent are ignored.

Emission is a fixed function of the (monotonically growing) structure, so a step in which
no cell changes is a fixed point: growth stops there, or at ``cap`` steps.
"""

from __future__ import annotations

import attrs
import numpy as np

from .chromosome import Chromosome
from .directions import Neighbours, n_directions, opposite
from .io_mapping import IOMapping

BLANK, NEURON, AXON, DENDRITE, INPUT = 0, 1, 2, 3, 4
TYPE_NAMES = ("blank", "neuron", "axon", "dendrite", "input")
NO_GATE = 255

POPCOUNT = np.array([bin(i).count("1") for i in range(256)], dtype=np.uint8)
LOWEST_BIT = np.array([(i & -i).bit_length() - 1 if i else NO_GATE for i in range(256)],
                      dtype=np.uint8)


@attrs.frozen(eq=False)
class Grown:
    """A grown population, arrays ``[population, *space]``.

    ``cell_type``: BLANK / NEURON / AXON / DENDRITE / INPUT; ``gate``: a neuron's chosen
    face, a grown cell's face towards its parent, NO_GATE for blank cells; ``inhibitory``:
    the sign of the neuron (or input) each non-blank cell belongs to; ``owner``: flat cell
    index of that neuron, -1 for blank; ``steps``: growth steps until each individual
    stopped changing; ``converged``: False where the cap cut growth short.
    """

    cell_type: np.ndarray
    gate: np.ndarray
    inhibitory: np.ndarray
    owner: np.ndarray
    steps: np.ndarray
    converged: np.ndarray
    io: IOMapping | None = None
    torus: bool = False

    @property
    def population(self) -> int:
        return self.cell_type.shape[0]

    @property
    def space(self) -> tuple[int, ...]:
        return tuple(self.cell_type.shape[1:])

    @property
    def ndim(self) -> int:
        return self.cell_type.ndim - 1

    def take(self, indices: np.ndarray | list[int]) -> Grown:
        """Select / repeat individuals (e.g. one copy per start pose)."""
        i = np.asarray(indices, dtype=np.intp)
        return attrs.evolve(self, cell_type=self.cell_type[i], gate=self.gate[i],
                            inhibitory=self.inhibitory[i], owner=self.owner[i],
                            steps=self.steps[i], converged=self.converged[i])

    def counts(self) -> dict[str, np.ndarray]:
        """Cells of each type per individual."""
        axes = tuple(range(1, self.cell_type.ndim))
        return {name: (self.cell_type == t).sum(axis=axes) for t, name in enumerate(TYPE_NAMES)}

    @classmethod
    def from_arrays(cls, cell_type: np.ndarray, gate: np.ndarray,
                    inhibitory: np.ndarray | None = None, io: IOMapping | None = None,
                    torus: bool = False) -> Grown:
        """A hand-drawn structure (tests, experiments): ``[P, *space]`` arrays, or one 2-D space
        without the population axis. Every non-blank cell gets owner 0."""
        ct = np.asarray(cell_type, dtype=np.uint8)
        ct = ct[None] if ct.ndim == 2 else ct
        gt = np.asarray(gate, dtype=np.uint8).reshape(ct.shape)
        inh = (np.zeros(ct.shape, bool) if inhibitory is None
               else np.asarray(inhibitory, dtype=bool).reshape(ct.shape))
        owner = np.where(ct == BLANK, -1, 0).astype(np.int32)
        P = ct.shape[0]
        if io is not None and not (ct[(slice(None), *io.index(io.inputs))] == INPUT).all():
            raise ValueError("the I/O mapping's input cells must be INPUT cells "
                             "(grow() makes them so; the sensors drive nothing else)")
        return cls(ct, gt, inh, owner, np.zeros(P, np.int64), np.ones(P, bool), io, torus)


def _axis_bits(gate: np.ndarray) -> np.ndarray:
    g = gate.astype(np.uint8)
    return (np.uint8(1) << g) | (np.uint8(1) << (g ^ np.uint8(1)))


def grow(chrom: Chromosome, io: IOMapping | None = None, *, cap: int | None = None,
         torus: bool = False) -> Grown:
    """Grow every chromosome of the population at once (a Python loop over growth steps only).

    ``io`` forces its input cells to INPUT and its output cells to NEURON. ``cap`` bounds
    the number of growth steps (default: the number of cells, which always suffices because
    every non-final step grows at least one cell). The ``codi`` behaviour passes
    :func:`.limits.growth_cap` and refuses a module still growing there (``converged``).
    """
    shape = chrom.seed.shape
    ndim = chrom.ndim
    D = n_directions(ndim)
    full = np.uint8((1 << D) - 1)
    nb = Neighbours(ndim, torus)
    n_cells = int(np.prod(shape[1:]))
    cap = n_cells if cap is None else int(cap)

    ctype = np.where(chrom.seed, NEURON, BLANK).astype(np.uint8)
    if io is not None:
        io.check_space(chrom.space)
        ctype[(slice(None), *io.index(io.outputs))] = NEURON
        ctype[(slice(None), *io.index(io.inputs))] = INPUT
    neuron = ctype == NEURON
    inputs = ctype == INPUT
    gate = np.full(shape, NO_GATE, np.uint8)
    gate[neuron] = chrom.mask[neuron] % D
    gate[inputs] = 0
    inhib = chrom.inhibitory & (ctype != BLANK)
    flat = np.arange(n_cells, dtype=np.int32).reshape(shape[1:])
    owner = np.where(ctype != BLANK, flat, -1).astype(np.int32)

    axis = _axis_bits(np.where(neuron, gate, 0))
    emit_ax = np.where(neuron, axis, 0).astype(np.uint8)
    emit_ax[inputs] = full
    emit_de = np.where(neuron, full & ~axis, 0).astype(np.uint8)

    steps = np.zeros(shape[0], np.int64)
    converged = np.zeros(shape[0], bool)
    buf = np.empty_like(emit_ax)
    for _ in range(cap):
        recv_ax, recv_de, new_ax, new_de = _receive(ctype, emit_ax, emit_de, nb, buf)
        changed = (new_ax | new_de).reshape(shape[0], -1).any(axis=1)
        if not changed.any():
            converged[:] = True
            break
        steps += changed
        ctype[new_ax] = AXON
        ctype[new_de] = DENDRITE
        gate[new_ax] = LOWEST_BIT[recv_ax[new_ax]]
        gate[new_de] = LOWEST_BIT[recv_de[new_de]]
        new = new_ax | new_de
        inhib_src, owner_src = inhib.copy(), owner.copy()
        for d in range(D):
            sel = new & (gate == d)
            inhib[sel] = nb.pull(inhib_src, d)[sel]
            owner[sel] = nb.pull(owner_src, d, fill=-1)[sel]
        own_mask = chrom.mask & ~(np.uint8(1) << np.where(new, gate, 0).astype(np.uint8))
        emit_ax[new_ax] = own_mask[new_ax]
        emit_de[new_de] = own_mask[new_de]
    else:
        converged[:] = _is_fixed_point(ctype, emit_ax, emit_de, nb)
    return Grown(ctype, gate, inhib, owner, steps, converged, io, torus)


def _receive(ctype: np.ndarray, emit_ax: np.ndarray, emit_de: np.ndarray, nb: Neighbours,
             buf: np.ndarray) -> tuple[np.ndarray, ...]:
    """Bitfields of the faces each cell receives axon / dendrite growth on, and the blank
    cells that become axons / dendrites this step."""
    recv_ax = np.zeros_like(emit_ax)
    recv_de = np.zeros_like(emit_de)
    for d in range(2 * nb.ndim):
        o = opposite(d)  # the neighbour at +d sends towards me on its face o
        recv_ax |= ((nb.pull(emit_ax, d, buf) >> o) & 1) << d
        recv_de |= ((nb.pull(emit_de, d, buf) >> o) & 1) << d
    blank = ctype == BLANK
    n_ax = POPCOUNT[recv_ax]
    new_ax = blank & (n_ax == 1)
    new_de = blank & (n_ax == 0) & (POPCOUNT[recv_de] == 1)
    return recv_ax, recv_de, new_ax, new_de


def _is_fixed_point(ctype: np.ndarray, emit_ax: np.ndarray, emit_de: np.ndarray,
                    nb: Neighbours) -> np.ndarray:
    """Per individual: would one more growth step change nothing?"""
    _, _, new_ax, new_de = _receive(ctype, emit_ax, emit_de, nb, np.empty_like(emit_ax))
    return ~(new_ax | new_de).reshape(ctype.shape[0], -1).any(axis=1)
