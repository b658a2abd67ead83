"""IR and ambient-light readings of N robots from their poses, in a few array operations.

IR: each of the 8 sensors casts 3 rays (-15, 0, +15 deg); the sensor reports the response
of the *nearest* hit (equivalently the max of the 3 rays' readings, since the response is
monotone), distance measured from the sensor. A flat wall straight ahead is thus read by
the centre ray, which matches the Khepera Simulator 2.0 table exactly.
Light: Khepera Simulator 2.0's law, lamps are not occluded by obstacles (as in KSim 2.0's
ambient light, where lamps shine through walls; the cost of an occlusion test would be one
more ray cast per sensor and lamp).
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING

import numpy as np

from cambrain.core import jit

from . import kernels
from .ir_models import IR_RESPONSES, KHEPERA_KNOTS_MM, KHEPERA_VALUES, khepera_response
from .raycast import RayCaster
from .robot import N_SENSORS, RAYS_PER_SENSOR, ray_layout, sensor_layout
from .world import WorldArrays

if TYPE_CHECKING:  # noise.py precomputes blank counts with this module's formulas
    from .noise import NoiseRow

LIGHT_START, LIGHT_FLOOR, LIGHT_DROP = 500.0, 50.0, 450.0
SENSOR_RADIUS = 26.0  # mm: every sensor lies within this distance of the centre


class NumpySensing:
    """Computes readings for poses [N, 3] (x, y, heading) with numpy array operations
    (the reference of :class:`Sensing`, which compiles the IR narrow phase and the light
    law)."""

    def __init__(self, world: WorldArrays, ir_model: str = "khepera") -> None:
        self.response, self.ir_range = IR_RESPONSES[ir_model]
        origins, angles = ray_layout()
        reach = self.ir_range + float(np.hypot(*origins.T).max()) + 1.0
        self.ray_reach = reach  # a shape farther from the centre is out of IR range
        self.caster = RayCaster(world, reach)
        # robot frame: ray origins and unit directions; sensor positions and exp(-i axis)
        self._ray = (origins[:, 0], origins[:, 1], np.cos(angles), np.sin(angles))
        pos, axis = sensor_layout()
        self._sensor = (pos[:, 0:1], pos[:, 1:2], np.cos(-axis)[:, None],
                        np.sin(-axis)[:, None])  # each [8, 1]
        lamps = world.lamps
        self._lamp_x, self._lamp_y = lamps[:, 0], lamps[:, 1]
        self._reach = lamps[:, 2]
        self._drop_per_mm = LIGHT_DROP / lamps[:, 2]
        self._lit_reach = self._reach + SENSOR_RADIUS  # a lamp farther away lights no sensor

    def ray_distances(self, poses: np.ndarray) -> np.ndarray | None:
        """Distance [N, 24] along each ray to the nearest hit (inf if none); None when no
        shape is within reach of any robot (every ray misses, so the rays are not built)."""
        near = self.caster.broad_phase(poses[:, :2])
        if near is None:
            return None
        return self.caster.narrow_phase(near, *self._rays(poses))

    def _rays(self, poses: np.ndarray) -> tuple[np.ndarray, ...]:
        """World-frame ray origins and unit directions: ox, oy, dx, dy, each [N, 24].
        Rotations in real arithmetic, each product rounded (numpy's complex product may
        fuse a multiply-add, differently on different machines)."""
        c, s = np.cos(poses[:, 2:3]), np.sin(poses[:, 2:3])
        orx, ory, drx, dry = self._ray
        ox = poses[:, 0:1] + (c * orx - s * ory)
        oy = poses[:, 1:2] + (c * ory + s * orx)
        return ox, oy, c * drx - s * dry, c * dry + s * drx

    def ir_raw(self, poses: np.ndarray) -> np.ndarray | None:
        """Noise-free IR readings [N, 8] (float, 0..1023); None when every ray misses."""
        dist = self.ray_distances(poses)
        if dist is None:
            return None
        return self.response(_nearest_per_sensor(dist))

    def light_raw(self, poses: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
        """Noise-free ambient light [N, 8] (float, 50..500; lower = brighter), and the
        distance [N] from each robot centre to its nearest lamp (inf if there is none).
        The readings are None when every lamp is out of reach of every robot (all 500)."""
        n = poses.shape[0]
        if not len(self._lamp_x):
            return None, np.full(n, np.inf)
        relx = self._lamp_x - poses[:, 0:1]  # [N, L] centre -> lamp
        rely = self._lamp_y - poses[:, 1:2]
        centre_d = np.hypot(relx, rely)
        nearest = centre_d.min(axis=1)
        if not (centre_d < self._lit_reach).any():
            return None, nearest
        # lamps in the robot frame, then relative to each sensor: v [N, 8, L]
        c, s = np.cos(-poses[:, 2:3]), np.sin(-poses[:, 2:3])
        sx, sy, ac, as_ = self._sensor
        vx = (relx * c - rely * s)[:, None, :] - sx
        vy = (relx * s + rely * c)[:, None, :] - sy
        d = np.hypot(vx, vy) + 1e-12
        cos_a = (vx * ac - vy * as_) / d
        # cos(1.5 a) = cos(a/2) (2 cos a - 1): >= 0 exactly when |a| <= 60 deg
        lobe = np.sqrt(0.5 + 0.5 * cos_a) * np.maximum(2.0 * cos_a - 1.0, 0.0)
        drop = lobe * np.maximum(self._reach - d, 0.0) * self._drop_per_mm
        total = drop[:, :, 0]
        for m in range(1, drop.shape[2]):  # lamps in order (numpy's sum would pair them)
            total = total + drop[:, :, m]
        return np.maximum(LIGHT_START - total, LIGHT_FLOOR), nearest

    def read(self, poses: np.ndarray,
             noise: NoiseRow) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Noisy integer readings (ir [N, 8] in 0..1023, light [N, 8] in 50..500) and the
        distance [N] to the nearest lamp. Robots that sense nothing read the noise row's
        blank counts (the same formulas, precomputed once per block for small batches).
        Always this engine's own raw readings, also in a subclass."""
        ir = NumpySensing.ir_raw(self, poses)
        ir = noise.blank_ir() if ir is None else ir_counts(ir, noise.ir_mult, noise.ir_background)
        light, lamp_distance = NumpySensing.light_raw(self, poses)
        light = noise.blank_light() if light is None else light_counts(light, noise.light_mult)
        return ir, light, lamp_distance


