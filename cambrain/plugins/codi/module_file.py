"""CoDi module files: one JSON document per evolved module.

JSON keeps the metadata (shape, I/O mapping, how the module was made) readable with any
text tool; the chromosome itself is the segment bytes (see :mod:`.chromosome`) in base64.
Shipped modules live in ``shipped/<name>.json`` inside this package.

Reading is strict, because a module file is a program that will drive a robot: the file is
bounded before it is parsed (a regular file of at most ``limits.MAX_FILE_BYTES``, UTF-8,
nested at most ``limits.MAX_DEPTH`` deep, no NaN or Infinity, no key given twice), every
key has one type (``"false"`` is not a boolean, ``2.9`` not an integer), numbers have
ranges, unknown keys are refused, and the module's cost (:mod:`.limits`) is checked from
``space`` and ``io.steps_per_action`` before the chromosome is decoded. Every refusal is a
:class:`ModuleFileError` naming the file, the key path, the value and what is allowed.
"""

from __future__ import annotations

import base64
import binascii
import datetime as dt
import json
import math
from importlib import resources
from pathlib import Path
from typing import Any

import attrs
import numpy as np

from cambrain.core.atomic import atomic_open
from cambrain.core.errors import CambrainError
from cambrain.core.limits import InputRefused, check_text_depth, decode_text, read_bounded

from .chromosome import Chromosome
from .io_mapping import IOMapping
from .limits import (
    MAX_CELLS,
    MAX_DEPTH,
    MAX_FILE_BYTES,
    MAX_STEPS_PER_ACTION,
    N_SENSORS,
    FieldProblem,
    Fields,
    check_integer,
    check_list,
    signal_problem,
    space_problem,
)
from .signalling import MAX_THRESHOLD

FORMAT = "cambrain.codi.module"
VERSION = 1
SUFFIX = ".json"
SEGMENT_LAYOUT = ("one uint8 per cell, C order over (x, y[, z]); bits 0-5 growth mask "
                  "N,S,E,W,T,B; bit 6 neuron seed; bit 7 sign (1 = inhibitory)")
TOP_KEYS = ("format", "version", "space", "torus", "threshold", "io", "made", "chromosome")
CHROMOSOME_KEYS = ("layout", "encoding", "data")
_IO_DEFAULTS = {f.name: f.default for f in attrs.fields(IOMapping)}


class ModuleFileError(CambrainError, ValueError):
    """A module file cannot be used. ``source`` names it (``module file PATH`` or
    ``shipped module 'NAME'``), ``key`` is the path inside the JSON (None for the file as
    a whole). A ValueError too, so that a component's ``bind`` reports it under its key."""

    def __init__(self, source: str, detail: str, key: str | None = None) -> None:
        self.source = source
        self.detail = detail
        self.key = key
        super().__init__(f"{source}, key '{key}': {detail}" if key else f"{source}: {detail}")


def file_source(path: str | Path) -> str:
    """How messages name a module file."""
    return f"module file {path}"


