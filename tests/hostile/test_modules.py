"""Hostile CoDi module files: a scenario names one, ``cambrain check`` must refuse it cleanly.

Groups: reading (special files, size, encodings, JSON syntax, nesting, NaN), strict
conversion (one type per key, ranges, list lengths, unknown keys) and cost (cells, growth
steps, signalling steps per control step). Each case writes ``s.toml`` (the simple arena
with its obstacle avoider swapped for ``m.json``, or another module path) next to the file.
"""

from __future__ import annotations

import base64
import copy
import itertools
import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from cambrain.plugins.codi import Chromosome, IOMapping, ModuleFile
from cambrain.plugins.codi.directions import OFFSETS
from tests.conftest import ARENAS

from .harness import SECONDS, HostileCase, cambrain, run_case

SHIPPED = Path(__file__).resolve().parents[2] / "cambrain/plugins/codi/shipped"
SIMPLE = (ARENAS / "simple.toml").read_text()


def scenario(module: str = "m.json") -> str:
    """The simple arena, its obstacle avoider driven by ``module``."""
    text = SIMPLE.replace('module = "avoid_obstacle"', f"module = {json.dumps(module)}", 1)
    assert text != SIMPLE
    return text


def shipped(name: str = "avoid_obstacle") -> dict[str, Any]:
    return json.loads((SHIPPED / f"{name}.json").read_text())


def mutated(path: tuple[str | int, ...], value: Any, *, delete: bool = False) -> dict[str, Any]:
    """The shipped obstacle avoider with one key set (or deleted)."""
    d = copy.deepcopy(shipped())
    node = d
    for part in path[:-1]:
        node = node[part]
    if delete:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return d


def snake(ranges: list[range]) -> list[tuple[int, ...]]:
    """A path through every cell of a box, each cell next to the one before (boustrophedon,
    the first axis fastest)."""
    if len(ranges) == 1:
        return [(v,) for v in ranges[0]]
    inner, out = snake(ranges[:-1]), []
    for k, v in enumerate(ranges[-1]):
        out += [(*c, v) for c in (inner if k % 2 == 0 else inner[::-1])]
    return out


def serpentine(space: tuple[int, ...]) -> ModuleFile:
    """A module whose one axon grows along a path through (almost) every cell, one cell per
    growth step: growth takes about as many steps as the space has cells. A neuron at the
    origin fires east into the path (x >= 1, y <= Y-3); the I/O cells sit in row Y-1, apart
    from it. Needs X >= 20 in 2-D, X >= 16 in 3-D."""
    X, Y = space[0], space[1]
    mask = np.zeros(space, np.uint8)
    seed = np.zeros(space, bool)
    origin = (0,) * len(space)
    seed[origin] = True
    mask[origin] = 2  # a neuron's gate is mask % faces: 2 = E
    path = snake([range(1, X), range(Y - 2), *[range(s) for s in space[2:]]])
    for here, there in itertools.pairwise(path):
        step = tuple(b - a for a, b in zip(here, there, strict=True))
        mask[here] = 1 << OFFSETS.index((next(i for i, s in enumerate(step) if s),
                                          sum(step)))
    rest = (0,) * (len(space) - 2)
    if len(space) == 2:
        inputs = [(2 * i, Y - 1) for i in range(8)]
        outputs = [(16, Y - 1), (18, Y - 1)]
    else:
        inputs = [(2 * i, Y - 1, *rest) for i in range(8)]
        outputs = [(0, Y - 1, 2, *rest[1:]), (2, Y - 1, 2, *rest[1:])]
    chrom = Chromosome(seed[None], mask[None], np.zeros((1, *space), bool))
    return ModuleFile(chrom, IOMapping(inputs=inputs, outputs=outputs),
                      made={"task": "serpentine"})


def as_json(d: Any) -> str:
    return json.dumps(d, indent=1)


