"""The Khepera serial protocol, encoded and parsed strictly (pure functions, no I/O).

A command is a capital letter and comma-separated integer arguments, ended by LF
(``D,3,-3\\n``). Its reply starts with the same letter in lower case, then comma-separated
values, ended by CR LF (``n,12,0,...,7\\r\\n``). The commands used here:

=======  ==========================  =============================================
command  arguments                   reply values
=======  ==========================  =============================================
``D``    left, right speed (units)   none (``d``)
``N``    none                        8 proximity readings, 0..1023
``O``    none                        8 ambient-light readings, 0..1023
``H``    none                        left, right wheel position (encoder pulses)
``G``    left, right position        none (``g``): sets the position counters
``B``    none                        free text: the BIOS and protocol versions
``L``    LED 0..1, state 0..2        none (``l``): off, on, toggle
``Y``    none                        x, y (mm), heading (rad): emulator only, below
=======  ==========================  =============================================

One speed unit is 8 mm/s (``KHEPERA_SPEED_UNIT``); one encoder pulse is 0.08 mm.
``Y`` is not a Khepera command: it is the emulator's ground-truth pose, standing in for an
overhead tracker in a lab (``pose = "tracker"`` in the backend); its values are Python
``repr`` floats so that the pose crosses the line exactly.

Why strict: the protocol has no checksum, so the parser is the only guard between line
noise and the controller. A reply is accepted only if it matches its command's grammar
exactly: the right letter, the right number of fields, each number written the one
canonical way (no ``+``, no leading zeros, no ``-0``, no spaces) and within the range the
device can produce, ended by CR LF. Anything else raises :class:`ProtocolError` with a
``kind``: ``short`` (no line end, or too few values), ``garbled`` (bytes outside the
grammar, too many values), ``wrong_command`` (another command's letter) or
``out_of_range``. What no parser of this protocol can catch is noise that still spells a
valid reading (a digit turned into another digit); the emulator's garbling never does that
(see ``faults.py``), and the docs say so.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence

import attrs

Range = tuple[int, int]

KHEPERA_SPEED_UNIT = 8.0  # mm/s per speed unit of the D command

SPEED_UNITS: Range = (-127, 127)  # what D accepts (the robot clamps further)
ADC: Range = (0, 1023)  # 10-bit converter: proximity and ambient light
POSITION: Range = (-(2**31), 2**31 - 1)  # 32-bit position counters
MM_PER_PULSE = 0.08  # encoder resolution: 1 speed unit = 1 pulse per 10 ms = 8 mm/s
POSE_LIMIT = 1e7  # |x|, |y| (mm) and |heading| (rad) a tracker may report
TRACKER = "Y"

LF, CRLF = b"\n", b"\r\n"
MAX_LINE = 256  # bytes: the longest reply (N with 8 four-digit values) is 43

_INT = rb"(?:0|-?[1-9][0-9]{0,10})"
_FLOAT = rb"-?(?:0|[1-9][0-9]*)(?:\.[0-9]+)?(?:e[-+][0-9]+)?"
_TEXT = re.compile(rb"[\x20-\x7e]{1,200}")
_LETTER = re.compile(rb"[a-z]")
_INT_FIELD = re.compile(_INT)
_FLOAT_FIELD = re.compile(_FLOAT)
_COMMAND = re.compile(rb"([A-Z])((?:," + _INT + rb")*)")


@attrs.frozen
class Spec:
    """A command's argument ranges and its reply: value ranges, floats, or free text."""

    args: tuple[Range, ...] = ()
    reply: tuple[Range, ...] = ()
    text: bool = False
    floats: int = 0


SPECS: dict[str, Spec] = {
    "D": Spec(args=(SPEED_UNITS, SPEED_UNITS)),
    "N": Spec(reply=(ADC,) * 8),
    "O": Spec(reply=(ADC,) * 8),
    "H": Spec(reply=(POSITION, POSITION)),
    "G": Spec(args=(POSITION, POSITION)),
    "B": Spec(text=True),
    "L": Spec(args=((0, 1), (0, 2))),
    TRACKER: Spec(floats=3),
}


class ProtocolError(ValueError):
    """A command or reply that does not match the protocol; ``kind`` says how."""

    KINDS = ("short", "garbled", "wrong_command", "out_of_range", "timeout")

    def __init__(self, kind: str, message: str) -> None:
        assert kind in self.KINDS, kind
        self.kind = kind
        super().__init__(message)


@attrs.frozen
class Command:
    """One command: its letter and integer arguments (checked against :data:`SPECS`)."""

    letter: str
    args: tuple[int, ...] = attrs.field(default=(), converter=tuple)

    def __attrs_post_init__(self) -> None:
        spec = SPECS.get(self.letter)
        if spec is None:
            raise ValueError(f"unknown command {self.letter!r}; known: {', '.join(SPECS)}")
        _check_values(self.letter, self.args, spec.args, what="argument")

    def encode(self) -> bytes:
        return ",".join([self.letter, *map(str, self.args)]).encode("ascii") + LF

    def __str__(self) -> str:
        return ",".join([self.letter, *map(str, self.args)])


