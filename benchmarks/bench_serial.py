"""Round trip per control step of ``khepera-serial``, and the control rate a baud rate allows.

Measured: one control step (``D``, then ``N``, ``O`` and ``H``) against the emulator,
unthrottled, over TCP loopback and over a pty, in an in-process emulator thread so that the
numbers are the link's and the protocol's, not a process start. Computed: the bytes one
step puts on the line (commands and replies, worst-case values) and, at 10 bits per byte
(8N1), the highest control rate a 9600 and a 38400 baud line can carry.

    python -m benchmarks.bench_serial [--steps N]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from cambrain.cli import emulate_cmd  # noqa: E402
from cambrain.plugins.khepera_serial import emulator as emu  # noqa: E402
from cambrain.plugins.khepera_serial.link import Link  # noqa: E402
from cambrain.plugins.khepera_serial.protocol import Command, encode_reply  # noqa: E402

SIMPLE = ROOT / "arenas" / "simple.toml"
BITS_PER_BYTE = 10  # start bit, 8 data bits, stop bit


def step_commands(pose: str = "H") -> list[Command]:
    return [Command("D", (-10, -10)), Command("N"), Command("O"), Command(pose)]


def bytes_per_step(pose: str = "H") -> int:
    """Worst case: four-digit proximity, three-digit light, ten-digit encoder counts."""
    worst = {"D": (), "N": (1023,) * 8, "O": (500,) * 8, "H": (-2147483648,) * 2}
    return sum(len(c.encode()) + len(encode_reply(c.letter, worst[c.letter]))
               for c in step_commands(pose))


def start(pty: bool) -> tuple[str, object]:
    p = argparse.ArgumentParser()
    emulate_cmd.add_parser(p.add_subparsers())
    args = p.parse_args(["emulate", str(SIMPLE), "--pty"])
    scenario, backend = emulate_cmd.simulator(args)
    robot = emu.EmulatedKhepera(backend, scenario.dt, scenario.seed)
    server = emu.Server(robot, log=open("/dev/null", "w"), throttle=False,  # noqa: SIM115
                        events=lambda m: None)
    if pty:
        t = emu.Pty()
        threading.Thread(target=emu.serve_pty, args=(server, t), daemon=True).start()
        return t.path, robot
    sock = emu.listen_tcp("127.0.0.1", 0)
    threading.Thread(target=emu.serve_tcp, args=(server, sock), daemon=True).start()
    return f"socket://127.0.0.1:{sock.getsockname()[1]}", robot


def round_trips(port: str, steps: int) -> list[float]:
    link = Link(port, timeout=2.0)
    link.open()
    out = []
    for _ in range(steps):
        t = time.perf_counter()
        for cmd in step_commands():
            link.transact(cmd)
        out.append(time.perf_counter() - t)
    link.transact(Command("D", (0, 0)))
    link.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=500)
    steps = ap.parse_args().steps
    n = bytes_per_step()
    print(f"bytes per control step (D, N, O, H; worst case): {n}")
    for baud in (9600, 38400):
        seconds = n * BITS_PER_BYTE / baud
        print(f"  {baud:>5} baud: {seconds * 1e3:6.1f} ms on the line per step -> at most "
              f"{1 / seconds:5.1f} steps/s (dt >= {seconds:.3f} s)")
    for name, pty in (("tcp loopback", False), ("pty", True)):
        port, _ = start(pty)
        times = round_trips(port, steps)
        med = statistics.median(times)
        p95 = sorted(times)[int(0.95 * len(times))]
        print(f"{name:>12}: round trip per step median {med * 1e3:.2f} ms, p95 "
              f"{p95 * 1e3:.2f} ms ({steps} steps, simulator step included)")


if __name__ == "__main__":
    main()