def case(name: str, module: str | bytes, *expect: str, path: str = "m.json") -> HostileCase:
    """``check`` of a scenario naming the module file ``path`` with this content."""
    return HostileCase(name, ("check", "s.toml"), (("s.toml", scenario(path)), (path, module)),
                       expect=(path, *expect))


def changed(name: str, key: tuple[str | int, ...], value: Any, *expect: str) -> HostileCase:
    return case(name, as_json(mutated(key, value)), *expect)


def _big_space(space: list[int]) -> dict[str, Any]:
    return mutated(("space",), space)


def _over_the_size_limit() -> str:
    """A 1,000 x 1,000 module: 1.3 MB of base64, like the issue's serpentine."""
    d = _big_space([1000, 1000])
    d["chromosome"]["data"] = base64.b64encode(bytes(1000 * 1000)).decode()
    return as_json(d)


GOOD = as_json(shipped())
_SERPENTINE = serpentine((128, 128)).to_dict()

CASES = [
    # reading: special files, size, encodings, syntax, nesting, literals
    case("module: empty file", "", "empty"),
    HostileCase("module: /dev/zero", ("check", "s.toml"), (("s.toml", scenario("/dev/zero")),),
                expect=("/dev/zero", "not a regular file")),
    HostileCase("module: a directory", ("check", "s.toml"),
                (("s.toml", scenario("d")), ("d/x.json", GOOD)), expect=("d", "directory")),
    case("module: 1.3 MB (over the size limit)", _over_the_size_limit(), "1,048,576"),
    case("module: invalid UTF-8", GOOD.encode().replace(b'"ir"', b'"\xff\xfe"'), "UTF-8",
         "0xff"),
    case("module: UTF-16", GOOD.encode("utf-16"), "UTF-16"),
    case("module: binary", bytes(np.random.default_rng(9).integers(0, 256, 3000, np.uint8)),
         "binary"),
    case("module: JSON syntax error", GOOD.replace('"torus"', "torus", 1), "line", "column"),
    case("module: JSON list, not an object", "[1, 2, 3]", "not a JSON object"),
    case("module: JSON number, not an object", "42", "not a JSON object"),
    case("module: nested 5,000 deep", "[" * 5000 + "]" * 5000, "deep", "32"),
    case("module: NaN literal", GOOD.replace('"threshold": 2', '"threshold": NaN'), "NaN"),
    case("module: 1e999 overflows", GOOD.replace('"threshold": 2', '"threshold": 1e999'),
         "finite"),
    case("module: key given twice", GOOD.replace('"threshold": 2', '"threshold": 2, '
                                                                    '"threshold": 3'), "twice"),
    changed("module: another format", ("format",), "cambrain.scenario", "not a CoDi module"),
    changed("module: version 2", ("version",), 2, "version"),
    # strict conversion: one type per key, ranges, lengths, unknown keys
    changed("module: torus is the string false", ("torus",), "false", "torus", "boolean"),
    changed("module: threshold 2.9", ("threshold",), 2.9, "threshold", "not an integer"),
    changed("module: threshold 9", ("threshold",), 9, "threshold", "1..8"),
    changed("module: space of one side", ("space",), [144], "space", "2 or 3"),
    changed("module: space side 12.0", ("space",), [12.0, 12], "space[0]", "integer"),
    changed("module: unknown top-level key", ("colour",), "red", "colour", "unknown"),
    changed("module: misspelt io key", ("io", "steps_per_actoin"), 12, "steps_per_actoin",
            "did you mean 'steps_per_action'"),
    changed("module: io.reading sonar", ("io", "reading"), "sonar", "io.reading", '"ir"'),
    case("module: 7 input cells", as_json(mutated(("io", "inputs"), shipped()["io"]["inputs"][:7])),
         "io.inputs", "8 cells"),
    changed("module: output cell outside the space", ("io", "outputs", 1), [10, 12],
            "io.outputs[1][1]", "0..11"),
    changed("module: output cell is an input cell", ("io", "outputs", 0), [1, 0],
            "io.outputs[0]", "different"),
    changed("module: input_rate 0", ("io", "input_rate"), 0, "io.input_rate", "(0.0, 1.0]"),
    changed("module: silent speed 2", ("io", "silent"), 2, "io.silent", "[-1.0, 1.0]"),
    changed("module: steps_per_action true", ("io", "steps_per_action"), True,
            "io.steps_per_action", "not an integer"),
    changed("module: chromosome not base64", ("chromosome", "data"), "!" * 192,
            "chromosome.data", "base64"),
    changed("module: chromosome too short", ("chromosome", "data"), "AAAA",
            "chromosome.data", "192"),
    changed("module: chromosome encoding hex", ("chromosome", "encoding"), "hex",
            "chromosome.encoding", "base64"),
    changed("module: 2-D segment with a 3-D growth bit", ("chromosome", "data"),
            "MAAA" * 48, "chromosome.data", "2-D"),
    changed("module: made is a list", ("made",), [1], "made", "not a JSON object"),
    case("module: no chromosome", as_json(mutated(("chromosome",), None, delete=True)),
         "chromosome", "missing"),
    # cost: cells, growth, signalling
    case("module: 10^4 x 10^4 space", as_json(_big_space([10_000, 10_000])), "space",
         "16,384"),
    case("module: 4-D space", as_json(_big_space([4, 4, 4, 4])), "space", "2 or 3"),
    case("module: 30^3 space", as_json(_big_space([30, 30, 30])), "27,000 cells"),
    changed("module: steps_per_action 10^6", ("io", "steps_per_action"), 10**6,
            "io.steps_per_action", "1..1024"),
    case("module: 128 x 128 serpentine (growth cap)", as_json(_SERPENTINE), "still growing",
         "1,024 growth steps"),
    case("module: 128 x 128 cells x 512 signalling steps",
         as_json({**_SERPENTINE, "io": {**_SERPENTINE["io"], "steps_per_action": 512}}),
         "io.steps_per_action", "2,097,152"),
    HostileCase("module: name with a NUL byte", ("check", "s.toml"),
                (("s.toml", scenario("m\u0000.json")),), expect=("module", "NUL")),
    HostileCase("module: no such file", ("check", "s.toml"), (("s.toml", scenario("m.json")),),
                expect=("m.json", "neither a shipped module")),
]


