"""Atomic file writes: write under a temporary name in the target directory, then ``os.replace``.

A reader never sees a half-written file: either the previous file (or none) or the complete new
one.  ``os.replace`` is atomic on POSIX and Windows when source and target are on the same file
system, which is why the temporary file lives in the target's own directory.  The data are
flushed to disk (``fsync``) before the rename, so a crash cannot leave a renamed but empty file.
"""
from __future__ import annotations

import contextlib
import csv
import io
import json
import logging
import math
import os
import re
import secrets
from pathlib import Path
from typing import Any, Iterator, Union

import numpy as np

logger = logging.getLogger(__name__)

PathLike = Union[str, os.PathLike]


class WriteError(RuntimeError):
    """An output that could not be written (a full disk, a path that is a directory or not
    writable, ...), with the one-line reason and the path it was for."""

    def __init__(self, path: PathLike, reason: str):
        super().__init__(f"cannot write {path}: {reason}")
        self.path = Path(path)
        self.reason = reason


def write_failure_reason(exc: BaseException) -> str:
    """One line saying why a write failed: the OS's message, or the one h5py wraps in its text."""
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    text = str(exc)
    found = re.search(r"error message = '([^']+)'", text)  # h5py: "... errno = 28, error message = '...'"
    return found.group(1) if found else (text.splitlines()[0] if text else type(exc).__name__)


def temporary_sibling(path: PathLike) -> Path:
    """A fresh, hidden temporary name next to ``path`` (same directory, so os.replace is atomic)."""
    path = Path(path)
    token = secrets.token_hex(4)
    return path.with_name(f".{path.name}.{os.getpid()}.{token}.tmp")


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_directory(directory: Path) -> None:
    """Make the rename itself durable; not every platform can open a directory, so best effort."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: PathLike, *, fsync: bool = True) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path``, on any error it is removed.

    The parent directory is created if missing.  Whatever the body raises is re-raised after the
    temporary file is deleted, so a failed write leaves neither a partial target nor a stray file;
    what the file system or a writing library raises (OSError, and the RuntimeError with which
    h5py, Pillow's and ffmpeg's wrappers report a full disk) comes as :class:`WriteError`.
    """
    target = Path(path)
    tmp = temporary_sibling(target)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        yield tmp
        if fsync:
            _fsync_file(tmp)
        os.replace(tmp, target)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(exc, (OSError, RuntimeError)) and not isinstance(exc, WriteError):
            raise WriteError(target, write_failure_reason(exc)) from exc
        raise
    if fsync:
        _fsync_directory(target.parent)
    logger.debug("wrote %s", target)


def atomic_write_text(path: PathLike, text: str, *, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically; returns the path."""
    if not isinstance(text, str):
        raise ValueError(f"atomic_write_text needs a str, got {type(text).__name__}")
    target = Path(path)
    with atomic_path(target) as tmp:
        with open(tmp, "w", encoding=encoding, newline="") as handle:
            handle.write(text)
    return target


def atomic_write_csv(path: PathLike, fieldnames, rows) -> Path:
    """Write ``rows`` (dicts keyed by ``fieldnames``) as a CSV table with a header, atomically."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(fieldnames))
    writer.writeheader()
    writer.writerows(rows)
    return atomic_write_text(path, buffer.getvalue())


def _json_default(obj: Any) -> Any:
    """Convert numpy scalars/arrays and paths, which the json module does not know."""
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if isinstance(obj, (set, frozenset)):
        return sorted(obj)
    raise TypeError(f"object of type {type(obj).__name__} is not JSON serialisable: {obj!r}")


def _check_finite(obj: Any, where: str = "") -> None:
    """Strict JSON has no NaN or Infinity: name the first offending entry."""
    if isinstance(obj, (float, np.floating)) and not math.isfinite(obj):
        raise ValueError(f"JSON value at {where or 'top level'} is {obj}, which strict JSON cannot hold")
    if isinstance(obj, dict):
        for key, value in obj.items():
            _check_finite(value, f"{where}.{key}" if where else str(key))
    elif isinstance(obj, (list, tuple)):
        for i, value in enumerate(obj):
            _check_finite(value, f"{where}[{i}]")
    elif isinstance(obj, np.ndarray) and obj.dtype.kind == "f" and not np.all(np.isfinite(obj)):
        raise ValueError(f"JSON array at {where or 'top level'} holds NaN or Infinity")


def atomic_write_json(path: PathLike, obj: Any, *, indent: int = 2, allow_nan: bool = False) -> Path:
    """Write ``obj`` as JSON (numpy scalars and arrays converted) atomically; returns the path.

    By default the output is strict JSON: a NaN or infinite float raises ValueError naming where
    it is (pass ``allow_nan=True`` to write Python's ``NaN``/``Infinity`` extensions instead).
    """
    if not allow_nan:
        _check_finite(obj)
    text = json.dumps(obj, indent=indent, default=_json_default, allow_nan=allow_nan) + "\n"
    return atomic_write_text(path, text)
