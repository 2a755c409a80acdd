"""Atomic writes: a crash never leaves a half-written file where a good one was, and a full
disk (or a file-size limit) is ``OutOfSpace`` with the previous version intact."""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

SPACE_ERRNOS = (errno.ENOSPC, errno.EFBIG, errno.EDQUOT)


class OutOfSpace(OSError):
    """No room to write a file: the disk or quota is full, or a file-size limit was hit."""


class CorruptLog(ValueError):
    """A JSON-lines log damaged before its last line: not a crash of this tool's appends
    (those tear only the last line, which is repaired), so nothing is guessed."""


def _out_of_space(err: BaseException) -> bool:
    if isinstance(err, OSError):
        return err.errno in SPACE_ERRNOS
    # writers in Rust (safetensors) report the OS error only in their message
    return any(f"(os error {n})" in str(err) for n in SPACE_ERRNOS)


def _space_error(path: Path, err: BaseException, kept: str) -> OutOfSpace:
    return OutOfSpace(
        errno.ENOSPC,
        f"no space to write {path} ({err}); {kept}. Free space (or raise the file-size "
        "limit), then resume: the same command again (with --resume for train and generate)",
    )


@contextlib.contextmanager
def space_errors_named(path: str | os.PathLike, kept: str):
    """Turn a full disk inside the block into ``OutOfSpace`` naming ``path`` and what is
    ``kept``, for writers whose own writes are atomic per file (zarr's chunks)."""
    try:
        yield
    except Exception as err:
        if _out_of_space(err):
            raise _space_error(Path(path), err, kept) from err
        raise


def atomic_write(path: str | os.PathLike, write: Callable[[Path], None]) -> None:
    """Call ``write(tmp_path)`` on a temporary file beside ``path``, fsync it, then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual mode
    try:
        write(Path(tmp))
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as err:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if _out_of_space(err):
            kept = "its previous version is intact" if path.exists() else "nothing was written"
            raise _space_error(path, err, kept) from err
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    atomic_write(path, lambda p: p.write_text(text))


def atomic_write_json(path: str | os.PathLike, obj: Any) -> None:
    atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def append_jsonl(path: str | os.PathLike, obj: Any) -> None:
    """Append one JSON line with a single write + fsync, so a record is whole or absent."""
    line = (json.dumps(obj, sort_keys=True) + "\n").encode()
    _drop_torn_tail(path)
    with open(path, "ab", buffering=0) as f:  # one write(2) of the whole line
        size = f.tell()
        try:
            if f.write(line) != len(line):
                raise OSError(errno.ENOSPC, "short write")
            os.fsync(f.fileno())
        except OSError as err:
            if not _out_of_space(err):
                raise
            f.truncate(size)
            raise _space_error(Path(path), err, "the records before this one are intact") from err


def _drop_torn_tail(path: str | os.PathLike) -> None:
    """Cut a partial last line left by a crash mid-append, so the next append starts clean."""
    if not os.path.exists(path):
        return
    with open(path, "rb+") as f:
        data = f.read()
        if data and not data.endswith(b"\n"):
            f.truncate(data.rfind(b"\n") + 1)


def read_jsonl(path: str | os.PathLike) -> list[Any]:
    """Read JSON lines; a torn last line (crash mid-append) is dropped, a torn middle line is an error."""
    lines = Path(path).read_text().splitlines()
    out = []
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            if i == len(lines) - 1:
                break
            raise CorruptLog(
                f"{path}: line {i + 1} is not valid JSON. Only a torn last line comes from "
                "an interrupted append; restore the file from a copy, or delete it and run "
                "what it recorded again"
            ) from None
    return out


@contextlib.contextmanager
def exclusive_lock(path: str | os.PathLike, busy: Callable[[], Exception]):
    """Hold an exclusive ``flock`` on ``path`` (created) for the block; raises ``busy()`` at
    once when another process holds it. The kernel drops the lock when its holder dies, so a
    killed run never blocks the next one. One lock per output: a dataset store, an
    evaluation log, a training run, a sweep."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise busy() from None
        yield
    finally:
        os.close(fd)  # closing drops the lock
