"""Atomic file writes: every result is written to a temporary file in the same folder and then
renamed over the target, so an interrupted run never leaves a half-written file (docs/method.md §11)."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Sequence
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


#: the lock file a process holds while it writes into an output folder
LOCK_NAME = ".sprayavoid.lock"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's
        return True
    return True


class OutputLock:
    """Keep other sprayavoid processes out of an output folder while this one writes into it.

    ``with OutputLock(folder):`` creates ``folder/.sprayavoid.lock`` exclusively, holding this
    process id, and removes it on exit. A lock whose process is gone (a killed run) is taken
    over; a live one is one :class:`~sprayavoid.errors.ConfigError` naming the folder and the
    other process. While the lock is held, every ``.*.tmp`` in the folder is a temporary of a
    writer that no longer runs (a run killed mid-write) and is removed (:meth:`clean_temporaries`).
    """

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.path = self.folder / LOCK_NAME
        self._held = False

    def __enter__(self) -> OutputLock:
        from ..errors import ConfigError

        check_writable_dir(self.folder)  # one clear error for a folder that cannot be written
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                try:
                    pid = int(self.path.read_text().split()[0])
                except (OSError, ValueError, IndexError):
                    pid = -1
                if pid > 0 and pid != os.getpid() and _pid_alive(pid):
                    raise ConfigError(
                        f"another sprayavoid process (pid {pid}) is writing into this folder; wait for it or "
                        "choose another --out", file=self.folder,
                    ) from None
                self.path.unlink(missing_ok=True)  # stale: its process is gone
                continue
            with os.fdopen(fd, "w") as f:
                f.write(f"{os.getpid()}\n")
            self._held = True
            self.clean_temporaries()
            return self
        raise ConfigError("cannot take the folder's lock file", file=self.path)

    def clean_temporaries(self) -> list[Path]:
        """Remove the ``.*.tmp`` files left in the folder (and its subfolders) by killed writers."""
        gone = []
        for p in self.folder.rglob(".*.tmp"):
            try:
                p.unlink()
                gone.append(p)
            except OSError:
                pass
        return gone

    def __exit__(self, *exc) -> None:
        if self._held:
            self.path.unlink(missing_ok=True)
            self._held = False


def prepare_output_folder(folder: str | Path, ours: Sequence[str], force: bool) -> Path:
    """Make ``folder`` ready for a fresh result: created if missing; refused when it holds
    anything unless ``force``; with ``force`` the earlier result (the files named in ``ours``
    and stale temporaries) is removed — but a folder holding files sprayavoid did not write is
    refused even then, so nothing a user made is deleted. Errors are one ConfigError. Called
    under :class:`OutputLock`, which has made sure the folder exists and can be written."""
    from ..errors import ConfigError

    p = Path(folder)
    present = [q for q in p.iterdir() if q.name != LOCK_NAME]
    if not present:
        return p
    if not force:
        raise ConfigError(
            f"is not empty ({len(present)} entries); use --force to replace an earlier result, or another --out",
            file=p,
        )
    foreign = sorted(q.name for q in present if q.name not in ours and not (q.name.startswith(".") and q.name.endswith(".tmp")))
    if foreign:
        shown = ", ".join(foreign[:3]) + (", …" if len(foreign) > 3 else "")
        raise ConfigError(
            f"holds files sprayavoid did not write ({shown}); --force replaces only an earlier result: "
            "choose another --out", file=p,
        )
    for q in present:
        q.unlink()
    return p