#: One robot's reads done by numpy before the kernels are worth loading numba for, when
#: nothing else has loaded it: numba costs a process about 0.55 CPU-s and 55 MiB to import
#: and set up, the kernels save about 14 us a one-robot read, so they pay after about
#: 40,000 reads (a 20,000-step run of programmed behaviours never loads numba).
NUMPY_READS = 40_000


class Sensing(NumpySensing):
    """Readings for poses [N, 3] by the compiled kernels of :mod:`.kernels`: one call for
    the broad and narrow IR phase of all robots, one for the light law; the same values as
    :class:`NumpySensing`, bit for bit (``tests/test_khepera_kernels.py``).

    ``compiled``: True, always the kernels; False, always numpy; None (default), the
    kernels for batches and once numba is loaded (by any kernel of the process), numpy
    for the first :data:`NUMPY_READS` reads of one robot otherwise. The readings are the
    same whichever runs."""

    def __init__(self, world: WorldArrays, ir_model: str = "khepera",
                 compiled: bool | None = None) -> None:
        super().__init__(world, ir_model)
        self.compiled = compiled
        self._numpy_reads = 0
        self._grid, self._seg_lists, self._circ_lists = fine_grid(world, self.ray_reach)
        self._seg = np.ascontiguousarray(np.stack(self.caster._seg, axis=1)).reshape(-1, 5)
        self._circ = np.ascontiguousarray(np.stack(self.caster._circ, axis=1)).reshape(-1, 3)
        self._ray_rows = np.stack(self._ray, axis=1)
        self._sensor_rows = np.concatenate(self._sensor, axis=1)
        self._lamp_rows = np.stack([self._lamp_x, self._lamp_y, self._reach,
                                    self._drop_per_mm, self._lit_reach], axis=1)
        # kernels.sense's arguments between the poses and the noise, gathered once
        self._sense_args = (self._grid, *self._seg_lists, *self._circ_lists, self._seg,
                            self._circ, self._ray_rows, RAYS_PER_SENSOR, KHEPERA_KNOTS_MM,
                            KHEPERA_VALUES, self._lamp_rows, self._sensor_rows, LIGHT_START,
                            LIGHT_FLOOR)

    def _kernels(self, n: int) -> bool:
        """Whether this read of ``n`` robots runs the kernels (see the class docstring)."""
        if self.compiled is not None:
            return self.compiled
        if n > 1 or jit.loaded():
            return True
        self._numpy_reads += 1
        return self._numpy_reads > NUMPY_READS

    def ir_raw(self, poses: np.ndarray) -> np.ndarray | None:
        """Noise-free IR readings [N, 8] (float, 0..1023); None when every ray misses."""
        if not self._kernels(poses.shape[0]):
            return NumpySensing.ir_raw(self, poses)
        nearest = np.empty((poses.shape[0], N_SENSORS))
        if self.response is khepera_response:  # the table's np.interp in the kernel too
            sensed = kernels.ir_table(np.ascontiguousarray(poses, float), self._grid,
                                      *self._seg_lists, *self._circ_lists, self._seg,
                                      self._circ, self._ray_rows, RAYS_PER_SENSOR,
                                      KHEPERA_KNOTS_MM, KHEPERA_VALUES, nearest)
            return nearest if sensed else None
        sensed = kernels.ir_nearest(np.ascontiguousarray(poses, float), self._grid,
                                    *self._seg_lists, *self._circ_lists, self._seg,
                                    self._circ, self._ray_rows, RAYS_PER_SENSOR, nearest)
        return self.response(nearest) if sensed else None

    def light_raw(self, poses: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
        """Noise-free ambient light [N, 8] and the distance [N] to the nearest lamp (see
        :meth:`NumpySensing.light_raw`)."""
        n = poses.shape[0]
        if not self._kernels(n):
            return NumpySensing.light_raw(self, poses)
        light, nearest = np.empty((n, N_SENSORS)), np.empty(n)
        if not len(self._lamp_x):
            return None, np.full(n, np.inf)
        lit = kernels.light_law(np.ascontiguousarray(poses, float), self._lamp_rows,
                                self._sensor_rows, LIGHT_START, LIGHT_FLOOR, light, nearest)
        return (light if lit else None), nearest

    def read(self, poses: np.ndarray,
             noise: NoiseRow) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`NumpySensing.read`, the noisy counts by the compiled kernels too (for
        one robot the ten array calls of :func:`ir_counts` and :func:`light_counts` cost
        more than the sensing itself); with the Khepera table, all in one call."""
        shape = (poses.shape[0], N_SENSORS)
        if not self._kernels(shape[0]):
            return NumpySensing.read(self, poses, noise)
        if self.response is khepera_response:  # one call for all of it
            ir, light = np.empty(shape, np.int64), np.empty(shape, np.int64)
            lamp_distance = np.empty(shape[0])
            block = noise.block
            kernels.sense(np.ascontiguousarray(poses, float), *self._sense_args,
                          block.ir_mult, block.ir_background, block.light_mult, noise.k,
                          ir, light, lamp_distance)
            return ir, light, lamp_distance
        raw = self.ir_raw(poses)
        if raw is None:
            ir = noise.blank_ir()
        else:
            ir = np.empty(shape, np.int64)
            kernels.ir_counts(raw, noise.ir_mult, noise.ir_background, ir)
        raw, lamp_distance = self.light_raw(poses)
        if raw is None:
            light = noise.blank_light()
        else:
            light = np.empty(shape, np.int64)
            kernels.light_counts(raw, noise.light_mult, LIGHT_FLOOR, LIGHT_START, light)
        return ir, light, lamp_distance


MAX_GRID_CELLS = 1 << 20  # the compiled broad phase's grid: pitch reach / 8 up to this


def fine_grid(world: WorldArrays, reach: float) -> tuple[np.ndarray, tuple, tuple]:
    """The compiled broad phase: a grid (x0, y0, 1 / pitch, nx, ny) whose cells list, as
    compressed rows (pointers [cells + 1], shape indices ascending), every segment and
    circle that may lie within ``reach`` of a point in the cell (the numpy engine's test,
    on lists instead of a dense cells x shapes table, so that arenas of thousands of
    shapes keep a fine grid). Listing a few shapes too many never changes a reading.

    Made once per geometry and reach, and shared (read-only): an evolution builds a
    batch, and so its grids, for every generation in the same room, and building them in
    Python cost a tenth of a generation."""
    seg = np.ascontiguousarray(world.segments, float)
    circles = np.ascontiguousarray(world.circles, float)
    return _fine_grid(seg.tobytes(), circles.tobytes(), float(reach))


@functools.lru_cache(maxsize=8)  # a few MB each (tens at a million cells)
def _fine_grid(seg_bytes: bytes, circle_bytes: bytes,
               reach: float) -> tuple[np.ndarray, tuple, tuple]:
    seg = np.frombuffer(seg_bytes, float).reshape(-1, 4)
    circles = np.frombuffer(circle_bytes, float).reshape(-1, 3)
    lo = np.minimum(seg[:, :2], seg[:, 2:]) - reach
    hi = np.maximum(seg[:, :2], seg[:, 2:]) + reach
    clo = circles[:, :2] - (circles[:, 2:3] + reach)
    chi = circles[:, :2] + (circles[:, 2:3] + reach)
    x0, y0 = min(lo[:, 0].min(), clo[:, 0].min(initial=np.inf)), \
        min(lo[:, 1].min(), clo[:, 1].min(initial=np.inf))
    x1, y1 = max(hi[:, 0].max(), chi[:, 0].max(initial=-np.inf)), \
        max(hi[:, 1].max(), chi[:, 1].max(initial=-np.inf))
    pitch = max(reach / 8.0, math.sqrt((x1 - x0) * (y1 - y0) / MAX_GRID_CELLS))
    nx, ny = math.ceil((x1 - x0) / pitch), math.ceil((y1 - y0) / pitch)

    def span(a: float, b: float, origin: float, n: int) -> range:
        """Cells over [a, b], one more each side (the kernel's cell of a point on a cell
        boundary may round to the neighbour)."""
        first = min(max(int((a - origin) / pitch) - 1, 0), n - 1)
        return range(first, min(max(int((b - origin) / pitch) + 1, 0), n - 1) + 1)

    def lists(boxes_lo: np.ndarray, boxes_hi: np.ndarray, near) -> tuple:
        cells: list[int] = []
        shapes: list[int] = []
        for k, ((ax, ay), (bx, by)) in enumerate(zip(boxes_lo, boxes_hi, strict=True)):
            for ix in span(ax, bx, x0, nx):
                for iy in span(ay, by, y0, ny):
                    if near(k, ix, iy):
                        cells.append(ix * ny + iy)
                        shapes.append(k)
        order = np.lexsort((shapes, cells))
        ptr = np.zeros(nx * ny + 1, np.intp)
        np.cumsum(np.bincount(np.asarray(cells, np.intp), minlength=nx * ny), out=ptr[1:])
        return ptr, np.asarray(shapes, np.intp)[order]

    def circle_near(k: int, ix: int, iy: int) -> bool:  # centre to cell rectangle
        cx, cy, r = circles[k]
        gx, gy = x0 + pitch * ix, y0 + pitch * iy
        dx, dy = max(gx - cx, cx - (gx + pitch), 0.0), max(gy - cy, cy - (gy + pitch), 0.0)
        return dx * dx + dy * dy <= (r + reach + pitch) ** 2

    grid = np.array([x0, y0, 1.0 / pitch, nx, ny], float)
    segs, circs = lists(lo, hi, lambda k, ix, iy: True), lists(clo, chi, circle_near)
    return _frozen(grid), tuple(map(_frozen, segs)), tuple(map(_frozen, circs))


def _frozen(array: np.ndarray) -> np.ndarray:
    """``array`` on an immutable buffer: read-only, and it cannot be made writable."""
    return np.frombuffer(array.tobytes(), array.dtype).reshape(array.shape)


def _nearest_per_sensor(dist: np.ndarray) -> np.ndarray:
    """Nearest hit [N, 8] of each sensor's 3 rays from ray distances [N, 24]. Two
    elementwise minimums: numpy's reduction over a short last axis (``.min(axis=2)``) costs
    about 10x more for a batch of 100."""
    rays = dist.reshape(-1, N_SENSORS, RAYS_PER_SENSOR)
    nearest = rays[:, :, 0]
    for k in range(1, RAYS_PER_SENSOR):
        nearest = np.minimum(nearest, rays[:, :, k])
    return nearest


def ir_counts(raw: np.ndarray, mult: np.ndarray, background: np.ndarray) -> np.ndarray:
    """Noisy integer IR readings 0..1023 from noise-free ones (background where 0)."""
    ir = np.where(raw > 0.0, raw * mult, background)
    return np.rint(np.minimum(ir, 1023.0)).astype(np.int64)  # never negative


def light_counts(raw: np.ndarray, mult: np.ndarray) -> np.ndarray:
    """Noisy integer light readings 50..500 from noise-free ones."""
    light = np.minimum(np.maximum(raw * mult, LIGHT_FLOOR), LIGHT_START)
    return np.rint(light).astype(np.int64)


def blank_counts(ir_mult: np.ndarray, ir_background: np.ndarray,
                 light_mult: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """What robots that see no obstacle and no lamp read, for any leading shape."""
    return (ir_counts(np.zeros_like(ir_mult), ir_mult, ir_background),
            light_counts(np.full_like(light_mult, LIGHT_START), light_mult))