@pytest.mark.parametrize("case", CASES, ids=str)
def test_refused(case, tmp_path):
    run_case(case, tmp_path)


def test_a_fifo_module_is_refused_without_blocking(tmp_path):
    (tmp_path / "s.toml").write_text(scenario("pipe"))
    os.mkfifo(tmp_path / "pipe")  # no writer: a blocking open would hang
    answer = cambrain(["check", "s.toml"], tmp_path)
    assert "FIFO" in answer.stderr and answer.code == 2, answer.describe()


def test_the_serpentine_really_grows_one_cell_per_step():
    from cambrain.plugins.codi import grow

    for space, path in (((24, 10), 23 * 8), ((16, 5, 3), 15 * 3 * 3)):
        module = serpentine(space)
        grown = grow(module.chromosome, module.io)
        assert grown.converged[0] and grown.steps[0] >= path  # one path cell per step


def test_the_largest_module_that_passes_is_quick(tmp_path):
    """Worst cases at the limits: a 64 x 64 serpentine grows to its end (3,906 steps, never
    cut), a 128 x 128 one at its 1,024-step cap; both answer well within the bar."""
    (tmp_path / "s.toml").write_text(scenario("m.json"))
    (tmp_path / "m.json").write_text(as_json(serpentine((64, 64)).to_dict()))
    answer = cambrain(["check", "s.toml"], tmp_path)
    assert answer.code == 0 and answer.seconds < SECONDS, answer.describe()
