r"""Branch-free scalar arithmetic of the compiled laws and kernels.

Each function here is straight-line arithmetic, so that a loop that calls it vectorises:
LLVM if-converts the selects and turns the loop into SIMD code. Nothing here calls libm, and
no fast-math flag is set, so a kernel evaluates the same IEEE operations in the same order
whatever its vector width or layout. Products that feed a sum are explicit :func:`fma` calls
for the same reason. A law's field (``system.laws``) is written with these; the engine
(``simulation.engine``) inlines both.

* :func:`select` - ``a if cond else b`` as one LLVM select.
* :func:`fma` - ``a * b + c`` rounded once.
* :func:`sincos` - sine and cosine of a heading, fdlibm-style (Cody-Waite reduction by pi/2
  in three parts, minimax polynomials on [-pi/4, pi/4], fused multiply-adds); within 1 ulp of
  glibc for |h| < 1e3 rad and 2 ulp up to 1e6 rad, except next to a multiple of pi/2, where
  the result is about 1e-16 and the absolute error up to 4e-31 (7-10 of its ulps: the three
  pieces of pi/2 hold 119 bits); beyond 2^20 pi/2 (1.6e6 rad) the reduction loses bits
  (1e-8 absolute at 1e8 rad).

Numba's cache does not notice a change here in the functions that inline these (they live in
other files): delete the ``__pycache__`` folders of ``system`` and ``simulation/engine``
after editing this module.
"""

from __future__ import annotations

import numba as nb
from numba.core import types
from numba.extending import intrinsic

__all__ = ["fma", "select", "sincos"]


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
