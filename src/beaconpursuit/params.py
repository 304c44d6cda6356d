"""Parameters of the beacon-referenced cyclic CB pursuit law (`u_i_top_level`).

:class:`PursuitParams` is frozen and validated at construction: per-agent quantities are
broadcast to read-only float arrays of shape (n,). Variants come from
:func:`dataclasses.replace` (or :meth:`PursuitParams.replace`), which validates again.
"""

from __future__ import annotations

import dataclasses
import numbers
from typing import Any

import numpy as np
import numpy.typing as npt

from ._types import FloatArray
from .errors import InvalidParameterError, show_value

__all__ = ["ANGLE_MAX", "PursuitParams"]

# Tolerance for the homogeneity predicates (A1-A4): parameters that differ by less are equal.
_HOMOGENEOUS_ATOL = 1e-12

ANGLE_MAX = 1e6
"""Largest magnitude of an angle parameter (alpha_i, alpha_ib), in radians. The law uses an
angle only modulo 2 pi; one float step (ulp) of 1e6 is 1.2e-10 rad, and beyond about 1e16 it
exceeds 2 pi, so an angle of larger magnitude no longer names a direction to the accuracy of
the model (and the theory's branch counts, angle / pi, overflow for 1e308)."""


def _check_int(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InvalidParameterError(
            f"`{name}` must be an integer >= {minimum}, got {show_value(value)}"
        )
    if int(value) < minimum:
        raise InvalidParameterError(f"`{name}` must be an integer >= {minimum}, got {int(value)}")
    return int(value)


def _as_float(name: str, value: Any) -> float:
    if isinstance(value, bool):
        raise InvalidParameterError(f"`{name}` must be a real number, got {show_value(value)}")
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise InvalidParameterError(
            f"`{name}` must be a real number, got {show_value(value)}"
        ) from None
    if not np.isfinite(out):
        raise InvalidParameterError(f"`{name}` must be finite, got {out}")
    return out


def _per_agent(name: str, value: Any, n: int, *, positive: bool, angle: bool = False) -> FloatArray:
    """Broadcast a scalar or length-n sequence to a read-only (n,) float array; an ``angle``
    must lie within +-:data:`ANGLE_MAX`."""
    if isinstance(value, bool):
        raise InvalidParameterError(
            f"`{name}` must be a real number or {n} of them, got {show_value(value)}"
        )
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameterError(
            f"`{name}` must be a real number or {n} of them, got {show_value(value)}"
        ) from None
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    elif arr.shape != (n,):
        raise InvalidParameterError(
            f"`{name}` must be a scalar or have shape ({n},) (one per agent), got shape {arr.shape}"
        )
    bad = ~np.isfinite(arr)
    if bad.any():
        i = int(np.argmax(bad))
        raise InvalidParameterError(f"`{name}[{i}]` must be finite, got {arr[i]}")
    if positive and (arr <= 0).any():
        i = int(np.argmax(arr <= 0))
        raise InvalidParameterError(f"`{name}[{i}]` must be > 0, got {arr[i]}")
    if angle and (np.abs(arr) > ANGLE_MAX).any():
        i = int(np.argmax(np.abs(arr) > ANGLE_MAX))
        raise InvalidParameterError(
            f"`{name}[{i}]` must be an angle within +-{ANGLE_MAX:g} rad (it is used modulo 2 pi; "
            f"give it wrapped, e.g. in [-pi, pi)), got {arr[i]:g}"
        )
    arr.setflags(write=False)
    return arr


@dataclasses.dataclass(frozen=True, eq=False)
class PursuitParams:
    r"""Parameters of n agents under the beacon-referenced CB pursuit law.

    Implements the parameter set of `u_i_top_level`, `u_CB_i` and `u_Beacon_i`:

    .. math:: u_i = (1-\lambda) u_{CB}^i + \lambda u_B^i, \qquad \lambda \in (0, 1).

    Parameters
    ----------
    n : int
        Number of agents, >= 2. Agent i pursues agent i+1 (mod n).
    lam : float
        Weight lambda of the beacon term, in the open interval (0, 1).
    mu : float or array_like, shape (n,)
        CB gains mu_i > 0.
    mu_b : float or array_like, shape (n,)
        Beacon gains mu_i^b > 0.
    alpha : float or array_like, shape (n,)
        Bearing offsets alpha_i to the pursued agent i+1 (radians, magnitude at most
        :data:`ANGLE_MAX` = 1e6).
    alpha_b : float or array_like, shape (n,)
        Bearing offsets alpha_ib to the beacon (radians, as ``alpha``); alpha_0 under A3.
    speed : float or array_like, shape (n,)
        Speeds nu_i > 0.
    beacon : array_like, shape (2,)
        Beacon position r_b.

    Raises
    ------
    InvalidParameterError
        Naming the argument, the rule and the value.

    Examples
    --------
    >>> p = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    >>> p.is_homogeneous()
    True
    >>> p.alpha.shape
    (3,)
    """

    n: int
    lam: float
    mu: FloatArray
    mu_b: FloatArray
    alpha: FloatArray
    alpha_b: FloatArray
    speed: FloatArray = dataclasses.field(default=1.0)  # type: ignore[assignment]
    beacon: FloatArray = dataclasses.field(default=(0.0, 0.0))  # type: ignore[assignment]

    def __post_init__(self) -> None:
        n = _check_int("n", self.n, 2)
        lam = _as_float("lam", self.lam)
        if not 0.0 < lam < 1.0:
            raise InvalidParameterError(f"`lam` must lie in the open interval (0, 1), got {lam}")
        set_ = object.__setattr__
        set_(self, "n", n)
        set_(self, "lam", lam)
        set_(self, "mu", _per_agent("mu", self.mu, n, positive=True))
        set_(self, "mu_b", _per_agent("mu_b", self.mu_b, n, positive=True))
        set_(self, "alpha", _per_agent("alpha", self.alpha, n, positive=False, angle=True))
        set_(self, "alpha_b", _per_agent("alpha_b", self.alpha_b, n, positive=False, angle=True))
        set_(self, "speed", _per_agent("speed", self.speed, n, positive=True))
        try:
            beacon = np.array(self.beacon, dtype=float)
        except (TypeError, ValueError):
            raise InvalidParameterError(
                f"`beacon` must be a point (x, y), got {show_value(self.beacon)}"
            ) from None
        if beacon.shape != (2,) or not np.isfinite(beacon).all():
            raise InvalidParameterError(f"`beacon` must be a finite point (x, y), got {beacon}")
        beacon.setflags(write=False)
        set_(self, "beacon", beacon)

    # -- constructors -------------------------------------------------------------------------
    @classmethod
    def from_common(
        cls,
        n: int,
        *,
        lam: float,
        mu: float,
        alpha0: float,
        alpha: npt.ArrayLike,
        speed: float = 1.0,
        beacon: npt.ArrayLike = (0.0, 0.0),
    ) -> PursuitParams:
        """The common case of the paper: A1-A3 (one speed, mu_i = mu_i^b = mu, alpha_ib = alpha_0).

        ``alpha`` may still differ per agent (Theorem 1); a scalar gives A4 as well.
        """
        return cls(
            n=n, lam=lam, mu=mu, mu_b=mu, alpha=alpha, alpha_b=alpha0, speed=speed, beacon=beacon
        )

    def replace(self, **changes: Any) -> PursuitParams:
        """A copy with some fields changed, validated again."""
        return dataclasses.replace(self, **changes)

    # -- the paper's assumptions ---------------------------------------------------------------
    @staticmethod
    def _common(values: FloatArray) -> bool:
        return bool(np.ptp(values) <= _HOMOGENEOUS_ATOL)

    def satisfies_a1(self) -> bool:
        """A1: all agents have the same constant speed (the paper then scales it to 1)."""
        return self._common(self.speed)

    def satisfies_a2(self) -> bool:
        """A2: common, equal gains mu_i = mu_i^b = mu."""
        return self._common(np.concatenate([self.mu, self.mu_b]))

    def satisfies_a3(self) -> bool:
        """A3: common beacon bearing offset alpha_ib = alpha_0."""
        return self._common(self.alpha_b)

    def satisfies_a4(self) -> bool:
        """A4: common neighbour bearing offset alpha_i = alpha."""
        return self._common(self.alpha)

    def satisfies_a1_a3(self) -> bool:
        """A1, A2 and A3: the setting of `CL_dynamics_n_simplified` and Theorem 1."""
        return self.satisfies_a1() and self.satisfies_a2() and self.satisfies_a3()

    def is_homogeneous(self) -> bool:
        """A1-A4 all hold: the setting of the stability analysis (Sec. `sec:Local_Stability`)."""
        return self.satisfies_a1_a3() and self.satisfies_a4()

    # -- common values (valid under the matching assumption) ------------------------------------
    @property
    def alpha0(self) -> float:
        """alpha_0, the common beacon bearing offset (A3); raises if A3 fails."""
        if not self.satisfies_a3():
            raise InvalidParameterError(f"`alpha_b` is not common (A3 fails): {self.alpha_b}")
        return float(self.alpha_b[0])

    @property
    def mu_common(self) -> float:
        """mu, the common gain (A2); raises if A2 fails."""
        if not self.satisfies_a2():
            raise InvalidParameterError(
                f"`mu` and `mu_b` are not one common gain (A2 fails): {self.mu}, {self.mu_b}"
            )
        return float(self.mu[0])

    @property
    def speed_common(self) -> float:
        """nu, the common speed (A1); raises if A1 fails."""
        if not self.satisfies_a1():
            raise InvalidParameterError(f"`speed` is not common (A1 fails): {self.speed}")
        return float(self.speed[0])

    # -- value semantics -----------------------------------------------------------------------
    def _key(self) -> tuple[Any, ...]:
        return (
            self.n,
            self.lam,
            *(getattr(self, f).tobytes() for f in _ARRAY_FIELDS),
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PursuitParams):
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python form (lists of floats), for JSON, TOML and NetCDF attributes."""
        out: dict[str, Any] = {"n": self.n, "lam": self.lam}
        for f in _ARRAY_FIELDS:
            out[f] = [float(v) for v in getattr(self, f)]
        return out


_ARRAY_FIELDS = ("mu", "mu_b", "alpha", "alpha_b", "speed", "beacon")
