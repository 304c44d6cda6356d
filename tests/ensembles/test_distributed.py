"""Dask distributed: one sweep in-process, on 1 and 2 worker processes, through a lost worker,
a chunk that kills every worker it runs on, a lost scheduler; the bound on local:N."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import dask
import numpy as np
import pytest
import xarray as xr

from beaconpursuit.ensembles import SweepSpec, check_scheduler, run_sweep
from beaconpursuit.ensembles.distributed import ALLOWED_FAILURES, usable_cores
from beaconpursuit.errors import DistributedError, InvalidParameterError, MissingDependencyError
from beaconpursuit.files.sweep_store import read_sweep_store
from beaconpursuit.params import PursuitParams
from optional import require_module

distributed = require_module("distributed", "the [distributed] extra is not installed")

BASE = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)


def spec(**changes) -> SweepSpec:
    settings = {
        "axes": [("lam", [0.4, 0.5, 0.6]), ("alpha0", [0.7, 0.9])],
        "replicates": 4,
        "seed": 3,
        "initial": {"kind": "random", "radius": 2.0},
        "t_span": (0.0, 40.0),
        "dt": 0.02,
        "chunk_size": 4,
    }
    return SweepSpec(BASE, **{**settings, **changes})


@pytest.fixture(scope="module")
def in_process():
    return run_sweep(spec())


TWO_CORES = pytest.mark.skipif(usable_cores() < 2, reason="local:2 needs two cores")


@pytest.mark.parametrize("workers", [1, pytest.param(2, marks=TWO_CORES)])
def test_worker_count_does_not_change_the_results(in_process, workers, tmp_path):
    seen = []
    run = run_sweep(spec(), tmp_path / "s.zarr", scheduler=f"local:{workers}",
                    progress=seen.append)  # fmt: skip
    assert run.scheduler == f"local:{workers}"
    assert sorted(run.computed) == list(range(run.chunks_total))
    assert [p.chunks_done for p in seen] == list(range(run.chunks_total + 1))
    xr.testing.assert_identical(run.dataset, in_process.dataset)
    assert read_sweep_store(tmp_path / "s.zarr").complete


def test_a_lost_worker_loses_nothing(in_process, tmp_path):
    """Kill a worker process after the first chunk: its work is redone elsewhere, same bits."""
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=":0",
    )  # fmt: skip
    killed = []
    try:
        with distributed.Client(cluster, set_as_default=False) as client:
            pids = client.run(os.getpid)

            def kill_one(progress):
                if progress.chunks_done == 1 and not killed:
                    pid = sorted(pids.values())[0]
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)

            run = run_sweep(spec(), tmp_path / "s.zarr", scheduler=client, progress=kill_one)
    finally:
        cluster.close()
    assert killed
    xr.testing.assert_identical(run.dataset, in_process.dataset)
    assert sorted(run.computed) == list(range(run.chunks_total))


def test_missing_distributed_is_a_typed_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    with pytest.raises(MissingDependencyError, match=r"pip install 'beaconpursuit\[distributed\]'"):
        run_sweep(spec(replicates=1), scheduler="local:1")
    assert issubclass(MissingDependencyError, ImportError)


def test_local_n_is_bounded_by_the_cores():
    cores = usable_cores()
    assert check_scheduler(f"local:{cores}") == f"local:{cores}"
    assert check_scheduler("local:1") == "local:1"
    for bad in (
        "local:0",
        "local:-1",
        "local:2.5",
        "local:two",
        "local:",
        "local: 1",
        f"local:{cores + 1}",
        "local:99999999999999999999",
        "local:" + "9" * 5000,
    ):
        with pytest.raises(
            InvalidParameterError, match=f"local:N with a whole number N from 1 to {cores} "
        ):
            check_scheduler(bad)


# Imported by every worker process (distributed.worker.preload): chunk DOOMED kills its worker.
KILLER = """
import os
import time
from beaconpursuit.ensembles import chunks as _ensemble_tasks

_real = getattr(_ensemble_tasks, "_unhooked_run_chunk", _ensemble_tasks.run_chunk)
_ensemble_tasks._unhooked_run_chunk = _real


def run_chunk(spec_json, chunk, threads=None):
    if chunk == DOOMED:
        time.sleep(0.5)  # the driver fetches what this worker finished before, mostly
        with open(LOG, "a") as log:
            log.write(f"{os.getpid()}\\n")
        os._exit(1)
    return _real(spec_json, chunk, threads)


_ensemble_tasks.run_chunk = run_chunk
"""


def test_a_chunk_that_kills_its_workers_is_a_distributed_error(tmp_path, capfd):
    """The chunk gets ALLOWED_FAILURES + 1 tries, then one typed error naming it and the worker,
    and nothing on stderr; the sweep resumes from what was stored to the same bits."""
    small = spec(axes=[("lam", [0.4, 0.5, 0.6])])  # three chunks, one point each
    log, hook = tmp_path / "tries.txt", tmp_path / "killer.py"
    hook.write_text(KILLER.replace("DOOMED", "2").replace("LOG", repr(str(log))))
    out = tmp_path / "s.zarr"
    with (
        dask.config.set({"distributed.worker.preload": [str(hook)]}),
        pytest.raises(DistributedError) as err,
    ):
        run_sweep(small, out, scheduler="local:1")
    tries = len(log.read_text().split())
    assert tries == ALLOWED_FAILURES + 1 == 3
    assert err.value.chunk == 2 and err.value.address.startswith("tcp://127.0.0.1:")
    assert str(err.value) == (
        f"chunk 2 failed: the Dask worker running it died on each of its {tries} tries "
        f"(the last was {err.value.address})"
    )
    assert isinstance(err.value, RuntimeError)
    done = read_sweep_store(out).done
    assert not done[2]
    stderr = capfd.readouterr().err
    assert "Traceback" not in stderr and "distributed." not in stderr, stderr
    resumed = run_sweep(small, out, resume=True)
    assert sorted(resumed.computed) == np.flatnonzero(~done).tolist()
    xr.testing.assert_identical(resumed.dataset, run_sweep(small).dataset)


SCHEDULER = """
import sys, time
from distributed import LocalCluster

if __name__ == "__main__":
    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp://",
                           host="127.0.0.1", dashboard_address=":0")
    print(cluster.scheduler_address, flush=True)
    time.sleep(600)
"""


def test_a_lost_scheduler_is_a_distributed_error(tmp_path):
    """Kill the scheduler's process once the first chunk is stored: one typed error naming the
    scheduler, the stored chunk kept, and the sweep resumes to the same bits."""
    small = spec(axes=[("lam", [0.4, 0.5, 0.6])])
    script = tmp_path / "scheduler.py"
    script.write_text(SCHEDULER)
    server = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        address = server.stdout.readline().strip()
        assert address.startswith("tcp://127.0.0.1:"), address

        def kill_the_scheduler(progress):
            if progress.chunks_done == 1:
                server.kill()
                server.wait()

        out = tmp_path / "s.zarr"
        with pytest.raises(DistributedError) as err:
            run_sweep(small, out, scheduler=address, progress=kill_the_scheduler)
    finally:
        server.kill()
        server.wait()
        server.stdout.close()
    assert err.value.address == address and err.value.chunk in (0, 1, 2)
    assert f"lost the connection to the Dask scheduler {address}" in str(err.value)
    done = read_sweep_store(out).done
    assert done.sum() == 1
    resumed = run_sweep(small, out, resume=True)
    assert len(resumed.computed) == 2
    xr.testing.assert_identical(resumed.dataset, run_sweep(small).dataset)
