"""The compiled RK4 kernels: reference, each other, auto choice, collisions, allocation, import.

Every kernel ("lanes", "member", "blocks") must equal the plain-numpy RK4 of tests/reference.py
to rounding and the others bitwise, whatever the batch size and thread count.
"""

from __future__ import annotations

import ast
import inspect
import json
import math
import subprocess
import sys
import textwrap
from fractions import Fraction
from pathlib import Path

import numba
import numpy as np
import pytest

import reference as ref
from beaconpursuit.errors import InvalidParameterError
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.engine import arith
from beaconpursuit.simulation.engine.lanes import LANES
from beaconpursuit.simulation.engine.member import BLOCK
from beaconpursuit.simulation.initial import random_state, ring_state
from beaconpursuit.simulation.integrate import (
    COLLISION_STATUS,
    FAILED_STATUS,
    KERNELS,
    SUCCESS_STATUS,
    check_kernel,
    choose_kernel,
    rk4_batch,
)
from beaconpursuit.simulation.simulate import simulate, simulate_batch
from beaconpursuit.system import arith as scalar
from beaconpursuit.system import laws
from beaconpursuit.system.dynamics import kernel_coefficients
from sampling import hetero_params

ROOT = Path(__file__).resolve().parents[2]
RK4 = KERNELS["rk4"]


def batch(n: int, size: int, seed: int = 0):
    plist = [hetero_params(n, seed + s) for s in range(size)]
    radius = 2.0 + n / (2 * np.pi)
    y0 = np.stack(
        [ring_state(n, radius, jitter=0.05, seed=s, beacon=(0.3, -0.2)) for s in range(size)]
    )
    coef = np.stack([kernel_coefficients(p) for p in plist])
    beacon = np.stack([p.beacon for p in plist])
    return plist, y0, coef, beacon


def run(kernel, y0, coef, beacon, threads=2, **kw):
    opts = {"dt": 0.01, "n_steps": 40, "save_every": 7, **kw}
    return rk4_batch(y0, coef, beacon, kernel=kernel, threads=threads, **opts)


