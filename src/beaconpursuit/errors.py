"""Typed exceptions of beaconpursuit.

Every error derives from :class:`BeaconPursuitError` and from the matching built-in, so callers
may catch either ``BeaconPursuitError`` or, say, ``ValueError``. Messages name the argument, the
rule and the value received.
"""

from __future__ import annotations

__all__ = [
    "BeaconPursuitError",
    "CoincidentAgentsError",
    "CollisionError",
    "InfeasibleDesignError",
    "IntegrationError",
    "InvalidParameterError",
    "MissingDependencyError",
    "ScenarioError",
    "ShapeError",
    "StepTooLargeError",
    "SweepStoreError",
]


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

    Raised by ``simulate(..., throw=True)``; carries the time and the agents involved
    (``agents[1] == -1`` means the beacon).
    """

    def __init__(self, message: str, *, time: float, agents: tuple[int, int]) -> None:
        self.time = time
        self.agents = agents
        super().__init__(message)
