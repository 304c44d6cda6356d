r"""An independent plain-numpy implementation of the closed loop, used only to cross-check.

Written from the VECTOR form of the law in the paper, not from the compiled kernel's algebra
nor from ``beaconpursuit.system.control``:

.. math::
    u_{CB}^i = -\mu_i\Big(R(\alpha_i)\mathbf y_i\cdot\hat{\mathbf r}_{i,i+1}\Big)
      - \frac{1}{\nu_i|\mathbf r_{i,i+1}|}\Big(\hat{\mathbf r}_{i,i+1}\cdot
      R(\pi/2)\dot{\mathbf r}_{i,i+1}\Big)                                  \quad (`u_CB_i`)

    u_B^i = -\mu_i^b\Big(R(\alpha_{ib})\mathbf y_i\cdot\hat{\mathbf r}_{i,b}\Big)
                                                                          \quad (`u_Beacon_i`)

    u_i = (1-\lambda)u_{CB}^i + \lambda u_B^i, \qquad
    \dot{\mathbf r}_i = \nu_i\mathbf x_i,\ \dot{\mathbf x}_i = \nu_i u_i\mathbf y_i
                                                    \quad (`u_i_top_level`, `Explicit_MODEL`)

The heading h_i with x_i = (cos h_i, sin h_i) then obeys dh_i/dt = nu_i u_i. Batches are
(B, n, 3) with per-member parameters. Must not import numba or beaconpursuit.simulation.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from beaconpursuit.params import PursuitParams


@dataclass(frozen=True)
class BatchParams:
    """Per-member parameters as (B, n) arrays (lam (B, 1), beacon (B, 1, 2))."""

    lam: np.ndarray
    mu: np.ndarray
    mu_b: np.ndarray
    alpha: np.ndarray
    alpha_b: np.ndarray
    speed: np.ndarray
    beacon: np.ndarray

    @classmethod
    def of(cls, params: PursuitParams | Sequence[PursuitParams], size: int) -> BatchParams:
        plist = [params] * size if isinstance(params, PursuitParams) else list(params)
        assert len(plist) == size

        def stack(name: str) -> np.ndarray:
            return np.stack([np.asarray(getattr(p, name), dtype=float) for p in plist])

        return cls(
            lam=np.array([[p.lam] for p in plist]),
            mu=stack("mu"),
            mu_b=stack("mu_b"),
            alpha=stack("alpha"),
            alpha_b=stack("alpha_b"),
            speed=stack("speed"),
            beacon=stack("beacon")[:, None, :],
        )


def rotate(v: np.ndarray, angle: np.ndarray | float) -> np.ndarray:
    """R(angle) v for vectors v (..., 2), counter-clockwise."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * v[..., 0] - s * v[..., 1], s * v[..., 0] + c * v[..., 1]], axis=-1)


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sum(a * b, axis=-1)


def unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def control(
    states: np.ndarray,
    bp: BatchParams,
    x: np.ndarray | None = None,
    successor: Sequence[int] | None = None,
) -> np.ndarray:
    """u_i of `u_i_top_level` from the vector forms, states (B, n, 3) -> (B, n).

    ``x`` (B, n, 2) gives the heading vectors x_i instead of (cos h_i, sin h_i): the law is
    linear in them, which is how the lifted RK4 of :func:`rk4` evaluates it between steps.
    ``successor`` (n,): agent i pursues ``successor[i]`` instead of i + 1 (every agent has a
    target here).
    """
    r = states[..., :2]
    h = states[..., 2]
    if x is None:
        x = np.stack([np.cos(h), np.sin(h)], axis=-1)
    y = np.stack([-x[..., 1], x[..., 0]], axis=-1)  # y_i: x_i turned counter-clockwise by pi/2
    n = states.shape[-2]
    s = (np.arange(n) + 1) % n if successor is None else np.asarray(successor)
    r_next = r[..., s, :]
    x_next = x[..., s, :]
    nu, nu_next = bp.speed, bp.speed[..., s]

    r_i_next = r - r_next  # r_{i,i+1}
    dist = np.linalg.norm(r_i_next, axis=-1)
    w = unit(r_i_next)
    r_dot = nu[..., None] * x - nu_next[..., None] * x_next  # d/dt r_{i,i+1}
    u_cb = -bp.mu * dot(rotate(y, bp.alpha), w) - dot(w, rotate(r_dot, np.pi / 2)) / (nu * dist)

    w_b = unit(r - bp.beacon)  # r_{i,b} / |r_{i,b}|
    u_b = -bp.mu_b * dot(rotate(y, bp.alpha_b), w_b)
    return (1.0 - bp.lam) * u_cb + bp.lam * u_b


def field(
    states: np.ndarray, bp: BatchParams, successor: Sequence[int] | None = None
) -> np.ndarray:
    """Closed-loop field of `Explicit_MODEL`, states (B, n, 3) -> (B, n, 3)."""
    h = states[..., 2]
    nu = bp.speed
    u = control(states, bp, successor=successor)
    return np.stack([nu * np.cos(h), nu * np.sin(h), nu * u], axis=-1)


