"""The orbits the tests refine, found the way a user finds them: from seeded random starts.

Figure 2's parameters (examples/circling.toml): the first of the seeds 0, 1, 2, ... whose
random start (the scenario's recipe: a disc of radius 3, separation 0.1) the classifier calls
``periodic`` after the scenario's span (t = 150, RK4 at dt = 0.01) seeds the orbit. Seed 26
is the first (about one start in eight is periodic there). A homogeneous ring of six agents
(A1-A4, alpha = pi/7) gives a rotating wave, an orbit with an index shift, the same way.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from beaconpursuit import PursuitParams, load_scenario, random_state, simulate_batch
from beaconpursuit.ensembles.classify import classify_batch
from beaconpursuit.theory.orbits import find_periodic_orbit, orbit_seed

ROOT = Path(__file__).resolve().parents[3]
SEEDS = 32


@dataclasses.dataclass(frozen=True)
class Found:
    params: PursuitParams
    seed: int
    times: np.ndarray
    states: np.ndarray
    period: float  # the classifier's period of rho_ib


def first_periodic(params: PursuitParams, t_end: float) -> Found:
    """The first seed in 0..SEEDS-1 whose random start ends ``periodic``."""
    starts = np.stack([
        random_state(params.n, seed=s, radius=3.0, min_separation=0.1) for s in range(SEEDS)
    ])  # fmt: skip
    batch = simulate_batch(params, starts, t_end, dt=0.01, save_every=10)
    outcome = classify_batch(batch)
    hits = np.flatnonzero(outcome.labels == "periodic")
    assert hits.size, "no periodic start among the seeds searched"
    b = int(hits[0])
    return Found(
        params, b, np.asarray(batch.times), np.asarray(batch.states[:, b]),
        float(outcome.period[b]),
    )  # fmt: skip


@pytest.fixture(scope="session")
def fig2_params() -> PursuitParams:
    return load_scenario(ROOT / "examples" / "circling.toml").params


@pytest.fixture(scope="session")
def fig2_run(fig2_params):
    return first_periodic(fig2_params, 150.0)


@pytest.fixture(scope="session")
def fig2_orbit(fig2_run):
    seed = orbit_seed(fig2_run.params, fig2_run.states, fig2_run.times)
    orbit = find_periodic_orbit(fig2_run.params, seed.state, seed.period)
    assert orbit.converged, orbit.message
    return orbit


@pytest.fixture(scope="session")
def wave_params() -> PursuitParams:
    return PursuitParams.from_common(6, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 7)


@pytest.fixture(scope="session")
def wave_run(wave_params):
    return first_periodic(wave_params, 300.0)


@pytest.fixture(scope="session")
def wave_orbit(wave_run):
    seed = orbit_seed(wave_run.params, wave_run.states, wave_run.times)
    orbit = find_periodic_orbit(
        wave_run.params, seed.state, seed.period, index_shift=seed.index_shift
    )
    assert orbit.converged, orbit.message
    return orbit
