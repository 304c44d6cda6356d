"""The built-in law's kernels against reference arrays saved from the kernels before the law
became one definition (``tests/data/law_reference.npz``), bit for bit.

Each case of :data:`CASES` is one call of ``rk4_batch`` or ``dopri5_batch`` (every kernel:
"lanes", "member" on a ring in one block and on a ring of several blocks, "blocks" on a ring
of 12 blocks with uniform and with per-agent coefficients, and Dormand-Prince on small and on
multi-block rings), with collisions, a "step_too_large" stop and two threads. The arrays are
compared with ``np.array_equal`` on their bits: frames, statuses, stop steps and times, the
agents and distance of the closest approach, failure codes, counters and ``stable_dt``.

``python tests/test_law_reference.py`` writes the file again (only after a change that is meant
to change the bits).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.integrate import dopri5_batch, rk4_batch
from beaconpursuit.system.dynamics import kernel_coefficients

DATA = Path(__file__).resolve().parent / "data" / "law_reference.npz"
FIELDS = ("states", "status", "stop_step", "agents", "distance", "stop_time", "failure")


def _params(n: int, seed: int, *, uniform: bool = False) -> PursuitParams:
    rng = np.random.default_rng(seed)
    alpha = 0.5 if uniform else rng.uniform(-1.0, 1.0, n)
    return PursuitParams(
        n=n, lam=0.4, mu=1.0 if uniform else rng.uniform(0.5, 2.0, n), mu_b=1.2,
        alpha=alpha, alpha_b=0.7, speed=1.0 if uniform else rng.uniform(0.8, 1.2, n),
        beacon=(0.3, -0.2),
    )  # fmt: skip


def _ensemble(B: int, n: int, seed: int, spread: float):
    """B members of n agents: random starts in a box of side ``spread`` and per-member
    parameters, so that some members collide."""
    rng = np.random.default_rng(seed)
    y0 = np.empty((B, n, 3))
    y0[..., :2] = rng.uniform(-spread, spread, (B, n, 2))
    y0[..., 2] = rng.uniform(-math.pi, math.pi, (B, n))
    ps = [_params(n, seed + b) for b in range(B)]
    coef = np.stack([kernel_coefficients(p) for p in ps])
    beacon = np.stack([p.beacon for p in ps])
    return y0, coef, beacon


def _ring(n: int, *, uniform: bool, close: bool):
    """One ring of n agents about the origin, slightly perturbed; ``close``: agent 1 starts
    half a unit ahead of agent 0, heading back at it, so that the pair collides after a few
    steps."""
    rng = np.random.default_rng(n)
    phi = 2.0 * math.pi * np.arange(n) / n
    r = n / (2.0 * math.pi)
    y0 = np.stack([r * np.cos(phi), r * np.sin(phi), phi + 0.5 * math.pi], axis=-1)
    y0 += rng.normal(scale=0.05, size=y0.shape)
    if close:
        h = y0[0, 2]
        y0[1] = y0[0, 0] + 0.5 * math.cos(h), y0[0, 1] + 0.5 * math.sin(h), h + math.pi
    p = _params(n, 7, uniform=uniform)
    return y0[None], kernel_coefficients(p)[None], np.asarray(p.beacon)[None]


# name: (call, its arrays, its options); each runs on two threads, bitwise reproducible
# (whatever the number of threads); run_case adds ``law=`` where given
CASES = {
    "lanes": (rk4_batch, lambda: _ensemble(21, 6, 1, 3.0), dict(
        dt=0.02, n_steps=150, save_every=30, collision_distance=0.05, kernel="lanes")),
    "lanes_all_pairs": (rk4_batch, lambda: _ensemble(11, 5, 2, 2.0), dict(
        dt=0.02, n_steps=100, save_every=25, collision_distance=0.05, collision_pairs="all",
        kernel="lanes")),
    "lanes_too_large": (rk4_batch, lambda: _ensemble(9, 4, 3, 0.5), dict(
        dt=0.8, n_steps=20, save_every=5, collision_distance=1e-6, kernel="lanes")),
    "member_ring": (rk4_batch, lambda: _ensemble(5, 6, 4, 3.0), dict(
        dt=0.02, n_steps=150, save_every=50, collision_distance=0.05, kernel="member")),
    "member_too_large": (rk4_batch, lambda: _ensemble(3, 4, 3, 0.5), dict(
        dt=0.8, n_steps=20, save_every=5, collision_distance=1e-6, kernel="member")),
    "member_blocks": (rk4_batch, lambda: _ring(600, uniform=False, close=False), dict(
        dt=0.05, n_steps=40, save_every=20, kernel="member")),
    "member_blocks_collide": (rk4_batch, lambda: _ring(600, uniform=True, close=True), dict(
        dt=0.05, n_steps=40, save_every=20, collision_distance=0.05, kernel="member")),
    "blocks": (rk4_batch, lambda: _ring(3000, uniform=False, close=False), dict(
        dt=0.05, n_steps=70, save_every=35, kernel="blocks")),
    "blocks_uniform": (rk4_batch, lambda: _ring(3000, uniform=True, close=False), dict(
        dt=0.05, n_steps=70, save_every=35, kernel="blocks")),
    "blocks_uniform_collide": (rk4_batch, lambda: _ring(3000, uniform=True, close=True), dict(
        dt=0.05, n_steps=70, save_every=35, collision_distance=0.05, kernel="blocks")),
    "dopri5": (dopri5_batch, lambda: _ensemble(7, 6, 5, 3.0), dict(
        dt=0.1, n_steps=30, save_every=10, rtol=1e-6, atol=1e-9, collision_distance=0.05)),
    "dopri5_blocks": (dopri5_batch, lambda: _ring(600, uniform=False, close=True), dict(
        dt=0.1, n_steps=6, save_every=3, rtol=1e-6, atol=1e-9, collision_distance=0.05)),
}  # fmt: skip


def run_case(name: str, **kw):
    """The call of case ``name`` (``kw``: ``law=``)."""
    call, args, options = CASES[name]
    return call(*args(), **options, threads=2, **kw)


def arrays(raw) -> dict[str, np.ndarray]:
    """The arrays of a RawBatch that the reference holds."""
    out = {f: np.asarray(getattr(raw, f)) for f in FIELDS}
    for key, value in raw.stats.items():
        out[f"stats_{key}"] = np.asarray(value)
    if raw.stable_dt is not None:
        out["stable_dt"] = np.asarray(raw.stable_dt)
    return out


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    if a.dtype != b.dtype or a.shape != b.shape:
        return False
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return bool(np.array_equal(a.view(np.uint8), b.view(np.uint8)))


def test_the_reference_covers_what_it_claims():
    ref = np.load(DATA)
    names = {k.split("/")[0] for k in ref.files}
    assert names == set(CASES)
    status = {name: set(ref[f"{name}/status"].tolist()) for name in CASES}
    assert {0, 1} <= status["lanes"] and {0, 1} <= status["dopri5"]
    assert 3 in status["lanes_too_large"] and 3 in status["member_too_large"]
    assert 3 in status["blocks"] and status["blocks_uniform"] == {0}
    assert 1 in status["blocks_uniform_collide"] and 1 in status["member_blocks_collide"]
    assert 1 in status["dopri5_blocks"]
    assert DATA.stat().st_size < 1_000_000


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_kernels_give_the_reference_bits(name):
    ref = np.load(DATA)
    got = arrays(run_case(name))
    want = {k.split("/", 1)[1]: ref[k] for k in ref.files if k.startswith(f"{name}/")}
    assert set(got) == set(want)
    for key in want:
        assert same_bits(got[key], want[key]), f"{name}: {key} differs"


def write() -> None:
    """Run every case and save the arrays (compressed) to :data:`DATA`."""
    out = {}
    for name in CASES:
        for key, value in arrays(run_case(name)).items():
            out[f"{name}/{key}"] = value
    np.savez_compressed(DATA, **out)
    print(f"{DATA}: {DATA.stat().st_size} bytes")


if __name__ == "__main__":
    sys.exit(write())
