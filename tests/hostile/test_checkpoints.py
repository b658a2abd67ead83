"""Hostile checkpoints: ``cambrain evolve ... --resume BAD`` and runs that would overwrite.

Each bad file is made from a real generation-0 checkpoint of a tiny ``avoid_obstacle`` run
(made in-process, no simulation needed): cut, emptied, flipped, edited with and without
a fresh checksum, or rebuilt by hand as a zip with lying headers. Every one must be one
clean refusal (exit 2, 1-3 lines, under 10 s and 1 GiB) that names the file; a good
checkpoint and ``--force`` must still work, so the refusals are not vacuous.
"""

from __future__ import annotations

import functools
import io
import json
import struct
import tempfile
import zipfile
import zlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from cambrain.evolution.checkpoint import _digest
from cambrain.evolution.ga import Evolution, GAConfig
from cambrain.plugins.codi.tasks import AvoidObstacle

from .harness import HostileCase, cambrain, run_case

RUN = ("--population", "4", "--generations", "2", "--chunk", "2", "--param", "steps=10",
       "--param", "starts=1")
CKPT = "ck.npz"
RESUME = ("evolve", "avoid_obstacle", "--resume", CKPT, "--out", "m.json")


@functools.cache
def good() -> bytes:
    """A real checkpoint as ``cambrain evolve avoid_obstacle RUN`` writes at its start."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / CKPT
        Evolution(AvoidObstacle(steps=10, starts=1),
                  GAConfig(population=4, generations=2, seed=0, chunk=2), path).save()
        return path.read_bytes()


def members(data: bytes) -> dict[str, bytes]:
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        return {name: zf.read(name) for name in zf.namelist()}


def rezip(parts: dict[str, bytes], *, fresh_sum: bool) -> bytes:
    """The members as a zip again; ``fresh_sum``: recompute the checksum as a careful
    forger would (so only the contents checks can catch the edit)."""
    parts = dict(parts)
    if fresh_sum:
        parts["sha256"] = _digest({k: v for k, v in parts.items() if k != "sha256"}).encode()
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as zf:
        for name, data in parts.items():
            zf.writestr(name, data)
    return buf.getvalue()


def edit_meta(change: Callable[[dict], object], *, fresh_sum: bool) -> bytes:
    parts = members(good())
    meta = json.loads(parts["meta.json"])
    change(meta)
    parts["meta.json"] = json.dumps(meta).encode()
    return rezip(parts, fresh_sum=fresh_sum)


def with_member(name: str, data: bytes | None, *, fresh_sum: bool = True) -> bytes:
    parts = members(good())
    if data is None:
        del parts[name]
    else:
        parts[name] = data
    return rezip(parts, fresh_sum=fresh_sum)


def npy(array: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, array, allow_pickle=array.dtype.hasobject)
    return buf.getvalue()


def npy_claiming(shape: tuple[int, ...]) -> bytes:
    """A .npy header that claims ``shape`` of uint8, followed by 16 bytes."""
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": "|u1", "fortran_order": False, "shape": shape})
    return buf.getvalue() + bytes(16)


def flip(data: bytes, at: int) -> bytes:
    return data[:at] + bytes([data[at] ^ 0x40]) + data[at + 1:]


def flip_in(member: str) -> bytes:
    """One bit flipped in the middle of a member's stored bytes (zip's CRC now disagrees)."""
    data = good()
    start = data.index(members(data)[member])
    return flip(data, start + len(members(data)[member]) // 2)


def raw_zip(entries: list[tuple[str, bytes, int, int]], method: int = 8) -> bytes:
    """A zip built by hand, so its headers can lie: (name, stored bytes, crc, declared
    unpacked size) per member."""
    out, central = io.BytesIO(), io.BytesIO()
    for name, body, crc, size in entries:
        offset = out.tell()
        fields = (20, 0, method, 0, 0x21, crc, len(body), size, len(name), 0)
        out.write(struct.pack("<4s5H3L2H", b"PK\x03\x04", *fields) + name.encode() + body)
        central.write(struct.pack("<4s6H3L5H2L", b"PK\x01\x02", 20, *fields, 0, 0, 0, 0,
                                  offset) + name.encode())
    cd = central.getvalue()
    end = struct.pack("<4s4H2LH", b"PK\x05\x06", 0, 0, len(entries), len(entries), len(cd),
                      out.tell(), 0)
    return out.getvalue() + cd + end


@functools.cache
def zeros_deflated(mib: int) -> bytes:
    z = zlib.compressobj(1, zlib.DEFLATED, -15)
    block = bytes(2**20)
    return b"".join(z.compress(block) for _ in range(mib)) + z.flush()


def bomb(declared: int) -> bytes:
    """The good members, plus population.npy as 1 GiB of deflated zeros (4 MB on disk)
    whose header declares ``declared`` bytes."""
    parts = members(good())
    body = zeros_deflated(1024)
    entries = [(n, zlib.compress(d)[2:-4], zlib.crc32(d), len(d))
               for n, d in parts.items() if n != "population.npy"]
    return raw_zip([*entries, ("population.npy", body, 0, declared)])


def old_format() -> bytes:
    """A format-1 checkpoint, as cambrain wrote before checksums."""
    buf = io.BytesIO()
    np.savez(buf, __meta__=np.array(json.dumps({"version": 1})),
             population=np.zeros((4, 144), np.uint8))
    return buf.getvalue()


def case(name: str, data: bytes | Callable[[], bytes], *expect: str) -> HostileCase:
    """``evolve avoid_obstacle --resume ck.npz`` with ``data`` (or what it builds) there."""
    return HostileCase(name, RESUME, files=((CKPT, data() if callable(data) else data),),
                       expect=(CKPT, *expect))


def _population(meta: dict, n: int) -> None:
    meta["config"]["population"] = n


CASES = [
    case("checkpoint: empty file", b"", "is empty"),
    case("checkpoint: truncated to half", lambda: good()[: len(good()) // 2], "damaged"),
    case("checkpoint: truncated to 3 bytes", lambda: good()[:3], "not a checkpoint"),
    case("checkpoint: last byte cut", lambda: good()[:-1], "damaged"),
    case("checkpoint: plain text", b"population = 40\n", "not a checkpoint"),
    case("checkpoint: zip magic then noise", b"PK\x03\x04" + bytes(range(256)) * 8, "damaged"),
    case("checkpoint: bit flipped in the population", lambda: flip_in("population.npy"),
         "damaged"),
    case("checkpoint: bit flipped in the metadata", lambda: flip_in("meta.json"), "damaged"),
    case("checkpoint: bit flipped in the checksum", lambda: flip_in("sha256"), "damaged"),
    case("checkpoint: seed edited",
         lambda: edit_meta(lambda m: m["config"].update(seed=7), fresh_sum=False),
         "checksum does not match"),
    case("checkpoint: population size edited",
         lambda: edit_meta(lambda m: _population(m, 40), fresh_sum=False),
         "checksum does not match"),
    case("checkpoint: history edited",
         lambda: edit_meta(lambda m: m["history"].append(
             {"index": 0, "best": 0.9, "mean": 0.5, "seconds": 1.0}), fresh_sum=False),
         "checksum does not match"),
    case("checkpoint: population array replaced",
         lambda: with_member("population.npy", npy(np.ones((4, 144), np.uint8)),
                             fresh_sum=False), "checksum does not match"),
    case("checkpoint: checksum member removed",
         lambda: with_member("sha256", None, fresh_sum=False), "no sha256"),
    case("checkpoint: population size edited, checksum redone",
         lambda: edit_meta(lambda m: _population(m, 40), fresh_sum=True),
         "population is (4, 144)", "(40, 144)"),
    case("checkpoint: history edited, checksum redone",
         lambda: edit_meta(lambda m: m["history"].append(
             {"index": 0, "best": 0.9, "mean": 0.5, "seconds": 1.0}), fresh_sum=True),
         "history has 1 entries"),
    case("checkpoint: evaluations edited, checksum redone",
         lambda: edit_meta(lambda m: m.update(evaluations=12), fresh_sum=True),
         "12 evaluations"),
    case("checkpoint: generation past the end, checksum redone",
         lambda: edit_meta(lambda m: m.update(generation=9), fresh_sum=True),
         "generation 9 is outside 0..2"),
    case("checkpoint: a string where the population size goes",
         lambda: edit_meta(lambda m: _population(m, "4"), fresh_sum=True),
         "config.population", "must be int, got str"),
    case("checkpoint: true where the population size goes",
         lambda: edit_meta(lambda m: _population(m, True), fresh_sum=True),
         "config.population", "must be int, got bool"),
    case("checkpoint: config without the seed",
         lambda: edit_meta(lambda m: m["config"].pop("seed"), fresh_sum=True),
         "'config' must hold exactly"),
    case("checkpoint: no generation key",
         lambda: edit_meta(lambda m: m.pop("generation"), fresh_sum=True),
         "has no 'generation'"),
    case("checkpoint: random generator state garbled",
         lambda: edit_meta(lambda m: m["rng"].update(state={"state": "x", "inc": []}),
                           fresh_sum=True), "'rng'"),
    case("checkpoint: fitness before the last generation",
         lambda: with_member("fitness.npy", npy(np.zeros(4))),
         "fitness values before the last generation"),
    case("checkpoint: population of floats",
         lambda: with_member("population.npy", npy(np.zeros((4, 144)))),
         "of float64", "of uint8"),
    case("checkpoint: population of pickled objects",
         lambda: with_member("population.npy", npy(np.array([{"x": 1}] * 4, dtype=object))),
         "holds object; only numbers"),
    case("checkpoint: huge array claimed",
         lambda: with_member("population.npy", npy_claiming((10**12, 10**6))),
         "claims shape (1000000000000, 1000000)"),
    case("checkpoint: negative shape claimed",
         lambda: with_member("population.npy", npy_claiming((-1, 0))), "claims shape (-1, 0)"),
    case("checkpoint: population header garbage",
         lambda: with_member("population.npy", b"\x93NUMPY\x01\x00\x10\x00{'descr': ]]]    \n"),
         "bad header"),
    case("checkpoint: metadata is a list",
         lambda: with_member("meta.json", b"[1, 2, 3]"), "holds a list"),
    case("checkpoint: metadata not UTF-8",
         lambda: with_member("meta.json", b"\xff\xfe{\x00}\x00"), "not valid json"),
    case("checkpoint: metadata nested 100,000 deep",
         lambda: with_member("meta.json", b"[" * 100_000 + b"]" * 100_000), "not valid json"),
    case("checkpoint: NaN in the metadata",
         lambda: edit_meta(lambda m: m.update(seconds=float("nan")), fresh_sum=True),
         "not valid json"),
    case("checkpoint: a newer format",
         lambda: edit_meta(lambda m: m.update(format=3), fresh_sum=True), "is format 3"),
    case("checkpoint: the old format without checksum", old_format, "format 1"),
    case("checkpoint: a member too many",
         lambda: with_member("notes.txt", b"hello"), "unexpected notes.txt"),
    case("checkpoint: the task is another", lambda: edit_meta(
        lambda m: m.update(task="follow_light"), fresh_sum=True), "for task 'follow_light'"),
    case("checkpoint: the task parameters were edited, checksum redone", lambda: edit_meta(
        lambda m: m["task_params"].update(arena_sha="0" * 16), fresh_sum=True),
        "task parameters arena_sha"),
    HostileCase("checkpoint: a folder", RESUME, files=((f"{CKPT}/x", b""),),
                expect=(CKPT, "not a regular file")),
    HostileCase("checkpoint: /dev/zero", ("evolve", "avoid_obstacle", "--resume", "/dev/zero"),
                expect=("/dev/zero", "not a regular file")),
    HostileCase("evolve over an earlier run's default checkpoint", ("evolve", "avoid_obstacle",
                *RUN), files=(("runs/avoid_obstacle-seed0.ckpt.npz", b"x"),),
                expect=("runs/avoid_obstacle-seed0.ckpt.npz exists", "--force", "--resume")),
    HostileCase("evolve over an earlier run's --checkpoint", ("evolve", "avoid_obstacle", *RUN,
                "--checkpoint", "c.npz"), files=(("c.npz", b"x"),),
                expect=("c.npz exists", "--force", "--resume c.npz")),
    HostileCase("evolve over an earlier run's module file", ("evolve", "avoid_obstacle", *RUN,
                "--out", "m.json"), files=(("m.json", "{}"),),
                expect=("m.json exists", "--force")),
    HostileCase("evolve: --dask-timeout 0", ("evolve", "avoid_obstacle", *RUN, "--dask",
                "tcp://127.0.0.1:9", "--dask-timeout", "0"), expect=("--dask-timeout", "> 0")),
    HostileCase("evolve: --dask-timeout nan", ("evolve", "avoid_obstacle", *RUN, "--dask",
                "tcp://127.0.0.1:9", "--dask-timeout", "nan"), expect=("--dask-timeout",)),
    HostileCase("evolve: no Dask scheduler at the address", ("evolve", "avoid_obstacle", *RUN,
                "--dask", "tcp://127.0.0.1:9", "--dask-timeout", "1"),
                expect=("tcp://127.0.0.1:9", "cannot reach the scheduler")),
    HostileCase("resume into another run's checkpoint", (*RESUME, "--checkpoint", "other.npz"),
                files=((CKPT, good()), ("other.npz", b"x")),
                expect=("other.npz exists", "--force")),
]

# Bombs are built at test time (1 GiB of zeros takes a second or two to deflate).
BOMBS = {
    "checkpoint: zip bomb, honest header (1 GiB unpacked)": (2**30, "claims 1,073,741,824"),
    "checkpoint: zip bomb, header says 256 bytes": (256, "damaged"),
}


@pytest.mark.parametrize("case", CASES, ids=str)
def test_refused(case, tmp_path):
    run_case(case, tmp_path)


@pytest.mark.parametrize("name", sorted(BOMBS))
def test_zip_bombs_are_refused_unread(name, tmp_path):
    declared, expect = BOMBS[name]
    run_case(HostileCase(name, RESUME, files=((CKPT, bomb(declared)),),
                         expect=(CKPT, expect)), tmp_path)


def test_a_file_over_the_size_limit_is_refused_unread(tmp_path):
    """A sparse file of 600 MiB: refused on its size, before a byte is read."""
    with (tmp_path / CKPT).open("wb") as f:
        f.truncate(600 * 2**20)
    run_case(HostileCase("checkpoint over the limit", RESUME, expect=(CKPT, "at most")),
             tmp_path)


def test_the_good_checkpoint_resumes_and_force_replaces(tmp_path):
    """The source of every case above is accepted, and --force starts over on purpose."""
    (tmp_path / CKPT).write_bytes(good())
    answer = cambrain([*RESUME, "--json"], tmp_path, timeout=120)
    assert answer.code == 0, answer.describe()
    assert json.loads(answer.stdout)["population"] == 4
    answer = cambrain(["evolve", "avoid_obstacle", *RUN, "--checkpoint", CKPT, "--out",
                       "m.json", "--force", "--json"], tmp_path, timeout=120)
    assert answer.code == 0, answer.describe()
