"""The compiled batch integrators' boundary: ``rk4_batch`` and ``dopri5_batch`` reject bad input
with this package's typed errors (one message naming the argument, the rule and the value),
never a numba typing error, an IndexError or a silent read out of bounds; what they accepted
before (other dtypes, layouts, read-only arrays) they still accept, with the same bits."""

from __future__ import annotations

import numpy as np
import pytest

from beaconpursuit.errors import BeaconPursuitError, InvalidParameterError, ShapeError
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.initial import ring_state
from beaconpursuit.simulation.integrate import SUCCESS_STATUS, dopri5_batch, rk4_batch
from beaconpursuit.simulation.simulate import simulate, simulate_batch
from beaconpursuit.system.dynamics import kernel_coefficients

N, B = 4, 2
BATCH = {"rk4": rk4_batch, "dopri5": dopri5_batch}
EPS = np.finfo(float).eps


def params() -> PursuitParams:
    return PursuitParams.from_common(N, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.5, beacon=(0.3, -0.2))


def inputs():
    p = params()
    y0 = np.stack([ring_state(N, 2.0 + b, beacon=p.beacon) for b in range(B)])
    return y0, np.stack([kernel_coefficients(p)] * B), np.stack([p.beacon] * B)


def call(method, y0, coef, beacon, **kw):
    return BATCH[method](y0, coef, beacon, **{"dt": 0.01, "n_steps": 5, **kw})


def with_value(a, index, value):
    out = np.array(a, dtype=float)
    out[index] = value
    return out


def case(name, change, error, pattern):
    return pytest.param(change, error, pattern, id=name)


SHAPE = r"`states0` must have shape \(B, n, 3\)"
COEF = r"`coef` must have shape \(B, n, 9\) = \(2, 4, 9\)"
BEACON = r"`beacon` must have shape \(B, 2\) = \(2, 2\)"
# inputs (y0, coef, beacon) -> the changed inputs, the error, its message
ARRAYS = [
    case("states (n, 3)", lambda y, c, b: (y[0], c, b), ShapeError, SHAPE),
    case("states (B, n, 2)", lambda y, c, b: (y[..., :2], c, b), ShapeError,
         SHAPE + r".*\(2, 4, 2\)"),
    case("states 4-d", lambda y, c, b: (y[None], c, b), ShapeError, SHAPE),
    case("B = 0", lambda y, c, b: (y[:0], c[:0], b[:0]), ShapeError,
         r"B >= 1 members.*\(0, 4, 3\)"),
    case("n = 1", lambda y, c, b: (y[:, :1], c[:, :1], b), ShapeError, "n >= 2 agents"),
    case("beacon (2,)", lambda y, c, b: (y, c, b[0]), ShapeError, BEACON),
    case("beacon (1, 2)", lambda y, c, b: (y, c, b[:1]), ShapeError, BEACON + r".*\(1, 2\)"),
    case("beacon None", lambda y, c, b: (y, c, None), ShapeError, BEACON),
    case("coef wrong n", lambda y, c, b: (y, c[:, :3], b), ShapeError, COEF + r".*\(2, 3, 9\)"),
    case("coef wrong B", lambda y, c, b: (y, c[:1], b), ShapeError, COEF + r".*\(1, 4, 9\)"),
    case("coef (B, n, 8)", lambda y, c, b: (y, c[..., :8], b), ShapeError, COEF),
    case("coef (n, 9)", lambda y, c, b: (y, c[0], b), ShapeError, COEF),
    case("states NaN", lambda y, c, b: (with_value(y, (1, 2, 0), np.nan), c, b), ShapeError,
         r"`states0` must be finite, got nan at index \(1, 2, 0\)"),
    case("states inf", lambda y, c, b: (with_value(y, (0, 0, 2), np.inf), c, b), ShapeError,
         "`states0` must be finite, got inf"),
    case("states -inf", lambda y, c, b: (with_value(y, (0, 3, 1), -np.inf), c, b), ShapeError,
         "`states0` must be finite, got -inf"),
    case("coef NaN", lambda y, c, b: (y, with_value(c, (1, 2, 2), np.nan), b),
         InvalidParameterError, r"`coef` must be finite, got nan at index \(1, 2, 2\)"),
    case("coef inf", lambda y, c, b: (y, with_value(c, (0, 0, 0), np.inf), b),
         InvalidParameterError, "`coef` must be finite, got inf"),
    case("beacon NaN", lambda y, c, b: (y, c, with_value(b, (1, 0), np.nan)),
         InvalidParameterError, r"`beacon` must be finite, got nan at index \(1, 0\)"),
    case("states text", lambda y, c, b: ("ring", c, b), ShapeError,
         "`states0` must be an array of real numbers, got str"),
    case("coef ragged", lambda y, c, b: (y, [[1.0, 2.0], [3.0]], b), ShapeError,
         "`coef` must be an array of real numbers, got list"),
]  # fmt: skip


