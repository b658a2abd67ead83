"""Compiled MASM: a situation's links and a whole cycle, without the per-situation cache.

The numpy path of :class:`~.network.MaesNetwork` reduces the link triples to the links a
truth vector switches on (``Topology.links_for``: about 30 array calls) and caches the
result, so a situation that changes every cycle pays for the reduction every cycle. These
kernels walk the static triples and test the truth vector as they go, so a new situation
costs no more than a repeating one. Every sum is taken in the order numpy's ``bincount``
and pairwise ``sum`` take it, so activations are bit-identical to the numpy path
(``tests/test_masm_kernels.py``).
"""

from __future__ import annotations

import numpy as np

from cambrain.core.jit import kernel


@kernel
def _block_sum(a: np.ndarray, start: int, n: int) -> float:
    """numpy's pairwise sum of up to 128 values: sequential below 8, else 8 accumulators."""
    if n < 8:
        res = -0.0
        for i in range(start, start + n):
            res += a[i]
        return res
    r = np.empty(8)
    for j in range(8):
        r[j] = a[start + j]
    i = 8
    while i < n - (n % 8):
        for j in range(8):
            r[j] += a[start + i + j]
        i += 8
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        res += a[start + i]
        i += 1
    return res


@kernel
def pairwise_sum(a: np.ndarray, start: int, n: int) -> float:
    """numpy's float64 ``sum`` of ``a[start:start + n]``, in its order: blocks of up to 128
    values, halves (rounded down to a multiple of 8) beyond. The halving is walked with an
    explicit stack (numba's disk cache cannot reload self-recursive functions)."""
    if n <= 128:
        return _block_sum(a, start, n)
    f_start = np.empty(64, np.int64)  # frames: depth is log2(n / 128) + 1
    f_n = np.empty(64, np.int64)
    f_stage = np.zeros(64, np.int64)
    values = np.empty(64)
    top, n_values = 0, 0
    f_start[0], f_n[0] = start, n
    while top >= 0:
        s, m = f_start[top], f_n[top]
        if m <= 128:
            values[n_values] = _block_sum(a, s, m)
            n_values += 1
            top -= 1
            continue
        half = m // 2
        half -= half % 8
        stage = f_stage[top]
        f_stage[top] = stage + 1
        if stage == 0:
            top += 1
            f_start[top], f_n[top], f_stage[top] = s, half, 0
        elif stage == 1:
            top += 1
            f_start[top], f_n[top], f_stage[top] = s + half, m - half, 0
        else:
            n_values -= 1
            values[n_values - 1] = values[n_values - 1] + values[n_values]
            top -= 1
    return values[0]


# Static arrays travel packed (one int and one float array, sliced by offsets): a numba
# call costs about 0.15 us per argument, which for a 4-module network is most of a cycle.
PRE_PTR, PRE_NAME, ADD_PTR, ADD_NAME, DEL_PTR, DEL_NAME = range(6)
BW_SRC, BW_DST, BW_NAME, FW_SRC, FW_DST, FW_NAME = range(6, 12)
PAIR_SRC, PAIR_DST, PAIR_PTR, PAIR_NAME, PAIR_MIRROR = range(12, 17)
PRE_W, ADD_W, DEL_W, BW_W, FW_W, PAIR_W = range(6)
PHI, GAMMA, DELTA, CONFLICT_SCALE, PI = range(5)


