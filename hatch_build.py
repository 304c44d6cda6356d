"""Wheel build hook: the wheel carries its compiled kernels (numba's cache files).

The kernels (the engine's, the theory's and the classifier's) are compiled on a copy of the
package by ``python -m beaconpursuit.cli._precompile --build``, and the cache files it leaves
in ``__pycache__`` go into the wheel beside the sources. After ``pip install`` the first use of
a kernel then loads it instead of compiling it. numba keys the files by the sources' contents,
its own version, the Python version and the CPU, so a wheel installed on another machine or with
another numba compiles on first use, as an editable install does. A failure here never fails
the build: the wheel then has no cache. ``BEACONPURSUIT_NO_PRECOMPILE=1`` skips it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from hatchling.builders.hooks.plugin.interface import BuildHookInterface

# numba settings that would make the cache elsewhere (or none) or compile other code
_UNSET = ("NUMBA_CACHE_DIR", "NUMBA_DISABLE_JIT", "NUMBA_OPT", "NUMBA_CPU_NAME")


class KernelCacheHook(BuildHookInterface):
    """Compile the kernels into numba's cache and add its files to the wheel."""

    def initialize(self, version: str, build_data: dict[str, Any]) -> None:
        self._tmp = None
        if version == "editable" or os.environ.get("BEACONPURSUIT_NO_PRECOMPILE"):
            return
        self._tmp = tempfile.mkdtemp(prefix="beaconpursuit-kernels-")
        package = Path(self._tmp) / "beaconpursuit"
        ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc")
        shutil.copytree(Path(self.root) / "src" / "beaconpursuit", package, ignore=ignore)
        env = {k: v for k, v in os.environ.items() if k not in _UNSET}
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [self._tmp, env.get("PYTHONPATH")]))
        command = [sys.executable, "-m", "beaconpursuit.cli._precompile", "--build"]
        try:
            done = subprocess.run(
                command, cwd=self._tmp, env=env, capture_output=True, text=True, timeout=1800
            )
        except (OSError, subprocess.SubprocessError) as exc:
            self.app.display_warning(f"kernels not compiled into the wheel: {exc}")
            return
        if done.returncode != 0:
            why = (done.stderr.strip().splitlines() or ["no message"])[-1]
            self.app.display_warning(f"kernels not compiled into the wheel: {why}")
            return
        for path in sorted(package.rglob("__pycache__/*.nb[ic]")):
            build_data["force_include"][str(path)] = path.relative_to(self._tmp).as_posix()
        self.app.display_info((done.stdout.strip().splitlines() or ["kernels compiled"])[-1])

    def finalize(self, version: str, build_data: dict[str, Any], artifact_path: str) -> None:
        if self._tmp is not None:
            shutil.rmtree(self._tmp, ignore_errors=True)
