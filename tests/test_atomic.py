"""Atomic writes (beaconpursuit.atomic): the old file or the complete new one, never a mix."""

from __future__ import annotations

import errno
import os
import subprocess
import sys

import pytest

from beaconpursuit import atomic as atomic
from beaconpursuit.atomic import atomic_open, atomic_path, is_temporary, write_bytes, write_text


def leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if is_temporary(p.name))


def test_write_replaces_the_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "sub" / "a.json"
    assert write_text(target, "one") == target  # the folder is created
    write_text(target, "two")
    assert target.read_text() == "two"
    write_bytes(target, memoryview(b"\x00three"))
    assert target.read_bytes() == b"\x00three"
    assert sorted(os.listdir(target.parent)) == ["a.json"]


@pytest.mark.parametrize("error", [ValueError("bad value"), KeyboardInterrupt()])
def test_a_failed_write_keeps_the_old_file(tmp_path, error):
    target = tmp_path / "a.csv"
    target.write_text("old, good\n")

    def write():
        with atomic_open(target) as handle:
            handle.write("half of the new")
            raise error

    with pytest.raises(type(error)):
        write()
    assert target.read_text() == "old, good\n"
    assert leftovers(tmp_path) == []


def test_a_full_disk_keeps_the_old_file(tmp_path, monkeypatch):
    target = tmp_path / "a.nc"
    target.write_bytes(b"old")

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(atomic.os, "fsync", full)
    with pytest.raises(OSError, match="No space left"):
        write_bytes(target, b"new and longer")
    assert target.read_bytes() == b"old"
    assert leftovers(tmp_path) == []


def test_the_temporary_is_beside_the_target_with_its_suffix(tmp_path):
    with atomic_path(tmp_path / "run.png") as part:
        assert part.parent == tmp_path and part.suffix == ".png" and not part.exists()
        assert is_temporary(part.name) and part.name.startswith(".run.png.tmp-")
        part.write_bytes(b"png")
    assert (tmp_path / "run.png").read_bytes() == b"png"


def test_writing_nothing_is_an_error_and_keeps_the_old_file(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")
    with pytest.raises(FileNotFoundError), atomic_path(target):
        pass
    assert target.read_text() == "old"


def test_stale_temporaries_of_dead_processes_are_removed(tmp_path):
    """A killed writer cannot clean up; the next write of the same target does."""
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    pid = int(dead.stdout)
    host = atomic._HOST
    stale = tmp_path / f".a.nc.tmp-{host}-{pid}-0badc0de.nc"
    alive = tmp_path / f".a.nc.tmp-{host}-1-0badc0de.nc"  # pid 1 is alive
    other = tmp_path / f".b.nc.tmp-{host}-{pid}-0badc0de.nc"  # another target's
    for p in (stale, alive, other):
        p.write_bytes(b"half")
    write_bytes(tmp_path / "a.nc", b"whole")
    assert not stale.exists()
    assert alive.exists() and other.exists()


def test_a_symbolic_link_is_followed_and_permissions_kept(tmp_path):
    real = tmp_path / "real.toml"
    real.write_text("old")
    real.chmod(0o640)
    link = tmp_path / "link.toml"
    link.symlink_to(real)
    write_text(link, "new")
    assert link.is_symlink() and real.read_text() == "new"
    assert real.stat().st_mode & 0o777 == 0o640


def test_pid_alive_never_raises_and_keeps_files_in_doubt():
    from beaconpursuit.atomic import pid_alive

    assert pid_alive(os.getpid())
    assert not pid_alive(0) and not pid_alive(-5)
    # beyond the system's pid range os.kill raises OverflowError: in doubt, alive (keep files)
    assert pid_alive(3_000_000_000) and pid_alive(10**30)
