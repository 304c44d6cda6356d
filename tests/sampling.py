"""Seeded random parameters and states shared by the tests of the system wing."""

from __future__ import annotations

import numpy as np

from beaconpursuit import PursuitParams

#: Angle columns of a shape array (kappa, theta, kappa_b): compare them modulo 2 pi.
ANGLES = [1, 2, 4]


def random_params(rng: np.random.Generator, n: int, *, homogeneous: bool = False):
    """Random valid parameters; ``homogeneous`` gives A1-A3 with nu = 1 (alpha_i still vary)."""
    if homogeneous:
        return PursuitParams.from_common(
            n,
            lam=rng.uniform(0.05, 0.95),
            mu=rng.uniform(0.2, 3),
            alpha0=rng.uniform(-np.pi, np.pi),
            alpha=rng.uniform(-np.pi, np.pi, n),
            speed=1.0,
            beacon=rng.normal(size=2),
        )
    return PursuitParams(
        n=n,
        lam=rng.uniform(0.05, 0.95),
        mu=rng.uniform(0.2, 3, n),
        mu_b=rng.uniform(0.2, 3, n),
        alpha=rng.uniform(-np.pi, np.pi, n),
        alpha_b=rng.uniform(-np.pi, np.pi, n),
        speed=rng.uniform(0.3, 2.5, n),
        beacon=rng.normal(size=2),
    )


def random_states(rng: np.random.Generator, batch: tuple[int, ...], n: int, scale: float = 4.0):
    """Random states, shape (*batch, n, 3): normal positions, uniform headings."""
    r = rng.normal(size=(*batch, n, 2)) * scale
    h = rng.uniform(-np.pi, np.pi, size=(*batch, n, 1))
    return np.concatenate([r, h], axis=-1)


def hetero_params(n: int, seed: int, beacon=(0.3, -0.2)) -> PursuitParams:
    """Heterogeneous parameters (every per-agent quantity differs) from a seed."""
    rng = np.random.default_rng(seed)
    return PursuitParams(
        n=n,
        lam=float(rng.uniform(0.2, 0.8)),
        mu=rng.uniform(0.5, 2.0, n),
        mu_b=rng.uniform(0.5, 2.0, n),
        alpha=rng.uniform(-1.0, 1.0, n),
        alpha_b=rng.uniform(-1.0, 1.0, n),
        speed=rng.uniform(0.6, 1.5, n),
        beacon=beacon,
    )
