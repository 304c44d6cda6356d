"""The shipped cache on a read-only install (``beaconpursuit.numba_cache``).

numba uses a package's ``__pycache__`` only where the process may write there; elsewhere it
caches under the user's cache directory and would compile every kernel again. ``seed`` copies
the shipped files there first. These tests compile a one-function module beside its source,
make the tree read-only, and import it as an account that may not write to it (``nobody``
through ``setpriv`` when the tests run as root): it must load, not compile; without the seed
(the negative control) and with a stale index in the user's folder it must behave as stated.
"""

from __future__ import annotations

import json
import os
import pickle
import shutil
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import pytest

import beaconpursuit
from accounts import check_interpreter, non_writer, read_only, writable_again
from beaconpursuit import numba_cache as _numba_cache
from beaconpursuit.simulation.engine import lanes as _kernels_small

MODULE = textwrap.dedent(
    """
    import numba as nb
    from beaconpursuit import numba_cache as _numba_cache

    @nb.njit(cache=True)
    def twice(x):
        return 2.0 * x

    @nb.njit  # no file cache: the seed passes it by
    def thrice(x):
        return 3.0 * x

    COPIED = _numba_cache.seed(globals())
    """
)

# import the module, call it once; print misses, hits, where numba looked, what was copied
RUN = textwrap.dedent(
    """
    import json, sys
    if sys.argv[1] == "no-seed":
        import beaconpursuit.numba_cache as c
        c.seed = lambda namespace: []
    import seeded
    assert seeded.twice(3.0) == 6.0 and seeded.thrice(1.0) == 3.0
    d = seeded.twice
    print(json.dumps([sum(d.stats.cache_misses.values()), sum(d.stats.cache_hits.values()),
                      d._cache.cache_path, seeded.COPIED]))
    """
)


@pytest.fixture
def tree():
    """A folder other accounts may read: the module, an empty home; removed afterwards."""
    root = Path(tempfile.mkdtemp(prefix="bp-ro-"))
    root.chmod(0o755)
    (root / "pkg").mkdir(mode=0o755)
    (root / "pkg" / "seeded.py").write_text(MODULE)
    try:
        yield root
    finally:
        writable_again(root)
        shutil.rmtree(root, ignore_errors=True)


