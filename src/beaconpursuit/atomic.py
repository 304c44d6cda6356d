"""Every file the package writes is either the old file or the complete new one.

A result file is written to a temporary file in the target's folder, flushed and fsynced,
then renamed over the target with :func:`os.replace` (atomic on POSIX and Windows for two
paths on one file system), and the folder is fsynced so the rename survives a crash. A write
that fails (a full disk, a bad value) or is interrupted (Ctrl-C) leaves the old file as it
was and removes its temporary file.

A process killed outright (SIGKILL, SIGTERM, a power cut) cannot remove its temporary file. The
temporaries are named ``.NAME.tmp-HOST-PID-TOKEN.SUFFIX`` (hidden, beside ``NAME``, keeping
its suffix so that writers which pick a format by suffix still do); the next write of the
same target on the same host removes those whose process is gone.

This module imports only the standard library, so every wing may use it (DESIGN.md).
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import socket
import stat
from collections.abc import Iterator
from os import PathLike
from pathlib import Path
from typing import IO, Any

__all__ = [
    "atomic_open",
    "atomic_path",
    "is_temporary",
    "write_bytes",
    "write_text",
]

_MARK = ".tmp-"
_HOST = re.sub(r"[^A-Za-z0-9_]", "_", socket.gethostname())[:16] or "host"


def is_temporary(name: str) -> bool:
    """Whether the file name ``name`` is a temporary file of an atomic write."""
    return name.startswith(".") and _MARK in name


def _temporary(target: Path) -> Path:
    token = secrets.token_hex(4)
    return target.with_name(f".{target.name}{_MARK}{_HOST}-{os.getpid()}-{token}{target.suffix}")


def pid_alive(pid: int) -> bool:
    """Whether a process with this pid may run on this host (True when it cannot tell).

    The callers remove what a dead process left behind, so doubt keeps the file: another
    account's process (no permission to signal it) and a pid out of the system's range count
    as alive.
    """
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


def _remove_stale(target: Path) -> None:
    """Remove the temporaries of ``target`` left by processes of this host that are gone."""
    if os.name != "posix":  # os.kill(pid, 0) probes a process only on POSIX
        return
    prefix = f".{target.name}{_MARK}{_HOST}-"
    try:
        entries = list(os.scandir(target.parent))
    except OSError:
        return
    for entry in entries:
        name = entry.name
        if not (name.startswith(prefix) and name.endswith(target.suffix)):
            continue
        pid = name[len(prefix) :].split("-", 1)[0]
        if pid.isdigit() and int(pid) != os.getpid() and not pid_alive(int(pid)):
            with contextlib.suppress(OSError):
                os.unlink(entry.path)


def _fsync(path: Path, *, folder: bool = False) -> None:
    flags = os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if folder else 0)
    try:
        fd = os.open(path, flags)
    except OSError:
        if folder:  # some platforms cannot open a folder; the rename is then as durable as it gets
            return
        raise
    try:
        os.fsync(fd)
    except OSError:
        if not folder:
            raise
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(target: str | PathLike[str]) -> Iterator[Path]:
    """A temporary path for the caller to write; on success it replaces ``target``.

    Missing parent folders are created. When the ``with`` block ends normally, the file the
    caller wrote at the yielded path is fsynced and renamed over ``target`` (a symbolic link
    at ``target`` is followed: its destination is replaced). When the block raises (also
    ``KeyboardInterrupt``), the temporary file is removed, ``target`` is left as it was and
    the exception propagates.

    Parameters
    ----------
    target : path-like
        The file to write.

    Yields
    ------
    pathlib.Path
        A path in the target's folder that does not exist yet, with the target's suffix.

    Raises
    ------
    OSError
        If the folder cannot be created, the caller wrote nothing at the path, or the disk
        is full when the data is flushed.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     with atomic_path(f"{tmp}/a.txt") as part:
    ...         _ = part.write_text("whole")
    ...     print(Path(f"{tmp}/a.txt").read_text(), sorted(os.listdir(tmp)))
    whole ['a.txt']
    """
    out = Path(target)
    if out.is_symlink():
        out = out.resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    _remove_stale(out)
    part = _temporary(out)
    try:
        yield part
        with contextlib.suppress(OSError):  # keep the permissions of the file replaced
            os.chmod(part, stat.S_IMODE(out.stat().st_mode))
        _fsync(part)
        os.replace(part, out)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(part)
        raise
    _fsync(out.parent, folder=True)


@contextlib.contextmanager
def atomic_open(
    target: str | PathLike[str], mode: str = "w", *, encoding: str | None = None, **kwargs: Any
) -> Iterator[IO[Any]]:
    """Open a temporary file for writing; on success it replaces ``target``.

    The same contract as :func:`atomic_path`, for callers that write to a file object.

    Parameters
    ----------
    target : path-like
    mode : {"w", "wb"}
        Text or binary.
    encoding : str, optional
        For text mode; default UTF-8.
    **kwargs
        Passed on to :func:`open` (e.g. ``newline``).

    Yields
    ------
    file object
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"`mode` must be 'w' or 'wb', got {mode!r}")
    if mode == "w" and encoding is None:
        encoding = "utf-8"
    with (
        atomic_path(target) as part,
        open(part, mode.replace("w", "x"), encoding=encoding, **kwargs) as handle,
    ):
        yield handle
        handle.flush()


def write_bytes(target: str | PathLike[str], data: bytes | bytearray | memoryview) -> Path:
    """Write ``data`` to ``target`` atomically (see :func:`atomic_path`); returns the path."""
    with atomic_open(target, "wb") as handle:
        handle.write(data)
    return Path(target)


def write_text(target: str | PathLike[str], text: str, *, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``target`` atomically (see :func:`atomic_path`); returns the path."""
    with atomic_open(target, "w", encoding=encoding) as handle:
        handle.write(text)
    return Path(target)
