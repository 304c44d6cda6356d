"""The compiled kernels that the wheel carries (numba's cache, ``cli/_precompile.py``).

``hatch_build.py`` compiles the kernels on a copy of the package when the wheel is built, and
the wheel carries numba's cache files: after ``pip install`` a kernel's first use loads it.
These tests check that those files cover the public API's first uses (their argument types
are the public API's), that a copy installed elsewhere (other paths, other modification
times) loads them all without compiling one, and, where the package was installed from its
wheel (as in CI), that the wheel carried them.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

import beaconpursuit
from accounts import check_interpreter, non_writer, read_only, writable_again
from beaconpursuit.cli._precompile import compiled_twice
from beaconpursuit.params import PursuitParams
from beaconpursuit.simulation.engine import drivers as _engine
from beaconpursuit.simulation.engine import member as kl
from beaconpursuit.simulation.initial import ring_state
from beaconpursuit.simulation.integrate import rk4_batch
from beaconpursuit.system.dynamics import kernel_coefficients

SOURCE = Path(__file__).resolve().parents[2] / "src" / "beaconpursuit"
# the kernels that Python calls (the rest is linked into them)
ENTRIES = (
    "simulation.engine.lanes.rk4_groups",
    "simulation.engine.member._run_ring",
    "simulation.engine.member._run_blocks",
    "simulation.engine.member._same_rows",
    "simulation.engine.blocks.rk4_arc",
    "simulation.engine.blocks.guard_steps",
    "simulation.engine.dopri5.dopri5_members",
    "simulation.engine.general.rk4_members",
    "simulation.engine.general.rk4_lanes",
    "simulation.engine.general.dopri5_members",
    "system.dynamics.member_field",
    "system.dynamics.field_batch",
    "theory.stability.kernels.margin_kernel",
    "theory.stability.kernels.margin_serial",
    "theory.stability.kernels.conditions_kernel",
    "theory.stability.kernels.conditions_serial",
    "theory.stability.kernels.margin_scalar",
    "theory.stability.kernels.cubic_roots_batch",
    "theory.pure_shape.flow._reduced_batch_kernel",
    "ensembles.signals._window",
    "ensembles.signals._settle",
    "ensembles.signals._min_pairs",
    "ensembles.signals._periods",
)

# The public API's first uses in a fresh process; then, per compiled function, how many
# signatures were compiled (misses) and loaded from the cache (hits).
_FIRST_USES = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    import beaconpursuit
    from numba.core.registry import CPUDispatcher
    from beaconpursuit import PursuitParams, simulate
    from beaconpursuit.simulation.initial import ring_state
    from beaconpursuit.simulation.integrate import dopri5_batch, rk4_batch
    from beaconpursuit.system.dynamics import full_rhs, kernel_coefficients

    def batch(n, size):
        p = PursuitParams.from_common(n, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.5)
        y0 = np.stack([ring_state(n, n / 6.0 + 1.0 + b) for b in range(size)])
        return p, y0, np.stack([kernel_coefficients(p)] * size), np.zeros((size, 2))

    for kernel, n, size in (("lanes", 4, 3), ("member", 4, 1), ("member", 600, 1),
                            ("blocks", 600, 1), ("blocks", 5000, 1), ("auto", 10, 64)):
        p, y0, coef, beacon = batch(n, size)
        rk4_batch(y0, coef, beacon, dt=0.01, n_steps=2, kernel=kernel, threads=2)
    p, y0, coef, beacon = batch(4, 2)
    dopri5_batch(y0, coef, beacon, dt=0.01, n_steps=2, collision_pairs="all")
    # the general kernels: a chain on a fixed and a moving beacon
    from beaconpursuit import Circle, Fixed, LawSetup, PursuitGraph
    setup = LawSetup(graph=PursuitGraph.chain(4), beacons=(Fixed((0.0, 0.0)), Circle(radius=1.0)),
                     beacon_of=[0, 0, 0, 1])
    r = setup.resolve(p)
    for run, size in ((rk4_batch, 2), (rk4_batch, 16), (dopri5_batch, 2)):
        ys = np.concatenate([y0] * (size // 2))
        run(ys, np.stack([r.coefficients(p)] * size), None, dt=0.01, n_steps=2, resolved=r,
            threads=2)
    for method in ("rk4", "dopri5", "dop853"):
        simulate(p, y0[0], (0.0, 0.05), dt=0.01, method=method)
    full_rhs(0.0, y0, p)
    # the theory and the classifier
    from beaconpursuit.ensembles.classify import classify, classify_batch
    from beaconpursuit.simulation.simulate import simulate_batch
    from beaconpursuit.theory.design import design_orbit
    from beaconpursuit.theory.equilibria import leftmost_equilibria
    from beaconpursuit.theory.pure_shape import figure5_params, reduced_outcomes
    from beaconpursuit.theory.stability import stability_map, stability_report
    for size, margin in ((8, True), (70, True), (8, False), (70, False)):
        axis = np.linspace(-3.0, 3.0, size)
        stability_map(("alpha", axis), ("alpha0", axis), n=4, m=1, lam=0.5, margin=margin)
    stability_report(p, m=1)
    design_orbit(5, 3.0)
    reduced_outcomes([figure5_params()] * 3, 2, (3.0, 0.5), s_final=2.0)
    q = PursuitParams.from_common(3, lam=0.5, mu=1.0, alpha0=np.pi / 4, alpha=np.pi / 6)
    y_eq = leftmost_equilibria(q)[0].place(q.beacon)
    classify(simulate(q, y_eq, 5.0, dt=0.05))
    classify_batch(simulate_batch(q, np.stack([y_eq] * 3), 5.0, dt=0.05))
    from beaconpursuit.simulation.initial import random_state
    moving = np.stack([random_state(3, seed=s, radius=3.0) for s in range(3)])
    classify_batch(simulate_batch(q, moving, 5.0, dt=0.05))  # not settled: their periods
    stats = {}
    for name, module in list(sys.modules.items()):
        if name.startswith("beaconpursuit"):
            for key, obj in vars(module).items():
                if isinstance(obj, CPUDispatcher) and obj.__module__ == name:
                    stats[name[len("beaconpursuit."):] + "." + key] = (
                        sum(obj.stats.cache_misses.values()), sum(obj.stats.cache_hits.values()))
    print(json.dumps({"file": beaconpursuit.__file__, "stats": stats}))
    """
)


