"""The generic argument checks of :mod:`beaconpursuit.checks`: each rule at its boundary, and
messages that name the argument, the rule and the value."""

import math
import re

import numpy as np
import pytest

from beaconpursuit import checks
from beaconpursuit.errors import BeaconPursuitError, InvalidParameterError
from beaconpursuit.params import PursuitParams


def refused(message: str):
    """pytest.raises for an InvalidParameterError whose whole message is ``message``."""
    return pytest.raises(InvalidParameterError, match=f"^{re.escape(message)}$")


# -- integer -----------------------------------------------------------------------------------
@pytest.mark.parametrize("value", [2, 7, np.int64(2), np.int8(3), 10**30])
def test_integer_accepts_integral_numbers_from_the_minimum(value):
    out = checks.integer("n", value, 2)
    assert out == int(value)
    assert type(out) is int


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (1, "`n` must be an integer >= 2, got 1"),
        (np.int64(-5), "`n` must be an integer >= 2, got -5"),
        (2.0, "`n` must be an integer >= 2, got 2.0"),
        (2.5, "`n` must be an integer >= 2, got 2.5"),
        (True, "`n` must be an integer >= 2, got True"),
        ("3", "`n` must be an integer >= 2, got '3'"),
        (None, "`n` must be an integer >= 2, got None"),
        (float("nan"), "`n` must be an integer >= 2, got nan"),
    ],
)
def test_integer_refuses_below_the_minimum_and_non_integers(value, message):
    with refused(message):
        checks.integer("n", value, 2)


def test_integer_without_minimum_and_or_none():
    assert checks.integer("m", -3) == -3
    with refused("`m` must be an integer, got 1.5"):
        checks.integer("m", 1.5)
    assert checks.integer("limit", None, 0, or_none=True) is None
    assert checks.integer("limit", 0, 0, or_none=True) == 0
    with refused("`limit` must be an integer >= 0 or None, got -1"):
        checks.integer("limit", -1, 0, or_none=True)
    with refused("`n` must be an integer, got None"):
        checks.integer("n", None)


# -- real and positive -------------------------------------------------------------------------
@pytest.mark.parametrize("value", [0.0, 0, np.float32(0.0), np.int64(3), np.array(2.5), 1e300])
def test_real_accepts_real_numbers_at_the_inclusive_bound(value):
    out = checks.real("tol", value, at_least=0.0)
    assert out == float(value)
    assert type(out) is float


@pytest.mark.parametrize(
    ("kwargs", "value", "message"),
    [
        ({"at_least": 0.0}, -1e-300, "`x` must be finite and >= 0, got -1e-300"),
        ({"above": 0.0}, 0.0, "`x` must be finite and > 0, got 0.0"),
        ({"above": 0.0}, math.inf, "`x` must be finite and > 0, got inf"),
        ({}, math.nan, "`x` must be finite, got nan"),
        ({}, -math.inf, "`x` must be finite, got -inf"),
        ({"below": 1.0}, 1.0, "`x` must be finite and < 1, got 1.0"),
        ({"at_most": 1.0}, 1.5, "`x` must be finite and <= 1, got 1.5"),
        ({"above": 0.0, "below": 1.0}, 1.0, "`x` must lie in the open interval (0, 1), got 1.0"),
        ({"above": 0.0, "below": 1.0}, math.nan,
         "`x` must lie in the open interval (0, 1), got nan"),
        ({"at_least": 0.0, "at_most": 1.0}, -0.5,
         "`x` must lie in the closed interval [0, 1], got -0.5"),
        ({"above": 0.0, "at_most": 1.0}, 0.0, "`x` must lie in the interval (0, 1], got 0.0"),
        ({"at_least": 2.220446049250313e-14, "note": " (100 eps)"}, 1e-15,
         "`x` must be finite and >= 2.22e-14 (100 eps), got 1e-15"),
        ({}, True, "`x` must be a real number, got True"),
        ({}, np.bool_(False), "`x` must be a real number, got np.False_"),
        ({}, "0.5", "`x` must be a real number, got '0.5'"),
        ({}, None, "`x` must be a real number, got None"),
        ({}, [0.5], "`x` must be a real number, got [0.5]"),
        ({}, 1j, "`x` must be a real number, got 1j"),
    ],
)
def test_real_refuses_outside_its_range_and_non_reals(kwargs, value, message):
    with refused(message):
        checks.real("x", value, **kwargs)


def test_real_boundaries_are_strict_or_inclusive_as_asked():
    assert checks.real("x", 1.0, above=0.0, below=1.0 + 1e-15) == 1.0
    assert checks.real("x", 1.0, at_least=0.0, at_most=1.0) == 1.0
    assert checks.real("x", math.nextafter(0.0, 1.0), above=0.0) > 0
    assert checks.real("x", -1e308) == -1e308
    with refused("`x` must be finite and > 0, got 0"):
        checks.real("x", 0, above=0.0)  # a Python number as given
    with refused("`x` must be finite and > 0, got -1.0"):
        checks.real("x", np.float64(-1.0), above=0.0)  # a numpy scalar as a float


def test_real_or_none():
    assert checks.real("trail", None, at_least=0.0, or_none=True) is None
    with refused("`trail` must be a real number or None, got 'x'"):
        checks.real("trail", "x", at_least=0.0, or_none=True)
    with refused("`trail` must be finite and >= 0, got -1.0"):
        checks.real("trail", -1.0, at_least=0.0, or_none=True)


