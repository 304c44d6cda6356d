"""Fault injection on the files the commands write: kills mid-write and a full disk.

Every output file is either the earlier good file or the complete new one (docs/cli.md,
"Output files"). ``beaconpursuit run`` is killed at seeded random bytes of its writes over
earlier good files, and runs out of disk space while it replaces them; neither may destroy
them, crash the interpreter or print more than one line.

A kill mid-write is made precise and sleep-free by the kernel: the child process has a file
size limit (RLIMIT_FSIZE) of a seeded random number of bytes and SIGXFSZ at its default action,
so the write that crosses the limit terminates the process at once; like SIGKILL it runs no
handler and no clean-up. A full disk is a small tmpfs when this process may mount one (root);
otherwise a file size limit again, with SIGXFSZ ignored (Python's default), so that the write
fails with EFBIG ("File too large") as it would with ENOSPC.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import sys
import uuid

import numpy as np

# One process imports the package once, then forks a child per command (so that a child
# costs its run, not the imports). Each child sets its file size limit (bytes; -1: none) and
# what SIGXFSZ does ("kill": the default action, the process dies at the write; "error": the
# write fails with EFBIG), then runs the command line; "sigkill:SECONDS" instead has the
# parent send SIGKILL that long after the fork. Its exit status, stdout, stderr and wall time
# go back as JSON, a signal as a negative status (as subprocess reports it).
ZYGOTE = """
import json, os, resource, signal, sys, tempfile, time
import beaconpursuit.cli, beaconpursuit.cli.run, beaconpursuit.cli.robots
import beaconpursuit.files.store, beaconpursuit.views.plots, beaconpursuit.simulation.simulate
import xarray, h5netcdf
from beaconpursuit.cli import main
if sys.argv[2]:  # load the kernels and the writers once
    with tempfile.TemporaryDirectory() as warm:
        sys.stdout = open(os.devnull, "w")
        try:
            main(["run", sys.argv[2], "--out", warm, "--json"])
        except SystemExit:
            pass
        sys.stdout = sys.__stdout__
results = []
for limit, on_limit, *args in json.loads(sys.argv[1]):
    out, err = tempfile.TemporaryFile(), tempfile.TemporaryFile()
    sys.stdout.flush(); sys.stderr.flush()
    start = time.monotonic()
    pid = os.fork()
    if pid == 0:
        os.dup2(out.fileno(), 1); os.dup2(err.fileno(), 2)
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
        if limit >= 0:
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
        signal.signal(signal.SIGXFSZ, signal.SIG_DFL if on_limit == "kill" else signal.SIG_IGN)
        code = 1
        try:
            main(args)
        except SystemExit as exit:
            code = exit.code if isinstance(exit.code, int) else 1
        finally:
            sys.stdout.flush(); sys.stderr.flush()
            os._exit(code)
    if on_limit.startswith("sigkill:"):
        time.sleep(float(on_limit[8:]))
        os.kill(pid, signal.SIGKILL)  # a child that has exited is a zombie until waited for
    status = os.waitpid(pid, 0)[1]
    seconds = time.monotonic() - start
    code = -os.WTERMSIG(status) if os.WIFSIGNALED(status) else os.WEXITSTATUS(status)
    texts = []
    for f in (out, err):
        f.seek(0)
        texts.append(f.read().decode(errors="replace"))
    results.append([code, *texts, seconds])
print(json.dumps(results))
"""


class Outcome:
    def __init__(self, returncode, stdout, stderr, seconds):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr
        self.seconds = seconds


def children(plans, warm):
    """Run each (limit, on_limit, args) as a forked child; returns their Outcomes.

    ``warm`` is a scenario file that the parent runs first, so that its children find the
    kernels and the writers loaded, or None. Commands whose compiled code runs in parallel
    (OpenMP) need None: GNU OpenMP does not survive a fork once it has run.
    """
    import json

    spec = [[limit, on_limit, *map(str, args)] for limit, on_limit, args in plans]
    env = {**os.environ, "PYTHONWARNINGS": "error"}
    proc = subprocess.run(
        [sys.executable, "-c", ZYGOTE, json.dumps(spec), str(warm or "")],
        capture_output=True, text=True, env=env, timeout=600,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    return [Outcome(*r) for r in json.loads(proc.stdout.splitlines()[-1])]


def child(args, warm, limit=-1, on_limit="kill"):
    return children([(limit, on_limit, args)], warm)[0]


KINDS = {"netcdf": ".nc", "csv": ".csv", "png": ".png", "svg": ".svg"}


def scenario(t_end: float, kinds) -> str:
    switches = "\n".join(f"{k} = {'true' if k in kinds else 'false'}" for k in KINDS)
    return f"""
