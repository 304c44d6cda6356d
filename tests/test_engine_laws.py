"""Laws as one definition (``system.laws``): every kernel generated from a law's field.

Three facts. A law written through the definition with the paper's arithmetic, but as a field
of its own (another numba function, another fold), gives the reference bits of
``tests/test_law_reference.py`` in every kernel, so the paper's law takes no route of its own.
A field that differs from the paper's in one operation gives other bits, so that comparison can
fail. A genuinely different law (the paper's with a saturated turn rate) follows an
independent integration of its field (plain numpy, ``tests/reference.py``, with scipy's DOP853)
in Dormand-Prince and, to fourth order, in RK4.
"""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap

import numba as nb
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import reference as ref
from beaconpursuit.errors import InvalidParameterError
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.engine import drivers
from beaconpursuit.simulation.engine.generate import kernels
from beaconpursuit.simulation.integrate import dopri5_batch, rk4_batch
from beaconpursuit.system.arith import fma
from beaconpursuit.system.dynamics import kernel_coefficients
from beaconpursuit.system.laws import PAPER_LAW, Law, folded_coefficients, paper_field
from test_law_reference import CASES, DATA, arrays, run_case, same_bits


@nb.njit(nogil=True, error_model="numpy", inline="always")
def copied_field(xi, yi, si, ci, xj, yj, sj, cj, bx, by, p0, p1, p2, p3, p4, p5, p6):
    """The paper's field, written again (the arithmetic of ``system.laws.paper_field``)."""
    dx = xj - xi
    dy = yj - yi
    ex = bx - xi
    ey = by - yi
    rho = math.sqrt(fma(dx, dx, dy * dy))
    rho_b = math.sqrt(fma(ex, ex, ey * ey))
    both = 1.0 / (rho * rho_b)
    inv = both * rho_b
    invb = both * rho
    a = fma(-si, dx, ci * dy)
    bk = fma(ci, dx, si * dy)
    cth = fma(-cj, dy, sj * dx)
    ab = fma(-si, ex, ci * ey)
    bb = fma(ci, ex, si * ey)
    pursuit = inv * fma(p5 * inv, fma(p6, cth, a), fma(-p4, bk, p3 * a))
    return p0 * ci, p0 * si, fma(invb, fma(-p2, bb, p1 * ab), pursuit)


@nb.njit(nogil=True, error_model="numpy", inline="always")
def nudged_field(xi, yi, si, ci, xj, yj, sj, cj, bx, by, p0, p1, p2, p3, p4, p5, p6):
    """The paper's field with its beacon term rounded apart (a * b + c, not fma(a, b, c))."""
    dx = xj - xi
    dy = yj - yi
    ex = bx - xi
    ey = by - yi
    rho = math.sqrt(fma(dx, dx, dy * dy))
    rho_b = math.sqrt(fma(ex, ex, ey * ey))
    both = 1.0 / (rho * rho_b)
    inv = both * rho_b
    invb = both * rho
    a = fma(-si, dx, ci * dy)
    bk = fma(ci, dx, si * dy)
    cth = fma(-cj, dy, sj * dx)
    ab = fma(-si, ex, ci * ey)
    bb = fma(ci, ex, si * ey)
    pursuit = inv * fma(p5 * inv, fma(p6, cth, a), fma(-p4, bk, p3 * a))
    return p0 * ci, p0 * si, invb * fma(-p2, bb, p1 * ab) + pursuit


W_MAX = 0.6  # the saturated law's largest turn rate, rad per time unit


@nb.njit(nogil=True, error_model="numpy", inline="always")
def saturated_field(xi, yi, si, ci, xj, yj, sj, cj, bx, by, p0, p1, p2, p3, p4, p5, p6):
    """The paper's field with the turn rate saturated: W tanh((dh/dt) / W)."""
    vx, vy, w = paper_field(xi, yi, si, ci, xj, yj, sj, cj, bx, by, p0, p1, p2, p3, p4, p5, p6)
    return vx, vy, W_MAX * math.tanh(w / W_MAX)