def same(a, b):
    for name in ("steps", "states", "status", "stop_step", "agents", "distance", "stop_time"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


# A ring that fits one block (ring mode), and one that needs several blocks with halos.
@pytest.mark.parametrize(("n", "size"), [(7, LANES + 3), (2 * BLOCK + 37, 2)])
def test_every_kernel_equals_the_reference_and_the_others_bitwise(n, size):
    plist, y0, coef, beacon = batch(n, size)
    results = {k: run(k, y0, coef, beacon) for k in RK4}
    expected = ref.rk4(y0, plist, 0.01, 40, 7)
    for kernel, raw in results.items():
        assert raw.kernel == kernel
        assert (raw.status == SUCCESS_STATUS).all()
        np.testing.assert_allclose(raw.states, expected, rtol=0, atol=1e-11, err_msg=kernel)
        same(raw, results["lanes"])


def test_the_lifted_rk4_is_classical_rk4_up_to_fourth_order_terms():
    # The engine turns heading vectors within a step instead of taking sines of stage
    # headings; the two RK4s must differ like two fourth-order methods: by O(dt^4) over a
    # fixed time, so halving dt divides the gap by about 16.
    plist, y0, _, _ = batch(6, 3, seed=5)
    gaps = []
    for dt, steps in ((0.04, 25), (0.02, 50), (0.01, 100)):
        lifted = ref.rk4(y0, plist, dt, steps, steps)[-1]
        classic = ref.rk4_classic(y0, plist, dt, steps, steps)[-1]
        gaps.append(np.abs(lifted - classic).max())
    ratios = np.array(gaps[:-1]) / np.array(gaps[1:])
    assert gaps[-1] < 1e-7, gaps
    assert ((ratios > 12.0) & (ratios < 20.0)).all(), (gaps, ratios)


def test_results_do_not_depend_on_batch_size_or_threads():
    _, y0, coef, beacon = batch(5, 11, seed=3)
    whole = run("lanes", y0, coef, beacon)
    assert len(RK4) >= 2  # the loop compares every kernel with "lanes"
    for kernel in RK4:
        for threads in (1, 2):
            part = run(kernel, y0[3:5], coef[3:5], beacon[3:5], threads=threads)
            np.testing.assert_array_equal(part.states, whole.states[:, 3:5])
            np.testing.assert_array_equal(part.agents, whole.agents[3:5])


def test_auto_choice_follows_ensemble_and_ring_size():
    assert choose_kernel("rk4", 10_000, 10, threads=2) == "lanes"
    assert choose_kernel("rk4", 1, 10, threads=2) == "member"
    assert choose_kernel("rk4", 500, 200, threads=2) == "lanes"
    assert choose_kernel("rk4", 4, 200, threads=2) == "member"  # half-empty group
    assert choose_kernel("rk4", 500, 10_000, threads=2) == "member"  # beyond the L2 cache
    assert choose_kernel("rk4", 1, 100_000, threads=2) == "blocks"
    assert choose_kernel("rk4", 1, 100_000, threads=1) == "member"
    assert choose_kernel("dopri5", 10_000, 10, threads=2) == "member"
    _, y0, coef, beacon = batch(4, 3)
    assert run("auto", np.concatenate([y0] * 6), np.concatenate([coef] * 6),
               np.concatenate([beacon] * 6)).kernel == "lanes"  # fmt: skip
    assert run("auto", y0, coef, beacon).kernel == "member"
    assert run("auto", y0[:1], coef[:1], beacon[:1]).kernel == "member"
    same(run("auto", y0, coef, beacon), run("member", y0, coef, beacon))


def test_kernel_option_is_validated_and_recorded():
    p = hetero_params(4, 1)
    y0 = ring_state(4, 2.0, beacon=p.beacon)
    with pytest.raises(InvalidParameterError, match=r"`kernel` must be one of \['auto', 'lanes'"):
        simulate(p, y0, 0.1, kernel="fast")
    with pytest.raises(InvalidParameterError, match=r"\['auto'\] for method 'dop853'"):
        simulate(p, y0, 0.1, method="dop853", kernel="lanes")
    with pytest.raises(InvalidParameterError, match="`kernel`"):
        simulate_batch(p, y0[None], 0.1, method="dopri5", kernel="blocks")
    with pytest.raises(InvalidParameterError, match="`kernel`"):
        rk4_batch(y0[None], kernel_coefficients(p)[None], p.beacon[None], dt=0.1, n_steps=1,
                  kernel=3)  # fmt: skip
    with pytest.raises(InvalidParameterError, match="`threads`"):
        rk4_batch(y0[None], kernel_coefficients(p)[None], p.beacon[None], dt=0.1, n_steps=1,
                  threads=0)  # fmt: skip
    assert check_kernel("rk4", "blocks") == "blocks"
    for kernel in RK4:
        tr = simulate(p, y0, 0.1, kernel=kernel)
        assert tr.settings["kernel"] == kernel
    forced = [simulate(p, y0, 0.5, kernel=k).states for k in RK4]
    for states in forced[1:]:
        np.testing.assert_array_equal(states, forced[0])
    res = simulate_batch(p, np.stack([y0, y0 + 0.1]), 0.1, kernel="member")
    assert res.settings["kernel"] == "member"


def _head_on(gap: float, n: int) -> np.ndarray:
    """Agents 0 and 1 head on; the others far away on a ring about (0, 30)."""
    y0 = np.array([[-gap / 2, 0.0, 0.0], [gap / 2, 0.0, np.pi]])
    return np.concatenate([y0, ring_state(n - 2, 8.0, beacon=(0.0, 30.0))])


@pytest.mark.parametrize("kernel", RK4)
def test_a_colliding_member_stops_and_the_others_carry_on(kernel):
    n = 6
    p = PursuitParams(n=n, lam=0.1, mu=1.0, mu_b=1.0, alpha=0.0, alpha_b=np.pi / 2, beacon=(0, 30))
    y0 = np.stack(
        [ring_state(n, 3.0, beacon=(0, 30)), _head_on(0.205, n), ring_state(n, 4.0, beacon=(0, 30))]
    )
    coef = np.stack([kernel_coefficients(p)] * 3)
    raw = run(kernel, y0, coef, np.stack([p.beacon] * 3), n_steps=50, save_every=4)
    assert raw.status.tolist() == [SUCCESS_STATUS, COLLISION_STATUS, SUCCESS_STATUS]
    assert raw.agents[1].tolist() == [0, 1]
    assert raw.distance[1] < 1e-3
    assert raw.stop_step.tolist() == [50, 10, 50]  # they pass each other in step 11
    assert raw.stop_time[1] == pytest.approx(0.10)
    assert np.isfinite(raw.states).all()
    after = raw.steps >= 10
    np.testing.assert_array_equal(
        raw.states[after, 1], np.broadcast_to(raw.states[after, 1][0], raw.states[after, 1].shape)
    )
    alone = run(
        kernel, y0[[0, 2]], coef[[0, 2]], np.stack([p.beacon] * 2), n_steps=50, save_every=4
    )
    np.testing.assert_array_equal(raw.states[:, [0, 2]], alone.states)


def test_a_lane_freed_by_a_stopped_member_takes_the_next_with_the_numbers_of_a_run_alone():
    """The lanes kernel refills a lane whose member stops: members then start at other steps
    than their neighbours in the vector, and each must still get exactly its own run."""
    n, size = 6, 3 * LANES + 5
    p = PursuitParams(n=n, lam=0.1, mu=1.0, mu_b=1.0, alpha=0.0, alpha_b=np.pi / 2, beacon=(0, 30))
    # head-on pairs from 0.1 to 0.9 apart meet between steps 5 and 45; every third member
    # runs on a ring; member 4's agents coincide at the start (it stops at step 0)
    y0 = np.stack(
        [
            ring_state(n, 3.0 + 0.01 * b, beacon=(0, 30))
            if b % 3 == 2
            else _head_on(0.1 + 0.03 * b, n)
            for b in range(size)
        ]
    )
    y0[4, 3, :2] = y0[4, 2, :2]
    coef = np.stack([kernel_coefficients(p)] * size)
    beacon = np.stack([p.beacon] * size)
    opts = {"n_steps": 60, "save_every": 7, "collision_distance": 0.01}
    whole = run("lanes", y0, coef, beacon, threads=1, **opts)
    stopped = whole.status != SUCCESS_STATUS
    assert whole.status[4] == COLLISION_STATUS and whole.stop_step[4] == 0
    # members stop throughout the run, the first ones early (their lanes take others)
    assert stopped[:LANES].sum() >= 4 and len(set(whole.stop_step[stopped].tolist())) >= 10
    for b in range(size):
        alone = run("lanes", y0[b : b + 1], coef[:1], beacon[:1], threads=1, **opts)
        for name in ("states", "status", "stop_step", "agents", "distance", "stop_time"):
            got, want = getattr(whole, name), getattr(alone, name)
            got = got[:, b : b + 1] if name == "states" else got[b : b + 1]
            np.testing.assert_array_equal(got, want, err_msg=f"member {b}: {name}")
    # and the same bits as the member kernel, for all of them at once
    same(whole, run("member", y0, coef, beacon, **opts))


@pytest.mark.parametrize("kernel", RK4)
def test_non_finite_and_all_pairs_guards(kernel):
    p = hetero_params(5, 2)
    coef = np.stack([kernel_coefficients(p)] * 2)
    y0 = np.stack([random_state(5, seed=s, beacon=p.beacon) for s in range(2)])
    # member 1's agents 2 and 3 coincide and no distance is too small: its field is 0/0
    y0[1, 3, :2] = y0[1, 2, :2]
    raw = run(kernel, y0, coef, np.stack([p.beacon] * 2), n_steps=20, save_every=5,
              collision_distance=0.0)  # fmt: skip
    assert raw.status.tolist() == [SUCCESS_STATUS, FAILED_STATUS]
    assert raw.stop_step[1] == 0
    assert np.isfinite(raw.states).all()
    # agents 0 and 2 (not a pursuit pair when n = 4) meet head on
    q = PursuitParams.from_common(4, lam=0.1, mu=1e-3, alpha0=0.0, alpha=0.0, beacon=(0, 50))
    y = np.array([[-0.1, 0.0, 0.0], [5.0, 5.0, 0.0], [0.1, 0.0, np.pi], [-5.0, 5.0, 0.0]])
    c = kernel_coefficients(q)[None]
    assert run(kernel, y[None], c, q.beacon[None], n_steps=30).status[0] == SUCCESS_STATUS
    hit = run(kernel, y[None], c, q.beacon[None], n_steps=30, collision_pairs="all")
    assert hit.status[0] == COLLISION_STATUS
    assert hit.agents[0].tolist() == [0, 2]


def test_fma_rounds_once():
    """The kernels' fma is a*b + c rounded once, in scalar and in vectorised code."""
    one = numba.njit(lambda a, b, c: scalar.fma(a, b, c))

    @numba.njit
    def many(a, b, c, out):
        for i in range(a.size):
            out[i] = scalar.fma(a[i], b[i], c[i])

    rng = np.random.default_rng(3)
    a, b, c = rng.normal(size=(3, 4096)) * np.array([[1.0], [1.0], [1e-3]])
    out = np.empty(a.size)
    many(a, b, c, out)
    exact = [
        float(Fraction(x) * Fraction(y) + Fraction(z)) for x, y, z in zip(a, b, c, strict=True)
    ]
    assert out.tolist() == exact  # float(Fraction) rounds to nearest
    assert one(a[7], b[7], c[7]) == exact[7]
    # (1 + e)(1 - e) - 1 = -e^2: rounding the product first gives 0
    e = 2.0**-30
    assert one(1.0 + e, 1.0 - e, -1.0) == -(e**2)
    assert (1.0 + e) * (1.0 - e) - 1.0 == 0.0


@numba.njit
def _sincos_many(h, s, c):
    for i in range(h.size):
        s[i], c[i] = scalar.sincos(h[i])


@pytest.mark.parametrize(("limit", "ulps"), [(1.0, 1), (1e3, 1), (1e6, 2)])
def test_sincos_is_within_its_ulps_of_libm(limit, ulps):
    """The kernels' sine and cosine (fused multiply-adds, no libm) against libm's: within 1 ulp
    for |h| < 1e3 and 2 ulp up to 1e6, as its docstring says. Next to a multiple of pi/2 the
    result is about 1e-16 and the reduction's pi/2 (three pieces, 119 bits) leaves an
    absolute error of up to 4e-31 there, 7-10 of those tiny results' ulps."""
    rng = np.random.default_rng(11)
    edges = np.arange(-8, 9) * (np.pi / 4)
    h = np.concatenate([rng.uniform(-limit, limit, 20_000), edges, np.nextafter(edges, 10.0)])
    s, c = np.empty_like(h), np.empty_like(h)
    _sincos_many(h, s, c)
    for got, f in ((s, math.sin), (c, math.cos)):
        want = np.array([f(x) for x in h])
        err = np.abs(got - want)
        tiny = np.abs(want) < 1e-12
        ulp = np.array([math.ulp(x) for x in want])
        assert (err[~tiny] / ulp[~tiny]).max() <= ulps, f.__name__
        assert err[tiny].max(initial=0.0) <= 1e-30, f.__name__
    # exact where libm is exact
    _sincos_many(np.zeros(1), s[:1], c[:1])
    assert (s[0], c[0]) == (0.0, 1.0)


def test_operation_counts_match_the_source():
    def count(fn):
        tree = ast.parse(textwrap.dedent(inspect.getsource(fn.py_func)))
        flops = sqrt = div = 0
        # fma(a, b, c) is two flops in one instruction, and a negated operand of it is free
        # (x86 vfnmadd / vfmsub)
        fmas = [
            n
            for n in ast.walk(tree)
            if isinstance(n, ast.Call) and getattr(n.func, "id", "") == "fma"
        ]
        folded = {id(a) for n in fmas for a in n.args if isinstance(a, ast.UnaryOp)}
        flops += 2 * len(fmas)
        for node in ast.walk(tree):
            if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add | ast.Sub | ast.Mult):
                flops += 1
            elif isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div):
                div += 1
            elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
                flops += id(node) not in folded
            elif isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "sqrt":
                sqrt += 1
        return {"flops": flops, "sqrt": sqrt, "div": div}

    fns = {"agent_rate": laws.paper_field, "sincos": scalar.sincos}
    assert set(arith.FLOPS) == {"sincos", "agent_rate", "sweep_min2", "turn"}
    for name, counts in arith.FLOPS.items():
        assert count(fns.get(name) or getattr(arith, name)) == counts, name