name = "faulty"
[params]
n = 4
lam = 0.5
mu = 1.0
alpha = "pi/6"
alpha0 = "pi/4"
[initial]
kind = "random"
seed = 3
radius = 3.0
min_separation = 0.1
[time]
t_end = {t_end}
[integrator]
method = "rk4"
dt = 0.01
save_every = 2
[output]
{switches}
"""


def temporaries(folder):
    """Hidden files in ``folder``: the commands write none but their temporaries."""
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def one_error_line(proc, *fragments):
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-2000:])
    assert proc.stdout == ""
    lines = proc.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), proc.stderr[-2000:]
    for fragment in fragments:
        assert fragment in lines[0]
    assert "Traceback" not in proc.stderr


def snapshot(folder):
    """What each result file holds: the NetCDF file as a loaded dataset, the others' bytes."""
    from beaconpursuit.files.store import read_netcdf

    out = {}
    for kind, suffix in KINDS.items():
        path = folder / f"faulty{suffix}"
        if path.exists():
            out[kind] = read_netcdf(path) if kind == "netcdf" else path.read_bytes()
    return out


def same(got, want):
    assert got.keys() == want.keys()
    for kind, value in want.items():
        if kind == "netcdf":
            assert got[kind].identical(value), kind
        else:
            assert got[kind] == value, kind


# -- kills -------------------------------------------------------------------------------------


def test_a_kill_mid_write_keeps_every_earlier_good_file(tmp_path):
    """24 kills at seeded random bytes of one output each, 8 SIGKILLs at seeded random times.

    The outputs a kill does not reach stand by; the one it reaches is the old file or the
    complete new one.
    """
    every = tmp_path / "every.toml"
    every.write_text(scenario(20.0, KINDS))
    good = tmp_path / "good"
    first = child(["run", every, "--out", good, "--json"], every)
    assert first.returncode == 0, first.stderr
    reference = snapshot(good)
    sizes = {k: (good / f"faulty{s}").stat().st_size for k, s in KINDS.items()}
    for kind in KINDS:
        (tmp_path / f"{kind}.toml").write_text(scenario(20.0, [kind]))

    rng = np.random.default_rng(18)
    plans = []
    for i in range(24):
        kind = list(KINDS)[i % len(KINDS)]
        plans.append((kind, int(rng.integers(0, sizes[kind])), "kill", tmp_path / f"kill{i}"))

    def line(kind, folder):  # kind "all": every output, as the reference run wrote them
        return ["run", every if kind == "all" else tmp_path / f"{kind}.toml", "--out", folder,
                "--force"]  # fmt: skip

    for *_, folder in plans:
        shutil.copytree(good, folder)
    # A rewrite gives the same bytes (the run and its files are reproducible), so "the old
    # file" and "the complete new one" read the same, and anything else is damage.
    again, *results = children(
        [(-1, "kill", ["run", every, "--out", good, "--force", "--json"])]
        + [(limit, how, line(kind, folder)) for kind, limit, how, folder in plans],
        every,
    )
    assert again.returncode == 0, again.stderr
    same(snapshot(good), reference)
    # SIGKILL from outside at seeded random times over a whole run that writes every output.
    late = []
    for i, delay in enumerate(rng.uniform(0.0, again.seconds, size=8)):
        late.append(("all", -1, f"sigkill:{delay:.3f}", tmp_path / f"sigkill{i}"))
        shutil.copytree(good, late[-1][-1])
    results += children([(-1, how, line(kind, folder)) for kind, _, how, folder in late], every)
    plans += late
    killed = 0
    for (kind, limit, how, folder), proc in zip(plans, results, strict=True):
        signals = (-signal.SIGXFSZ, -signal.SIGKILL)
        assert proc.returncode in (0, *signals), (kind, limit, how, proc.stderr[-2000:])
        killed += proc.returncode in signals and how == "kill"
        same(snapshot(folder), reference)
        # A killed write cannot remove its temporary: it is hidden, named after its target,
        # and the next write of that target removes it.
        for name in temporaries(folder):
            suffixes = tuple(KINDS.values()) if kind == "all" else (KINDS[kind],)
            assert name.startswith(tuple(f".faulty{s}.tmp-" for s in suffixes)), name
    assert killed >= 20
    folder = plans[0][-1]
    assert child(["run", every, "--out", folder, "--force", "--json"], every).returncode == 0
    same(snapshot(folder), reference)
    assert temporaries(folder) == []