def test_positive_is_real_above_zero():
    assert checks.positive("dt", 1e-300) == 1e-300
    with refused("`dt` must be finite and > 0, got 0.0"):
        checks.positive("dt", 0.0)
    with refused("`dt` must be finite and > 0, got -0.01"):
        checks.positive("dt", -0.01)
    with refused("`dt` must be a real number, got False"):
        checks.positive("dt", False)
    assert checks.positive("max_gain", None, or_none=True) is None
    with refused("`max_gain` must be finite and > 0, got nan"):
        checks.positive("max_gain", math.nan, or_none=True)


# -- arrays ------------------------------------------------------------------------------------
def test_reals_checks_every_element_and_names_the_first_bad_one():
    arr = np.array([[0.5, 0.2], [0.9, 0.1]])
    out = checks.reals("lam", arr, above=0.0, below=1.0)
    assert out is arr  # no copy of a float array
    assert checks.reals("mu", [1, 2]).dtype == float
    assert checks.reals("mu", 3.0, above=0.0).shape == ()
    with refused("`lam` must lie in the open interval (0, 1), got 1.0 at index (1, 0)"):
        checks.reals("lam", [[0.5, 0.2], [1.0, 0.0]], above=0.0, below=1.0)
    with refused("`mu` must be finite and > 0, got 0.0"):
        checks.reals("mu", 0.0, above=0.0)
    with refused("`alpha` must be finite (radians), got nan at index (2,)"):
        checks.reals("alpha", [0.0, 1.0, math.nan], note=" (radians)")
    with refused("`mu` must be finite and > 0, got inf at index (0,)"):
        checks.reals("mu", [math.inf], above=0.0)


@pytest.mark.parametrize("value", ["a", [True, False], None, ["1", "2"], [1j]])
def test_reals_refuses_what_is_not_real_numbers(value):
    with pytest.raises(InvalidParameterError, match=r"^`mu` must be an array of real numbers, got"):
        checks.reals("mu", value)


def test_integers_accepts_whole_numbers_from_the_minimum():
    out = checks.integers("n", [2, 3.0, np.int32(4)], 2)
    assert out.dtype == np.int64
    assert out.tolist() == [2, 3, 4]
    with refused("`n` must be an integer >= 2, got 1"):
        checks.integers("n", [3, 1, 0], 2)
    with refused("`k` must be an integer, got [1.0, 1.5]"):
        checks.integers("k", [1.0, 1.5])
    for bad in (True, [math.inf], [math.nan], "3"):
        with pytest.raises(InvalidParameterError, match=r"^`k` must be an integer, got"):
            checks.integers("k", bad)


def test_point_is_a_finite_read_only_pair():
    out = checks.point("beacon", (1, -2.5))
    assert out.dtype == float
    assert out.tolist() == [1.0, -2.5]
    assert not out.flags.writeable
    for bad, shown in [((1.0, 2.0, 3.0), "(1.0, 2.0, 3.0)"), ((0.0, math.nan), "(0.0, nan)"),
                       ("xy", "'xy'"), (None, "None"), (1.0, "1.0"), ((0.0, "a"), "(0.0, 'a')"),
                       (("1", "2"), "('1', '2')"), ((True, False), "(True, False)"),
                       ([[0.0], [1.0, 2.0]], "[[0.0], [1.0, 2.0]]")]:
        with refused(f"`beacon` must be a finite point (x, y), got {shown}"):
            checks.point("beacon", bad)


def test_readonly_copies_and_freezes():
    src = np.array([1, 2, 3])
    out = checks.readonly(src)
    assert out.dtype == float
    assert not out.flags.writeable
    src[0] = 9
    assert out[0] == 1.0  # a copy
    kept = checks.readonly(np.array([1 + 2j]), None)
    assert kept.dtype == complex
    assert not kept.flags.writeable
    assert checks.readonly([True], np.int8).dtype == np.int8
    with pytest.raises(ValueError, match="read-only"):
        out[0] = 0.0


# -- choice and instance -----------------------------------------------------------------------
def test_choice_accepts_only_a_listed_name():
    assert checks.choice("branch", "all", ("leftmost", "all")) == "all"
    with refused("`branch` must be one of ['leftmost', 'all'], got 'some'"):
        checks.choice("branch", "some", ("leftmost", "all"))
    with refused("`pairs` must be one of ['all', 'pursuit'], got ['all']"):
        checks.choice("pairs", ["all"], ["all", "pursuit"])
    with refused("`kernel` must be one of ['auto'] for method 'rk4', got None"):
        checks.choice("kernel", None, ["auto"], context=" for method 'rk4'")
    with refused("`x` must be one of ['1'], got 1"):
        checks.choice("x", 1, ["1"])


def test_instance_names_the_class_and_the_type_received():
    params = object()
    assert checks.instance("params", params, object) is params
    with refused("`params` must be a PursuitParams, got dict"):
        checks.instance("params", {}, PursuitParams)
    assert checks.instance("limits", None, int, or_none=True) is None
    with refused("`limits` must be an int or None, got str"):
        checks.instance("limits", "x", int, or_none=True)


def test_every_check_raises_the_package_error_that_is_also_a_value_error():
    calls = [
        lambda: checks.integer("a", "x"), lambda: checks.real("a", "x"),
        lambda: checks.positive("a", 0), lambda: checks.reals("a", "x"),
        lambda: checks.integers("a", "x"), lambda: checks.point("a", 1),
        lambda: checks.choice("a", "x", ["y"]), lambda: checks.instance("a", 1, str),
    ]
    for call in calls:
        with pytest.raises(InvalidParameterError) as info:
            call()
        assert isinstance(info.value, BeaconPursuitError)
        assert isinstance(info.value, ValueError)
        assert str(info.value).startswith("`a` must ")
    assert sorted(checks.__all__) == sorted(
        name for name in vars(checks) if not name.startswith("_") and callable(vars(checks)[name])
        and getattr(vars(checks)[name], "__module__", "") == checks.__name__
    )