@pytest.mark.parametrize("method", BATCH)
@pytest.mark.parametrize(("change", "error", "pattern"), ARRAYS)
def test_bad_arrays_raise_one_typed_error(method, change, error, pattern):  # fmt: skip
    with pytest.raises(error, match=pattern) as info:
        call(method, *change(*inputs()))
    assert type(info.value) is error  # not a numba error, IndexError, KeyError, ...


OPTIONS = [
    ("dt", 0.0, "`dt` must be finite and > 0, got 0.0"),
    ("dt", -0.01, "`dt` must be finite and > 0, got -0.01"),
    ("dt", float("nan"), "`dt` must be finite and > 0, got nan"),
    ("dt", float("inf"), "`dt` must be finite and > 0, got inf"),
    ("dt", "0.01", "`dt` must be a real number, got '0.01'"),
    ("dt", 1e307, r"`n_steps \* dt` \(the end time\) must be finite"),
    ("n_steps", -1, "`n_steps` must be an integer >= 0, got -1"),
    ("n_steps", 2.5, "`n_steps` must be an integer >= 0, got 2.5"),
    ("n_steps", 5.0, "`n_steps` must be an integer >= 0, got 5.0"),
    ("n_steps", "5", "`n_steps` must be an integer >= 0, got '5'"),
    ("n_steps", True, "`n_steps` must be an integer >= 0, got True"),
    ("save_every", 0, "`save_every` must be an integer >= 1, got 0"),
    ("save_every", 1.5, "`save_every` must be an integer >= 1, got 1.5"),
    ("collision_pairs", "some", r"`collision_pairs` must be one of \[.*\], got 'some'"),
    ("collision_pairs", ["all"], r"`collision_pairs` must be one of \['all', 'pursuit'\]"),
    ("collision_pairs", None, r"`collision_pairs` must be one of \[.*\], got None"),
    ("collision_distance", -1e-3, "`collision_distance` must be finite and >= 0, got -0.001"),
    ("collision_distance", float("nan"), "`collision_distance` must be finite and >= 0"),
    ("kernel", "fast", "`kernel` must be one of"),
    ("threads", 0, "`threads` must be an integer >= 1 or None"),
]  # fmt: skip


def ids(cases):
    return [f"{option}={value!r}" for option, value, _ in cases]


@pytest.mark.parametrize("method", BATCH)
@pytest.mark.parametrize(("option", "value", "pattern"), OPTIONS, ids=ids(OPTIONS))
def test_bad_options_name_the_argument_the_rule_and_the_value(method, option, value, pattern):
    with pytest.raises(InvalidParameterError, match=pattern) as info:
        call(method, *inputs(), **{"n_steps": 200, option: value})
    assert type(info.value) is InvalidParameterError


