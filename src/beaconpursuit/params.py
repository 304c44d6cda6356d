"""Parameters of the beacon-referenced cyclic CB pursuit law (`u_i_top_level`).

:class:`PursuitParams` is frozen and validated at construction: per-agent quantities are
broadcast to read-only float arrays of shape (n,). Variants come from
:func:`dataclasses.replace` (or :meth:`PursuitParams.replace`), which validates again.
:class:`PursuitParamsBatch` holds B members at once, the same fields with a leading member
axis, validated in one vectorised pass; indexing it gives one member's :class:`PursuitParams`.
"""

from __future__ import annotations

import dataclasses
import numbers
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from ._types import FloatArray
from .checks import integer, point, real
from .errors import InvalidParameterError, show_value

__all__ = ["ANGLE_MAX", "PursuitParams", "PursuitParamsBatch"]

# Tolerance for the homogeneity predicates (A1-A4): parameters that differ by less are equal.
_HOMOGENEOUS_ATOL = 1e-12

ANGLE_MAX = 1e6
"""Largest magnitude of an angle parameter (alpha_i, alpha_ib), in radians. The law uses an
angle only modulo 2 pi; one float step (ulp) of 1e6 is 1.2e-10 rad, and beyond about 1e16 it
exceeds 2 pi, so an angle of larger magnitude no longer names a direction to the accuracy of
the model (and the theory's branch counts, angle / pi, overflow for 1e308)."""


def _floats(value: Any) -> FloatArray | None:
    """``value`` as a new float array, or None where it is not real numbers: bools and strings
    (``"0.5"``) are refused, as a scenario file refuses them."""
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):  # ragged
        return None
    return np.array(arr, dtype=float) if arr.dtype.kind in "iuf" else None


def _per_agent(name: str, value: Any, n: int, *, positive: bool, angle: bool = False) -> FloatArray:
    """Broadcast a scalar or length-n sequence to a read-only (n,) float array; an ``angle``
    must lie within +-:data:`ANGLE_MAX`."""
    arr = _floats(value)
    if arr is None:
        raise InvalidParameterError(
            f"`{name}` must be a real number or {n} of them, got {show_value(value)}"
        )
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

    .. math:: u_i = (1-\lambda) u_{CB}^i + \lambda u_B^i, \qquad \lambda \in [0, 1].

    The law is defined on the closed interval: lambda = 0 is the original cyclic CB pursuit (the
    beacon term off), lambda = 1 beacon tracking alone. The paper's analysis (Theorems 1-3)
    keeps to the open interval (0, 1), and the theory functions refuse the endpoints.

    Parameters
    ----------
    n : int
        Number of agents, >= 2. Agent i pursues agent i+1 (mod n).
    lam : float
        Weight lambda of the beacon term, in the closed interval [0, 1].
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
        n = integer("n", self.n, 2)
        lam = real("lam", self.lam)
        if not 0.0 <= lam <= 1.0:
            raise InvalidParameterError(f"`lam` must lie in the closed interval [0, 1], got {lam}")
        set_ = object.__setattr__
        set_(self, "n", n)
        set_(self, "lam", lam)
        set_(self, "mu", _per_agent("mu", self.mu, n, positive=True))
        set_(self, "mu_b", _per_agent("mu_b", self.mu_b, n, positive=True))
        set_(self, "alpha", _per_agent("alpha", self.alpha, n, positive=False, angle=True))
        set_(self, "alpha_b", _per_agent("alpha_b", self.alpha_b, n, positive=False, angle=True))
        set_(self, "speed", _per_agent("speed", self.speed, n, positive=True))
        set_(self, "beacon", point("beacon", self.beacon))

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

    @classmethod
    def _trusted(cls, n: int, lam: float, arrays: Sequence[FloatArray]) -> PursuitParams:
        """An instance from values that passed these checks already (read-only float arrays
        in the order of :data:`_ARRAY_FIELDS`): a member of a :class:`PursuitParamsBatch`."""
        out = object.__new__(cls)
        set_ = object.__setattr__
        set_(out, "n", n)
        set_(out, "lam", lam)
        for name, arr in zip(_ARRAY_FIELDS, arrays, strict=True):
            set_(out, name, arr)
        return out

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
_AGENT_FIELDS = ("mu", "mu_b", "alpha", "alpha_b", "speed")
_ANGLE_FIELDS = frozenset({"alpha", "alpha_b"})


def _member_axis(
    name: str, value: Any, tail: tuple[int, ...], shapes: str, *, column: bool
) -> np.ndarray:
    """``value`` as a float array: shape ``tail`` (shared by the members), (B, *tail) (per
    member) or, with ``column``, a scalar or (B, 1) (one value per member for all agents)."""
    arr = _floats(value)
    if arr is None:
        raise InvalidParameterError(
            f"`{name}` must be real numbers ({shapes}), got {show_value(value)}"
        )
    allowed = arr.shape == tail or (arr.ndim == len(tail) + 1 and arr.shape[1:] == tail)
    if column:
        allowed = allowed or arr.ndim == 0 or (arr.ndim == 2 and arr.shape[1] == 1)
    if not allowed:
        raise InvalidParameterError(f"`{name}` must have {shapes}, got shape {arr.shape}")
    return arr