@attrs.frozen(eq=False)
class ModuleFile:
    """One evolved module: its chromosome (population 1), I/O mapping and provenance."""

    chromosome: Chromosome
    io: IOMapping
    threshold: int = 2
    torus: bool = False
    made: dict[str, Any] = attrs.field(factory=dict)  # task, seed, command, fitness, date...

    def __attrs_post_init__(self) -> None:
        if self.chromosome.population != 1:
            raise ValueError("a module file holds exactly one chromosome")
        self.io.check_space(self.chromosome.space)

    @property
    def space(self) -> tuple[int, ...]:
        return self.chromosome.space

    def to_dict(self) -> dict[str, Any]:
        seg = self.chromosome.segments()[0]
        made = {"date": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"), **self.made}
        return {
            "format": FORMAT, "version": VERSION,
            "space": list(self.space), "torus": self.torus, "threshold": self.threshold,
            "io": self.io.to_dict(),
            "made": made,
            "chromosome": {"layout": SEGMENT_LAYOUT, "encoding": "base64",
                           "data": base64.b64encode(seg.tobytes()).decode("ascii")},
        }

    @classmethod
    def from_dict(cls, d: Any, source: str = "<dict>") -> ModuleFile:
        """The module a parsed module file describes; :class:`ModuleFileError` if any key
        is missing, of the wrong type, out of range, unknown, or the module costs too
        much (checked before the chromosome is decoded)."""
        try:
            return _read(Fields(d))
        except FieldProblem as exc:
            raise ModuleFileError(source, exc.message, exc.key) from None


def _read(f: Fields) -> ModuleFile:
    fmt = f.raw("format", None)
    if fmt != FORMAT or not isinstance(fmt, str):
        shown = "no 'format'" if fmt is None else f"format {json.dumps(fmt)[:40]}"
        raise FieldProblem(None, f"not a CoDi module file ({shown}; a module file has "
                                 f'"format": "{FORMAT}")')
    version = f.raw("version", None)
    if version != VERSION or isinstance(version, bool) or not isinstance(version, int):
        raise FieldProblem("version", f"unsupported CoDi module version "
                                      f"{json.dumps(version)[:40]}; this cambrain reads "
                                      f"version {VERSION}")
    f.check_keys(TOP_KEYS)
    space = _space(f)
    torus = f.boolean("torus", False)
    threshold = f.integer("threshold", 1, MAX_THRESHOLD, 2)
    io = _io(f.child("io"), space)
    chromosome = _chromosome(f.child("chromosome"), space)
    made = dict(f.child("made", {}).data)
    return ModuleFile(chromosome, io, threshold, torus, made)


def _space(f: Fields) -> tuple[int, ...]:
    items = f.items("space", (2, 3), "integers (the sides of a 2-D or 3-D CA-space)")
    space = tuple(check_integer(v, f"space[{i}]", 1, MAX_CELLS) for i, v in enumerate(items))
    problem = space_problem(space)
    if problem:
        raise FieldProblem("space", problem)
    return space


def _cells(g: Fields, name: str, count: int, what: str,
           space: tuple[int, ...]) -> list[tuple[int, ...]]:
    key = g.key(name)
    cells = []
    for i, cell in enumerate(g.items(name, (count,), what)):
        check_list(cell, f"{key}[{i}]", (len(space),),
                   f"integer coordinates (a cell of the {len(space)}-D space {list(space)})")
        cells.append(tuple(check_integer(c, f"{key}[{i}][{a}]", 0, side - 1)
                           for a, (c, side) in enumerate(zip(cell, space, strict=True))))
    return cells


def _io(g: Fields, space: tuple[int, ...]) -> IOMapping:
    g.check_keys(_IO_DEFAULTS)
    inputs = _cells(g, "inputs", N_SENSORS, "cells (one per sensor of the ring)", space)
    outputs = _cells(g, "outputs", 2, "cells (left wheel, right wheel)", space)
    seen: dict[tuple[int, ...], str] = {}
    for name, cells in (("inputs", inputs), ("outputs", outputs)):
        for i, cell in enumerate(cells):
            key = f"io.{name}[{i}]"
            if cell in seen:
                raise FieldProblem(key, f"cell {list(cell)} is also {seen[cell]}; every input "
                                        "and output cell must be different")
            seen[cell] = key
    spa = g.integer("steps_per_action", 1, MAX_STEPS_PER_ACTION, _IO_DEFAULTS["steps_per_action"])
    problem = signal_problem(space, spa)
    if problem:
        raise FieldProblem("io.steps_per_action", problem)
    return IOMapping(
        inputs=inputs, outputs=outputs,
        reading=g.choice("reading", ("ir", "light"), _IO_DEFAULTS["reading"]),
        steps_per_action=spa,
        input_rate=g.number("input_rate", 0.0, 1.0, _IO_DEFAULTS["input_rate"], lo_open=True),
        coding=g.choice("coding", ("deterministic", "bernoulli"), _IO_DEFAULTS["coding"]),
        rate_full=g.number("rate_full", 0.0, 1.0, _IO_DEFAULTS["rate_full"], lo_open=True),
        silent=g.number("silent", -1.0, 1.0, _IO_DEFAULTS["silent"]),
        busy=g.number("busy", -1.0, 1.0, _IO_DEFAULTS["busy"]))


def _chromosome(c: Fields, space: tuple[int, ...]) -> Chromosome:
    c.check_keys(CHROMOSOME_KEYS)
    c.string("layout", SEGMENT_LAYOUT)  # for people; the layout is fixed by the version
    c.choice("encoding", ("base64",), "base64")
    data = c.string("data")
    n = math.prod(space)
    want = 4 * math.ceil(n / 3)
    if len(data) != want:
        raise FieldProblem("chromosome.data", f"{len(data):,} characters; a space of {n:,} "
                                              f"cells needs {want:,} (one byte per cell, base64)")
    try:
        raw = base64.b64decode(data, validate=True)
    except (binascii.Error, ValueError) as exc:
        raise FieldProblem("chromosome.data", f"not base64 ({exc})") from None
    seg = np.frombuffer(raw, dtype=np.uint8)
    if seg.size != n:
        raise FieldProblem("chromosome.data", f"decodes to {seg.size:,} bytes; a space of "
                                              f"{n:,} cells needs one per cell")
    if len(space) == 2:
        beyond = np.flatnonzero(seg & 0b110000)
        if beyond.size:
            i = int(beyond[0])
            raise FieldProblem("chromosome.data", f"segment {i} (0x{seg[i]:02x}) sets growth "
                                                  "bits 4-5 (T, B), which a 2-D space has no "
                                                  "faces for")
    return Chromosome.from_segments(seg[None], space)


class _NotAllowed(Exception):
    """Raised by a JSON parsing hook: the text holds what a module file may not."""


def _no_constant(name: str) -> Any:
    raise _NotAllowed(f"{name} is not allowed (JSON has no NaN or Infinity; numbers must be "
                      "finite)")


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise _NotAllowed(f"number {text[:40]} is out of range (numbers must be finite)")
    return value


def _small_int(text: str) -> int:
    if len(text.lstrip("-")) > 19:
        raise _NotAllowed(f"integer {text[:20]}... has {len(text.lstrip('-'))} digits; "
                          "integers must fit in 64 bits")
    return int(text)


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    seen: set[str] = set()
    for key, _ in pairs:
        if key in seen:
            raise _NotAllowed(f"key {json.dumps(key)[:40]} appears twice in one object")
        seen.add(key)
    return dict(pairs)


def parse_json(text: str, source: str) -> Any:
    """Strict JSON: syntax errors with line and column; NaN, Infinity, numbers beyond
    float or 64-bit range and repeated keys refused; nesting bounded before parsing."""
    if not text.strip():
        raise ModuleFileError(source, "is empty; a module file is a JSON object "
                                      "(cambrain evolve --out writes one)")
    try:
        check_text_depth(text, MAX_DEPTH)
        return json.loads(text, parse_constant=_no_constant, parse_float=_finite_float,
                          parse_int=_small_int, object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as exc:
        raise ModuleFileError(source, f"not valid JSON: {exc.msg} at line {exc.lineno} "
                                      f"column {exc.colno}") from None
    except (_NotAllowed, InputRefused) as exc:
        raise ModuleFileError(source, str(exc)) from None
    except RecursionError:  # pragma: no cover (check_text_depth refuses this first)
        raise ModuleFileError(source, f"nested too deeply; the limit is {MAX_DEPTH}") from None


def save_module(path: str | Path, module: ModuleFile) -> Path:
    """Write atomically (temporary file + os.replace)."""
    path = Path(path)
    with atomic_open(path, "w") as fh:
        fh.write(json.dumps(module.to_dict(), indent=2) + "\n")
    return path


def load_module(path: str | Path) -> ModuleFile:
    """Read a module file within the limits of :mod:`.limits`; :class:`ModuleFileError`
    naming the file otherwise (never blocks on a FIFO or a device, never reads more than
    ``MAX_FILE_BYTES + 1`` bytes)."""
    path = Path(path)
    source = file_source(path)
    try:
        text = decode_text(read_bounded(path, MAX_FILE_BYTES))
    except InputRefused as exc:
        raise ModuleFileError(source, str(exc)) from None
    except OSError as exc:
        raise ModuleFileError(source, f"cannot be read: {exc.strerror or exc}") from None
    return ModuleFile.from_dict(parse_json(text, source), source=source)


def _shipped_dir() -> Any:
    return resources.files(__package__).joinpath("shipped")


def shipped_names() -> list[str]:
    """Names of the modules shipped inside the package."""
    folder = _shipped_dir()
    if not folder.is_dir():
        return []
    return sorted(p.name[: -len(SUFFIX)] for p in folder.iterdir() if p.name.endswith(SUFFIX))


def load_shipped(name: str) -> ModuleFile:
    if name not in shipped_names():
        raise ValueError(f"no shipped CoDi module '{name}' (shipped: "
                         f"{', '.join(shipped_names()) or 'none yet'})")
    source = f"shipped module '{name}'"
    text = _shipped_dir().joinpath(name + SUFFIX).read_text(encoding="utf-8")
    return ModuleFile.from_dict(parse_json(text, source), source=source)