COPY = Law(name="copy", field=copied_field, n_coef=7, fold=lambda c: folded_coefficients(c))
SATURATED = Law(name="saturated", field=saturated_field, n_coef=7, fold=folded_coefficients)


def test_a_law_is_checked_when_it_is_made():
    with pytest.raises(InvalidParameterError, match="`field` must be a numba-compiled"):
        Law(name="x", field=lambda *a: a, n_coef=7, fold=folded_coefficients)
    with pytest.raises(InvalidParameterError, match=r"`n_coef` must lie in 1 \.\. 7, got 8"):
        Law(name="x", field=paper_field, n_coef=8, fold=folded_coefficients)
    with pytest.raises(InvalidParameterError, match="`fold` must be callable"):
        Law(name="x", field=paper_field, n_coef=7, fold=None)


def test_the_paper_law_binds_the_module_kernels_and_another_law_new_ones():
    paper = kernels(PAPER_LAW)
    assert (paper.run_rk4, paper.run_dopri5) == (drivers.run_rk4, drivers.run_dopri5)
    copy = kernels(COPY)
    assert copy.run_rk4 is not drivers.run_rk4 and kernels(COPY) is copy
    assert copy.run_rk4.__globals__["rk4_groups"] is not drivers.rk4_groups
    # the guard does not reach the field: it stays the cached original
    assert copy.run_rk4.__globals__["guard_step"] is drivers.guard_step
    p = PursuitParams.from_common(5, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.5)
    assert same_bits(COPY.table(p), folded_coefficients(kernel_coefficients(p)))


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CASES))
def test_a_copy_of_the_paper_law_gives_the_reference_bits(name):
    ref_ = np.load(DATA)
    got = arrays(run_case(name, law=COPY))
    want = {k.split("/", 1)[1]: ref_[k] for k in ref_.files if k.startswith(f"{name}/")}
    assert set(got) == set(want)
    for key in want:
        assert same_bits(got[key], want[key]), f"{name}: {key} differs"


@pytest.mark.slow
@pytest.mark.parametrize("kernel", ["lanes", "member", "blocks"])
def test_a_field_that_rounds_once_more_gives_other_bits(kernel):
    nudged = Law(name="nudged", field=nudged_field, n_coef=7, fold=folded_coefficients)
    name = {"lanes": "lanes", "member": "member_ring", "blocks": "blocks_uniform"}[kernel]
    a, b = run_case(name), run_case(name, law=nudged)
    assert not same_bits(a.states, b.states)
    assert np.abs(a.states[1] - b.states[1]).max() < 1e-9  # the same law, to rounding


def _start(n: int, B: int) -> tuple[np.ndarray, list[PursuitParams]]:
    rng = np.random.default_rng(3)
    ps = [
        PursuitParams(n=n, lam=0.4, mu=rng.uniform(0.8, 1.6, n), mu_b=1.1,
                      alpha=rng.uniform(-0.6, 0.6, n), alpha_b=0.7, speed=rng.uniform(0.9, 1.1, n),
                      beacon=(0.2, -0.1))
        for _ in range(B)
    ]  # fmt: skip
    y0 = np.empty((B, n, 3))
    phi = 2.0 * math.pi * np.arange(n) / n
    for b in range(B):
        y0[b, :, 0] = 2.0 * np.cos(phi) + rng.normal(scale=0.3, size=n)
        y0[b, :, 1] = 2.0 * np.sin(phi) + rng.normal(scale=0.3, size=n)
        y0[b, :, 2] = rng.uniform(-math.pi, math.pi, n)
    return y0, ps


def _saturated_numpy(y: np.ndarray, bp: ref.BatchParams) -> np.ndarray:
    f = ref.field(y, bp)
    f[..., 2] = W_MAX * np.tanh(f[..., 2] / W_MAX)
    return f