@kernel
def encode(truth: np.ndarray, strengths: np.ndarray, use: np.ndarray, ints: np.ndarray,
           io: np.ndarray, floats: np.ndarray, fo: np.ndarray, params: np.ndarray,
           executable: np.ndarray, external: np.ndarray) -> None:
    """Per module: executable (all preconditions true) and the external input
    ``phi * inS + gamma * inG - delta * outR``; ``strengths`` rows are goals and protected
    goals, used where ``use`` is set (lists as rows per module, in list order)."""
    pre_ptr, pre_name = ints[io[PRE_PTR]:io[PRE_PTR + 1]], ints[io[PRE_NAME]:io[PRE_NAME + 1]]
    add_ptr, add_name = ints[io[ADD_PTR]:io[ADD_PTR + 1]], ints[io[ADD_NAME]:io[ADD_NAME + 1]]
    del_ptr, del_name = ints[io[DEL_PTR]:io[DEL_PTR + 1]], ints[io[DEL_NAME]:io[DEL_NAME + 1]]
    pre_w, add_w = floats[fo[PRE_W]:fo[PRE_W + 1]], floats[fo[ADD_W]:fo[ADD_W + 1]]
    del_w = floats[fo[DEL_W]:fo[DEL_W + 1]]
    phi, gamma, delta = params[PHI], params[GAMMA], params[DELTA]
    for x in range(executable.shape[0]):
        s = 0.0
        true_pre = 0.0
        for e in range(pre_ptr[x], pre_ptr[x + 1]):
            t = 1.0 if truth[pre_name[e]] else 0.0
            s += pre_w[e] * t
            true_pre += t
        executable[x] = true_pre >= pre_ptr[x + 1] - pre_ptr[x]
        v = phi * s
        if use[0]:
            g = 0.0
            for e in range(add_ptr[x], add_ptr[x + 1]):
                g += add_w[e] * strengths[0, add_name[e]]
            v = v + gamma * g
        if use[1]:
            r = 0.0
            for e in range(del_ptr[x], del_ptr[x + 1]):
                r += del_w[e] * strengths[1, del_name[e]]
            v = v - delta * r
        external[x] = v


@kernel
def cycle(prev: np.ndarray, external: np.ndarray, truth: np.ndarray,
          executable: np.ndarray, ints: np.ndarray, io: np.ndarray, floats: np.ndarray,
          fo: np.ndarray, params: np.ndarray, threshold: float, a: np.ndarray,
          scratch: np.ndarray) -> tuple:
    """One cycle from ``prev`` into ``a``; returns (winner, its activation, ties): the
    first most active executable module at or above ``threshold`` (-1 and -1.0 if none)
    and how many share its activation. ``scratch [2n + pairs]``: its second n entries
    keep what ``argmax`` ran over."""
    bw_src, bw_dst = ints[io[BW_SRC]:io[BW_SRC + 1]], ints[io[BW_DST]:io[BW_DST + 1]]
    bw_name, bw_w = ints[io[BW_NAME]:io[BW_NAME + 1]], floats[fo[BW_W]:fo[BW_W + 1]]
    fw_src, fw_dst = ints[io[FW_SRC]:io[FW_SRC + 1]], ints[io[FW_DST]:io[FW_DST + 1]]
    fw_name, fw_w = ints[io[FW_NAME]:io[FW_NAME + 1]], floats[fo[FW_W]:fo[FW_W + 1]]
    pair_src = ints[io[PAIR_SRC]:io[PAIR_SRC + 1]]
    pair_dst = ints[io[PAIR_DST]:io[PAIR_DST + 1]]
    pair_ptr = ints[io[PAIR_PTR]:io[PAIR_PTR + 1]]
    pair_name = ints[io[PAIR_NAME]:io[PAIR_NAME + 1]]
    pair_mirror = ints[io[PAIR_MIRROR]:io[PAIR_MIRROR + 1]]
    pair_w = floats[fo[PAIR_W]:fo[PAIR_W + 1]]
    n = a.shape[0]
    spread, candidates, pair_on = scratch[:n], scratch[n:2 * n], scratch[2 * n:]
    for x in range(n):
        a[x] = prev[x] + external[x]
        spread[x] = 0.0
    spreads = False
    for k in range(bw_src.shape[0]):  # backward: non-executable senders, false names
        if not truth[bw_name[k]] and not executable[bw_src[k]]:
            spread[bw_dst[k]] += prev[bw_src[k]] * bw_w[k]
            spreads = True
    for k in range(fw_src.shape[0]):  # forward: executable senders, false names
        if not truth[fw_name[k]] and executable[fw_src[k]]:
            spread[fw_dst[k]] += prev[fw_src[k]] * fw_w[k]
            spreads = True
    if spreads:
        for x in range(n):
            a[x] += spread[x]
    conflicts = False
    for p in range(pair_src.shape[0]):
        pair_on[p] = 0.0
        for e in range(pair_ptr[p], pair_ptr[p + 1]):
            if truth[pair_name[e]]:
                pair_on[p] = 1.0
                conflicts = True
    if conflicts:
        scale = params[CONFLICT_SCALE]
        for x in range(n):
            spread[x] = 0.0
        for p in range(pair_src.shape[0]):
            if pair_on[p] == 0.0:
                continue
            w = 0.0
            for e in range(pair_ptr[p], pair_ptr[p + 1]):
                if truth[pair_name[e]]:
                    w += pair_w[e]
            xa, ya = prev[pair_src[p]], prev[pair_dst[p]]
            take = min(ya, xa * (w * scale))
            m = pair_mirror[p]
            if m >= 0 and pair_on[m] != 0.0 and xa < ya:  # both conflict: the stronger takes
                take = 0.0
            spread[pair_dst[p]] += take
        for x in range(n):
            a[x] -= spread[x]
    for x in range(n):
        a[x] = max(a[x], 0.0)
    total = pairwise_sum(a, 0, n)
    if total > 0.0:
        scale = params[PI] * n
        for x in range(n):
            a[x] = a[x] / total
        for x in range(n):
            a[x] = a[x] * scale
    win, best, ties = 0, -np.inf, 0
    for x in range(n):
        c = a[x] if executable[x] and a[x] >= threshold else -1.0
        candidates[x] = c
        if c > best:
            win, best, ties = x, c, 1
        elif c == best:
            ties += 1
    if best < 0.0:
        return -1, -1.0, 0
    return win, best, ties


