"""The numbers docs/orbits.md prints for Figure 2's periodic orbits, from the command itself."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from beaconpursuit.cli import EXIT_OK, cli

ROOT = Path(__file__).resolve().parents[3]
DOC = ROOT / "docs" / "orbits.md"


def _doc_block() -> list[str]:
    """The lines of the page's terminal example, the prompt and the elisions left out."""
    text = DOC.read_text(encoding="utf-8")
    block = text.split("$ beaconpursuit orbits examples/circling.toml --from-runs 200\n")[1]
    block = block.split("```")[0]
    return [line for line in block.splitlines() if line.strip() and "..." not in line]


@pytest.mark.slow
def test_figure2_orbits_from_200_starts():
    done = CliRunner().invoke(cli, ["orbits", str(ROOT / "examples" / "circling.toml"),
                                    "--from-runs", "200"])  # fmt: skip
    assert done.exit_code == EXIT_OK, done.output
    printed = done.output.splitlines()
    lines = _doc_block()
    assert len(lines) >= 7
    for line in lines:
        assert line in printed, line