def saved_steps(n_steps: int, save_every: int) -> list[int]:
    """Steps kept: every save_every-th, the initial one, and always the last."""
    steps = [k for k in range(n_steps + 1) if k % save_every == 0]
    if steps[-1] != n_steps:
        steps.append(n_steps)
    return steps


def _march(y: np.ndarray, step: Callable[[np.ndarray], np.ndarray], n_steps: int, every: int):
    """Frames (S, ...) of y under ``step`` for n_steps steps, kept as :func:`saved_steps`."""
    keep = set(saved_steps(n_steps, every))
    frames = [y.copy()]
    for k in range(1, n_steps + 1):
        y = step(y)
        if k in keep:
            frames.append(y.copy())
    return np.stack(frames)


def rk4_classic(
    states0: np.ndarray,
    params: PursuitParams | Sequence[PursuitParams],
    dt: float,
    n_steps: int,
    save_every: int = 1,
) -> np.ndarray:
    """Classical RK4 of :func:`field` on (x, y, h) for a batch (B, n, 3); frames (S, B, n, 3)."""
    y = np.array(states0, dtype=float)
    bp = BatchParams.of(params, y.shape[0])

    def step(y):
        k1 = field(y, bp)
        k2 = field(y + 0.5 * dt * k1, bp)
        k3 = field(y + 0.5 * dt * k2, bp)
        k4 = field(y + dt * k3, bp)
        return y + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    return _march(y, step, n_steps, save_every)


def rk4(
    states0: np.ndarray,
    params: PursuitParams | Sequence[PursuitParams],
    dt: float,
    n_steps: int,
    save_every: int = 1,
    successor: Sequence[int] | None = None,
) -> np.ndarray:
    """The engine's RK4: classical RK4 on the lifted state (x, y, h, x_i), projected each step.

    Within a step the heading vector x_i is a state of its own, dx_i/dt = (dh_i/dt) y_i, so a
    stage needs no sine or cosine; the step ends with x_i = (cos h_i, sin h_i) of the new h_i.
    Batches (B, n, 3); frames (S, B, n, 3), time first. ``successor``: as in :func:`control`.
    """
    y = np.array(states0, dtype=float)
    bp = BatchParams.of(params, y.shape[0])
    nu = bp.speed[..., None]

    def rates(state, xv):
        u = control(state, bp, xv, successor)
        return np.concatenate([nu * xv, (bp.speed * u)[..., None]], -1)

    def turn(x0, xv, t):  # x0 + t * (x turned by a right angle), t = (stage step) * dh/dt
        return np.stack([x0[..., 0] - xv[..., 1] * t, x0[..., 1] + xv[..., 0] * t], axis=-1)

    def step(y):
        x1 = np.stack([np.cos(y[..., 2]), np.sin(y[..., 2])], axis=-1)
        k1 = rates(y, x1)
        x2 = turn(x1, x1, 0.5 * dt * k1[..., 2])
        k2 = rates(y + 0.5 * dt * k1, x2)
        x3 = turn(x1, x2, 0.5 * dt * k2[..., 2])
        k3 = rates(y + 0.5 * dt * k2, x3)
        x4 = turn(x1, x3, dt * k3[..., 2])
        k4 = rates(y + dt * k3, x4)
        return y + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    return _march(y, step, n_steps, save_every)


def random_state_quadratic(
    n: int,
    *,
    seed: int | None = None,
    rng: np.random.Generator | None = None,
    radius: float = 5.0,
    beacon: Sequence[float] = (0.0, 0.0),
    min_separation: float = 0.1,
    max_tries: int = 1000,
) -> np.ndarray:
    """The first ``random_state``: one draw at a time, each checked against every agent placed.

    O(n^2); kept as the reference that the grid-based ``random_state`` must match bit for bit
    (same draws, same order, same accepted points, same generator state afterwards).
    """
    gen = rng if rng is not None else np.random.default_rng(seed)
    b = np.asarray(beacon, dtype=float)
    sep = float(min_separation)
    pos = np.empty((n, 2))
    for i in range(n):
        for _ in range(int(max_tries)):
            r = radius * np.sqrt(gen.random())
            phi = 2.0 * np.pi * gen.random()
            p = b + r * np.array([np.cos(phi), np.sin(phi)])
            d_agents = np.hypot(*(pos[:i] - p).T) if i else np.array([np.inf])
            if d_agents.min() >= sep and np.hypot(*(p - b)) >= max(sep, 1e-12):
                pos[i] = p
                break
        else:
            raise ValueError(f"could not place agent {i + 1} of n={n}")
    headings = gen.uniform(-np.pi, np.pi, size=n)
    return np.column_stack([pos, headings])
