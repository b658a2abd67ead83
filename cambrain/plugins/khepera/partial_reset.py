"""Put some robots of a running :class:`~.physics.DriveWorld` back at a start, at rest.

A vector environment resets a robot whose episode ended while the others go on, so the
space cannot be rebuilt (that would drop the others' contacts). Each robot to reset is
moved instead, and left in the state a freshly built space gives it: its shape is taken
out of the space and put back, which drops its contacts (chipmunk calls their separate
callbacks, so the touch counts fall) and their cached impulses, which would otherwise
warm-start a new contact with the same wall; its drive joints are replaced by new ones,
whose accumulated impulses (chipmunk warm-starts joints too) are 0 as a new robot's are
(in the tests the solver ends at the same velocities either way, as the drive is far from
its force limits; a saturated drive would not);
its body and its control body are placed at the start with no velocity, the control body
at angle 0 as a new one is, and the body's bias velocity (the push out of a wall that
chipmunk's solver leaves for the next position update, not exposed by pymunk) is spent by
a position update of 0 s, which leaves the pose as it is and zeroes the bias. The robots
never touch each other, so nothing else in the space refers to it.
``tests/test_batched_khepera.py`` checks a reset robot against a fresh single one, bit for
bit, after it left a wall contact behind (without the bias step it is off by microns).
"""

from __future__ import annotations

import numpy as np
import pymunk

from .physics import DriveWorld


def _fresh(joint: pymunk.Constraint) -> pymunk.Constraint:
    """A new joint like ``joint`` (the drive's pivot or gear), with no impulse cached."""
    if isinstance(joint, pymunk.PivotJoint):
        new = pymunk.PivotJoint(joint.a, joint.b, joint.anchor_a, joint.anchor_b)
    elif isinstance(joint, pymunk.GearJoint):
        new = pymunk.GearJoint(joint.a, joint.b, joint.phase, joint.ratio)
    else:  # pragma: no cover - the drive has only these two
        raise TypeError(f"cannot renew a {type(joint).__name__}")
    new.max_bias, new.max_force = joint.max_bias, joint.max_force
    new.error_bias, new.collide_bodies = joint.error_bias, joint.collide_bodies
    return new


def place(physics: DriveWorld, robots: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Reset ``robots`` (indices) to ``starts[i]`` (x, y, heading); returns all poses [N, 3]."""
    space = physics.space
    for i in robots.tolist():
        body, control = physics.robots[i], physics.controls[i]
        shapes = list(body.shapes)
        # pymunk's Body.constraints still lists joints removed from the space, so the
        # joints in use are kept on the body once replaced
        joints = getattr(body, "drive_joints", None) or \
            sorted(body.constraints, key=lambda j: isinstance(j, pymunk.GearJoint))
        space.remove(*shapes, *joints)
        x, y, heading = starts[i].tolist()
        for b, angle in ((body, heading), (control, 0.0)):
            b.position, b.angle = (x, y), angle
            b.velocity, b.angular_velocity = (0.0, 0.0), 0.0
        body.force, body.torque = (0.0, 0.0), 0.0
        pymunk.Body.update_position(body, 0.0)  # p + (v + v_bias) * 0 = p; v_bias = 0
        body.drive_joints = [_fresh(j) for j in joints]
        space.add(*shapes, *body.drive_joints)
        physics.touching[i] = 0
    physics._read()  # poses, and the robots' velocities written back at the next step
    return physics.poses
