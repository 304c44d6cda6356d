"""PursuitParams: validation, broadcasting, assumptions A1-A4, value semantics."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from beaconpursuit import InvalidParameterError, PursuitParams


def make(**kw):
    base = dict(n=4, lam=0.5, mu=1.0, mu_b=1.0, alpha=0.3, alpha_b=0.7)
    base.update(kw)
    return PursuitParams(**base)


def test_broadcast_and_read_only():
    p = make(alpha=[0.1, 0.2, 0.3, 0.4])
    for name in ("mu", "mu_b", "alpha", "alpha_b", "speed"):
        arr = getattr(p, name)
        assert arr.shape == (4,)
        assert arr.dtype == np.float64
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 5.0
    assert p.beacon.shape == (2,)
    np.testing.assert_array_equal(p.alpha, [0.1, 0.2, 0.3, 0.4])


def test_frozen():
    p = make()
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.lam = 0.2  # type: ignore[misc]


@pytest.mark.parametrize(
    ("kw", "needle"),
    [
        ({"n": 1}, "`n` must be an integer >= 2, got 1"),
        ({"n": 2.5}, "`n` must be an integer"),
        ({"n": True}, "`n` must be an integer"),
        ({"lam": -0.1}, "`lam` must lie in the closed interval [0, 1], got -0.1"),
        ({"lam": 1.2}, "`lam` must lie in the closed interval [0, 1], got 1.2"),
        ({"lam": 1.0 + 1e-15}, "`lam` must lie in the closed interval [0, 1]"),
        ({"lam": float("nan")}, "`lam` must be finite"),
        ({"lam": "half"}, "`lam` must be a real number"),
        ({"mu": -1.0}, "`mu[0]` must be > 0, got -1.0"),
        ({"mu_b": [1.0, 1.0, 0.0, 1.0]}, "`mu_b[2]` must be > 0, got 0.0"),
        ({"alpha": [0.1, 0.2]}, "`alpha` must be a scalar or have shape (4,)"),
        ({"alpha_b": np.inf}, "`alpha_b[0]` must be finite"),
        # used modulo 2 pi: beyond 1e6 rad an angle names no direction to the model's accuracy
        ({"alpha": 1e308}, "`alpha[0]` must be an angle within +-1e+06 rad"),
        ({"alpha_b": [0.0, 0.0, -1.5e6, 0.0]}, "`alpha_b[2]` must be an angle within"),
        ({"speed": 0.0}, "`speed[0]` must be > 0"),
        ({"beacon": (1.0, 2.0, 3.0)}, "`beacon` must be a finite point"),
        ({"beacon": "here"}, "`beacon` must be a finite point (x, y), got 'here'"),
    ],
)
def test_invalid_parameters_name_argument_rule_value(kw, needle):
    with pytest.raises(InvalidParameterError) as info:
        make(**kw)
    assert needle in str(info.value)
    assert isinstance(info.value, ValueError)


# A string that spells a number is refused, as a scenario file refuses it: one rule for both.
STRINGS = [
    ({"lam": "0.5"}, "`lam` must be a real number, got '0.5'"),
    ({"mu": "1.0"}, "`mu` must be a real number or 4 of them, got '1.0'"),
    ({"alpha": ["0.1", "0.2", "0.3", "0.4"]}, "`alpha` must be a real number or 4 of them"),
    ({"speed": [1.0, 1.0, "1.0", 1.0]}, "`speed` must be a real number or 4 of them"),
    ({"mu_b": [True, True, False, True]}, "`mu_b` must be a real number or 4 of them"),
    ({"beacon": ("1", "2")}, "`beacon` must be a finite point (x, y), got ('1', '2')"),
    ({"beacon": (True, False)}, "`beacon` must be a finite point (x, y), got (True, False)"),
]


@pytest.mark.parametrize(("kw", "needle"), STRINGS)
def test_strings_and_bools_are_not_numbers(kw, needle):
    with pytest.raises(InvalidParameterError) as info:
        make(**kw)
    assert str(info.value) == needle if "got" in needle else needle in str(info.value)


def test_angles_up_to_the_bound_are_kept_as_given():
    p = make(alpha=1e6, alpha_b=-1e6)
    assert p.alpha[0] == 1e6 and p.alpha_b[0] == -1e6


def test_replace_revalidates():
    p = make()
    q = p.replace(lam=0.25)
    assert q.lam == 0.25
    with pytest.raises(InvalidParameterError, match="lam"):
        p.replace(lam=2.0)
    with pytest.raises(InvalidParameterError, match="mu"):
        dataclasses.replace(p, mu=-3.0)


def test_assumptions():
    p = PursuitParams.from_common(5, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    assert p.satisfies_a1() and p.satisfies_a2() and p.satisfies_a3() and p.satisfies_a4()
    assert p.is_homogeneous()
    assert p.alpha0 == pytest.approx(np.pi / 4)
    assert p.mu_common == 1.0
    het = p.replace(alpha=[0.1, 0.2, 0.3, 0.4, 0.5])
    assert het.satisfies_a1_a3() and not het.satisfies_a4() and not het.is_homogeneous()
    assert not p.replace(speed=[1, 1, 1, 1, 2]).satisfies_a1()
    assert not p.replace(mu_b=2.0).satisfies_a2()
    bad_a3 = p.replace(alpha_b=[0, 0, 0, 0, 0.1])
    assert not bad_a3.satisfies_a3()
    with pytest.raises(InvalidParameterError, match="A3 fails"):
        _ = bad_a3.alpha0
    with pytest.raises(InvalidParameterError, match="A2 fails"):
        _ = p.replace(mu_b=2.0).mu_common


def test_value_semantics_and_dict():
    a, b = make(), make()
    assert a == b and hash(a) == hash(b)
    assert a != make(lam=0.4)
    d = a.to_dict()
    assert d["n"] == 4 and d["alpha"] == [0.3] * 4 and d["beacon"] == [0.0, 0.0]
    assert PursuitParams(**d) == a


@pytest.mark.parametrize("lam", [0.0, 1.0, 0, 1, np.float64(1.0)])
def test_lambda_endpoints_are_accepted(lam):
    """The law is defined on [0, 1]: 0 is pure CB pursuit, 1 beacon tracking alone."""
    p = make(lam=lam)
    assert p.lam == float(lam) and isinstance(p.lam, float)
    assert p.replace(lam=0.5).replace(lam=lam) == p
