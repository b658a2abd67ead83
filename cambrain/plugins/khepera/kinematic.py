"""Kinematic physics: N differential-drive robots moved and pushed out of walls in one
compiled loop (``physics = "kinematic"``; chipmunk, :mod:`.physics`, stays the default).

What chipmunk computes for a Khepera is kinematic already: the drive joints pull the
robot's velocity toward the command (within their force limits), the contacts are
frictionless (the robot's shape has friction 0, and chipmunk multiplies the two), so a
contact only removes the velocity's component into the wall, and a frictionless contact
exerts no torque on a circle, so the heading turns as commanded. This engine does that
directly: each substep moves the robot by the velocity of the substep before (chipmunk's
integrator moves a body before its solver sets the new velocity), pulls the velocity
toward the command within the same limits, and pushes the robot's centre out of every
wall, box edge and disc it overlaps, along the contact normal (from the nearest point), a
few passes for corners; a robot wedged in a gap narrower than itself, where the passes do
not settle, stays where it was. Sliding along a wall and turning in a corner come out as
in chipmunk; what differs is the contact itself: chipmunk lets a robot sink 0.1-0.9 mm
into a wall before its solver pushes back (and squeeze into a gap narrower than itself),
this one stops it at the surface. So trajectories agree with chipmunk's to rounding in
free space, at any speed, and to under a millimetre per contact, but not bit for bit: a
run with ``physics = "kinematic"`` is another version of the task (``docs/khepera.md``),
offered because its physics costs about 3 % (free driving) to 15 % (pressed into walls)
of chipmunk's per robot-step (``docs/performance.md``).

One kernel call steps every robot of a batch through all substeps; a single robot takes
the same kernel on one row, so robot i of a batch equals a single robot with its inputs.
Robots never collide with each other, as in the chipmunk engine.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk

from cambrain.core.jit import kernel

from .params import MAX_TRAVEL_PER_SUBSTEP
from .physics import DRIVE_MAX_FORCE, ROBOT_MASS, TURN_MAX_TORQUE
from .robot import ROBOT_RADIUS
from .sensing import fine_grid
from .world import WorldArrays

#: a robot that touched a surface in the substep before still touches it while it stays
#: within this distance (mm): after a push it sits on the surface to rounding, and
#: chipmunk keeps such a contact (it leaves a robot pressed into a wall a little inside)
CONTACT_TOLERANCE = 1e-6
#: a robot is pushed out of a surface it overlaps by more than this (mm), and a contact
#: begins only so (a robot placed exactly on a wall, at rest, touches nothing, as in
#: chipmunk): the push leaves it on the surface to rounding, and a rounding error must not
#: count as a push (each would cost one more pass)
PUSH_TOLERANCE = 1e-9
#: passes of push-out per substep; a pass that pushes nothing ends them (one pushes and
#: one confirms at a wall, two or three in a corner). A robot driven into a gap narrower
#: than itself (a box corner 50 mm from a wall in arenas/training/passages.toml) is pushed
#: to and fro and would converge slowly; when the last pass still pushed, the substep's
#: move is undone instead, so that no robot ever overlaps a surface or squeezes through.
PUSH_PASSES = 4
#: the drive's limits, chipmunk's (:mod:`.physics`): its joints change the robot's velocity
#: by at most force x h / mass and its turn rate by torque x h / moment in a substep of h s
#: (250 mm/s and 9.9 rad/s at the default 8 substeps of 12.5 ms: more than any change of
#: command at 80 mm/s, but not at several hundred)
MAX_ACCELERATION = DRIVE_MAX_FORCE / ROBOT_MASS
MAX_SPIN_UP = TURN_MAX_TORQUE / pymunk.moment_for_circle(ROBOT_MASS, 0.0, ROBOT_RADIUS)


@kernel
def push_out(x: float, y: float, dx: float, dy: float, reach: float, push2: float,
             touch2: float, was: bool) -> tuple[float, float, bool, bool]:
    """A robot at (x, y), (dx, dy) from the nearest point of a shape it must keep
    ``reach`` from (its radius, plus a disc's): (x, y) pushed out to ``reach`` if it is
    inside ``push2`` (reach less the push tolerance, squared), whether it was pushed, and
    whether it touches (pushed, or within ``touch2`` while it ``was`` touching)."""
    d2 = dx * dx + dy * dy
    if d2 < push2 and d2 > 0.0:
        out = reach / math.sqrt(d2) - 1.0
        return x + dx * out, y + dy * out, True, True
    return x, y, False, was and d2 <= touch2


@kernel
def drive_steps(state: np.ndarray, wheels: np.ndarray, dt: float, wheel_base: float,
                substeps: int, radius: float, grid: np.ndarray, seg_ptr: np.ndarray,
                seg_idx: np.ndarray, circ_ptr: np.ndarray, circ_idx: np.ndarray,
                seg: np.ndarray, circ: np.ndarray, collided: np.ndarray) -> None:
    """Drive every robot of ``state [N, 7]`` (updated in place: x, y, raw heading,
    touching 0/1, and the velocity it moves at, vx, vy, w) with ``wheels [N, 2]`` (mm/s)
    for ``dt`` in ``substeps``; ``collided [N]`` is set to whether it touched a surface at
    the start or during the step.

    The commanded velocity is the exact chord of the arc driven at constant (v, w), along
    the mid-step heading (as the chipmunk engine sets its control bodies). chipmunk moves
    a body by the velocity its solver found in the substep before, and its drive joints
    pull that velocity toward the command within their force limits, so the first substep
    of a step still goes at the last step's velocity; so does this one. ``grid`` and the
    compressed lists are :func:`.sensing.fine_grid`'s, for a reach that covers a robot's
    radius and a substep's travel; ``seg`` rows are (x1, y1, x2 - x1, y2 - y1,
    1 / length^2), ``circ`` (x, y, r)."""
    x0, y0, inv_pitch = grid[0], grid[1], grid[2]
    nx, ny = int(grid[3]), int(grid[4])
    h = dt / substeps
    dv_max, dw_max = MAX_ACCELERATION * h, MAX_SPIN_UP * h
    touch2 = (radius + CONTACT_TOLERANCE) ** 2
    push2 = (radius - PUSH_TOLERANCE) ** 2
    for i in range(state.shape[0]):
        left, right = wheels[i, 0], wheels[i, 1]
        v = 0.5 * (left + right)
        w = (right - left) * (1.0 / wheel_base)
        half = w * (0.5 * dt)
        chord = v * (math.sin(half) / half) if half != 0.0 else v
        mid = state[i, 2] + half
        vx, vy = chord * math.cos(mid), chord * math.sin(mid)
        x, y, heading = state[i, 0], state[i, 1], state[i, 2]
        ux, uy, turn = state[i, 4], state[i, 5], state[i, 6]
        touching = state[i, 3] != 0.0
        hit = touching
        for _ in range(substeps):
            was, px, py = touching, x, y
            x += ux * h
            y += uy * h
            heading += turn * h
            ax, ay = vx - ux, vy - uy  # the drive's pull, within its limits
            pull = math.sqrt(ax * ax + ay * ay)
            if pull > dv_max:
                ux, uy = ux + ax * (dv_max / pull), uy + ay * (dv_max / pull)
            else:
                ux, uy = vx, vy
            if abs(w - turn) > dw_max:
                turn += dw_max if w > turn else -dw_max
            else:
                turn = w
            ix = min(max(int((x - x0) * inv_pitch), 0), nx - 1)
            iy = min(max(int((y - y0) * inv_pitch), 0), ny - 1)
            c = ix * ny + iy
            touching = pushed = False
            for _ in range(PUSH_PASSES):
                pushed = False
                for e in range(seg_ptr[c], seg_ptr[c + 1]):
                    j = seg_idx[e]
                    ax, ay, ex, ey = seg[j, 0], seg[j, 1], seg[j, 2], seg[j, 3]
                    t = min(max(((x - ax) * ex + (y - ay) * ey) * seg[j, 4], 0.0), 1.0)
                    dx, dy = x - (ax + t * ex), y - (ay + t * ey)
                    x, y, push, touch = push_out(x, y, dx, dy, radius, push2, touch2, was)
                    pushed, touching = pushed or push, touching or touch
                for e in range(circ_ptr[c], circ_ptr[c + 1]):
                    j = circ_idx[e]
                    dx, dy = x - circ[j, 0], y - circ[j, 1]
                    reach = radius + circ[j, 2]
                    x, y, push, touch = push_out(x, y, dx, dy, reach,
                                                 (reach - PUSH_TOLERANCE) ** 2,
                                                 (reach + CONTACT_TOLERANCE) ** 2, was)
                    pushed, touching = pushed or push, touching or touch
                if not pushed:
                    break
            if pushed:  # wedged: the passes did not converge, so the move is undone
                x, y = px, py
            hit = hit or touching
        state[i, 0], state[i, 1], state[i, 2] = x, y, heading
        state[i, 3] = 1.0 if touching else 0.0
        state[i, 4], state[i, 5], state[i, 6] = ux, uy, turn
        collided[i] = hit


class KinematicWorld:
    """N robots in the static arena, moved by :func:`drive_steps`; the interface of the
    chipmunk engine's ``DriveWorld`` (``reset``, ``reset_some``, ``step``, ``step_one``,
    ``poses`` with the raw heading)."""

    def __init__(self, world: WorldArrays, n: int, dt: float, wheel_base: float,
                 substeps: int) -> None:
        self.world, self.n, self.dt = world, n, dt
        self.wheel_base, self.substeps = wheel_base, substeps
        grid, segs, circs = fine_grid(world, ROBOT_RADIUS + MAX_TRAVEL_PER_SUBSTEP + 1.0)
        ends = np.asarray(world.segments, float).reshape(-1, 4)
        span = ends[:, 2:] - ends[:, :2]  # of length > 0 (the sensing refuses others)
        seg = np.column_stack([ends[:, :2], span, 1.0 / (span * span).sum(axis=1)])
        self._args = (float(dt), float(wheel_base), int(substeps), ROBOT_RADIUS, grid,
                      *segs, *circs, seg, np.ascontiguousarray(world.circles, float))
        self._state = np.zeros((n, 7))
        self._wheels = np.zeros((n, 2))
        self._collided = np.zeros(n, bool)
        self.poses = np.zeros((n, 3))

    def reset(self, starts: np.ndarray) -> np.ndarray:
        """Place the robots at ``starts`` [N, 3] (x, y, heading) at rest; returns poses."""
        self._state[:, :3] = starts
        self._state[:, 3:] = 0.0
        self.poses = self._state[:, :3].copy()
        return self.poses

    def reset_some(self, robots: np.ndarray, starts: np.ndarray) -> np.ndarray:
        """Put ``robots`` (indices) back at ``starts[i]``, at rest and touching nothing, as
        a fresh robot starts (the state is all there is); returns all poses."""
        self._state[robots, :3] = starts[robots]
        self._state[robots, 3:] = 0.0
        self.poses = self._state[:, :3].copy()
        return self.poses

    def step(self, wheels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Drive with wheel speeds [N, 2] (mm/s) for one control step.

        Returns (poses [N, 3] with raw heading, collided [N] bool), fresh arrays."""
        drive_steps(self._state, np.ascontiguousarray(wheels, float), *self._args,
                    self._collided)
        self.poses = self._state[:, :3].copy()
        return self.poses, self._collided.copy()

    def step_one(self, left: float, right: float) -> tuple[float, float, float, bool]:
        """:meth:`step` of a single robot (``n == 1``) in floats: (x, y, raw heading,
        collided). ``poses`` is left stale until :meth:`step`."""
        wheels, state = self._wheels, self._state
        wheels[0, 0], wheels[0, 1] = left, right
        drive_steps(state, wheels, *self._args, self._collided)
        return state.item(0, 0), state.item(0, 1), state.item(0, 2), self._collided.item(0)
