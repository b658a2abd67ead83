"""Hostile scenario files and ``--set`` values: each gets exit 2 and one to three lines
naming the file, the key and what is allowed, within 10 s and 1 GiB.

Groups: encodings, special files, sizes, nesting, geometry, numbers, names, type
strictness, ``--set`` abuse. Most cases edit ``arenas/simple.toml``; the limits they
cross are stated in ``cambrain/core/limits.py``. Cases that need a FIFO or a symlink
loop are ordinary tests below.
"""

from __future__ import annotations

import os

import pytest

from cambrain.core import limits
from tests.conftest import ARENAS

from .harness import HostileCase, assert_refused, cambrain, run_case

SIMPLE = (ARENAS / "simple.toml").read_text()


def edit(old: str, new: str) -> str:
    """simple.toml with one fragment replaced (the fragment must be there)."""
    assert old in SIMPLE, old
    return SIMPLE.replace(old, new, 1)


def appended(text: str) -> str:
    return f"{SIMPLE}\n{text}\n"


def file_case(name: str, content: str | bytes, *expect: str, command: str = "check",
              extra: tuple[str, ...] = ()) -> HostileCase:
    """``cambrain check s.toml`` on a file with ``content``; the message names s.toml."""
    return HostileCase(name, (command, "s.toml", *extra), files=(("s.toml", content),),
                       expect=("s.toml", *expect))


def set_case(name: str, *sets: str, expect: tuple[str, ...] = (),
             command: str = "check") -> HostileCase:
    """``cambrain check simple.toml --set ...`` (a copy of simple.toml in the folder)."""
    argv: list[str] = [command, "s.toml"]
    for item in sets:
        argv += ["--set", item]
    return HostileCase(name, tuple(argv), files=(("s.toml", SIMPLE),), expect=expect)


START = "start = { at = [150, 150], heading = 45 }"
BATTERY = "battery = { initial = 2500, max = 2500, cost_per_step = 1, recharge_per_step = 2500 }"
REGION = "regions.recharge_area = { circle = [850, 850, 150] }"
LAMPS = "lamps = [ { at = [850, 850], reach = 600 } ]"
OBSTACLE = "{ box = [300, 400, 50, 200] }"
NAME = 'name = "simple"'
DEEP = 5000

ENCODINGS = [
    file_case("scenario in UTF-16 with a byte-order mark", SIMPLE.encode("utf-16"), "UTF-16"),
    file_case("scenario in UTF-16-LE without a byte-order mark", SIMPLE.encode("utf-16-le"),
              "UTF-16", "offset 1"),
    file_case("scenario in UTF-16-BE without a byte-order mark", SIMPLE.encode("utf-16-be"),
              "UTF-16", "offset 0"),
    file_case("invalid UTF-8 byte in the middle", SIMPLE.encode()[:200] + b"\xff"
              + SIMPLE.encode()[200:], "not valid UTF-8", "0xff", "offset 200"),
    file_case("Latin-1 comment", SIMPLE.encode() + "# café\n".encode("latin-1"),
              "not valid UTF-8", "0xe9"),
    file_case("UTF-8 sequence cut at the end of the file", SIMPLE.encode() + b"# \xe2\x82",
              "not valid UTF-8"),
    file_case("binary file (an ELF header)", b"\x7fELF\x02\x01\x01\x00" + bytes(range(256)),
              "binary", "NUL byte at offset 7"),
    file_case("NUL byte in a comment", SIMPLE.encode() + b"# \x00\n", "NUL byte"),
    file_case("control character in a string", edit(NAME, 'name = "sim\x07ple"'),
              "TOML syntax error"),
    file_case("empty file", "", "key 'scenario'", "required key is missing"),
]

SPECIAL_FILES = [
    HostileCase("/dev/zero as the scenario", ("check", "/dev/zero"),
                expect=("/dev/zero", "character device", "not a regular file")),
    HostileCase("/dev/urandom as the scenario", ("check", "/dev/urandom"),
                expect=("character device",)),
    HostileCase("/dev/null as the scenario", ("check", "/dev/null"),
                expect=("character device",)),
    HostileCase("a directory as the scenario", ("check", "."), expect=("directory",)),
    HostileCase("/dev/stdin fed by a pipe", ("check", "/dev/stdin"), stdin=SIMPLE.encode(),
                expect=("/dev/stdin", "FIFO")),
    HostileCase("/proc/self/environ (NUL-separated)", ("check", "/proc/self/environ"),
                expect=("binary",)),
    HostileCase("/proc/self/maps (text, not TOML)", ("check", "/proc/self/maps"),
                expect=("TOML syntax error",)),
    HostileCase("run on /dev/zero", ("run", "/dev/zero", "--no-rerun"),
                expect=("character device",)),
]