def _env(path: Path | None) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "PYTHONPATH")}
    if path is not None:
        env["PYTHONPATH"] = str(path)
    return env


def _first_uses(path: Path | None, prefix: Sequence[str] = (), **extra: str) -> dict:
    done = subprocess.run(
        [*prefix, sys.executable, "-c", _FIRST_USES], env={**_env(path), **extra},
        capture_output=True, text=True, check=True, timeout=600,
    )  # fmt: skip
    return json.loads(done.stdout.splitlines()[-1])


def _copy(src: Path, dst: Path) -> None:
    """The package's sources (and cache files), as an install writes them: new mtimes."""
    ignore = shutil.ignore_patterns("*.pyc")
    shutil.copytree(src, dst, ignore=ignore, copy_function=shutil.copy)


@pytest.mark.slow
def test_a_copy_installed_elsewhere_loads_every_kernel_the_public_api_uses(tmp_path):
    built, installed = tmp_path / "built", tmp_path / "installed"
    shutil.copytree(SOURCE, built / "beaconpursuit", ignore=shutil.ignore_patterns(
        "__pycache__", "*.pyc", "*.nbi", "*.nbc"))  # fmt: skip
    done = subprocess.run(
        [sys.executable, "-m", "beaconpursuit.cli._precompile", "--build"],
        env=_env(built), cwd=built, capture_output=True, text=True, timeout=1200,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "0 compiled again" in done.stdout
    _copy(built / "beaconpursuit", installed / "beaconpursuit")
    out = _first_uses(installed)
    assert Path(out["file"]).is_relative_to(installed)
    stats = out["stats"]
    compiled = {name: miss for name, (miss, _) in stats.items() if miss}
    assert compiled == {}, f"compiled on first use despite the shipped cache: {compiled}"
    for name in ENTRIES:
        assert stats[name][1] >= 1, f"{name} did not load from the cache"
    # installed where this account may not write (a system-wide install, a shared
    # environment): numba caches in the account's own folder, which numba_cache seeds
    shared = Path(tempfile.mkdtemp(prefix="bp-ro-"))
    try:
        shared.chmod(0o755)
        _copy(built / "beaconpursuit", shared / "site" / "beaconpursuit")
        read_only(shared / "site")
        home = shared / "home"
        home.mkdir(mode=0o777)
        home.chmod(0o777)
        env = {"HOME": str(home), "XDG_CACHE_HOME": str(home / ".cache")}
        check_interpreter({**_env(shared / "site"), **env})
        out = _first_uses(shared / "site", non_writer(), **env)
        assert Path(out["file"]).is_relative_to(shared / "site")
        compiled = {name: miss for name, (miss, _) in out["stats"].items() if miss}
        assert compiled == {}, f"compiled on a read-only install: {compiled}"
        assert any((home / ".cache" / "numba").rglob("*.nbi")), "numba's folder was not used"
    finally:
        writable_again(shared)
        shutil.rmtree(shared, ignore_errors=True)


def test_without_the_cache_the_same_first_uses_compile(tmp_path):
    """The check above can fail: a copy without cache files compiles the entry kernels."""
    installed = tmp_path / "installed"
    shutil.copytree(SOURCE, installed / "beaconpursuit", ignore=shutil.ignore_patterns(
        "__pycache__", "*.pyc", "*.nbi", "*.nbc"))  # fmt: skip
    # only the cheapest entries: compile the field alone (a second or so)
    code = textwrap.dedent(
        """
        import numpy as np
        from beaconpursuit import PursuitParams
        from beaconpursuit.system.dynamics import full_rhs, field_batch
        p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.5)
        full_rhs(0.0, np.random.default_rng(1).normal(size=(4, 3)) * 3, p)
        print(sum(field_batch.stats.cache_misses.values()))
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", code], env=_env(installed), capture_output=True, text=True,
        check=True, timeout=600,
    )  # fmt: skip
    assert int(done.stdout.split()[-1]) == 1


def test_build_refuses_parts_that_compile_the_same_function():
    """Two processes writing one function's cache index would lose one's entries: ``--build``
    fails when two of its parts compiled the same function (each part's last line names what
    it compiled)."""
    outs = ["lanes 1.0 s\ncompiled a.f a.g\n", "blocks 2.0 s\ncompiled b.h\n", "compiled a.g b.h\n"]
    assert compiled_twice(outs) == ["a.g", "b.h"]
    assert compiled_twice(outs[:2]) == []
    assert compiled_twice(["compiled\n", "compiled a.f\n", ""]) == []


def _installed_from_wheel() -> metadata.Distribution | None:
    try:
        dist = metadata.distribution("beaconpursuit")
    except metadata.PackageNotFoundError:
        return None
    direct = json.loads(dist.read_text("direct_url.json") or "{}")
    if direct.get("dir_info", {}).get("editable", False):
        return None
    located = Path(str(dist.locate_file("beaconpursuit/__init__.py"))).resolve()
    return dist if located == Path(beaconpursuit.__file__).resolve() else None


@pytest.mark.skipif(
    _installed_from_wheel() is None or bool(os.environ.get("BEACONPURSUIT_NO_PRECOMPILE")),
    reason="the package in use was not installed from its wheel (an editable or source-tree "
    "run compiles on first use); CI installs the wheel and runs this",
)
def test_the_installed_wheel_carried_the_compiled_kernels():
    dist = _installed_from_wheel()
    assert dist is not None
    shipped = {str(f) for f in dist.files or () if str(f).endswith(".nbi")}
    for name in ENTRIES:
        module, func = name.rsplit(".", 1)
        folder = "beaconpursuit/" + module.rsplit(".", 1)[0].replace(".", "/") + "/__pycache__/"
        stem = module.rsplit(".", 1)[1] + "." + func + "-"
        assert any(f.startswith(folder + stem) for f in shipped), f"no cache file for {name}"
    # and the installed package loads them: nothing of the engine compiles on first use
    out = _first_uses(None)
    assert Path(out["file"]).resolve() == Path(beaconpursuit.__file__).resolve()
    compiled = {n: miss for n, (miss, _) in out["stats"].items() if miss and n in ENTRIES}
    assert compiled == {}


def test_read_only_inputs_compile_nothing_new():
    """A read-only array is a numba type of its own: the engine copies it, so a Trajectory's
    frames or a broadcast beacon as input run the kernels (and the cache) compiled already."""
    p = PursuitParams.from_common(4, lam=0.5, mu=1.0, alpha0=0.7, alpha=0.5)
    y0 = ring_state(4, 2.0)[None]
    coef = kernel_coefficients(p)[None]
    rk4_batch(y0, coef, np.zeros((1, 2)), dt=0.01, n_steps=2, kernel="member")
    before = list(kl._run_ring.signatures)
    frozen = y0.copy()
    frozen.flags.writeable = False
    beacon = np.broadcast_to(p.beacon, (1, 2))
    a = rk4_batch(frozen, coef, beacon, dt=0.01, n_steps=2, kernel="member")
    assert kl._run_ring.signatures == before
    b = rk4_batch(y0, coef, np.zeros((1, 2)), dt=0.01, n_steps=2, kernel="member")
    np.testing.assert_array_equal(a.states, b.states)
    y, _, bc = _engine.inputs(frozen, coef, beacon)
    assert y.flags.writeable and y.flags.c_contiguous and bc.flags.writeable
    np.testing.assert_array_equal(y, frozen)
    big = np.broadcast_to(np.arange(9.0), (1, 5000, 9))  # read-only, past _UNIFORM_ROWS
    assert kl.uniform(big).tolist() == [True]
