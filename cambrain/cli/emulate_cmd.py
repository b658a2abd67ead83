"""``cambrain emulate SCENARIO``: serve the scenario's simulated Khepera behind the serial
protocol, on a TCP port (``--listen tcp://127.0.0.1:PORT``, 0 picks one) or a pseudo-terminal
(``--pty``), so that the ``khepera-serial`` backend can be tried without a robot.

The scenario's ``[backend]`` is built as the ``khepera`` simulator (``--simulator``) through
the registry, whatever kind the file names, so the very scenario a robot run uses can be
emulated. The address to give ``backend.port`` is printed on stdout; every command received
goes to the log (``--log FILE``, default stderr). SIGTERM and Ctrl-C stop it cleanly.
"""

from __future__ import annotations

import argparse
import re
import signal
import sys
from typing import Any, TextIO

from cambrain.core import CambrainError, ScenarioError, default_registry, load_scenario
from cambrain.core.factories import instantiate
from cambrain.core.interfaces import BuildContext
from cambrain.core.run import BACKEND_INPUTS

FAULTS = ("drop", "delay", "garble", "short", "wrong", "out_of_range")
MAX_SEED = 2**63 - 1
MAX_COMMANDS = 10**12
_LISTEN = re.compile(r"tcp://([^:/\s]+):(\d{1,5})")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("emulate", help="serve a simulated Khepera on the serial protocol")
    p.add_argument("scenario", help="a scenario file, e.g. arenas/simple.toml")
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--listen", metavar="tcp://HOST:PORT",
                       help="listen on a TCP port (PORT 0: pick one and print it)")
    where.add_argument("--pty", action="store_true", help="open a pseudo-terminal, print its path")
    p.add_argument("--seed", type=int, help="override scenario.seed (the simulator's noise)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override any scenario key, as for run")
    p.add_argument("--simulator", default="khepera", help="backend kind to emulate")
    p.add_argument("--baud", type=int, default=9600, help="line speed to throttle to")
    p.add_argument("--unthrottled", action="store_true", help="answer at full speed")
    p.add_argument("--log", metavar="FILE", default="-",
                   help="append every command received to FILE (default: stderr)")
    faults = p.add_argument_group(
        "faults", "SPEC: command numbers (3,7), every K-th (%%K) or a probability (p0.05), "
                  "counting only one command's letter after 'N@' (N@%%10)")
    for name in FAULTS:
        faults.add_argument(f"--{name.replace('_', '-')}", dest=name, metavar="SPEC")
    faults.add_argument("--delay-seconds", type=float, default=1.0,
                        help="how late a --delay reply is (default 1 s)")
    faults.add_argument("--disconnect-after", type=int, metavar="N",
                        help="hang up once, after answering the N-th command (--listen only)")
    faults.add_argument("--fault-seed", type=int, default=0, help="seed of p... specs and noise")
    p.set_defaults(func=run)


def fault_plan(args: argparse.Namespace) -> Any:
    """The :class:`FaultPlan` of the options; a bad spec is a CambrainError."""
    from cambrain.plugins.khepera_serial.faults import FaultPlan, Trigger
    try:
        triggers = {name: Trigger.parse(getattr(args, name), name.replace("_", "-"))
                    for name in FAULTS if getattr(args, name) is not None}
    except ValueError as exc:
        raise CambrainError(str(exc)) from None
    if not 0.0 <= args.delay_seconds <= 600.0:
        raise CambrainError(f"--delay-seconds must be in 0..600, got {args.delay_seconds}")
    if args.disconnect_after is not None:
        if args.disconnect_after < 1:
            raise CambrainError(f"--disconnect-after must be >= 1, got {args.disconnect_after}")
        if args.pty:
            raise CambrainError("--disconnect-after needs --listen: a pty cannot be reconnected")
    if not 0 <= args.fault_seed <= MAX_SEED:
        raise CambrainError(f"--fault-seed must be in 0..{MAX_SEED} (2^63 - 1), got "
                            f"{args.fault_seed}")
    if args.seed is not None and not 0 <= args.seed <= MAX_SEED:
        raise CambrainError(f"--seed must be in 0..{MAX_SEED} (2^63 - 1), got {args.seed}")
    if args.disconnect_after is not None and args.disconnect_after > MAX_COMMANDS:
        raise CambrainError(f"--disconnect-after must be in 1..{MAX_COMMANDS:,}, got "
                            f"{args.disconnect_after}")
    return FaultPlan(**triggers, disconnect_after=args.disconnect_after,
                     delay_seconds=args.delay_seconds, seed=args.fault_seed)


