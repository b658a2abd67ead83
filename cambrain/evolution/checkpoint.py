"""Evolution checkpoints: one zip file (``.npz``) per run, replaced atomically every generation.

Format 2, every member stored uncompressed (``np.load`` still opens it for a look)::

    meta.json        the run's settings and state: a UTF-8 JSON object with "format": 2
    population.npy   arrays in NumPy's .npy format, plain numeric dtypes only
    fitness.npy      (only once the last generation is evaluated)
    sha256           hex SHA-256 over the other members: name, NUL, 8-byte length, bytes,
                     in name order

Reading trusts nothing in the file. In order: it is a regular file of at most
:data:`MAX_BYTES`; it is a zip holding exactly these members, whose declared sizes are
within bounds (a member is never read past its declared size, so a compression bomb
yields at most that many bytes); the checksum matches; ``meta.json`` is a JSON object of the
right format; each array's header (dtype, shape) accounts for exactly the bytes that follow
it. Only then is anything built from the file. Whatever is wrong is one
:class:`CheckpointError` naming the file and the fault, in time and memory bounded by the
file's size. Whether the *contents* agree with the run (shapes, history, settings) is for
:meth:`~cambrain.evolution.Evolution.resume` to check.
"""

from __future__ import annotations

import hashlib
import hmac
import io
import json
import math
import stat
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from cambrain.core.atomic import atomic_open
from cambrain.core.errors import CambrainError

FORMAT = 2
#: The largest checkpoint read, in bytes, on disk and decompressed (a population of 1,000
#: genomes of 64^3 one-byte segments fits; anything larger is refused unread).
MAX_BYTES = 512 * 2**20
MAX_META_BYTES = 16 * 2**20
ARRAYS = ("population", "fitness")
_META, _SUM = "meta.json", "sha256"
_REQUIRED = {_META, _SUM, "population.npy"}
_ALLOWED = _REQUIRED | {f"{name}.npy" for name in ARRAYS}
_DTYPE_KINDS = "iuf"  # ints and floats: nothing that needs pickle or has fields


class CheckpointError(CambrainError, ValueError):
    """A checkpoint that cannot be trusted: damaged, edited, foreign, or not for this run."""

    def __init__(self, path: str | Path, problem: str) -> None:
        self.path, self.problem = str(path), problem
        super().__init__(f"checkpoint {path}: {problem}")


def save_checkpoint(path: str | Path, arrays: Mapping[str, np.ndarray], meta: dict[str, Any],
                    *, exclusive: bool = False) -> None:
    """Replace the checkpoint atomically: a crash leaves the previous generation's.
    ``exclusive``: refuse (``FileExistsError``) if a file is already there."""
    members = {_META: json.dumps({**meta, "format": FORMAT}, allow_nan=False).encode()}
    for name, array in arrays.items():
        if name not in ARRAYS:
            raise ValueError(f"checkpoints hold the arrays {ARRAYS}, not '{name}'")
        buf = io.BytesIO()
        np.lib.format.write_array(buf, np.ascontiguousarray(array), allow_pickle=False)
        members[f"{name}.npy"] = buf.getvalue()
    members[_SUM] = _digest(members).encode()
    with atomic_open(path, "wb", exclusive=exclusive) as f, \
            zipfile.ZipFile(f, "w", zipfile.ZIP_STORED) as zf:
        for name, data in members.items():
            zf.writestr(zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0)), data)


