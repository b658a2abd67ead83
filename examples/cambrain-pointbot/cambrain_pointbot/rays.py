"""Range-finder rays against an arena's border, boxes and discs, in a few array operations.

Every ray is ``origin + t * direction`` with a unit direction; a segment ``a + s (b - a)``
is hit where both parameters are in range (``t >= 0``, ``0 <= s <= 1``), a disc where the
quadratic in ``t`` has a root ``>= 0``. The reading is the smallest ``t``, capped at the
range finder's reach.
"""

from __future__ import annotations

import numpy as np

from cambrain.core import Arena, Box, Circle


def segments(arena: Arena) -> np.ndarray:
    """[S, 4] x0, y0, x1, y1: the four border walls and every box's four sides, mm."""
    boxes = [Box(0.0, 0.0, arena.width, arena.height),
             *(o for o in arena.obstacles if isinstance(o, Box))]
    out = []
    for b in boxes:
        x0, y0, x1, y1 = b.x, b.y, b.x + b.width, b.y + b.height
        out += [(x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0)]
    return np.array(out, dtype=float).reshape(-1, 4)


def discs(arena: Arena) -> np.ndarray:
    """[C, 3] x, y, radius of the round obstacles, mm."""
    return np.array([(c.x, c.y, c.radius) for c in arena.obstacles if isinstance(c, Circle)],
                    dtype=float).reshape(-1, 3)


def cast(origin: np.ndarray, angles: np.ndarray, segs: np.ndarray, circles: np.ndarray,
         reach: float) -> np.ndarray:
    """Distance [R] along each ray (world angles [R], radians) to the nearest hit, <= reach."""
    d = np.stack([np.cos(angles), np.sin(angles)], axis=1)  # [R, 2]
    best = np.full(len(angles), reach)
    if len(segs):
        a, e = segs[:, :2], segs[:, 2:] - segs[:, :2]  # [S, 2]
        denom = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]  # [R, S]
        w = a[None, :, :] - origin[None, None, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[..., 0] * e[None, :, 1] - w[..., 1] * e[None, :, 0]) / denom
            s = (w[..., 0] * d[:, None, 1] - w[..., 1] * d[:, None, 0]) / denom
        hit = (denom != 0) & (t >= 0) & (s >= 0) & (s <= 1)
        best = np.minimum(best, np.where(hit, t, np.inf).min(axis=1))
    if len(circles):
        w = origin[None, :] - circles[:, :2]  # [C, 2]
        b = d @ w.T  # [R, C]
        c = (w ** 2).sum(axis=1) - circles[:, 2] ** 2
        disc = b ** 2 - c[None, :]
        root = -b - np.sqrt(np.maximum(disc, 0.0))
        t = np.where(root >= 0, root, -b + np.sqrt(np.maximum(disc, 0.0)))
        best = np.minimum(best, np.where((disc >= 0) & (t >= 0), t, np.inf).min(axis=1))
    return best


def clearance(xy: np.ndarray, arena: Arena) -> float:
    """Distance from a point to the nearest wall or obstacle (0 on or inside one), mm."""
    x, y = float(xy[0]), float(xy[1])
    border = min(x, y, arena.width - x, arena.height - y)
    return min([border, *(o.distance_to(x, y) for o in arena.obstacles)])
