"""The "blocks" kernel's arcs: threads that run several steps apart still agree bitwise.

Each thread of "blocks" runs up to ARC_STEPS steps on its arc of the ring (with the successors
it needs recomputed privately) before the threads meet; a batch ends at a saved step, and a
step that stops the run is found after its batch, which then runs again as far as the step
before. These tests put batch ends, thread boundaries and a collision where that matters and
compare with "lanes" (one step at a time, members innermost).
"""

from __future__ import annotations

import numpy as np
import pytest

from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.engine import member as kl
from beaconpursuit.simulation.engine.blocks import ARC_STEPS, TILE_BLOCKS
from beaconpursuit.simulation.engine.member import BLOCK, arrange, layout, uniform
from beaconpursuit.simulation.initial import ring_state
from beaconpursuit.simulation.integrate import COLLISION_STATUS, SUCCESS_STATUS, rk4_batch
from beaconpursuit.system.dynamics import kernel_coefficients
from sampling import hetero_params


def _same(a, b):
    for name in ("steps", "states", "status", "stop_step", "agents", "distance", "stop_time"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


KINDS = ("blocks", "member")


def _run(kernel, y0, coef, beacon, threads, **kw):
    return rk4_batch(y0, coef, beacon, dt=0.01, kernel=kernel, threads=threads, **kw)


@pytest.mark.parametrize(
    ("n", "threads", "steps", "every"),
    [
        (5 * BLOCK + 37, 2, 2 * ARC_STEPS + 13, 40),  # batches 32, 8, 32, 5; a partial block
        (6 * BLOCK, 3, 23, 7),  # batches end at saved steps; three arcs
        (4 * BLOCK + 1, 2, ARC_STEPS + 3, 100),  # the last block has one agent
        (2 * TILE_BLOCKS * BLOCK + 37, 2, ARC_STEPS + 5, 30),  # "member" in tiles too
    ],
)
def test_arcs_equal_one_step_at_a_time_heterogeneous(n, threads, steps, every):
    plist = [hetero_params(n, s) for s in range(2)]
    y0 = np.stack([ring_state(n, 2.0 + n / (2 * np.pi), jitter=0.05, seed=s) for s in range(2)])
    coef = np.stack([kernel_coefficients(p) for p in plist])
    beacon = np.stack([p.beacon for p in plist])
    lanes = _run("lanes", y0, coef, beacon, 1, n_steps=steps, save_every=every)
    assert (lanes.status == SUCCESS_STATUS).all()
    # both kept: a freed result's memory, reused by the next run, would hide unwritten rows
    runs = [_run(k, y0, coef, beacon, threads, n_steps=steps, save_every=every) for k in KINDS]
    for run in runs:
        _same(run, lanes)


def test_the_shared_start_and_saves_equal_the_main_threads(monkeypatch):
    # From _SHARED_COPY agent rows the threads share the state's transposes (the start and the
    # saved frames, tile by tile); below it the main thread copies. Both must give lanes' bits.
    from beaconpursuit.simulation.engine import drivers as _engine

    n, steps, every = 3 * TILE_BLOCKS * BLOCK + 11, ARC_STEPS + 9, 10
    plist = [hetero_params(n, s) for s in range(2)]
    y0 = np.stack([ring_state(n, 2.0 + n / (2 * np.pi), jitter=0.05, seed=s) for s in range(2)])
    coef = np.stack([kernel_coefficients(p) for p in plist])
    beacon = np.stack([p.beacon for p in plist])
    lanes = _run("lanes", y0, coef, beacon, 1, n_steps=steps, save_every=every)
    assert n < _engine._SHARED_COPY
    runs = []  # kept, as above
    for shared in (1, _engine._SHARED_COPY):
        monkeypatch.setattr(_engine, "_SHARED_COPY", shared)
        runs.append(_run("blocks", y0, coef, beacon, 2, n_steps=steps, save_every=every))
        _same(runs[-1], lanes)


def test_arcs_equal_one_step_at_a_time_uniform():
    n = 3 * BLOCK + 5
    p = PursuitParams.from_common(n, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=0.3 * np.pi / n)
    y0 = ring_state(n, n / (2 * np.pi), jitter=0.01, seed=1)[None]
    coef, beacon = kernel_coefficients(p)[None], p.beacon[None]
    lanes = _run("lanes", y0, coef, beacon, 1, n_steps=37, save_every=9)
    runs = [
        _run(kernel, y0, coef, beacon, threads, n_steps=37, save_every=9)
        for kernel, threads in (("blocks", 2), ("blocks", 1), ("member", 2))
    ]
    for run in runs:
        _same(run, lanes)


def test_uniform_coefficients_are_one_block_bit_for_bit():
    coef = np.tile(np.arange(7.0), (2, 300, 1))
    coef[1, 17, 3] *= 1 + 2**-52
    zeros = np.zeros((1, 300, 7))
    zeros[0, 5, 0] = -0.0  # equal as numbers, not as bits
    assert uniform(coef).tolist() == [True, False]
    assert uniform(zeros).tolist() == [False]
    # a ring larger than uniform()'s chunk of rows: a difference in a later chunk counts
    big = np.tile(np.arange(9.0), (3, 9000, 1))
    big[1, 8191, 2] *= 1 + 2**-52
    big[2, 4097, 0] = -0.0
    assert uniform(big).tolist() == [True, False, False]
    # the block rows: entry r of block k is agent (k BLOCK + r) mod n, or the first row alone
    rows = np.arange(2)[:, None] * BLOCK + np.arange(kl._ROW)
    np.testing.assert_array_equal(layout(coef[1], False), coef[1][rows % 300].transpose(0, 2, 1))
    one = layout(coef[0], True)
    assert one.shape == (1, 7, kl._ROW)
    np.testing.assert_array_equal(one, np.broadcast_to(coef[0, 0][None, :, None], one.shape))
    # arrange fills what it is given, and only that
    out = np.full((3, 7, kl._ROW), np.nan)
    arrange(coef[1], 300, out[:2])
    np.testing.assert_array_equal(out[:2], layout(coef[1], False))
    assert np.isnan(out[2]).all()


@pytest.mark.parametrize(
    ("kernel", "threads", "n"),
    [("blocks", 2, 6 * BLOCK), ("blocks", 3, 6 * BLOCK), ("member", 1, 3 * TILE_BLOCKS * BLOCK)],
)
def test_a_collision_inside_a_batch_stops_at_the_step_before(kernel, threads, n):
    # Agents n/2 - 1 and n/2 of a large ring (across a boundary of tiles) head on from
    # 0.74 ARC_STEPS / 32 apart: they meet near step 1.16 ARC_STEPS, within the second batch.
    p = PursuitParams(
        n=n, lam=0.1, mu=1.0, mu_b=1.0, alpha=0.0, alpha_b=np.pi / 2, beacon=(0.0, 30.0)
    )
    y0 = ring_state(n, 200.0, beacon=(0.0, 30.0))
    i = n // 2 - 1
    y0[i] = (-0.37 * ARC_STEPS / 32, 0.0, 0.0)
    y0[i + 1] = (0.37 * ARC_STEPS / 32, 0.0, np.pi)
    coef, beacon = kernel_coefficients(p)[None], p.beacon[None]
    steps, every = 2 * ARC_STEPS + 28, 2 * ARC_STEPS - 14  # the second batch ends at a save
    lanes = _run("lanes", y0[None], coef, beacon, 1, n_steps=steps, save_every=every)
    assert lanes.status[0] == COLLISION_STATUS
    assert lanes.agents[0].tolist() == [i, i + 1]
    assert ARC_STEPS < lanes.stop_step[0] < 2 * ARC_STEPS
    _same(_run(kernel, y0[None], coef, beacon, threads, n_steps=steps, save_every=every), lanes)


def test_the_vectorised_guard_reduction_is_the_scan():
    # _reduce trusts the last winner (a hint) when every other candidate is decisively
    # farther; otherwise it scans. Its result must be the scan's whatever the hint, with
    # exact and near ties, zeros, infinities and NaNs among the candidates.
    rng = np.random.default_rng(7)
    R = kl._ROW
    sc = np.zeros(kl.SCRATCH)
    for trial in range(400):
        cnt = int(rng.integers(1, BLOCK + 1))
        rows = {f: rng.uniform(0.5, 2.0, cnt) for f in (kl._BN, kl._PN)}
        rows |= {f: np.where(rng.random(cnt) < 0.5, 1.0, rng.uniform(0.1, 3.0, cnt))
                 for f in (kl._BD, kl._PD)}  # fmt: skip
        num, den = rows[kl._PN], rows[kl._PD]
        kind = trial % 5
        if kind == 1:  # exact ties with the smallest
            k = int(np.argmin(num / den))
            num[rng.integers(0, cnt, 3)], den[rng.integers(0, cnt, 3)] = num[k], den[k]
        elif kind == 2:  # near ties
            k = int(np.argmin(num / den))
            num[rng.integers(0, cnt, 3)] = num[k] * (1 + 2.0**-50)
        elif kind == 3:  # special values
            num[rng.integers(0, cnt, 2)] = [0.0, np.inf][trial % 2]
            rows[kl._BN][rng.integers(0, cnt)] = np.nan
        elif kind == 4:  # a clear winner
            num[rng.integers(0, cnt)] = 1e-3
        for f, v in rows.items():
            sc[f * R : f * R + cnt] = v
        sc[kl._FL * R : kl._FL * R + cnt] = rng.choice([0.0, 0.0, 0.0, 1.0, 2.0, 3.0], cnt)
        want = np.full(kl._RES, -1.0)
        kl._scan(sc, cnt, 1000, 1000 + cnt, want)
        flags = sc[kl._FL * R : kl._FL * R + cnt]
        for hint in (want[6], -1.0, np.nan, float(rng.integers(0, 2 * cnt)), 2.0 * cnt + 1):
            got = np.full(kl._RES, -1.0)
            got[6] = hint
            kl._reduce(sc, cnt, 1000, 1000 + cnt, got)
            np.testing.assert_array_equal(got[:4], want[:4], err_msg=f"{trial} {hint}")
            assert got[4] == float((flags >= 2).any())
            assert got[5] == float(((flags == 1) | (flags == 3)).any())