def load_checkpoint(path: str | Path, max_bytes: int = MAX_BYTES
                    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The arrays and the metadata of a checkpoint that passes every check above."""
    path = Path(path)
    size = _regular_size(path)
    if size > max_bytes:
        raise CheckpointError(path, f"is {size:,} bytes; a checkpoint is at most {max_bytes:,}")
    with path.open("rb") as f:
        if f.read(4) != b"PK\x03\x04":
            raise CheckpointError(path, "is not a checkpoint (not a zip file)")
        f.seek(0)
        members = _read_members(f, path, max_bytes)
    expected = _digest({k: v for k, v in members.items() if k != _SUM})
    if not hmac.compare_digest(bytes(members[_SUM]).strip(), expected.encode()):
        raise CheckpointError(path, "the checksum does not match: the file was changed or "
                                    "damaged after it was written")
    meta = _meta(members[_META], path)
    arrays = {name: _array(members[f"{name}.npy"], path, f"{name}.npy")
              for name in ARRAYS if f"{name}.npy" in members}
    return arrays, meta


def _regular_size(path: Path) -> int:
    try:
        st = path.stat()
    except FileNotFoundError:
        raise CheckpointError(path, "no such file") from None
    if not stat.S_ISREG(st.st_mode):
        raise CheckpointError(path, "is not a regular file")
    if st.st_size == 0:
        raise CheckpointError(path, "is empty")
    return st.st_size


def _read_members(f: io.BufferedReader, path: Path, max_bytes: int) -> dict[str, bytearray]:
    """Every member, each read to at most its declared size; damage is a CheckpointError."""
    try:
        with zipfile.ZipFile(f) as zf:
            infos = zf.infolist()
            _check_listing(infos, path, max_bytes)
            return {info.filename: _read_member(zf, info, path) for info in infos}
    except CheckpointError:
        raise
    except Exception as exc:  # zipfile and zlib raise many kinds on damaged input
        raise CheckpointError(path, f"is damaged or cut short ({type(exc).__name__}: "
                                    f"{exc})") from None


def _check_listing(infos: list[zipfile.ZipInfo], path: Path, max_bytes: int) -> None:
    names = [info.filename for info in infos]
    if "__meta__.npy" in names:
        raise CheckpointError(path, f"was written by an older cambrain (format 1); this one "
                                    f"reads format {FORMAT}: start the run again")
    if len(set(names)) != len(names):
        raise CheckpointError(path, "lists a member twice")
    unknown = sorted(set(names) - _ALLOWED)
    missing = sorted(_REQUIRED - set(names))
    if unknown or missing:
        what = [f"unexpected {', '.join(unknown)}"] if unknown else []
        what += [f"no {', '.join(missing)}"] if missing else []
        raise CheckpointError(path, f"is not a cambrain checkpoint ({'; '.join(what)})")
    total = 0
    for info in infos:
        if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
            raise CheckpointError(path, f"{info.filename} uses an unsupported compression")
        if info.flag_bits & 0x1:
            raise CheckpointError(path, f"{info.filename} is encrypted")
        limit = MAX_META_BYTES if info.filename == _META else max_bytes
        total += info.file_size
        if info.file_size > limit or total > max_bytes:
            raise CheckpointError(path, f"{info.filename} claims {info.file_size:,} bytes "
                                        f"unpacked; at most {min(limit, max_bytes):,} are read")


def _read_member(zf: zipfile.ZipFile, info: zipfile.ZipInfo, path: Path) -> bytearray:
    buf = bytearray(info.file_size)
    with zf.open(info) as member:
        got = member.readinto(buf)
        if got != info.file_size or member.read(1):
            raise CheckpointError(path, f"{info.filename} is not the size it declares")
    return buf


def _digest(members: Mapping[str, bytes | bytearray]) -> str:
    h = hashlib.sha256()
    for name in sorted(members):
        data = members[name]
        h.update(name.encode() + b"\0" + len(data).to_bytes(8, "little"))
        h.update(data)
    return h.hexdigest()


def _meta(raw: bytearray, path: Path) -> dict[str, Any]:
    def no_constant(word: str) -> None:
        raise ValueError(f"{word} is not a number JSON allows")

    try:
        meta = json.loads(raw.decode("utf-8"), parse_constant=no_constant)
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise CheckpointError(path, f"meta.json is not valid JSON ({str(exc)[:120]})") from None
    if not isinstance(meta, dict):
        raise CheckpointError(path, f"meta.json holds a {type(meta).__name__}, not an object")
    if meta.get("format") != FORMAT:
        raise CheckpointError(path, f"is format {meta.get('format')!r}; this cambrain reads "
                                    f"format {FORMAT}")
    _check_numbers(meta, "", path)
    return meta


#: Every integer in meta.json is a 64-bit seed or count (but the 128-bit words of the
#: generator's state under ``rng``); every float (fitness, seconds, rates) is finite and at
#: most this in size: a forged 10**400 is refused at load.
MAX_META_INT = 2**63 - 1
MAX_RNG_INT = 2**128 - 1
MAX_META_FLOAT = 1e12


def _check_numbers(value: Any, key: str, path: Path) -> None:
    """Range-check every number of the metadata (its nesting is bounded by the parser)."""
    if isinstance(value, dict):
        for k, v in value.items():
            _check_numbers(v, f"{key}.{k}" if key else str(k), path)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            _check_numbers(v, f"{key}[{i}]", path)
    elif isinstance(value, bool):
        return
    elif isinstance(value, int):
        rng = key == "rng" or key.startswith("rng.")
        if not -MAX_META_INT <= value <= (MAX_RNG_INT if rng else MAX_META_INT):
            raise CheckpointError(path, f"meta.json '{key}': an integer of "
                                        f"{len(str(abs(value)))} digits; allowed: at most "
                                        f"{'2^128' if rng else '2^63'} - 1 in size")
    elif isinstance(value, float) and not abs(value) <= MAX_META_FLOAT:
        raise CheckpointError(path, f"meta.json '{key}': {value:g} is out of range; allowed: "
                                    f"a finite number at most {MAX_META_FLOAT:g} in size")


def _array(raw: bytearray, path: Path, name: str) -> np.ndarray:
    """The array a .npy member holds, after its header is checked against its bytes."""
    head = io.BytesIO(bytes(raw[:65536 + 16]))
    try:
        version = np.lib.format.read_magic(head)
        read_header = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                       else np.lib.format.read_array_header_2_0)
        shape, fortran, dtype = read_header(head)
    except Exception as exc:  # numpy parses the header with tokenize and literal_eval
        raise CheckpointError(path, f"{name} has a bad header ({str(exc)[:120]})") from None
    if dtype.kind not in _DTYPE_KINDS or dtype.fields is not None or dtype.hasobject:
        raise CheckpointError(path, f"{name} holds {dtype}; only numbers are allowed")
    if any(n < 0 for n in shape):
        raise CheckpointError(path, f"{name} claims shape {tuple(shape)}")
    count = math.prod(shape)
    have = len(raw) - head.tell()
    if count * dtype.itemsize != have:
        raise CheckpointError(path, f"{name} claims shape {tuple(shape)} of {dtype} "
                                    f"({count * dtype.itemsize:,} bytes) but holds {have:,}")
    array = np.frombuffer(raw, dtype=dtype, count=count, offset=head.tell())
    return array.reshape(shape, order="F" if fortran else "C")