def simulator(args: argparse.Namespace, registry: Any = None) -> tuple[Any, Any]:
    """The scenario, and its backend built as ``--simulator`` through the registry."""
    registry = registry or default_registry()
    overrides = [*args.overrides, f"backend.kind={args.simulator}"]
    if args.seed is not None:
        overrides.append(f"scenario.seed={args.seed}")
    scenario = load_scenario(args.scenario, overrides, registry=registry)
    spec = scenario.backend
    ctx = BuildContext(arena=scenario.arena, robot=scenario.robot, dt=scenario.dt,
                       seed=scenario.seed, base_dir=scenario.base_dir)
    params = {**spec.params, "arena": scenario.arena, "robot": scenario.robot,
              "dt": scenario.dt}
    try:
        backend = instantiate(registry.factory("backends", spec.kind), params, spec.key, ctx,
                              outer=BACKEND_INPUTS)
    except ScenarioError as exc:
        raise exc.located(file=str(args.scenario)) from None
    return scenario, backend


def _listen_address(listen: str) -> tuple[str, int]:
    m = _LISTEN.fullmatch(listen)
    if m is None or int(m.group(2)) > 65535:
        raise CambrainError(f"--listen {listen!r}: expected tcp://HOST:PORT with PORT in "
                            f"0..65535 (0: pick one), e.g. tcp://127.0.0.1:0")
    return m.group(1), int(m.group(2))


def _open_log(path: str) -> TextIO:
    """The log: stderr for ``-``; a file opened now, so that a folder or a file that cannot
    be written is named with its option before the emulator starts."""
    if path == "-":
        return sys.stderr
    try:
        return open(path, "a", encoding="utf-8")
    except OSError as exc:
        raise CambrainError(f"--log {path}: cannot append to it: {exc.strerror or exc}") from None


def _stop(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def run(args: argparse.Namespace) -> int:
    from cambrain.plugins.khepera_serial import emulator as emu
    from cambrain.plugins.khepera_serial.backend import BAUD_RATES

    if args.baud not in BAUD_RATES:
        raise CambrainError(f"--baud must be one of {', '.join(map(str, BAUD_RATES))}, "
                            f"got {args.baud}")
    plan = fault_plan(args)
    address = _listen_address(args.listen) if args.listen else None
    scenario, backend = simulator(args)
    log = _open_log(args.log)
    robot = emu.EmulatedKhepera(backend, scenario.dt, scenario.seed)
    server = emu.Server(robot, plan, log, baud=args.baud, throttle=not args.unthrottled)
    old = signal.signal(signal.SIGTERM, _stop)
    try:
        if address is not None:
            try:
                sock = emu.listen_tcp(*address)
            except OSError as exc:
                raise CambrainError(f"--listen {args.listen}: cannot listen there: "
                                    f"{exc.strerror or exc}") from None
            host, port = sock.getsockname()[:2]
            _announce(f"listening on tcp://{host}:{port}  (backend.port = "
                      f"\"socket://{host}:{port}\")", scenario, args)
            with sock:
                emu.serve_tcp(server, sock)
        else:
            pty = emu.Pty()
            _announce(f"pty {pty.path}  (backend.port = \"{pty.path}\")", scenario, args)
            try:
                emu.serve_pty(server, pty)
            finally:
                pty.close()
    except KeyboardInterrupt:
        print(f"emulator stopped after {server.counter.total} commands, "
              f"{robot.steps} steps", file=sys.stderr, flush=True)
    finally:
        signal.signal(signal.SIGTERM, old)
        if log is not sys.stderr:
            log.close()
    return 0


def _announce(where: str, scenario: Any, args: argparse.Namespace) -> None:
    speed = "unthrottled" if args.unthrottled else f"{args.baud} baud"
    print(f"{where}\nemulating '{scenario.name}' seed {scenario.seed}, dt {scenario.dt:g} s, "
          f"{speed}", flush=True)


__all__ = ["add_parser", "run"]

