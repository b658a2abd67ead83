"""The Khepera I's declared contract: its readings, action limits, facts and geometry keys.

Every number that describes the robot to the rest of cambrain is declared here once; the
core, the propositions, the modules, the arbiters and the rerun scene read them from the
backend's ``spec()``.
"""

from __future__ import annotations

from collections.abc import Iterable

from cambrain.core.metrics import recharged_fact
from cambrain.core.spec import STANDARD_GEOMETRY, Action, BackendSpec, Fact, GeometryKey, Reading

from .ir_models import KHEPERA_RANGE_MM
from .robot import MAX_SPEED, N_SENSORS, SENSOR_POSES_DEG
from .sensing import LIGHT_FLOOR as LIGHT_BRIGHT
from .sensing import LIGHT_START as LIGHT_DARK

IR_MAX = 1023.0  # a 10-bit converter: touching
IR_REACH = KHEPERA_RANGE_MM  # mm: the default IR model sees nothing beyond it


def ir_reading(reach: float = IR_REACH) -> Reading:
    return Reading("ir", (N_SENSORS,), 0.0, IR_MAX, dtype="int64", unit="adc",
                   description="IR proximity, higher = closer (Khepera Simulator 2.0 table)",
                   salient="high", poses=SENSOR_POSES_DEG, reach=reach)


def light_reading() -> Reading:
    return Reading("light", (N_SENSORS,), LIGHT_BRIGHT, LIGHT_DARK, dtype="int64", unit="adc",
                   description="ambient light, lower = brighter", salient="low",
                   poses=SENSOR_POSES_DEG)


#: The Khepera's readings with the simulator's default IR model (``ir_model = "khepera"``).
READINGS = (ir_reading(), light_reading())


def facts(regions: Iterable[str] = (), recharge_region: str | None = None
          ) -> tuple[Fact, ...]:
    """The ``info`` keys of the simulated Khepera, ``in_<region>`` for each arena region;
    ``recharged`` counts visits to ``recharge_region`` (see ``cambrain.core.metrics``)."""
    regions = tuple(regions)
    within = f"in_{recharge_region}" if recharge_region in regions else None
    return (
        Fact("collided", "flag", "1 while the body touches a wall or obstacle, else 0",
             counts="collisions"),
        Fact("distance_to_light", "mm", "to the nearest lamp (1e9 if there is none)"),
        recharged_fact("battery added this step (stopped in the recharge region)", within),
        Fact("speed_left", "mm/s", "left wheel speed actually driven (after clamp, noise)"),
        Fact("speed_right", "mm/s", "right wheel speed actually driven"),
        *(Fact(f"in_{name}", "flag", f"1 while the robot's centre is inside region '{name}'")
          for name in regions),
    )


GEOMETRY = (
    GeometryKey("size", "[width, height] of the arena, mm"),
    STANDARD_GEOMETRY["walls"],
    GeometryKey("obstacles", "list of {box: [x, y, w, h]} or {circle: [x, y, r]}, mm"),
    GeometryKey("obstacle_segments", "[x0, y0, x1, y1] segments of the box obstacles, mm"),
    GeometryKey("obstacle_circles", "[x, y, r] of the round obstacles, mm"),
    GeometryKey("lamps", "list of {at: [x, y], reach: r}, mm"),
    GeometryKey("regions", "name -> {box: [...]} or {circle: [...]}, mm"),
    STANDARD_GEOMETRY["robot_radius"],
    STANDARD_GEOMETRY["wheel_base"],
    GeometryKey("ir_sensors", "[x, y, axis degrees] of each IR sensor (robot frame); "
                              "the same as spec().reading('ir').poses"),
    GeometryKey("ir_rays_per_sensor", "rays cast per IR sensor"),
    GeometryKey("ir_range", "mm beyond which an IR sensor reads 0"),
    GeometryKey("ir_model", "name of the IR response model"),
    GeometryKey("physics", "name of the physics engine (chipmunk or kinematic)"),
)


def khepera_spec(regions: Iterable[str] = (), max_speed: float = MAX_SPEED,
                 ir_reach: float = IR_REACH,
                 facts_: tuple[Fact, ...] | None = None,
                 recharge_region: str | None = None) -> BackendSpec:
    """The spec of a Khepera with these arena regions (the battery's ``recharge_region``
    among them), speed limit and IR reach."""
    return BackendSpec(readings=(ir_reading(ir_reach), light_reading()),
                       action=Action(max_speed),
                       facts=facts(regions, recharge_region) if facts_ is None else facts_,
                       geometry=GEOMETRY)