def _run(root: Path, home: Path, *, as_writer: bool, mode: str = "seed", **extra: str) -> list:
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "PYTHONPATH")}
    env.update(extra)
    src = str(Path(beaconpursuit.__file__).parents[1])  # this beaconpursuit, as others see it
    env.update(PYTHONPATH=f"{root / 'pkg'}{os.pathsep}{src}", HOME=str(home),
               XDG_CACHE_HOME=str(home / ".cache"))  # fmt: skip
    if not as_writer:
        check_interpreter(env)
    prefix = [] if as_writer else non_writer()
    done = subprocess.run(
        [*prefix, sys.executable, "-c", RUN, mode], env=env, cwd=root, capture_output=True,
        text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def _home(root: Path, name: str) -> Path:
    home = root / name
    home.mkdir()
    home.chmod(0o777)  # the other account writes its cache here
    return home


@pytest.mark.slow
def test_a_read_only_install_loads_the_shipped_files(tree):
    # the owner compiles beside the source, as the wheel's build does
    miss, hit, folder, copied = _run(tree, _home(tree, "owner"), as_writer=True)
    assert (miss, copied) == (1, [])
    assert Path(folder) == tree / "pkg" / "__pycache__"
    read_only(tree / "pkg")
    home = _home(tree, "user")
    miss, hit, folder, copied = _run(tree, home, as_writer=False)
    assert Path(folder).is_relative_to(home), "numba cached beside the read-only source"
    assert (miss, hit) == (0, 1), "compiled despite the shipped file"
    assert len(copied) == 1 and Path(copied[0]).parent == Path(folder)
    # a second process finds the folder seeded: copies nothing, loads
    again = _run(tree, home, as_writer=False)
    assert (again[0], again[1], again[3]) == (0, 1, [])


@pytest.mark.slow
def test_without_the_seed_a_read_only_install_compiles(tree):
    """The negative control: the check above can fail."""
    _run(tree, _home(tree, "owner"), as_writer=True)
    read_only(tree / "pkg")
    miss, hit, folder, copied = _run(tree, _home(tree, "user"), as_writer=False, mode="no-seed")
    assert (miss, hit, copied) == (1, 0, [])
    # NUMBA_CACHE_DIR set: numba looks there only, and the seed leaves it to the user
    home = _home(tree, "chose")
    chosen = home / "numba-cache"
    miss, hit, folder, copied = _run(tree, home, as_writer=False, NUMBA_CACHE_DIR=str(chosen))
    assert (miss, hit, copied) == (1, 0, [])
    assert Path(folder).is_relative_to(chosen)


def _rewrite_index(index: Path, version=None, stamp=None) -> None:
    """Rewrite a numba index (its layout: the numba version, then (source stamp, entries))."""
    with open(index, "rb") as f:
        old_version = pickle.load(f)
        old_stamp, entries = pickle.loads(f.read())
    index.chmod(0o666)
    with open(index, "wb") as f:
        pickle.dump(old_version if version is None else version, f)
        f.write(pickle.dumps((old_stamp if stamp is None else stamp, entries)))


@pytest.mark.slow
@pytest.mark.parametrize("change", [{"version": "0.0.1"}, {"stamp": b"other sources"}])
def test_a_shipped_index_numba_would_not_use_is_not_copied(tree, change):
    """Built by another numba, or from sources changed since: copying it would make numba
    compile on every import (and, over a folder it had compiled, pair its index with foreign
    data files). Instead numba compiles once into the account's folder, then loads."""
    _run(tree, _home(tree, "owner"), as_writer=True)
    (index,) = (tree / "pkg" / "__pycache__").glob("seeded.twice-*.nbi")
    _rewrite_index(index, **change)
    read_only(tree / "pkg")
    home = _home(tree, "user")
    assert _run(tree, home, as_writer=False)[0::3] == [1, []]  # compiled, nothing copied
    miss, hit, _, copied = _run(tree, home, as_writer=False)
    assert (miss, hit, copied) == (0, 1, []), "numba's own index was overwritten"


def _older(index: Path) -> None:
    _rewrite_index(index, stamp=b"older sources")  # the index of an older release


def _truncated(index: Path) -> None:
    index.chmod(0o666)
    index.write_bytes(b"\x80\x04truncat")  # numba itself would fail to read it


@pytest.mark.slow
@pytest.mark.parametrize("spoil", [_older, _truncated], ids=["stale", "unreadable"])
def test_a_stale_or_unreadable_index_in_the_user_folder_is_replaced(tree, spoil):
    _run(tree, _home(tree, "owner"), as_writer=True)
    read_only(tree / "pkg")
    home = _home(tree, "user")
    folder = Path(_run(tree, home, as_writer=False)[2])
    (index,) = folder.glob("seeded.twice-*.nbi")
    spoil(index)
    miss, hit, _, copied = _run(tree, home, as_writer=False)
    assert (miss, hit, copied) == (0, 1, [str(index)])


def test_nothing_is_copied_where_numba_caches_beside_the_sources():
    # this checkout (or install) is writable: numba's folder is the package's own
    folder = Path(_kernels_small.rk4_groups._cache.cache_path)
    if not os.access(folder.parent, os.W_OK):
        pytest.skip("this install is read-only")
    assert folder == Path(_kernels_small.__file__).parent / "__pycache__"
    assert _numba_cache.seed(vars(_kernels_small)) == []


def test_a_namespace_without_dispatchers_copies_nothing():
    assert _numba_cache.seed({"__file__": __file__, "__name__": __name__, "x": 1}) == []


def test_the_one_seeding_call_imports_and_copies_nothing_where_numba_may_write():
    # this checkout's __pycache__ folders are writable: numba caches beside the sources
    assert _numba_cache.seed_shipped.__wrapped__() == ()


# -- the one seeding call, for every wing ------------------------------------------------------
SOURCE = Path(beaconpursuit.__file__).parent

# The theory alone, through the public table: a stability map; then, per compiled function of
# the package, (misses, hits), and whether the simulation was imported.
THEORY = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    if sys.argv[1] == "no-seed":
        import beaconpursuit.numba_cache as c
        c.seed_shipped = lambda: ()
    import beaconpursuit as bp
    from numba.core.registry import CPUDispatcher
    axis = np.linspace(-3.0, 3.0, 8)
    bp.stability_map(("alpha", axis), ("alpha0", axis), n=4, m=1, lam=0.5, margin=False)
    stats = {}
    for name, module in list(sys.modules.items()):
        if name.startswith("beaconpursuit"):
            for key, obj in vars(module).items():
                if isinstance(obj, CPUDispatcher) and obj.__module__ == name:
                    stats[name + "." + key] = (sum(obj.stats.cache_misses.values()),
                                               sum(obj.stats.cache_hits.values()))
    print(json.dumps([bp.__file__, stats, "beaconpursuit.simulation" in sys.modules]))
    """
)


def _theory(site: Path, home: Path, mode: str, *, as_writer: bool) -> list:
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "PYTHONPATH")}
    env.update(PYTHONPATH=str(site), HOME=str(home), XDG_CACHE_HOME=str(home / ".cache"))
    if not as_writer:
        check_interpreter(env)
    done = subprocess.run(
        [*([] if as_writer else non_writer()), sys.executable, "-c", THEORY, mode], env=env,
        cwd=site, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


@pytest.mark.slow
def test_a_read_only_install_used_for_the_theory_alone_loads_its_kernels(tree):
    """No engine call in the process: the public table seeds before the theory's kernels."""
    site = tree / "site"
    shutil.copytree(SOURCE, site / "beaconpursuit", ignore=shutil.ignore_patterns(
        "__pycache__", "*.pyc", "*.nbi", "*.nbc"))  # fmt: skip
    # the owner compiles beside the sources, as the wheel's build does
    _, built, _ = _theory(site, _home(tree, "owner"), "seed", as_writer=True)
    entry = "beaconpursuit.theory.stability.kernels.conditions_serial"
    assert built[entry][0] >= 1
    read_only(site)
    home = _home(tree, "user")
    where, stats, simulation = _theory(site, home, "seed", as_writer=False)
    assert Path(where).is_relative_to(site) and not simulation
    compiled = {name: miss for name, (miss, _) in stats.items() if miss}
    assert compiled == {}, f"compiled on a read-only install: {compiled}"
    assert stats[entry][1] >= 1
    assert any((home / ".cache" / "numba").rglob("kernels.conditions_serial-*.nbi"))
    # the negative control: without the seed the same process compiles
    _, stats, _ = _theory(site, _home(tree, "unseeded"), "no-seed", as_writer=False)
    assert stats[entry][0] >= 1


def test_the_public_table_seeds_for_the_first_name_that_brings_numba_in():
    code = textwrap.dedent(
        """
        import sys
        import beaconpursuit.numba_cache as c
        calls = []
        c.seed_shipped = lambda: calls.append(1)
        import beaconpursuit as bp
        bp.PursuitParams, bp.InvalidParameterError
        light = (len(calls), "numba" in sys.modules)
        bp.stability_map, bp.stability_report
        print(light, len(calls))
        """
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, timeout=300)  # fmt: skip
    # a light name neither loads numba nor seeds; the compiled ones seed (once: it is cached)
    assert done.stdout.split("\n")[0] == "(0, False) 2"


def test_every_command_seeds_before_its_body_and_help_does_not(monkeypatch):
    from click.testing import CliRunner

    from beaconpursuit.cli import COMMANDS, bench, cli, common

    calls = []
    monkeypatch.setattr(_numba_cache, "seed_shipped", lambda: calls.append(1))
    monkeypatch.setattr(bench, "_find_suite", lambda start: None)
    runner = CliRunner()
    assert runner.invoke(cli, ["bench", "--help"]).exit_code == 0
    assert calls == []
    assert runner.invoke(cli, ["bench", "--quick"]).exit_code == 2  # its body ran: no suite
    assert calls == [1]
    # every registered command (and group) runs its body through the same seeding wrapper
    seeding = common._seeding(lambda: None).__code__
    for name, command in COMMANDS.items():
        assert command.callback.__code__ is seeding, name
