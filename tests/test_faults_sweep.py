"""Fault injection on the sweep store: kills during writes, damaged files, two drivers.

What must hold (docs/ensembles.md, "What survives what"): a sweep killed at any point of its
writes resumes to the dataset of an uninterrupted run, bit for bit, leaving no temporary
folder, temporary file or lock behind; a damaged store is never read as complete with wrong
data, and ``sweep --resume`` repairs it and says so in one line; a second driver on a store is
refused in one line while the first one finishes. The sweeps are tiny (three agents, four
chunks of three runs, T = 20) so that each run takes a fraction of a second once compiled.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from beaconpursuit.cli import cli
from beaconpursuit.ensembles import PENDING, SweepSpec, read_sweep, run_sweep
from beaconpursuit.errors import SweepStoreError
from beaconpursuit.files import store_lock, sweep_store
from beaconpursuit.files.sweep_store import lock_path, read_sweep_store
from sweeps import small_sweep

ROOT = Path(__file__).resolve().parents[1]

SWEEP = small_sweep("faults", replicates=3, seed=11, chunk_size=3)
CHUNKS = 4  # one point (3 replicates) per chunk


def spec() -> SweepSpec:
    from beaconpursuit.files.sweep_file import parse_sweep

    return SweepSpec.from_dict(parse_sweep(SWEEP))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted sweep into a store: (store, dataset, NetCDF export, sweep file)."""
    folder = tmp_path_factory.mktemp("reference")
    (folder / "sweep.toml").write_text(SWEEP)
    store, nc = folder / "ref.zarr", folder / "ref.nc"
    args = ["sweep", str(folder / "sweep.toml"), "--out", str(store), "--nc", str(nc)]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, result.output
    return store, read_sweep(store), nc, folder / "sweep.toml"


def raw(store: Path) -> dict[str, bytes]:
    """The bytes of every stored per-run array: what "bit for bit" compares."""
    stored = read_sweep_store(store)
    return {name: np.ascontiguousarray(a).tobytes() for name, a in stored.arrays.items()}


def leftovers(folder: Path, store: Path) -> list[str]:
    """Temporary folders and files, and locks, that a driver left in or beside the store."""
    beside = [p.name for p in folder.iterdir() if p.name.startswith(f".{store.name}.")]
    inside = [str(p) for p in store.rglob("*") if p.suffix == ".partial" or ".repair-" in p.name]
    return beside + inside


def load_nc(path: Path):
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return ds.load()


def cli_lines(result) -> list[str]:
    assert "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    return [line for line in result.stderr.splitlines() if line.strip()]


# -- SIGKILL at seeded points of the writes -------------------------------------------------------

KILLED = """
import os, signal, sys
import zarr.storage._local as local
from beaconpursuit.files.sweep_file import load_sweep
from beaconpursuit.ensembles import run_sweep

kill_at, mode = int(sys.argv[3]), sys.argv[4]
put, count = local._put, [0]

def killing_put(path, value, exclusive=False):
    # zarr's every file write: killed before it, halfway into its temporary file, or after it.
    count[0] += 1
    if count[0] == kill_at:
        if mode == "partial":
            data = bytes(value.as_buffer_like())
            path.parent.mkdir(parents=True, exist_ok=True)
            path.with_suffix("." + "0" * 32 + ".partial").write_bytes(data[: len(data) // 2])
        if mode == "after":
            put(path, value, exclusive)
        os.kill(os.getpid(), signal.SIGKILL)
    return put(path, value, exclusive)

local._put = killing_put
run_sweep(load_sweep(sys.argv[1]), sys.argv[2], resume=True)
"""


def count_writes(out: Path, monkeypatch) -> list[str]:
    """The files an uninterrupted sweep writes, in order (zarr's ``_put`` calls)."""
    import zarr.storage._local as local

    put, paths = local._put, []

    def counting(path, value, exclusive=False):
        paths.append(str(path))
        return put(path, value, exclusive)

    monkeypatch.setattr(local, "_put", counting)
    run_sweep(spec(), out)
    monkeypatch.setattr(local, "_put", put)
    return paths


