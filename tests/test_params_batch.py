"""PursuitParamsBatch: shapes, validation once for all members, indexing, the coefficient
tables, and simulate_batch giving the same bits for a batch as for a list of PursuitParams."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from beaconpursuit.errors import InvalidParameterError
from beaconpursuit.params import ANGLE_MAX, PursuitParams, PursuitParamsBatch
from beaconpursuit.simulation.initial import random_state
from beaconpursuit.simulation.simulate import simulate_batch
from beaconpursuit.system.dynamics import kernel_coefficients

N, B = 4, 6
FIELDS = ("mu", "mu_b", "alpha", "alpha_b", "speed")


def make(**kw):
    base = dict(n=N, lam=0.5, mu=1.0, mu_b=1.0, alpha=0.3, alpha_b=0.7)
    base.update(kw)
    return PursuitParamsBatch(**base)


def table_by_formula(p: PursuitParams) -> np.ndarray:
    """The coefficient table of one member, written out column by column (an independent route
    to the bits: the formulas of N_COEF's docstring, on the whole arrays)."""
    lam, nu = p.lam, p.speed
    columns = [
        nu,
        np.roll(nu, -1) / nu,
        lam * p.mu_b,
        np.cos(p.alpha_b),
        np.sin(p.alpha_b),
        (1.0 - lam) * p.mu,
        np.cos(p.alpha),
        np.sin(p.alpha),
        np.full(p.n, 1.0 - lam),
    ]
    return np.ascontiguousarray(np.stack(columns, axis=-1))


def test_fields_broadcast_to_a_member_axis_read_only():
    alpha = np.linspace(0.1, 0.6, B)[:, None]  # one value per member
    speed = np.array([1.0, 1.5, 2.0, 0.5])  # one per agent, shared
    batch = make(alpha=alpha, speed=speed, lam=np.linspace(0.2, 0.7, B), beacon=(1.0, -2.0))
    assert len(batch) == batch.size == B
    assert batch.lam.shape == (B,) and batch.beacon.shape == (B, 2)
    for name in FIELDS:
        arr = getattr(batch, name)
        assert arr.shape == (B, N) and arr.dtype == np.float64
        with pytest.raises(ValueError, match="read-only"):
            arr[0, 0] = 5.0
    np.testing.assert_array_equal(batch.alpha[:, 2], alpha[:, 0])
    np.testing.assert_array_equal(batch.speed[3], speed)
    np.testing.assert_array_equal(batch.beacon[4], (1.0, -2.0))
    with pytest.raises(dataclasses.FrozenInstanceError):
        batch.lam = np.ones(B)  # type: ignore[misc]
    assert make().size == 1  # no member axis anywhere: one member


def test_members_are_the_pursuit_params_of_their_rows():
    rng = np.random.default_rng(3)
    values = {
        "lam": rng.uniform(0.1, 0.9, B),
        "mu": rng.uniform(0.5, 2.0, (B, N)),
        "mu_b": rng.uniform(0.5, 2.0, (B, 1)),
        "alpha": rng.uniform(-3.0, 3.0, (B, N)),
        "alpha_b": rng.uniform(-3.0, 3.0, N),
        "speed": rng.uniform(0.5, 2.0, (B, N)),
        "beacon": rng.uniform(-1.0, 1.0, (B, 2)),
    }
    batch = PursuitParamsBatch(n=N, **values)
    for b in range(B):
        one = PursuitParams(
            n=N,
            lam=values["lam"][b],
            mu=values["mu"][b],
            mu_b=values["mu_b"][b, 0],
            alpha=values["alpha"][b],
            alpha_b=values["alpha_b"],
            speed=values["speed"][b],
            beacon=values["beacon"][b],
        )
        assert batch[b] == one
        assert not batch[b].alpha.flags.writeable
    assert batch[-1] == batch[B - 1]
    with pytest.raises(IndexError, match="out of range"):
        batch[B]
    assert list(batch) == [batch[b] for b in range(B)]
    # a slice, an index array or a mask chooses members as a batch
    assert batch[1:3] == PursuitParamsBatch.from_params([batch[1], batch[2]])
    picked = batch[np.array([4, 0, 4])]
    assert isinstance(picked, PursuitParamsBatch) and [picked[i] for i in range(3)] == [
        batch[4],
        batch[0],
        batch[4],
    ]
    assert batch[batch.lam > 0.5].size == int((values["lam"] > 0.5).sum())
    # the round trip through a list of PursuitParams
    assert PursuitParamsBatch.from_params(list(batch)) == batch
    assert batch.replace(lam=0.25)[2] == batch[2].replace(lam=0.25)


@pytest.mark.parametrize(
    ("kw", "needle"),
    [
        ({"n": 1}, "`n` must be an integer >= 2, got 1"),
        ({"lam": np.r_[0.5, 0.5, 1.5]}, "member 2: `lam` must lie in the closed interval [0, 1]"),
        ({"lam": np.r_[0.5, -0.0 - 1e-300]}, "member 1: `lam` must lie in the closed interval"),
        ({"lam": [0.5, np.nan]}, "member 1: `lam` must be finite"),
        ({"mu": [[1.0] * N, [1.0, -1.0, 1.0, 1.0]]}, "member 1: `mu[1]` must be > 0, got -1.0"),
        ({"mu_b": [[1.0], [1.0], [0.0]]}, "member 2: `mu_b[0]` must be > 0, got 0.0"),
        ({"alpha": [[0.1] * N, [0.1, 0.1, np.inf, 0.1]]}, "member 1: `alpha[2]` must be finite"),
        ({"alpha_b": [[0.1], [2e6]]}, "member 1: `alpha_b[0]` must be an angle within +-1e+06"),
        ({"speed": [[1.0] * N] * 3 + [[1.0, 1.0, 1.0, 0.0]]}, "member 3: `speed[3]` must be > 0"),
        ({"beacon": [[0.0, 0.0], [np.nan, 1.0]]}, "member 1: `beacon` must be a finite point"),
        ({"alpha": [0.1, 0.2]}, "`alpha` must have a scalar, shape (4,) (one per agent), (B, 4)"),
        ({"mu": np.ones((2, 3, 4))}, "`mu` must have a scalar, shape (4,)"),
        ({"lam": [[0.5]]}, "`lam` must have a scalar or shape (B,), got shape (1, 1)"),
        ({"beacon": [[0.0], [1.0]]}, "`beacon` must have shape (2,) or (B, 2), got shape (2, 1)"),
        ({"lam": [0.5, 0.5], "alpha": np.ones((3, 1))}, "one length B, got `lam` B=2, `alpha` B=3"),
        ({"mu": np.ones((0, N))}, "at least one member, got B=0"),
        ({"speed": True}, "`speed` must be real numbers (a scalar, shape (4,) (one per agent), "
                           "(B, 4) or (B, 1) (one per member)), got True"),
        ({"alpha": "wide"}, "`alpha` must be real numbers"),
    ],
)
def test_invalid_values_name_the_member_and_the_argument(kw, needle):
    with pytest.raises(InvalidParameterError) as info:
        make(**kw)
    assert needle in str(info.value)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    "kw",
    [{"lam": "0.5"}, {"lam": ["0.5", "0.5"]}, {"mu": "1.0"}, {"alpha": [["0.1"], ["0.2"]]},
     {"speed": [[True], [False]]}, {"beacon": ("1", "2")}, {"beacon": [[0.0, 0.0], ["1", "2"]]}],
)
def test_strings_are_refused_as_pursuit_params_refuses_them(kw):
    """One rule: a value PursuitParams refuses (a string that spells a number, a bool) is
    refused in a batch, shared by the members or one per member."""
    with pytest.raises(InvalidParameterError, match=f"`{next(iter(kw))}` must be real numbers"):
        make(**kw)