TOLERANCES = [
    ("rtol", 0.0, r"`rtol` must be finite and >= 2.22e-14 \(100 eps\), got 0.0"),
    ("rtol", -1e-6, r"`rtol` must be finite and >= 2.22e-14 \(100 eps\), got -1e-06"),
    ("rtol", 1e-15, r"`rtol` must be finite and >= 2.22e-14 \(100 eps\), got 1e-15"),
    ("rtol", 1e-200, r"`rtol` must be finite and >= 2.22e-14 \(100 eps\), got 1e-200"),
    ("rtol", float("nan"), "`rtol` must be finite"),
    ("rtol", float("inf"), "`rtol` must be finite"),
    ("rtol", None, "`rtol` must be a real number, got None"),
    ("atol", 0.0, "`atol` must be finite and > 0, got 0.0"),
    ("atol", -1e-12, "`atol` must be finite and > 0, got -1e-12"),
    ("atol", float("nan"), "`atol` must be finite and > 0, got nan"),
    ("atol", float("inf"), "`atol` must be finite and > 0, got inf"),
]  # fmt: skip


@pytest.mark.parametrize(("option", "value", "pattern"), TOLERANCES, ids=ids(TOLERANCES))
def test_bad_tolerances_of_dopri5(option, value, pattern):
    with pytest.raises(InvalidParameterError, match=pattern):
        call("dopri5", *inputs(), **{option: value})


@pytest.mark.parametrize(
    ("option", "value", "pattern"),
    TOLERANCES[:4] + TOLERANCES[7:8],
    ids=ids(TOLERANCES[:4] + TOLERANCES[7:8]),
)
def test_simulate_and_simulate_batch_pass_the_tolerance_rules_through(option, value, pattern):
    # simulate's own check (> 0) comes first where it applies; either way the same error
    p = params()
    y0 = inputs()[0]
    with pytest.raises(InvalidParameterError, match=f"`{option}`"):
        simulate(p, y0[0], 0.05, method="dopri5", **{option: value})
    with pytest.raises(InvalidParameterError, match=f"`{option}`"):
        simulate_batch(p, y0, 0.05, method="dopri5", **{option: value})


def test_the_smallest_rtol_is_accepted():
    raw = call("dopri5", *inputs(), rtol=100 * EPS, atol=1e-12, n_steps=2)
    assert raw.steps.tolist() == [0, 1, 2]


def test_errors_are_the_package_errors_and_value_errors():
    y0, coef, beacon = inputs()
    for method in BATCH:
        with pytest.raises(BeaconPursuitError):
            call(method, y0, coef[:1], beacon)
        with pytest.raises(ValueError, match="`dt`"):
            call(method, y0, coef, beacon, dt=0)


@pytest.mark.parametrize("method", BATCH)
def test_other_dtypes_layouts_and_read_only_arrays_are_accepted_with_the_same_bits(method):
    y0, coef, beacon = inputs()
    y0[:, :, :2] = np.round(y0[:, :, :2])  # integral positions: an int array means the same
    y0[:, :, 2] = 0.0
    want = call(method, y0, coef, beacon, n_steps=np.int64(5), save_every=2)
    assert (want.status == SUCCESS_STATUS).all()
    frozen = y0.copy()
    frozen.flags.writeable = False
    for args in (
        (y0.astype(np.int64), coef, beacon),
        (np.asfortranarray(y0), np.asfortranarray(coef), np.asfortranarray(beacon)),
        (frozen, coef, np.broadcast_to(beacon[0], (B, 2))),
        (y0.tolist(), coef.tolist(), beacon.tolist()),
        (y0.astype(np.float32), coef, beacon),
    ):
        got = call(method, *args, n_steps=5, save_every=np.int32(2), dt=np.float64(0.01))
        np.testing.assert_array_equal(got.states, want.states)
        np.testing.assert_array_equal(got.status, want.status)


@pytest.mark.parametrize("method", BATCH)
def test_zero_steps_give_the_initial_frame(method):
    y0, coef, beacon = inputs()
    raw = call(method, y0, coef, beacon, n_steps=0)
    assert raw.steps.tolist() == [0]
    assert (raw.status == SUCCESS_STATUS).all()
    assert (raw.failure == 0).all()
    np.testing.assert_array_equal(raw.states[0], y0)
