"""Draw docs/khepera.md's pictures from the Khepera plugin's own code (no copied numbers).

``python docs/images/make_sensor_pictures.py [OUTDIR]`` writes ``khepera-sensors.png`` (the
body and sensor layout of ``robot.py``) and ``khepera-readings.png`` (noise-free readings
against distance, computed by ``sensing.Sensing`` on robots placed in a real arena) to
OUTDIR, by default the folder of this script. ``tests/test_docs_sensors.py`` runs it.

Readings are read from sensor 2 (front left, axis 0 degrees); the lamp's reach is the one
``arenas/simple.toml`` gives and Khepera Simulator 2.0's 250 mm (``Lamp``'s default).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from cambrain.core import Arena, Lamp, load_scenario
from cambrain.plugins.khepera import robot
from cambrain.plugins.khepera.ir_models import IR_RESPONSES
from cambrain.plugins.khepera.noise import IR_BACKGROUND_MAX
from cambrain.plugins.khepera.params import IR_MODELS, Noise
from cambrain.plugins.khepera.sensing import Sensing
from cambrain.plugins.khepera.world import WorldArrays

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "arenas" / "simple.toml"
FRONT = 2  # the sensor whose readings are drawn
ROOM = 1000.0  # mm: the test room's side
ANGLES_DEG = (0.0, 30.0, 45.0)


def _front_sensor() -> tuple[np.ndarray, float]:
    pos, axis = robot.sensor_layout()
    return pos[FRONT], float(axis[FRONT])


def ir_against_wall(model: str, distances: np.ndarray) -> np.ndarray:
    """Noise-free reading of the front sensor, facing the room's east wall from
    ``distances`` mm (sensor to wall), for IR model ``model``."""
    sensing = Sensing(WorldArrays.from_arena(Arena(ROOM, ROOM)), model)
    pos, _ = _front_sensor()
    poses = np.column_stack([ROOM - pos[0] - distances,
                             np.full(len(distances), ROOM / 2), np.zeros(len(distances))])
    raw = sensing.ir_raw(poses)
    return np.zeros(len(distances)) if raw is None else raw[:, FRONT]


def light_from_lamp(reach: float, distances: np.ndarray, angles_deg: np.ndarray) -> np.ndarray:
    """Noise-free light reading of the front sensor, the lamp ``distances`` mm from the
    sensor at ``angles_deg`` off its axis (lower = brighter); the two broadcast."""
    lamp = np.array([5000.0, 5000.0])
    sensing = Sensing(WorldArrays.from_arena(Arena(1e4, 1e4, lamps=(Lamp(*lamp, reach),))))
    pos, axis = _front_sensor()
    d, a = np.broadcast_arrays(np.asarray(distances, float),
                               axis + np.radians(np.asarray(angles_deg, float)))
    x = lamp[0] - pos[0] - d.ravel() * np.cos(a.ravel())
    y = lamp[1] - pos[1] - d.ravel() * np.sin(a.ravel())
    raw, _ = sensing.light_raw(np.column_stack([x, y, np.zeros(d.size)]))
    return (np.full(d.size, 500.0) if raw is None else raw[:, FRONT]).reshape(d.shape)


def scenario_reach() -> float:
    return load_scenario(SCENARIO).arena.lamps[0].reach


def _figure(size: tuple[float, float]) -> Figure:
    fig = Figure(figsize=size, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def sensor_figure() -> Figure:
    """The robot seen from above: body, wheels, the 8 sensors with their axes and rays."""
    fig = _figure((5.2, 5.2))
    ax = fig.add_subplot()
    pos, axis = robot.sensor_layout()
    r, half = robot.ROBOT_RADIUS, robot.WHEEL_BASE / 2
    ax.add_patch(Circle((0, 0), r, fc="0.92", ec="0.3", lw=1.5))
    for side in (-1, 1):
        ax.add_patch(Rectangle((-8, side * half - 2), 16, 4, fc="0.4"))
    ax.annotate("", (14, 0), (-14, 0), arrowprops={"arrowstyle": "->", "lw": 1.5})
    ax.text(0, 2, "forward", ha="center", va="bottom", fontsize=8)
    spread = np.radians(robot.RAY_SPREAD_DEG)
    for i, ((x, y), a) in enumerate(zip(pos, axis, strict=True)):
        for s in spread:
            ax.plot([x, x + 14 * np.cos(a + s)], [y, y + 14 * np.sin(a + s)],
                    color="tab:red", lw=0.6, alpha=0.6)
        ax.plot(x, y, "o", color="tab:red", ms=4)
        lx, ly = x + 20 * np.cos(a), y + 20 * np.sin(a)
        ax.text(lx, ly, str(i), ha="center", va="center", fontsize=11, weight="bold")
    ax.set_xlim(-48, 56)
    ax.set_ylim(-50, 50)
    ax.set_aspect("equal")
    ax.set_xlabel("x forward (mm)")
    ax.set_ylabel("y left (mm)")
    ax.set_title(f"Khepera sensors 0-7 ({robot.RAYS_PER_SENSOR} IR rays each at "
                 f"{', '.join(f'{d:+g}' for d in robot.RAY_SPREAD_DEG)} deg)", fontsize=9)
    ax.grid(alpha=0.3)
    return fig


def readings_figure() -> Figure:
    fig = _figure((13, 4.2))
    ir_ax, light_ax, angle_ax = fig.subplots(1, 3)
    d = np.linspace(0.0, 130.0, 1301)
    noise = Noise()
    for model in IR_MODELS:
        ir = ir_against_wall(model, d)
        line, = ir_ax.plot(d, ir, label=f"ir_model = \"{model}\" (range "
                                        f"{IR_RESPONSES[model][1]:g} mm)")
        if model == "khepera":
            ir_ax.fill_between(d, ir * (1 - noise.ir), np.minimum(ir * (1 + noise.ir), 1023),
                               where=ir > 0, color=line.get_color(), alpha=0.2,
                               label=f"default noise: x U[{1 - noise.ir:g}, {1 + noise.ir:g})")
    ir_ax.axhspan(0, IR_BACKGROUND_MAX, color="0.5", alpha=0.3,
                  label=f"nothing seen, with noise: 0..{IR_BACKGROUND_MAX}")
    touch = robot.ROBOT_RADIUS - _front_sensor()[0][0]
    ir_ax.axvline(touch, color="0.4", ls=":", label=f"body touches the wall ({touch:g} mm)")
    ir_ax.set_xlabel("distance from sensor 2 to a flat wall ahead (mm)")
    ir_ax.set_ylabel("IR reading (0..1023, higher = closer)")
    ir_ax.set_title("IR proximity", fontsize=10)
    ir_ax.legend(fontsize=7)

    reaches = (scenario_reach(), Lamp(0, 0).reach)
    dl = np.linspace(1.0, 1.05 * max(reaches), 600)  # at 0 mm the angle is undefined
    for reach, style in zip(reaches, ("-", "--"), strict=True):
        for k, angle in enumerate(ANGLES_DEG):
            light_ax.plot(dl, light_from_lamp(reach, dl, angle), style, color=f"C{k}",
                          label=f"reach {reach:g} mm, {angle:g} deg off axis")
    light_ax.set_xlabel("distance from sensor 2 to the lamp (mm)")
    light_ax.set_ylabel("light reading (50..500, lower = brighter)")
    light_ax.set_title("ambient light against distance", fontsize=10)
    light_ax.legend(fontsize=7)

    angles = np.linspace(-90.0, 90.0, 361)
    for reach, style in zip(reaches, ("-", "--"), strict=True):
        for k, dist in enumerate((50.0, 150.0)):
            angle_ax.plot(angles, light_from_lamp(reach, dist, angles), style, color=f"C{k + 3}",
                          label=f"reach {reach:g} mm, lamp {dist:g} mm away")
    angle_ax.set_xlabel("angle of the lamp off sensor 2's axis (deg, + = left)")
    angle_ax.set_ylabel("light reading")
    angle_ax.set_title("ambient light against angle", fontsize=10)
    angle_ax.legend(fontsize=7)
    for ax in (ir_ax, light_ax, angle_ax):
        ax.grid(alpha=0.3)
    return fig


def main(out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "khepera-sensors.png", out / "khepera-readings.png"]
    sensor_figure().savefig(paths[0], dpi=110)
    readings_figure().savefig(paths[1], dpi=110)
    return paths


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent
    for path in main(target):
        print(path)
