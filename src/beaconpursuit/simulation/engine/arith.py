r"""Scalar building blocks shared by every compiled integrator kernel (private).

Each function here is branch-free straight-line arithmetic, so that the kernels that call it in
their innermost loop (over members in ``_kernels_small``, over agents in ``_kernels_large``)
vectorise: LLVM if-converts the selects and turns the loop into SIMD code. Nothing here calls
libm, and no fast-math flag is set, so every kernel evaluates the same IEEE operations in the
same order: the kernels agree bitwise with each other, whatever the vector width or the layout.
Products that feed a sum (in the field, the turns, the sine and cosine and the swept distances)
are explicit :func:`fma` calls, for the
same reason.

* :func:`sincos` - sine and cosine of a heading, fdlibm-style (Cody-Waite reduction by pi/2
  in three parts, minimax polynomials on [-pi/4, pi/4], fused multiply-adds); within 1 ulp of
  glibc for |h| < 1e3 rad and 2 ulp up to 1e6 rad, except next to a multiple of pi/2, where
  the result is about 1e-16 and the absolute error up to 4e-31 (7-10 of its ulps: the three
  pieces of pi/2 hold 119 bits); beyond 2^20 pi/2 (1.6e6 rad) the reduction loses bits
  (1e-8 absolute at 1e8 rad).
* :func:`agent_rate` - the closed-loop field of one agent, `Explicit_MODEL` with
  `u_i_top_level` written in the form `u_i_shape` with the folded coefficients of
  :func:`folded_coefficients`.
* :func:`turn` - the heading vector of the next RK4 stage. The engine's RK4 lifts the state
  to (x, y, h, x_i): within a step the heading vector x_i = (cos h, sin h) is a state of its
  own with dx_i/dt = (dh/dt) y_i, so a stage costs 5 flops instead of a sine and a cosine, and
  the step ends by projecting back, x_i = (cos h, sin h) of the new heading (one
  :func:`sincos` per agent-step instead of four). The method stays fourth order. The stage
  headings are never formed: the field reads a heading only through its vector.
* :func:`sweep_min2` - the smallest squared distance along the straight segment between two
  relative positions, as a fraction (num, den) so that no division or square root is needed.

Numba's cache does not notice a change here in the kernels that inline these functions (they
live in other files): delete ``simulation/__pycache__`` after editing this module.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numba.core import types
from numba.extending import intrinsic

from .. import _numba_cache
from .._types import FloatArray

__all__ = [
    "AGENT_STEP",
    "FLOPS",
    "N_FOLDED",
    "RK4_STABLE",
    "TURN_MAX",
    "agent_rate",
    "agent_step_counts",
    "fma",
    "folded_coefficients",
    "heading_gain",
    "select",
    "sincos",
    "sweep_min2",
    "turn",
]

N_FOLDED = 7
"""Columns of the folded coefficient table, see :func:`folded_coefficients`."""
_FOLD_ROWS = 4096  # rows that folded_coefficients computes at once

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
# _kernels_small (checked against its source by tests/test_agent_step_counts.py): calls of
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


@intrinsic
def select(typingctx, cond, a, b):
    """``a if cond else b`` as one LLVM select: both operands are evaluated, no branch.

    Numba lowers a conditional expression to branches and basic blocks that LLVM if-converts
    later; every block is copied again at each inlined call site, which made the conditional
    expressions of these straight-line functions seconds of cold compile.
    """
    if not isinstance(cond, types.Boolean):
        return None
    ty = typingctx.unify_pairs(a, b)
    if ty is None or not isinstance(ty, types.Float | types.Integer):
        return None

    def codegen(context, builder, signature, args):
        c, x, y = args
        x = context.cast(builder, x, signature.args[1], ty)
        y = context.cast(builder, y, signature.args[2], ty)
        return builder.select(c, x, y)

    return ty(cond, a, b), codegen


@intrinsic
def fma(typingctx, a, b, c):
    """``a * b + c`` rounded once (LLVM's ``llvm.fma``): one instruction, vectorisable.

    An explicit fused multiply-add gives the same bits in scalar and SIMD code and in every
    kernel, which contraction by a fast-math flag would not (LLVM fuses where its own
    heuristics find a pattern, and those differ between the kernels' loops). A CPU without
    FMA instructions (x86 before 2013) gets libm's ``fma``, also rounded once: the same bits,
    slower.
    """
    if not all(isinstance(t, types.Float | types.Integer) for t in (a, b, c)):
        return None

    def codegen(context, builder, signature, args):
        x, y, z = (
            context.cast(builder, v, t, types.float64)
            for v, t in zip(args, signature.args, strict=True)
        )
        return builder.fma(x, y, z)

    return types.float64(a, b, c), codegen


_TWO_OVER_PI = 0.6366197723675814
_ROUND = 6755399441055744.0  # 1.5 * 2^52: x + _ROUND - _ROUND rounds x to the nearest integer
# pi/2 in three 33-bit pieces (fdlibm's pio2_1, pio2_2, pio2_3): q * piece is exact for |q| < 2^20.
_PIO2_1 = 1.57079632673412561417e00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
# fdlibm k_sin.c / k_cos.c minimax coefficients on [-pi/4, pi/4].
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def sincos(h):  # pragma: no cover - compiled
    """(sin h, cos h) without libm: vectorisable, the same bits in scalar and SIMD code."""
    # Products that feed a sum are fused multiply-adds (:func:`fma`): a third fewer
    # instructions than separate products and sums, each rounded once.
    q = fma(h, _TWO_OVER_PI, _ROUND) - _ROUND
    # q times the first two pieces is exact, so the first two fmas round as the subtractions
    # did; the third keeps q * pio2_3 unrounded
    r = fma(-q, _PIO2_3, fma(-q, _PIO2_2, fma(-q, _PIO2_1, h)))
    # q mod 4, exactly, in {0, 1, 2, 3}: q / 4 - 3/8 is never a tie, so rounding is floor
    quad = fma(-4.0, (fma(q, 0.25, -0.375) + _ROUND) - _ROUND, q)
    z = r * r
    w = z * z
    ps = fma(z * w, fma(z, _S6, _S5), fma(z, fma(z, _S4, _S3), _S2))
    sr = fma(z * r, fma(z, ps, _S1), r)
    pc = fma(w * w, fma(z, fma(z, _C6, _C5), _C4), z * fma(z, fma(z, _C3, _C2), _C1))
    hz = 0.5 * z
    one_hz = 1.0 - hz
    cr = one_hz + fma(z, pc, (1.0 - one_hz) - hz)
    odd = (quad == 1.0) | (quad == 3.0)
    s = select(odd, cr, sr)
    c = select(odd, sr, cr)
    s = select(quad < 2.0, s, -s)
    c = select((quad == 0.0) | (quad == 3.0), c, -c)
    return s, c


@nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def agent_rate(
    xi, yi, si, ci, xj, yj, sj, cj, bx, by, p0, p1, p2, p3, p4, p5, p6
):  # pragma: no cover - compiled
    r"""Rates (dx/dt, dy/dt, dh/dt) of agent i that pursues j = i + 1.

    With d = r_j - r_i, e = r_b - r_i and x_i = (c_i, s_i), y_i = (-s_i, c_i), `u_i_shape`
    reads, for :math:`\rho_i = |d|`,

    .. math::
        \nu_i u_i = \frac{P_3 (y_i\cdot d) - P_4 (x_i\cdot d)}{\rho_i}
          + \frac{P_5}{\rho_i^2}\big(y_i\cdot d + P_6 (d\times x_j)\big)
          + \frac{P_1 (y_i\cdot e) - P_2 (x_i\cdot e)}{|e|}

    (sin kappa_i = y_i.d/rho_i, cos kappa_i = x_i.d/rho_i, sin theta_{i+1} = (d x x_j)/rho_i),
    with P as in :func:`folded_coefficients`. 44 flops (an :func:`fma` is two), 2 square
    roots, 1 division.
    """
    dx = xj - xi
    dy = yj - yi
    ex = bx - xi
    ey = by - yi
    # One division for both reciprocals: a division costs several multiplications.
    rho = math.sqrt(fma(dx, dx, dy * dy))
    rho_b = math.sqrt(fma(ex, ex, ey * ey))
    both = 1.0 / (rho * rho_b)
    inv = both * rho_b
    invb = both * rho
    # a - b c as fma(-b, c, a): the negation folds into the instruction (x86 vfnmadd)
    a = fma(-si, dx, ci * dy)
    bk = fma(ci, dx, si * dy)
    cth = fma(-cj, dy, sj * dx)
    ab = fma(-si, ex, ci * ey)
    bb = fma(ci, ex, si * ey)
    pursuit = inv * fma(p5 * inv, fma(p6, cth, a), fma(-p4, bk, p3 * a))
    return p0 * ci, p0 * si, fma(invb, fma(-p2, bb, p1 * ab), pursuit)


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


def folded_coefficients(coef: FloatArray) -> FloatArray:
    r"""The kernels' table P (..., n, 7) from ``kernel_coefficients`` (..., n, 9).

    P_0 = nu_i, P_1 + i P_2 = nu_i lam mu_ib e^{i alpha_ib}, P_3 + i P_4 = nu_i (1-lam) mu_i
    e^{i alpha_i}, P_5 = nu_i (1 - lam), P_6 = nu_{i+1}/nu_i: the products that the law
    multiplies are formed once, outside the time loop.
    """
    c = np.asarray(coef, dtype=np.float64)
    rows = c.reshape(-1, c.shape[-1])
    out = np.empty((rows.shape[0], N_FOLDED))
    # Rows a chunk at a time, so that the column operations stay in the cache (on the whole
    # table each one would stream it from memory: 2.5x slower at n = 10^6).
    for a in range(0, rows.shape[0], _FOLD_ROWS):
        r, o = rows[a : a + _FOLD_ROWS], out[a : a + _FOLD_ROWS]
        o[:, 0] = r[:, 0]
        for k, (u, v) in enumerate(((2, 3), (2, 4), (5, 6), (5, 7)), start=1):
            np.multiply(r[:, 0], r[:, u], out=o[:, k])
            o[:, k] *= r[:, v]
        np.multiply(r[:, 0], r[:, 8], out=o[:, 5])
        o[:, 6] = r[:, 1]
    return out.reshape((*c.shape[:-1], N_FOLDED))


def heading_gain(coef: FloatArray, states: FloatArray) -> FloatArray:
    r"""The largest heading gain G of each member: folded coefficients P (..., n, 7) of
    :func:`folded_coefficients`, states (..., n, 3); returns (...).

    .. math::
        G = \max_i\; |P_1 + i P_2| + |P_3 + i P_4| + P_5 (1 + P_6) / \rho_i

    bounds the heading rate of :func:`agent_rate`, |dh_i/dt| <= G, and the row sums
    |d(dh_i/dt)/dh_i| + |d(dh_i/dt)/dh_{i+1}| of its Jacobian, at the state's distances rho_i
    to the pursued agents. RK4 is stable on the headings for about G dt <= :data:`RK4_STABLE`.
    """
    P = np.asarray(coef, dtype=np.float64)
    y = np.asarray(states, dtype=np.float64)
    d = np.roll(y[..., :2], -1, axis=-2) - y[..., :2]
    rho = np.hypot(d[..., 0], d[..., 1])
    with np.errstate(divide="ignore"):
        g = np.hypot(P[..., 1], P[..., 2]) + np.hypot(P[..., 3], P[..., 4])
        g = g + P[..., 5] * (1.0 + P[..., 6]) / rho
    return g.max(axis=-1)


# the wheel's compiled files, where numba looks for them when the install is read-only
_numba_cache.seed(globals())
