"""Atomic file writes: every result is written to a temporary file in the same folder and then
renamed over the target, so an interrupted run never leaves a half-written file (SPEC §11)."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path


def atomic_write(path: str | Path, write: Callable[[Path], None]) -> Path:
    """Call ``write(tmp_path)`` then move the temporary file onto ``path`` (mode 0644)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=p.parent, prefix=f".{p.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(Path(tmp))
        os.chmod(tmp, 0o644)
        os.replace(tmp, p)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p


def write_bytes_atomic(path: str | Path, data: bytes | str) -> Path:
    """Write ``data`` (text is UTF-8 encoded) to ``path`` atomically."""
    raw = data.encode() if isinstance(data, str) else data
    return atomic_write(path, lambda p: p.write_bytes(raw))


def check_writable_dir(path: str | Path, what: str = "output folder") -> Path:
    """Make sure ``path`` is (or can be created as) a folder we can write into, before any work
    starts: create it and write and remove a probe file. Problems are one :class:`ConfigError`
    naming the folder (a file in the way, no permission, a read-only or pseudo file system)."""
    from ..errors import ConfigError

    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ConfigError(f"exists and is not a folder; the {what} must be a folder", file=p)
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=p, prefix=".write-check.", suffix=".tmp")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise ConfigError(f"cannot create or write the {what}: {reason}", file=p) from None
    return p


def check_writable_file(path: str | Path, what: str = "output file") -> Path:
    """Like :func:`check_writable_dir` for a file to be written later (its folder must be writable)."""
    from ..errors import ConfigError

    p = Path(path)
    if p.is_dir():
        raise ConfigError(f"is a folder; the {what} must be a file path", file=p)
    check_writable_dir(p.parent if str(p.parent) else Path("."), what=f"folder of the {what}")
    return p
