"""Sweep files and the resumable Zarr store: bad files, changed grids, kills, NetCDF export."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from beaconpursuit.ensembles import PENDING, SweepSpec, read_sweep, run_sweep, sweep_to_netcdf
from beaconpursuit.errors import ScenarioError, SweepStoreError
from beaconpursuit.files.sweep_file import load_sweep, parse_sweep
from beaconpursuit.files.sweep_store import read_sweep_store
from beaconpursuit.params import PursuitParams

ROOT = Path(__file__).resolve().parents[2]

SWEEP = """
name = "store-test"
replicates = 4
seed = 5
[params]
n = 4
lam = 0.5
mu = 1.0
alpha = "pi/6"
alpha0 = "pi/4"
[grid]
lam = { start = 0.4, stop = 0.6, num = 3 }
alpha0 = ["pi/5", "pi/4"]
[initial]
radius = 2.0
[time]
t_end = 40.0
[integrator]
dt = 0.02
[run]
chunk_size = 4
"""


def spec_of(text: str = SWEEP) -> SweepSpec:
    return SweepSpec.from_dict(parse_sweep(text))


def snapshot(path: Path) -> dict[str, str]:
    """Every file under a store with a digest of its bytes (and the folder's mtime)."""
    files = {str(p.relative_to(path)): hashlib.sha256(p.read_bytes()).hexdigest()
             for p in sorted(path.rglob("*")) if p.is_file()}  # fmt: skip
    return {**files, ".": str(path.stat().st_mtime_ns)}


@pytest.fixture(scope="module")
def reference():
    """The uninterrupted sweep, in memory."""
    return run_sweep(spec_of())


# -- the sweep file ----------------------------------------------------------------------------


def test_example_sweep_file_reads():
    data = load_sweep(ROOT / "examples" / "sweep.toml")
    spec = SweepSpec.from_dict(data)
    assert spec.names == ("lam", "alpha0") and spec.grid_shape == (5, 5)
    assert spec.replicates == 40 and spec.n_runs == 1000
    np.testing.assert_allclose(spec.axes[1][1], np.pi * np.array([2, 3, 4, 5, 6]) / 16)
    assert spec.chunk_shape == (5, 40)  # whole points per chunk


def test_ranges_and_points():
    spec = spec_of()
    np.testing.assert_allclose(spec.axes[0][1], [0.4, 0.5, 0.6])
    assert spec.axes[1][1] == (np.pi / 5, np.pi / 4)
    step = spec_of(SWEEP.replace("num = 3", "step = 0.1"))
    np.testing.assert_allclose(step.axes[0][1], [0.4, 0.5, 0.6])
    listed = SWEEP.split("[grid]")[0] + textwrap.dedent(
        """
        [[points]]
        lam = 0.4
        alpha0 = "pi/5"
        [[points]]
        lam = 0.6
        alpha0 = 0.9
        [time]
        t_end = 40.0
        """
    )
    points = spec_of(listed)
    assert points.points == (("lam", "alpha0"), ((0.4, np.pi / 5), (0.6, 0.9)))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            ("lam = { start", "lamda = { start"),
            r"^grid.lamda: unknown parameter \(did you mean lam",
        ),
        (("num = 3", "num = 0"), r"^grid.lam.num: empty range: num must be >= 1, got 0"),
        (('alpha0 = ["pi/5", "pi/4"]', "alpha0 = []"), r"^grid.alpha0: empty range"),
        (("num = 3", "step = -0.1"), r"^grid.lam.step: must be > 0"),
        (("stop = 0.6, num = 3", "stop = 0.3, step = 0.1"), r"^grid.lam.stop: empty range"),
        (("stop = 0.6", "stop = 1.2"), r"^grid.lam\[2\]: must lie in the closed interval \[0, 1\]"),
        (('"pi/4"]', '"pi/4 +"]'), r"^grid.alpha0\[1\]: angle expression"),
        (("radius = 2.0", "radius = 2.0\nseed = 3"), r"^initial.seed: the seed of each run"),
        (("dt = 0.02", 'dt = 0.02\nmethod = "dop853"'), r"^integrator.method: sweeps run"),
        (("dt = 0.02", "dt = 0.02\nrtol = 1e-6"), r"^integrator.rtol: applies to method 'dopri5'"),
        (("dt = 0.02", 'dt = 0.02\nmethod = "dopri5"\natol = 0'), r"^integrator.atol: must be > 0"),
        (("replicates = 4", "replicates = 0"), r"^replicates: must be >= 1"),
        (("dt = 0.02", "dt = 0.03"), r"^time.t_end: t_end - t0 = 40 must be a whole number"),
        (("[run]", "[runs]"), r"^runs: unknown key"),
    ],
)
def test_bad_sweep_files_give_one_clear_line(change, message):
    old, new = change
    assert old in SWEEP
    with pytest.raises(ScenarioError, match=message) as info:
        parse_sweep(SWEEP.replace(old, new))
    assert "\n" not in str(info.value)


