"""Rigid-body physics of N differential-drive robots in one pymunk Space.

Each robot is a dynamic circle dragged by a kinematic control body through a force-limited
pivot joint (linear drive) and gear joint (turning), the pymunk "tank" pattern: the wheels
set the control body's velocity, and contacts with walls (hard constraints) win over the
limited drive forces, so a robot can push against a wall but never pass through it.
Robots share the space but never collide with each other (ShapeFilter categories), so a
batch is N independent simulations.

Per step: one batched read and one batched write of all body velocities
(``pymunk.batch``), ``substeps`` calls of chipmunk's step; no Python loop over robots.
A single robot uses plain body attributes and ``math`` instead, which is several times
cheaper than the batch buffers and 1-element arrays, and gives the same doubles (the same
IEEE operations; numpy's float64 sin/cos are the C library's, as ``math``'s are; the
batch-equals-single tests check this).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pymunk
import pymunk.batch as pb

from .robot import ROBOT_RADIUS
from .world import WorldArrays

ROBOT_CATEGORY = 0b10
ROBOT_COLLISION_TYPE = 1
ROBOT_MASS = 1.0
# The drive's limits: a substep of h s changes the robot's velocity by at most
# DRIVE_MAX_FORCE x h / mass and its turn rate by TURN_MAX_TORQUE x h / moment: 250 mm/s
# and 9.9 rad/s at the default 8 substeps of 12.5 ms, more than any change of command at
# 80 mm/s; at several hundred mm/s a robot takes a few substeps to reach a new command.
DRIVE_MAX_FORCE = 2.0e4
TURN_MAX_TORQUE = 3.0e5
WALL_FRICTION = 0.1  # low: a robot pressed against a wall can still turn and slide

_READ = pb.BodyFields.ANGLE | pb.BodyFields.POSITION | pb.BodyFields.VELOCITY \
    | pb.BodyFields.ANGULAR_VELOCITY
_WRITE = pb.BodyFields.VELOCITY | pb.BodyFields.ANGULAR_VELOCITY


class _OneRobot:
    """Chipmunk's body accessors for the single-robot path, without pymunk's property
    wrappers (type checks and a Vec2d per read: a third of the path's cost); the same
    doubles. Falls back to the properties if a pymunk version lacks these internals."""

    def __init__(self, body: pymunk.Body, control: pymunk.Body) -> None:
        try:
            from pymunk._chipmunk import lib

            self._body, self._control = body._body, control._body
        except (ImportError, AttributeError):  # pragma: no cover - other pymunk versions
            self.pose = lambda: (*body.position, body.angle)
            self.drive = lambda vx, vy, w: (setattr(control, "velocity", (vx, vy)),
                                            setattr(control, "angular_velocity", w))
            return
        self._position, self._angle = lib.cpBodyGetPosition, lib.cpBodyGetAngle
        self._velocity, self._spin = lib.cpBodySetVelocity, lib.cpBodySetAngularVelocity

    def pose(self) -> tuple[float, float, float]:
        p = self._position(self._body)
        return p.x, p.y, self._angle(self._body)

    def drive(self, vx: float, vy: float, w: float) -> None:
        self._velocity(self._control, (vx, vy))
        self._spin(self._control, w)


def _drive_joints(control: pymunk.Body, body: pymunk.Body) -> tuple[pymunk.Constraint, ...]:
    """The joints by which a robot's kinematic control body drives it (pivot, then gear)."""
    pivot = pymunk.PivotJoint(control, body, (0, 0), (0, 0))
    pivot.max_bias, pivot.max_force = 0.0, DRIVE_MAX_FORCE
    gear = pymunk.GearJoint(control, body, 0.0, 1.0)
    gear.max_bias, gear.max_force = 0.0, TURN_MAX_TORQUE
    return pivot, gear


def _substepper(space: pymunk.Space, substeps: int, h: float) -> Callable[[], None]:
    """``substeps`` chipmunk steps of ``h`` in one call, without pymunk's Python bookkeeping
    around chipmunk's ``cpSpaceStep`` (locking, deferred adds/removes, post-step callbacks,
    mass checks: about 0.4 us of the 1.3 us a substep costs). Safe here because nothing is
    added to or removed from the space during a step (:meth:`DriveWorld.reset_some` does
    it between steps), and the contact callbacks only update counters. Falls back to
    ``space.step`` if a pymunk version lacks these internals."""
    try:
        from pymunk._chipmunk import lib
        handle, cp_step = space._space, lib.cpSpaceStep
    except (ImportError, AttributeError):  # pragma: no cover - other pymunk versions
        step = space.step

        def run() -> None:
            for _ in range(substeps):
                step(h)
        return run

    def run() -> None:
        for _ in range(substeps):
            cp_step(handle, h)
    return run


class DriveWorld:
    """The pymunk space: static arena plus N robots. Rebuilt from scratch on every reset,
    so that a reset leaves no trace of the previous episode (determinism)."""

    def __init__(self, world: WorldArrays, n: int, dt: float, wheel_base: float,
                 substeps: int) -> None:
        self.world, self.n, self.dt = world, n, dt
        self.wheel_base, self.substeps = wheel_base, substeps
        self.space: pymunk.Space | None = None
        self.poses = np.zeros((n, 3))

    # -- construction -------------------------------------------------------------------
    def reset(self, starts: np.ndarray) -> np.ndarray:
        """Place the robots at ``starts`` [N, 3] (x, y, heading) at rest; returns poses."""
        space = pymunk.Space()
        space.iterations = 10
        self._add_arena(space)
        self.robots: list[pymunk.Body] = []
        self.controls: list[pymunk.Body] = []
        self._joints: list[tuple[pymunk.Constraint, ...]] = []  # each robot's drive, in use
        moment = pymunk.moment_for_circle(ROBOT_MASS, 0.0, ROBOT_RADIUS)
        robot_filter = pymunk.ShapeFilter(categories=ROBOT_CATEGORY,
                                          mask=pymunk.ShapeFilter.ALL_MASKS() ^ ROBOT_CATEGORY)
        for i, (x, y, heading) in enumerate(np.asarray(starts, float)):
            control = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            control.position = (x, y)
            body = pymunk.Body(ROBOT_MASS, moment)
            body.position, body.angle = (x, y), heading
            shape = pymunk.Circle(body, ROBOT_RADIUS)
            shape.filter = robot_filter
            shape.friction = 0.0
            shape.elasticity = 0.0
            shape.collision_type = ROBOT_COLLISION_TYPE
            shape.robot_index = i
            joints = _drive_joints(control, body)
            space.add(control, body, shape, *joints)
            self.robots.append(body)
            self.controls.append(control)
            self._joints.append(joints)
        self.touching = np.zeros(self.n, np.int64)
        self.began = np.zeros(self.n, bool)
        space.on_collision(ROBOT_COLLISION_TYPE, None,
                           begin=self._on_begin, separate=self._on_separate)
        self.space = space
        space.step(0.0)  # once through pymunk for its mass checks (chipmunk: a no-op)
        self._substeps = _substepper(space, self.substeps, self.dt / self.substeps)
        self._one = _OneRobot(self.robots[0], self.controls[0]) if self.n == 1 else None
        self._read_buf = pb.Buffer()
        self._layout = pb.get_body_layout(_READ)
        n_bodies = self._check_order()
        # one record per body in native order, trailing static bodies included (kept at 0)
        self._write = np.zeros((n_bodies, 3))
        self._write_buf = pb.Buffer()
        self._write_buf.set_float_buf(self._write)
        self._ctrl = self._write[0:2 * self.n:2]
        self._robot_vel = self._write[1:2 * self.n:2]
        self._read()
        return self.poses

    def reset_some(self, robots: np.ndarray, starts: np.ndarray) -> np.ndarray:
        """Put ``robots`` (indices) back at ``starts[i]`` (x, y, heading), at rest, in the
        state a freshly built space gives them, while the others go on; returns all poses.

        A vector environment resets a robot whose episode ended while the others go on,
        so the space cannot be rebuilt (that would drop the others' contacts). The robot's
        shape is taken out of the space and put back, which drops its contacts (chipmunk
        calls their separate callbacks, so the touch counts fall) and their cached
        impulses, which would otherwise warm-start a new contact with the same wall; its
        drive joints are replaced by new ones, whose accumulated impulses (chipmunk
        warm-starts joints too) are 0 as a new robot's are (in the tests the solver ends
        at the same velocities either way, as the drive is far from its force limits; a
        saturated drive would not); its body and control body are placed at the start with
        no velocity, the control body at angle 0 as a new one is, and the body's bias
        velocity (the push out of a wall that chipmunk's solver leaves for the next
        position update, not exposed by pymunk) is spent by a position update of 0 s,
        which leaves the pose as it is and zeroes the bias. Robots never touch each other,
        so nothing else in the space refers to it. Bodies stay, so their native order (the
        batched reads' and writes') does not change. ``tests/test_batched_khepera.py``
        checks a reset robot against a fresh single one, bit for bit, after it left a wall
        contact behind (without the bias step it is off by microns)."""
        space = self.space
        for i in robots.tolist():
            body, control = self.robots[i], self.controls[i]
            shapes = list(body.shapes)
            space.remove(*shapes, *self._joints[i])
            x, y, heading = starts[i].tolist()
            for b, angle in ((body, heading), (control, 0.0)):
                b.position, b.angle = (x, y), angle
                b.velocity, b.angular_velocity = (0.0, 0.0), 0.0
            body.force, body.torque = (0.0, 0.0), 0.0
            pymunk.Body.update_position(body, 0.0)  # p + (v + v_bias) * 0 = p; v_bias = 0
            self._joints[i] = _drive_joints(control, body)
            space.add(*shapes, *self._joints[i])
            self.touching[i] = 0
        self._read()  # poses, and the robots' velocities written back at the next step
        return self.poses

    def _add_arena(self, space: pymunk.Space) -> None:
        static = space.static_body
        shapes: list[pymunk.Shape] = [pymunk.Segment(static, (x1, y1), (x2, y2), 0.0)
                                      for x1, y1, x2, y2 in self.world.walls]
        for x0, y0, x1, y1 in self.world.boxes:
            shapes.append(pymunk.Poly(static, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]))
        for x, y, r in self.world.circles:
            shapes.append(pymunk.Circle(static, r, (x, y)))
        for s in shapes:
            s.friction, s.elasticity = WALL_FRICTION, 0.0
        space.add(*shapes)

    def _check_order(self) -> int:
        """Batched reads/writes follow native body order: control_i, robot_i, ..., then the
        static body. Returns the number of bodies the batched iterators visit."""
        buf = pb.Buffer()
        pb.get_space_bodies(self.space, pb.BodyFields.BODY_ID, buf)
        ids = list(memoryview(buf.int_buf()).cast("P"))
        expected = []
        for body, control in zip(self.robots, self.controls, strict=True):
            expected += [control.id, body.id]
        statics = {b.id for b in (self.space.static_body,)}
        if ids[:len(expected)] != expected or not statics.issuperset(ids[len(expected):]):
            raise RuntimeError("unexpected pymunk body order; batched access would be wrong")
        return len(ids)

    # -- contacts -----------------------------------------------------------------------
    def _on_begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        for shape in arbiter.shapes:
            i = getattr(shape, "robot_index", None)
            if i is not None:
                self.touching[i] += 1
                self.began[i] = True

    def _on_separate(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        # Also called for the open contacts of a discarded space when the garbage collector
        # frees it, at an arbitrary later time: those must not touch the current counters.
        if space is not self.space:
            return
        for shape in arbiter.shapes:
            i = getattr(shape, "robot_index", None)
            if i is not None:
                self.touching[i] -= 1

    # -- stepping -----------------------------------------------------------------------
    def _read(self) -> None:
        """Refresh ``poses`` [N, 3] (a fresh array) from the space."""
        if self._one is not None:
            self.poses = np.array([self._one.pose()])
            self._heading = self.poses[0, 2].item()
            return
        self._read_buf.clear()
        pb.get_space_bodies(self.space, _READ, self._read_buf)
        rec = np.frombuffer(self._read_buf.float_buf(), dtype=np.float64).reshape(-1, 6)
        robots = rec[1:2 * self.n:2]  # [angle, x, y, vx, vy, w]
        poses = np.empty((self.n, 3))
        poses[:, 0:2], poses[:, 2] = robots[:, 1:3], robots[:, 0]
        self.poses = poses
        # robots' own velocities are written back unchanged: only the control bodies move
        self._robot_vel[:] = robots[:, 3:6]

    def _drive(self, wheels: np.ndarray) -> None:
        """Set every control body's velocity for wheel speeds [N, 2] (mm/s): the exact chord
        of the arc driven at constant (v, w), along the mid-step heading."""
        if self.n == 1:
            self._drive_one(*wheels[0].tolist())
            return
        v = 0.5 * (wheels[:, 0] + wheels[:, 1])
        w = (wheels[:, 1] - wheels[:, 0]) * (1.0 / self.wheel_base)
        half = w * (0.5 * self.dt)
        zero = half == 0.0
        chord = v * ((np.sin(half) + zero) / (half + zero))  # v * sin(h) / h, v at h = 0
        mid = self.poses[:, 2] + half
        ctrl = self._ctrl
        ctrl[:, 0] = chord * np.cos(mid)
        ctrl[:, 1] = chord * np.sin(mid)
        ctrl[:, 2] = w
        pb.set_space_bodies(self.space, _WRITE, self._write_buf)

    def _drive_one(self, left: float, right: float) -> None:
        """:meth:`_drive` of a single robot, in floats (the same IEEE operations)."""
        v = 0.5 * (left + right)
        w = (right - left) * (1.0 / self.wheel_base)
        half = w * (0.5 * self.dt)
        chord = v * (math.sin(half) / half) if half != 0.0 else v
        mid = self._heading + half
        self._one.drive(chord * math.cos(mid), chord * math.sin(mid), w)

    def step_one(self, left: float, right: float) -> tuple[float, float, float, bool]:
        """:meth:`step` of a single robot (``n == 1``) in floats, without the arrays:
        (x, y, raw heading, collided). ``poses`` is left stale until :meth:`step`."""
        self._drive_one(left, right)
        touching = self.touching[0] > 0
        began = self.began
        began[0] = touching
        self._substeps()
        x, y, heading = self._one.pose()
        self._heading = heading
        return x, y, heading, bool(began[0])

    def step(self, wheels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Drive with wheel speeds [N, 2] (mm/s) for one control step.

        Returns (poses [N, 3] with raw heading, collided [N] bool).
        """
        if self._one is not None:
            x, y, heading, collided = self.step_one(*wheels[0].tolist())
            self.poses = np.array([[x, y, heading]])
            return self.poses, np.array([collided])
        self._drive(wheels)
        # collided = touching at the start, or a contact began during the step (a contact
        # still open at the end either began during the step or was open at the start)
        np.greater(self.touching, 0, out=self.began)
        self._substeps()
        collided = self.began.copy()
        self._read()
        return self.poses, collided