_ALLOCATIONS = textwrap.dedent(
    """
    import json, threading, tracemalloc
    import numpy as np
    from numba.core.registry import CPUDispatcher
    from numba.core.runtime import _nrt_python, rtsys
    from beaconpursuit.params import PursuitParams
    from beaconpursuit.simulation.engine import drivers as _engine
    from beaconpursuit.simulation.initial import ring_state
    from beaconpursuit.simulation.integrate import rk4_batch, dopri5_batch
    from beaconpursuit.system.dynamics import kernel_coefficients
    _nrt_python.memsys_enable_stats()
    # numba unboxes every array argument of a call from Python into a MemInfo of its own,
    # which NRT counts as an allocation (freed when the call returns): count the array
    # arguments of the engine's calls of compiled functions
    unboxed, lock = [0], threading.Lock()
    def arrays(args):
        return sum(arrays(a) if isinstance(a, (tuple, list)) else isinstance(a, np.ndarray)
                   for a in args)
    def counted(fn):
        def call(*args):
            with lock:
                unboxed[0] += arrays(args)
            return fn(*args)
        return call
    for name, obj in list(vars(_engine).items()):
        if isinstance(obj, CPUDispatcher):
            setattr(_engine, name, counted(obj))
    out = {}
    for kernel, n, size in (("lanes", 6, 9), ("member", 6, 2), ("member", 300, 2),
                            ("blocks", 3000, 1), ("dopri5", 6, 2)):
        p = PursuitParams.from_common(n, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.5)
        y0 = np.stack([ring_state(n, n / 6.0 + b) for b in range(size)])
        coef = np.stack([kernel_coefficients(p)] * size)
        # one thread, except for "blocks" (12 blocks, in 2 tiles): members on two threads
        # would overlap their scratch in one run and not in another, and the peak would
        # measure that
        threads = 2 if kernel == "blocks" else 1
        counts = []
        for steps in (5, 5, 100):
            tracemalloc.start()
            before, unboxed[0] = rtsys.get_allocation_stats().alloc, 0
            if kernel == "dopri5":
                raw = dopri5_batch(y0, coef, np.zeros((size, 2)), dt=0.1, n_steps=steps,
                                   save_every=steps, rtol=1e-10, atol=1e-10, threads=threads)
            else:
                raw = rk4_batch(y0, coef, np.zeros((size, 2)), dt=0.01, n_steps=steps,
                                save_every=steps, kernel=kernel, threads=threads)
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            alloc = rtsys.get_allocation_stats().alloc - before
            counts.append({"alloc": alloc, "unboxed": unboxed[0], "peak": peak,
                           "status": raw.status.tolist()})
        out[f"{kernel}-{n}"] = counts[1:]
    print(json.dumps(out))
    """
)


