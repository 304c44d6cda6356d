"""Fixtures of the explorer's browser test: the served explorer and headless Chromium.

``explorer`` starts ``beaconpursuit explore --no-browser --port 0`` in a child process in an
empty folder, reads the address from its one line ``Explorer at http://127.0.0.1:PORT``, and
stops it with Ctrl-C (SIGINT) at the end of the module, checking that it exits with status 0,
without a traceback, and that it wrote nothing into its working folder. ``chromium`` drives the
system's Chromium (Debian's ``chromium``) through Playwright. Where Panel, Playwright or the
browser is missing the tests skip, and fail under CI (``tests/optional.py``).
"""

from __future__ import annotations

import os
import queue
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from optional import missing, require_module

BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
ANNOUNCED = re.compile(r"^Explorer at (http://127\.0\.0\.1:(\d+))/?\s*$")
START_S = 180.0
"""Longest wait for the address line: a fresh install may compile numba kernels first."""
STOP_S = 30.0
"""Longest wait for the server to exit after Ctrl-C."""


def browser_path() -> str:
    """The system's Chromium (or Chrome), or :func:`missing`."""
    found = next((b for b in map(shutil.which, BROWSERS) if b), None)
    if found is None:
        missing("no headless browser (Debian: apt-get install -y chromium)")
    return found


def _cli_env() -> dict[str, str]:
    scripts = str(Path(sys.executable).parent)
    return {**os.environ, "PATH": scripts + os.pathsep + os.environ.get("PATH", "")}


@pytest.fixture(scope="session")
def cli_env() -> dict[str, str]:
    """The environment of a child ``beaconpursuit``: this interpreter's scripts first on PATH."""
    return _cli_env()


@pytest.fixture(scope="session")
def chromium() -> Iterator[object]:
    """A headless Chromium (Playwright ``Browser``), one for the session."""
    require_module("panel", "the explorer needs Panel (the [explore] extra)")
    sync_api = require_module(
        "playwright.sync_api", "the browser test drives Chromium with Playwright (the [test] extra)"
    )
    path = browser_path()
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=path, args=["--no-sandbox"])
        try:
            yield browser
        finally:
            browser.close()


@dataclass
class Served:
    """A running ``beaconpursuit explore``: its address, process and what it printed."""

    url: str
    process: subprocess.Popen
    folder: Path
    stdout: list[str] = field(default_factory=list)
    stderr: list[str] = field(default_factory=list)
    readers: list[threading.Thread] = field(default_factory=list)

    def close(self) -> None:
        """Wait for the readers to reach the end of the output, then close the pipes."""
        for reader in self.readers:
            reader.join(timeout=STOP_S)
        for stream in (self.process.stdout, self.process.stderr):
            if stream is not None:
                stream.close()


def _drain(stream, sink: list[str], lines: queue.Queue | None) -> None:
    # Read the child's output as it comes: a full pipe would block the server (Tornado logs).
    for line in stream:
        sink.append(line)
        if lines is not None:
            lines.put(line)
    if lines is not None:
        lines.put(None)


def _start(folder: Path) -> Served:
    proc = subprocess.Popen(
        [sys.executable, "-m", "beaconpursuit", "explore", "--no-browser", "--port", "0"],
        cwd=folder, env=_cli_env(), stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, bufsize=1,
    )  # fmt: skip
    served = Served("", proc, folder)
    lines: queue.Queue = queue.Queue()
    for args in ((proc.stdout, served.stdout, lines), (proc.stderr, served.stderr, None)):
        reader = threading.Thread(target=_drain, args=args, daemon=True)
        reader.start()
        served.readers.append(reader)
    deadline = time.monotonic() + START_S
    while True:
        try:
            line = lines.get(timeout=max(0.0, deadline - time.monotonic()))
        except queue.Empty:
            line = None
        if line is None:
            proc.kill()
            proc.wait()
            served.close()
            out, err = "".join(served.stdout)[-1000:], "".join(served.stderr)[-2000:]
            raise AssertionError(
                f"`beaconpursuit explore` printed no address line: stdout {out!r} stderr {err!r}"
            )
        found = ANNOUNCED.match(line)
        if found:
            served.url = found.group(1)
            return served


@pytest.fixture(scope="module")
def explorer(tmp_path_factory) -> Iterator[Served]:
    """``beaconpursuit explore`` on a free loopback port, stopped by Ctrl-C afterwards."""
    require_module("panel", "the explorer needs Panel (the [explore] extra)")
    folder = tmp_path_factory.mktemp("explorer-cwd")
    served = _start(folder)
    try:
        yield served
    finally:
        asked = len(served.stderr)
        if served.process.poll() is None:
            served.process.send_signal(signal.SIGINT)
        try:
            served.process.wait(timeout=STOP_S)
        except subprocess.TimeoutExpired:
            served.process.kill()
            served.process.wait()
            served.close()
            pytest.fail("`beaconpursuit explore` did not stop on Ctrl-C", pytrace=False)
        served.close()
    err = "".join(served.stderr[asked:])  # what Ctrl-C made it print
    assert served.process.returncode == 0, err[-2000:]
    assert "Traceback" not in err, err[-2000:]
    assert sorted(p.name for p in folder.iterdir()) == []  # it writes only where asked