def test_a_dopri5_sweep_file_reads():
    spec = spec_of(SWEEP.replace("dt = 0.02", 'dt = 0.02\nmethod = "dopri5"\nrtol = 1e-7'))
    assert (spec.method, spec.rtol, spec.atol) == ("dopri5", 1e-7, 1e-12)
    assert spec_of().method == "rk4" and spec_of().rtol is None
    with pytest.raises(ScenarioError, match=r"^integrator.rtol: must be >= 2.22e-14"):
        spec_of(SWEEP.replace("dt = 0.02", 'dt = 0.02\nmethod = "dopri5"\nrtol = 1e-15'))
    from beaconpursuit.files.sweep_file import _RTOL_MIN
    from beaconpursuit.simulation.integrate import RTOL_MIN as engine_floor

    assert engine_floor == _RTOL_MIN  # the file reader's floor is the engine's


def test_missing_sweep_file():
    with pytest.raises(ScenarioError, match="sweep file not found"):
        load_sweep(ROOT / "examples" / "no-such-sweep.toml")


# -- the store ---------------------------------------------------------------------------------


def test_store_holds_what_memory_holds(reference, tmp_path):
    out = tmp_path / "s.zarr"
    run = run_sweep(spec_of(), out)
    assert run.path == out and run.chunks_skipped == 0
    xr.testing.assert_identical(run.dataset, reference.dataset)
    xr.testing.assert_identical(read_sweep(out), reference.dataset)
    stored = read_sweep_store(out)
    assert stored.complete and stored.digest == spec_of().digest()
    assert stored.spec == spec_of().to_dict()
    again = run_sweep(spec_of(), out, resume=True)  # finished: nothing to compute
    assert again.computed == () and again.chunks_skipped == run.chunks_total
    xr.testing.assert_identical(again.dataset, reference.dataset)


def test_changed_grid_or_existing_store_is_refused_untouched(tmp_path):
    out = tmp_path / "s.zarr"
    run_sweep(spec_of(), out)
    before = snapshot(out)
    changed = spec_of(SWEEP.replace("num = 3", "num = 4"))
    with pytest.raises(SweepStoreError, match=r"holds a different sweep \(changed: grid.axes\)"):
        run_sweep(changed, out, resume=True)
    with pytest.raises(SweepStoreError, match=r"changed: replicates"):
        run_sweep(spec_of(SWEEP.replace("replicates = 4", "replicates = 5")), out, resume=True)
    with pytest.raises(SweepStoreError, match=r"already holds this sweep \(6/6 chunks done\)"):
        run_sweep(spec_of(), out)
    renamed = spec_of(SWEEP.replace('name = "store-test"', 'name = "renamed"'))
    assert run_sweep(renamed, out, resume=True).computed == ()  # the name is only a label
    assert snapshot(out) == before
    junk = tmp_path / "junk"
    junk.mkdir()
    (junk / "file.txt").write_text("not a store")
    with pytest.raises(SweepStoreError, match="is not a beaconpursuit sweep store"):
        run_sweep(spec_of(), junk)
    assert sorted(p.name for p in junk.iterdir()) == ["file.txt"]


def test_interrupted_in_process_resumes(reference, tmp_path):
    out = tmp_path / "s.zarr"

    def stop_after_two(progress):
        if progress.chunks_done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec_of(), out, progress=stop_after_two)
    partial = read_sweep(out)
    assert int(partial["runs"].sum()) == 8 and partial.attrs["complete"] == 0
    assert (partial["outcome"] == PENDING).sum() == 24 - 8
    done = read_sweep_store(out).done.copy()
    run = run_sweep(spec_of(), out, resume=True)
    assert run.chunks_skipped == 2 and not set(run.computed) & set(np.flatnonzero(done))
    assert sorted(run.computed) == sorted(set(range(run.chunks_total)) - set(np.flatnonzero(done)))
    xr.testing.assert_identical(run.dataset, reference.dataset)


