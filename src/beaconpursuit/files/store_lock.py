"""A lock on a store: one driver writes it at a time.

The lock of a store ``NAME`` is the file ``.NAME.lock`` beside it, held with an exclusive
``flock`` and holding the holder's pid, host and start time (JSON). The kernel drops a
``flock`` when its process dies, SIGKILL included, so a lock file that can be locked again
belongs to a driver that is gone: it is taken over, with a note naming it. Where ``flock`` is
not available (``fcntl`` missing, or a file system that refuses it) the recorded pid decides:
a live pid on this host, or any pid on another host, holds the store.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import socket
import time
from os import PathLike
from pathlib import Path
from typing import Any

from ..atomic import pid_alive
from ..errors import SweepStoreError

try:  # POSIX; elsewhere the lock falls back to the pid and host it records
    import fcntl
except ImportError:  # pragma: no cover
    fcntl = None  # type: ignore[assignment]

__all__ = ["StoreLock", "lock_path", "pid_alive"]  # pid_alive: from ..atomic




def lock_path(path: str | PathLike[str]) -> Path:
    """The lock file of the store at ``path``: ``.NAME.lock`` in the same folder."""
    p = Path(path)
    return p.with_name(f".{p.name}.lock")


class StoreLock:
    """An exclusive lock on a store: ``flock`` on ``.NAME.lock``, which records pid and host.

    The kernel drops a ``flock`` when its process dies (SIGKILL included), so a lock file that
    can be locked belongs to a driver that is gone: it is taken over, with a note. Where
    ``flock`` is not available the recorded pid decides: a live pid on this host, or any pid on
    another host, holds the store. Take it with :meth:`acquire`, drop it with :meth:`release`.

    Attributes
    ----------
    path : pathlib.Path
        The lock file.
    note : str or None
        One line when a stale lock was taken over (whose it was), else None.
    """

    def __init__(self, path: Path, fd: int, note: str | None) -> None:
        self.path = path
        self._fd: int | None = fd
        self.note = note

    @staticmethod
    def _holder(fd: int) -> dict[str, Any]:
        with contextlib.suppress(OSError, ValueError):
            data = json.loads(os.pread(fd, 4096, 0).decode() or "{}")
            if isinstance(data, dict):
                return data
        return {}

    @classmethod
    def acquire(cls, store: str | PathLike[str], where: str) -> StoreLock:
        """Take the lock of ``store`` (``where`` names it in messages) or raise.

        Raises
        ------
        SweepStoreError
            If another live process holds it: naming its pid, host and start time.
        OSError
            If the lock file cannot be written.
        """
        path = lock_path(store)
        path.parent.mkdir(parents=True, exist_ok=True)
        me = {"pid": os.getpid(), "host": socket.gethostname()}
        for _ in range(20):
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                locked = _flock(fd)
                holder = cls._holder(fd)
                pid, host = _pid_of(holder), str(holder.get("host", "?"))
                since = f", since {holder['since']}" if holder.get("since") else ""
                busy = locked is False or (
                    locked is None
                    and bool(holder)
                    and (host != me["host"] or (pid_alive(pid) and pid != me["pid"]))
                )
                if busy and locked is False and host == me["host"] and not pid_alive(pid):
                    raise SweepStoreError(
                        f"{where} is locked by a process that outlived its driver (pid {pid}, "
                        f"gone{since}), such as a worker it forked: stop that process, then "
                        "run again"
                    )
                if busy:
                    who = f" (pid {pid} on {host}{since})" if holder else ""
                    raise SweepStoreError(
                        f"{where} is in use: another driver{who} is writing it, and one driver "
                        "writes a store at a time; wait for it to finish, or stop it"
                    )
                try:  # released and removed by its holder between our open and our lock
                    same = os.fstat(fd).st_ino == os.stat(path).st_ino
                except FileNotFoundError:
                    same = False
                if not same:
                    os.close(fd)
                    continue
                note = None
                if holder and (pid, host) != (me["pid"], me["host"]):
                    note = (
                        f"took over the stale lock {path.name} of pid {pid} on {host}{since}, "
                        "a driver that stopped without releasing it"
                    )
                stamp = {**me, "since": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
                os.ftruncate(fd, 0)
                os.pwrite(fd, json.dumps(stamp).encode(), 0)
                os.fsync(fd)
                return cls(path, fd, note)
            except BaseException:
                os.close(fd)
                raise
        raise SweepStoreError(f"{where}: could not take the lock {str(path)!r}; try again")

    def release(self) -> None:
        """Remove the lock file and drop the lock (idempotent)."""
        fd, self._fd = self._fd, None
        if fd is None:
            return
        try:
            with contextlib.suppress(OSError):
                if os.fstat(fd).st_ino == os.stat(self.path).st_ino:
                    os.unlink(self.path)
        finally:
            os.close(fd)


def _flock(fd: int) -> bool | None:
    """True: locked; False: another process holds it; None: this file system has no flock."""
    if fcntl is None:  # pragma: no cover
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as err:
        if err.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            return False
        return None
    return True


def _pid_of(holder: dict[str, Any]) -> int:
    """The pid a lock file records (0 when it holds none that reads as a number)."""
    try:
        return int(holder.get("pid", 0) or 0)
    except (TypeError, ValueError, OverflowError):
        return 0
