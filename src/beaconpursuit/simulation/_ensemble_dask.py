"""Running a sweep's chunks on Dask distributed: the scheduler argument, clients, futures.

Private: used by :func:`beaconpursuit.simulation.ensemble.run_sweep`, which imports
``distributed`` (with a typed error when it is missing) and passes the module in, so nothing
here imports it.

Tasks are :func:`~beaconpursuit.simulation._ensemble_tasks.run_chunk` with plain arguments (the
sweep's canonical JSON and a chunk index), keyed by the sweep's digest and the chunk, retried
when a worker is lost. The driver stores each result as it arrives.
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
from collections.abc import Callable, Iterator
from typing import Any

from ..errors import InvalidParameterError, show_value
from ._ensemble_spec import SweepSpec
from ._ensemble_tasks import run_chunk

__all__ = ["LOCAL_HOST", "check_scheduler", "run_on_dask"]

LOCAL_HOST = "127.0.0.1"
"""Interface a ``local:N`` cluster listens on (loopback: nothing outside this machine)."""

_ADDRESS = re.compile(r"^(tcp|tls|inproc|ucx)://\S+$")
_LOCAL = re.compile(r"^local:(\d+)$")
_RETRIES = 2  # a chunk whose worker died is run again this many times before the sweep fails


def check_scheduler(scheduler: Any) -> str | None:
    """Validate ``scheduler``: None, "local:N", an address, or a Client (returned as None)."""
    if scheduler is None or hasattr(scheduler, "submit"):
        return None
    if isinstance(scheduler, str):
        match = _LOCAL.match(scheduler)
        if match and int(match[1]) < 1:
            raise InvalidParameterError(
                f"`scheduler` local:N needs N >= 1, got {show_value(scheduler)}"
            )
        if match or _ADDRESS.match(scheduler):
            return scheduler
    raise InvalidParameterError(
        "`scheduler` must be None (in-process), 'local:N' (N worker processes on this machine), "
        f"an address such as 'tcp://host:8786', or a distributed.Client, got "
        f"{show_value(scheduler)}"
    )


@contextlib.contextmanager
def _client(distributed: Any, scheduler: Any) -> Iterator[tuple[Any, int | None, str]]:
    """(client, engine threads per task, description); closes what it opened, client first."""
    if hasattr(scheduler, "submit"):
        address = getattr(getattr(scheduler, "scheduler", None), "address", None)
        yield scheduler, None, str(address or "client")
        return
    match = _LOCAL.match(scheduler)
    if match:
        workers = int(match[1])
        # One task per worker process; the compiled engine inside it gets the cores' share.
        threads = max(1, (os.cpu_count() or 1) // workers)
        cluster = distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host=LOCAL_HOST,
            dashboard_address=":0",  # a free port: the http server starts even without one
            silence_logs=logging.WARNING,
        )
        with cluster, distributed.Client(cluster, set_as_default=False) as client:
            yield client, threads, scheduler
        return
    with distributed.Client(scheduler, set_as_default=False, timeout="30s") as client:
        yield client, None, scheduler


def run_on_dask(
    distributed: Any,
    scheduler: Any,
    spec: SweepSpec,
    pending: list[int],
    sink: Callable[[dict[str, Any]], None],
) -> str:
    """Run the pending chunks on Dask, calling ``sink`` with each result as it arrives.

    Returns a description of where they ran. On any exception (KeyboardInterrupt included) the
    futures still running are cancelled and what this call opened is closed.
    """
    payload = spec.to_json()
    tag = spec.digest()[:16]
    with _client(distributed, scheduler) as (client, threads, where):
        futures = [
            client.submit(
                run_chunk,
                payload,
                c,
                threads,
                key=f"beaconpursuit-{tag}-chunk-{c}",
                retries=_RETRIES,
            )
            for c in pending
        ]
        try:
            for future in distributed.as_completed(futures, loop=client.loop):
                sink(future.result())
                future.release()
        finally:
            left = [f for f in futures if not f.done()]
            if left:
                client.cancel(left)
    return where
