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

#: Offsets into the packed wiring (a numba call costs about 0.15 us per argument, a third
#: of a 16-step call for one 12 x 12 module when every list travels on its own). Relay
#: cells that listen to one neighbour (about four in five of a grown module's) are listed
#: apart, as pairs, so that their step is one copy without an inner loop.
(ONE, ONE_SRC, RELAY, RELAY_PTR, RELAY_SRC, NEURON, NEURON_ACC, NEURON_PTR, NEURON_SRC,
 INPUTS, OUTPUTS) = range(11)


@kernel
def signal_steps(code: np.ndarray, acc: np.ndarray, wiring: np.ndarray, wo: np.ndarray,
                 codes: np.ndarray, spikes: np.ndarray, out: np.ndarray, threshold: int,
                 floor: int) -> None:
    """``n = out.shape[0]`` synchronous steps on the flat codes ``code`` (every module's
    cells plus its silent slot) and accumulators ``acc`` (flat, one per cell).

    ``wiring`` holds, sliced by the offsets ``wo``: the relay cells that listen to one
    cell, with that cell; the other relay cells with row pointers into the cells they OR;
    the neurons (code and accumulator index) with row pointers into their child
    dendrites; the input and the output cells. ``codes`` holds each neuron's code, then
    each input's code, then scratch for one step's new codes. After step k an input cell
    takes its code where ``spikes[k]`` is set, else 0; ``out[k, j]`` is set when output j
    carries a code after step k."""
    one, one_src = wiring[wo[ONE]:wo[ONE + 1]], wiring[wo[ONE_SRC]:wo[ONE_SRC + 1]]
    relay, relay_ptr = wiring[wo[RELAY]:wo[RELAY + 1]], wiring[wo[RELAY_PTR]:wo[RELAY_PTR + 1]]
    relay_src = wiring[wo[RELAY_SRC]:wo[RELAY_SRC + 1]]
    neuron = wiring[wo[NEURON]:wo[NEURON + 1]]
    neuron_acc = wiring[wo[NEURON_ACC]:wo[NEURON_ACC + 1]]
    neuron_ptr = wiring[wo[NEURON_PTR]:wo[NEURON_PTR + 1]]
    neuron_src = wiring[wo[NEURON_SRC]:wo[NEURON_SRC + 1]]
    inputs, out_cells = wiring[wo[INPUTS]:wo[INPUTS + 1]], wiring[wo[OUTPUTS]:wo[OUTPUTS + 1]]
    n_one, n_relay, n_neuron, n_in = one.shape[0], relay.shape[0], neuron.shape[0], \
        inputs.shape[0]
    neuron_code, in_code = codes[:n_neuron], codes[n_neuron:n_neuron + n_in]
    scratch = codes[n_neuron + n_in + n_one:]  # the relays' and neurons' new codes
    scratch_one = codes[n_neuron + n_in:n_neuron + n_in + n_one]
    for k in range(out.shape[0]):
        for i in range(n_one):
            scratch_one[i] = code[one_src[i]]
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
        for i in range(n_one):
            code[one[i]] = scratch_one[i]
        for i in range(n_relay):
            code[relay[i]] = scratch[i]
        for i in range(n_neuron):
            code[neuron[i]] = scratch[n_relay + i]
        for j in range(n_in):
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