def test_the_vectorised_rules_are_those_of_pursuit_params():
    """Random bad values: the batch refuses exactly when a member's PursuitParams does, naming
    the first such member and giving that member's message."""
    rng = np.random.default_rng(11)
    bad = {
        "lam": [0.0, 1.0, -0.5, np.nan, np.inf],
        "mu": [0.0, -1.0, np.nan, -np.inf, np.inf],
        "alpha": [np.nan, np.inf, ANGLE_MAX * 1.0001, -ANGLE_MAX * 2],
        "beacon": [np.nan, np.inf],
    }
    for trial in range(60):
        lam = rng.uniform(0.1, 0.9, B)
        fields = {f: rng.uniform(0.5, 2.0, (B, N)) for f in FIELDS}
        fields["alpha"] = rng.uniform(-ANGLE_MAX, ANGLE_MAX, (B, N))
        beacon = rng.uniform(-1.0, 1.0, (B, 2))
        for _ in range(rng.integers(0, 3)):
            name = rng.choice(list(bad))
            value = rng.choice(bad[name])
            b = rng.integers(B)
            if name == "lam":
                lam[b] = value
            elif name == "beacon":
                beacon[b, rng.integers(2)] = value
            else:
                fields[name][b, rng.integers(N)] = value
        expected = None
        for b in range(B):
            try:
                PursuitParams(
                    n=N, lam=lam[b], beacon=beacon[b], **{f: v[b] for f, v in fields.items()}
                )
            except InvalidParameterError as err:
                expected = f"member {b}: {err}"
                break
        if expected is None:
            PursuitParamsBatch(n=N, lam=lam, beacon=beacon, **fields)
            continue
        with pytest.raises(InvalidParameterError) as info:
            PursuitParamsBatch(n=N, lam=lam, beacon=beacon, **fields)
        assert str(info.value) == expected, trial
    # the bounds themselves are allowed, as by PursuitParams
    make(alpha=[[ANGLE_MAX], [-ANGLE_MAX]])