@dataclasses.dataclass(frozen=True, eq=False, repr=False)
class PursuitParamsBatch(Sequence[PursuitParams]):
    r"""The parameters of B members of n agents each: :class:`PursuitParams` with a leading
    member axis, validated once for all members.

    Each field takes one value for every member (the shapes of :class:`PursuitParams`) or one
    per member: ``lam`` shape (B,); the per-agent fields shape (B, n), or (B, 1) for one value
    per member shared by its agents; ``beacon`` shape (B, 2). A 1-D per-agent field is one
    value per agent, shared by the members (as in :class:`PursuitParams`). The fields are
    stored broadcast to read-only float arrays: ``lam`` (B,), ``mu``, ``mu_b``, ``alpha``,
    ``alpha_b``, ``speed`` (B, n), ``beacon`` (B, 2). B comes from the fields that have a
    member axis (they must agree); with none, B = 1.

    It is a sequence of its members: ``len(batch)`` is B, ``batch[b]`` is member b as a
    :class:`PursuitParams` (without validating it again), and a slice, an index array or a
    boolean mask selects members as a new batch.

    Parameters
    ----------
    n : int
        Number of agents of every member, >= 2.
    lam : float or array_like, shape (B,)
    mu, mu_b, alpha, alpha_b, speed : float or array_like, shape (n,), (B, n) or (B, 1)
    beacon : array_like, shape (2,) or (B, 2)

    Raises
    ------
    InvalidParameterError
        For a shape that fits none of the above, member axes of different lengths, or a value
        that breaks a rule of :class:`PursuitParams`: the message names the first member that
        breaks one, then the argument, the rule and the value as :class:`PursuitParams` does
        ("member 3: `mu[1]` must be > 0, got -1.0").

    Examples
    --------
    >>> alpha = np.linspace(0.4, 0.6, 5)[:, None]  # one alpha per member
    >>> batch = PursuitParamsBatch(n=3, lam=0.5, mu=1.0, mu_b=1.0, alpha=alpha, alpha_b=0.7)
    >>> len(batch), batch.alpha.shape
    (5, (5, 3))
    >>> batch[1] == PursuitParams(n=3, lam=0.5, mu=1.0, mu_b=1.0, alpha=0.45, alpha_b=0.7)
    True
    """

    n: int
    lam: FloatArray
    mu: FloatArray
    mu_b: FloatArray
    alpha: FloatArray
    alpha_b: FloatArray
    speed: FloatArray = dataclasses.field(default=1.0)  # type: ignore[assignment]
    beacon: FloatArray = dataclasses.field(default=(0.0, 0.0))  # type: ignore[assignment]

    def __post_init__(self) -> None:
        n = integer("n", self.n, 2)
        per_agent = f"a scalar, shape ({n},) (one per agent), (B, {n}) or (B, 1) (one per member)"
        values = {"lam": _member_axis("lam", self.lam, (), "a scalar or shape (B,)", column=False)}
        for name in _AGENT_FIELDS:
            values[name] = _member_axis(name, getattr(self, name), (n,), per_agent, column=True)
        values["beacon"] = _member_axis(
            "beacon", self.beacon, (2,), "shape (2,) or (B, 2)", column=False
        )
        lengths = {k: v.shape[0] for k, v in values.items() if v.ndim == (1 if k == "lam" else 2)}
        sizes = set(lengths.values())
        if len(sizes) > 1:
            shown = ", ".join(f"`{k}` B={v}" for k, v in lengths.items())
            raise InvalidParameterError(f"the member axes must have one length B, got {shown}")
        B = sizes.pop() if sizes else 1
        if B < 1:
            raise InvalidParameterError(
                "a PursuitParamsBatch must hold at least one member, got B=0"
            )
        shape = {"lam": (B,), "beacon": (B, 2), **dict.fromkeys(_AGENT_FIELDS, (B, n))}
        out = {}
        for name, arr in values.items():
            full = np.array(np.broadcast_to(arr, shape[name]), dtype=float, order="C")
            full.setflags(write=False)
            out[name] = full
        bad = _bad_members(n, out)
        if bad.any():
            self._raise_for(int(np.argmax(bad)), n, out)
        set_ = object.__setattr__
        set_(self, "n", n)
        for name, arr in out.items():
            set_(self, name, arr)

    @staticmethod
    def _raise_for(b: int, n: int, fields: dict[str, FloatArray]) -> None:
        """Raise what :class:`PursuitParams` raises for member b, naming the member."""
        try:
            PursuitParams(n=n, **{k: v[b] for k, v in fields.items()})
        except InvalidParameterError as err:
            raise InvalidParameterError(f"member {b}: {err}") from None
        raise AssertionError(f"member {b} breaks a rule that PursuitParams accepts")  # unreachable

    # -- constructors -------------------------------------------------------------------------
    @classmethod
    def from_params(cls, params: Sequence[PursuitParams]) -> PursuitParamsBatch:
        """The batch of the members ``params`` (each a :class:`PursuitParams`, all with the same
        n), without validating their values again.

        Raises
        ------
        InvalidParameterError
            If ``params`` is empty, an item is not a PursuitParams or the n differ.
        """
        plist = list(params)
        for b, p in enumerate(plist):
            if not isinstance(p, PursuitParams):
                raise InvalidParameterError(
                    f"`params[{b}]` must be a PursuitParams, got {show_value(p)}"
                )
        if not plist:
            raise InvalidParameterError("`params` must hold at least one PursuitParams, got none")
        n = plist[0].n
        if any(p.n != n for p in plist):
            raise InvalidParameterError(
                f"every member of `params` must have the same n, got {sorted({p.n for p in plist})}"
            )
        lam = np.array([p.lam for p in plist], dtype=float)
        arrays = [np.array([getattr(p, f) for p in plist]) for f in _ARRAY_FIELDS]
        return cls._trusted(n, lam, arrays)

    @classmethod
    def from_common(
        cls,
        n: int,
        *,
        lam: npt.ArrayLike,
        mu: npt.ArrayLike,
        alpha0: npt.ArrayLike,
        alpha: npt.ArrayLike,
        speed: npt.ArrayLike = 1.0,
        beacon: npt.ArrayLike = (0.0, 0.0),
    ) -> PursuitParamsBatch:
        """As :meth:`PursuitParams.from_common` (mu_i = mu_i^b = mu, alpha_ib = alpha_0), each
        value common or per member (shapes as in the class)."""
        return cls(
            n=n, lam=lam, mu=mu, mu_b=mu, alpha=alpha, alpha_b=alpha0, speed=speed, beacon=beacon
        )

    @classmethod
    def _trusted(cls, n: int, lam: FloatArray, arrays: Sequence[FloatArray]) -> PursuitParamsBatch:
        out = object.__new__(cls)
        set_ = object.__setattr__
        set_(out, "n", n)
        for name, arr in (("lam", lam), *zip(_ARRAY_FIELDS, arrays, strict=True)):
            arr = np.ascontiguousarray(arr, dtype=float)
            if arr.flags.writeable:
                arr.setflags(write=False)
            set_(out, name, arr)
        return out

    def replace(self, **changes: Any) -> PursuitParamsBatch:
        """A copy with some fields changed, validated again."""
        return dataclasses.replace(self, **changes)

    # -- a sequence of members -----------------------------------------------------------------
    @property
    def size(self) -> int:
        """Number of members B."""
        return int(self.lam.shape[0])

    def __len__(self) -> int:
        return self.size

    def __getitem__(self, index: Any) -> Any:
        if isinstance(index, numbers.Integral) and not isinstance(index, bool):
            B = self.size
            if not -B <= index < B:
                raise IndexError(f"member index {index} out of range for a batch of {B}")
            b = int(index) % B
            return PursuitParams._trusted(
                self.n, float(self.lam[b]), [getattr(self, f)[b] for f in _ARRAY_FIELDS]
            )
        try:
            lam = self.lam[index]
        except (TypeError, ValueError) as err:
            raise IndexError(
                f"members must be chosen by an integer, a slice or an index array: {err}"
            ) from None
        if lam.ndim != 1:
            raise IndexError(f"members must be chosen along one axis, got {show_value(index)}")
        if lam.size == 0:
            raise IndexError("the selection holds no member")
        return PursuitParamsBatch._trusted(
            self.n, lam, [getattr(self, f)[index] for f in _ARRAY_FIELDS]
        )

    def __iter__(self) -> Iterator[PursuitParams]:
        for b in range(self.size):
            yield self[b]

    def __repr__(self) -> str:
        return f"PursuitParamsBatch(size={self.size}, n={self.n})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PursuitParamsBatch):
            return NotImplemented
        return self.n == other.n and all(
            getattr(self, f).shape == getattr(other, f).shape
            and getattr(self, f).tobytes() == getattr(other, f).tobytes()
            for f in ("lam", *_ARRAY_FIELDS)
        )

    __hash__ = None  # type: ignore[assignment]


def _bad_members(n: int, f: dict[str, FloatArray]) -> npt.NDArray[np.bool_]:
    """Which members break a rule of :class:`PursuitParams` (B,), in one pass per field."""
    lam = f["lam"]
    with np.errstate(invalid="ignore"):
        bad = ~((lam >= 0.0) & (lam <= 1.0))  # NaN fails both
        for name in _AGENT_FIELDS:
            a = f[name]
            # NaN and inf fail both tests
            ok = np.abs(a) <= ANGLE_MAX if name in _ANGLE_FIELDS else (a > 0.0) & (a < np.inf)
            bad |= ~ok.all(axis=1)
        bad |= ~np.isfinite(f["beacon"]).all(axis=1)
    return bad