@kernel
def packed_steps(exc: np.ndarray, inh: np.ndarray, exc2: np.ndarray, inh2: np.ndarray,
                 acc: np.ndarray, neighbour: np.ndarray, cell_link: np.ndarray,
                 neuron_link: np.ndarray, neuron_sign: np.ndarray, inputs: np.ndarray,
                 in_sign: np.ndarray, spikes: np.ndarray, outputs: np.ndarray,
                 out: np.ndarray, threshold: int) -> int:
    """The bit-packed rule (:class:`~.signalling.Network`) for ``n = out.shape[0]`` steps,
    all passes of a step fused in one loop over words and cells, accumulator planes kept
    in registers. ``exc``, ``inh`` [W, N] are the channels (``exc2``, ``inh2`` the other buffer:
    returns 1 when the state ended there), ``acc`` [5, W, N] the planes, ``neighbour``
    [N, D] the flat neighbour per face (-1 off the edge), ``cell_link``, ``neuron_link``
    [D, W, N], ``neuron_sign`` [2, W, N] (excitatory, inhibitory neurons), ``in_sign``
    [2, W, n_in], ``spikes`` [W, n, n_in] (no inputs: n_in = 0), ``out`` [n, W, n_out]."""
    W, N = exc.shape
    D = neighbour.shape[1]
    src_e, src_i, dst_e, dst_i = exc, inh, exc2, inh2
    flip = 0
    for k in range(out.shape[0]):
        for w in range(W):
            for c in range(N):
                ne = np.uint64(0)
                ni = np.uint64(0)
                a0, a1, a2, a3, a4 = acc[0, w, c], acc[1, w, c], acc[2, w, c], \
                    acc[3, w, c], acc[4, w, c]
                for d in range(D):  # cells OR their links; neurons add excitatory bits
                    j = neighbour[c, d]
                    if j < 0:
                        continue
                    e, i = src_e[w, j], src_i[w, j]
                    link = cell_link[d, w, c]
                    ne |= link & e
                    ni |= link & i
                    m = neuron_link[d, w, c] & e
                    if m:  # acc += m, ripple carry over the planes
                        t = a0 & m
                        a0 ^= m
                        m = t
                        t = a1 & m
                        a1 ^= m
                        m = t
                        t = a2 & m
                        a2 ^= m
                        m = t
                        t = a3 & m
                        a3 ^= m
                        a4 ^= t
                for d in range(D):  # then subtract inhibitory bits, as the packed engine
                    j = neighbour[c, d]
                    if j < 0:
                        continue
                    m = neuron_link[d, w, c] & src_i[w, j]
                    if m:  # acc -= m, ripple borrow
                        t = ~a0 & m
                        a0 ^= m
                        m = t
                        t = ~a1 & m
                        a1 ^= m
                        m = t
                        t = ~a2 & m
                        a2 ^= m
                        m = t
                        t = ~a3 & m
                        a3 ^= m
                        a4 ^= t
                low = ~a3 & a4  # below the floor: clamp to -8
                a3 |= low
                keep = ~low
                a0 &= keep
                a1 &= keep
                a2 &= keep
                eq = ~a4  # non-negative, then compare the low planes with threshold
                fire = np.uint64(0)
                for b in range(3, -1, -1):
                    plane = a3 if b == 3 else a2 if b == 2 else a1 if b == 1 else a0
                    if (threshold >> b) & 1:
                        eq &= plane
                    else:
                        fire |= eq & plane
                        eq &= ~plane
                fire |= eq
                keep = ~fire
                acc[0, w, c], acc[1, w, c], acc[2, w, c] = a0 & keep, a1 & keep, a2 & keep
                acc[3, w, c], acc[4, w, c] = a3 & keep, a4 & keep
                dst_e[w, c] = ne | (fire & neuron_sign[0, w, c])
                dst_i[w, c] = ni | (fire & neuron_sign[1, w, c])
            for j in range(inputs.shape[0]):
                s = spikes[w, k, j]
                dst_e[w, inputs[j]] = s & in_sign[0, w, j]
                dst_i[w, inputs[j]] = s & in_sign[1, w, j]
            for j in range(outputs.shape[0]):
                out[k, w, j] = dst_e[w, outputs[j]] | dst_i[w, outputs[j]]
        src_e, src_i, dst_e, dst_i = dst_e, dst_i, src_e, src_i
        flip ^= 1
    return flip


@kernel
def stimulus_of(values: np.ndarray, low: float, high: float, high_salient: bool,
                out: np.ndarray) -> None:
    """:meth:`cambrain.core.spec.Reading.stimulus` of ``values [n]`` into ``out [n]``:
    the value scaled to [0, 1] (1 at the salient end), clipped as ``np.clip`` clips (a
    NaN stays NaN)."""
    span = high - low
    for i in range(values.shape[0]):
        v = np.float64(values[i])
        r = (v - low) / span if high_salient else (high - v) / span
        if not np.isnan(r):
            r = r if r > 0.0 else 0.0
            r = r if r < 1.0 else 1.0
        out[i] = r


@kernel
def signal_and_count(code: np.ndarray, acc: np.ndarray, wiring: np.ndarray, wo: np.ndarray,
                     codes: np.ndarray, spikes: np.ndarray, out: np.ndarray, threshold: int,
                     floor: int, counts: np.ndarray) -> None:
    """:func:`signal_steps`, then each output's spike count over the steps into ``counts``."""
    signal_steps(code, acc, wiring, wo, codes, spikes, out, threshold, floor)
    for j in range(out.shape[1]):
        c = 0
        for k in range(out.shape[0]):
            c += out[k, j]
        counts[j] = c


