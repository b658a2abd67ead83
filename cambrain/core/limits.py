"""The stated limits of a scenario, in one place, and the safe reading they rely on.

Every number a scenario gives is bounded so that nothing can reach inf or NaN during a run
of :data:`MAX_STEPS` steps (the battery sum over a run stays below 1e17; a lamp's reach
below 1e7 mm), and every input is bounded before it is parsed: a file larger than
:data:`MAX_FILE_BYTES` or nested deeper than :data:`MAX_DEPTH` is refused without building
anything from it. :func:`read_bounded` never blocks on a FIFO, a terminal or ``/dev/zero``:
it opens with ``O_NONBLOCK``, insists on a regular file and reads at most limit + 1 bytes.
"""

from __future__ import annotations

import errno
import json
import math
import os
import re
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import Any

#: bytes: a scenario file (or any file read with :func:`read_bounded`) larger is refused
MAX_FILE_BYTES = 1 << 20
#: levels of arrays, inline tables and dotted keys, counted from the document's root
MAX_DEPTH = 32
#: TOML integers are 64-bit signed (the TOML spec: larger ones must be refused)
INT64 = (-(2**63), 2**63 - 1)
MAX_STEPS = 100_000_000
#: mm: each side of the room
ARENA_SIZE = (100.0, 1e6)
#: mm: the smallest width, height or radius of an obstacle or region
MIN_SHAPE = 1.0
#: mm: a lamp's reach (the light model divides by it; at most ten times the largest room)
REACH = (1.0, 1e7)
#: s per control step (1 ms to 1 s; at the Khepera's top speed the physics substeps keep
#: a robot from passing through a wall only up to about 1 s)
DT = (1e-3, 1.0)
#: degrees: the start heading
HEADING = (-360.0, 360.0)
#: battery units: initial, max, cost and recharge per step (a run's sum stays finite)
MAX_BATTERY = 1e9
#: a behaviour's gain (blend and vote arbiters multiply wheel speeds by it)
MAX_GAIN = 1e6
#: a behaviour's priority, either sign
MAX_PRIORITY = 1e9
#: any float in a component's parameters, either sign (plugins bound them further)
MAX_PARAMETER = 1e12
#: entries of arena.obstacles, arena.lamps, arena.regions, sensors, goals, behaviours
MAX_ENTRIES = 256

NAME_LENGTH = 64
#: scenario.name becomes part of a file name (runs/<name>-seed<N>.rrd)
FILE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9._-]{0,63}")
FILE_NAME_RULE = ("1-64 letters, digits, '.', '_' or '-' (ASCII), not starting with "
                  "'.' or '-'")
#: behaviour, sensor, goal and region names become rerun entity paths, CSV columns,
#: ``in_<region>`` facts and ``--set`` key parts
COMPONENT_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_-]{0,63}")
COMPONENT_NAME_RULE = ("1-64 letters, digits, '_' or '-' (ASCII), starting with a letter "
                       "or '_'")


class InputRefused(ValueError):
    """An input is over a limit or not text; the message says which and what is allowed."""


FILE_KINDS = {stat.S_IFDIR: "a directory", stat.S_IFIFO: "a FIFO (named pipe)",
         stat.S_IFCHR: "a character device", stat.S_IFBLK: "a block device",
         stat.S_IFSOCK: "a socket"}


