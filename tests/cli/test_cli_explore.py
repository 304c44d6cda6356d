"""``beaconpursuit explore``: its help, its address line, Ctrl-C, and its one-line errors.

One test serves for real in a child process (the address line, the page over HTTP, SIGINT);
the others run the command in this process, some with the server replaced by one that stops
at once (the lines printed around serving, the page a SCENARIO starts from).
"""

from __future__ import annotations

import importlib
import os
import re
import signal
import socket
import subprocess
import sys
import urllib.request
from pathlib import Path

import pytest
from click.testing import CliRunner

from beaconpursuit.cli import cli
from optional import require_module

ROOT = Path(__file__).resolve().parents[2]
ANNOUNCED = re.compile(r"^Explorer at (http://127\.0\.0\.1:(\d+))$")
HINT = 'pip install "beaconpursuit[explore]"'


def invoke(args):
    return CliRunner().invoke(cli, args)


@pytest.fixture
def serving():
    """The server module of the explorer (Panel needed)."""
    require_module("panel", "the explorer needs Panel (the [explore] extra)")
    return importlib.import_module("beaconpursuit.views.explore.server")


class Loop:
    """An event loop that ends as Ctrl-C ends it."""

    def __init__(self):
        self.asyncio_loop = self
        self.handler = None

    def set_exception_handler(self, handler):
        self.handler = handler

    def start(self):
        raise KeyboardInterrupt

    def add_callback(self, *args):
        raise AssertionError("--no-browser opens no browser")


class StopsAtOnce:
    """A server that binds nothing, serving until its loop ends."""

    port = 4321

    def __init__(self, factory, host, port):
        self.factory, self.host, self.asked_port = factory, host, port
        self.io_loop = Loop()
        self.started = self.stopped = False

    def start(self):
        self.started = True

    def stop(self):
        self.stopped = True


@pytest.fixture
def fake_server(serving, monkeypatch):
    made = []

    def start(app_factory=None, *, host, port):
        made.append(StopsAtOnce(app_factory, host, port))
        return made[-1]

    monkeypatch.setattr(serving, "start", start)
    return made


def test_help_lists_the_options():
    result = invoke(["explore", "--help"])
    assert result.exit_code == 0
    for option in ("--port", "--host", "--no-browser", "[SCENARIO]", "127.0.0.1", HINT):
        assert option in " ".join(result.output.split())


def test_help_imports_no_panel():
    code = (
        "import sys; from beaconpursuit.cli import main\n"
        "try:\n    main(['explore', '--help'])\nexcept SystemExit:\n    pass\n"
        "print(sorted(m for m in ('panel', 'bokeh', 'numba') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_the_address_line_then_ctrl_c_is_exit_0(fake_server):
    result = invoke(["explore", "--no-browser"])
    assert result.exit_code == 0, result.output
    assert result.stdout == "Explorer at http://127.0.0.1:4321\n"
    assert result.stderr == ""
    (server,) = fake_server
    assert (server.host, server.asked_port, server.stopped) == ("127.0.0.1", 0, True)


def test_another_host_is_served_with_a_one_line_warning(fake_server):
    result = invoke(["explore", "--no-browser", "--host", "0.0.0.0", "--port", "8123"])
    assert result.exit_code == 0, result.output
    (line,) = result.stderr.splitlines()
    assert line.startswith("warning: serving on 0.0.0.0, not on the loopback address")
    assert result.stdout == "Explorer at http://0.0.0.0:4321\n"
    assert (fake_server[0].host, fake_server[0].asked_port) == ("0.0.0.0", 8123)


def test_loopback_names_are_served_without_a_warning(fake_server):
    for host in ("localhost", "127.0.0.2", "::1"):
        result = invoke(["explore", "--no-browser", "--host", host])
        assert result.exit_code == 0 and result.stderr == "", result.output


def test_a_scenario_is_where_the_page_starts(fake_server):
    result = invoke(["explore", "spiral", "--no-browser"])
    assert result.exit_code == 0, result.output
    page = fake_server[0].factory()
    explorer = page.explorer
    assert explorer.setting.n == 3 and explorer.inputs["n"].value == 3
    explorer.stop()  # its playback, started outside a server
    assert explorer._callback is None


def test_a_busy_port_is_one_line(serving):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        result = invoke(["explore", "--no-browser", "--port", str(port)])
    assert result.exit_code == 2
    assert result.stdout == ""
    assert result.stderr.splitlines() == [
        f"error: cannot serve on 127.0.0.1:{port}: Address already in use"
    ]


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--port", "70000"], "--port"),
        (["--host", "no.such.host.invalid"], "cannot serve on no.such.host.invalid"),
        (["no-such-file.toml"], "no-such-file.toml"),
    ],
)
def test_bad_input_is_one_line(serving, args, words):
    result = invoke(["explore", "--no-browser", *args])
    assert result.exit_code == 2
    (line,) = result.stderr.splitlines()
    assert line.startswith("error: ") and words in line
    assert "Traceback" not in result.output


def test_without_panel_it_says_how_to_install_it(monkeypatch):
    import builtins

    real = builtins.__import__

    def no_panel(name, *args, **kwargs):
        if name.split(".")[0] in ("panel", "bokeh"):
            raise ImportError(f"No module named {name!r}")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_panel)
    result = invoke(["explore", "--no-browser"])
    assert result.exit_code == 2
    assert result.stdout == ""
    (line,) = result.stderr.splitlines()
    assert line.startswith("error: the explorer needs Panel and Bokeh") and line.endswith(HINT)


def test_it_serves_until_sigint_then_exits_0(tmp_path):
    require_module("panel", "the explorer needs Panel (the [explore] extra)")
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    proc = subprocess.Popen(
        [sys.executable, "-m", "beaconpursuit", "explore", "--no-browser"],
        cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        line = proc.stdout.readline().rstrip("\n")
        found = ANNOUNCED.match(line)
        assert found, line
        with urllib.request.urlopen(found.group(1) + "/", timeout=120) as response:
            assert response.status == 200
            assert "beaconpursuit explorer" in response.read().decode()
    finally:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert out == "" and err == ""
    assert list(tmp_path.iterdir()) == []  # nothing written