@kernel
def phase_coded(ph: float, q: float, fired: np.ndarray, i: int) -> float:
    """Deterministic rate coding of input ``i`` at rate ``q`` for ``n = len(fired)``
    steps: whether it fires at step k into ``fired[k, i]`` (a column, so that a module's
    spikes [n, n_in] stay one contiguous array), returns the phase after them
    (:func:`.io_mapping.spike_trains`, the same operations in the same order)."""
    n = fired.shape[0]
    prev = np.floor(ph + 1e-9)
    for k in range(n):
        level = np.floor(ph + q * np.float64(k + 1) + 1e-9)
        fired[k, i] = level > prev
        prev = level
    ph = ph + q * np.float64(n)
    return ph - np.floor(ph + 1e-9)


@kernel
def wheel_speed(count: int, n: int, top: float, silent: float, span: float,
                full: float) -> float:
    """One wheel's speed from its output's spike count over ``n`` steps, as
    :meth:`.io_mapping.IOMapping.speeds` computes it."""
    return top * (silent + span * min(count / n / full, 1.0))


@kernel
def coded_steps(stimulus: np.ndarray, perm: np.ndarray, rate: float, phase: np.ndarray,
                spikes: np.ndarray, code: np.ndarray, acc: np.ndarray, wiring: np.ndarray,
                wo: np.ndarray, codes: np.ndarray, out: np.ndarray, threshold: int,
                floor: int, counts: np.ndarray) -> None:
    """One control step of one module: input ``i`` takes ``stimulus[perm[i]]``, rate-coded
    deterministically into ``spikes [n, n_in]`` (:func:`.io_mapping.spike_trains`, the same
    operations in the same order, ``phase`` updated in place), then
    :func:`signal_steps` for ``n = out.shape[0]`` steps and each output's spike count
    into ``counts``."""
    for i in range(perm.shape[0]):
        phase[i] = phase_coded(phase[i], rate * stimulus[perm[i]], spikes, i)
    signal_and_count(code, acc, wiring, wo, codes, spikes, out, threshold, floor, counts)


@kernel
def drawn_steps(stimulus: np.ndarray, perm: np.ndarray, rate: float, uniforms: np.ndarray,
                spikes: np.ndarray, code: np.ndarray, acc: np.ndarray, wiring: np.ndarray,
                wo: np.ndarray, codes: np.ndarray, out: np.ndarray, threshold: int,
                floor: int, counts: np.ndarray) -> None:
    """:func:`coded_steps` with Bernoulli coding: input ``i`` spikes at step ``k`` where
    ``uniforms[k, i] < rate * stimulus[perm[i]]`` (the uniforms drawn as
    :func:`.io_mapping.spike_trains` draws them for one robot)."""
    steps = out.shape[0]
    for i in range(perm.shape[0]):
        p = rate * stimulus[perm[i]]
        for k in range(steps):
            spikes[k, i] = uniforms[k, i] < p
    signal_and_count(code, acc, wiring, wo, codes, spikes, out, threshold, floor, counts)


@kernel
def right_stronger(stimulus: np.ndarray, routes: np.ndarray, n_right: int,
                   n_left: int) -> bool:
    """The mirror's side test: the stimulus of the sensors ``routes[:n_right]`` (the
    right side) summed against that of the next ``n_left`` (the left), each in index
    order from 0.0, as :meth:`.mirror.Mirror.flipped_one` sums them (no mirror: both 0)."""
    r = 0.0
    for i in range(n_right):
        r += stimulus[routes[i]]
    lf = 0.0
    for i in range(n_right, n_right + n_left):
        lf += stimulus[routes[i]]
    return r > lf