def test_from_params_checks_the_members():
    p = PursuitParams(n=N, lam=0.5, mu=1.0, mu_b=1.0, alpha=0.3, alpha_b=0.7)
    with pytest.raises(InvalidParameterError, match="at least one PursuitParams"):
        PursuitParamsBatch.from_params([])
    with pytest.raises(InvalidParameterError, match=r"`params\[1\]` must be a PursuitParams"):
        PursuitParamsBatch.from_params([p, "p"])
    with pytest.raises(InvalidParameterError, match=r"the same n, got \[3, 4\]"):
        PursuitParamsBatch.from_params([p, PursuitParams(3, 0.5, 1.0, 1.0, 0.3, 0.7)])
    batch = PursuitParamsBatch.from_params([p, p.replace(lam=0.2)])
    assert batch.size == 2 and batch[1].lam == 0.2 and batch[0] == p


def test_coefficient_tables_have_each_members_bits():
    rng = np.random.default_rng(5)
    batch = PursuitParamsBatch(
        n=7,
        lam=rng.uniform(0.1, 0.9, 40),
        mu=rng.uniform(0.5, 2.0, (40, 1)),
        mu_b=1.5,
        alpha=rng.uniform(-3.0, 3.0, (40, 7)),
        alpha_b=[0.0, -0.0, 0.3, 0.3, 0.3, 0.3, 0.3],  # -0.0: sin keeps the sign bit
        speed=rng.uniform(0.5, 2.0, 7),
    )
    table = kernel_coefficients(batch)
    assert table.shape == (40, 7, 9)
    for b in range(40):
        want = table_by_formula(batch[b])
        assert np.array_equal(table[b].view(np.int64), want.view(np.int64))
        assert np.array_equal(kernel_coefficients(batch[b]).view(np.int64), want.view(np.int64))
    # one member, every field common or not, a ring long enough for several row chunks
    for field in (None, *FIELDS):
        kw = dict(n=9000, lam=0.35, mu=1.3, mu_b=0.7, alpha=0.4, alpha_b=-0.2, speed=1.1)
        if field is not None:
            kw[field] = rng.uniform(0.1, 2.0, 9000)
        p = PursuitParams(**kw)
        got, want = kernel_coefficients(p), table_by_formula(p)
        assert got.flags.c_contiguous and np.array_equal(got.view(np.int64), want.view(np.int64))


def test_simulate_batch_gives_the_same_bits_for_a_batch_and_for_a_list():
    rng = np.random.default_rng(8)
    members = 24  # three groups of eight lanes
    alpha = rng.uniform(0.2, 0.7, (members, 5))
    lam = rng.uniform(0.3, 0.7, members)
    batch = PursuitParamsBatch(n=5, lam=lam, mu=1.0, mu_b=1.0, alpha=alpha, alpha_b=np.pi / 4)
    plist = [
        PursuitParams(n=5, lam=lam[b], mu=1.0, mu_b=1.0, alpha=alpha[b], alpha_b=np.pi / 4)
        for b in range(members)
    ]
    starts = np.stack([random_state(5, seed=s, radius=2.0) for s in range(members)])
    starts[3, 1, :2] = starts[3, 0, :2] + 1e-4  # a member that stops at a collision
    for kernel in ("lanes", "member"):
        one = simulate_batch(batch, starts, 2.0, dt=0.01, save_every=50, kernel=kernel)
        two = simulate_batch(plist, starts, 2.0, dt=0.01, save_every=50, kernel=kernel)
        assert one.params is batch and two.params == tuple(plist)
        assert one.status[3] == "collision"
        for name in ("times", "states", "stop_time", "agents", "distances", "status"):
            assert np.array_equal(getattr(one, name), getattr(two, name)), (kernel, name)
        assert one.reasons == two.reasons
        assert one.member(5).params == plist[5]
    shared = PursuitParams(n=5, lam=0.5, mu=1.0, mu_b=1.0, alpha=0.4, alpha_b=np.pi / 4)
    common = simulate_batch(shared, starts, 1.0, dt=0.01, save_every=100)
    tiled = simulate_batch(PursuitParamsBatch.from_params([shared] * members), starts, 1.0,
                           dt=0.01, save_every=100)  # fmt: skip
    assert np.array_equal(common.states, tiled.states)
    with pytest.raises(InvalidParameterError, match="B=24 of them, got 2"):
        simulate_batch(batch[:2], starts, 1.0)
    with pytest.raises(InvalidParameterError, match="must be a PursuitParams, a sequence"):
        simulate_batch(0.5, starts, 1.0)


def test_lambda_endpoints_are_accepted():
    batch = PursuitParamsBatch(n=3, lam=[0.0, 0.5, 1.0], mu=1.0, mu_b=1.0, alpha=0.2, alpha_b=0.3)
    assert batch.lam.tolist() == [0.0, 0.5, 1.0]
    assert [p.lam for p in batch] == [0.0, 0.5, 1.0]
    assert batch[0] == PursuitParams(n=3, lam=0.0, mu=1.0, mu_b=1.0, alpha=0.2, alpha_b=0.3)
