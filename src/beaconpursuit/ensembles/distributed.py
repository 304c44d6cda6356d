"""Running a sweep's chunks on Dask distributed: the scheduler argument, clients, futures.

Private: used by :func:`beaconpursuit.ensembles.run_sweep`, which imports
``distributed`` (with a typed error when it is missing) and passes the module in, so nothing
here imports it.

Tasks are :func:`~beaconpursuit.ensembles.chunks.run_chunk` with plain arguments (the
sweep's canonical JSON and a chunk index), keyed by the sweep's digest and the chunk. The driver
stores each result as it arrives. A chunk whose worker dies is run again on another worker, at
most :data:`ALLOWED_FAILURES` times on a ``local:N`` cluster (the scheduler's own
``distributed.scheduler.allowed-failures`` elsewhere); a chunk that raises is not run again (its
runs are deterministic: it would raise again). A lost scheduler or a chunk that keeps killing
its workers ends the sweep with :class:`~beaconpursuit.errors.DistributedError`.

Ctrl-C: while the chunks run, SIGINT only sets a flag, and the driver's loop raises
KeyboardInterrupt between two results, so a chunk being stored is stored whole and the cluster is
shut down to the end (a KeyboardInterrupt at an arbitrary point can land in Dask's callbacks and
finalizers, which swallow it, or cut the shutdown short). A ``local:N`` cluster's threads and
worker processes start with SIGINT blocked: a Ctrl-C at the terminal, which goes to the whole
process group, reaches the driver alone.
"""

from __future__ import annotations

import contextlib
import logging
import os
import re
import signal
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import CancelledError
from typing import Any

from ..errors import DistributedError, InvalidParameterError, show_value
from .chunks import run_chunk
from .spec import SweepSpec

__all__ = ["ALLOWED_FAILURES", "LOCAL_HOST", "check_scheduler", "run_on_dask", "usable_cores"]

LOCAL_HOST = "127.0.0.1"
"""Interface a ``local:N`` cluster listens on (loopback: nothing outside this machine)."""

ALLOWED_FAILURES = 2
"""Deaths of the worker running a chunk after which a ``local:N`` cluster gives the chunk up
(so a chunk gets ALLOWED_FAILURES + 1 tries); Dask's own default is 3."""

_ADDRESS = re.compile(r"^(tcp|tls|inproc|ucx)://\S+$")
_LOCAL = "local:"
_POLL = 0.05  # seconds between two looks at the finished chunks and at Ctrl-C


def usable_cores() -> int:
    """The CPU cores this process may run on (its affinity mask, where the system has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # pragma: no cover - macOS, Windows
        return os.cpu_count() or 1


def _local_workers(scheduler: str) -> int | None:
    """N of ``"local:N"``, checked (1 <= N <= the usable cores); None for any other string."""
    if not scheduler.startswith(_LOCAL):
        return None
    text, cores = scheduler[len(_LOCAL) :], usable_cores()
    # Digits only, and few of them: int() of a 5,000-digit string raises a ValueError of its own.
    workers = int(text) if re.fullmatch(r"[0-9]{1,9}", text) else 0
    if not 1 <= workers <= cores:
        raise InvalidParameterError(
            f"`scheduler` must be local:N with a whole number N from 1 to {cores} (the CPU cores "
            f"this process may use: one worker process each at most), got {scheduler!r}"
        )
    return workers


def check_scheduler(scheduler: Any) -> str | None:
    """Validate ``scheduler``: None, "local:N", an address, or a Client (returned as None).

    Raises
    ------
    InvalidParameterError
        For anything else; for ``local:N`` unless N is a whole number from 1 to
        :func:`usable_cores`.
    """
    if scheduler is None or hasattr(scheduler, "submit"):
        return None
    if isinstance(scheduler, str) and (
        _local_workers(scheduler) is not None or _ADDRESS.match(scheduler)
    ):
        return scheduler
    raise InvalidParameterError(
        "`scheduler` must be None (in-process), 'local:N' (N worker processes on this machine), "
        f"an address such as 'tcp://host:8786', or a distributed.Client, got "
        f"{show_value(scheduler)}"
    )


class _CtrlC:
    """SIGINT while entered: noted in :attr:`pending`, raised by :meth:`check` where it is safe.

    Installed only in the main thread and over Python's default handler (a program's own
    handler is left alone). With :attr:`immediate` set, SIGINT raises at once, as by default.
    On a clean exit a Ctrl-C that came during the shutdown is raised then.
    """

    def __init__(self) -> None:
        self.pending = False
        self.immediate = False
        self._previous: Any = None

    def __enter__(self) -> _CtrlC:
        main = threading.current_thread() is threading.main_thread()
        if main and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def _handle(self, signum: int, frame: Any) -> None:
        if self.immediate:
            raise KeyboardInterrupt
        self.pending = True

    def check(self) -> None:
        """Raise KeyboardInterrupt if Ctrl-C was pressed."""
        if self.pending:
            raise KeyboardInterrupt

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None
        if exc_type is None:
            self.check()


@contextlib.contextmanager
def _sigint_blocked() -> Iterator[None]:
    """SIGINT blocked in this thread meanwhile, and in the threads and processes it starts
    (they inherit the mask, and keep it); a Ctrl-C pressed meanwhile arrives at the end."""
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - Windows
        yield
        return
    from multiprocessing import resource_tracker

    # Starting the tracker (at the first worker process) unblocks SIGINT in the thread that
    # starts it, and so in every thread that thread starts: start it first, from here.
    resource_tracker.ensure_running()
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


class _Mute(logging.Filter):
    def filter(self, record: logging.LogRecord) -> bool:
        return False


def _close_quietly(client: Any) -> None:
    """Close a client this call opened. One that lost its scheduler logs the traceback of its
    reconnection as the close cancels it: the sweep's error says what happened instead."""
    logger, mute = logging.getLogger("distributed.client"), _Mute()
    logger.addFilter(mute)
    try:
        client.close()
    finally:
        logger.removeFilter(mute)