def test_ctrl_c_inside_a_chunk_write_lands_after_it(reference, tmp_path, monkeypatch):
    # A real SIGINT sent while the second chunk's first array is being written: the chunk is
    # written whole and marked, then the KeyboardInterrupt stops the sweep.
    from beaconpursuit.files import sweep_store as store_mod

    out = tmp_path / "s.zarr"
    original = store_mod.SweepStore.write_chunk
    calls = []

    def write_chunk(self, chunk, arrays):
        calls.append(chunk)
        if len(calls) == 2:
            name = next(iter(self._arrays))
            target = self._arrays[name]

            class Interrupting:  # sends SIGINT to this process in the middle of the write
                def __setitem__(self, key, value):
                    os.kill(os.getpid(), signal.SIGINT)
                    time.sleep(0.05)  # the signal is delivered here, inside the write
                    target[key] = value

            self._arrays = {**self._arrays, name: Interrupting()}
        original(self, chunk, arrays)

    monkeypatch.setattr(store_mod.SweepStore, "write_chunk", write_chunk)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec_of(), out)
    assert len(calls) == 2
    done = read_sweep_store(out).done
    assert done.sum() == 2 and done[calls].all()
    monkeypatch.setattr(store_mod.SweepStore, "write_chunk", original)
    run = run_sweep(spec_of(), out, resume=True)
    assert run.chunks_skipped == 2
    xr.testing.assert_identical(run.dataset, reference.dataset)


KILLABLE = """
import sys, time
from beaconpursuit.files.sweep_file import load_sweep
from beaconpursuit.ensembles import run_sweep
# Slow the driver down after each stored chunk so the parent can kill it mid-sweep; the
# results do not depend on it.
run_sweep(load_sweep(sys.argv[1]), sys.argv[2], resume=True, progress=lambda p: time.sleep(0.25))
"""


def test_sigkill_mid_sweep_then_rerun_completes_identically(reference, tmp_path):
    sweep_file, out = tmp_path / "sweep.toml", tmp_path / "killed.zarr"
    sweep_file.write_text(SWEEP)
    child = subprocess.Popen([sys.executable, "-c", KILLABLE, str(sweep_file), str(out)])
    try:
        deadline = time.monotonic() + 60.0
        done = np.zeros(0, bool)
        while time.monotonic() < deadline and child.poll() is None:
            if out.exists():
                done = read_sweep_store(out).done
                if done.sum() >= 2:
                    break
            time.sleep(0.02)
        assert child.poll() is None, "the sweep finished before it could be killed"
        os.kill(child.pid, signal.SIGKILL)
    finally:
        child.wait(timeout=30)
    assert child.returncode == -signal.SIGKILL
    stored = read_sweep_store(out)
    finished = np.flatnonzero(stored.done)
    assert 2 <= finished.size < stored.done.size
    spec = spec_of()
    for c in finished:  # nothing finished is lost: those chunks hold the final results
        ps, rs = spec.chunk_region(int(c))
        for name, values in stored.arrays.items():
            np.testing.assert_array_equal(values[ps, rs], _raw(reference, name)[ps, rs], name)
    # Run it again: only the chunks not stored are computed, and the result is the same.
    run = run_sweep(spec, out, resume=True)
    assert run.chunks_skipped == finished.size
    assert not set(run.computed) & set(finished.tolist())
    assert len(run.computed) == stored.done.size - finished.size
    xr.testing.assert_identical(run.dataset, reference.dataset)
    xr.testing.assert_identical(read_sweep(out), reference.dataset)


