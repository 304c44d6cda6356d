"""Serve the explorer's page on one address of this machine, the loopback address by default.

:func:`start` binds the address and returns the Bokeh server, not yet looping (its ``port`` is
the one bound); :func:`serve` starts it and loops until Ctrl-C. Each browser tab gets its own
page (:func:`.page.explore` is called once per session). The websocket accepts the page's own
address only (``HOST:PORT``, and ``localhost:PORT`` on the loopback address), so another web
site open in the same browser cannot drive the page.
"""

from __future__ import annotations

import contextlib
import ipaddress
import socket
from collections.abc import Callable
from typing import Any

from ...checks import instance, integer
from ...errors import InvalidParameterError

__all__ = ["LOOPBACK", "exposure_warning", "is_loopback", "serve", "start", "url_of"]

LOOPBACK = "127.0.0.1"
"""The address served by default: reachable from this machine only."""
TITLE = "beaconpursuit explorer"


def is_loopback(host: str) -> bool:
    """Whether ``host`` (a name or an address) means this machine only."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def exposure_warning(host: str) -> str | None:
    """The one-line warning for serving on ``host``, None on the loopback address."""
    if is_loopback(host):
        return None
    return (
        f"serving on {host}, not on the loopback address: other machines that reach {host} "
        "can open the explorer and run simulations on this one"
    )


def url_of(server: Any, host: str) -> str:
    """The page's address, ``http://HOST:PORT`` (IPv6 addresses in brackets)."""
    shown = f"[{host}]" if ":" in host else host
    return f"http://{shown}:{server.port}"


def _probe(host: str, port: int) -> int:
    """Bind ``host``:``port`` once and let it go: the port (the system's choice for 0).

    The server binds it again: the websocket's allowed origins must name the port before,
    and a busy port is refused here, where the socket is closed (Tornado's binding leaves
    it open).

    Raises
    ------
    OSError
        The port is in use, or the host is not an address of this machine.
    """
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as Tornado binds
        probe.bind((host, port))
        return int(probe.getsockname()[1])


def _origins(host: str, port: int) -> list[str]:
    shown = f"[{host}]" if ":" in host else host
    origins = [f"{shown}:{port}"]
    if is_loopback(host):
        origins += [f"localhost:{port}", f"127.0.0.1:{port}"]
    elif host in ("0.0.0.0", "::"):
        name = socket.gethostname()
        origins += [f"{name}:{port}", f"localhost:{port}", f"127.0.0.1:{port}"]
        with contextlib.suppress(OSError):
            origins += [f"{address}:{port}" for address in socket.gethostbyname_ex(name)[2]]
    return list(dict.fromkeys(origins))


def start(
    app_factory: Callable[[], Any] | None = None,
    *,
    host: str = LOOPBACK,
    port: int = 0,
) -> Any:
    """Bind ``host``:``port`` for the explorer and return the server, not yet looping.

    Parameters
    ----------
    app_factory : callable, optional
        Called once per browser session, returns the page [default: :func:`.page.explore`].
    host : str
        The address to bind [default: 127.0.0.1, this machine only].
    port : int
        The port, 0 for one the system picks.

    Returns
    -------
    bokeh.server.server.Server
        Its ``port`` is the port bound; ``start()`` then ``io_loop.start()`` serve.

    Raises
    ------
    InvalidParameterError
        ``port`` outside 0..65535, ``host`` not a string.
    OSError
        The address cannot be bound (the port is in use, the host is not this machine's).
    MissingDependencyError
        Panel is not installed.
    """
    from .page import explore, panel_module

    instance("host", host, str)
    port = integer("port", port)
    if not 0 <= port <= 65535:
        raise InvalidParameterError(f"`port` must lie in 0..65535, got {port}")
    pn = panel_module()
    port = _probe(host, port)
    factory = app_factory if app_factory is not None else explore

    def page() -> Any:  # a plain function: Panel shows other callables (a partial) as text
        return factory()

    return pn.io.server.get_server(
        page,
        port=port,
        address=host,
        websocket_origin=_origins(host, port),
        show=False,
        start=False,
        title=TITLE,
        verbose=False,
    )


def serve(
    app_factory: Callable[[], Any] | None = None,
    *,
    host: str = LOOPBACK,
    port: int = 0,
    show: bool = True,
    ready: Callable[[str], None] | None = None,
) -> None:
    """Serve the explorer until Ctrl-C.

    Parameters
    ----------
    app_factory : callable, optional
        Called once per browser session, returns the page [default: :func:`.page.explore`].
    host : str
        The address to bind [default: 127.0.0.1]. Another address serves the page to every
        machine that reaches it; a warning says so (:func:`exposure_warning`, through
        :func:`warnings.warn` unless ``ready`` is given, which then gets it first).
    port : int
        The port, 0 for one the system picks.
    show : bool
        Open the page in the default web browser.
    ready : callable, optional
        Called with each line for the user (the warning, then ``Explorer at URL``) once the
        address is bound.

    Raises
    ------
    OSError
        The address cannot be bound (the port is in use).

    Notes
    -----
    Ctrl-C (``KeyboardInterrupt``) stops the server and returns normally.
    """
    warning = exposure_warning(host)
    if warning is not None and ready is None:
        import warnings

        warnings.warn(warning, UserWarning, stacklevel=2)
    server = start(app_factory, host=host, port=port)
    url = url_of(server, host)
    if ready is not None:
        if warning is not None:
            ready(f"warning: {warning}")
        ready(f"Explorer at {url}")
    server.io_loop.asyncio_loop.set_exception_handler(_closed_tabs_quiet)
    try:
        server.start()
        if show:
            server.io_loop.add_callback(_open, url)
        server.io_loop.start()
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()


def _closed_tabs_quiet(loop: Any, context: dict[str, Any]) -> None:
    """The event loop's handler of errors nobody awaited: a write to the websocket of a tab
    closed a moment before (the playback's last frames) is no error; the rest is reported."""
    from tornado.iostream import StreamClosedError
    from tornado.websocket import WebSocketClosedError

    if isinstance(context.get("exception"), WebSocketClosedError | StreamClosedError):
        return
    loop.default_exception_handler(context)


def _open(url: str) -> None:
    import webbrowser

    webbrowser.open_new_tab(url)
