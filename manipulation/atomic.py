"""Atomic file writes, written once: a reader sees the old file or the new one, never half.

Every output a run could be interrupted in the middle of (dataset parts, shards, tables and
manifest; the online checkpoint and observation PNGs; feature arrays; replays) goes through
:func:`atomic_write`: the bytes go to a temporary file beside the target (``.tmp-*``, so a
crash can leave one behind but never a truncated target), are flushed and fsynced, and the
file is renamed over the target with ``os.replace``.
"""

from __future__ import annotations

import os
import socket
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

from manipulation.errors import BitesimError

TMP_PREFIX = ".tmp-"


def atomic_write(path: str | Path, write: Callable[[BinaryIO], object]) -> Path:
    """Write ``path`` through ``write(binary_file)``, atomically; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=TMP_PREFIX, suffix=path.suffix)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path``, atomically."""
    return atomic_write(path, lambda f: f.write(text.encode("utf-8")))


LOCK_FILE = ".lock"


class DirectoryLock:
    """One writer per output directory: ``with DirectoryLock(root, "bitesim dataset"):``.

    The lock is a file created exclusively in ``root`` holding the owner's host and pid. A
    second run into the same directory is refused with the owner's pid; a lock left by a
    run that was killed (its pid no longer alive on this host) is taken over. On entry the
    temporary files an interrupted atomic write left behind (``.tmp-*``) are removed: no
    other writer can be mid-write while the lock is held.
    """

    def __init__(self, root: str | Path, what: str):
        self.root = Path(root)
        self.path = self.root / LOCK_FILE
        self.what = what

    def __enter__(self) -> DirectoryLock:
        self.root.mkdir(parents=True, exist_ok=True)
        me = f"{socket.gethostname()} {os.getpid()}"
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                owner = _live_owner(self.path)
                if owner is not None:
                    raise BitesimError(
                        f"{self.root} is being written by another {self.what} (pid {owner}); "
                        "wait for it to finish, or use another directory"
                    ) from None
                self.path.unlink(missing_ok=True)  # stale: its run was killed
                continue
            with os.fdopen(fd, "w") as f:
                f.write(me + "\n")
            break
        else:
            raise BitesimError(f"{self.root}: cannot take the lock {self.path}")
        for tmp in self.root.rglob(TMP_PREFIX + "*"):
            tmp.unlink(missing_ok=True)
        return self

    def __exit__(self, *exc) -> None:
        self.path.unlink(missing_ok=True)


def _live_owner(path: Path) -> int | None:
    """The pid in a lock file if that process is alive on this host, else None."""
    try:
        host, pid_text = path.read_text().split()
        pid = int(pid_text)
    except (OSError, ValueError):
        return None
    if host != socket.gethostname():
        return pid  # another machine's run: assume it is alive
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return None
    except PermissionError:
        return pid
    return pid
