"""Running a child process as an account that may not write to a folder (shared by tests)."""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest


def non_writer() -> list[str]:
    """The command prefix that runs a process as an account without write access to files
    made read-only: none for an ordinary account, ``setpriv`` to ``nobody`` for root (whom
    file modes do not stop)."""
    if os.geteuid() != 0:
        return []
    if shutil.which("setpriv") is None:
        pytest.skip("running as root without setpriv: no account to run as that may not write")
    return ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"]


def check_interpreter(env: dict[str, str]) -> None:
    """Skip unless that account can run this interpreter with its packages."""
    done = subprocess.run(
        [*non_writer(), sys.executable, "-c", "import numba, beaconpursuit"], env=env,
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    if done.returncode != 0:
        pytest.skip(f"another account cannot run this interpreter: {done.stderr[-300:]}")


def read_only(path: Path) -> None:
    """Every file and folder under path readable by all, writable by none."""
    for p in [path, *path.rglob("*")]:
        mode = p.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH)
        extra = stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH if p.is_dir() else 0
        p.chmod(mode | stat.S_IRUSR | stat.S_IRGRP | stat.S_IROTH | extra)


def writable_again(path: Path) -> None:
    """Undo :func:`read_only` for the folders, so that the tree can be removed."""
    for p in [path, *path.rglob("*")]:
        if p.is_dir():
            p.chmod(0o777)
