"""Coefficient tables broadcast over the agents or the members (stride 0, one row): the engine
reads them without building the table, and every kernel gives the bits of the full table."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

from beaconpursuit.errors import InvalidParameterError
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation import integrate
from beaconpursuit.simulation import simulate as simulate_module
from beaconpursuit.simulation.engine import drivers
from beaconpursuit.simulation.engine.member import BLOCK, uniform
from beaconpursuit.simulation.initial import ring_state
from beaconpursuit.simulation.integrate import KERNELS, dopri5_batch, rk4_batch
from beaconpursuit.simulation.simulate import simulate, simulate_batch
from beaconpursuit.system.dynamics import kernel_coefficients
from sampling import hetero_params


def common(n: int) -> PursuitParams:
    return PursuitParams.from_common(n, lam=0.4, mu=1.2, alpha0=np.pi / 4, alpha=0.3 * np.pi / n)


def starts(n: int, size: int) -> np.ndarray:
    return np.stack(
        [ring_state(n, 2.0 + n / (2 * np.pi), jitter=0.05, seed=s) for s in range(size)]
    )


def same(a, b):
    for name in ("steps", "states", "status", "stop_step", "agents", "distance", "stop_time"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


GRID = {"dt": 0.01, "n_steps": 37, "save_every": 9}


# one block (ring mode), blocks, and more rows than uniform()'s chunk
@pytest.mark.parametrize("n", [7, 3 * BLOCK + 5, 5000])
@pytest.mark.parametrize("kernel", KERNELS["rk4"])
def test_every_kernel_gives_the_bits_of_the_full_table(n, kernel):
    p, y0 = common(n), starts(n, 3)
    row = kernel_coefficients(p, broadcast=True)
    full = np.stack([kernel_coefficients(p)] * 3)
    beacon = np.zeros((3, 2))
    for size, table in ((1, row[None]), (3, np.broadcast_to(row, (3, n, 9)))):
        want = rk4_batch(y0[:size], full[:size], beacon[:size], kernel=kernel, threads=2, **GRID)
        got = rk4_batch(y0[:size], table, beacon[:size], kernel=kernel, threads=2, **GRID)
        same(got, want)
    # members that share their rows beside one whose rows differ, in a full table
    mixed = full.copy()
    mixed[1] = kernel_coefficients(hetero_params(n, 1))
    want = rk4_batch(y0, mixed, beacon, kernel="lanes", threads=1, **GRID)
    same(rk4_batch(y0, mixed, beacon, kernel=kernel, threads=2, **GRID), want)


def test_dopri5_gives_the_bits_of_the_full_table():
    n = 3 * BLOCK + 5
    p, y0 = common(n), starts(n, 2)
    row = kernel_coefficients(p, broadcast=True)
    opts = {**GRID, "rtol": 1e-8, "atol": 1e-10}
    want = dopri5_batch(y0, np.stack([kernel_coefficients(p)] * 2), np.zeros((2, 2)), **opts)
    same(dopri5_batch(y0, np.broadcast_to(row, (2, n, 9)), np.zeros((2, 2)), **opts), want)


def test_a_broadcast_table_is_checked_and_read_without_building_it():
    n = 200_000
    y0 = starts(n, 1)
    row = np.array(kernel_coefficients(common(4))[0])
    table = np.broadcast_to(row, (1, n, 9))
    tracemalloc.start()
    try:
        _, raw, _ = drivers.inputs(y0, table, np.zeros((1, 2)))
        same_rows = uniform(raw)
        folded = drivers._fold(raw[:, :1])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert same_rows.tolist() == [True] and folded.shape == (1, 1, 7)
    # the states' finite check (n x 3 booleans) and little else: a table is 72 bytes an agent
    assert peak < 4 * n
    # a value that is not finite is named at the index of the full table where it first is
    row[4] = np.nan
    with pytest.raises(InvalidParameterError, match=r"got nan at index \(0, 0, 4\)"):
        rk4_batch(y0[:, :9], np.broadcast_to(row, (1, 9, 9)), np.zeros((1, 2)), **GRID)


def test_the_public_calls_pass_one_row_where_every_agent_shares_it(monkeypatch):
    seen = []

    def spy(real):
        def call(states0, coef, beacon, **kw):
            seen.append(np.asarray(coef).strides[1])
            return real(states0, coef, beacon, **kw)

        return call

    monkeypatch.setattr(integrate, "rk4_batch", spy(rk4_batch))
    monkeypatch.setattr(integrate, "dopri5_batch", spy(dopri5_batch))
    monkeypatch.setitem(simulate_module._BATCH_METHODS, "rk4", spy(rk4_batch))
    n = 300
    p, y0 = common(n), starts(n, 2)
    full = np.stack([kernel_coefficients(p)] * 2)
    for method, engine in (("rk4", rk4_batch), ("dopri5", dopri5_batch)):
        want = engine(y0[:1], full[:1], p.beacon[None], **GRID)
        got = simulate(p, y0[0], 0.37, dt=0.01, save_every=9, method=method)
        np.testing.assert_array_equal(got.states, want.states[:, 0])
    got = simulate_batch(p, y0, 0.37, dt=0.01, save_every=9)
    np.testing.assert_array_equal(got.states, rk4_batch(y0, full, np.zeros((2, 2)), **GRID).states)
    assert seen == [0, 0, 0]
    simulate(hetero_params(n, 2), y0[0], 0.37, dt=0.01, save_every=9)
    assert seen[-1] == 72