@contextlib.contextmanager
def _client(
    distributed: Any, scheduler: Any, ctrl_c: _CtrlC
) -> Iterator[tuple[Any, int | None, str, str | None]]:
    """(client, engine threads per task, description, scheduler address); closes what it
    opened, client first."""
    if hasattr(scheduler, "submit"):
        address = getattr(getattr(scheduler, "scheduler", None), "address", None)
        yield scheduler, None, str(address or "client"), address
        return
    workers = _local_workers(scheduler)
    with contextlib.ExitStack() as opened:
        if workers is None:
            ctrl_c.immediate = True  # connecting may take the whole timeout: let Ctrl-C cut it
            try:
                client = distributed.Client(scheduler, set_as_default=False, timeout="30s")
            finally:
                ctrl_c.immediate = False
            opened.callback(_close_quietly, client)
            yield client, None, scheduler, scheduler
            return
        # The in-process scheduler logs at CRITICAL, with a traceback, a comm that closes while
        # it cancels the tasks of an interrupted sweep (silence_logs keeps CRITICAL): the
        # sweep says what happened in its own line. Removed after the cluster has closed.
        scheduler_log, mute = logging.getLogger("distributed.scheduler"), _Mute()
        scheduler_log.addFilter(mute)
        opened.callback(scheduler_log.removeFilter, mute)
        # One task per worker process; the compiled engine inside it gets the cores' share.
        threads = max(1, usable_cores() // workers)
        import dask

        # Saturation 1: a worker holds only the chunk it runs (Dask's 1.1 hands a one-thread
        # worker a second one), so a worker's death counts against that chunk alone.
        saturation = {"distributed.scheduler.worker-saturation": 1.0}
        with _sigint_blocked(), dask.config.set(saturation):
            cluster = opened.enter_context(
                distributed.LocalCluster(
                    n_workers=workers,
                    threads_per_worker=1,
                    processes=True,
                    host=LOCAL_HOST,
                    dashboard_address=":0",  # a free port: the http server starts even without one
                    # The sweep reports its own failures in one line; Dask's log (of this process
                    # and of the workers) would add tracebacks of the same events.
                    silence_logs=logging.CRITICAL,
                    scheduler_kwargs={"allowed_failures": ALLOWED_FAILURES},
                )
            )
            client = opened.enter_context(distributed.Client(cluster, set_as_default=False))
        yield client, threads, scheduler, cluster.scheduler_address


def _result(distributed: Any, future: Any, chunk: int, address: str | None) -> dict[str, Any]:
    """The chunk's result; Dask's own failures as DistributedError, the chunk's own errors as
    they are."""
    where = f" {address}" if address else ""
    try:
        return future.result()
    except distributed.KilledWorker as err:
        worker = getattr(getattr(err, "last_worker", None), "address", None)
        tries = getattr(err, "allowed_failures", ALLOWED_FAILURES) + 1
        raise DistributedError(
            f"chunk {chunk} failed: the Dask worker running it died on each of its {tries} tries "
            f"(the last was {worker or 'unknown'})",
            chunk=chunk,
            address=worker,
        ) from None
    except CancelledError as err:
        reason = getattr(err, "reason", "unknown")
        if reason == "scheduler-connection-lost":
            message = f"lost the connection to the Dask scheduler{where} while chunk {chunk} ran"
        else:
            message = f"chunk {chunk} was cancelled by the Dask scheduler{where} ({reason})"
        raise DistributedError(message, chunk=chunk, address=address) from None
    except OSError as err:
        if future.status == "error":  # raised by the chunk itself
            raise
        raise DistributedError(
            f"lost the connection to the Dask scheduler{where} while fetching chunk {chunk} "
            f"({type(err).__name__})",
            chunk=chunk,
            address=address,
        ) from None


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

    Raises
    ------
    DistributedError
        When the scheduler is lost or a chunk's workers keep dying.
    KeyboardInterrupt
        On Ctrl-C, after the chunk being stored is stored and the cluster is shut down.
    """
    payload = spec.to_json()
    tag = spec.digest()[:16]
    with _CtrlC() as ctrl_c, _client(distributed, scheduler, ctrl_c) as opened:
        client, threads, where, address = opened
        futures = [
            client.submit(run_chunk, payload, c, threads, key=f"beaconpursuit-{tag}-chunk-{c}")
            for c in pending
        ]
        chunk_of = {future.key: c for future, c in zip(futures, pending, strict=True)}
        try:
            finished = distributed.as_completed(futures, loop=client.loop, raise_errors=False)
            while not finished.is_empty():
                ctrl_c.check()
                if not finished.has_ready():
                    time.sleep(_POLL)
                    continue
                future = next(finished)
                sink(_result(distributed, future, chunk_of[future.key], address))
                future.release()
        finally:
            left = [f for f in futures if not f.done()]
            if left:
                client.cancel(left)
    return where
