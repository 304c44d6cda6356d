"""Dask distributed: one sweep in-process, on 1 and 2 worker processes, through a lost worker."""

from __future__ import annotations

import os
import signal
import sys

import numpy as np
import pytest
import xarray as xr

from beaconpursuit.files.store import MissingDependencyError, read_sweep_store
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.ensemble import SweepSpec, run_sweep

distributed = pytest.importorskip("distributed")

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


@pytest.mark.parametrize("workers", [1, 2])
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