SIZES = [
    file_case("one byte over the 1 MiB limit", SIMPLE + "#" * (limits.MAX_FILE_BYTES + 1 -
                                                               len(SIMPLE.encode())),
              "limit is 1,048,576 bytes"),
    file_case("a 20 MiB file", SIMPLE + "#" * (20 << 20), "20,", "limit is 1,048,576 bytes"),
    file_case("an integer of 10,000 digits", edit("seed = 1", "seed = " + "7" * 10_000),
              "more than 4300 digits", "64-bit"),
    file_case("an integer beyond 64 bits", edit("seed = 1", "seed = 9223372036854775808"),
              "scenario.seed", "64-bit integer"),
    file_case("300 obstacles", edit(f"obstacles = [ {OBSTACLE},", "obstacles = [ "
                                    + "{ circle = [500, 500, 1] }, " * 300),
              "arena.obstacles", "limit is 256"),
    set_case("300 sensors through --set",
             "sensors={" + ", ".join(f's{i} = {{kind = "threshold", reading = "ir", '
                                     f'above = 1}}' for i in range(300)) + "}",
             expect=("sensors", "limit is 256")),
]

NESTING = [
    file_case("arrays nested 5,000 deep", appended(f"[extra]\nv = {'[' * DEEP}{']' * DEEP}"),
              "5000 deep", "limit is 32"),
    file_case("inline tables nested 5,000 deep",
              appended("[extra]\nv = " + "{a = " * DEEP + "1" + "}" * DEEP), "limit is 32"),
    file_case("a dotted key of 5,000 parts", appended("[extra]\n" + ".".join("a" * DEEP)
                                                       + " = 1"), "4999 deep", "limit is 32"),
    file_case("a table header of 5,000 parts", appended("[" + ".".join("a" * DEEP) + "]"),
              "limit is 32"),
    file_case("a megabyte-long dotted key (tomllib is quadratic in its parts)",
              appended("[extra]\n" + ".".join("a" * (limits.MAX_FILE_BYTES // 2 - 2000))
                       + " = 1"), "limit is 32"),
    file_case("a table header of 33 parts", appended("[" + ".".join("a" * 33) + "]"),
              "nested 33 deep", "limit is 32"),
    file_case("brackets in strings do not count as nesting, unclosed ones still refused",
              appended('[extra]\nv = "' + "[" * DEEP + '"\nw = ' + "[" * 40), "limit is 32"),
    file_case("a megabyte of unclosed escaped quotes", '"\\' * (limits.MAX_FILE_BYTES // 2 - 10),
              "TOML syntax error"),
    set_case("--set value nested 5,000 deep", f"arena.size={'[' * DEEP}{']' * DEEP}",
             expect=("arena.size", "limit is 32")),
    set_case("--set key of 5,000 parts", ".".join("a" * DEEP) + "=1",
             expect=("5000 parts", "limit is 32")),
    set_case("--set inline table holding a 5,000-part dotted key",
             "arena.x={" + ".".join("a" * DEEP) + " = 1}", expect=("limit is 32",)),
]

GEOMETRY = [
    file_case("obstacle box outside the room", edit(OBSTACLE, "{ box = [1200, 400, 50, 200] }"),
              "arena.obstacles[0].box", "outside the arena", "x 0..1000"),
    file_case("obstacle circle through a wall", edit("{ circle = [700, 300, 40] }",
                                                     "{ circle = [990, 300, 40] }"),
              "arena.obstacles[2].circle", "x 950..1030"),
    file_case("obstacle at negative coordinates", edit(OBSTACLE, "{ box = [-300, 400, 50, 200] }"),
              "arena.obstacles[0].box", "outside the arena"),
    file_case("lamp outside the room", edit(LAMPS, "lamps = [ { at = [5000, 850] } ]"),
              "arena.lamps[0].at", "outside the arena"),
    file_case("recharge region outside the room",
              edit(REGION, "regions.recharge_area = { box = [900, 900, 200, 200] }"),
              "arena.regions.recharge_area.box", "outside the arena"),
    file_case("start inside an obstacle", edit(START, "start = { at = [320, 500] }"),
              "robot.start.at", "overlaps"),
    file_case("start with the body through a wall", edit(START, "start = { at = [10, 500] }"),
              "robot.start.at", "radius 27.5"),
    file_case("start outside the room", edit(START, "start = { at = [1500, 500] }"),
              "robot.start.at", "outside the arena"),
    file_case("region of zero radius", edit(REGION, "regions.recharge_area = "
                                                    "{ circle = [850, 850, 0] }"),
              "recharge_area.circle", ">= 1 mm"),
    file_case("obstacle of negative width", edit(OBSTACLE, "{ box = [300, 400, -50, 200] }"),
              "arena.obstacles[0].box", ">= 1 mm"),
    file_case("room of 10 mm", edit("size = [1000, 1000]", "size = [10, 1000]"),
              "arena.size[0]", "100 <= value"),
]

NUMBERS = [
    file_case("battery of 1e308", edit(BATTERY, "battery = { initial = 1e308, max = 1e308 }"),
              "robot.battery.initial", "1e+09"),
    file_case("battery cost nan", edit(BATTERY, "battery = { cost_per_step = nan }"),
              "robot.battery.cost_per_step", "nan is not allowed"),
    file_case("battery recharge -inf", edit(BATTERY, "battery = { recharge_per_step = -inf }"),
              "recharge_per_step", "finite"),
    file_case("heading inf", edit(START, "start = { at = [150, 150], heading = inf }"),
              "robot.start.heading", "finite"),
    file_case("heading 1e308", edit(START, "start = { at = [150, 150], heading = 1e308 }"),
              "robot.start.heading", "-360 <= value <= 360"),
    set_case("dt of 1e-300 s", "scenario.dt=1e-300", expect=("scenario.dt", "0.001 <= value")),
    set_case("dt of 10 s (the robot would leave the room)", "scenario.dt=10",
             expect=("scenario.dt", "value <= 1")),
    file_case("lamp reach 1e308", edit(LAMPS, "lamps = [ { at = [850, 850], reach = 1e308 } ]"),
              "arena.lamps[0].reach", "1e+07"),
    set_case("behaviour gain 1e308", "behaviors.going_straight.gain=1e308",
             expect=("behaviors.going_straight.gain", "1e+06")),
    set_case("behaviour priority -inf", "behaviors.going_straight.priority=-inf",
             expect=("behaviors.going_straight.priority", "finite")),
    set_case("arbiter parameter 1e308", "arbiter.pi=1e308", expect=("arbiter.pi", "1e+12")),
    set_case("noise amplitude nan", "backend.noise.ir=nan", expect=("backend.noise.ir",)),
    HostileCase("run --steps 10^12", ("run", "s.toml", "--no-rerun", "--steps", str(10**12)),
                files=(("s.toml", SIMPLE),), expect=("scenario.max_steps", "100000000")),
    set_case("arena 10^7 mm wide", "arena.size=[1e7, 1000]", expect=("arena.size[0]", "1e+06")),
]

NAMES = [
    file_case("scenario name ../../escape", edit(NAME, 'name = "../../escape"'),
              "scenario.name", "letters, digits"),
    file_case("scenario name empty", edit(NAME, 'name = ""'), "scenario.name", "1-64"),
    file_case("scenario name with NUL", edit(NAME, 'name = "a\\u0000b"'), "scenario.name"),
    file_case("scenario name with a slash", edit(NAME, 'name = "runs/x"'), "scenario.name"),
    file_case("scenario name starting with a dot", edit(NAME, 'name = ".hidden"'),
              "scenario.name", "not starting with '.'"),
    file_case("scenario name of 65 characters", edit(NAME, f'name = "{"n" * 65}"'),
              "scenario.name", "1-64"),
    HostileCase("run refuses a name escaping runs/", ("run", "s.toml"),
                files=(("s.toml", edit(NAME, 'name = "../../x"')),), expect=("scenario.name",)),
    file_case("behaviour name with a slash", appended('[behaviors."a/b"]\nkind = "go_straight"'),
              'behaviors."a/b"', "letters, digits"),
    file_case("sensor name with a space", edit("nothing_around   =", '"nothing around" ='),
              "sensors", "not allowed"),
    file_case("region name with a newline",
              edit(REGION, 'regions."re\\ncharge" = { circle = [850, 850, 150] }'),
              "arena.regions", "not allowed"),
    file_case("goal name empty", edit("full_battery     =", '"" ='), "goals", "not allowed"),
    file_case("behaviour name of 1,000 characters",
              appended(f'[behaviors.{"b" * 1000}]\nkind = "go_straight"'), "1-64"),
]

TYPES = [
    set_case("max_steps 2.9", "scenario.max_steps=2.9", expect=("expected an integer",)),
    set_case("seed true", "scenario.seed=true", expect=("scenario.seed", "expected an integer")),
    set_case("protected 'false' (a string)", "goals.full_battery.protected='false'",
             expect=("goals.full_battery.protected", "true or false")),
    set_case("dt as a string", "scenario.dt='0.1'", expect=("scenario.dt", "string '0.1'")),
    set_case("arena size as a table", "arena.size={w = 1000, h = 1000}",
             expect=("arena.size", "expected a list of 2 numbers")),
    set_case("preconditions a string", "behaviors.going_straight.preconditions='nothing_around'",
             expect=("expected a list of strings, got string 'nothing_around'",)),
    set_case("start heading a boolean", "robot.start.heading=true",
             expect=("robot.start.heading", "boolean")),
    set_case("arena a list", "arena=[]", expect=("key 'arena'", "expected a table")),
]

SET_ABUSE = [
    set_case("--set without '='", "scenario.seed", expect=("key.path=value",)),
    set_case("--set with an empty key", "=5", expect=("empty key",)),
    set_case("--set through a value", "scenario.name.x=1", expect=("is not a table",)),
    set_case("--set unknown top-level key", "zzz=1", expect=("unknown key 'zzz'",)),
    set_case("--set 100,000-character name", "scenario.name=" + "n" * 100_000,
             expect=("scenario.name", "1-64")),
    set_case("--set an unknown arbiter kind", "arbiter.kind=telepathy",
             expect=("arbiter.kind", "known kinds")),
    set_case("--set value smuggling a second table", 'scenario.seed=1\n[arbiter]\nkind = "x"',
             expect=("scenario.seed", "expected an integer, got string")),
    set_case("--set integer beyond 64 bits", "scenario.seed=1" + "0" * 30,
             expect=("scenario.seed", "64-bit")),
]

CASES = [*ENCODINGS, *SPECIAL_FILES, *SIZES, *NESTING, *GEOMETRY, *NUMBERS, *NAMES, *TYPES,
         *SET_ABUSE]


@pytest.mark.parametrize("case", CASES, ids=str)
def test_refused(case, tmp_path):
    run_case(case, tmp_path)


def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path):
    os.mkfifo(tmp_path / "pipe.toml")
    assert_refused(cambrain(["check", "pipe.toml"], tmp_path), "pipe.toml", "FIFO")


def test_a_symlink_loop_is_refused(tmp_path):
    os.symlink("loop.toml", tmp_path / "loop.toml")
    assert_refused(cambrain(["check", "loop.toml"], tmp_path), "loop.toml",
                   "cannot read scenario file")


def test_a_refused_name_writes_nothing(tmp_path):
    """``run`` with ``scenario.name = "../x"`` stops before a recording is opened."""
    (tmp_path / "work").mkdir()
    (tmp_path / "work" / "s.toml").write_text(edit(NAME, 'name = "../x"'))
    assert_refused(cambrain(["run", "s.toml", "--steps", "3"], tmp_path / "work"))
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["s.toml", "work"]


def test_the_limit_is_exact(tmp_path):
    """A file of exactly MAX_FILE_BYTES is read (and checked); one byte more is refused."""
    text = SIMPLE + "#" * (limits.MAX_FILE_BYTES - len(SIMPLE.encode()) - 1) + "\n"
    assert len(text.encode()) == limits.MAX_FILE_BYTES
    (tmp_path / "s.toml").write_text(text)
    answer = cambrain(["check", "s.toml"], tmp_path)
    assert answer.code == 0, answer.describe()
