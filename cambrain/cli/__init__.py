"""The ``cambrain`` command: run, check, evolve, sweep and list plugins."""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from collections.abc import Sequence

from cambrain.core import CambrainError

from . import check_cmd, evolve_cmd, plugins_cmd, run_cmd, sweep_cmd

COMMANDS = [run_cmd, check_cmd, evolve_cmd, sweep_cmd, plugins_cmd]


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="cambrain",
        description="Behaviour coordination for a simulated Khepera: CoDi modules, MASM, rerun.")
    p.add_argument("--debug", action="store_true", help="show tracebacks for errors")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.add_parser(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:  # e.g. `cambrain plugins --json | head`: the reader left
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 (silence the flush at exit)
        return 0
    except (CambrainError, OSError) as exc:  # bad input, or a file that cannot be written
        if args.debug:
            traceback.print_exc()
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
