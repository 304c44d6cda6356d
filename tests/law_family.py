"""What the tests of the law family's files, command line and figures need from the other
wings: markers that skip a test until ``simulate`` takes a setup (``law=``, ``graph=``,
``beacons=``, ``beacon_of=``) and ``PursuitParams`` takes lambda = 0."""

from __future__ import annotations

import inspect

import pytest

from beaconpursuit.errors import InvalidParameterError
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.simulate import simulate


def simulate_takes_a_setup() -> bool:
    """Whether ``simulate`` runs a law family setup."""
    return {"law", "graph", "beacons", "beacon_of"} <= set(inspect.signature(simulate).parameters)


def lambda_zero_accepted() -> bool:
    """Whether PursuitParams takes lambda = 0 (the paper's law is defined on [0, 1])."""
    try:
        PursuitParams.from_common(3, lam=0.0, mu=1.0, alpha0=0.5, alpha=0.5)
    except InvalidParameterError:
        return False
    return True


needs_setup = pytest.mark.skipif(
    not simulate_takes_a_setup(), reason="simulate does not take law=, graph=, beacons= yet"
)
needs_lambda_zero = pytest.mark.skipif(
    not lambda_zero_accepted(), reason="PursuitParams does not take lam = 0 yet"
)
