"""Compiled sensing: the IR narrow phase and the light law of :mod:`.sensing`, one loop.

The numpy engine (``Sensing`` with ``compiled=False``) builds every ray of every robot as
arrays and solves all ray-shape pairs in a few dozen array calls; for one robot those calls
cost far more than the arithmetic. These kernels loop over robots, rays and candidate
shapes instead and do the same IEEE operations in the same order (rotations in real
arithmetic, every product rounded, as the numpy engine does them; minima are exact in any
order), so the readings are bit-identical (``tests/test_khepera_kernels.py``).
"""

from __future__ import annotations

import math

import numpy as np

from cambrain.core.jit import kernel


@kernel
def ir_nearest(poses: np.ndarray, grid: np.ndarray,
               seg_ptr: np.ndarray, seg_idx: np.ndarray, circ_ptr: np.ndarray,
               circ_idx: np.ndarray, seg: np.ndarray, circ: np.ndarray, rays: np.ndarray,
               per_sensor: int, out: np.ndarray) -> int:
    """Nearest hit ``out [N, S]`` of each sensor's rays (inf if none) for robots at
    ``poses [N, 3]``; returns how many robots had a candidate shape at all.

    ``grid`` is (x0, y0, 1 / pitch, nx, ny) of the broad-phase grid, whose cell c lists the
    segments ``seg_idx[seg_ptr[c]:seg_ptr[c + 1]]`` and likewise circles. ``seg`` rows are
    (ex, ey, a_n, a_e, length), ``circ`` rows (cx, cy, r^2), ``rays`` rows the robot-frame
    (origin x, origin y, direction x, direction y)."""
    x0, y0, inv_pitch = grid[0], grid[1], grid[2]
    nx, ny = int(grid[3]), int(grid[4])
    n_rays = rays.shape[0]
    sensed = 0
    for r in range(poses.shape[0]):
        x, y, h = poses[r, 0], poses[r, 1], poses[r, 2]
        ix = min(max(int((x - x0) * inv_pitch), 0), nx - 1)
        iy = min(max(int((y - y0) * inv_pitch), 0), ny - 1)
        c = ix * ny + iy
        s0, s1, c0, c1 = seg_ptr[c], seg_ptr[c + 1], circ_ptr[c], circ_ptr[c + 1]
        for s in range(out.shape[1]):
            out[r, s] = np.inf
        if s0 == s1 and c0 == c1:
            continue
        sensed += 1
        rc, rs = math.cos(h), math.sin(h)
        for k in range(n_rays):
            orx, ory, drx, dry = rays[k, 0], rays[k, 1], rays[k, 2], rays[k, 3]
            ox = x + (rc * orx - rs * ory)
            oy = y + (rc * ory + rs * orx)
            dx = rc * drx - rs * dry
            dy = rc * dry + rs * drx
            best = np.inf
            for e in range(s0, s1):
                j = seg_idx[e]
                ex, ey, a_n, a_e, length = seg[j, 0], seg[j, 1], seg[j, 2], seg[j, 3], seg[j, 4]
                t = (a_n - (oy * ex - ox * ey)) / (dy * ex - dx * ey)
                u = ox * ex + oy * ey - a_e + t * (dx * ex + dy * ey)
                if t >= 0.0 and u >= 0.0 and u <= length and t < best:
                    best = t
            for e in range(c0, c1):
                j = circ_idx[e]
                wx, wy = ox - circ[j, 0], oy - circ[j, 1]
                b = wx * dx + wy * dy
                cc = wx * wx + wy * wy - circ[j, 2]
                t = -b - np.sqrt(b * b - cc)  # NaN when the ray misses: fails t >= 0
                if t >= 0.0 and cc > 0.0 and t < best:
                    best = t
            s = k // per_sensor
            if best < out[r, s]:
                out[r, s] = best
    return sensed


@kernel
def light_law(poses: np.ndarray, lamps: np.ndarray, sensors: np.ndarray,
              light_start: float, light_floor: float, out: np.ndarray,
              nearest: np.ndarray) -> bool:
    """Khepera Simulator 2.0's ambient light ``out [N, S]`` (before noise) and the
    distance ``nearest [N]`` from each centre to its nearest lamp; returns whether any lamp
    is within ``lit reach`` of any robot (if not, ``out`` is not filled: all read
    ``light_start``). ``lamps`` rows: (x, y, reach, drop per mm, lit reach); ``sensors``
    rows: (x, y, cos(-axis), sin(-axis)) in the robot frame. Lamps add up in order; a
    lamp beyond lit reach of a robot adds exactly 0.0 and is skipped."""
    n_lamps = lamps.shape[0]
    lit = False
    for r in range(poses.shape[0]):
        x, y = poses[r, 0], poses[r, 1]
        best = np.inf
        for m in range(n_lamps):
            d = math.hypot(lamps[m, 0] - x, lamps[m, 1] - y)
            if d < best:
                best = d
            if d < lamps[m, 4]:
                lit = True
        nearest[r] = best
    if not lit:
        return False
    for r in range(poses.shape[0]):
        x, y, h = poses[r, 0], poses[r, 1], poses[r, 2]
        rc, rs = math.cos(-h), math.sin(-h)
        for s in range(sensors.shape[0]):
            total = 0.0
            for m in range(n_lamps):
                relx, rely = lamps[m, 0] - x, lamps[m, 1] - y
                if math.hypot(relx, rely) >= lamps[m, 4] + 1.0:
                    continue  # lights no sensor: its drop is 0.0 (+1 mm against rounding)
                vx = (relx * rc - rely * rs) - sensors[s, 0]
                vy = (relx * rs + rely * rc) - sensors[s, 1]
                d = math.hypot(vx, vy) + 1e-12
                cos_a = (vx * sensors[s, 2] - vy * sensors[s, 3]) / d
                lobe = math.sqrt(0.5 + 0.5 * cos_a) * max(2.0 * cos_a - 1.0, 0.0)
                drop = lobe * max(lamps[m, 2] - d, 0.0) * lamps[m, 3]
                total = drop if m == 0 else total + drop
            out[r, s] = max(light_start - total, light_floor)
    return True