def set_speed(left: int, right: int) -> Command:
    return Command("D", (left, right))



def to_units(speed: float, limit: int) -> int:
    """A wheel speed in mm/s as whole Khepera units (8 mm/s), rounded half away from zero
    and clamped to +-``limit`` units: the only speeds a Khepera can be told."""
    units = math.floor(abs(speed) / KHEPERA_SPEED_UNIT + 0.5)
    return int(math.copysign(min(units, limit), speed)) if units else 0


def _check_values(letter: str, values: Sequence[int], ranges: Sequence[Range],
                  what: str) -> None:
    if len(values) != len(ranges):
        kind = "short" if len(values) < len(ranges) else "garbled"
        raise ProtocolError(kind, f"'{letter}' takes {len(ranges)} {what}s, got {len(values)}")
    for i, (v, (lo, hi)) in enumerate(zip(values, ranges, strict=True)):
        if isinstance(v, bool) or not isinstance(v, int):
            raise ProtocolError("garbled", f"'{letter}' {what} {i} is not an integer: {v!r}")
        if not lo <= v <= hi:
            raise ProtocolError("out_of_range",
                                f"'{letter}' {what} {i} is {v}, outside {lo}..{hi}")


def parse_command(line: bytes) -> Command:
    """A command line (without its LF; a trailing CR is tolerated) -> :class:`Command`."""
    line = line[:-1] if line.endswith(b"\r") else line
    m = _COMMAND.fullmatch(line)
    if m is None:
        raise ProtocolError("garbled", f"not a command: {line[:40]!r}")
    letter = m.group(1).decode()
    if letter not in SPECS:
        raise ProtocolError("garbled", f"unknown command {letter!r}")
    args = tuple(int(a) for a in m.group(2).split(b",")[1:])
    _check_values(letter, args, SPECS[letter].args, what="argument")
    return Command(letter, args)


def encode_reply(letter: str, values: Sequence[int | float] | str = ()) -> bytes:
    """The reply to command ``letter`` (upper case) carrying ``values``, CR LF included."""
    if isinstance(values, str):
        fields = [values]
    else:
        fields = [repr(float(v)) if isinstance(v, float) else str(int(v)) for v in values]
    return ",".join([letter.lower(), *fields]).encode("ascii") + CRLF


def parse_reply(letter: str, line: bytes) -> tuple[int, ...] | tuple[float, ...] | str:
    """The values of a reply to command ``letter``; ``line`` includes its CR LF.

    Returns integers (N, O, H; empty for D, G, L), floats (Y) or the text (B); raises
    :class:`ProtocolError` for anything that is not exactly a valid reply.
    """
    spec = SPECS[letter]
    if not line.endswith(CRLF):
        raise ProtocolError("short", f"reply to '{letter}' has no CR LF end: {line[:60]!r}")
    body = line[:-2]
    if not body or not _LETTER.fullmatch(body[:1]):
        raise ProtocolError("garbled", f"reply to '{letter}' does not start with a letter: "
                                       f"{line[:60]!r}")
    got = body[:1].decode()
    if got != letter.lower():
        raise ProtocolError("wrong_command",
                            f"reply {line[:60]!r} answers '{got.upper()}', not '{letter}'")
    rest = body[1:]
    if spec.text:
        if rest[:1] != b"," or not _TEXT.fullmatch(rest[1:]):
            raise ProtocolError("garbled", f"reply to '{letter}' is not ',text': {line[:60]!r}")
        return rest[1:].decode("ascii")
    fields = rest.split(b",")[1:] if rest else []
    if rest and rest[:1] != b",":
        raise ProtocolError("garbled", f"reply to '{letter}' is malformed: {line[:60]!r}")
    if spec.floats:
        return _floats(letter, fields, spec.floats, line)
    bad = next((f for f in fields if not _INT_FIELD.fullmatch(f)), None)
    if bad is not None:
        raise ProtocolError("garbled", f"reply to '{letter}' has a malformed value {bad[:20]!r}"
                                       f": {line[:60]!r}")
    values = tuple(int(f) for f in fields)
    _check_values(letter, values, spec.reply, what="value")
    return values


def _floats(letter: str, fields: list[bytes], n: int, line: bytes) -> tuple[float, ...]:
    if len(fields) != n:
        kind = "short" if len(fields) < n else "garbled"
        raise ProtocolError(kind, f"reply to '{letter}' has {len(fields)} values, not {n}")
    bad = next((f for f in fields if not _FLOAT_FIELD.fullmatch(f)), None)
    if bad is not None:
        raise ProtocolError("garbled", f"reply to '{letter}' has a malformed value {bad[:20]!r}"
                                       f": {line[:60]!r}")
    values = tuple(float(f) for f in fields)
    if not all(abs(v) <= POSE_LIMIT for v in values):
        raise ProtocolError("out_of_range", f"reply to '{letter}' has a value beyond "
                                            f"+-{POSE_LIMIT:g}: {line[:60]!r}")
    return values


STOP = set_speed(0, 0)  # the command every run ends with
