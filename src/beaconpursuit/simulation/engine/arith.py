r"""The arithmetic of the engine's RK4 step beside the law's field (private).

The scalar intrinsics (:func:`~beaconpursuit.system.arith.fma`, ``select``, ``sincos``) live
in ``system.arith``, where the laws may use them; these functions use them the same way:
branch-free straight-line arithmetic that vectorises in the kernels' inner loops, the same
IEEE operations in every kernel.

* :func:`turn` - the heading vector of the next RK4 stage. The engine's RK4 lifts the state
  to (x, y, h, x_i): within a step the heading vector x_i = (cos h, sin h) is a state of its
  own with dx_i/dt = (dh/dt) y_i, so a stage costs 5 flops instead of a sine and a cosine, and
  the step ends by projecting back, x_i = (cos h, sin h) of the new heading (one
  ``sincos`` per agent-step instead of four). The method stays fourth order. The stage
  headings are never formed: the field reads a heading only through its vector.
* :func:`sweep_min2` - the smallest squared distance along the straight segment between two
  relative positions, as a fraction (num, den) so that no division or square root is needed.

Numba's cache does not notice a change here in the kernels that inline these functions (they
live in other files): delete ``simulation/engine/__pycache__`` after editing this module.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..._types import FloatArray
from ...system.arith import fma, select

__all__ = [
    "AGENT_STEP",
    "FLOPS",
    "RK4_STABLE",
    "TURN_MAX",
    "agent_step_counts",
    "heading_gain",
    "sweep_min2",
    "turn",
]

TURN_MAX = math.pi
"""Largest heading change of one agent in one RK4 step before the kernels stop the member with
status "step_too_large". A step that turns an agent by more than half a turn cannot resolve
its motion: the heading vectors at the step's ends alias (turns of h and h - 2 pi end alike),
and the lifted stages' vectors x_0 + h k y grow with the turn, so the positions run away
(their step exceeds the speed times dt from a turn of 2 sqrt(3) on). A stable step turns
less: a heading rate is at most its gain G (:func:`heading_gain`), and RK4 is stable for
G dt <= :data:`RK4_STABLE` = 2.785, so a stable step turns by at most about 2.8. The kernels
take the change from the step's two ends in the pass that tested the new heading for
finiteness (a non-finite heading fails the same test)."""
RK4_STABLE = 2.785
"""RK4's stability interval on the negative real axis, |lambda dt| <= 2.785: the largest stable
step of a heading whose rate has the gain |d(dh/dt)/dh| = lambda is about 2.785 / lambda."""

# Operation counts per call, checked against the source by tests/test_engine_kernels.py and
# used by benchmarks/suite.py: flops are + - * and negations (compares and selects are not
# counted), an fma two (a negated operand of it none: the instruction negates), square roots
# and divisions apart.
FLOPS: dict[str, dict[str, int]] = {
    "sincos": {"flops": 52, "sqrt": 0, "div": 0},
    "agent_rate": {"flops": 44, "sqrt": 2, "div": 1},
    "sweep_min2": {"flops": 19, "sqrt": 0, "div": 0},
    "turn": {"flops": 5, "sqrt": 0, "div": 0},
}

# How one RK4 agent-step of the kernels (the lifted RK4; every kernel does the same arithmetic,
# bit for bit) is made of the helpers above and of the kernels' own arithmetic, as in
# the lanes kernel (checked against its source by tests/test_agent_step_counts.py): calls of
# each helper, and the flops outside them.
AGENT_STEP: dict[str, dict[str, int]] = {
    # 4 field evaluations; stage updates 4 (stage 1: S = y + h k, the position; acc = k is a
    # copy) + 10 + 10 (stages 2, 3: S and acc + 2 k, 3 components) + 9 (y + h/6 (acc + k))
    "law_rk4": {"agent_rate": 4, "own": 33},
    # one sine and cosine of the new heading, three turns of the heading vector
    "trig": {"sincos": 1, "turn": 3},
    # two swept distances (the pursuit pair, the beacon), the 8 subtractions forming their
    # relative positions, two fraction compares (2 multiplications each) and the heading
    # change of the step (one subtraction, see TURN_MAX)
    "guard": {"sweep_min2": 2, "own": 13},
}


def agent_step_counts() -> dict[str, int]:
    """Flops, square roots and divisions of one RK4 agent-step, from :data:`AGENT_STEP` and
    :data:`FLOPS`: ``law_rk4``, ``trig``, ``guard`` and ``flops`` (their sum), ``sqrt``, ``div``."""
    out = {"sqrt": 0, "div": 0}
    for part, calls in AGENT_STEP.items():
        out[part] = calls.get("own", 0)
        for name, k in calls.items():
            if name != "own":
                out[part] += k * FLOPS[name]["flops"]
                out["sqrt"] += k * FLOPS[name]["sqrt"]
                out["div"] += k * FLOPS[name]["div"]
    out["flops"] = sum(out[part] for part in AGENT_STEP)
    return out


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def turn(s0, c0, s, c, h, kh):  # pragma: no cover - compiled
    """(sin, cos) of the next stage: x_0 + h kh y, with x_0 = (c0, s0), y = (-s, c).

    ``(s, c)`` is the heading vector of the stage that gave the heading rate kh, ``h`` the
    stage's step. The stage heading itself, h_0 + h kh, is never formed: the field reads the
    heading only through this vector, and the step's new heading comes from the RK4 sum of
    the rates. 5 flops.
    """
    t = h * kh
    return fma(c, t, s0), fma(-s, t, c0)


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def sweep_min2(ax0, ay0, ax1, ay1):  # pragma: no cover - compiled
    """Smallest |a(s)|^2, a(s) = a0 + s (a1 - a0), s in [0, 1], as (num, den), den > 0.

    Inside the segment the distance to the line is |a0 x a1| / |a1 - a0|, free of the
    cancellation of |a0|^2 - (a0.e)^2/|e|^2. 19 flops.
    """
    ex = ax1 - ax0
    ey = ay1 - ay0
    ee = fma(ex, ex, ey * ey)
    t = -fma(ax0, ex, ay0 * ey)
    n0 = fma(ax0, ax0, ay0 * ay0)
    n1 = fma(ax1, ax1, ay1 * ay1)
    cross = fma(-ay0, ax1, ax0 * ay1)
    inside = (t > 0.0) & (t < ee)
    num = select(inside, cross * cross, select(t <= 0.0, n0, n1))
    den = select(inside, ee, 1.0)
    return num, den


def heading_gain(coef: FloatArray, states: FloatArray, successor=None) -> FloatArray:
    r"""The largest heading gain G of each member: folded coefficients P (..., n, 7) of
    ``system.laws.folded_coefficients``, states (..., n, 3); returns (...).

    .. math::
        G = \max_i\; |P_1 + i P_2| + |P_3 + i P_4| + P_5 (1 + P_6) / \rho_i

    bounds the heading rate of ``system.laws.paper_field``, |dh_i/dt| <= G, and the row sums
    |d(dh_i/dt)/dh_i| + |d(dh_i/dt)/dh_{i+1}| of its Jacobian, at the state's distances rho_i
    to the pursued agents (``successor`` (n,) the pursuit graph, -1 no target: a distance of 1,
    its virtual target's; None: the ring i + 1). RK4 is stable on the headings for about
    G dt <= :data:`RK4_STABLE`.
    """
    P = np.asarray(coef, dtype=np.float64)
    y = np.asarray(states, dtype=np.float64)
    if successor is None:
        d = np.roll(y[..., :2], -1, axis=-2) - y[..., :2]
    else:
        s = np.asarray(successor, dtype=np.int64)
        target = np.where(s >= 0, s, np.arange(s.size))
        d = y[..., target, :2] - y[..., :2]
        d[..., s < 0, 0] = 1.0
        d[..., s < 0, 1] = 0.0
    rho = np.hypot(d[..., 0], d[..., 1])
    with np.errstate(divide="ignore"):
        g = np.hypot(P[..., 1], P[..., 2]) + np.hypot(P[..., 3], P[..., 4])
        g = g + P[..., 5] * (1.0 + P[..., 6]) / rho
    return g.max(axis=-1)