@kernel
def ir_counts(raw: np.ndarray, mult: np.ndarray, background: np.ndarray,
              out: np.ndarray) -> None:
    """:func:`.sensing.ir_counts` into ``out`` (int64, the shape of ``raw`` [N, S]): the
    same operations per element, without the five array calls and their temporaries."""
    for r in range(raw.shape[0]):
        for s in range(raw.shape[1]):
            v = raw[r, s]
            v = v * mult[r, s] if v > 0.0 else background[r, s]
            out[r, s] = np.int64(np.rint(min(v, 1023.0)))


@kernel
def light_counts(raw: np.ndarray, mult: np.ndarray, floor: float, start: float,
                 out: np.ndarray) -> None:
    """:func:`.sensing.light_counts` into ``out`` (int64, the shape of ``raw`` [N, S])."""
    for r in range(raw.shape[0]):
        for s in range(raw.shape[1]):
            out[r, s] = np.int64(np.rint(min(max(raw[r, s] * mult[r, s], floor), start)))


@kernel
def interp(x: float, xp: np.ndarray, fp: np.ndarray, right: float) -> float:
    """``np.interp(x, xp, fp, right=right)`` for one value and strictly increasing knots:
    numpy's steps (compiled_base.c), the same operations, so the same double."""
    n = xp.shape[0]
    if np.isnan(x):
        return x
    if x > xp[n - 1]:
        return right
    if x < xp[0]:
        return fp[0]
    j = 0
    while j + 1 < n and xp[j + 1] <= x:
        j += 1
    if j == n - 1 or xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    r = slope * (x - xp[j]) + fp[j]
    if np.isnan(r):
        r = slope * (x - xp[j + 1]) + fp[j + 1]
        if np.isnan(r) and fp[j] == fp[j + 1]:
            r = fp[j]
    return r


@kernel
def ir_table(poses: np.ndarray, grid: np.ndarray,
             seg_ptr: np.ndarray, seg_idx: np.ndarray, circ_ptr: np.ndarray,
             circ_idx: np.ndarray, seg: np.ndarray, circ: np.ndarray, rays: np.ndarray,
             per_sensor: int, knots: np.ndarray, values: np.ndarray, out: np.ndarray) -> int:
    """:func:`ir_nearest`, then each nearest distance through a piecewise-linear response
    (``np.interp`` on ``knots``, ``values``, 0 beyond the last knot) in place."""
    sensed = ir_nearest(poses, grid, seg_ptr, seg_idx, circ_ptr, circ_idx, seg, circ, rays,
                        per_sensor, out)
    if sensed:
        for r in range(out.shape[0]):
            for s in range(out.shape[1]):
                out[r, s] = interp(out[r, s], knots, values, 0.0)
    return sensed


@kernel
def sense(poses: np.ndarray, grid: np.ndarray, seg_ptr: np.ndarray, seg_idx: np.ndarray,
          circ_ptr: np.ndarray, circ_idx: np.ndarray, seg: np.ndarray, circ: np.ndarray,
          rays: np.ndarray, per_sensor: int, knots: np.ndarray, values: np.ndarray,
          lamps: np.ndarray, sensors: np.ndarray, light_start: float, light_floor: float,
          ir_mult: np.ndarray, ir_background: np.ndarray, light_mult: np.ndarray,
          k: int, ir: np.ndarray, light: np.ndarray, nearest: np.ndarray) -> None:
    """Everything :meth:`.sensing.NumpySensing.read` does, in one call: :func:`ir_table`,
    :func:`light_law` and the noisy counts into ``ir``, ``light`` [N, S] (int64) and the
    nearest lamp's distance into ``nearest`` [N], with the noise of step ``k`` of a
    :class:`.noise.NoiseBlock`'s fields [steps, N, S] (sliced here: three views a step
    cost a one-robot read more than this call's arguments). A robot that senses nothing
    gets the counts of a raw 0 (IR) or ``light_start`` (light): what the noise row's
    blank counts are, by the same formulas."""
    raw = np.empty(ir.shape)
    if not ir_table(poses, grid, seg_ptr, seg_idx, circ_ptr, circ_idx, seg, circ, rays,
                    per_sensor, knots, values, raw):
        raw[:] = 0.0
    ir_counts(raw, ir_mult[k], ir_background[k], ir)
    raw = np.empty(light.shape)
    if not light_law(poses, lamps, sensors, light_start, light_floor, raw, nearest):
        raw[:] = light_start
    light_counts(raw, light_mult[k], light_floor, light_start, light)
