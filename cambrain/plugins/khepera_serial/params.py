"""The parameter schema of backend kind ``khepera-serial`` (``docs/real-robot.md``)."""

from __future__ import annotations

from typing import Literal

from cambrain.core import Params
from cambrain.core.validation import Flag, Integer, Number, Text, one_of

from .backend import (
    BATTERY_SOURCES,
    BAUD_RATES,
    KHEPERA_MAX_SPEED,
    POSE_SOURCES,
    REGION_SOURCES,
)
from .protocol import KHEPERA_SPEED_UNIT


class KheperaSerialParams(Params):
    """A Khepera (or the emulator) over a serial link; ``arena``, ``robot``, ``dt`` come
    from the core. The port itself is checked by the backend (a path or a pyserial URL)."""

    port: Text = ""
    baud: Literal[BAUD_RATES] = 9600  # type: ignore[valid-type]
    timeout: Number(0.01, 60.0, description="s per reply") = 0.5
    retries: Integer(0, 50) = 2
    max_speed: Number(KHEPERA_SPEED_UNIT, 127 * 8.0, description="mm/s") = KHEPERA_MAX_SPEED
    wheel_base: Number(1.0, 1000.0, description="mm") = 53.0
    pose: one_of(*POSE_SOURCES) = "odometry"
    regions: one_of(*REGION_SOURCES) = "pose"
    battery: one_of(*BATTERY_SOURCES) = "steps"
    realtime: Flag = True
    light_reach: Number(1.0, 1e6, description="mm") | None = None
    light_region_radius: Number(0.0, 1e6, description="mm") | None = None
    reconnect_wait: Number(0.0, 10.0, description="s") = 0.2