# The slots of ``select``'s state vector (the network's threshold carries over in it).
THRESHOLD, THETA, DECAY, RETENTION, SEEN = range(5)


@kernel
def select(values: np.ndarray, where: np.ndarray, counts: np.ndarray, truth: np.ndarray,
           strengths: np.ndarray, use: np.ndarray, ints: np.ndarray, io: np.ndarray,
           floats: np.ndarray, fo: np.ndarray, params: np.ndarray, state: np.ndarray,
           prev: np.ndarray, seen: np.ndarray, scratch: np.ndarray, executable: np.ndarray,
           external: np.ndarray, max_cycles: int) -> tuple:
    """A control step in one call: the situation from its mapping values (``values`` at
    vector positions ``where``: ``counts`` [3] state, goal and protected values), encoded,
    then cycles until a winner or ``max_cycles``, as :meth:`.MaesNetwork.run` does.

    ``prev`` (the network's activations) and ``state`` [THRESHOLD] carry over; ``seen``
    gets the last cycle's activations (before the winner's reset), ``state[SEEN]`` the
    threshold it selected against. Returns (winner, ties, cycles): winner -1 if none;
    with ties > 1 the winner is not applied (the caller's rng chooses among the tied);
    winner -2 if a goal strength is negative, infinite or NaN (nothing was changed)."""
    n_state, n_goals = counts[0], counts[1]
    for i in range(truth.shape[0]):
        truth[i] = False
        strengths[0, i] = 0.0
        strengths[1, i] = 0.0
    for j in range(n_state):
        if values[j] >= 0.5:
            truth[where[j]] = True
    for j in range(n_state, values.shape[0]):
        v = values[j]
        if not (v >= 0.0 and v < np.inf):
            return -2, 0, 0
        strengths[0 if j < n_state + n_goals else 1, where[j]] = v
    encode(truth, strengths, use, ints, io, floats, fo, params, executable, external)
    n = prev.shape[0]
    for k in range(1, max_cycles + 1):
        threshold = state[THRESHOLD]
        state[SEEN] = threshold
        win, _best, ties = cycle(prev, external, truth, executable, ints, io, floats, fo,
                                params, threshold, seen, scratch)
        for x in range(n):
            prev[x] = seen[x]
        if win < 0:
            state[THRESHOLD] = threshold * state[DECAY]
            continue
        if ties == 1:
            prev[win] *= state[RETENTION]
            state[THRESHOLD] = state[THETA]
        return win, ties, k
    return -1, 0, max_cycles
