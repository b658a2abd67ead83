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


@kernel
def encode(truth: np.ndarray, goals: np.ndarray, protected: np.ndarray, use_goals: bool,
           use_protected: bool, pre_ptr: np.ndarray, pre_name: np.ndarray,
           pre_weight: np.ndarray, add_ptr: np.ndarray, add_name: np.ndarray,
           add_weight: np.ndarray, del_ptr: np.ndarray, del_name: np.ndarray,
           del_weight: np.ndarray, phi: float, gamma: float, delta: float,
           executable: np.ndarray, external: np.ndarray) -> None:
    """Per module: executable (all preconditions true) and the external input
    ``phi * inS + gamma * inG - delta * outR`` (lists as rows per module, in list order)."""
    for x in range(executable.shape[0]):
        s = 0.0
        true_pre = 0.0
        for e in range(pre_ptr[x], pre_ptr[x + 1]):
            t = 1.0 if truth[pre_name[e]] else 0.0
            s += pre_weight[e] * t
            true_pre += t
        executable[x] = true_pre >= pre_ptr[x + 1] - pre_ptr[x]
        v = phi * s
        if use_goals:
            g = 0.0
            for e in range(add_ptr[x], add_ptr[x + 1]):
                g += add_weight[e] * goals[add_name[e]]
            v = v + gamma * g
        if use_protected:
            r = 0.0
            for e in range(del_ptr[x], del_ptr[x + 1]):
                r += del_weight[e] * protected[del_name[e]]
            v = v - delta * r
        external[x] = v


@kernel
def cycle(prev: np.ndarray, external: np.ndarray, truth: np.ndarray,
          executable: np.ndarray, bw_src: np.ndarray, bw_dst: np.ndarray,
          bw_name: np.ndarray, bw_weight: np.ndarray, fw_src: np.ndarray,
          fw_dst: np.ndarray, fw_name: np.ndarray, fw_weight: np.ndarray,
          pair_src: np.ndarray, pair_dst: np.ndarray, pair_ptr: np.ndarray,
          pair_name: np.ndarray, pair_weight: np.ndarray, pair_mirror: np.ndarray,
          conflict_scale: float, pi: float, threshold: float, a: np.ndarray,
          spread: np.ndarray, pair_on: np.ndarray, candidates: np.ndarray) -> tuple:
    """One cycle from ``prev`` into ``a``; returns (winner, its activation, ties): the
    first most active executable module at or above ``threshold`` (-1 and -1.0 if none)
    and how many share its activation. ``candidates`` holds what ``argmax`` ran over."""
    n = a.shape[0]
    for x in range(n):
        a[x] = prev[x] + external[x]
        spread[x] = 0.0
    spreads = False
    for k in range(bw_src.shape[0]):  # backward: non-executable senders, false names
        if not truth[bw_name[k]] and not executable[bw_src[k]]:
            spread[bw_dst[k]] += prev[bw_src[k]] * bw_weight[k]
            spreads = True
    for k in range(fw_src.shape[0]):  # forward: executable senders, false names
        if not truth[fw_name[k]] and executable[fw_src[k]]:
            spread[fw_dst[k]] += prev[fw_src[k]] * fw_weight[k]
            spreads = True
    if spreads:
        for x in range(n):
            a[x] += spread[x]
    conflicts = False
    for p in range(pair_src.shape[0]):
        pair_on[p] = False
        for e in range(pair_ptr[p], pair_ptr[p + 1]):
            if truth[pair_name[e]]:
                pair_on[p] = True
                conflicts = True
    if conflicts:
        for x in range(n):
            spread[x] = 0.0
        for p in range(pair_src.shape[0]):
            if not pair_on[p]:
                continue
            w = 0.0
            for e in range(pair_ptr[p], pair_ptr[p + 1]):
                if truth[pair_name[e]]:
                    w += pair_weight[e]
            xa, ya = prev[pair_src[p]], prev[pair_dst[p]]
            take = min(ya, xa * (w * conflict_scale))
            m = pair_mirror[p]
            if m >= 0 and pair_on[m] and xa < ya:  # both conflict: only the stronger takes
                take = 0.0
            spread[pair_dst[p]] += take
        for x in range(n):
            a[x] -= spread[x]
    for x in range(n):
        a[x] = max(a[x], 0.0)
    total = pairwise_sum(a, 0, n)
    if total > 0.0:
        scale = pi * n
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