def test_a_checksum_does_not_depend_on_how_nan_is_spelled(tmp_path):
    # The kernels' NaN (sign bit set on x86) and zarr's fill NaN differ in their bits; zarr
    # writes no file for a chunk all NaN and reads the fill back. The chunk must verify.
    from beaconpursuit.ensembles import RESULT_FIELDS, sweep_layout
    from beaconpursuit.files.sweep_store import open_sweep_store

    spec = spec_of()
    layout = sweep_layout(spec)
    ps, rs = layout.region(0)
    shape = (ps.stop - ps.start, rs.stop - rs.start)
    negative_nan = np.frombuffer(np.uint64(0xFFF8000000000000).tobytes(), np.float64)[0]
    arrays = {name: np.full(shape, negative_nan if dtype == "float64" else 1, dtype=dtype)
              for name, (dtype, _) in RESULT_FIELDS.items()}  # fmt: skip
    with open_sweep_store(tmp_path / "s.zarr", layout) as store:
        store.write_chunk(0, arrays)
    assert not (tmp_path / "s.zarr" / "final_radius" / "c" / "0" / "0").exists()
    stored = read_sweep_store(tmp_path / "s.zarr")
    assert stored.done[0] and stored.damaged == ()
    assert np.isnan(stored.arrays["final_radius"][ps, rs]).all()


def _raw(run, name):
    """The stored (integer-coded) form of one field of an in-memory sweep, (points, reps)."""
    from beaconpursuit.ensembles import LABELS, RESULT_FIELDS
    from beaconpursuit.ensembles.chunks import STATUS_CODES

    ds, spec = run.dataset, run.spec
    shape = (spec.n_points, spec.replicates)
    values = ds[name].to_numpy().reshape(shape)
    if name == "outcome":
        return np.vectorize(LABELS.index)(values).astype(np.int8)
    if name == "status":
        return np.vectorize(STATUS_CODES.index)(values).astype(np.int8)
    if name == "eq_sigma":
        bits = [sum(1 << i for i, c in enumerate(v.strip("()").split(",")) if c == "+")
                if v else -1 for v in values.reshape(-1)]  # fmt: skip
        return np.array(bits, dtype=np.int64).reshape(shape)
    return values.astype(RESULT_FIELDS[name][0])


def test_netcdf_export(reference, tmp_path):
    path = sweep_to_netcdf(reference.dataset, tmp_path / "sweep.nc")
    with xr.open_dataset(path, engine="h5netcdf") as back:
        back = back.load()
    for name in reference.dataset.data_vars:
        np.testing.assert_array_equal(back[name].to_numpy(), reference.dataset[name].to_numpy())
    assert json.loads(back.attrs["sweep"]) == json.loads(reference.dataset.attrs["sweep"])
    out = tmp_path / "s.zarr"
    run_sweep(spec_of(), out)
    from_store = sweep_to_netcdf(out, tmp_path / "from-store.nc")
    with xr.open_dataset(from_store, engine="h5netcdf") as again:
        np.testing.assert_array_equal(again["outcome"].to_numpy(), back["outcome"].to_numpy())


def test_spec_and_store_agree_on_chunks():
    spec = SweepSpec(PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.5),
                     axes=[("lam", [0.3, 0.5, 0.7])], replicates=7, chunk_size=3)  # fmt: skip
    from beaconpursuit.ensembles import sweep_layout

    layout = sweep_layout(spec)
    assert layout.n_chunks == spec.n_chunks == 9
    for c in range(spec.n_chunks):
        assert layout.region(c) == spec.chunk_region(c)
    covered = np.zeros((3, 7), int)
    for c in range(spec.n_chunks):
        ps, rs = spec.chunk_region(c)
        covered[ps, rs] += 1
    np.testing.assert_array_equal(covered, 1)


def test_a_lock_file_with_a_pid_that_is_no_number_reads_as_none():
    from beaconpursuit.files.store_lock import _pid_of

    assert _pid_of({"pid": 1234}) == 1234
    for bad in ({}, {"pid": None}, {"pid": "x"}, {"pid": [1]}, {"pid": 1e400}):
        assert _pid_of(bad) == 0


def test_deferred_ctrl_c_off_the_main_thread_leaves_exceptions_unchained():
    import threading

    from beaconpursuit.files.sweep_store import _interrupt_after

    caught = []

    def work():
        try:
            with _interrupt_after():
                raise RuntimeError("a write failed")
        except RuntimeError as err:
            caught.append(err)

    thread = threading.Thread(target=work)
    thread.start()
    thread.join()
    assert len(caught) == 1 and caught[0].__context__ is None