def test_the_state_update_allocates_nothing_per_step():
    """Compiled allocations (numba's NRT counter) and Python's peak do not grow with steps.

    The "blocks" kernel returns to Python once a batch of up to ARC_STEPS steps (100 steps:
    4 batches, 5 steps: 1), and each batch's calls (a tile's ``rk4_arc``, ``guard_steps``)
    unbox their array arguments, each into a MemInfo that NRT counts (freed at once): for it
    the allocations beyond those unboxed arrays are compared; for the others, all of them.
    """
    done = subprocess.run([sys.executable, "-c", _ALLOCATIONS], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-4000:]
    for name, (short, long) in json.loads(done.stdout).items():
        assert short["status"] == long["status"] == [SUCCESS_STATUS] * len(long["status"]), name
        counts = [
            r["alloc"] - (r["unboxed"] if name.startswith("blocks") else 0) for r in (short, long)
        ]
        assert counts[0] == counts[1], (
            f"{name}: {counts[0]} compiled allocations for 5 steps, {counts[1]} for 100"
        )
        assert long["peak"] - short["peak"] < 64 * 1024, (
            f"{name}: Python peak {short['peak']} -> {long['peak']}"
        )


_IMPORT = textwrap.dedent(
    """
    import sys
    import beaconpursuit
    import beaconpursuit.simulation.integrate
    from numba.core.registry import CPUDispatcher
    compiled = [
        f"{module.__name__}.{name}"
        for module in list(sys.modules.values())
        if getattr(module, "__name__", "").startswith("beaconpursuit")
        for name, obj in vars(module).items()
        if isinstance(obj, CPUDispatcher) and obj.signatures
    ]
    print(len(compiled), compiled)
    """
)


def test_importing_compiles_nothing():
    done = subprocess.run(
        [sys.executable, "-c", _IMPORT], capture_output=True, text=True, check=True, cwd=ROOT
    )
    assert done.stdout.startswith("0 "), done.stdout