@pytest.mark.slow
def test_sigkill_at_seeded_write_points_resumes_bit_for_bit(reference, tmp_path, monkeypatch):
    store, ds_ref, _, sweep_file = reference
    writes = count_writes(tmp_path / "count.zarr", monkeypatch)
    creating = [i + 1 for i, p in enumerate(writes) if ".creating-" in p]
    later = [i + 1 for i, p in enumerate(writes) if ".creating-" not in p]
    assert creating and len(later) >= CHUNKS * 10
    rng = np.random.default_rng(18)
    points = sorted(rng.choice(creating, 3, replace=False).tolist())
    points += sorted(rng.choice(later, 7, replace=False).tolist())
    modes = ["before", "partial", "after"]
    want = raw(store)
    for k, at in enumerate(points):
        folder = tmp_path / f"kill{k}"
        folder.mkdir()
        out = folder / "s.zarr"
        mode = modes[k % 3]
        child = subprocess.run(
            [sys.executable, "-c", KILLED, str(sweep_file), str(out), str(at), mode],
            capture_output=True,
            text=True,
            timeout=120,
            env={**os.environ, "PYTHONPATH": str(ROOT / "src")},
        )
        assert child.returncode == -signal.SIGKILL, (at, mode, child.stderr[-2000:])
        run = run_sweep(spec(), out, resume=True)
        assert run.chunks_skipped + len(run.computed) == CHUNKS
        xr.testing.assert_identical(run.dataset, ds_ref)
        assert raw(out) == want, (at, mode)
        assert leftovers(folder, out) == [], (at, mode)


# -- damaged files ------------------------------------------------------------------------------


def truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def flip_last_bit(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[-1] ^= 0x04  # in the stored values: the chunk's files are not checksummed by zstd
    path.write_bytes(bytes(data))


# What is damaged -> (how, the note that resume prints: None for none).
DAMAGE = {
    "chunk deleted": (
        lambda s: (s / "final_radius/c/2/0").unlink(),
        "recomputed 1 chunk whose data was missing or damaged",
    ),
    "chunk truncated": (
        lambda s: truncate(s / "final_radius/c/1/0"),
        "recomputed 1 chunk whose data was missing or damaged",
    ),
    "chunk emptied": (
        lambda s: (s / "outcome/c/3/0").write_bytes(b""),
        "recomputed 1 chunk whose data was missing or damaged",
    ),
    "chunk bit-flipped": (
        lambda s: flip_last_bit(s / "final_radius/c/0/0"),
        "recomputed 1 chunk whose data was missing or damaged",
    ),
    "two chunks of two fields": (
        lambda s: ((s / "seed/c/0/0").unlink(), truncate(s / "min_distance/c/3/0")),
        "recomputed 2 chunks whose data was missing or damaged",
    ),
    "mask truncated": (
        lambda s: truncate(s / "checksum/c/2/0"),
        "recomputed 1 chunk whose data was missing or damaged",
    ),
    "mask deleted": (lambda s: (s / "checksum/c/1/0").unlink(), None),
    "group zarr.json truncated": (
        lambda s: truncate(s / "zarr.json"),
        "rebuilt damaged metadata of the store from the sweep: the group",
    ),
    "array zarr.json truncated": (
        lambda s: truncate(s / "final_radius/zarr.json"),
        "rebuilt damaged metadata of the store from the sweep: final_radius",
    ),
    "mask zarr.json truncated": (
        lambda s: truncate(s / "checksum/zarr.json"),
        "rebuilt damaged metadata of the store from the sweep: checksum",
    ),
    "group and mask zarr.json truncated": (
        lambda s: (truncate(s / "zarr.json"), truncate(s / "checksum/zarr.json")),
        "rebuilt damaged metadata of the store from the sweep: checksum, the group",
    ),
    "array metadata bit-flipped": (
        lambda s: (s / "eq_m/zarr.json").write_text(
            (s / "eq_m/zarr.json").read_text().replace('"int32"', '"int64"')
        ),
        "rebuilt damaged metadata of the store from the sweep: eq_m",
    ),
    "coordinate truncated": (
        lambda s: truncate(s / "point_lam/c/0"),
        "rebuilt damaged metadata of the store from the sweep: point_lam",
    ),
}


@pytest.mark.parametrize("case", list(DAMAGE))
def test_damage_is_never_read_as_complete_and_resume_repairs_it(reference, tmp_path, case):
    store, ds_ref, nc_ref, sweep_file = reference
    damage, note = DAMAGE[case]
    out = tmp_path / "s.zarr"
    shutil.copytree(store, out)
    damage(out)
    # Reading: either refused in one line, or every run it calls computed is the reference's.
    try:
        ds = read_sweep(out)
    except SweepStoreError as err:
        refusal = str(err)
        assert "\n" not in refusal and "(--resume)" in refusal
    else:
        counted = ds["outcome"].to_numpy() != PENDING
        for name in ds_ref.data_vars:
            if ds_ref[name].dims == ds["outcome"].dims:
                got, want = ds[name].to_numpy()[counted], ds_ref[name].to_numpy()[counted]
                np.testing.assert_array_equal(got, want, err_msg=name)
        if ds.attrs["complete"]:
            xr.testing.assert_identical(ds, ds_ref)
        else:
            damaged = json.loads(ds.attrs.get("damaged_chunks", "[]"))
            assert bool(damaged) == bool(note)  # a deleted mark is only an unfinished chunk
            assert int(ds["runs"].sum()) == 3 * (CHUNKS - max(len(damaged), 1))
    # Resuming: repaired, one note line, the reference dataset.
    nc = tmp_path / "s.nc"
    args = ["sweep", str(sweep_file), "--out", str(out), "--resume", "--nc", str(nc)]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, result.output
    assert cli_lines(result) == ([f"note: {note}"] if note else [])
    xr.testing.assert_identical(load_nc(nc), load_nc(nc_ref))
    xr.testing.assert_identical(read_sweep(out), ds_ref)
    assert raw(out) == raw(store)
    again = CliRunner().invoke(cli, ["sweep", str(sweep_file), "--out", str(out), "--resume"])
    assert again.exit_code == 0 and cli_lines(again) == []  # nothing left to repair
    assert leftovers(tmp_path, out) == []


def test_a_store_whose_every_metadata_file_is_damaged_is_one_line(reference, tmp_path):
    store, _, _, sweep_file = reference
    out = tmp_path / "s.zarr"
    shutil.copytree(store, out)
    for meta in out.rglob("zarr.json"):
        truncate(meta)
    with pytest.raises(SweepStoreError, match="is not a beaconpursuit sweep store"):
        read_sweep(out)
    result = CliRunner().invoke(cli, ["sweep", str(sweep_file), "--out", str(out), "--resume"])
    assert result.exit_code == 2
    lines = cli_lines(result)
    assert len(lines) == 1 and lines[0].startswith(f"error: --out '{out}'")


def test_a_damaged_store_of_another_sweep_is_still_refused(reference, tmp_path):
    store = reference[0]
    out = tmp_path / "s.zarr"
    shutil.copytree(store, out)
    truncate(out / "zarr.json")  # the copy of its attributes beside the checksums still says
    other = tmp_path / "other.toml"
    other.write_text(SWEEP.replace("seed = 11", "seed = 12"))
    result = CliRunner().invoke(cli, ["sweep", str(other), "--out", str(out), "--resume"])
    assert result.exit_code == 2
    assert cli_lines(result) == [
        f"error: --out '{out}' holds a different sweep (changed: seed); refusing to mix results: "
        "use another output path, or delete the store to start again"
    ]
    assert (out / "zarr.json").stat().st_size < (store / "zarr.json").stat().st_size


def test_a_store_of_format_1_is_refused_clearly(reference, tmp_path):
    store, _, _, sweep_file = reference
    out = tmp_path / "s.zarr"
    shutil.copytree(store, out)
    meta = json.loads((out / "zarr.json").read_text())
    meta["attributes"]["format"] = "beaconpursuit-sweep-store/1"
    (out / "zarr.json").write_text(json.dumps(meta))
    with pytest.raises(SweepStoreError, match="older format 1, whose chunks carry no checksums"):
        read_sweep(out)
    result = CliRunner().invoke(cli, ["sweep", str(sweep_file), "--out", str(out), "--resume"])
    assert result.exit_code == 2 and len(cli_lines(result)) == 1


# -- the lock -----------------------------------------------------------------------------------

SLOW_DRIVER = """
import sys, time
from beaconpursuit.files.sweep_file import load_sweep
from beaconpursuit.ensembles import run_sweep
# Slowed down after each stored chunk so that a second driver meets it; results do not change.
run_sweep(load_sweep(sys.argv[1]), sys.argv[2], resume=True, progress=lambda p: time.sleep(0.5))
"""


def start_slow_driver(sweep_file: Path, out: Path) -> subprocess.Popen:
    child = subprocess.Popen(
        [sys.executable, "-c", SLOW_DRIVER, str(sweep_file), str(out)],
        env={**os.environ, "PYTHONPATH": str(ROOT / "src")},
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 90.0
    while time.monotonic() < deadline and child.poll() is None:
        if out.exists() and lock_path(out).exists() and read_sweep_store(out).done.any():
            return child
        time.sleep(0.05)
    child.kill()
    raise AssertionError(f"the driver did not start a chunk: {child.communicate()[1][-2000:]}")


def test_a_second_driver_is_refused_in_one_line_while_the_first_finishes(reference, tmp_path):
    store, ds_ref, _, sweep_file = reference
    out = tmp_path / "s.zarr"
    first = start_slow_driver(sweep_file, out)
    try:
        for resume in (["--resume"], []):
            second = CliRunner().invoke(cli, ["sweep", str(sweep_file), "--out", str(out), *resume])
            assert second.exit_code == 2
            lines = cli_lines(second)
            assert len(lines) == 1, lines
            assert lines[0].startswith(
                f"error: --out '{out}' is in use: another driver (pid {first.pid} on "
            )
            assert "one driver writes a store at a time" in lines[0]
        with pytest.raises(SweepStoreError, match="is in use"):
            run_sweep(spec(), out, resume=True)
        assert first.poll() is None, "the first driver finished before the second was tried"
        assert first.wait(timeout=120) == 0, first.stderr.read()
    finally:
        if first.poll() is None:
            first.kill()
        first.communicate()
    assert not lock_path(out).exists()
    xr.testing.assert_identical(read_sweep(out), ds_ref)
    assert raw(out) == raw(store)


def test_a_killed_drivers_lock_is_taken_over_with_a_line(reference, tmp_path):
    _, ds_ref, _, sweep_file = reference
    out = tmp_path / "s.zarr"
    first = start_slow_driver(sweep_file, out)
    os.kill(first.pid, signal.SIGKILL)
    first.communicate(timeout=30)
    holder = json.loads(lock_path(out).read_text())
    assert holder["pid"] == first.pid
    result = CliRunner().invoke(cli, ["sweep", str(sweep_file), "--out", str(out), "--resume"])
    assert result.exit_code == 0, result.output
    lines = cli_lines(result)
    assert len(lines) == 1 and lines[0].startswith(
        f"note: took over the stale lock .s.zarr.lock of pid {first.pid} on {holder['host']}"
    )
    assert not lock_path(out).exists()
    xr.testing.assert_identical(read_sweep(out), ds_ref)


def test_the_lock_is_released_on_ctrl_c_and_on_errors(reference, tmp_path, monkeypatch):
    _, ds_ref, _, _ = reference
    out = tmp_path / "s.zarr"

    def stop(progress):
        if progress.chunks_done == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec(), out, progress=stop)
    assert not lock_path(out).exists()

    def fail(progress):
        if progress.chunks_done == 2:
            raise OSError(28, "No space left on device")

    with pytest.raises(OSError, match="No space left"):
        run_sweep(spec(), out, resume=True, progress=fail)
    assert not lock_path(out).exists()
    with pytest.raises(SweepStoreError, match="already holds this sweep"):
        run_sweep(spec(), out)
    assert not lock_path(out).exists()
    xr.testing.assert_identical(run_sweep(spec(), out, resume=True).dataset, ds_ref)
    assert leftovers(tmp_path, out) == []


@pytest.mark.parametrize("error", [KeyboardInterrupt, OSError])
def test_a_failed_creation_leaves_no_folder_and_a_stale_one_is_removed(
    tmp_path, monkeypatch, error
):
    out = tmp_path / "s.zarr"
    build = sweep_store._build

    def failing_build(folder, layout):
        build(folder, layout)  # everything written, then the failure before the rename
        raise error()

    monkeypatch.setattr(sweep_store, "_build", failing_build)
    with pytest.raises(error):
        run_sweep(spec(), out)
    assert sorted(p.name for p in tmp_path.iterdir()) == []
    monkeypatch.setattr(sweep_store, "_build", build)
    # A folder left by a creation whose process is gone (as SIGKILL leaves it): removed.
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    stale = tmp_path / f".s.zarr.creating-{int(dead.stdout)}"
    (stale / "final_radius").mkdir(parents=True)
    run = run_sweep(spec(), out)
    assert not stale.exists()
    assert run.notes == (f"removed 1 folder left by an interrupted store creation ({stale.name})",)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.zarr"]


def test_without_flock_the_recorded_pid_decides(tmp_path, monkeypatch):
    import socket

    monkeypatch.setattr(store_lock, "_flock", lambda fd: None)  # e.g. a file system without it
    out = tmp_path / "s.zarr"
    lock = lock_path(out)
    host = socket.gethostname()
    lock.write_text(json.dumps({"pid": os.getppid(), "host": host, "since": "then"}))
    with pytest.raises(SweepStoreError, match=rf"in use: another driver \(pid {os.getppid()} on"):
        run_sweep(spec(), out)
    lock.write_text(json.dumps({"pid": 1, "host": "elsewhere"}))
    with pytest.raises(SweepStoreError, match=r"in use: another driver \(pid 1 on elsewhere\)"):
        run_sweep(spec(), out)
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    lock.write_text(json.dumps({"pid": int(dead.stdout), "host": host}))
    run = run_sweep(spec(), out)
    assert run.notes == (
        f"took over the stale lock .s.zarr.lock of pid {int(dead.stdout)} on {host}, a driver "
        "that stopped without releasing it",
    )
    assert not lock.exists()
