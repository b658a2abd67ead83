"""Compiled signalling: the rule of :mod:`.gather`, one loop over the wired cells.

The static wiring is compiled into compressed lists: the *relay* cells (axons and dendrites
that listen to at least one neighbour) with the flat indices of the cells they OR, and the
neurons with the flat indices of their child dendrites. Blank cells, which carry nothing,
are not visited at all. One call runs every signalling step of a control step, so the
per-call cost of the dispatcher is paid once per ``n`` steps. Same 2-bit codes and int8
accumulators as :class:`~.gather.GatherNetwork`, whose state layout this shares.
"""

from __future__ import annotations

import numpy as np

from cambrain.core.jit import kernel


@kernel
def signal_steps(code: np.ndarray, acc: np.ndarray,
                 relay: np.ndarray, relay_ptr: np.ndarray, relay_src: np.ndarray,
                 neuron: np.ndarray, neuron_acc: np.ndarray, neuron_code: np.ndarray,
                 neuron_ptr: np.ndarray, neuron_src: np.ndarray,
                 inputs: np.ndarray, in_code: np.ndarray, spikes: np.ndarray,
                 out_cells: np.ndarray,
                 out: np.ndarray, threshold: int, floor: int, scratch: np.ndarray) -> None:
    """``n = out.shape[0]`` synchronous steps on the flat codes ``code`` (every module's
    cells plus its silent slot) and accumulators ``acc`` (flat, one per cell).

    After each step k the flat cells ``inputs`` take ``in_code`` where ``spikes[k]`` is
    set, else 0 (pass an empty ``inputs`` for no inputs: the cells then keep their own);
    ``out[k, j]`` is set when flat cell ``out_cells[j]`` carries a code after step k."""
    n_relay, n_neuron = relay.shape[0], neuron.shape[0]
    for k in range(out.shape[0]):
        for i in range(n_relay):
            v = np.uint8(0)
            for e in range(relay_ptr[i], relay_ptr[i + 1]):
                v |= code[relay_src[e]]
            scratch[i] = v
        for i in range(n_neuron):
            s = 0
            for e in range(neuron_ptr[i], neuron_ptr[i + 1]):
                c = code[neuron_src[e]]
                s += (c & 1) - ((c >> 1) & 1)  # excitatory +1, inhibitory -1, both 0
            a = acc[neuron_acc[i]] + s
            if a < floor:
                a = floor
            if a >= threshold:
                acc[neuron_acc[i]] = 0
                scratch[n_relay + i] = neuron_code[i]
            else:
                acc[neuron_acc[i]] = a
                scratch[n_relay + i] = 0
        for i in range(n_relay):
            code[relay[i]] = scratch[i]
        for i in range(n_neuron):
            code[neuron[i]] = scratch[n_relay + i]
        for j in range(inputs.shape[0]):
            code[inputs[j]] = in_code[j] if spikes[k, j] else 0
        for j in range(out_cells.shape[0]):
            out[k, j] = code[out_cells[j]] != 0


def compressed(src: np.ndarray, silent: np.ndarray) -> tuple[np.ndarray, ...]:
    """Rows of ``src [cells, D]`` that listen to something: (rows, row pointers, sources),
    silent entries dropped, in row order (so the OR and the sum see what the gather sees)."""
    live = src != silent[:, None]
    rows = np.flatnonzero(live.any(axis=1))
    ptr = np.zeros(len(rows) + 1, np.intp)
    np.cumsum(live[rows].sum(axis=1), out=ptr[1:])
    return rows, ptr, src[rows][live[rows]].astype(np.intp)
