"""``beaconpursuit bench``: the engine's benchmark suite (``benchmarks/suite.py``).

The suite measures the machine (fused multiply-add, square-root and division throughput,
memory bandwidth), each kernel against baselines run in the same process, among them the
plain-numpy reference of ``tests/reference.py``, and the public calls against the engine call
on the same work; it lives in the source tree, not in the installed package, so this command
runs it from a checkout.
"""

from __future__ import annotations

import click

from .common import Failure, command

__all__ = ["bench_command"]


def _find_suite(start: str | None) -> str | None:
    """``benchmarks/suite.py`` under the given folder, the working directory or the source tree."""
    from pathlib import Path

    roots = [Path(start)] if start else []
    roots += [Path.cwd(), Path(__file__).resolve().parents[3]]
    for root in roots:
        suite = root / "benchmarks" / "suite.py"
        if suite.is_file() and (root / "tests" / "reference.py").is_file():
            return str(suite)
    return None


@command("bench")
@click.option(
    "--quick", is_flag=True, help="Smaller problems: about a minute."
)
@click.option(
    "--repo",
    metavar="DIR",
    default=None,
    help="The source checkout holding benchmarks/ [default: the working directory].",
)
@click.pass_context
def bench_command(ctx: click.Context, quick: bool, repo: str | None) -> None:
    """Run the benchmark suite and print its table.

    Agent-steps per second of each RK4 kernel, its ratio to the plain-numpy and scipy
    baselines measured in the same run, and its share of the machine's measured limits; the
    public calls simulate_batch and simulate against the engine call on the same work.
    Needs a source checkout (benchmarks/ and tests/reference.py are not installed).
    """
    suite = _find_suite(repo)
    if suite is None:
        raise Failure("no benchmarks/suite.py here: run from a source checkout or pass --repo DIR")
    import importlib.util
    import sys
    from pathlib import Path

    root = Path(suite).parents[1]
    # The suite imports tests/reference.py by name, as the tests do.
    for folder in (root / "tests", root / "benchmarks"):
        if str(folder) not in sys.path:
            sys.path.insert(0, str(folder))
    spec = importlib.util.spec_from_file_location("_beaconpursuit_bench_suite", suite)
    module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    spec.loader.exec_module(module)  # type: ignore[union-attr]
    ctx.exit(module.main(["--quick"] if quick else []))