# -- a full disk -------------------------------------------------------------------------------


@contextlib.contextmanager
def small_disk(folder):
    """A 16 MiB tmpfs at ``folder`` and a function that fills it, or (None) no tmpfs here."""
    folder.mkdir()
    mounted = False
    if hasattr(os, "geteuid") and os.geteuid() == 0 and shutil.which("mount"):
        proc = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=16m", "tmpfs", str(folder)], capture_output=True
        )
        mounted = proc.returncode == 0
    try:
        yield mounted
    finally:
        if mounted:
            subprocess.run(["umount", "-l", str(folder)], check=False)


def fill(folder):
    """Write a filler file until the disk is full; returns it."""
    filler = folder / f"filler-{uuid.uuid4().hex}"
    block = b"\0" * 65536
    with open(filler, "wb") as handle, contextlib.suppress(OSError):
        while True:
            handle.write(block)
            handle.flush()
    with contextlib.suppress(OSError), open(filler, "ab") as handle:  # the last pages
        while True:
            handle.write(b"\0" * 512)
            handle.flush()
    return filler


def test_a_full_disk_is_one_line_and_keeps_the_old_files(tmp_path):
    """NetCDF, CSV and PNG by run, JSON (and Python) by export, onto a full disk."""
    disk = tmp_path / "disk"
    with small_disk(disk) as mounted:
        out = disk / "out"
        short = tmp_path / "short.toml"
        short.write_text(scenario(2.0, ["netcdf", "csv", "png"]))
        assert child(["run", short, "--out", out, "--json"], short).returncode == 0
        old = snapshot(out)
        upload = disk / "upload"
        upload.mkdir()
        old_export = {"main.py": "old\n", "beacon_controller.py": "old\n", "design.json": "{}\n"}
        for name, text in old_export.items():
            (upload / name).write_text(text)
        if mounted:
            filler = fill(disk)
            limit, reason = -1, "No space left on device"
        else:  # no tmpfs: a file size limit makes the writes fail instead (EFBIG)
            filler = None
            limit, reason = 1024, "File too large"
        plans = []
        for kind in ("netcdf", "csv", "png"):
            longer = tmp_path / f"long-{kind}.toml"
            longer.write_text(scenario(40.0, [kind]))
            plans.append((limit, "error", ["run", longer, "--out", out, "--force"]))
        export = ["export", "robotarium", "--robots", "12", "--out", upload, "--force"]
        runs = children(plans, short)
        exported = child(export, None, limit=limit, on_limit="error")
        for proc in runs:
            one_error_line(proc, "cannot write results", reason)  # not a crash (SIGSEGV)
        same(snapshot(out), old)
        assert temporaries(out) == []
        one_error_line(exported, "cannot write", reason)
        assert {p.name: p.read_text() for p in upload.iterdir()} == old_export
        if filler is not None:  # with room again the same commands work
            filler.unlink()
            proc = child(["run", tmp_path / "long-netcdf.toml", "--out", out, "--force"], short)
            assert proc.returncode == 0, proc.stderr
            assert temporaries(out) == []
