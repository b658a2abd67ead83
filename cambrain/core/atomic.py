"""Atomic file writes: a reader, or a crash, sees the old file or the new one, never half."""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from .errors import CambrainError
from .limits import FILE_KINDS


def replaceable(path: str | Path) -> Path:
    """The file a replacing writer may put at ``path``: the target of a symbolic link
    (replacing the link would cut it), and only a regular file or a new name, because
    renaming over a device, FIFO, socket or folder destroys something that is not ours
    (``--out /dev/full`` would replace the device node). Raises CambrainError."""
    target = Path(path)
    if target.is_symlink():
        target = Path(os.path.realpath(target))
    try:
        mode = os.stat(target).st_mode
    except OSError:  # nothing there, or no way there: the writer itself says why
        return target
    if not stat.S_ISREG(mode):
        kind = FILE_KINDS.get(stat.S_IFMT(mode), "not a regular file")
        raise CambrainError(f"{path} is {kind}, not a regular file: give a file name "
                            f"to write (nothing was replaced)")
    return target


def why_not_writable(path: Path, exc: OSError) -> str:
    """The reason a file cannot be made at ``path``, for people: "File exists" from mkdir
    means that a folder on the way is a file."""
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                return f"{parent} is a file, not a folder"
            break
    return exc.strerror or str(exc)


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "wb", *, exclusive: bool = False) -> Iterator[IO]:
    """Write to a temporary file in the target's folder, fsync, then ``os.replace``.

    ``exclusive``: the file must not exist yet; the temporary file is hard-linked into
    place, so of two writers racing for one name exactly one wins and the other gets
    ``FileExistsError`` (nothing is replaced).
    """
    path = replaceable(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the usual permissions
        with os.fdopen(fd, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        if exclusive:
            _link_new(tmp, path)
        else:
            os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _link_new(tmp: str, path: Path) -> None:
    """Put ``tmp`` at ``path`` only if nothing is there (``link`` fails on an existing name)."""
    try:
        os.link(tmp, path)
    except FileExistsError:
        raise
    except OSError:  # a file system without hard links: check, then replace (a small race)
        if path.exists():
            raise FileExistsError(17, "File exists", str(path)) from None
        os.replace(tmp, path)
        return
    os.unlink(tmp)
