"""The static 2-D scene: the arena, its regions and lamps, and the robot's sensor layout.

The robot is drawn from what its backend declares: its body radius from ``geometry()``
(``robot_radius``), its sensors from ``spec().readings`` (every reading with ``poses`` and
a ``reach`` is a ring of range sensors, drawn as rays); nothing here knows a robot.

The rerun 2-D view is y-down while the arena is y-up, so every y coordinate is negated
here, in one place.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import attrs
import numpy as np
import rerun as rr

from cambrain.core import Arena, BackendSpec, Box, Circle, Reading

#: The body's radius when the backend's ``geometry()`` has no ``robot_radius``: a dot.
DEFAULT_RADIUS = 10.0  # mm

WALL_COLOR = (200, 200, 200, 255)
OBSTACLE_COLOR = (170, 90, 40, 255)
LAMP_COLOR = (255, 215, 0, 255)
REGION_COLOR = (60, 180, 75, 255)
REGION_FILL = (60, 180, 75, 70)
ROBOT_COLOR = (30, 144, 255, 255)
TRAJECTORY_COLOR = (240, 240, 240, 200)


def flip(xy: Any) -> np.ndarray:
    """Arena (y-up) -> view (y-down) coordinates; works on any [..., 2] array."""
    out = np.array(xy, dtype=np.float32)
    out[..., 1] *= -1.0
    return out


def circle_outline(c: Circle, segments: int = 64) -> np.ndarray:
    a = np.linspace(0.0, 2.0 * math.pi, segments + 1)
    return flip(np.stack([c.x + c.radius * np.cos(a), c.y + c.radius * np.sin(a)], axis=1))


def box_outline(b: Box) -> np.ndarray:
    x0, y0, x1, y1 = b.x, b.y, b.x + b.width, b.y + b.height
    return flip([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])


def shape_outline(shape: Box | Circle) -> np.ndarray:
    return box_outline(shape) if isinstance(shape, Box) else circle_outline(shape)


@attrs.frozen(eq=False)
class Rays:
    """A declared reading drawn as rays: ``poses`` [n, 3] x, y (mm), axis (rad), robot frame."""

    reading: Reading
    poses: np.ndarray
    length: float


@attrs.frozen(eq=False)
class Body:
    """What the view needs of the robot: its radius and its rays (one set per reading)."""

    radius: float
    rays: tuple[Rays, ...]

    @classmethod
    def from_spec(cls, spec: BackendSpec, geometry: Mapping[str, Any]) -> Body:
        """The radius from ``geometry()["robot_radius"]``; rays for every reading that
        declares sensor ``poses`` (degrees) and a ``reach`` (mm)."""
        rays = []
        for r in spec.readings:
            if r.poses is None or r.reach is None or len(r.shape) != 1:
                continue
            arr = np.array(r.poses, dtype=float)
            arr[:, 2] = np.radians(arr[:, 2])
            rays.append(Rays(r, arr, float(r.reach)))
        return cls(float(geometry.get("robot_radius", DEFAULT_RADIUS)), tuple(rays))


def log_arena(rec: rr.RecordingStream, arena: Arena, geometry: Mapping[str, Any]) -> None:
    """Log walls, obstacles, lamps and regions once, as static data. Walls are the backend's
    ``geometry()["walls"]`` segments ([x0, y0, x1, y1]) if it has them, else the border."""
    walls = geometry.get("walls")
    strips = (flip(np.asarray(walls, dtype=float).reshape(-1, 2, 2)) if walls
              else [box_outline(Box(0.0, 0.0, arena.width, arena.height))])
    rec.log("world/arena/walls", rr.LineStrips2D(strips, colors=WALL_COLOR, radii=4.0,
                                                 draw_order=10.0), static=True)
    boxes = [o for o in arena.obstacles if isinstance(o, Box)]
    discs = [o for o in arena.obstacles if isinstance(o, Circle)]
    # Filled shapes read better than outlines; boxes and discs are two archetypes on one entity.
    if boxes:
        rec.log("world/arena/obstacles", rr.Boxes2D(
            mins=flip([[b.x, b.y + b.height] for b in boxes]),
            sizes=[[b.width, b.height] for b in boxes], colors=OBSTACLE_COLOR, radii=3.0,
            draw_order=20.0), static=True)
    if discs:
        rec.log("world/arena/obstacles", rr.Points2D(
            flip([[c.x, c.y] for c in discs]), radii=[c.radius for c in discs],
            colors=OBSTACLE_COLOR, draw_order=20.0), static=True)
    if not arena.obstacles:
        rec.log("world/arena/obstacles", rr.Points2D(np.zeros((0, 2))), static=True)
    if arena.lamps:
        rec.log("world/arena/lamps", rr.Points2D(
            flip([[lamp.x, lamp.y] for lamp in arena.lamps]), radii=12.0, colors=LAMP_COLOR,
            labels=[f"lamp (reach {lamp.reach:g} mm)" for lamp in arena.lamps],
            show_labels=False, draw_order=40.0), static=True)
    else:
        rec.log("world/arena/lamps", rr.Points2D(np.zeros((0, 2))), static=True)
    for name, shape in arena.regions.items():
        path = f"world/arena/regions/{name}"
        rec.log(path, rr.LineStrips2D([shape_outline(shape)], colors=REGION_COLOR, radii=2.5,
                                      labels=[name], show_labels=True, draw_order=5.0),
                static=True)
        if isinstance(shape, Circle):
            rec.log(path, rr.Points2D(flip([[shape.x, shape.y]]), radii=shape.radius,
                                      colors=REGION_FILL, draw_order=1.0), static=True)
        else:
            rec.log(path, rr.Boxes2D(mins=flip([[shape.x, shape.y + shape.height]]),
                                     sizes=[[shape.width, shape.height]], colors=REGION_FILL,
                                     draw_order=1.0), static=True)