@kernel
def reading_steps(values: np.ndarray, low: float, high: float, high_salient: bool,
                  routes: np.ndarray, n_right: int, n_left: int, rate: float,
                  phase: np.ndarray, uniforms: np.ndarray, bernoulli: bool, n: int,
                  code: np.ndarray, acc: np.ndarray, wiring: np.ndarray, wo: np.ndarray,
                  codes: np.ndarray, threshold: int, floor: int, counts: np.ndarray,
                  speed: np.ndarray) -> bool:
    """A run's whole control step of one module from its raw reading ``values [n_in]``:
    :func:`stimulus_of`; the mirror's side test (:func:`right_stronger`); then ``n``
    steps of :func:`drawn_steps` (``bernoulli``) or :func:`coded_steps` with input i
    taking the stimulus at the last ``n_in`` routes (the mirror's permutation) when the
    right side is the stronger, else at the ``n_in`` before them (the identity). The
    outputs' counts go into ``counts [1, n_out]`` and the wheel speeds (left, right) into
    ``speed [6]``, whose last four hold max_speed, silent, busy - silent and rate_full
    (:meth:`.io_mapping.IOMapping.speeds`, the same operations), swapped back when
    flipped. Returns whether it was. (The lists travel in one array and the scratch is
    made here: a numba call costs about 60 ns an array.)"""
    n_in = values.shape[0]
    stimulus = np.empty(n_in)
    stimulus_of(values, low, high, high_salient, stimulus)
    flipped = right_stronger(stimulus, routes, n_right, n_left)
    at = n_right + n_left + (n_in if flipped else 0)
    perm = routes[at:at + n_in]
    spikes = np.empty((n, n_in), np.bool_)
    out = np.empty((n, counts.shape[1]), np.bool_)
    c = counts[0]
    if bernoulli:
        drawn_steps(stimulus, perm, rate, uniforms, spikes, code, acc, wiring, wo, codes,
                    out, threshold, floor, c)
    else:
        coded_steps(stimulus, perm, rate, phase, spikes, code, acc, wiring, wo, codes, out,
                    threshold, floor, c)
    a = wheel_speed(c[0], n, speed[2], speed[3], speed[4], speed[5])
    b = wheel_speed(c[1], n, speed[2], speed[3], speed[4], speed[5])
    speed[0], speed[1] = (b, a) if flipped else (a, b)
    return flipped


@kernel
def packed_act(values: np.ndarray, low: float, high: float, high_salient: bool,
               routes: np.ndarray, n_right: int, n_left: int, rate: float,
               phase: np.ndarray, uniforms: np.ndarray, bernoulli: bool,
               exc: np.ndarray, inh: np.ndarray, exc2: np.ndarray, inh2: np.ndarray,
               acc: np.ndarray, neighbour: np.ndarray, cell_link: np.ndarray,
               neuron_link: np.ndarray, neuron_sign: np.ndarray, inputs: np.ndarray,
               in_sign: np.ndarray, outputs: np.ndarray, out: np.ndarray, threshold: int,
               scale: np.ndarray, counts: np.ndarray, speeds: np.ndarray) -> int:
    """A population's whole control step from raw readings ``values [P, n_in]`` to wheel
    speeds ``speeds [P, 2]``, for the bit-packed engine: per robot :func:`reading_steps`'
    stimulus, mirror side test and coding (``uniforms`` [n, P, n_in] as
    :func:`.io_mapping.spike_trains` draws them for a population, else ``phase [P, n_in]``
    updated in place), the spikes packed 64 modules a word, :func:`packed_steps` for ``n =
    out.shape[0]`` steps, each module's output counts into ``counts [P, n_out]`` and its
    speeds (``scale``: max_speed, silent, busy - silent, rate_full), swapped back when
    flipped. Returns :func:`packed_steps`' flip. What ``Mirror.act`` (or ``Controller.act``)
    does in about 25 array calls and the packing's copies."""
    P, n_in = values.shape
    n = out.shape[0]
    spikes = np.zeros((exc.shape[0], n, n_in), np.uint64)
    flipped = np.empty(P, np.bool_)
    stimulus = np.empty(n_in)
    fired = np.empty((n, 1), np.bool_)
    for p in range(P):
        stimulus_of(values[p], low, high, high_salient, stimulus)
        flipped[p] = right_stronger(stimulus, routes, n_right, n_left)
        at = n_right + n_left + (n_in if flipped[p] else 0)
        w, bit = p // 64, np.uint64(1) << np.uint64(p % 64)
        for i in range(n_in):
            q = rate * stimulus[routes[at + i]]
            if bernoulli:
                for k in range(n):
                    if uniforms[k, p, i] < q:
                        spikes[w, k, i] |= bit
            else:
                phase[p, i] = phase_coded(phase[p, i], q, fired, 0)
                for k in range(n):
                    if fired[k, 0]:
                        spikes[w, k, i] |= bit
    flip = packed_steps(exc, inh, exc2, inh2, acc, neighbour, cell_link, neuron_link,
                        neuron_sign, inputs, in_sign, spikes, outputs, out, threshold)
    for p in range(P):
        w, b = p // 64, np.uint64(p % 64)
        for j in range(counts.shape[1]):
            c = 0
            for k in range(n):
                c += (out[k, w, j] >> b) & np.uint64(1)
            counts[p, j] = c
        a = wheel_speed(counts[p, 0], n, scale[0], scale[1], scale[2], scale[3])
        z = wheel_speed(counts[p, 1], n, scale[0], scale[1], scale[2], scale[3])
        if flipped[p]:
            speeds[p, 0], speeds[p, 1] = z, a
        else:
            speeds[p, 0], speeds[p, 1] = a, z
    return flip