@pytest.mark.slow
def test_a_saturated_law_follows_an_independent_integration():
    n, B, T = 5, 3, 2.0
    y0, ps = _start(n, B)
    bp = ref.BatchParams.of(ps, B)
    coef = np.stack([kernel_coefficients(p) for p in ps])
    beacon = np.stack([p.beacon for p in ps])
    # the saturation is active: the paper's turn rates at the start exceed W_MAX
    assert np.abs(ref.field(y0, bp)[..., 2]).max() > 2.0 * W_MAX

    def rhs(t, flat):
        return _saturated_numpy(flat.reshape(B, n, 3), bp).ravel()

    sol = solve_ivp(rhs, (0.0, T), y0.ravel(), method="DOP853", rtol=1e-12, atol=1e-12)
    want = sol.y[:, -1].reshape(B, n, 3)
    paper = dopri5_batch(y0, coef, beacon, dt=T, n_steps=1, rtol=1e-11, atol=1e-13,
                         collision_distance=0.0, threads=2)  # fmt: skip
    assert np.abs(paper.states[-1] - want).max() > 1e-2  # the laws differ
    dp = dopri5_batch(y0, coef, beacon, dt=T, n_steps=1, rtol=1e-11, atol=1e-13,
                      collision_distance=0.0, threads=2, law=SATURATED)  # fmt: skip
    assert (dp.status == 0).all()
    assert np.abs(dp.states[-1] - want).max() < 1e-8
    errors = []
    for kernel in ("lanes", "member"):
        for steps in (100, 200, 400):
            rk = rk4_batch(y0, coef, beacon, dt=T / steps, n_steps=steps, save_every=steps,
                           collision_distance=0.0, kernel=kernel, law=SATURATED)  # fmt: skip
            assert (rk.status == 0).all()
            errors.append(np.abs(rk.states[-1] - want).max())
    lanes, member = errors[:3], errors[3:]
    assert lanes == member  # the kernels agree bitwise for this law too
    orders = np.log2(np.array(lanes[:-1]) / np.array(lanes[1:]))
    assert ((orders > 3.6) & (orders < 4.4)).all(), orders


_COLD = textwrap.dedent(
    """
    import time
    import numba as nb, numpy as np
    from beaconpursuit.params import PursuitParams
    from beaconpursuit.simulation.integrate import rk4_batch
    from beaconpursuit.system.dynamics import kernel_coefficients
    from beaconpursuit.system.laws import Law, folded_coefficients, paper_field

    @nb.njit(inline="always")
    def field(xi, yi, si, ci, xj, yj, sj, cj, bx, by, p0, p1, p2, p3, p4, p5, p6):
        vx, vy, w = paper_field(xi, yi, si, ci, xj, yj, sj, cj, bx, by, p0, p1, p2, p3, p4,
                                p5, p6)
        return vx, vy, 0.5 * w

    law = Law(name="half", field=field, n_coef=7, fold=folded_coefficients)
    p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.5)
    y0 = np.random.default_rng(0).normal(size=(16, 4, 3)) * 3
    coef, beacon = np.stack([kernel_coefficients(p)] * 16), np.zeros((16, 2))
    rk4_batch(y0, coef, beacon, dt=0.01, n_steps=2, kernel="lanes", threads=1)  # warm
    start = time.perf_counter()
    rk4_batch(y0, coef, beacon, dt=0.01, n_steps=2, kernel="lanes", threads=1, law=law)
    print(time.perf_counter() - start)
    """
)


@pytest.mark.slow
def test_a_new_law_compiles_its_ensemble_kernel_in_at_most_15_s():
    done = subprocess.run([sys.executable, "-c", _COLD], capture_output=True, text=True,
                          check=True, timeout=600)  # fmt: skip
    seconds = float(done.stdout.split()[-1])
    print(f"cold compile of a new law's lanes kernel: {seconds:.1f} s")
    assert seconds <= 15.0