def read_bounded(path: str | Path, limit: int = MAX_FILE_BYTES) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes. Raises OSError (cannot
    open) or :class:`InputRefused` (not a regular file, or too large), never blocks."""
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_NOCTTY", 0)
    fd = os.open(path, flags)
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            kind = FILE_KINDS.get(stat.S_IFMT(info.st_mode), "not a regular file")
            raise InputRefused(f"is {kind}, not a regular file")
        if info.st_size > limit:
            raise InputRefused(f"is {info.st_size:,} bytes; the limit is {limit:,} bytes")
        chunks, size = [], 0
        while size <= limit:  # /proc files say size 0: read until EOF, or one byte past
            try:
                chunk = os.read(fd, min(1 << 16, limit + 1 - size))
            except BlockingIOError:  # pragma: no cover (a regular file does not block)
                raise OSError(errno.EAGAIN, "reading would block") from None
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > limit:
            raise InputRefused(f"is larger than the limit of {limit:,} bytes")
        return b"".join(chunks)
    finally:
        os.close(fd)


def decode_text(data: bytes) -> str:
    """UTF-8 text (a UTF-8 byte-order mark is dropped); UTF-16 and binary are refused
    with the byte offset, so that a person can find the bad byte."""
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise InputRefused("is UTF-16 (byte-order mark at offset 0); save it as UTF-8")
    nul = data.find(b"\x00")
    if nul >= 0:
        head = data[:64]
        if len(head) >= 4 and (head[1::2].count(0) > len(head) // 4
                               or head[0::2].count(0) > len(head) // 4):
            raise InputRefused(f"looks like UTF-16 without a byte-order mark (NUL byte at "
                               f"offset {nul}); save it as UTF-8")
        raise InputRefused(f"is binary, not text (NUL byte at offset {nul})")
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise InputRefused(f"is not valid UTF-8: byte 0x{data[exc.start]:02x} at offset "
                           f"{exc.start} (line {line})") from None


# Strings and comments are skipped whole. Every alternative matches whatever it has
# scanned (an unterminated string ends where its body does: at its line's end, or the
# text's for a multi-line string), so each character is looked at once: linear time.
_TOKENS = re.compile(r'''
    """(?:[^"\\]|\\.|"(?!""))*+(?:""")?
  | \'\'\'(?:[^']|'(?!''))*+(?:\'\'\')?
  | "(?:[^"\\\n]|\\[^\n])*+"?
  | '[^'\n]*+'?
  | \#[^\n]*+
  | [\[\]{}.=,\n]
''', re.VERBOSE | re.DOTALL)


def nesting_depth(text: str, toml: bool = True) -> int:
    """How deep TOML text nests, outside strings and comments: arrays, inline tables and
    the parts of dotted keys (``a.b.c = [1]`` is 3 deep), which is what tomllib recurses
    on, or spends quadratic time on. Exact for ``key = value`` lines; a table header's
    own depth is not added to the keys below it (the parsed document is checked for
    that). With ``toml=False`` (JSON), only brackets and braces count."""
    levels: list[int] = []  # the document level of each open array or inline table
    braces: list[bool] = []  # whether each is an inline table
    key, dots, deepest = True, 0, 0  # reading a key; its dots so far
    for match in _TOKENS.finditer(text):
        token = match.group()
        if token == "\n":
            if not levels:
                key, dots = True, 0
        elif token == ".":
            if key and toml:
                dots += 1
                deepest = max(deepest, (levels[-1] if levels else 0) + dots)
        elif token == "=":
            key = False
        elif token == ",":
            if braces and braces[-1]:
                key, dots = True, 0
        elif token in "[{":
            if token == "[" and key and not levels and toml:  # a table header
                continue
            levels.append((levels[-1] if levels else 0) + dots + 1)
            braces.append(token == "{")
            deepest = max(deepest, levels[-1])
            key, dots = token == "{", 0
        elif token in "]}" and levels:
            levels.pop()
            braces.pop()
            key, dots = False, 0
    return deepest


def check_text_depth(text: str, limit: int = MAX_DEPTH, offset: int = 0,
                     toml: bool = True) -> None:
    """Refuse text nested deeper than ``limit`` before a parser recurses on it; ``offset``
    is how deep the text sits in its document (an override's key parts)."""
    depth = nesting_depth(text, toml) + offset
    if depth > limit:
        raise InputRefused(f"nests arrays, tables or dotted keys {depth} deep; the limit is "
                           f"{limit}")


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]{1,64}")


def key_part(name: object) -> str:
    """A key as a message shows it: bare if TOML allows it bare, else quoted and escaped
    (a key holding a newline or a megabyte must not break a one-line message)."""
    text = str(name)
    if _BARE_KEY.fullmatch(text):
        return text
    quoted = json.dumps(text)
    return quoted if len(quoted) <= 40 else f"{quoted[:34]} ...\""


def join_key(path: str, name: object) -> str:
    """``path.name`` with the name shown by :func:`key_part`."""
    return f"{path}.{key_part(name)}" if path else key_part(name)


def walk(value: Any, key: str = "") -> Iterator[tuple[str, Any, int]]:
    """Every value of a parsed document with its key path and depth, without recursion
    (a value nested thousands deep must not exhaust the stack here either)."""
    stack = [(key, value, 0)]
    while stack:
        key, value, depth = stack.pop()
        yield key, value, depth
        if isinstance(value, dict):
            stack.extend((join_key(key, k), v, depth + 1) for k, v in reversed(value.items()))
        elif isinstance(value, list):
            stack.extend((f"{key}[{i}]", v, depth + 1) for i, v in reversed(list(
                enumerate(value))))


def document_problem(value: Any, key: str = "", depth: int = 0,
                     limit: int = MAX_DEPTH) -> tuple[str, str] | None:
    """The first (key, message) of a parsed document that is over a structural limit:
    nested deeper than ``limit`` (``depth`` is where ``value`` sits), or an integer that
    is not 64-bit, or a number that is not finite. None if there is none."""
    for path, item, level in walk(value, key):
        if level + depth > limit:
            shown = path if len(path) <= 60 else f"{path[:56]} ..."
            return shown, f"nested {level + depth} deep; the limit is {limit}"
        if isinstance(item, int) and not isinstance(item, bool) and not (
                INT64[0] <= item <= INT64[1]):
            shown = str(item) if item.bit_length() < 200 else f"of {item.bit_length()} bits"
            return path, (f"integer {shown} is out of range: expected a 64-bit integer "
                          f"({INT64[0]} .. {INT64[1]})")
        if isinstance(item, float) and not math.isfinite(item):
            return path, f"{item} is not allowed: expected a finite number"
    return None
