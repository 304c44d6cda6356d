"""Typed exceptions of beaconpursuit.

Every error derives from :class:`BeaconPursuitError` and from the matching built-in, so callers
may catch either ``BeaconPursuitError`` or, say, ``ValueError``. Messages name the argument, the
rule and the value received; :func:`show_value` renders that value, cut to a line.

Messages number agents from 1 to n, as the paper does ("agents 1 and 2 coincide" for rows 0 and
1 of a state array); arrays and fields such as ``CollisionInfo.agents`` and
``CollisionError.agents`` keep the 0-based index. Messages cite the paper by its printed numbers
(Theorem 1, equation (22)); docstrings cite it by the labels of its source.
"""

from __future__ import annotations

__all__ = [
    "SHOWN_CHARACTERS",
    "BeaconPursuitError",
    "CoincidentAgentsError",
    "CollisionError",
    "DistributedError",
    "InfeasibleDesignError",
    "IntegrationError",
    "InvalidParameterError",
    "MissingDependencyError",
    "ResourceError",
    "RunInterrupted",
    "ScenarioError",
    "ShapeError",
    "StepTooLargeError",
    "SweepStoreError",
    "show_value",
]

SHOWN_CHARACTERS = 80
"""How many characters of a value an error message shows (then an ellipsis and its size)."""

_CLOSERS = {"'": "'", '"': '"', "[": "]", "(": ")", "{": "}"}


def show_value(value: object, limit: int = SHOWN_CHARACTERS) -> str:
    """The value as an error message shows it: its repr on one line, cut to about ``limit``.

    A longer repr keeps its first ``limit`` characters, then ``...``, the closing quote or
    bracket, and the size of the value: characters of a string, items of a sized container,
    the shape of an array, else characters of the repr.

    Parameters
    ----------
    value : object
    limit : int
        Characters of the repr kept, > 0.

    Returns
    -------
    str

    Examples
    --------
    >>> show_value(0.5)
    '0.5'
    >>> show_value("x" * 5000, limit=8)
    "'xxxxxxx...' (5000 characters)"
    >>> show_value(list(range(1000)), limit=12)
    '[0, 1, 2, 3,...] (1000 items)'
    """
    if isinstance(value, str):
        text = repr(value[: limit + 1])  # bounded work for a long string
        if len(value) <= limit and len(text) <= limit + 2:
            return text
        return f"{text[:limit]}...{text[0]} ({len(value)} characters)"
    text = " ".join(repr(value).split())
    shape = getattr(value, "shape", None)
    if len(text) > limit and type(value).__module__ == "numpy" and isinstance(shape, tuple):
        import numpy as np

        with np.printoptions(threshold=8, edgeitems=2):
            text = " ".join(repr(value).split())
        if len(text) <= limit:
            return text if "shape=" in text else f"{text} (shape {shape})"
        size = f"shape {shape}"
    elif len(text) <= limit:
        return text
    else:
        try:
            count = len(value)  # type: ignore[arg-type]
            size = f"{count} item{'' if count == 1 else 's'}"
        except TypeError:
            size = f"{len(text)} characters"
    return f"{text[:limit].rstrip()}...{_CLOSERS.get(text[0], '')} ({size})"


class BeaconPursuitError(Exception):
    """Root of every error raised by beaconpursuit."""


class InvalidParameterError(BeaconPursuitError, ValueError):
    """A parameter violates its rule (range, sign, length, finiteness)."""


class ShapeError(BeaconPursuitError, ValueError):
    """An array has the wrong shape, or a shape vector is inconsistent."""


class CoincidentAgentsError(BeaconPursuitError, ValueError):
    """Two agents (or an agent and the beacon) coincide, so the shape variables are undefined.

    The shape variables of `Scalar_Shape_DEFN` need ``rho_i > 0`` and ``rho_ib > 0``.
    """


class ScenarioError(BeaconPursuitError, ValueError):
    """A TOML scenario is malformed; the message starts with the key path."""

    def __init__(self, message: str, *, key: str | None = None) -> None:
        self.key = key
        super().__init__(f"{key}: {message}" if key else message)


class InfeasibleDesignError(BeaconPursuitError, ValueError):
    """No parameters meet a design request; the message says which requirement cannot be met."""


class MissingDependencyError(BeaconPursuitError, ImportError):
    """An optional dependency (zarr, dask.distributed, imageio-ffmpeg) is not installed."""


class SweepStoreError(BeaconPursuitError, ValueError):
    """A path cannot take this sweep's results: it holds another sweep, or is not a store."""


class DistributedError(BeaconPursuitError, RuntimeError):
    """Dask could not finish a sweep: the scheduler was lost, or a chunk's workers kept dying.

    The chunks stored before it are kept; the sweep resumes from them. ``chunk`` is the chunk
    that failed (None when the whole sweep was cut off), ``address`` the worker that died last
    or the scheduler that was lost (None when unknown).
    """

    def __init__(self, message: str, *, chunk: int | None = None, address: str | None = None):
        self.chunk = chunk
        self.address = address
        super().__init__(message)


class IntegrationError(BeaconPursuitError, RuntimeError):
    """The integrator failed (step size underflow, non-finite state)."""


class StepTooLargeError(IntegrationError):
    """A fixed step was too large for the motion: an agent turned by more than pi rad in one step.

    Raised by ``simulate(..., throw=True)``; carries the step ``dt``, the estimate of the largest
    stable step ``stable_dt`` and the ``time`` of the last good state.
    """

    def __init__(self, message: str, *, dt: float, stable_dt: float, time: float) -> None:
        self.dt = dt
        self.stable_dt = stable_dt
        self.time = time
        super().__init__(message)


class CollisionError(BeaconPursuitError, RuntimeError):
    """Two agents (or an agent and the beacon) came closer than the collision threshold.

    Raised by ``simulate(..., throw=True)``; carries the time and the agents involved, as
    0-based indices (``agents[1] == -1`` means the beacon); the message numbers them from 1.
    """

    def __init__(self, message: str, *, time: float, agents: tuple[int, int]) -> None:
        self.time = time
        self.agents = agents
        super().__init__(message)


class ResourceError(BeaconPursuitError, MemoryError):
    """A request is valid but needs more memory than the machine has available (the saved
    frames of a run); the message names the size and the settings that reduce it."""


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT) stopped a run between two slices of its integration.

    ``trajectory`` holds what was integrated: status "interrupted" and ``t_final`` the time
    reached (or, when the signal came during the last slice, the finished run). It derives
    from :class:`KeyboardInterrupt` only, not from :class:`BeaconPursuitError`: an interrupt is
    not an error of the input, and ``except Exception`` must not swallow it.
    """

    def __init__(self, message: str, *, trajectory: object) -> None:
        self.trajectory = trajectory
        super().__init__(message)
