"""Faults the emulator injects on request, and the line noise it can produce.

A fault is triggered by a *spec* naming which commands it hits, counted from 1 over the
emulator's life (across reconnections):

- ``3,7``: the 3rd and the 7th command;
- ``%5``: every 5th command;
- ``p0.05``: each command with probability 0.05 (seeded by ``--fault-seed``);
- any of these after ``N@`` counts only ``N`` commands: ``N@2`` is the second ``N``.

Garbling is line noise that a strict parser can always see (:func:`garble`): a byte
replaced by, or an extra byte of, anything but a digit or ``-``, or the reply's letter
changed. Noise that turns a digit into another digit (or into a sign) would spell another
valid reading, which no parser of this checksum-less protocol can catch; the emulator does
not pretend otherwise by producing it. A *short* reply is cut before its line end.
"""

from __future__ import annotations

import re

import attrs
import numpy as np

from .protocol import SPECS, encode_reply

#: bytes that garbling may write: everything but digits and the minus sign
NOISE = bytes(b for b in range(256) if b not in b"0123456789-")
GARBLE_OPS = ("replace", "insert", "letter")
_SPEC = re.compile(r"(?:([A-Z])@)?(?:(\d+(?:,\d+)*)|%(\d+)|p(0?\.\d+|1(?:\.0*)?|0))")


@attrs.frozen
class Trigger:
    """Which commands a fault hits (see the module docstring for the spec syntax)."""

    letter: str | None = None
    at: frozenset[int] = frozenset()
    every: int = 0
    probability: float = 0.0

    @classmethod
    def parse(cls, spec: str, option: str = "fault") -> Trigger:
        m = _SPEC.fullmatch(spec.strip())
        if m is None or (m.group(3) is not None and int(m.group(3)) < 1):
            raise ValueError(f"--{option} {spec!r}: expected command numbers (3,7), every "
                             f"K-th (%K) or a probability (p0.05), optionally after 'N@'")
        letter, at, every, p = m.groups()
        if letter is not None and letter not in SPECS:
            raise ValueError(f"--{option} {spec!r}: unknown command {letter!r}; "
                             f"known: {', '.join(SPECS)}")
        return cls(letter=letter,
                   at=frozenset(int(n) for n in at.split(",")) if at else frozenset(),
                   every=int(every) if every else 0,
                   probability=float(p) if p is not None else 0.0)

    def hits(self, n: int, rng: np.random.Generator) -> bool:
        """Whether the ``n``-th command (of this trigger's letter, if it names one) is hit."""
        if n in self.at or (self.every and n % self.every == 0):
            return True
        return self.probability > 0 and rng.random() < self.probability


@attrs.frozen
class FaultPlan:
    """Every fault the emulator was asked for; an empty plan injects nothing."""

    drop: Trigger | None = None  # the command is lost: not executed, not answered
    delay: Trigger | None = None  # answered ``delay_seconds`` late
    garble: Trigger | None = None  # answered with line noise
    short: Trigger | None = None  # answered with the reply cut before its line end
    wrong: Trigger | None = None  # answered as if it were another command
    out_of_range: Trigger | None = None  # a reading beyond the device's range
    disconnect_after: int | None = None  # hang up once, after answering this command
    delay_seconds: float = 1.0
    seed: int = 0

    KINDS = ("drop", "delay", "garble", "short", "wrong", "out_of_range")

    def triggers(self) -> list[tuple[str, Trigger]]:
        return [(k, t) for k in self.KINDS if (t := getattr(self, k)) is not None]


class FaultCounter:
    """Counts commands (all, and per letter) and says which faults hit each one."""

    def __init__(self, plan: FaultPlan) -> None:
        self.plan = plan
        self.rng = np.random.default_rng(plan.seed)
        self.total = 0
        self.per_letter: dict[str, int] = {}

    def next(self, letter: str) -> tuple[int, list[str]]:
        """Count one more command; returns its number and the faults that hit it."""
        self.total += 1
        self.per_letter[letter] = self.per_letter.get(letter, 0) + 1
        hit = []
        for kind, trig in self.plan.triggers():
            if trig.letter is not None and trig.letter != letter:
                continue
            n = self.per_letter[letter] if trig.letter else self.total
            if trig.hits(n, self.rng):
                hit.append(kind)
        return self.total, hit


def garble(reply: bytes, op: str, position: int, noise: int) -> bytes:
    """Line noise on ``reply`` (which ends in CR LF): ``op`` is one of :data:`GARBLE_OPS`;
    ``position`` and ``noise`` pick where and which byte (both taken modulo their range)."""
    body = reply[:-2]
    if op == "letter":
        letters = [c for c in b"abcdefghijklmnopqrstuvwxyz" if c != body[0]]
        return bytes([letters[noise % len(letters)]]) + reply[1:]
    byte = NOISE[noise % len(NOISE)]
    if op == "replace":
        i = position % len(body)
        if body[i] == byte:  # a replacement that changes nothing is not noise
            byte = NOISE[(noise + 1) % len(NOISE)]
        return body[:i] + bytes([byte]) + body[i + 1:] + reply[-2:]
    if op == "insert":
        i = position % (len(body) + 1)
        return body[:i] + bytes([byte]) + body[i:] + reply[-2:]
    raise ValueError(f"unknown garble op {op!r}; known: {', '.join(GARBLE_OPS)}")


def cut_short(reply: bytes, position: int) -> bytes:
    """``reply`` cut before its final LF (the line end is lost)."""
    return reply[: position % (len(reply) - 1)]


def wrong_reply(letter: str, values: object) -> bytes:
    """A well-formed reply to another command than ``letter`` (its twin: N<->O, else D)."""
    other = {"N": "O", "O": "N"}.get(letter)
    if other is not None:
        return encode_reply(other, values)  # type: ignore[arg-type]
    return encode_reply("D" if letter != "D" else "G")


def out_of_range_reply(letter: str, values: tuple[int, ...], position: int) -> bytes | None:
    """The reply with one reading moved beyond its range; None if it carries no integers."""
    spec = SPECS[letter]
    if spec.text or spec.floats or not values:
        return None
    i = position % len(values)
    hi = spec.reply[i][1]
    bad = list(values)
    bad[i] = hi + 1 + position % 1000
    return encode_reply(letter, bad)
